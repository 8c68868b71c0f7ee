//! The walk: high-level locomotion from a few parameters (paper §4.2).
//!
//! [`params`] resolves the `<walk>` attributes with the timing laws; [`plan`] turns them
//! into footsteps, foot roll, swing paths (Cardinal splines timed by ease-in/ease-out
//! velocity curves) and the pelvis with the gait determinants; [`transition`] lays out the
//! footsteps of a start from standing and of a stop.
pub mod params;
pub mod plan;
pub mod route;
pub mod speed;
pub mod transition;
pub mod turn;

pub use params::{GaitError, GaitParams, WalkAttributes};
pub use speed::SpeedKey;
pub use turn::{TurnKey, MAX_TURN_DEG, MIN_TURN_DEG};

/// Resolves a `<walk>` for a figure `body_height` metres tall: the laws
/// ([`GaitParams::resolve`]), then the footstep timeline of a start and a stop
/// ([`transition::Timeline::check`]).
pub fn resolve(attrs: &WalkAttributes, body_height: f64) -> Result<GaitParams, GaitError> {
    let p = GaitParams::resolve(attrs, body_height)?;
    transition::Timeline::check(&p)?;
    Ok(p)
}
pub use plan::{Contact, FootTarget, PelvisTarget, PlanError, WalkPlan, WalkSample};
