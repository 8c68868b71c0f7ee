//! Starting from standing and coming to a stop: the footstep sequence around the steady
//! walk.
//!
//! Steps are numbered by their heel strikes: step `j` is the heel strike at
//! `origin + j × t_step`, the left foot for even `j`, the right for odd `j`, so step `j` of
//! a side is its gait cycle `k = j div 2`. Steady walking places every step one step length
//! ahead of the previous one. A standing start and a stop replace a few steps by shorter
//! ones, keeping the cadence (gait initiation and termination studies find the step time
//! nearly unchanged while the step length ramps: Brenière and Do 1986; Jaeger and
//! Vanitchatchavan 1992):
//!
//! * **start**: both feet stand side by side (steps −2 and −1) until `start-at`; the pelvis
//!   then shifts forward and onto the right foot, the left heel rises and the left foot
//!   swings to a first step of [`START_STEPS`]`[0]` × the step length, the right follows
//!   with [`START_STEPS`]`[1]`, and from then on the walk is steady;
//! * **stop**: from the first heel strike at or after `stop-at` the next steps shorten by
//!   [`STOP_STEPS`], the last ("closing") step sets the trailing foot down beside the other,
//!   and the figure stands still.
//!
//! The pelvis's forward travel is a distance curve (the paper's double interpolant: a
//! Fritsch–Carlson monotone cubic through the pelvis positions at the heel strikes), so it
//! speeds up and slows down smoothly and never moves backwards.

use super::params::{GaitError, GaitParams};

/// Lengths of the first steps after standing, as fractions of the steady step length.
pub const START_STEPS: [f64; 2] = [0.55, 0.85];

/// Lengths of the stopping steps, as fractions of the steady step length; the last one is
/// the closing step (0: the foot lands beside the other).
pub const STOP_STEPS: [f64; 3] = [0.7, 0.35, 0.0];

/// Time from `start-at` to the first toe off, as a fraction of the stance time: the weight
/// shifts onto the stance foot and the swing heel rises before the foot leaves the ground.
pub const START_LEAD: f64 = 0.5;

/// How long the pelvis takes to settle over both feet after the closing heel strike, as a
/// fraction of the cycle.
pub const SETTLE: f64 = 0.5;

/// The footstep timeline of a walk. Times are scene seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeline {
    /// Time of step 0, the first steady-pattern left heel strike, s.
    pub origin: f64,
    /// Step time, s.
    pub t_step: f64,
    /// Standing start: when the figure starts to move, s.
    pub start_at: Option<f64>,
    /// Stop: the first shortened step `j_s`; the closing step is `j_s + 2`.
    pub stop_step: Option<i64>,
}

/// Time of step 0 after a standing start at `start_at` (s): the left foot toes off
/// `START_LEAD × t_stance` after `start-at` and swings for `t_swing` to its first heel
/// strike.
fn origin_after_standing(p: &GaitParams, start_at: f64) -> f64 {
    start_at + START_LEAD * p.t_stance + p.t_swing
}

fn smootherstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (u * (6.0 * u - 15.0) + 10.0)
}

impl Timeline {
    /// The timeline for resolved walk parameters: `start_at` (s) when the walk starts from
    /// standing, `stop_at` (s) when it comes to a stop. The caller has checked that the
    /// stop leaves room for the start ([`Timeline::earliest_stop`]).
    pub fn new(p: &GaitParams, start_at: Option<f64>, stop_at: Option<f64>) -> Timeline {
        let origin = match start_at {
            Some(s) => origin_after_standing(p, s),
            None => 0.0,
        };
        let stop_step = stop_at.map(|s| {
            // The slowing starts at the first heel strike at or after `stop-at`: step
            // `j_s − 1`; step `j_s` is the first shortened one.
            ((s - origin) / p.t_step).ceil() as i64 + 1
        });
        Timeline {
            origin,
            t_step: p.t_step,
            start_at,
            stop_step,
        }
    }

    /// The earliest `stop-at` (exclusive) a standing start allows, s: the start's two short
    /// steps must be taken before the stop's first.
    pub fn earliest_stop(p: &GaitParams, start_at: f64) -> f64 {
        origin_after_standing(p, start_at) + p.t_step
    }

