//! The walk plan: footsteps, foot roll, swing paths and the pelvis, as functions of time.
//!
//! Steady walking is periodic: every stride repeats the previous one, moved forward by
//! one stride (2 × step length). The plan therefore builds one cycle per foot at load time
//! (the swing path as a Cardinal spline, its timing as a velocity curve — the double
//! interpolant) and evaluates any time by the cycle index and the time within the cycle.
//!
//! World space: H-Anim axes (+Y up, +Z forward, +X the figure's left), metres; the walk
//! goes along +Z from the origin. The left heel strikes at t = 0, the right half a cycle
//! later (with a standing start, at the timeline's origin instead: [`Timeline`]).
//!
//! A start from standing and a stop ([`super::transition`]) break the periodicity for a few
//! steps. The plan keeps the steady walk as above and, around each transition, overrides
//! it: the footsteps come from the timeline, the pelvis's forward travel from a distance
//! curve, its height from a table of the same constraint height smoothed over time, and the
//! swings of the steps involved are built one by one. Outside those windows the walk is the
//! steady one, bit for bit.
//!
//! The six gait determinants (Saunders, Inman and Eberhart 1953):
//! * **compass gait**: the pelvis height comes from the stance leg, whose ankle is fixed;
//! * **pelvic rotation** about the vertical, amplitude `pelvic-rotation`;
//! * **pelvic tilt** (list): the swing-side hip drops after double support, `pelvic-tilt`;
//! * **stance-knee flexion**: the pelvis rides low enough that the stance knee flexes
//!   ~15° in loading response and ~4° at mid-stance (the paper leaves this one out);
//! * **foot and ankle mechanism**: heel strike → rocker about the heel → foot flat →
//!   heel off → rocker about the ball with the toes flat → toe off (also left out by the
//!   paper);
//! * **lateral pelvic displacement** towards the stance leg, `lateral-displacement`.

use glam::{DQuat, DVec3};

use std::collections::{BTreeMap, BTreeSet};

use super::params::GaitParams;
use super::transition::{Timeline, SETTLE, START_STEPS};
use crate::curves::{
    ArcLengthTable, CardinalSpline, CurveError, DistanceCurve, TimedCardinal, VelocityCurve,
};
use crate::ik::{EndOrientation, LimbGoal, LimbRig, LimbSolution, Swivel, Target};
use crate::skeleton::{Side, Skeleton};

/// Foot pitch at heel strike (toe up), radians.
const HEEL_STRIKE_PITCH: f64 = 18.0 * std::f64::consts::PI / 180.0;
/// Hind-foot pitch at toe off (heel up), radians.
const TOE_OFF_PITCH: f64 = 52.0 * std::f64::consts::PI / 180.0;
/// Foot flat, as a fraction of stance (≈ 10 % of the cycle at comfortable speed).
const FOOT_FLAT: f64 = 0.16;
/// Heel off, as a fraction of stance (≈ 37 % of the cycle).
const HEEL_OFF: f64 = 0.55;
/// Start of the toe rocker, as a fraction of stance (pre-swing, ≈ 53 % of the cycle).
const TOE_ROCK: f64 = 0.85;
/// Furthest the trailing foot rolls in pre-swing, in units of the nominal toe-off roll
/// (1.6 ≈ 83° of hind-foot pitch). Past it the hip would need the ankle to whip round the
/// ball faster than a foot does; the leg straightens and the toe leaves the ground instead.
const MAX_ROLL: f64 = 1.6;
/// Pitch of the toes about the toe tip at toe off, radians.
const TOE_ROCK_PITCH: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// Smallest clearance of the swing foot's lowest point in mid swing, m per m of height.
const CLEARANCE: f64 = 0.012 / 1.75;
/// Step width between the two feet's centre lines, m per m of body height.
const STEP_WIDTH: f64 = 0.11 / 1.75;
/// Knee flexion of a figure standing still, radians (relaxed, not locked).
const STAND_KNEE: f64 = 6.0 * std::f64::consts::PI / 180.0;
/// At heel strike the leading ankle is this fraction of the step ahead of its hip.
const PLANT_LEAD: f64 = 0.42;

/// Where a foot is in its cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// Rolling about the heel after heel strike.
    Heel,
    /// Flat on the ground.
    Flat,
    /// Rolling about the ball, toes flat, heel up.
    Ball,
    /// In the air.
    Swing,
}

/// One foot's target at an instant. World space, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootTarget {
    /// Ankle joint centre.
    pub ankle: DVec3,
    /// Foot (ankle segment) world rotation relative to rest, when the foot's orientation is
    /// prescribed (stance); `None` in swing, where the ankle angle relative to the shank is.
    pub rotation: Option<DQuat>,
    /// Ankle joint local rotation relative to rest as YXZ Euler angles (x, y, z), radians,
    /// used in swing (the foot's orientation then follows the shank).
    pub ankle_euler: DVec3,
    /// Toe joint bend relative to rest (positive = toes up relative to the foot), radians.
    pub toe_bend: f64,
    /// Phase.
    pub contact: Contact,
}

/// The pelvis at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PelvisTarget {
    /// World position of the HumanoidRoot joint centre, metres.
    pub position: DVec3,
    /// Rotation about the vertical (positive turns the figure's front to its left), rad.
    pub yaw: f64,
    /// List about the forward axis (positive drops the right hip), rad.
    pub list: f64,
}

impl PelvisTarget {
    /// World rotation of the pelvis (relative to rest).
    pub fn rotation(&self) -> DQuat {
        DQuat::from_rotation_y(self.yaw) * DQuat::from_rotation_z(self.list)
    }
}

/// Everything the walk gives at one instant, filled by [`WalkPlan::sample`]. World space
/// (H-Anim axes, metres) except the leg solutions, which are in the pelvis (limb) frame.
#[derive(Debug, Clone)]
pub struct WalkSample {
    /// Scene time sampled, s.
    pub t: f64,
    /// The pelvis.
    pub pelvis: PelvisTarget,
    /// Foot targets, indexed by [`Side::index`] (left, right).
    pub feet: [FootTarget; 2],
    /// Each leg solved for its foot (hip, knee and ankle rotations), by [`Side::index`].
    pub legs: [LimbSolution; 2],
}

impl Default for WalkSample {
    fn default() -> WalkSample {
        let foot = FootTarget {
            ankle: DVec3::ZERO,
            rotation: None,
            ankle_euler: DVec3::ZERO,
            toe_bend: 0.0,
            contact: Contact::Flat,
        };
        WalkSample {
            t: 0.0,
            pelvis: PelvisTarget {
                position: DVec3::ZERO,
                yaw: 0.0,
                list: 0.0,
            },
            feet: [foot; 2],
            legs: [LimbSolution::default(), LimbSolution::default()],
        }
    }
}

/// Counts of the expensive evaluations, per thread, for tests of the sampling job.
#[cfg(test)]
pub(crate) mod counts {
    use std::cell::Cell;
    thread_local! {
        /// Calls of [`super::WalkPlan::pelvis`].
        pub static PELVIS: Cell<u64> = const { Cell::new(0) };
        /// Calls of [`super::WalkPlan::solve_leg`].
        pub static LEG_SOLVES: Cell<u64> = const { Cell::new(0) };
    }
}

/// Rest geometry of one leg, model space, metres.
#[derive(Debug, Clone)]
struct LegGeometry {
    /// Hip centre minus root centre, at rest.
    hip_from_root: DVec3,
    /// Rest ankle centre.
    ankle_rest: DVec3,
    /// Heel, ball and toe contact points minus the ankle centre, at rest.
    heel: DVec3,
    ball: DVec3,
    toe: DVec3,
    rig: LimbRig,
}

/// One swing, from toe off to the next heel strike, for the stride starting at cycle 0.
#[derive(Debug, Clone)]
struct SwingPath {
    table: ArcLengthTable<DVec3>,
    /// Arc length of the phantom first segment (the path proper starts there).
    s0: f64,
    timing: VelocityCurve,
    /// Ankle local rotation through the swing (YXZ Euler x, y, z), by time since toe off.
    ankle_euler: TimedCardinal<DVec3>,
    /// Toe joint bend at toe off, radians (relaxes to 0 in early swing).
    toe_bend_at_toe_off: f64,
    /// World rotation of the foot at toe off and at heel strike.
    foot_at_toe_off: DQuat,
    foot_at_heel_strike: DQuat,
}

/// The whole walk as functions of time.
#[derive(Debug, Clone)]
pub struct WalkPlan {
    params: GaitParams,
    root_rest: DVec3,
    legs: [LegGeometry; 2],
    /// Stance knee flexion target by fraction of stance, radians.
    stance_knee: TimedCardinal<f64>,
    /// Forward position of the steady pattern's step 0 (the left ankle, foot flat), m.
    plant_z0: f64,
    foot_x: [f64; 2],
    swing: [SwingPath; 2],
    /// Pelvis height as a Fourier series over the cycle: mean, then (cos, sin) pairs, m.
    height_series: Vec<f64>,
    /// Toe-off to heel-strike ankle distance of the steady swing of each side, m.
    steady_swing_len: [f64; 2],
    /// Step times and the transitions.
    timeline: Timeline,
    /// Forward shift of the steady pattern after a standing start, m (0 without one).
    offset: f64,
    /// The overrides around a start and a stop; `None` for a steady walk (and while the
    /// steady pattern itself is being built).
    transient: Option<Transient>,
}

