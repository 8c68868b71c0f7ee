//! Golden-image checks: render a scene's frames and compare them with reference PNGs, frame
//! by frame — what `strider check` runs, and what strider's own golden tests use.
//!
//! * [`compare_images`] compares two RGBA8 images under a [`Comparison`]: exact (the
//!   default), [`Comparison::Tolerance`] (a per-channel threshold *and* a budget of
//!   differing pixels, a count or a ratio, must both hold) or [`Comparison::Perceptual`]
//!   (YIQ colour distance, anti-aliased pixels detected and left out). It reports a
//!   [`FrameDiff`]: differing pixels, the largest channel difference, their bounding box.
//! * [`diff_image`] draws expected | difference | actual side by side.
//! * [`check_clip`] renders frames of a [`FrameSource`](crate::FrameSource) in parallel,
//!   compares each in memory with `REFS/frame_NNNN.png` (the names `strider render -o
//!   REFS` writes), and can write diff images, candidate frames and — as an
//!   [`UpdateMode`] allows — new references. Its [`ClipReport`] gives per-frame results
//!   and the first failing frame; [`report`] turns reports into text, JSON or JUnit XML.
//!
//! From a test of your own:
//!
//! ```no_run
//! use std::path::Path;
//! use strider::check::{check_clip, CheckOptions};
//!
//! let scene = strider::load_scene(Path::new("scenes/walk.xml"))?;
//! let source = strider::FrameSource::new(&scene)?;
//! let report = check_clip(&source, 0..10, Path::new("golden/walk"), "walk", &CheckOptions::default())?;
//! assert!(report.passed(), "{}", strider::check::report::to_text(&report));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A missing reference is a failure, never a pass. Every file is written atomically
//! ([`crate::encode::atomic`]): a reader sees the old file or the complete new one.

mod clip;
mod compare;
mod image;
pub mod report;

use std::path::PathBuf;

pub use clip::{
    check_clip, check_references, reference_path, CheckOptions, ClipReport, FrameResult,
    FrameStatus, UpdateMode,
};
pub use compare::{
    compare_images, diff_image, Budget, Comparison, FrameDiff, Rect, DEFAULT_PERCEPTUAL_THRESHOLD,
    DIFF_RED, DIFF_YELLOW,
};
pub use image::{decode_png, png_size, Image, ImageRef};

/// Why a check could not be made (as opposed to a frame that differs, which is a result).
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// Two images of different sizes were compared.
    #[error(
        "images of different sizes: expected {}×{}, actual {}×{}",
        expected.0,
        expected.1,
        actual.0,
        actual.1
    )]
    SizeMismatch {
        /// The reference's width and height, pixels.
        expected: (u32, u32),
        /// The compared image's width and height, pixels.
        actual: (u32, u32),
    },
    /// An RGBA buffer whose length is not `width * height * 4`.
    #[error(
        "an RGBA buffer of {len} bytes for a {width}×{height} image (it needs width × height × 4)"
    )]
    BadBuffer {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
        /// The buffer's length, bytes.
        len: usize,
    },
    /// A comparison parameter out of range.
    #[error("{0}")]
    BadComparison(String),
    /// Bytes that are not a PNG image.
    #[error("not a PNG image: {0}")]
    Decode(String),
    /// A reference directory or reference file that cannot be used.
    #[error("{}: {reason}", path.display())]
    Golden {
        /// The directory or file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A reference of another size than the frames rendered.
    #[error(
        "{}: the reference is {}×{}, but the scene renders {}×{} frames; render the references \
         again at this size (or check at theirs), or update them",
        path.display(),
        reference.0,
        reference.1,
        frame.0,
        frame.1
    )]
    ReferenceSize {
        /// The reference file.
        path: PathBuf,
        /// Its width and height, pixels.
        reference: (u32, u32),
        /// The rendered frames' width and height, pixels.
        frame: (u32, u32),
    },
    /// Reading a file or making a directory failed.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was being done, e.g. `reading`.
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Writing a file (atomically) failed.
    #[error(transparent)]
    Write(#[from] crate::encode::atomic::AtomicError),
    /// A frame could not be rendered.
    #[error(transparent)]
    Frame(#[from] crate::FrameError),
    /// A frame or diff image could not be encoded.
    #[error(transparent)]
    Encode(#[from] crate::encode::EncodeError),
    /// The check was cancelled ([`CheckOptions::cancel`]).
    #[error("interrupted")]
    Interrupted,
}
