//! Output encoders: PNG frames, PNG sequences, APNG, GIF, MP4 (through ffmpeg) and contact
//! sheets.
//!
//! Every output format is a [`FrameSink`]: the render pipeline hands it frames with
//! [`FrameSink::write`], then calls [`FrameSink::finish`] (or [`FrameSink::abort`] on error or
//! interrupt). All sinks take `&self`, so one sink can be shared by many rayon workers and by a
//! signal handler (`Arc<dyn FrameSink>`).
//!
//! # Which sinks hold state
//!
//! | format | order | memory |
//! |---|---|---|
//! | [`PngSequenceSink`] | any order, fully parallel: each frame is its own file | one PNG buffer per thread |
//! | [`ApngSink`] | compresses in the caller's thread (in parallel), writes **in index order** | out-of-order frames, compressed |
//! | [`GifSink`] | maps colours and LZW-compresses in the caller's thread (in parallel), cuts each frame's changed rectangle and writes **in index order** | the previous frame's indices + out-of-order frames as indices |
//! | [`Mp4Sink`] | streams **in index order** into ffmpeg's stdin | out-of-order frames, copied |
//! | [`SheetSink`] | any order | **every frame, scaled down**, until `finish` |
//!
//! The in-order sinks accept frames in any order and buffer the early ones, so the output is
//! byte-identical whatever the thread count. They share one skeleton (`in_order`): the
//! reorder buffer, the frame range, the check at `finish` that every frame arrived (one
//! count of [`EncodeError::MissingFrames`] for all of them), the temporary and the closed
//! state; each format only supplies its "start / write frame k / end" steps.
//! [`FrameSink::order`] says how to feed them:
//! [`FrameOrder::InOrder`] (MP4) from one thread in index order, which keeps that buffer
//! empty; [`FrameOrder::InOrderConcurrent`] (APNG, GIF) from several threads, nearly in
//! order, so their compression runs in parallel.
//!
//! # Atomic output
//!
//! Nothing is written under the final name until it is complete: each file is written to a
//! hidden temporary of its own in the same directory (`.NAME.<pid>.<n>.tmp`, created
//! exclusively, so it never follows or truncates an existing file or a planted symlink, and
//! two writers of one output never share it) and renamed, by the one routine in
//! `encode::atomic` that `strider export` and `strider plot` use too. [`FrameSink::abort`]
//! removes the temporaries (and, for a PNG sequence, the frames this sink wrote);
//! [`FrameSink::cleanup`] only removes temporaries and is safe to call from a signal handler
//! thread while workers are still writing.
//!
//! # Timing
//!
//! [`SinkStats`] separates CPU time spent encoding from time spent writing to disk (or to
//! ffmpeg's pipe). Times are summed over all threads that called the sink.

mod apng;
pub mod atomic;
mod gif;
mod in_order;
mod mp4;
mod png;
mod sheet;
mod util;

use std::path::{Path, PathBuf};

pub use self::apng::ApngSink;
pub use self::gif::{GifOptions, GifSink, Palette};
pub use self::mp4::{Mp4Options, Mp4Sink};
pub use self::png::{encode_png, encode_png_with, PngFilter, PngRows, PngSequenceSink};
pub use self::sheet::{check_sheet_fits, SheetOptions, SheetSink};

/// Largest width or height accepted by any sink, in pixels.
pub const MAX_DIMENSION: u32 = 16_384;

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

