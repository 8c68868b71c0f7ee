//! Speed changes within a walk: velocity keys (`<speed t="4" velocity="0.8"/>`).
//!
//! Each key starts a new steady stretch at its velocity, with the paper's laws giving that
//! stretch's step length, step frequency and double-support time. The plan
//! ([`super::WalkPlan::with_speed_keys`]) joins the stretches by a transition of two steps
//! beginning at the first heel strike at or after the key's time.

use super::params::GaitParams;

/// One velocity key of a walk, resolved at load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedKey {
    /// Scene time from which the change starts, s (the transition begins at the first heel
    /// strike at or after it).
    pub t: f64,
    /// The new mean forward speed, m/s.
    pub velocity: f64,
    /// The walk's parameters at that speed (the laws applied to the `<walk>` with its
    /// velocity replaced by the key's; no start or stop of its own).
    pub params: GaitParams,
}
