//! Low-level motion-control curves (Memişoğlu et al., §4.1).
//!
//! * [`CardinalSpline`]: a uniform-parameter Cardinal spline for paths (parameter `u` in
//!   `[0, n − 1]`, one unit per segment), with arc length and its inverse through
//!   [`ArcLengthTable`].
//! * [`TimedCardinal`]: a Cardinal spline over non-uniform key times (seconds), used for
//!   keyframes.
//! * [`VelocityCurve`] / [`DistanceCurve`] and [`DoubleInterpolant`]: the double interpolant of
//!   Steketee and Badler (1985): a 3-D position curve plus a kinetic curve that says how far
//!   along it the body is at each time.
//! * [`fit_velocity`]: the velocity curve that carries a body along an arc-length table
//!   through its control points at given times.
//! * [`KeyframeTrack`]: per-axis Euler keyframes (radians) to a [`glam::DQuat`] in the
//!   project's YXZ convention.
//!
//! All numbers are `f64`; lengths in metres, times in seconds, angles in radians. Nothing here
//! uses `mul_add` or fast-math, so results are bit-reproducible across machines.

mod arclength;
mod cardinal;
mod error;
mod fit;
mod keyframe;
mod motion;
mod point;

pub use error::CurveError;

pub use arclength::{ArcLengthTable, DEFAULT_ARC_TOLERANCE, TABLE_SUBDIVISIONS};
pub use cardinal::{CardinalSpline, TimedCardinal};
pub use fit::fit_velocity;
pub use keyframe::{EulerKey, KeyframeTrack};
pub use motion::{
    length_tolerance, DistanceCurve, DoubleInterpolant, SpeedProfile, TimeSpan, VelocityCurve,
};
pub use point::SplinePoint;
