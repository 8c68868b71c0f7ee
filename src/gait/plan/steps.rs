//! Footsteps: where each foot is planted and when, as step indices, cycles and phases.
//!
//! Step `j` is the heel strike at `origin + j × t_step` ([`Timeline::step_time`]), the left
//! foot for even `j`, the right for odd; cycle `k` of a side is its step `2k` (left) or
//! `2k + 1` (right). In steady walking the plant of step `j` is `j` step lengths ahead of
//! step 0; a standing start and a stop replace a few plants by the standing positions and
//! the shortened steps of the [`Timeline`]. World space, metres; times in seconds.

use glam::DVec3;

use super::WalkPlan;
use crate::gait::transition::{Timeline, START_STEPS};
use crate::skeleton::Side;

/// Step width between the two feet's centre lines, m per m of body height.
const STEP_WIDTH: f64 = 0.11 / 1.75;
/// At heel strike the leading ankle is this fraction of the step ahead of its hip.
pub(super) const PLANT_LEAD: f64 = 0.42;

/// Sideways position of each foot's centre line (`x`, m; left positive), by
/// [`Side::index`], for a figure `body_height` metres tall.
pub(super) fn foot_x(body_height: f64) -> [f64; 2] {
    let h = body_height;
    [0.5 * STEP_WIDTH * h, -0.5 * STEP_WIDTH * h]
}

/// Where a foot is at an instant: in stance on the plant of cycle `k`, `tau` seconds after
/// its heel strike (negative for a standing position before its virtual heel strike), or
/// `since` seconds into the swing that leaves the plant of cycle `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Phase {
    Stance { k: i64, tau: f64 },
    Swing { k: i64, since: f64 },
}

impl WalkPlan {
    /// Places the steady pattern's step 0 (`plant_z0`) and, after a standing start, the
    /// forward shift of the steady steps (`offset`). Needs the leg geometry only.
    pub(super) fn place_steps(&mut self) {
        let params = self.params;
        let root_rest = self.root_rest;
        // At heel strike the leading ankle is ~42 % of a step ahead of its hip (a thigh
        // ~20° forward of vertical with the knee straight), the trailing one ~58 % behind:
        // real walkers reach further forward than back.
        self.plant_z0 =
            self.legs[0].hip_from_root.z + root_rest.z + PLANT_LEAD * params.step_length;
        if self.timeline.start_at.is_some() {
            // After the short starting steps the steady pattern continues from where they
            // ended: step j ≥ n sits at z_stand + L (Σ fractions + j − n + 1).
            let n = START_STEPS.len();
            let sum: f64 = START_STEPS.iter().sum();
            self.offset =
                self.stand_z() + params.step_length * (sum - (n as f64 - 1.0)) - self.plant_z0;
        }
    }
    /// Forward position of the ankles when standing still before a start, m.
    pub(super) fn stand_z(&self) -> f64 {
        0.5 * (self.legs[0].ankle_rest.z + self.legs[1].ankle_rest.z)
    }

    /// The timeline, when the walk has transitions and they are in force.
    pub(super) fn tl(&self) -> Option<&Timeline> {
        self.transient.as_ref().map(|_| &self.timeline)
    }

    /// Global step index of cycle `k` of `side`.
    fn step_index(side: Side, k: i64) -> i64 {
        2 * k + i64::from(side == Side::Right)
    }

    /// Whether the plant of cycle `k` of `side` is a standing position before a start.
    pub(super) fn is_standing(&self, side: Side, k: i64) -> bool {
        self.tl()
            .is_some_and(|tl| tl.is_standing(Self::step_index(side, k)))
    }

    /// The last cycle of `side` when the walk stops: its plant is where the foot stays.
    pub(super) fn final_cycle(&self, side: Side) -> Option<i64> {
        let jc = self.tl()?.closing_step()?;
        let r = i64::from(side == Side::Right);
        // The closing step is the side's own, or the other foot's, set beside this one.
        let j = if (jc - r).rem_euclid(2) == 0 {
            jc
        } else {
            jc - 1
        };
        Some((j - r).div_euclid(2))
    }

    pub(super) fn is_final(&self, side: Side, k: i64) -> bool {
        self.final_cycle(side) == Some(k)
    }

