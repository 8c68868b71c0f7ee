//! Errors of the IK layer.

/// Errors of the IK layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// An input that must be a finite number (or vector of them) was NaN or infinite.
    #[error("{0} must be finite")]
    NonFinite(&'static str),
    /// A rest segment has (near) zero length: upper = root→mid, lower = mid→end.
    #[error("the {0} segment has zero length")]
    ZeroLength(&'static str),
    /// A direction argument is zero, or parallel to a direction it must not be parallel to.
    #[error("invalid direction for {0}: zero or parallel to the segment/axis it must cross")]
    BadDirection(&'static str),
    /// A joint-limit range is non-finite or has `min > max`.
    #[error("joint limits of the {joint} joint: {axis} range must be finite with min <= max")]
    InvalidLimits {
        /// `"root"`, `"mid"` or `"end"`.
        joint: &'static str,
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
    },
    /// The soft-reach start ratio must be in (0, 1).
    #[error("soft reach start ratio must be in (0, 1), got {0}")]
    InvalidSoftReach(f64),
    /// A site is farther than 1e3 × the limb length from the end joint (or not finite).
    #[error("site is too far from the end joint")]
    BadSite,
    /// An aim or direction goal needs the end joint itself as the position target.
    #[error("an aim or direction goal requires Target::End")]
    AimNeedsEndTarget,
}
