//! Errors of the curve builders and the input checks they share.

/// Errors from building or querying curves. Every variant carries the offending numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CurveError {
    /// Fewer control points or keys than the curve needs.
    #[error("{what}: {got} given, at least {min} needed")]
    TooFewPoints {
        /// Which input ("control points", "velocity keys", ...).
        what: &'static str,
        /// How many were given.
        got: usize,
        /// The minimum.
        min: usize,
    },
    /// Times and values given in separate lists have different lengths.
    #[error("{times} key times but {values} key values")]
    LengthsDiffer {
        /// Number of key times.
        times: usize,
        /// Number of key values.
        values: usize,
    },
    /// A NaN or infinite number in the input.
    #[error("{what} {index} is not finite ({value})")]
    NonFinite {
        /// Which input ("control point", "key time", "tension", ...).
        what: &'static str,
        /// Index of the offending entry (0 for scalars).
        index: usize,
        /// The offending number (one component for vectors).
        value: f64,
    },
    /// Tension outside `[-1, 1]` (τ = 0 is Catmull–Rom, τ = 1 gives zero tangents).
    #[error("tension {tension} outside [-1, 1]")]
    TensionOutOfRange {
        /// The given tension.
        tension: f64,
    },
    /// Key times must strictly increase.
    #[error("key time {index} ({time} s) is not after the previous key ({previous} s)")]
    TimesNotIncreasing {
        /// Index of the key that is not after its predecessor.
        index: usize,
        /// Time of the previous key, seconds.
        previous: f64,
        /// Time of this key, seconds.
        time: f64,
    },
    /// A velocity key below zero: the body would run backwards along its path.
    #[error("velocity key {index} at {time} s is negative ({velocity} m/s)")]
    NegativeVelocity {
        /// Index of the key.
        index: usize,
        /// Its time, seconds.
        time: f64,
        /// Its velocity, m/s.
        velocity: f64,
    },
    /// A distance key below its predecessor: the body would run backwards along its path.
    #[error("distance key {index} ({distance} m) is below the previous key ({previous} m)")]
    DistanceDecreasing {
        /// Index of the key.
        index: usize,
        /// Distance of the previous key, metres.
        previous: f64,
        /// Distance of this key, metres.
        distance: f64,
    },
    /// The kinetic curve's distance over the time span is not the path's arc length.
    #[error(
        "velocity/distance curve covers {curve_distance} m but the path is {path_length} m long \
         (tolerance {tolerance} m)"
    )]
    LengthMismatch {
        /// Arc length of the position curve, metres.
        path_length: f64,
        /// Distance the kinetic curve travels over the span, metres.
        curve_distance: f64,
        /// The allowed difference, metres.
        tolerance: f64,
    },
    /// The kinetic curve's keys do not cover the time span it is used for.
    #[error(
        "curve keys cover [{curve_start}, {curve_end}] s but it is used over \
         [{needed_start}, {needed_end}] s"
    )]
    NotCovered {
        /// Start of the span the curve is used for, seconds.
        needed_start: f64,
        /// End of that span, seconds.
        needed_end: f64,
        /// First key time, seconds.
        curve_start: f64,
        /// Last key time, seconds.
        curve_end: f64,
    },
    /// A time span whose end is not after its start.
    #[error("time span [{start}, {end}] s is empty or reversed")]
    EmptySpan {
        /// Start, seconds.
        start: f64,
        /// End, seconds.
        end: f64,
    },
    /// An accuracy tolerance that is not a positive finite number.
    #[error("tolerance {tolerance} must be positive and finite")]
    BadTolerance {
        /// The given tolerance.
        tolerance: f64,
    },
    /// A negative distance for a velocity profile.
    #[error("distance {distance} m is negative")]
    NegativeDistance {
        /// The given distance, metres.
        distance: f64,
    },
    /// Ease-in/ease-out durations negative or longer together than the window.
    #[error("ease-in {ease_in} s and ease-out {ease_out} s must be ≥ 0 and fit in {duration} s")]
    BadEase {
        /// Acceleration time, seconds.
        ease_in: f64,
        /// Deceleration time, seconds.
        ease_out: f64,
        /// Length of the window, seconds.
        duration: f64,
    },
}

/// Checks that `value` is finite, naming it in the error.
pub(crate) fn check_finite(what: &'static str, index: usize, value: f64) -> Result<(), CurveError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(CurveError::NonFinite { what, index, value })
    }
}

/// Checks that `times` are finite and strictly increasing.
pub(crate) fn check_times(times: &[f64]) -> Result<(), CurveError> {
    for (i, &t) in times.iter().enumerate() {
        check_finite("key time", i, t)?;
        if i > 0 && t <= times[i - 1] {
            return Err(CurveError::TimesNotIncreasing {
                index: i,
                previous: times[i - 1],
                time: t,
            });
        }
    }
    Ok(())
}