    /// Forward position of the ankle of step `j` with the foot flat, m.
    pub(super) fn plant_z(&self, j: i64) -> f64 {
        let l = self.params.step_length;
        if let Some(tl) = self.tl() {
            if tl.is_standing(j) {
                let side = if j.rem_euclid(2) == 0 { 0 } else { 1 };
                return self.legs[side].ankle_rest.z;
            }
            if let Some(jc) = tl.closing_step() {
                if j > jc {
                    return self.plant_z(jc);
                }
            }
            if let Some(js) = tl.stop_step {
                if j >= js {
                    let sum: f64 = (js..=j).map(|i| tl.step_fraction(i)).sum();
                    return self.plant_z(js - 1) + l * sum;
                }
            }
            if tl.start_at.is_some() && (j as usize) < START_STEPS.len() {
                let sum: f64 = (0..=j).map(|i| tl.step_fraction(i)).sum();
                return self.stand_z() + l * sum;
            }
        }
        j as f64 * l + self.plant_z0 + self.offset
    }

    /// Time of the heel strike of cycle 0 of `side` (s): the left at the origin, the
    /// right half a cycle later.
    pub fn first_heel_strike(&self, side: Side) -> f64 {
        match side {
            Side::Left => self.timeline.origin,
            Side::Right => self.timeline.origin + 0.5 * self.params.t_cycle,
        }
    }

    /// The foot's phase at `t`, with the standing positions of a start and the final plants
    /// of a stop.
    pub(super) fn phase(&self, side: Side, t: f64) -> Phase {
        let p = &self.params;
        let (k, tau) = self.cycle_of(side, t);
        if k < -1 && self.is_standing(side, k) {
            // Before its first swing the foot stands on its standing position (cycle −1).
            let hs = self.first_heel_strike(side) - p.t_cycle;
            return Phase::Stance { k: -1, tau: t - hs };
        }
        if let Some(kf) = self.final_cycle(side) {
            if k >= kf {
                let hs = self.first_heel_strike(side) + kf as f64 * p.t_cycle;
                return Phase::Stance { k: kf, tau: t - hs };
            }
        }
        if tau < p.t_stance {
            Phase::Stance { k, tau }
        } else {
            Phase::Swing {
                k,
                since: tau - p.t_stance,
            }
        }
    }

    /// Cycle index and time since that cycle's heel strike for `side` at time `t`, in the
    /// steady pattern (see [`WalkPlan::phase`] for the transitions' standing positions).
    fn cycle_of(&self, side: Side, t: f64) -> (i64, f64) {
        let t_rel = t - self.first_heel_strike(side);
        let k = (t_rel / self.params.t_cycle).floor();
        (k as i64, t_rel - k * self.params.t_cycle)
    }

    /// Ankle position when the foot of `side` is planted flat in cycle `k` (world, m).
    pub(super) fn plant(&self, side: Side, k: i64) -> DVec3 {
        DVec3::new(
            self.foot_x[side.index()],
            self.legs[side.index()].ankle_rest.y,
            self.plant_z(Self::step_index(side, k)),
        )
    }

    /// The planted cycles of `side` whose stance overlaps `[t_a, t_b]` (s): each as the
    /// cycle's heel-strike time (`−∞` for a standing position held from before the clip) and a
    /// time at which the foot is flat on that plant.
    pub fn plants_between(&self, side: Side, t_a: f64, t_b: f64) -> Vec<(f64, f64)> {
        let p = &self.params;
        let first = self.first_heel_strike(side);
        let mut k0 = ((t_a - p.t_stance - first) / p.t_cycle).floor() as i64;
        let mut k1 = ((t_b - first) / p.t_cycle).floor() as i64;
        if self.is_standing(side, -1) {
            k0 = k0.max(-1);
        }
        if let Some(kf) = self.final_cycle(side) {
            k1 = k1.min(kf);
        }
        let mut out = Vec::new();
        for k in k0..=k1 {
            let t_hs = first + k as f64 * p.t_cycle;
            let from = if self.is_standing(side, k) {
                f64::NEG_INFINITY
            } else {
                t_hs
            };
            let to = if self.is_final(side, k) {
                f64::INFINITY
            } else {
                t_hs + p.t_stance
            };
            if to < t_a || from > t_b {
                continue;
            }
            out.push((from, t_hs + 0.4 * p.t_stance));
        }
        out
    }
}