/// Errors from the encoders. Each names the path it concerns where there is one.
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    /// A directory could not be created or written (permissions, read-only file system, a
    /// missing parent that cannot be created…).
    #[error("cannot write to directory {path}: {source}")]
    UnwritableDirectory {
        /// The directory.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file exists where the output needs a directory (PNG sequence output, or the parent of
    /// an output file).
    #[error("{path} is a file, but a directory is expected here")]
    NotADirectory {
        /// The offending path.
        path: PathBuf,
    },
    /// A directory exists where the output needs a file.
    #[error("{path} is a directory, but a file is expected here")]
    IsADirectory {
        /// The offending path.
        path: PathBuf,
    },
    /// Writing, renaming or removing a file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The png crate refused to encode.
    #[error("PNG encoding failed for {path}: {source}")]
    Png {
        /// The file being written (or `<memory>`).
        path: PathBuf,
        /// The png crate's reason.
        source: ::png::EncodingError,
    },
    /// The gif crate refused to encode.
    #[error("GIF encoding failed for {path}: {source}")]
    Gif {
        /// The file being written.
        path: PathBuf,
        /// The gif crate's reason.
        source: ::gif::EncodingError,
    },
    /// ffmpeg is not installed or not on `PATH`.
    #[error(
        "ffmpeg not found (tried `{program}`) while writing {path}; install it \
         (e.g. `apt-get install ffmpeg`) or choose another format (--format png|apng|gif)"
    )]
    FfmpegMissing {
        /// The program that was tried.
        program: String,
        /// The output that needed it.
        path: PathBuf,
    },
    /// ffmpeg ran but failed; `stderr` is the end of its error output.
    #[error("ffmpeg failed ({status}) while writing {path}:\n{stderr}")]
    FfmpegFailed {
        /// The output file.
        path: PathBuf,
        /// Exit status, or what went wrong with the pipe.
        status: String,
        /// The last lines ffmpeg wrote to stderr.
        stderr: String,
    },
    /// A frame's width or height is zero or larger than the format or [`MAX_DIMENSION`] allows.
    #[error("frame size {width}x{height} is not supported (1..={MAX_DIMENSION} pixels per side)")]
    BadDimensions {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A frame's buffer length does not match `width * height * 4`.
    #[error("frame {width}x{height} needs {expected} RGBA bytes, got {actual}")]
    BadFrameBuffer {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Expected length in bytes.
        expected: usize,
        /// Actual length in bytes.
        actual: usize,
    },
    /// A frame's size differs from the first frame's size (all frames of a clip must match).
    #[error(
        "frame {index} of {path} is {width}x{height}, but the clip is {clip_width}x{clip_height}"
    )]
    FrameSizeMismatch {
        /// The output.
        path: PathBuf,
        /// The frame index.
        index: u32,
        /// This frame's width.
        width: u32,
        /// This frame's height.
        height: u32,
        /// The clip's width.
        clip_width: u32,
        /// The clip's height.
        clip_height: u32,
    },
    /// The same frame index was written twice, or lies outside the declared frame range.
    #[error("frame index {index} for {path} is a duplicate or out of range ({reason})")]
    BadFrameIndex {
        /// The output.
        path: PathBuf,
        /// The frame index.
        index: u32,
        /// Why it is rejected.
        reason: String,
    },
    /// `finish` was called while frames are missing (a gap in the indices, or fewer frames than
    /// declared).
    #[error("{path}: {missing} frame(s) missing at finish (first missing index: {first})")]
    MissingFrames {
        /// The output.
        path: PathBuf,
        /// How many frames are missing.
        missing: u32,
        /// The first missing index.
        first: u32,
    },
    /// The clip has no frames.
    #[error("{path}: no frames were written")]
    NoFrames {
        /// The output.
        path: PathBuf,
    },
    /// The sink was aborted or already finished, so it takes no more frames.
    #[error("{path}: the output was already finished or aborted")]
    Closed {
        /// The output.
        path: PathBuf,
    },
    /// The frame rate is not a finite number in 0.1..=1000 frames per second.
    #[error("frame rate {fps} is not supported (0.1..=1000 frames per second)")]
    BadFps {
        /// The rejected rate.
        fps: f64,
    },
    /// `--format` names no known format.
    #[error("unknown output format `{name}` (expected png, apng, gif, mp4 or sheet)")]
    UnknownFormat {
        /// The rejected name.
        name: String,
    },
    /// The output's extension names no known format and no `--format` was given.
    #[error(
        "cannot tell the output format from {path}: use a directory (PNG sequence), \
         .apng, .gif or .mp4, or pass --format png|apng|gif|mp4|sheet"
    )]
    UnknownExtension {
        /// The output path.
        path: PathBuf,
    },
    /// A `.png` output without `--format`: a single PNG file can be a contact sheet or an
    /// animated PNG.
    #[error(
        "{path}: a .png output needs --format sheet (contact sheet) or --format apng \
         (animated PNG); for a PNG sequence give a directory"
    )]
    AmbiguousPng {
        /// The output path.
        path: PathBuf,
    },
    /// `--format` and the output's extension disagree.
    #[error("--format {format} does not match the extension of {path}")]
    FormatMismatch {
        /// The format asked for.
        format: String,
        /// The output path.
        path: PathBuf,
    },
    /// A sink needs sample frames (the GIF palette) and none were given.
    #[error("{path}: the GIF palette needs at least one sample frame")]
    NoSampleFrames {
        /// The output path.
        path: PathBuf,
    },
    /// The contact sheet would be larger than [`MAX_DIMENSION`] on a side.
    #[error(
        "{path}: a contact sheet of {width}x{height} pixels is too large \
         (max {MAX_DIMENSION} per side); use fewer frames, more or fewer columns, or a smaller cell"
    )]
    SheetTooLarge {
        /// The output path.
        path: PathBuf,
        /// The sheet's width.
        width: u64,
        /// The sheet's height.
        height: u64,
    },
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