    /// Checks that the walk's stop leaves room for its start (the one constraint between
    /// `start-at` and `stop-at`).
    pub fn check(p: &GaitParams) -> Result<(), GaitError> {
        if let (Some(start_at), Some(stop_at)) = (p.start_at, p.stop_at) {
            let earliest = Timeline::earliest_stop(p, start_at);
            if stop_at <= earliest {
                return Err(GaitError::StopTooEarly {
                    stop_at,
                    start_at,
                    earliest,
                    t_step: p.t_step,
                });
            }
        }
        Ok(())
    }

    /// Heel-strike time of step `j`, s.
    pub fn step_time(&self, j: i64) -> f64 {
        self.origin + j as f64 * self.t_step
    }

    /// The closing step, when the walk stops.
    pub fn closing_step(&self) -> Option<i64> {
        self.stop_step.map(|j| j + STOP_STEPS.len() as i64 - 1)
    }

    /// Whether step `j` is one of the two standing positions before a start.
    pub fn is_standing(&self, j: i64) -> bool {
        self.start_at.is_some() && j < 0
    }

    /// Length of step `j` (from the previous step's position) as a fraction of the steady
    /// step length. Standing positions have 0.
    pub fn step_fraction(&self, j: i64) -> f64 {
        if self.is_standing(j) {
            return 0.0;
        }
        if let Some(js) = self.stop_step {
            if j >= js {
                let i = ((j - js) as usize).min(STOP_STEPS.len() - 1);
                return STOP_STEPS[i];
            }
        }
        if self.start_at.is_some() && (j as usize) < START_STEPS.len() {
            return START_STEPS[j as usize];
        }
        1.0
    }

    /// How much of the gait's rhythmic motion is present at `t` (0 standing, 1 walking):
    /// scales the pelvic rotation, list and lateral displacement, the arm swing and the
    /// stance-knee flexion. Smooth (C²).
    pub fn activity(&self, t: f64) -> f64 {
        let mut a = 1.0;
        if let Some(s) = self.start_at {
            // Up over the first step of each foot.
            a *= smootherstep((t - s) / (self.step_time(1) - s));
        }
        if let (Some(js), Some(jc)) = (self.stop_step, self.closing_step()) {
            let from = self.step_time(js - 1);
            let to = self.step_time(jc) + 0.5 * self.t_step;
            a *= 1.0 - smootherstep((t - from) / (to - from));
        }
        a
    }

    /// Whether the walk has any transition.
    pub fn is_steady(&self) -> bool {
        self.start_at.is_none() && self.stop_step.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::WalkAttributes;

    fn params() -> GaitParams {
        GaitParams::resolve(&WalkAttributes::default(), 1.75).unwrap()
    }

    #[test]
    fn steps_ramp_up_and_down() {
        let p = params();
        let tl = Timeline::new(&p, Some(0.5), Some(6.0));
        assert!(tl.is_standing(-1) && tl.is_standing(-2) && !tl.is_standing(0));
        assert_eq!(tl.step_fraction(0), START_STEPS[0]);
        assert_eq!(tl.step_fraction(1), START_STEPS[1]);
        assert_eq!(tl.step_fraction(2), 1.0);
        let js = tl.stop_step.unwrap();
        // The slowing starts at the first heel strike at or after stop-at.
        assert!(tl.step_time(js - 1) >= 6.0 && tl.step_time(js - 2) < 6.0);
        assert_eq!(tl.step_fraction(js), STOP_STEPS[0]);
        assert_eq!(tl.step_fraction(tl.closing_step().unwrap()), 0.0);
        // The first toe off comes START_LEAD of a stance after start-at.
        let toe_off = tl.step_time(-2) + p.t_stance;
        assert!((toe_off - 0.5 - START_LEAD * p.t_stance).abs() < 1e-12);
    }

    #[test]
    fn activity_goes_from_rest_to_walking_and_back() {
        let p = params();
        let tl = Timeline::new(&p, Some(1.0), Some(7.0));
        assert_eq!(tl.activity(0.5), 0.0);
        assert_eq!(tl.activity(1.0), 0.0);
        assert_eq!(tl.activity(4.0), 1.0);
        assert_eq!(tl.activity(20.0), 0.0);
        let mut prev = 0.0;
        for i in 0..400 {
            let t = 1.0 + i as f64 * 0.01;
            let a = tl.activity(t);
            assert!(a >= prev - 1e-12 || t > 6.9, "t {t}");
            prev = a;
        }
        let steady = Timeline::new(&p, None, None);
        assert!(steady.is_steady());
        assert_eq!(steady.activity(-3.0), 1.0);
    }
}
