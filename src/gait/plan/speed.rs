//! Speed changes: a walk made of steady stretches, each the steady pattern of its own speed
//! (its own [`WalkPlan`] without speed changes, shifted in time, distance and step index),
//! joined by transitions of two steps.
//!
//! A change from speed A to speed B keyed at `t` begins at A's first heel strike at or after
//! `t`, step `j0`. Steps `j0 + 1` and `j0 + 2 = J` take a third and two thirds of the way from
//! A's step time and step length to B's; from step `J` on the footsteps are B's, so B's
//! pattern is placed (shifted) to put its step of `J`'s parity at `J`'s heel strike and
//! plant. In the window from the heel strike `j0 − 1` to the heel strike `J + 2`:
//! * the gait phase (steps, step `j` at its heel strike) is a monotone C¹ curve through the
//!   heel strikes, and each pattern is evaluated at its own time of that phase;
//! * each foot follows one pattern for a whole cycle, from mid-stance (flat, 0.45 step after
//!   its heel strike) to the next mid-stance: A's up to the cycle leaving plant `j0 − 1`, B's
//!   from `j0` on. A stance is moved rigidly onto its plant; a swing's forward shift blends
//!   from its start plant's to its end plant's by the swing's own progress (smootherstep), so
//!   it leaves and lands exactly on the plants. The foot changes pattern while it is flat,
//!   where both give the same target;
//! * the pelvis's forward travel is a monotone C¹ distance curve (Fritsch–Carlson) through its
//!   positions at the heel strikes (the leading ankle `PLANT_LEAD` of the step ahead of its
//!   hip, as in the steady walk), which is A's straight line up to `j0` and B's from `J + 2`;
//! * the pelvis's height, sway, rotation and list are A's and B's at the same phase,
//!   cross-faded (smootherstep in the phase) from the heel strike `j0` to `J + 1`.
//!
//! Outside the windows the walk is one stretch's steady pattern: the laws hold exactly.
//! Times in scene seconds, lengths in metres, world space as in [`super`].

use glam::DVec3;

use super::routed::PathFoot;
use super::steps::{Phase, PLANT_LEAD};
use super::{smoothstep, FootTarget, PelvisTarget, PlanError, WalkPlan, WalkSample};
use crate::curves::DistanceCurve;
use crate::gait::{GaitParams, SpeedKey};
use crate::ik::LimbSolution;
use crate::skeleton::{Side, Skeleton};

/// Fractions of the way from the old to the new speed's step time, length and double
/// support of the two steps of a change.
pub const CHANGE_FRACTIONS: [f64; 2] = [1.0 / 3.0, 2.0 / 3.0];

/// Where in its stance a foot passes from the old pattern to the new, in steps after its
/// heel strike: 0.45 step is 34–39 % of the stance at any speed the laws allow, with the
/// foot flat (19–55 %), so the switch moves nothing.
const FOOT_SWITCH: f64 = 0.45;

/// One steady stretch: its pattern and where it sits in the walk.
#[derive(Debug, Clone)]
pub(super) struct Segment {
    /// The stretch's own walk (steady at its speed; the first keeps the walk's standing
    /// start, the last its stop).
    pub(super) plan: WalkPlan,
    /// Scene time = the plan's time + `tau`, s.
    tau: f64,
    /// World forward position = the plan's + `delta`, m.
    delta: f64,
    /// Walk step index = the plan's step index + `iota` (even: step parity is the side).
    iota: i64,
}

impl Segment {
    fn step_time(&self, j: i64) -> f64 {
        self.tau + self.plan.timeline.step_time(j - self.iota)
    }

    fn plant_z(&self, j: i64) -> f64 {
        self.delta + self.plan.plant_z(j - self.iota)
    }

    /// The plan's time at walk phase `phi` (in steps), s.
    fn local_time(&self, phi: f64) -> f64 {
        self.plan.timeline.origin + (phi - self.iota as f64) * self.plan.params.t_step
    }

    fn pelvis(&self, t: f64) -> PelvisTarget {
        let mut q = self.plan.pelvis(t - self.tau);
        q.position.z += self.delta;
        q
    }
}

/// One footstep of a change window.
#[derive(Debug, Clone, Copy)]
struct StepRec {
    /// Walk step index (even: left).
    j: i64,
    /// Heel strike, s.
    t: f64,
    /// Forward position of the ankle, foot flat, m.
    z: f64,
}

