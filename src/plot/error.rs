//! Errors of `strider plot`.

use crate::analyze::AnalyzeError;
use crate::encode::EncodeError;
use crate::motion::MotionError;

/// Errors of `strider plot`.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The scene has no walk.
    #[error("the scene has no <walk>: nothing to plot")]
    NoWalk,
    /// The motion could not be built.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The knee and hip curves could not be measured.
    #[error("measuring the knee and hip curves")]
    Analyze(#[from] AnalyzeError),
    /// The output path exists and is not a directory.
    #[error("{0}: exists and is not a directory; give a directory for the plots")]
    NotADirectory(String),
    /// Creating the directory or writing a file failed.
    #[error("{path}: {source}")]
    Write {
        /// The file or directory.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error(transparent)]
    Encode(#[from] EncodeError),
}
