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
mod error;
mod frame;
mod gif;
mod in_order;
mod limits;
mod mp4;
mod png;
mod sheet;
mod util;

use std::path::Path;

pub(crate) use self::apng::apng_from_pngs;
pub use self::apng::{encode_apng, ApngSink};
pub use self::error::EncodeError;
pub use self::frame::{is_opaque, straighten, BandSource, Frame, FrameOrder, FrameSink, SinkStats};
pub use self::gif::{GifOptions, GifSink, Palette, TRANSPARENT_BELOW};
pub use self::limits::MAX_DIMENSION;
pub use self::mp4::{Mp4Options, Mp4Sink};
pub use self::png::{encode_png, encode_png_with, PngFilter, PngRows, PngSequenceSink};
pub use self::sheet::{check_sheet_fits, encode_sheet, SheetOptions, SheetSink};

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