/// Where a foot is at an instant: in stance on the plant of cycle `k`, `tau` seconds after
/// its heel strike (negative for a standing position before its virtual heel strike), or
/// `since` seconds into the swing that leaves the plant of cycle `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Stance { k: i64, tau: f64 },
    Swing { k: i64, since: f64 },
}

/// The pelvis's forward travel `D(t)` (m, from the rest position) over a transition.
#[derive(Debug, Clone)]
struct Travel {
    curve: DistanceCurve,
    /// The curve also holds before its first key (standing before a start) …
    hold_before: bool,
    /// … and after its last (standing after a stop).
    hold_after: bool,
}

/// The pelvis height over a transition, sampled every `dt` from `t0` (m), and how it joins
/// the steady series at either end.
#[derive(Debug, Clone)]
struct HeightTable {
    t0: f64,
    dt: f64,
    y: Vec<f64>,
    hold_before: bool,
    hold_after: bool,
    /// Length of the cross-fade with the steady series at an end that does not hold, s.
    blend: f64,
}

impl HeightTable {
    fn end(&self) -> f64 {
        self.t0 + self.dt * (self.y.len() - 1) as f64
    }

    /// The table's height at `t` and its weight against the steady series (1 = table).
    fn eval(&self, t: f64) -> Option<(f64, f64)> {
        let (t1, n) = (self.end(), self.y.len());
        if (t < self.t0 && !self.hold_before) || (t > t1 && !self.hold_after) {
            return None;
        }
        let x = ((t - self.t0) / self.dt).clamp(0.0, (n - 1) as f64);
        let i = (x.floor() as usize).min(n - 2);
        let u = x - i as f64;
        // Catmull–Rom through the samples: the height stays C¹ between them.
        let at = |j: isize| self.y[(j.max(0) as usize).min(n - 1)];
        let (p0, p1, p2, p3) = (
            at(i as isize - 1),
            at(i as isize),
            at(i as isize + 1),
            at(i as isize + 2),
        );
        let y = 0.5
            * (2.0 * p1
                + (p2 - p0) * u
                + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u * u
                + (3.0 * p1 - p0 - 3.0 * p2 + p3) * u * u * u);
        let mut w: f64 = 1.0;
        if !self.hold_before {
            w = w.min(smoothstep((t - self.t0) / self.blend));
        }
        if !self.hold_after {
            w = w.min(smoothstep((t1 - t) / self.blend));
        }
        Some((y, w))
    }
}

/// A window of time in which the walk is not the steady pattern, s.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window {
    from: f64,
    to: f64,
    hold_before: bool,
    hold_after: bool,
}

#[derive(Debug, Clone)]
struct Transient {
    windows: Vec<Window>,
    travel: Vec<Travel>,
    heights: Vec<HeightTable>,
    /// Swings built for the steps of the transitions, by side and cycle.
    swings: [BTreeMap<i64, SwingPath>; 2],
    /// The cycles whose swings are built for the transitions, by side (known before they
    /// are built, so the stance before each is the same while building and after).
    custom: [BTreeSet<i64>; 2],
    /// The steady walking between the transitions, s: outside every window and every
    /// swing built for one.
    steady: (f64, f64),
}

/// Harmonics of the cycle kept in the pelvis height.
pub const HEIGHT_HARMONICS: usize = 8;

/// Roll of the foot after heel off by fraction of stance (0 → 1 at toe off).
fn nominal_roll(f: f64) -> f64 {
    // The heel rises slowly at first and fastest just before toe off, as in real gait.
    smoothstep((f - HEEL_OFF) / (1.0 - HEEL_OFF)).powf(1.3)
}

fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// Rotation of the foot for a pitch (positive = toe up) about the figure's left axis.
fn pitch_rotation(pitch: f64) -> DQuat {
    DQuat::from_rotation_x(-pitch)
}

/// Errors building a walk plan.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The figure lacks what the walk needs.
    #[error("the figure cannot walk: it lacks {0}")]
    Figure(String),
    /// A leg could not be rigged for IK.
    #[error("leg rig: {0}")]
    Rig(String),
    /// A curve could not be built (a bug if it happens with validated parameters).
    #[error("curve: {0}")]
    Curve(#[from] CurveError),
}

impl WalkPlan {
    /// Builds the plan for a skeleton and resolved parameters.
    pub fn new(skeleton: &Skeleton, params: GaitParams) -> Result<WalkPlan, PlanError> {
        let missing = skeleton.missing_for_walk();
        if !missing.is_empty() {
            return Err(PlanError::Figure(missing.join(", ")));
        }
        let rest = skeleton.rest();
        let root_rest = rest[0];
        let leg_geo = |side: Side| -> Result<LegGeometry, PlanError> {
            let leg = skeleton
                .leg(side)
                .ok_or_else(|| PlanError::Figure(format!("the {side:?} leg")))?;
            let a = rest[leg.ankle];
            let heel = skeleton.sites()[leg.heel].rest - a;
            let toe = skeleton.sites()[leg.toe].rest - a;
            let rig = LimbRig::new(rest[leg.hip], rest[leg.knee], a, DVec3::Z)
                .and_then(|r| r.with_reference(DVec3::Z, Some(DVec3::NEG_Y)))
                .map_err(|e| PlanError::Rig(e.to_string()))?;
            Ok(LegGeometry {
                hip_from_root: rest[leg.hip] - root_rest,
                ankle_rest: a,
                heel,
                ball: leg.ball - a,
                toe,
                rig,
            })
        };
        let legs = [leg_geo(Side::Left)?, leg_geo(Side::Right)?];
        let h = params.body_height;
        let speed = (params.velocity / 1.3).clamp(0.4, 1.8);
        // Stance knee: ~2° at heel strike, a loading-response peak (growing with speed),
        // ~4° at mid-stance, then flexing into toe off. Keys by fraction of stance.
        let deg = |d: f64| d.to_radians();
        let load = 15.0 * (0.7 + 0.3 * speed);
        let stance_knee = TimedCardinal::new(
            &[
                (0.0, deg(2.0)),
                (0.11, deg(load * 0.6)),
                (0.226, deg(load)),
                (0.40, deg(load * 0.66)),
                (0.645, deg(4.0)),
                (0.806, deg(8.0)),
                (0.903, deg(19.0)),
                (1.0, deg(36.0)),
            ],
            0.0,
        )?;
        let timeline = Timeline::new(&params, params.start_at, params.stop_at);
        let mut plan = WalkPlan {
            params,
            root_rest,
            legs,
            stance_knee,
            plant_z0: 0.0,
            foot_x: [0.5 * STEP_WIDTH * h, -0.5 * STEP_WIDTH * h],
            swing: [placeholder_swing()?, placeholder_swing()?],
            height_series: vec![root_rest.y],
            steady_swing_len: [0.0; 2],
            timeline,
            offset: 0.0,
            transient: None,
        };
        // At heel strike the leading ankle is ~42 % of a step ahead of its hip (a thigh
        // ~20° forward of vertical with the knee straight), the trailing one ~58 % behind:
        // real walkers reach further forward than back.
        plan.plant_z0 =
            plan.legs[0].hip_from_root.z + root_rest.z + PLANT_LEAD * params.step_length;
        if timeline.start_at.is_some() {
            // After the short starting steps the steady pattern continues from where they
            // ended: step j ≥ n sits at z_stand + L (Σ fractions + j − n + 1).
            let n = START_STEPS.len();
            let sum: f64 = START_STEPS.iter().sum();
            plan.offset =
                plan.stand_z() + params.step_length * (sum - (n as f64 - 1.0)) - plan.plant_z0;
        }
        plan.fit_height();
        for side in Side::BOTH {
            plan.swing[side.index()] = plan.build_swing(side, 0)?;
            let t_hs = plan.first_heel_strike(side);
            let a_to = plan
                .stance_foot_adjusted(side, 0, params.t_stance - 1e-9, t_hs + params.t_stance)
                .ankle;
            plan.steady_swing_len[side.index()] =
                a_to.distance(plan.stance_foot(side, 1, 0.0).ankle);
        }
        if !timeline.is_steady() {
            plan.build_transient()?;
        }
        Ok(plan)
    }

    /// Forward position of the ankles when standing still before a start, m.
    fn stand_z(&self) -> f64 {
        0.5 * (self.legs[0].ankle_rest.z + self.legs[1].ankle_rest.z)
    }