/// The output formats, chosen by `--format` or by the extension of `-o`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// A directory of `frame_0000.png` … (ffmpeg pattern `frame_%04d.png`).
    PngSequence,
    /// One animated PNG.
    Apng,
    /// One animated GIF with one palette for the clip.
    Gif,
    /// H.264 in MP4 through ffmpeg.
    Mp4,
    /// One PNG with a grid of frames.
    Sheet,
}

impl OutputFormat {
    /// Picks the format from `--format` (`png`, `apng`, `gif`, `mp4`, `sheet`) or, without it,
    /// from the output path: an existing directory or a path without extension → PNG sequence,
    /// `.apng` → APNG, `.gif` → GIF, `.mp4` → MP4. A `.png` path needs `--format sheet` or
    /// `--format apng`. A `--format` that contradicts a known extension is an error.
    pub fn from_path_and_flag(path: &Path, flag: Option<&str>) -> Result<Self, EncodeError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        let is_dir = path.is_dir();
        let from_ext = match ext.as_deref() {
            _ if is_dir => Some(Ok(OutputFormat::PngSequence)),
            None => Some(Ok(OutputFormat::PngSequence)),
            Some("apng") => Some(Ok(OutputFormat::Apng)),
            Some("gif") => Some(Ok(OutputFormat::Gif)),
            Some("mp4") => Some(Ok(OutputFormat::Mp4)),
            Some("png") => Some(Err(EncodeError::AmbiguousPng {
                path: path.to_path_buf(),
            })),
            Some(_) => None,
        };
        let Some(flag) = flag else {
            return match from_ext {
                Some(r) => r,
                None => Err(EncodeError::UnknownExtension {
                    path: path.to_path_buf(),
                }),
            };
        };
        let format = match flag.to_ascii_lowercase().as_str() {
            "png" | "png-sequence" | "pngs" => OutputFormat::PngSequence,
            "apng" => OutputFormat::Apng,
            "gif" => OutputFormat::Gif,
            "mp4" => OutputFormat::Mp4,
            "sheet" => OutputFormat::Sheet,
            _ => {
                return Err(EncodeError::UnknownFormat {
                    name: flag.to_string(),
                })
            }
        };
        // Only a known extension can contradict the flag; an unknown one is the user's choice.
        let compatible = match (format, ext.as_deref()) {
            (_, _) if is_dir => format == OutputFormat::PngSequence,
            (_, None) => true,
            (OutputFormat::PngSequence, Some("png" | "apng" | "gif" | "mp4")) => false,
            (OutputFormat::Apng, Some("png" | "apng")) => true,
            (OutputFormat::Sheet, Some("png")) => true,
            (OutputFormat::Gif, Some("gif")) => true,
            (OutputFormat::Mp4, Some("mp4")) => true,
            (_, Some("png" | "apng" | "gif" | "mp4")) => false,
            (_, Some(_)) => true,
        };
        if !compatible {
            return Err(EncodeError::FormatMismatch {
                format: flag.to_string(),
                path: path.to_path_buf(),
            });
        }
        Ok(format)
    }

    /// True if [`open_sink`] needs sample frames for this format (the GIF palette).
    pub fn needs_sample_frames(self) -> bool {
        self == OutputFormat::Gif
    }

    /// The order this format wants frames in.
    pub fn order(self) -> FrameOrder {
        match self {
            OutputFormat::PngSequence | OutputFormat::Sheet => FrameOrder::Any,
            OutputFormat::Mp4 => FrameOrder::InOrder,
            OutputFormat::Apng | OutputFormat::Gif => FrameOrder::InOrderConcurrent,
        }
    }
}

