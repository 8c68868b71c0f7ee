//! A frame as the encoders take it, and the sink interface every format implements.

use std::path::Path;

use super::error::EncodeError;
use super::limits::MAX_DIMENSION;

/// One rendered frame: RGBA8 with straight (unpremultiplied) alpha, as a PNG stores it,
/// row-major, no padding between rows.
///
/// Over an opaque background every pixel is opaque, and tiny-skia's premultiplied bytes
/// are the straight ones, so they can be passed as they are (`pixmap.data()`). A frame
/// with a translucent background is converted first ([`straighten`]; the render pipeline's
/// [`FrameSource`](crate::pipeline::FrameSource) does it).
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

    /// Borrows a tiny-skia pixmap's bytes as they are: right for an opaque pixmap, or one
    /// whose bytes were [`straighten`]ed (see the type's documentation).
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

/// Converts premultiplied RGBA8 (tiny-skia's pixels) to straight alpha in place: each
/// colour channel `c` of a pixel with alpha `a` becomes `round(c · 255 / a)` (at most 255);
/// a fully transparent pixel becomes `0, 0, 0, 0` and an opaque one is unchanged. A
/// trailing partial pixel is left alone.
pub fn straighten(rgba: &mut [u8]) {
    for px in rgba.chunks_exact_mut(4) {
        let a = u32::from(px[3]);
        if a == 255 {
            continue;
        }
        if a == 0 {
            px.copy_from_slice(&[0; 4]);
            continue;
        }
        for c in &mut px[..3] {
            *c = ((u32::from(*c) * 255 + a / 2) / a).min(255) as u8;
        }
    }
}

/// Whether every pixel of straight or premultiplied RGBA8 bytes is opaque (alpha 255).
pub fn is_opaque(rgba: &[u8]) -> bool {
    rgba.chunks_exact(4).all(|px| px[3] == 255)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straighten_undoes_premultiplication() {
        // Premultiplied (100, 50, 0) at alpha 128 is about (199, 100, 0) straight.
        let mut px = [100, 50, 0, 128, 7, 7, 7, 0, 10, 20, 30, 255, 3, 2, 1, 3];
        straighten(&mut px);
        assert_eq!(
            px,
            [199, 100, 0, 128, 0, 0, 0, 0, 10, 20, 30, 255, 255, 170, 85, 3]
        );
        // Every premultiplied value comes back to within rounding of the straight one.
        for a in 1..=255u32 {
            for c in 0..=255u32 {
                let pre = ((c * a + 127) / 255) as u8;
                let mut px = [pre, 0, 0, a as u8];
                straighten(&mut px);
                let err = (i64::from(px[0]) - i64::from(c)).abs();
                assert!(err <= (255 / a as i64) + 1, "c {c} a {a}: {}", px[0]);
            }
        }
        assert!(is_opaque(&[1, 2, 3, 255]) && !is_opaque(&[1, 2, 3, 255, 0, 0, 0, 254]));
    }
}
