//! Turning on the spot: `<turn t="6" angle="180"/>` while the figure stands.
//!
//! A step turn: the figure turns in place by stepping, the planted foot fixed while the
//! other lifts, turns about the figure's vertical axis (the midpoint between its standing
//! feet) and sets down; the feet take turns, and the last two steps set both feet parallel
//! at the new heading. Each step turns a foot by at most [`MAX_STEP_TURN_DEG`] beyond the
//! other (180° in 4 steps). The plan ([`super::WalkPlan::with_turns`]) lays the steps out;
//! everything after a turn — the rest of the standing, a walk that starts later — is the
//! same motion turned about that axis.

/// One turn on the spot, resolved at load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnKey {
    /// Scene time when the first step starts, s.
    pub t: f64,
    /// The turn about the vertical, radians; positive turns the figure's front to its left
    /// (counter-clockwise seen from above).
    pub angle: f64,
}

/// Largest turn of one `<turn>`, degrees either way (a longer turn is two keys).
pub const MAX_TURN_DEG: f64 = 180.0;

/// Smallest turn of one `<turn>`, degrees: below it a turn is a shuffle, not a step.
pub const MIN_TURN_DEG: f64 = 5.0;

/// Most a stepping foot turns beyond the planted one in one step, degrees: hip rotation
/// shares it between the legs (each within its ~±40° range).
pub const MAX_STEP_TURN_DEG: f64 = 60.0;

/// Steps of a turn by `angle` radians: enough that no step turns a foot more than
/// [`MAX_STEP_TURN_DEG`] beyond the other, and at least two (both feet end parallel).
pub fn turn_steps(angle: f64) -> usize {
    let per = MAX_STEP_TURN_DEG.to_radians();
    ((angle.abs() / per - 1e-9).ceil() as usize + 1).max(2)
}

/// The heading of the stepping foot after step `n` of `steps` of a turn by `angle`, as a
/// fraction of the turn: the steps share it evenly and the last two end parallel.
pub fn step_fraction(n: usize, steps: usize) -> f64 {
    ((n + 1) as f64 / (steps - 1) as f64).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_half_turn_takes_four_steps_and_small_turns_two() {
        assert_eq!(turn_steps(std::f64::consts::PI), 4);
        assert_eq!(turn_steps(-std::f64::consts::PI), 4);
        assert_eq!(turn_steps(90f64.to_radians()), 3);
        assert_eq!(turn_steps(30f64.to_radians()), 2);
        assert_eq!(turn_steps(60f64.to_radians()), 2);
        for steps in 2..6 {
            assert_eq!(step_fraction(steps - 1, steps), 1.0);
            assert_eq!(step_fraction(steps - 2, steps), 1.0);
        }
        assert!((step_fraction(0, 4) - 1.0 / 3.0).abs() < 1e-12);
    }
}
