//! Errors loading a figure.

use crate::skeleton::SkeletonError;
use crate::xml::{FileError, XmlError};

/// Errors loading a figure.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The file could not be read.
    #[error(transparent)]
    File(#[from] FileError),
    /// The XML is malformed or has an invalid element, attribute or value.
    #[error(transparent)]
    Xml(#[from] XmlError),
    /// The joint tree is not a valid skeleton.
    #[error("{file}: {source}")]
    Skeleton {
        /// The figure file.
        file: String,
        /// What is wrong.
        source: SkeletonError,
    },
    /// A requested body height is not usable.
    #[error("figure height {0} m is out of range; valid: 0.3 to 3.0 m")]
    Height(f64),
    /// The figure lacks joints or contact sites the walk needs.
    #[error("{file}: this figure cannot walk: it lacks {}; a walking figure needs HumanoidRoot, l_hip, l_knee, l_ankle, r_hip, r_knee, r_ankle and heel/toe sites (derived from the ankles when absent)", missing.join(", "))]
    NotWalkable {
        /// The figure file.
        file: String,
        /// The missing joints (`l_knee`) and sites (`site l_heel`).
        missing: Vec<String>,
    },
}