/// Settings shared by [`open_sink`] across formats.
#[derive(Debug, Clone)]
pub struct SinkOptions {
    /// Frames per second (APNG/GIF delays, MP4 rate). 0.1..=1000.
    pub fps: f64,
    /// Number of frames the clip will have (APNG writes it in its header; GIF and MP4 refuse
    /// other indices and report missing frames at `finish`; PNG sequences and sheets, whose
    /// frames are any indices, ignore it).
    pub frame_count: u32,
    /// Index of the first frame (frames are `first_index .. first_index + frame_count`).
    pub first_index: u32,
    /// GIF settings.
    pub gif: GifOptions,
    /// MP4 settings.
    pub mp4: Mp4Options,
    /// APNG plays (the acTL `num_plays`): 0 (the default) loops forever.
    pub apng_plays: u32,
    /// Contact sheet settings.
    pub sheet: SheetOptions,
}

impl Default for SinkOptions {
    fn default() -> Self {
        SinkOptions {
            fps: 30.0,
            frame_count: 1,
            first_index: 0,
            gif: GifOptions::default(),
            mp4: Mp4Options::default(),
            apng_plays: 0,
            sheet: SheetOptions::default(),
        }
    }
}

/// Opens a sink for `format` at `path`. `samples` are frames used to build the GIF palette
/// (a few frames spread over the clip, e.g. first, middle, last); other formats ignore them.
pub fn open_sink(
    format: OutputFormat,
    path: &Path,
    options: &SinkOptions,
    samples: &[Frame<'_>],
) -> Result<Box<dyn FrameSink>, EncodeError> {
    Ok(match format {
        OutputFormat::PngSequence => Box::new(PngSequenceSink::new(path)?),
        OutputFormat::Apng => Box::new(ApngSink::with_plays(
            path,
            options.fps,
            options.first_index,
            options.frame_count,
            options.apng_plays,
        )?),
        OutputFormat::Gif => Box::new(
            GifSink::with_options(
                path,
                options.fps,
                options.first_index,
                samples,
                &options.gif,
            )?
            .with_frame_count(options.frame_count),
        ),
        OutputFormat::Mp4 => Box::new(
            Mp4Sink::with_options(path, options.fps, options.first_index, &options.mp4)?
                .with_frame_count(options.frame_count),
        ),
        OutputFormat::Sheet => Box::new(SheetSink::new(path, options.sheet.clone())?),
    })
}

/// Validates a frame rate.
fn check_fps(fps: f64) -> Result<(), EncodeError> {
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
    fn format_from_extension() {
        let f = |p: &str, flag: Option<&str>| OutputFormat::from_path_and_flag(Path::new(p), flag);
        assert_eq!(f("out", None).ok(), Some(OutputFormat::PngSequence));
        assert_eq!(f("a/b.gif", None).ok(), Some(OutputFormat::Gif));
        assert_eq!(f("a/b.GIF", None).ok(), Some(OutputFormat::Gif));
        assert_eq!(f("b.apng", None).ok(), Some(OutputFormat::Apng));
        assert_eq!(f("b.mp4", None).ok(), Some(OutputFormat::Mp4));
        assert!(matches!(
            f("b.png", None),
            Err(EncodeError::AmbiguousPng { .. })
        ));
        assert!(matches!(
            f("b.webm", None),
            Err(EncodeError::UnknownExtension { .. })
        ));
        assert_eq!(f("b.png", Some("sheet")).ok(), Some(OutputFormat::Sheet));
        assert_eq!(f("b.png", Some("apng")).ok(), Some(OutputFormat::Apng));
        assert_eq!(
            f("frames", Some("png")).ok(),
            Some(OutputFormat::PngSequence)
        );
        assert_eq!(
            f("frames.d", Some("png")).ok(),
            Some(OutputFormat::PngSequence)
        );
        assert!(matches!(
            f("b.mp4", Some("gif")),
            Err(EncodeError::FormatMismatch { .. })
        ));
        assert!(matches!(
            f("b.gif", Some("png")),
            Err(EncodeError::FormatMismatch { .. })
        ));
        assert!(matches!(
            f("b", Some("webp")),
            Err(EncodeError::UnknownFormat { .. })
        ));
    }

    #[test]
    fn frame_validation() {
        let buf = vec![0u8; 16];
        assert!(Frame::new(2, 2, &buf).is_ok());
        assert!(matches!(
            Frame::new(3, 2, &buf),
            Err(EncodeError::BadFrameBuffer { .. })
        ));
        assert!(matches!(
            Frame::new(0, 2, &buf),
            Err(EncodeError::BadDimensions { .. })
        ));
    }
}