/// A change between segments `seg` and `seg + 1`.
#[derive(Debug, Clone)]
struct Change {
    seg: usize,
    j0: i64,
    /// Window, s: from the heel strike `j0 − 1` to the heel strike `J + 2`.
    from: f64,
    to: f64,
    /// Footsteps `j0 − 4 ..= J + 4`.
    steps: Vec<StepRec>,
    /// The pelvis's forward position (world z of the root), m.
    travel: DistanceCurve,
    /// Walk phase in steps (step `j` at its heel strike).
    phase: DistanceCurve,
    /// How much lower the pelvis rides in the middle of the change, m.
    dip: f64,
}

impl Change {
    fn j_new(&self) -> i64 {
        self.j0 + 2
    }

    /// Weight of the new segment's pelvis at phase `phi` (0 → 1 from `j0` to `J + 1`).
    fn weight(&self, phi: f64) -> f64 {
        let u = ((phi - self.j0 as f64) / (self.j_new() + 1 - self.j0) as f64).clamp(0.0, 1.0);
        u * u * u * (u * (6.0 * u - 15.0) + 10.0)
    }

    fn step(&self, j: i64) -> &StepRec {
        let i = (j - self.steps[0].j).clamp(0, self.steps.len() as i64 - 1) as usize;
        &self.steps[i]
    }
}

/// A steady stretch of a walk: the span where the walk is the steady pattern of `params`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyStretch {
    /// Start, scene s (`−∞` when steady from the beginning).
    pub from: f64,
    /// End, scene s (`+∞` when steady to the end).
    pub to: f64,
    /// The stretch's parameters (velocity, step length, frequency by the laws).
    pub params: GaitParams,
}

/// The walk's speed changes.
#[derive(Debug, Clone)]
pub(super) struct SpeedPlan {
    segs: Vec<Segment>,
    changes: Vec<Change>,
}

fn lerp(a: f64, b: f64, u: f64) -> f64 {
    a + (b - a) * u
}

/// The pelvis height through a change from `ya` to `yb` (m, the two patterns at the same
/// phase) at weight `w`: the cross-fade, pulled in the middle of the change towards the
/// lower of the two (a smooth minimum within 1 mm). The steps of a change are between the
/// two patterns' lengths, and the pattern of the longer steps rides lower: the higher one
/// would stretch the legs past their reach.
fn height(ya: f64, yb: f64, w: f64) -> f64 {
    let k = 0.001;
    let low = 0.5 * (ya + yb - ((ya - yb).powi(2) + k * k).sqrt());
    lerp(lerp(ya, yb, w), low, bump(w))
}

/// 0 at `w` = 0 and 1, 1 at ½, C¹.
fn bump(w: f64) -> f64 {
    16.0 * w * w * (1.0 - w) * (1.0 - w)
}

/// How much lower the pelvis rides in the middle of a change, m per m of step length
/// change: the swing legs then reach their landing points without pressing into their reach
/// limit (measured: the knee's per-frame velocity jump stays at the steady walks').
const CHANGE_DIP: f64 = 0.03;

