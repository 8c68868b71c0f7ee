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
//!
//! The plan is split by concern, each part an `impl WalkPlan` of its own:
//! * `steps`: the footsteps (plants, step indices, each foot's phase and cycle, the
//!   standing and final plants of a start and a stop);
//! * `stance`: the stance foot (heel, ball and toe rocker, the pre-swing roll as the legs
//!   need it) and the stance-knee target;
//! * `pelvis`: the pelvis (forward travel, the gait determinants, the constraint height
//!   and its Fourier series);
//! * `swing`: the swing paths (Cardinal splines timed by fitted velocity curves,
//!   [`crate::curves::fit_velocity`]) and the swing foot;
//! * `transient`: the overrides around a start and a stop (their windows, travel curves,
//!   height tables and the swings built for them).

use glam::{DQuat, DVec3};

use super::params::GaitParams;
use super::transition::Timeline;
use crate::curves::{CurveError, TimedCardinal};
use crate::ik::{EndOrientation, LimbGoal, LimbLimits, LimbRig, LimbSolution, Swivel, Target};
use crate::skeleton::{Side, Skeleton};

mod ground;
mod pelvis;
mod routed;
mod speed;
mod stance;
mod steps;
mod swing;
#[cfg(test)]
mod testkit;
mod transient;
mod turning;

pub use pelvis::HEIGHT_HARMONICS;
pub use routed::{HEAD_LEAD, TRUNK_LEAD};
pub use speed::{SteadyStretch, CHANGE_FRACTIONS};
pub use swing::swing_foot_rotation;

use steps::Phase;
use swing::SwingPath;
use transient::Transient;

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

/// The whole walk as functions of time.
#[derive(Debug, Clone)]
pub struct WalkPlan {
    params: GaitParams,
    root_rest: DVec3,
    legs: [LegGeometry; 2],
    /// Stance knee flexion target by fraction of stance, radians.
    stance_knee: TimedCardinal<f64>,
    /// The steady pattern's pre-swing roll of each foot by fraction of stance (heel off to
    /// toe off), by [`Side::index`]; `None` while it is being built.
    preswing_roll: [Option<crate::curves::DistanceCurve>; 2],
    /// Fraction of stance after heel off where the knee target is least (it only grows
    /// after it, so the pre-swing roll aimed at it never rolls back).
    stance_knee_min_f: f64,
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
    /// The route the walk follows (`None`: path space is the world).
    warp: Option<Box<routed::Warp>>,
    /// Speed changes: the walk's steady stretches and the changes between them; `None`
    /// for a walk at one speed (this plan is then the whole walk; with changes it is the
    /// first stretch's pattern, and the public queries go to the stretches).
    speed: Option<Box<speed::SpeedPlan>>,
    /// The walk on a terrain that is not flat ([`WalkPlan::on_ground`]); `None` on flat
    /// ground, where no terrain code runs.
    ground: Option<Box<ground::GroundWalk>>,
    /// Turns on the spot ([`WalkPlan::with_turns`]); `None` without any.
    turns: Option<Box<turning::Turns>>,
}

fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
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
    /// The terrain asks for what the figure cannot walk (a foot longer than a tread, a
    /// leg too short for a riser): the feature, the bound and the shortfall.
    #[error("{0}")]
    Terrain(String),
    /// A curve could not be built (a bug if it happens with validated parameters).
    #[error("curve: {0}")]
    Curve(#[from] CurveError),
    /// The walk cannot follow its route.
    #[error("route: {0}")]
    Route(String),
    /// A speed key's timing clashes with the start, the stop or another key.
    #[error("{message}")]
    Speed {
        /// Index of the key (the walk's `<speed>` children, in order).
        index: usize,
        /// What clashes, with the valid range.
        message: String,
        /// For a stop too soon after the last change: the earliest valid `stop-at`, s.
        earliest_stop: Option<f64>,
    },
    /// A turn on the spot falls where the figure does not stand, or overlaps another.
    #[error("{message}")]
    Turn {
        /// Index of the turn (the walk's `<turn>` children, in order).
        index: usize,
        /// What clashes, with the valid times.
        message: String,
    },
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
            let limits = skeleton.limits();
            let rig = LimbRig::new(rest[leg.hip], rest[leg.knee], a, DVec3::Z)
                .and_then(|r| r.with_reference(DVec3::Z, Some(DVec3::NEG_Y)))
                .and_then(|r| {
                    r.with_limits(LimbLimits {
                        root: limits[leg.hip].to_ik(),
                        mid: limits[leg.knee].to_ik(),
                        end: limits[leg.ankle].to_ik(),
                    })
                })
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
        let stance_knee = stance::stance_knee_curve(params.velocity)?;
        let stance_knee_min_f = stance::least_knee_after_heel_off(&stance_knee);
        let timeline = Timeline::new(&params, params.start_at, params.stop_at);
        let mut plan = WalkPlan {
            params,
            root_rest,
            legs,
            stance_knee,
            stance_knee_min_f,
            preswing_roll: [None, None],
            plant_z0: 0.0,
            foot_x: steps::foot_x(params.body_height),
            swing: [swing::placeholder()?, swing::placeholder()?],
            height_series: vec![root_rest.y],
            steady_swing_len: [0.0; 2],
            timeline,
            offset: 0.0,
            transient: None,
            warp: None,
            speed: None,
            ground: None,
            turns: None,
        };
        plan.place_steps();
        plan.fit_height();
        plan.build_preswing_rolls()?;
        plan.build_steady_swings()?;
        if !timeline.is_steady() {
            plan.build_transient()?;
        }
        Ok(plan)
    }

    /// Builds the plan of a walk whose speed changes at `keys` (in increasing time, each
    /// resolved by the laws: [`crate::gait::SpeedKey`]); with no keys, [`WalkPlan::new`].
    /// A key's timing against the standing start, the stop and the other keys is checked
    /// here ([`PlanError::Speed`] names the key and the valid range).
    pub fn with_speed_keys(
        skeleton: &Skeleton,
        params: GaitParams,
        keys: &[crate::gait::SpeedKey],
    ) -> Result<WalkPlan, PlanError> {
        if keys.is_empty() {
            return WalkPlan::new(skeleton, params);
        }
        let sp = speed::SpeedPlan::new(skeleton, params, keys)?;
        let mut plan = sp.first().clone();
        plan.speed = Some(Box::new(sp));
        Ok(plan)
    }

    /// The walk's steady stretches in time order: one for a walk at one speed (its
    /// [`WalkPlan::steady_span`]), one per speed with speed changes. In each the walk is
    /// the steady pattern of the stretch's parameters.
    pub fn steady_stretches(&self) -> Vec<SteadyStretch> {
        match &self.speed {
            Some(sp) => sp.stretches(),
            None => {
                let (from, to) = self.steady_span();
                vec![SteadyStretch {
                    from,
                    to,
                    params: self.params,
                }]
            }
        }
    }

    /// Gait cycles since the left foot's step-0 heel strike at `t` (continuous: the arms
    /// and trunk swing by it). `(t − origin) / t_cycle` at one speed.
    pub fn cycle_phase(&self, t: f64) -> f64 {
        match &self.speed {
            Some(sp) => sp.cycle_phase(t),
            None => (t - self.origin()) / self.params.t_cycle,
        }
    }

    /// The resolved parameters (with speed changes, the first stretch's).
    pub fn params(&self) -> &GaitParams {
        &self.params
    }

    /// How much of the gait's rhythm is present at `t`: 0 standing still, 1 walking.
    pub fn activity(&self, t: f64) -> f64 {
        if let Some(sp) = &self.speed {
            return sp.activity(t);
        }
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
        if let Some(sp) = &self.speed {
            let s = sp.stretches()[0];
            return (s.from, s.to);
        }
        match &self.transient {
            Some(tr) => tr.steady(),
            None => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }

    /// The foot of `side` at time `t` (for measuring; a frame uses [`WalkPlan::sample`],
    /// which evaluates the pelvis and solves each leg once).
    pub fn foot(&self, side: Side, t: f64) -> FootTarget {
        if let Some(sp) = &self.speed {
            return sp.foot(side, t);
        }
        let foot = self.foot_path(side, t);
        match &self.ground {
            None => foot,
            Some(g) => self.foot_on_ground(g, side, t, foot),
        }
    }

    /// The pelvis at time `t` (world, m and rad): on flat ground the walk's own (see
    /// `pelvis_path`), on a terrain raised and moved along with it.
    pub fn pelvis(&self, t: f64) -> PelvisTarget {
        let pelvis = self.pelvis_path(t);
        match &self.ground {
            None => pelvis,
            Some(g) => g.pelvis(t, pelvis),
        }
    }

    /// The foot of `side` at `t` on flat ground, path space.
    fn foot_path(&self, side: Side, t: f64) -> FootTarget {
        match self.phase(side, t) {
            Phase::Stance { k, tau } => self.stance_foot_adjusted(side, k, tau, t),
            Phase::Swing { k, since } => {
                let (sw, shift) = self.swing_of(side, k);
                self.swing_target(side, sw, since, t, shift)
            }
        }
    }

    /// The sampling job of one instant: fills `out` with the pelvis, both feet and both
    /// leg solutions at `t` seconds. The pelvis is evaluated once and each leg's IK solved
    /// once (a swing foot's orientation depends on its own leg's solution, which is then
    /// re-oriented, not solved again). Allocates nothing once `out` has been used.
    pub fn sample(&self, t: f64, out: &mut WalkSample) {
        if let Some(tr) = self.turns.as_deref() {
            return self.sample_turning(tr, t, out);
        }
        self.sample_base(t, out);
    }

    /// [`WalkPlan::sample`] without the turns on the spot (base space, see `turning`).
    fn sample_base(&self, t: f64, out: &mut WalkSample) {
        if let Some(w) = self.warp.as_deref() {
            return self.sample_routed(w, t, out);
        }
        if let Some(sp) = &self.speed {
            // The stretches and changes in path space.
            sp.sample(t, out);
            return;
        }
        if let Some(g) = &self.ground {
            return self.sample_on_ground(g, t, out);
        }
        out.t = t;
        out.pelvis = self.pelvis_path(t);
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

    /// The leg rig of `side` (for the animator's IK).
    pub fn rig(&self, side: Side) -> &LimbRig {
        &self.legs[side.index()].rig
    }

    /// Heel, ball and toe contact points relative to the ankle at rest (model space, m).
    pub fn foot_points(&self, side: Side) -> [DVec3; 3] {
        let g = &self.legs[side.index()];
        [g.heel, g.ball, g.toe]
    }

    /// Solves the leg of `side` for an ankle target with the knee forward (ψ = 0 about +Z),
    /// or the swivel nearest to it that keeps the hip, knee and ankle within the figure's
    /// limits. Positions world; returns the solution in the pelvis (limb) frame.
    pub fn solve_leg(
        &self,
        side: Side,
        pelvis: &PelvisTarget,
        foot: &FootTarget,
        out: &mut LimbSolution,
    ) {
        self.solve_leg_swivel(side, pelvis, foot, 0.0, out);
    }

    /// [`WalkPlan::solve_leg`] with the knee turned by `swivel` rad about the hip–ankle
    /// line from forward (a foot turned out under the hip points its knee along it).
    pub(super) fn solve_leg_swivel(
        &self,
        side: Side,
        pelvis: &PelvisTarget,
        foot: &FootTarget,
        swivel: f64,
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
            swivel: Swivel::Angle(swivel),
            // The figure's hip, knee and ankle limits choose the swivel (the knee forward
            // where that is within them); where no swivel meets them the solution says so
            // (`limits_ok`) and the animator's limit check reports it.
            apply_limits: true,
            transport_frame: false,
        };
        // Inputs are finite by construction; a failure leaves `out` at its previous value.
        let _ = self.legs[side.index()].rig.solve(&goal, out);
    }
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

#[cfg(test)]
mod tests {
    use super::testkit::{plan_of, START_STOP, STEADY};
    use super::*;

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
