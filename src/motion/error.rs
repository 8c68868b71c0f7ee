//! Errors building the motion of a scene.

use super::upper_body;
use crate::curves::CurveError;
use crate::gait::PlanError;

/// Errors building the motion of a scene.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// The figure cannot walk, or the plan failed.
    #[error("{loc}<walk>: {source}")]
    Plan {
        /// `file:line:col: ` of the `<walk>` element, or empty.
        loc: String,
        /// What is wrong.
        source: PlanError,
    },
    /// The shipped upper-body curves do not parse (a bug: a test holds them).
    #[error("{0}")]
    Data(#[from] upper_body::UpperDataError),
    /// A keyframe curve could not be built.
    #[error("keyframes: {0}")]
    Curve(#[from] CurveError),
    /// The scene's script cannot be applied to the figure.
    #[error("{loc}: {message}")]
    Script {
        /// `file:line:col` of the element.
        loc: String,
        /// What is wrong.
        message: String,
    },
    /// The build was interrupted (the caller's [`crate::pipeline::Cancel`] was set).
    #[error("interrupted")]
    Interrupted,
}
