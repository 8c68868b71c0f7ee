//! The control-point types splines are built over.

use std::fmt::Debug;
use std::ops::{Add, Mul, Sub};

use glam::{DVec2, DVec3};

/// A control-point type for splines: `f64`, [`DVec2`] or [`DVec3`] (a vector space with a
/// Euclidean norm).
pub trait SplinePoint:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Send
    + Sync
    + 'static
{
    /// The origin.
    const ZERO: Self;
    /// Euclidean length (absolute value for `f64`).
    fn norm(self) -> f64;
    /// The first component that is NaN or infinite, if any.
    fn non_finite_component(self) -> Option<f64>;
}

impl SplinePoint for f64 {
    const ZERO: Self = 0.0;
    fn norm(self) -> f64 {
        self.abs()
    }
    fn non_finite_component(self) -> Option<f64> {
        (!self.is_finite()).then_some(self)
    }
}

impl SplinePoint for DVec2 {
    const ZERO: Self = DVec2::ZERO;
    fn norm(self) -> f64 {
        self.length()
    }
    fn non_finite_component(self) -> Option<f64> {
        self.to_array().into_iter().find(|c| !c.is_finite())
    }
}

impl SplinePoint for DVec3 {
    const ZERO: Self = DVec3::ZERO;
    fn norm(self) -> f64 {
        self.length()
    }
    fn non_finite_component(self) -> Option<f64> {
        self.to_array().into_iter().find(|c| !c.is_finite())
    }
}