    /// The timeline, when the walk has transitions and they are in force.
    fn tl(&self) -> Option<&Timeline> {
        self.transient.as_ref().map(|_| &self.timeline)
    }

    /// Global step index of cycle `k` of `side`.
    fn step_index(side: Side, k: i64) -> i64 {
        2 * k + i64::from(side == Side::Right)
    }

    /// Whether the plant of cycle `k` of `side` is a standing position before a start.
    fn is_standing(&self, side: Side, k: i64) -> bool {
        self.tl()
            .is_some_and(|tl| tl.is_standing(Self::step_index(side, k)))
    }

    /// The last cycle of `side` when the walk stops: its plant is where the foot stays.
    fn final_cycle(&self, side: Side) -> Option<i64> {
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

    fn is_final(&self, side: Side, k: i64) -> bool {
        self.final_cycle(side) == Some(k)
    }

    /// Forward position of the ankle of step `j` with the foot flat, m.
    fn plant_z(&self, j: i64) -> f64 {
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

    /// The pelvis's forward travel at the heel strike of step `j` (m from rest): the hip
    /// of the leading leg `PLANT_LEAD` of the step just taken behind its ankle.
    fn travel_at_step(&self, j: i64) -> f64 {
        let lead = PLANT_LEAD * self.params.step_length * self.timeline.step_fraction(j);
        self.plant_z(j) - self.root_rest.z - self.legs[0].hip_from_root.z - lead
    }

    /// The pelvis's forward travel at `t`, m from the rest position.
    fn travel(&self, t: f64) -> f64 {
        if let Some(tr) = &self.transient {
            for c in &tr.travel {
                let (a, b) = (c.curve.start(), c.curve.end());
                if (t >= a || c.hold_before) && (t <= b || c.hold_after) {
                    return c.curve.distance(t);
                }
            }
        }
        self.params.velocity * (t - self.timeline.origin) + self.offset
    }

    /// How much of the gait's rhythm is present at `t`: 0 standing still, 1 walking.
    pub fn activity(&self, t: f64) -> f64 {
        match self.tl() {
            Some(tl) => tl.activity(t),
            None => 1.0,
        }
    }

    /// Scene time of the left foot's step 0 heel strike, s (0 unless the walk starts from
    /// standing).
    pub fn origin(&self) -> f64 {
        self.timeline.origin
    }

    /// The span of steady walking, s: the walk is the periodic pattern between the
    /// transitions (`−∞` / `+∞` where there is none), outside their windows and outside
    /// every step built for them. Empty (start ≥ end) when a start runs into a stop.
    pub fn steady_span(&self) -> (f64, f64) {
        match &self.transient {
            Some(tr) => tr.steady,
            None => (f64::NEG_INFINITY, f64::INFINITY),
        }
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

    /// Builds the overrides of the transitions (the steady pattern is already built).
    fn build_transient(&mut self) -> Result<(), PlanError> {
        let tl = self.timeline;
        let p = self.params;
        let tc = p.t_cycle;
        let mut windows = Vec::new();
        let mut travel_keys: Vec<Vec<(f64, f64)>> = Vec::new();
        // Travel keys are computed with the transitions in force (the step table).
        self.transient = Some(Transient {
            windows: Vec::new(),
            travel: Vec::new(),
            heights: Vec::new(),
            swings: [BTreeMap::new(), BTreeMap::new()],
            custom: [BTreeSet::new(), BTreeSet::new()],
            steady: (f64::NEG_INFINITY, f64::INFINITY),
        });
        let start_keys = |plan: &WalkPlan, s: f64, to_step: i64| -> Vec<(f64, f64)> {
            let mut keys = vec![(s - 1.0, 0.0), (s, 0.0)];
            keys.extend((0..=to_step).map(|j| (tl.step_time(j), plan.travel_at_step(j))));
            keys
        };
        let stop_keys = |plan: &WalkPlan, from_step: i64, jc: i64| -> Vec<(f64, f64)> {
            let mut keys: Vec<(f64, f64)> = (from_step..=jc)
                .map(|j| (tl.step_time(j), plan.travel_at_step(j)))
                .collect();
            // Standing still over both feet: where the pelvis stood at rest over its ankles.
            let rest = plan.plant_z(jc) - plan.stand_z();
            let settle = tl.step_time(jc) + SETTLE * tc;
            keys.push((settle, rest));
            keys.push((settle + 1.0, rest));
            keys
        };
        // The start: standing → steady by step 3 (the travel is linear from there, every
        // step full length, the rhythm whole); the window ends a cycle later, which is
        // where the height table has faded into the steady series. The stop: steady up to
        // step js − 2; its window opens with a cycle's fade from the series before that.
        let start = tl.start_at.map(|s| {
            let w = Window {
                from: s - tc,
                to: tl.step_time(4) + tc,
                hold_before: true,
                hold_after: false,
            };
            (s, w)
        });
        let stop = tl.stop_step.zip(tl.closing_step()).map(|(js, jc)| {
            let w = Window {
                from: tl.step_time(js - 3) - tc,
                to: tl.step_time(jc) + SETTLE * tc + tc,
                hold_before: false,
                hold_after: true,
            };
            (js, jc, w)
        });
        match (start, stop) {
            (Some((s, ws)), Some((js, jc, wp))) if wp.from < ws.to => {
                // Too close for a steady stretch between: one window over both.
                windows.push(Window {
                    from: ws.from,
                    to: wp.to,
                    hold_before: true,
                    hold_after: true,
                });
                let mut keys = start_keys(self, s, js - 1);
                keys.extend(stop_keys(self, js, jc));
                travel_keys.push(keys);
            }
            (start, stop) => {
                if let Some((s, ws)) = start {
                    windows.push(ws);
                    travel_keys.push(start_keys(self, s, 4));
                }
                if let Some((js, jc, wp)) = stop {
                    windows.push(wp);
                    travel_keys.push(stop_keys(self, js - 3, jc));
                }
            }
        }
        let mut travel = Vec::new();
        for (keys, w) in travel_keys.iter_mut().zip(&windows) {
            // Guard the monotone curve against a figure whose rest ankles are ahead of its
            // hips (the pelvis never moves backwards; at worst it pauses).
            for i in 1..keys.len() {
                keys[i].1 = keys[i].1.max(keys[i - 1].1);
            }
            travel.push(Travel {
                curve: DistanceCurve::new(keys)?,
                hold_before: w.hold_before,
                hold_after: w.hold_after,
            });
        }
        if let Some(tr) = self.transient.as_mut() {
            tr.travel = travel;
            tr.windows = windows.clone();
        }
        // The pelvis height over each window, now that the footsteps and travel are set.
        let heights: Vec<HeightTable> = windows.iter().map(|w| self.height_table(w)).collect();
        if let Some(tr) = self.transient.as_mut() {
            tr.heights = heights;
        }
        // The swings whose time or end points fall in a window.
        if let Some(tr) = self.transient.as_mut() {
            for w in &windows {
                if w.hold_before {
                    tr.steady.0 = tr.steady.0.max(w.to);
                }
                if w.hold_after {
                    tr.steady.1 = tr.steady.1.min(w.from);
                }
            }
        }
        // The swings whose time or end points fall in a window: listed first, then built.
        let mut to_build: Vec<(Side, i64, f64, f64, Window)> = Vec::new();
        for side in Side::BOTH {
            let first = self.first_heel_strike(side);
            for w in &windows {
                let mut k0 = ((w.from - first) / tc).floor() as i64 - 2;
                let mut k1 = ((w.to - first) / tc).ceil() as i64 + 1;
                if w.hold_before {
                    k0 = k0.max(-1);
                }
                if let Some(kf) = self.final_cycle(side) {
                    k1 = k1.min(kf - 1);
                }
                for k in k0..=k1 {
                    let t_to = first + k as f64 * tc + p.t_stance;
                    let t_hs = first + (k + 1) as f64 * tc;
                    let touches =
                        (w.hold_before || t_hs >= w.from) && (w.hold_after || t_to <= w.to);
                    if touches && !self.is_standing(side, k + 1) {
                        to_build.push((side, k, t_to, t_hs, *w));
                    }
                }
            }
        }
        if let Some(tr) = self.transient.as_mut() {
            for &(side, k, ..) in &to_build {
                tr.custom[side.index()].insert(k);
            }
        }
        for (side, k, t_to, t_hs, w) in to_build {
            if self
                .transient
                .as_ref()
                .is_some_and(|tr| tr.swings[side.index()].contains_key(&k))
            {
                continue;
            }
            let sw = self.build_swing(side, k)?;
            if let Some(tr) = self.transient.as_mut() {
                tr.swings[side.index()].insert(k, sw);
                if w.hold_before {
                    tr.steady.0 = tr.steady.0.max(t_hs);
                }
                if w.hold_after {
                    // From the stance before the swing on: its pre-swing roll is a
                    // transition's too.
                    tr.steady.1 = tr.steady.1.min(t_to - p.t_stance);
                }
            }
        }
        Ok(())
    }

    /// The constraint height of [`WalkPlan::pelvis_raw`] over a window, smoothed in time
    /// like the steady series (a Gaussian of σ = t_cycle / 40, about the same low-pass as
    /// its eight harmonics), then lowered locally wherever the smoothing rose above it, so
    /// every leg target stays reachable.
    fn height_table(&self, w: &Window) -> HeightTable {
        let tc = self.params.t_cycle;
        let dt = tc / 256.0;
        let sigma = tc / 40.0;
        let reach = (3.0 * sigma / dt).ceil() as usize;
        // Pad by the kernel so the ends are smoothed from real samples.
        let t0 = w.from - reach as f64 * dt;
        let n = ((w.to - w.from) / dt).ceil() as usize + 1 + 2 * reach;
        let mut raw: Vec<f64> = (0..n)
            .map(|i| self.pelvis_raw(t0 + i as f64 * dt).position.y)
            .collect();
        // A standing start holds the figure exactly still until `start-at`: the height is
        // smoothed as if the motion after it were mirrored before it (so it leaves with zero
        // velocity), and held before it. `start-at` is a sample: the window opens a whole
        // number of samples before it.
        let pivot = match (w.hold_before, self.timeline.start_at) {
            (true, Some(s)) => Some((((s - t0) / dt).round() as usize).min(n - 1)),
            _ => None,
        };
        let mirror = |v: &mut [f64]| {
            if let Some(is) = pivot {
                for i in 0..is {
                    if let Some(&m) = v.get(2 * is - i) {
                        v[i] = m;
                    }
                }
            }
        };
        mirror(&mut raw);
        let kernel: Vec<f64> = {
            let k: Vec<f64> = (0..=2 * reach)
                .map(|i| {
                    let x = (i as f64 - reach as f64) * dt / sigma;
                    (-0.5 * x * x).exp()
                })
                .collect();
            let sum: f64 = k.iter().sum();
            k.into_iter().map(|v| v / sum).collect()
        };
        let smooth = |v: &[f64]| -> Vec<f64> {
            (0..v.len())
                .map(|i| {
                    kernel
                        .iter()
                        .enumerate()
                        .map(|(j, kv)| {
                            let idx = (i + j).saturating_sub(reach).min(v.len() - 1);
                            kv * v[idx]
                        })
                        .sum()
                })
                .collect()
        };
        let mut y = smooth(&raw);
        for _ in 0..12 {
            let excess: Vec<f64> = y.iter().zip(&raw).map(|(a, b)| (a - b).max(0.0)).collect();
            if excess.iter().fold(0.0f64, |m, &e| m.max(e)) < 1e-7 {
                break;
            }
            // Spread each excess over the kernel's reach before smoothing it, so the
            // correction covers the excess where it occurs.
            let mut spread: Vec<f64> = (0..n)
                .map(|i| {
                    let a = i.saturating_sub(reach);
                    let b = (i + reach).min(n - 1);
                    excess[a..=b].iter().fold(0.0f64, |m, &e| m.max(e))
                })
                .collect();
            mirror(&mut spread);
            let lower = smooth(&spread);
            for (v, d) in y.iter_mut().zip(&lower) {
                *v -= 1.05 * d + 1e-8;
            }
        }
        if let Some(is) = pivot {
            let hold = y[is];
            y[..is].fill(hold);
        }
        HeightTable {
            t0: w.from,
            dt,
            y: y[reach..n - reach].to_vec(),
            hold_before: w.hold_before,
            hold_after: w.hold_after,
            blend: tc,
        }
    }

    /// The resolved parameters.
    pub fn params(&self) -> &GaitParams {
        &self.params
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
    fn phase(&self, side: Side, t: f64) -> Phase {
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

    /// Stance-knee flexion target of the plant of cycle `k` at fraction `f` of its stance
    /// and time `t`, radians: the gait's curve, eased towards a relaxed standing knee as
    /// the walk starts or stops. The flexion into toe off is kept whole, so the first step
    /// leaves the ground like any other.
    fn knee_target(&self, side: Side, k: i64, f: f64, t: f64) -> f64 {
        let a = self.activity(t);
        let f = if self.is_final(side, k) {
            f.min(HEEL_OFF)
        } else if self.is_standing(side, k) {
            f.max(FOOT_FLAT)
        } else {
            f
        };
        let gait = self.stance_knee.eval(f);
        if a >= 1.0 {
            return gait;
        }
        if f < HEEL_OFF {
            STAND_KNEE + a * (gait - STAND_KNEE)
        } else {
            gait - (1.0 - a) * (self.stance_knee.eval(HEEL_OFF) - STAND_KNEE)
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
    fn plant(&self, side: Side, k: i64) -> DVec3 {
        DVec3::new(
            self.foot_x[side.index()],
            self.legs[side.index()].ankle_rest.y,
            self.plant_z(Self::step_index(side, k)),
        )
    }

    /// The stance foot of `side` in cycle `k`, `tau` seconds after heel strike.
    fn stance_foot(&self, side: Side, k: i64, tau: f64) -> FootTarget {
        let p = &self.params;
        let geo = &self.legs[side.index()];
        let plant = self.plant(side, k);
        let mut f = tau / p.t_stance;
        if self.is_standing(side, k) {
            // Standing already flat: no heel strike to roll down from.
            f = f.max(FOOT_FLAT);
        }
        if self.is_final(side, k) && f >= FOOT_FLAT {
            // Where the walk stops, the foot stays flat.
            f = FOOT_FLAT;
        }
        if f < FOOT_FLAT {
            let pitch = HEEL_STRIKE_PITCH * (1.0 - smoothstep(f / FOOT_FLAT));
            let rot = pitch_rotation(pitch);
            // The heel stays where it was with the foot flat: no sliding.
            return FootTarget {
                ankle: plant + geo.heel - rot * geo.heel,
                rotation: Some(rot),
                ankle_euler: DVec3::ZERO,
                toe_bend: 0.0,
                contact: Contact::Heel,
            };
        }
        if f < HEEL_OFF {
            return FootTarget {
                ankle: plant,
                rotation: Some(DQuat::IDENTITY),
                ankle_euler: DVec3::ZERO,
                toe_bend: 0.0,
                contact: Contact::Flat,
            };
        }
        self.rolled_foot(side, k, nominal_roll(f))
    }

    /// The foot of `side` in cycle `k` rolled forward by `roll` (0 = flat, 1 = the nominal
    /// toe-off configuration, more = further). The hind foot rolls over the ball while the
    /// toes stay flat; late in the roll the toes themselves tip about the toe tip, lifting
    /// the ball, which is what lets the knee flex towards toe off. The ball (while the toes
    /// are flat) and the toe tip never move: no sliding.
    fn rolled_foot(&self, side: Side, k: i64, roll: f64) -> FootTarget {
        let geo = &self.legs[side.index()];
        let plant = self.plant(side, k);
        let pitch = -TOE_OFF_PITCH * roll;
        let rot = pitch_rotation(pitch);
        let rock_start = nominal_roll(TOE_ROCK);
        let beta = TOE_ROCK_PITCH * smoothstep((roll - rock_start) / (1.0 - rock_start));
        let toes = pitch_rotation(-beta);
        let ball = plant + geo.toe + toes * (geo.ball - geo.toe);
        let ankle = ball - rot * geo.ball;
        FootTarget {
            ankle,
            rotation: Some(rot),
            ankle_euler: DVec3::ZERO,
            // Toe joint relative to the foot: rot⁻¹ · toes = R_x(pitch + β).
            toe_bend: -(pitch + beta),
            contact: Contact::Ball,
        }
    }

    /// The stance foot as the legs see it: in pre-swing (after the opposite heel strike)
    /// the foot rolls further than nominal when the trailing leg needs it to keep its knee
    /// flexing towards toe off instead of being pulled straight by the advancing pelvis.
    fn stance_foot_adjusted(&self, side: Side, k: i64, tau: f64, t: f64) -> FootTarget {
        self.stance_foot_with(side, k, tau, t, || self.pelvis(t))
    }

    /// [`stance_foot_adjusted`](Self::stance_foot_adjusted) with the pelvis at `t` given
    /// (evaluated only when the pre-swing roll needs it).
    fn stance_foot_with(
        &self,
        side: Side,
        k: i64,
        tau: f64,
        t: f64,
        pelvis: impl FnOnce() -> PelvisTarget,
    ) -> FootTarget {
        let p = &self.params;
        let nominal = self.stance_foot(side, k, tau);
        let f = tau / p.t_stance;
        // From heel off on (in single support the pelvis height already gives this leg its
        // knee target, so the roll only departs from nominal once the pelvis moves on to the
        // other leg: continuously).
        if f < HEEL_OFF || nominal.contact != Contact::Ball {
            return nominal;
        }
        let pelvis = pelvis();
        let hip = self.hip(side, &pelvis);
        let want = self.knee_distance(side, self.knee_target(side, k, f, t));
        let nominal_roll_f = nominal_roll(f);
        // The distance falls monotonically as the foot rolls: bisect for the roll, further
        // than nominal when the hip has moved away …
        let (mut lo, mut hi) = (nominal_roll_f, MAX_ROLL.max(nominal_roll_f));
        if hip.distance(nominal.ankle) <= want {
            let transition = self.is_standing(side, k)
                || self
                    .transient
                    .as_ref()
                    .is_some_and(|tr| tr.custom[side.index()].contains(&k));
            if !transition {
                return nominal;
            }
            // … or, in the steps of a start or a stop (the hip still, or again, nearly over
            // the foot), less: only as far as the knee needs to flex towards toe off, not
            // the full roll of a trailing leg, which would fold the knee past 60° on the
            // spot.
            if hip.distance(self.rolled_foot(side, k, 0.0).ankle) <= want {
                return self.rolled_foot(side, k, 0.0);
            }
            (lo, hi) = (0.0, nominal_roll_f);
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if hip.distance(self.rolled_foot(side, k, mid).ankle) > want {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.rolled_foot(side, k, hi)
    }

    /// Pelvis position and rotation without its height (y is the rest height).
    fn pelvis_flat(&self, t: f64) -> PelvisTarget {
        let p = &self.params;
        let w = std::f64::consts::TAU / p.t_cycle;
        let a = self.activity(t);
        // Phase within the steady pattern.
        let t = t - self.timeline.origin;
        PelvisTarget {
            position: DVec3::new(
                a * 0.5 * p.lateral_displacement * (w * (t - 0.28 * p.t_cycle)).cos(),
                self.root_rest.y,
                self.root_rest.z + self.travel(t + self.timeline.origin),
            ),
            // Left heel strike: the left hip is forward, the pelvis turned to the right.
            yaw: -a * p.pelvic_rotation * (w * t).cos(),
            // Peaks just after double support of the left foot (≈ 15 % of the cycle): the
            // right (swing) hip drops.
            list: a * p.pelvic_tilt * (w * t + 0.2 * std::f64::consts::PI).sin(),
        }
    }

    /// Root height at which the hip of `side` is `d` from the ankle `ankle`, given the
    /// pelvis without its height. Returns `None` when even a straight leg is too short
    /// horizontally.
    fn height_for(&self, side: Side, pelvis: &PelvisTarget, ankle: DVec3, d: f64) -> Option<f64> {
        let hip_off = pelvis.rotation() * self.legs[side.index()].hip_from_root;
        let hip_xz = DVec3::new(
            pelvis.position.x + hip_off.x,
            0.0,
            pelvis.position.z + hip_off.z,
        );
        let dx = hip_xz.x - ankle.x;
        let dz = hip_xz.z - ankle.z;
        let rem = d * d - dx * dx - dz * dz;
        (rem > 0.0).then(|| ankle.y + rem.sqrt() - hip_off.y)
    }

    fn knee_distance(&self, side: Side, flexion: f64) -> f64 {
        let rig = &self.legs[side.index()].rig;
        let (l1, l2) = (rig.upper_length(), rig.lower_length());
        (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * flexion.cos()).sqrt()
    }

    /// The pelvis at time `t`: compass gait with stance-knee flexion. Each foot in stance
    /// asks for the height that gives its knee the target flexion; during double support
    /// the two are blended from the trailing to the leading leg, and no stance leg is ever
    /// stretched past 99.5 % of its length.
    fn pelvis_raw(&self, t: f64) -> PelvisTarget {
        let p = &self.params;
        let mut pelvis = self.pelvis_flat(t);
        let mut weighted = 0.0;
        let mut weight = 0.0;
        let mut ceiling = f64::INFINITY;
        for side in Side::BOTH {
            // Never straighter than 5°: the knee must not snap straight (near full
            // extension 1 mm of reach is ~5° of knee).
            let l = self.knee_distance(side, 5f64.to_radians());
            let handover = 0.5 * p.t_ds;
            let (k, tau) = match self.phase(side, t) {
                Phase::Stance { k, tau } => (k, tau),
                Phase::Swing { k, since } => (k, since + p.t_stance),
            };
            let standing = self.is_standing(side, k);
            let last = self.is_final(side, k);
            if tau >= p.t_stance && !last {
                // A swing foot about to land already caps the height, so the leg reaches
                // its landing point with the knee bent and the pelvis settles into double
                // support instead of dropping at heel strike.
                let remaining = p.t_cycle - tau;
                let lead = 0.4 * p.t_swing;
                if remaining < lead {
                    let landing = self.stance_foot(side, k + 1, 0.0);
                    if let Some(y) = self.height_for(side, &pelvis, landing.ankle, l) {
                        ceiling = ceiling.min(y + 0.3 * smoothstep(remaining / lead).powi(2));
                    }
                }
                continue;
            }
            let foot = self.stance_foot(side, k, tau);
            let knee = self.knee_target(side, k, tau / p.t_stance, t);
            let d = self.knee_distance(side, knee);
            // The weight passes to the leading leg in the first half of double support (a
            // foot standing still before a start is loaded already, and one where the walk
            // stops keeps its load).
            let w = if tau < handover && !standing {
                smoothstep(tau / handover)
            } else if tau > p.t_step && !last {
                1.0 - smoothstep((tau - p.t_step) / handover)
            } else {
                1.0
            };
            if let Some(y) = self.height_for(side, &pelvis, foot.ankle, d) {
                weighted += w * y;
                weight += w;
            }
            // A trailing leg in pre-swing rolls its foot as far as it needs (see
            // `stance_foot_adjusted`), so its cap is lifted out of the way, smoothly, once the
            // other foot is down.
            if let Some(y) = self.height_for(side, &pelvis, foot.ankle, l) {
                let release = if last {
                    0.0
                } else {
                    0.3 * smoothstep((tau - p.t_step) / handover)
                };
                ceiling = ceiling.min(y + release);
            }
        }
        let mut y = if weight > 0.0 {
            weighted / weight
        } else {
            self.root_rest.y
        };
        if ceiling.is_finite() {
            // A smooth minimum (within 1 mm of the hard one), so the pelvis never kinks.
            let k = 0.001;
            y = 0.5 * (y + ceiling - ((y - ceiling).powi(2) + k * k).sqrt());
        }
        pelvis.position.y = y;
        pelvis
    }

    /// The pelvis at time `t` (world, m and rad). Its height is the legs' constraint
    /// height (compass gait with stance-knee flexion and reach caps) low-passed over the
    /// cycle (a Fourier series of [`HEIGHT_HARMONICS`] harmonics fitted at load time),
    /// lowered by the largest amount the smoothing rose above a leg's reach: smooth to
    /// every derivative, and every leg target stays reachable. Around a start or a stop the
    /// same constraint height smoothed in time takes over, cross-faded over a cycle.
    pub fn pelvis(&self, t: f64) -> PelvisTarget {
        #[cfg(test)]
        counts::PELVIS.with(|c| c.set(c.get() + 1));
        let mut pelvis = self.pelvis_flat(t);
        let w = std::f64::consts::TAU / self.params.t_cycle;
        let phase = t - self.timeline.origin;
        let mut y = self.height_series[0];
        for k in 1..=HEIGHT_HARMONICS {
            let (s, c) = (k as f64 * w * phase).sin_cos();
            y += self.height_series[2 * k - 1] * c + self.height_series[2 * k] * s;
        }
        if let Some(tr) = &self.transient {
            for table in &tr.heights {
                if let Some((yt, wt)) = table.eval(t) {
                    y += (yt - y) * wt;
                    break;
                }
            }
        }
        pelvis.position.y = y;
        pelvis
    }

    /// Fits the pelvis height series to the raw constraint height over one cycle.
    fn fit_height(&mut self) {
        let n = 256;
        let tc = self.params.t_cycle;
        let w = std::f64::consts::TAU / tc;
        let o = self.timeline.origin;
        let raw: Vec<f64> = (0..n)
            .map(|i| self.pelvis_raw(o + i as f64 * tc / n as f64).position.y)
            .collect();
        let mut coef = vec![0.0; 2 * HEIGHT_HARMONICS + 1];
        coef[0] = raw.iter().sum::<f64>() / n as f64;
        for k in 1..=HEIGHT_HARMONICS {
            let (mut a, mut b) = (0.0, 0.0);
            for (i, y) in raw.iter().enumerate() {
                let (s, c) = (k as f64 * w * i as f64 * tc / n as f64).sin_cos();
                a += y * c;
                b += y * s;
            }
            coef[2 * k - 1] = 2.0 * a / n as f64;
            coef[2 * k] = 2.0 * b / n as f64;
        }
        self.height_series = coef;
        // The raw height never exceeds a leg's reach; where the smooth one does, lower it.
        let over = (0..n)
            .map(|i| self.pelvis(o + i as f64 * tc / n as f64).position.y - raw[i])
            .fold(0.0f64, f64::max);
        self.height_series[0] -= over;
    }

    /// Hip centre of `side` for a pelvis (world, m).
    pub fn hip(&self, side: Side, pelvis: &PelvisTarget) -> DVec3 {
        pelvis.position + pelvis.rotation() * self.legs[side.index()].hip_from_root
    }

    /// The foot of `side` at time `t` (for measuring; a frame uses [`WalkPlan::sample`],
    /// which evaluates the pelvis and solves each leg once).
    pub fn foot(&self, side: Side, t: f64) -> FootTarget {
        match self.phase(side, t) {
            Phase::Stance { k, tau } => self.stance_foot_adjusted(side, k, tau, t),
            Phase::Swing { k, since } => {
                let (sw, shift) = self.swing_of(side, k);
                self.swing_target(side, sw, since, t, shift)
            }
        }
    }

    /// The swing that leaves the plant of cycle `k` of `side`, and how far it is moved
    /// forward from the path it was built on.
    fn swing_of(&self, side: Side, k: i64) -> (&SwingPath, DVec3) {
        if let Some(sw) = self
            .transient
            .as_ref()
            .and_then(|tr| tr.swings[side.index()].get(&k))
        {
            return (sw, DVec3::ZERO);
        }
        let shift = DVec3::new(0.0, 0.0, 2.0 * self.params.step_length * k as f64);
        (&self.swing[side.index()], shift)
    }

    /// The sampling job of one instant: fills `out` with the pelvis, both feet and both
    /// leg solutions at `t` seconds. The pelvis is evaluated once and each leg's IK solved
    /// once (a swing foot's orientation depends on its own leg's solution, which is then
    /// re-oriented, not solved again). Allocates nothing once `out` has been used.
    pub fn sample(&self, t: f64, out: &mut WalkSample) {
        out.t = t;
        out.pelvis = self.pelvis(t);
        let pelvis = out.pelvis;
        for side in Side::BOTH {
            let i = side.index();
            let sol = &mut out.legs[i];
            out.feet[i] = match self.phase(side, t) {
                Phase::Stance { k, tau } => {
                    let foot = self.stance_foot_with(side, k, tau, t, || pelvis);
                    self.solve_leg(side, &pelvis, &foot, sol);
                    foot
                }
                Phase::Swing { k, since } => {
                    let (sw, shift) = self.swing_of(side, k);
                    let foot = self.swing_target_with(side, sw, since, shift, &pelvis, sol);
                    // The solution's position part is the foot's; its end rotation becomes
                    // the foot's orientation (what a solve with that goal gives).
                    if let Some(r) = foot.rotation {
                        self.legs[i]
                            .rig
                            .orient_end(pelvis.rotation().inverse() * r, sol);
                    }
                    foot
                }
            };
        }
    }

    /// The swing foot `since` seconds after toe off, at absolute time `t`, with the path
    /// moved by `shift`. The foot keeps its toe-off orientation as it leaves the ground and
    /// settles into its heel-strike orientation before landing, blending in between into the
    /// shank-relative ankle curve: the toe never scuffs and the heel lands without slapping.
    fn swing_target(
        &self,
        side: Side,
        sw: &SwingPath,
        since: f64,
        t: f64,
        shift: DVec3,
    ) -> FootTarget {
        let mut sol = LimbSolution::default();
        self.swing_target_with(side, sw, since, shift, &self.pelvis(t), &mut sol)
    }

    /// [`swing_target`](Self::swing_target) for a given pelvis; `sol` receives the leg's
    /// solution for the ankle with the foot rigid on the shank.
    fn swing_target_with(
        &self,
        side: Side,
        sw: &SwingPath,
        since: f64,
        shift: DVec3,
        pelvis: &PelvisTarget,
        sol: &mut LimbSolution,
    ) -> FootTarget {
        let p = &self.params;
        let s = sw.s0 + sw.timing.distance(since);
        let ankle = sw.table.spline().eval(sw.table.param_at(s)) + shift;
        let ankle_e = sw.ankle_euler.eval(since);
        let free = FootTarget {
            ankle,
            rotation: None,
            ankle_euler: ankle_e,
            toe_bend: 0.0,
            contact: Contact::Swing,
        };
        self.solve_leg(side, pelvis, &free, sol);
        let relative = pelvis.rotation() * swing_foot_rotation(sol, ankle_e);
        let sigma = since / p.t_swing;
        let leave = smoothstep(sigma / 0.3);
        let land = smoothstep((sigma - 0.8) / 0.2);
        let rotation = sw
            .foot_at_toe_off
            .slerp(relative, leave)
            .slerp(sw.foot_at_heel_strike, land);
        // The toes stay bent until the toe tip is clear of the ground, then relax.
        let toe_release = ((since - 0.1 * p.t_swing) / (0.35 * p.t_swing)).clamp(0.0, 1.0);
        FootTarget {
            ankle,
            rotation: Some(rotation),
            ankle_euler: ankle_e,
            toe_bend: sw.toe_bend_at_toe_off * (1.0 - smoothstep(toe_release)),
            contact: Contact::Swing,
        }
    }

    /// The leg rig of `side` (for the animator's IK).
    pub fn rig(&self, side: Side) -> &LimbRig {
        &self.legs[side.index()].rig
    }

    /// Heel, ball and toe contact points relative to the ankle at rest (model space, m).
    pub fn foot_points(&self, side: Side) -> [DVec3; 3] {
        let g = &self.legs[side.index()];
        [g.heel, g.ball, g.toe]
    }

    /// Solves the leg of `side` for an ankle target with the knee forward (ψ = 0 about +Z).
    /// Positions world; returns the solution in the pelvis (limb) frame.
    pub fn solve_leg(
        &self,
        side: Side,
        pelvis: &PelvisTarget,
        foot: &FootTarget,
        out: &mut LimbSolution,
    ) {
        #[cfg(test)]
        counts::LEG_SOLVES.with(|c| c.set(c.get() + 1));
        let prot = pelvis.rotation();
        let hip = self.hip(side, pelvis);
        let inv = prot.inverse();
        let goal = LimbGoal {
            target: Target::End(inv * (foot.ankle - hip)),
            orientation: match foot.rotation {
                Some(r) => EndOrientation::Full(inv * r),
                None => EndOrientation::Rigid,
            },
            swivel: Swivel::Angle(0.0),
            apply_limits: false,
            transport_frame: false,
        };
        // Inputs are finite by construction; a failure leaves `out` at its previous value.
        let _ = self.legs[side.index()].rig.solve(&goal, out);
    }

    /// Builds the swing of `side` that leaves the plant of cycle `k`: toe off → next heel
    /// strike.
    fn build_swing(&self, side: Side, k: i64) -> Result<SwingPath, PlanError> {
        let p = self.params;
        let h = p.body_height;
        let geo = &self.legs[side.index()];
        let t_hs0 = self.first_heel_strike(side) + k as f64 * p.t_cycle;
        let t_to = t_hs0 + p.t_stance;
        let t_hs1 = t_hs0 + p.t_cycle;
        let foot_to = self.stance_foot_adjusted(side, k, p.t_stance - 1e-9, t_to - 1e-9);
        let a_to = foot_to.ankle;
        let a_hs = self.stance_foot(side, k + 1, 0.0).ankle;
        // The ankle's velocity at the end of stance (the pre-swing roll may still be moving).
        let dt_v = 1e-5;
        let v_to = (a_to
            - self
                .stance_foot_adjusted(side, k, p.t_stance - dt_v, t_to - dt_v)
                .ankle)
            / dt_v;
        // Leg configurations through the swing, in the sagittal plane: the thigh's angle
        // from the vertical moves from its toe-off value to its heel-strike value by the
        // fractions `hip`, and the knee flexes by `bump` (degrees, scaled with speed) on top
        // of a blend from its toe-off to its heel-strike flexion by the fractions `knee` —
        // the shape of adult normal walking (hip: fast early, done by 75 % of the swing;
        // knee: peak ~30 %, extended by ~80 %, so the thigh does not have to reach past its
        // heel-strike angle with a bent knee).
        let speed = (p.velocity / 1.3).clamp(0.4, 1.8);
        // A short swing (the steps of a start or a stop) flexes the knee less: the foot
        // only needs to clear the ground over a shorter distance.
        let shorter = match &self.transient {
            Some(_) => (a_to.distance(a_hs) / self.steady_swing_len[side.index()]).clamp(0.25, 1.0),
            None => 1.0,
        };
        let knee_scale = (0.85 + 0.15 * speed) * shorter;
        let keys: [(f64, f64, f64, f64); 6] = [
            (0.15, 0.36, 0.2, 26.2),
            (0.30, 0.62, 0.45, 36.6),
            (0.45, 0.85, 0.75, 37.3),
            (0.60, 0.96, 0.92, 24.0),
            (0.75, 1.0, 1.0, 3.0),
            (0.88, 1.0, 1.0, 0.0),
        ];
        let l1 = geo.rig.upper_length();
        let l2 = geo.rig.lower_length();
        let sagittal = |hip: DVec3, ankle: DVec3| -> (f64, f64) {
            let dz = ankle.z - hip.z;
            let dy = ankle.y - hip.y;
            let d = (dz * dz + dy * dy)
                .sqrt()
                .clamp((l1 - l2).abs() + 1e-9, l1 + l2);
            let knee = std::f64::consts::PI
                - ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2))
                    .clamp(-1.0, 1.0)
                    .acos();
            let alpha = ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d))
                .clamp(-1.0, 1.0)
                .acos();
            (dz.atan2(-dy) + alpha, knee)
        };
        let (thigh0, knee0) = sagittal(self.hip(side, &self.pelvis(t_to)), a_to);
        let (thigh1, knee1) = sagittal(self.hip(side, &self.pelvis(t_hs1)), a_hs);
        let mut interior: Vec<DVec3> = keys
            .iter()
            .map(|&(sigma, hip_frac, knee_frac, bump)| {
                let t = t_to + sigma * p.t_swing;
                let hip = self.hip(side, &self.pelvis(t));
                let a = thigh0 + (thigh1 - thigh0) * hip_frac;
                let knee = knee0 + (knee1 - knee0) * knee_frac + (bump * knee_scale).to_radians();
                // Never nearly straight in the air: near full extension the knee angle is
                // ill-conditioned (1 mm of reach is ~5°) and would snap.
                let b = a - knee.max(8f64.to_radians());
                let q = hip
                    + DVec3::new(
                        0.0,
                        -a.cos() * l1 - b.cos() * l2,
                        a.sin() * l1 + b.sin() * l2,
                    );
                DVec3::new(self.foot_x[side.index()], q.y, q.z)
            })
            .collect();
        // The foot only ever moves forward in the air: a path that doubled back would turn
        // the ankle's velocity round in an instant.
        for i in 0..interior.len() {
            let prev = if i == 0 { a_to.z } else { interior[i - 1].z };
            let floor = prev + 0.02 * h / 1.75;
            interior[i].z = interior[i].z.max(floor).min(a_hs.z - 0.01 * h / 1.75);
        }
        let sigmas: Vec<f64> = keys.iter().map(|k| k.0).collect();
        let mut swing =
            self.swing_from(side, k, a_to, &interior, &sigmas, a_hs, v_to, t_to, t_hs1)?;
        // Clearance: lift the interior control points until the lowest point of the foot
        // stays above the clearance in mid swing.
        for _ in 0..6 {
            let mut lift = vec![0.0f64; interior.len()];
            let mut any = false;
            for n in 1..40 {
                let sigma = n as f64 / 40.0;
                if !(0.1..=0.94).contains(&sigma) {
                    continue;
                }
                let t = t_to + sigma * p.t_swing;
                let low = self.lowest_swing_point(side, &swing, t, t_to);
                // Full clearance through mid swing, less as the heel comes down to land.
                // The toe leaves the ground gradually: ramp the requirement in.
                let wanted = CLEARANCE
                    * h
                    * ((sigma - 0.1) / 0.2).clamp(0.0, 1.0)
                    * (1.0 - 0.75 * ((sigma - 0.65) / 0.29).clamp(0.0, 1.0));
                let deficit = wanted - low;
                if deficit > 0.0 {
                    any = true;
                    for (i, &ks) in sigmas.iter().enumerate() {
                        let wgt = (1.0 - (ks - sigma).abs() / 0.25).max(0.0);
                        lift[i] = lift[i].max(deficit * wgt * 1.2);
                    }
                }
            }
            if !any {
                break;
            }
            for (pt, dy) in interior.iter_mut().zip(&lift) {
                pt.y += dy;
            }
            swing = self.swing_from(side, k, a_to, &interior, &sigmas, a_hs, v_to, t_to, t_hs1)?;
        }
        Ok(swing)
    }

    #[allow(clippy::too_many_arguments)]
    fn swing_from(
        &self,
        side: Side,
        k: i64,
        a_to: DVec3,
        interior: &[DVec3],
        sigmas: &[f64],
        a_hs: DVec3,
        v_to: DVec3,
        t_to: f64,
        t_hs1: f64,
    ) -> Result<SwingPath, PlanError> {
        let p = self.params;
        // Phantom end points make the path leave toe off upwards-forwards and arrive at heel
        // strike along the ground, without affecting the points it passes through.
        // The toe lifts before it travels: the path leaves toe off steeply upwards.
        // Leave toe off along the ankle's own velocity at the end of stance (upwards when
        // the foot stops there), so position and velocity are continuous.
        let leave = (v_to.normalize_or(DVec3::Y) + DVec3::Y * 3.0).normalize();
        let lead = interior[0] - leave * (2.0 * interior[0].distance(a_to));
        // The tangent at heel strike is parallel to `trail − last interior point`: place the
        // phantom so the ankle comes down onto the heel nearly vertically and the heel does
        // not graze the ground before it strikes.
        let before = interior.last().copied().unwrap_or(a_to);
        let trail =
            before + DVec3::new(0.0, -1.0, 0.25).normalize() * (2.0 * a_hs.distance(before));
        let mut pts = vec![lead, a_to];
        pts.extend_from_slice(interior);
        pts.push(a_hs);
        pts.push(trail);
        let spline = CardinalSpline::new(&pts, 0.0)?;
        let table = ArcLengthTable::new(spline, 1e-9)?;
        let s0 = table.length_at(1.0);
        let s1 = table.length_at((pts.len() - 2) as f64);
        let timing = fit_velocity(&table, sigmas, p.t_swing, v_to.length())?;
        // The timing must cover the path exactly, or the foot would jump at heel strike.
        if (timing.total_distance() - (s1 - s0)).abs() > 1e-9 {
            return Err(PlanError::Curve(CurveError::LengthMismatch {
                path_length: s1 - s0,
                curve_distance: timing.total_distance(),
                tolerance: 1e-9,
            }));
        }
        // Ankle: from its toe-off rotation, plantarflexed early in swing, to neutral by mid
        // swing and to its heel-strike rotation; both ends measured on the IK solutions so
        // the foot turns continuously through toe off and heel strike.
        let euler_at = |t: f64| -> DVec3 {
            let pelvis = self.pelvis(t);
            let foot = self.foot_nominal(side, t);
            let mut sol = LimbSolution::default();
            self.solve_leg(side, &pelvis, &foot, &mut sol);
            ankle_euler(&sol)
        };
        let e0 = euler_at(t_to - 1e-9);
        let e1 = euler_at(t_hs1 + 1e-9);
        // Neutral (the rest angle, foot square to the shank) from early swing on, for
        // clearance, as real ankles do.
        let ankle_euler = TimedCardinal::new(
            &[
                // Held keys at both ends: the foot leaves and lands without turning, so
                // neither the toe at toe off nor the heel at heel strike scuffs.
                (0.0, e0),
                (0.05 * p.t_swing, e0),
                (0.3 * p.t_swing, DVec3::ZERO),
                (0.6 * p.t_swing, DVec3::new(-10f64.to_radians(), 0.0, 0.0)),
                (0.95 * p.t_swing, e1),
                (p.t_swing, e1),
            ],
            0.0,
        )?;
        Ok(SwingPath {
            table,
            s0,
            timing,
            ankle_euler,
            toe_bend_at_toe_off: self
                .stance_foot_adjusted(side, k, p.t_stance - 1e-9, t_to - 1e-9)
                .toe_bend,
            foot_at_toe_off: self
                .stance_foot_adjusted(side, k, p.t_stance - 1e-9, t_to - 1e-9)
                .rotation
                .unwrap_or(DQuat::IDENTITY),
            foot_at_heel_strike: self
                .stance_foot(side, k + 1, 0.0)
                .rotation
                .unwrap_or(DQuat::IDENTITY),
        })
    }

    /// The stance foot at `t` regardless of phase (for measuring the ends of a swing).
    fn foot_nominal(&self, side: Side, t: f64) -> FootTarget {
        let p = &self.params;
        match self.phase(side, t) {
            Phase::Stance { k, tau } => self.stance_foot_adjusted(side, k, tau, t),
            Phase::Swing { k, since } => {
                self.stance_foot_adjusted(side, k, p.t_stance - 1e-9, t - since - 1e-9)
            }
        }
    }

    fn lowest_swing_point(&self, side: Side, swing: &SwingPath, t: f64, t_to: f64) -> f64 {
        let since = t - t_to;
        let foot = self.swing_target(side, swing, since, t, DVec3::ZERO);
        let rot = foot.rotation.unwrap_or(DQuat::IDENTITY);
        self.foot_points(side)
            .iter()
            .map(|q| (foot.ankle + rot * *q).y)
            .fold(f64::INFINITY, f64::min)
    }
}

/// The foot's rotation (limb frame) in swing: the shank's rotation followed by the ankle's
/// local rotation (YXZ Euler angles x, y, z).
pub fn swing_foot_rotation(sol: &LimbSolution, ankle: DVec3) -> DQuat {
    sol.root_rot * sol.mid_rot * euler_quat(ankle)
}

/// The swing's velocity curve (the paper's straight-line pieces): zero at toe off and at
/// heel strike (ease in, ease out), with a key at each interior control point's time
/// (evenly spread through the swing) whose speeds are the least-squares fit that makes the
/// ankle pass each control point when the leg configuration it came from is due. The curve
/// is then scaled so its distance is exactly the path's length.
fn fit_velocity(
    table: &ArcLengthTable<DVec3>,
    sigmas: &[f64],
    t_swing: f64,
    v_start: f64,
) -> Result<VelocityCurve, CurveError> {
    // Real points sit at spline parameters 1 ..= interior + 2 (0 and the last are phantoms).
    let n_seg = sigmas.len() + 1;
    let mut times = vec![0.0];
    times.extend(sigmas.iter().map(|s| s * t_swing));
    times.push(t_swing);
    let seg: Vec<f64> = (0..n_seg)
        .map(|i| table.length_at((i + 2) as f64) - table.length_at((i + 1) as f64))
        .collect();
    // Unknown speeds v_1..v_{n_seg-1} (v_0 = v_n = 0). Segment i covers
    // (v_i + v_{i+1}) dt / 2 = seg_i. Normal equations of this bidiagonal system, solved by
    // Gauss elimination on the small dense matrix.
    let m = n_seg - 1;
    let mut a = vec![vec![0.0; m]; m];
    let mut b = vec![0.0; m];
    for (i, &len) in seg.iter().enumerate() {
        let dt = times[i + 1] - times[i];
        // The known start speed covers part of the first segment.
        let len = if i == 0 {
            len - 0.5 * dt * v_start
        } else {
            len
        };
        // Row of segment i: coefficients on v_i and v_{i+1} (indices shifted by 1).
        let cols: Vec<usize> = [i.checked_sub(1), (i < m).then_some(i)]
            .into_iter()
            .flatten()
            .collect();
        for &r in &cols {
            for &c in &cols {
                a[r][c] += 0.25 * dt * dt;
            }
            b[r] += 0.5 * dt * len;
        }
    }
    // Smoothness: penalise the second differences of the speeds, so the ankle speeds up
    // once and slows down once (one hump, as in the paper's Fig. 1) rather than following
    // every control point's spacing with a sawtooth.
    let dt_mean = t_swing / n_seg as f64;
    let lambda = 0.5 * dt_mean * dt_mean;
    for j in 1..m.saturating_sub(1) {
        let idx = [j - 1, j, j + 1];
        let c = [1.0, -2.0, 1.0];
        for (r, cr) in idx.iter().zip(c) {
            for (k, ck) in idx.iter().zip(c) {
                a[*r][*k] += lambda * cr * ck;
            }
        }
    }
    for col in 0..m {
        let pivot = a[col][col];
        if pivot.abs() < 1e-300 {
            continue;
        }
        for row in col + 1..m {
            let f = a[row][col] / pivot;
            let (upper, lower) = a.split_at_mut(row);
            for (x, y) in lower[0][col..m].iter_mut().zip(&upper[col][col..m]) {
                *x -= f * y;
            }
            b[row] -= f * b[col];
        }
    }
    let mut v = vec![0.0; m];
    for row in (0..m).rev() {
        let mut acc = b[row];
        for k in row + 1..m {
            acc -= a[row][k] * v[k];
        }
        v[row] = if a[row][row].abs() > 1e-300 {
            acc / a[row][row]
        } else {
            0.0
        };
    }
    let mut keys = vec![(0.0, v_start)];
    for (i, vi) in v.iter().enumerate() {
        keys.push((times[i + 1], vi.max(0.0)));
    }
    keys.push((t_swing, 0.0));
    // Make the distance exactly the path's length: spread the remainder over the interior
    // speeds (each covers half of its two neighbouring intervals).
    let total: f64 = keys
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum();
    let want: f64 = seg.iter().sum();
    let n = times.len();
    let weight = 0.5 * (times[n - 1] + times[n - 2] - times[1] - times[0]);
    let delta = if weight > 0.0 {
        (want - total) / weight
    } else {
        0.0
    };
    let last = keys.len() - 1;
    if keys[1..last].iter().all(|k| k.1 + delta >= 0.0) {
        for key in keys.iter_mut().take(last).skip(1) {
            key.1 += delta;
        }
    } else {
        // A short swing that leaves toe off fast (the steps of a stop): shifting every
        // speed down would run backwards, so scale the interior speeds instead. Their share
        // of the distance is linear in them; the start speed's share is fixed.
        let start_share = 0.5 * keys[0].1 * (keys[1].0 - keys[0].0);
        let interior: f64 = total - start_share;
        if want > start_share && interior > 0.0 {
            let k = (want - start_share) / interior;
            for key in keys.iter_mut().take(last).skip(1) {
                key.1 *= k;
            }
        } else {
            // Even stopping at the first key would overshoot: slow the start too (the
            // only case where the speed is not continuous at toe off).
            let k = want / start_share.max(1e-12);
            keys[0].1 *= k;
            for key in keys.iter_mut().take(last).skip(1) {
                key.1 = 0.0;
            }
        }
    }
    VelocityCurve::new(&keys)
}

/// YXZ Euler angles (x, y, z) → rotation, the project's convention.
pub fn euler_quat(e: DVec3) -> DQuat {
    DQuat::from_euler(glam::EulerRot::YXZ, e.y, e.x, e.z)
}

/// The ankle's local rotation of a solution as YXZ Euler angles (x, y, z).
pub fn ankle_euler(sol: &LimbSolution) -> DVec3 {
    let (y, x, z) = sol.end_rot.to_euler(glam::EulerRot::YXZ);
    DVec3::new(x, y, z)
}

fn placeholder_swing() -> Result<SwingPath, PlanError> {
    let spline = CardinalSpline::new(&[DVec3::ZERO, DVec3::Z], 0.0)?;
    let table = ArcLengthTable::new(spline, 1e-9)?;
    Ok(SwingPath {
        table,
        s0: 0.0,
        timing: VelocityCurve::new(&[(0.0, 0.0), (1.0, 0.0)])?,
        ankle_euler: TimedCardinal::new(&[(0.0, DVec3::ZERO), (1.0, DVec3::ZERO)], 0.0)?,
        toe_bend_at_toe_off: 0.0,
        foot_at_toe_off: DQuat::IDENTITY,
        foot_at_heel_strike: DQuat::IDENTITY,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene;

    fn plan_of(xml: &str) -> WalkPlan {
        let sc = scene::parse(
            xml.as_bytes(),
            std::path::Path::new("t.xml"),
            std::path::Path::new("."),
        )
        .expect("scene");
        WalkPlan::new(&sc.skeleton, sc.walk.expect("walk").params).expect("plan")
    }

    const STEADY: &str = r#"<scene duration="4"><walk velocity="1.3"/></scene>"#;
    const START_STOP: &str = r#"<scene duration="8"><walk velocity="1.3" start="standing" start-at="0.5" stop-at="4"/></scene>"#;

    #[test]
    fn a_sample_evaluates_the_pelvis_once_and_solves_each_leg_once() {
        for xml in [STEADY, START_STOP] {
            let plan = plan_of(xml);
            let mut s = WalkSample::default();
            for i in 0..800 {
                let t = i as f64 * 0.01;
                let p0 = counts::PELVIS.with(|c| c.get());
                let l0 = counts::LEG_SOLVES.with(|c| c.get());
                plan.sample(t, &mut s);
                assert_eq!(counts::PELVIS.with(|c| c.get()) - p0, 1, "t = {t}");
                assert_eq!(counts::LEG_SOLVES.with(|c| c.get()) - l0, 2, "t = {t}");
            }
        }
    }

    #[test]
    fn a_sample_is_what_the_separate_queries_give() {
        // The sampling job reuses one pelvis and re-orients the swing leg's solution instead
        // of solving again: the results must be the separate evaluations' to the bit.
        for xml in [STEADY, START_STOP] {
            let plan = plan_of(xml);
            let mut s = WalkSample::default();
            for i in 0..800 {
                let t = i as f64 * 0.01;
                plan.sample(t, &mut s);
                let pelvis = plan.pelvis(t);
                assert_eq!(s.pelvis, pelvis);
                for side in Side::BOTH {
                    let foot = plan.foot(side, t);
                    assert_eq!(s.feet[side.index()], foot, "t = {t} {side:?}");
                    let mut sol = LimbSolution::default();
                    plan.solve_leg(side, &pelvis, &foot, &mut sol);
                    let got = &s.legs[side.index()];
                    assert_eq!(got.root_rot, sol.root_rot, "t = {t} {side:?}");
                    assert_eq!(got.mid_rot, sol.mid_rot, "t = {t} {side:?}");
                    assert_eq!(got.end_rot, sol.end_rot, "t = {t} {side:?}");
                }
            }
        }
    }
}