enum At<'a> {
    Seg(&'a Segment),
    Change(&'a Change),
}

impl SpeedPlan {
    /// Builds the segments and changes for `keys` (in increasing time, each in range; the
    /// timing against the start, the stop and each other is checked here).
    pub(super) fn new(
        skeleton: &Skeleton,
        params: GaitParams,
        keys: &[SpeedKey],
    ) -> Result<SpeedPlan, PlanError> {
        let first = GaitParams {
            stop_at: None,
            ..params
        };
        let mut segs = vec![Segment {
            plan: WalkPlan::new(skeleton, first)?,
            tau: 0.0,
            delta: 0.0,
            iota: 0,
        }];
        let mut changes: Vec<Change> = Vec::new();
        for (i, key) in keys.iter().enumerate() {
            let a = &segs[segs.len() - 1];
            let pa = a.plan.params;
            let lower = match changes.last() {
                Some(c) => c.to,
                None => a.plan.steady_span().0 + a.tau,
            };
            // The first heel strike at or after the key.
            let mut j0 =
                ((key.t - a.tau - a.plan.timeline.origin) / pa.t_step).ceil() as i64 + a.iota;
            while a.step_time(j0) < key.t {
                j0 += 1;
            }
            while a.step_time(j0 - 1) >= key.t {
                j0 -= 1;
            }
            if a.step_time(j0 - 1) < lower {
                let mut jl = j0;
                while a.step_time(jl) < lower {
                    jl += 1;
                }
                let what = if changes.is_empty() {
                    "the standing start's steps"
                } else {
                    "the previous speed change's steps"
                };
                return Err(PlanError::Speed {
                    index: i,
                    earliest_stop: None,
                    message: format!(
                        "<speed> t = {} s is too early: {what} last until {:.4} s; valid: t > {:.4} s",
                        key.t,
                        lower,
                        a.step_time(jl)
                    ),
                });
            }
            let pb = GaitParams {
                stop_at: None,
                start_at: None,
                ..key.params
            };
            let [s1, s2] = CHANGE_FRACTIONS;
            let (t0, z0) = (a.step_time(j0), a.plant_z(j0));
            let t1 = t0 + lerp(pa.t_step, pb.t_step, s1);
            let z1 = z0 + lerp(pa.step_length, pb.step_length, s1);
            let tj = t1 + lerp(pa.t_step, pb.t_step, s2);
            let zj = z1 + lerp(pa.step_length, pb.step_length, s2);
            let jn = j0 + 2;
            let iota = jn - jn.rem_euclid(2);
            let m = jn - iota;
            let tau = tj - m as f64 * pb.t_step;
            let last = i + 1 == keys.len();
            let pb = GaitParams {
                stop_at: if last {
                    params.stop_at.map(|s| s - tau)
                } else {
                    None
                },
                ..pb
            };
            let plan = WalkPlan::new(skeleton, pb)?;
            let delta = zj - plan.plant_z(m);
            let b = Segment {
                plan,
                tau,
                delta,
                iota,
            };
            let seg = segs.len() - 1;
            let a = &segs[seg];
            let steps: Vec<StepRec> = (j0 - 4..=jn + 4)
                .map(|j| {
                    if j <= j0 {
                        StepRec {
                            j,
                            t: a.step_time(j),
                            z: a.plant_z(j),
                        }
                    } else if j == j0 + 1 {
                        StepRec { j, t: t1, z: z1 }
                    } else {
                        StepRec {
                            j,
                            t: b.step_time(j),
                            z: b.plant_z(j),
                        }
                    }
                })
                .collect();
            let at = |j: i64| &steps[(j - (j0 - 4)) as usize];
            // The pelvis at each heel strike: the leading ankle PLANT_LEAD of the step just
            // taken ahead of its hip (the steady walk's relation).
            let hip_z = b.plan.legs[0].hip_from_root.z;
            let travel_keys: Vec<(f64, f64)> = (j0 - 2..=jn + 3)
                .map(|j| {
                    let l = at(j).z - at(j - 1).z;
                    (at(j).t, at(j).z - hip_z - PLANT_LEAD * l)
                })
                .collect();
            let phase_keys: Vec<(f64, f64)> =
                (j0 - 2..=jn + 3).map(|j| (at(j).t, j as f64)).collect();
            if last {
                if let Some(stop_at) = params.stop_at {
                    let to = at(jn + 2).t;
                    let end = b.plan.steady_span().1 + b.tau;
                    if end < to {
                        // The stop's first slowing step moves with `stop-at` a step at a time.
                        let n = ((to - end) / pb.t_step).ceil();
                        let steps_now = ((stop_at - b.tau) / pb.t_step).ceil();
                        let earliest = b.tau + (steps_now + n - 1.0) * pb.t_step;
                        return Err(PlanError::Speed {
                            index: i,
                            earliest_stop: Some(earliest),
                            message: format!(
                                "stop-at = {stop_at} s is too soon after the speed change at t = {} s, whose steps last until {to:.4} s; valid: stop-at > {earliest:.4} s, or an earlier <speed>",
                                key.t,
                            ),
                        });
                    }
                }
            }
            changes.push(Change {
                seg,
                j0,
                from: at(j0 - 1).t,
                to: at(jn + 2).t,
                travel: DistanceCurve::new(&travel_keys)?,
                phase: DistanceCurve::new(&phase_keys)?,
                dip: CHANGE_DIP * (pb.step_length - pa.step_length).abs(),
                steps,
            });
            segs.push(b);
        }
        Ok(SpeedPlan { segs, changes })
    }

    /// The first stretch's plan.
    pub(super) fn first(&self) -> &WalkPlan {
        &self.segs[0].plan
    }

    fn at(&self, t: f64) -> At<'_> {
        for (i, c) in self.changes.iter().enumerate() {
            if t < c.from {
                return At::Seg(&self.segs[i]);
            }
            if t < c.to {
                return At::Change(c);
            }
        }
        At::Seg(&self.segs[self.segs.len() - 1])
    }

    /// The steady stretches, in time order.
    pub(super) fn stretches(&self) -> Vec<SteadyStretch> {
        self.segs
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let (a, b) = s.plan.steady_span();
                let lo = if i == 0 {
                    a + s.tau
                } else {
                    self.changes[i - 1].to
                };
                let hi = match self.changes.get(i) {
                    Some(c) => c.from,
                    None => b + s.tau,
                };
                SteadyStretch {
                    from: lo,
                    to: hi,
                    params: s.plan.params,
                }
            })
            .collect()
    }

    pub(super) fn activity(&self, t: f64) -> f64 {
        match self.at(t) {
            At::Seg(s) => s.plan.activity(t - s.tau),
            At::Change(_) => 1.0,
        }
    }

    /// Gait cycles since the left foot's step 0 heel strike at `t`.
    pub(super) fn cycle_phase(&self, t: f64) -> f64 {
        match self.at(t) {
            At::Seg(s) => {
                let p = &s.plan.params;
                0.5 * ((t - s.tau - s.plan.timeline.origin) / p.t_step + s.iota as f64)
            }
            At::Change(c) => 0.5 * c.phase.distance(t),
        }
    }

    pub(super) fn pelvis(&self, t: f64) -> PelvisTarget {
        match self.at(t) {
            At::Seg(s) => s.pelvis(t),
            At::Change(c) => self.change_pelvis(c, t),
        }
    }

    fn change_pelvis(&self, c: &Change, t: f64) -> PelvisTarget {
        let phi = c.phase.distance(t);
        let (a, b) = (&self.segs[c.seg], &self.segs[c.seg + 1]);
        let qa = a.plan.pelvis(a.local_time(phi));
        let qb = b.plan.pelvis(b.local_time(phi));
        let w = c.weight(phi);
        PelvisTarget {
            position: DVec3::new(
                lerp(qa.position.x, qb.position.x, w),
                height(qa.position.y, qb.position.y, w) - c.dip * bump(w),
                c.travel.distance(t),
            ),
            yaw: lerp(qa.yaw, qb.yaw, w),
            list: lerp(qa.list, qb.list, w),
        }
    }

    pub(super) fn sample(&self, t: f64, out: &mut WalkSample) {
        match self.at(t) {
            At::Seg(s) => {
                s.plan.sample(t - s.tau, out);
                out.t = t;
                out.pelvis.position.z += s.delta;
                for f in &mut out.feet {
                    f.ankle.z += s.delta;
                }
            }
            At::Change(c) => {
                out.t = t;
                out.pelvis = self.change_pelvis(c, t);
                let pelvis = out.pelvis;
                for side in Side::BOTH {
                    let i = side.index();
                    out.feet[i] = self.change_foot(c, side, t, &pelvis, &mut out.legs[i]).foot;
                }
            }
        }
    }

    pub(super) fn foot(&self, side: Side, t: f64) -> FootTarget {
        match self.at(t) {
            At::Seg(s) => {
                let mut f = s.plan.foot(side, t - s.tau);
                f.ankle.z += s.delta;
                f
            }
            At::Change(c) => {
                let pelvis = self.change_pelvis(c, t);
                let mut sol = LimbSolution::default();
                self.change_foot(c, side, t, &pelvis, &mut sol).foot
            }
        }
    }

    /// The foot of `side` at `t` for the path-space pelvis `pelvis` (its leg solved into
    /// `sol` in a change window), with where it is planted or between which plants it
    /// swings: what a route's warp carries it by.
    pub(super) fn path_foot(
        &self,
        side: Side,
        t: f64,
        pelvis: &PelvisTarget,
        sol: &mut LimbSolution,
    ) -> PathFoot {
        match self.at(t) {
            At::Seg(s) => {
                let mut local = *pelvis;
                local.position.z -= s.delta;
                let mut pf = s.plan.own_path_foot(side, t - s.tau, &local, sol);
                pf.foot.ankle.z += s.delta;
                pf.s += s.delta;
                pf
            }
            At::Change(c) => self.change_foot(c, side, t, pelvis, sol),
        }
    }

    /// The walking speed at `t`, m/s: the stretch's, or through a change the two stretches'
    /// blended as the pelvis's motion is.
    pub(super) fn velocity_at(&self, t: f64) -> f64 {
        match self.at(t) {
            At::Seg(s) => s.plan.params.velocity,
            At::Change(c) => {
                let w = c.weight(c.phase.distance(t));
                let (a, b) = (&self.segs[c.seg], &self.segs[c.seg + 1]);
                lerp(a.plan.params.velocity, b.plan.params.velocity, w)
            }
        }
    }

    /// The last stretch's plan and its offsets in time (s) and forward distance (m).
    pub(super) fn last(&self) -> (&WalkPlan, f64, f64) {
        let s = &self.segs[self.segs.len() - 1];
        (&s.plan, s.tau, s.delta)
    }

    /// The foot of `side` in a change window (with its plants, [`PathFoot`]), and its leg
    /// solved into `sol`.
    fn change_foot(
        &self,
        c: &Change,
        side: Side,
        t: f64,
        pelvis: &PelvisTarget,
        sol: &mut LimbSolution,
    ) -> PathFoot {
        let phi = c.phase.distance(t);
        let r = i64::from(side == Side::Right);
        // The foot's cycle, from FOOT_SWITCH after the heel strike of its plant `j` to
        // FOOT_SWITCH after that of `j + 2`, follows one pattern: the old one's up to the
        // cycle leaving `j0 − 1`, the new one's from `j0` on.
        let j = 2 * ((phi - FOOT_SWITCH - r as f64) / 2.0).floor() as i64 + r;
        let x = &self.segs[if j < c.j0 { c.seg } else { c.seg + 1 }];
        let plan = &x.plan;
        let tl = x.local_time(phi);
        // How far the pattern's plant `m` (local) is from the walk's.
        let dz = |m: i64| c.step(m + x.iota).z - plan.plant_z(m);
        match plan.phase(side, tl) {
            Phase::Stance { k, tau } => {
                let dz = dz(2 * k + r);
                let mut local = *pelvis;
                local.position.z -= dz;
                let mut foot = plan.stance_foot_live(side, k, tau, tl, &local);
                foot.ankle.z += dz;
                plan.solve_leg(side, pelvis, &foot, sol);
                PathFoot {
                    foot,
                    planted: true,
                    s: c.step(2 * k + r + x.iota).z,
                }
            }
            Phase::Swing { k, since } => {
                let (sw, shift) = plan.swing_of(side, k);
                // From the start plant's shift to the end plant's, by the swing's progress
                // (smootherstep: no added speed at toe off and heel strike).
                let u = sw.progress(since);
                let g = u * u * u * (u * (6.0 * u - 15.0) + 10.0);
                let m = 2 * k + r;
                let mut shift = shift + DVec3::new(0.0, 0.0, lerp(dz(m), dz(m + 2), g));
                // The pattern aims past its landing point by what the leg's soft reach
                // limit takes off from its own pelvis at heel strike; aim for this pelvis
                // at this heel strike instead (same blend-in as the pattern's).
                let hs = c.step(m + 2 + x.iota).t;
                let mut landing = plan.stance_foot(side, k + 1, 0.0).ankle;
                landing.z += dz(m + 2);
                let aim = plan.reach_preimage(side, &self.change_pelvis(c, hs), landing) - landing;
                let p = &plan.params;
                shift += (aim - sw.land_correction()) * smoothstep((since / p.t_swing - 0.8) / 0.2);
                let foot = plan.swing_target_with(side, sw, since, shift, pelvis, sol);
                if let Some(q) = foot.rotation {
                    plan.legs[side.index()]
                        .rig
                        .orient_end(pelvis.rotation().inverse() * q, sol);
                }
                // Carried from its take-off plant's route frame to its landing plant's as
                // a swing of one speed is ([`super::routed`]).
                let (za, zb) = (c.step(m + x.iota).z, c.step(m + 2 + x.iota).z);
                PathFoot {
                    foot,
                    planted: false,
                    s: lerp(za, zb, smoothstep(since / p.t_swing)),
                }
            }
        }
    }

    /// The planted cycles of `side` overlapping `[t_a, t_b]`, as [`WalkPlan::plants_between`].
    pub(super) fn plants_between(&self, side: Side, t_a: f64, t_b: f64) -> Vec<(f64, f64)> {
        let r = i64::from(side == Side::Right);
        let mut out: Vec<(f64, f64)> = Vec::new();
        for (i, s) in self.segs.iter().enumerate() {
            // The walk steps this segment's pattern owns.
            let lo = if i == 0 {
                i64::MIN
            } else {
                self.changes[i - 1].j0 + 1
            };
            let hi = self.changes.get(i).map_or(i64::MAX, |c| c.j0);
            let p = &s.plan.params;
            for (from, flat) in s.plan.plants_between(side, t_a - s.tau, t_b - s.tau) {
                let hs = if from.is_finite() {
                    from
                } else {
                    flat - 0.4 * p.t_stance
                };
                let k = ((hs - s.plan.first_heel_strike(side)) / p.t_cycle).round() as i64;
                let j = 2 * k + r + s.iota;
                if j >= lo && j <= hi {
                    out.push((from + s.tau, flat + s.tau));
                }
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }
}
