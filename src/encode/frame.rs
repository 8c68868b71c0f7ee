//! A frame as the encoders take it, and the sink interface every format implements.

use std::path::Path;

use super::error::EncodeError;
use super::limits::MAX_DIMENSION;

/// One rendered frame: opaque RGBA8, row-major, no padding between rows.
///
/// The renderer always paints an opaque background, so tiny-skia's premultiplied bytes are
/// equal to straight RGBA and can be passed as they are (`pixmap.data()`).
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes, RGBA.
    pub rgba: &'a [u8],
}

impl<'a> Frame<'a> {
    /// Wraps raw RGBA bytes, checking the length and the size limits.
    pub fn new(width: u32, height: u32, rgba: &'a [u8]) -> Result<Self, EncodeError> {
        let frame = Frame {
            width,
            height,
            rgba,
        };
        frame.validate()?;
        Ok(frame)
    }

    /// Borrows a tiny-skia pixmap (which must be opaque, see the type's documentation).
    pub fn from_pixmap(pixmap: &'a tiny_skia::Pixmap) -> Self {
        Frame {
            width: pixmap.width(),
            height: pixmap.height(),
            rgba: pixmap.data(),
        }
    }

    /// Checks that the dimensions are within [`MAX_DIMENSION`], non-zero, and match the buffer.
    pub fn validate(&self) -> Result<(), EncodeError> {
        if self.width == 0
            || self.height == 0
            || self.width > MAX_DIMENSION
            || self.height > MAX_DIMENSION
        {
            return Err(EncodeError::BadDimensions {
                width: self.width,
                height: self.height,
            });
        }
        let expected = self.width as usize * self.height as usize * 4;
        if self.rgba.len() != expected {
            return Err(EncodeError::BadFrameBuffer {
                width: self.width,
                height: self.height,
                expected,
                actual: self.rgba.len(),
            });
        }
        Ok(())
    }
}

/// Time a sink spent, summed over all threads that called it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SinkStats {
    /// Frames accepted so far.
    pub frames: u64,
    /// Seconds of CPU spent encoding (compression, palette mapping, LZW, scaling).
    pub encode_seconds: f64,
    /// Seconds spent writing: file creation, write, rename, or the pipe into ffmpeg (including
    /// waiting for ffmpeg to take the data and to finish).
    pub write_seconds: f64,
    /// Bytes of output written: the size on disk of what was written (for MP4, the
    /// file ffmpeg wrote, counted when it finishes).
    pub bytes_written: u64,
}

/// Whether a sink can take frames concurrently in any order without buffering.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameOrder {
    /// Frames are independent; any order, any number of threads.
    Any,
    /// Frames are streamed in index order; out-of-order frames are buffered (copied). Feed
    /// them from one thread, in order: the encoding is done in turn under the sink's lock,
    /// so more threads would only make frames wait as copies.
    InOrder,
    /// Frames are streamed in index order, but most of a frame's work is done in the
    /// calling thread before its turn (APNG: filtering and compression; GIF: palette
    /// mapping and LZW compression), so feed them from several threads at once, nearly in
    /// order; early ones wait in a compact form (compressed; GIF: one byte a pixel).
    InOrderConcurrent,
}

/// A frame that is painted band by band, for [`FrameSink::write_bands`].
pub trait BandSource {
    /// The frame's width and height, pixels.
    fn size(&self) -> (u32, u32);
    /// Paints the frame from the top, calling `emit` with each band of whole RGBA8 rows in
    /// order (every row exactly once); stops at `emit`'s first error and returns it.
    fn paint(
        &mut self,
        emit: &mut dyn FnMut(&[u8]) -> Result<(), EncodeError>,
    ) -> Result<(), EncodeError>;
}

/// Where the render pipeline sends frames. All methods take `&self`; implementations are
/// `Send + Sync`.
pub trait FrameSink: Send + Sync {
    /// Encodes and stores frame `index` (0-based, the index of the clip's first frame given
    /// to the sink is its `first_index`; for a PNG sequence it is the file number).
    fn write(&self, index: u32, frame: &Frame<'_>) -> Result<(), EncodeError>;
    /// Completes the output: flushes buffered frames, renames temporaries to their final
    /// names, and returns the stats. Later calls to `write` fail with [`EncodeError::Closed`].
    fn finish(&self) -> Result<SinkStats, EncodeError>;
    /// Stops the output: removes temporaries and partial output. Idempotent; never fails
    /// (removal errors are ignored, there is nothing better to do on the error path).
    fn abort(&self);
    /// Removes only this sink's temporary files (for a SIGINT handler). After this, the sink is
    /// closed: workers still writing get [`EncodeError::Closed`] and delete their own
    /// temporaries.
    fn cleanup(&self);
    /// Time and bytes so far.
    fn stats(&self) -> SinkStats;
    /// The order the sink wants frames in.
    fn order(&self) -> FrameOrder;
    /// Whether [`write_bands`](Self::write_bands) encodes each band as it comes, so a
    /// whole frame never has to exist (PNG sequences). Otherwise it gains nothing over
    /// painting a frame and calling [`write`](Self::write).
    fn takes_bands(&self) -> bool {
        false
    }
    /// Encodes and stores frame `index`, painted band by band by `source`. The default
    /// assembles the frame and calls [`write`](Self::write).
    fn write_bands(&self, index: u32, source: &mut dyn BandSource) -> Result<(), EncodeError> {
        let (w, h) = source.size();
        let mut rgba = Vec::with_capacity(w as usize * h as usize * 4);
        source.paint(&mut |rows| {
            rgba.extend_from_slice(rows);
            Ok(())
        })?;
        self.write(index, &Frame::new(w, h, &rgba)?)
    }
    /// The final output path (file or directory).
    fn path(&self) -> &Path;
}

/// Validates a frame rate.
pub(super) fn check_fps(fps: f64) -> Result<(), EncodeError> {
    if fps.is_finite() && (0.1..=1000.0).contains(&fps) {
        Ok(())
    } else {
        Err(EncodeError::BadFps { fps })
    }
}
