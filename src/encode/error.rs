//! Errors from the encoders.

use std::path::PathBuf;

use super::limits::MAX_DIMENSION;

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
    /// A frame with alpha below 255 for an MP4, which has none.
    #[error(
        "{path}: MP4 has no alpha, but the frames are transparent (a background with alpha \
         below ff); use an opaque background or PNG/APNG/GIF"
    )]
    Mp4Alpha {
        /// The MP4 output.
        path: PathBuf,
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
