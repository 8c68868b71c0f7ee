//! The walk plan: footsteps, foot roll, swing paths and the pelvis, as functions of time.
//!
//! Steady walking is periodic: every stride repeats the previous one, moved forward by
//! one stride (2 × step length). The plan therefore builds one cycle per foot at load time
//! (the swing path as a Cardinal spline, its timing as a velocity curve — the double
//! interpolant) and evaluates any time by the cycle index and the time within the cycle.
//!
//! World space: H-Anim axes (+Y up, +Z forward, +X the figure's left), metres; the walk
//! goes along +Z from the origin. The left heel strikes at t = 0, the right half a cycle
//! later.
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

use super::params::GaitParams;
use crate::curves::{ArcLengthTable, CardinalSpline, CurveError, TimeSpan, TimedCardinal, VelocityCurve};
use crate::ik::{EndOrientation, LimbGoal, LimbRig, LimbSolution, Swivel, Target};
use crate::skeleton::{Side, Skeleton};

/// Foot pitch at heel strike (toe up), radians.
const HEEL_STRIKE_PITCH: f64 = 18.0 * std::f64::consts::PI / 180.0;
/// Hind-foot pitch at toe off (heel up), radians.
const TOE_OFF_PITCH: f64 = 40.0 * std::f64::consts::PI / 180.0;
/// Foot flat, as a fraction of stance (≈ 10 % of the cycle at comfortable speed).
const FOOT_FLAT: f64 = 0.16;
/// Heel off, as a fraction of stance (≈ 38 % of the cycle).
const HEEL_OFF: f64 = 0.62;
/// Fraction of the swing spent accelerating, and decelerating (ease-in/ease-out).
const SWING_EASE: f64 = 0.35;
/// Smallest clearance of the swing foot's lowest point in mid swing, m per m of height.
const CLEARANCE: f64 = 0.012 / 1.75;
/// Step width between the two feet's centre lines, m per m of body height.
const STEP_WIDTH: f64 = 0.11 / 1.75;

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
    /// Ankle plantar(−)/dorsi(+)flexion relative to rest, about the shank's revolute axis,
    /// used in swing, radians.
    pub ankle_angle: f64,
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

/// Rest geometry of one leg, model space, metres.
#[derive(Debug, Clone)]
struct LegGeometry {
    side: Side,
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
    /// Ankle angle relative to rest through the swing, by time since toe off.
    ankle_angle: TimedCardinal<f64>,
}

/// The whole walk as functions of time.
#[derive(Debug, Clone)]
pub struct WalkPlan {
    params: GaitParams,
    root_rest: DVec3,
    legs: [LegGeometry; 2],
    /// Stance knee flexion target by fraction of stance, radians.
    stance_knee: TimedCardinal<f64>,
    /// Forward position of the left foot's first plant (ankle, foot flat), m.
    plant_z0: f64,
    foot_x: [f64; 2],
    swing: [SwingPath; 2],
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
                side,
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
        let mut plan = WalkPlan {
            params,
            root_rest,
            legs,
            stance_knee,
            plant_z0: 0.0,
            foot_x: [0.5 * STEP_WIDTH * h, -0.5 * STEP_WIDTH * h],
            swing: [placeholder_swing()?, placeholder_swing()?],
        };
        // At heel strike the leading ankle is ~42 % of a step ahead of its hip (a thigh
        // ~20° forward of vertical with the knee straight), the trailing one ~58 % behind:
        // real walkers reach further forward than back.
        plan.plant_z0 = plan.legs[0].hip_from_root.z + root_rest.z + 0.42 * params.step_length;
        for side in Side::BOTH {
            plan.swing[side.index()] = plan.build_swing(side)?;
        }
        Ok(plan)
    }

    /// The resolved parameters.
    pub fn params(&self) -> &GaitParams {
        &self.params
    }

    /// Time of the first heel strike of `side` (s).
    pub fn first_heel_strike(&self, side: Side) -> f64 {
        match side {
            Side::Left => 0.0,
            Side::Right => 0.5 * self.params.t_cycle,
        }
    }

    /// Cycle index and time since that cycle's heel strike for `side` at time `t`.
    pub fn cycle_of(&self, side: Side, t: f64) -> (i64, f64) {
        let t_rel = t - self.first_heel_strike(side);
        let k = (t_rel / self.params.t_cycle).floor();
        (k as i64, t_rel - k * self.params.t_cycle)
    }

    /// Ankle position when the foot of `side` is planted flat in cycle `k` (world, m).
    fn plant(&self, side: Side, k: i64) -> DVec3 {
        let p = &self.params;
        let t_hs = self.first_heel_strike(side) + k as f64 * p.t_cycle;
        DVec3::new(
            self.foot_x[side.index()],
            self.legs[side.index()].ankle_rest.y,
            p.velocity * t_hs + self.plant_z0,
        )
    }

    /// The stance foot of `side` in cycle `k`, `tau` seconds after heel strike.
    fn stance_foot(&self, side: Side, k: i64, tau: f64) -> FootTarget {
        let p = &self.params;
        let geo = &self.legs[side.index()];
        let plant = self.plant(side, k);
        let f = tau / p.t_stance;
        let (pitch, pivot, contact, toe_bend) = if f < FOOT_FLAT {
            let pitch = HEEL_STRIKE_PITCH * (1.0 - smoothstep(f / FOOT_FLAT));
            (pitch, geo.heel, Contact::Heel, 0.0)
        } else if f < HEEL_OFF {
            (0.0, DVec3::ZERO, Contact::Flat, 0.0)
        } else {
            let u = (f - HEEL_OFF) / (1.0 - HEEL_OFF);
            let pitch = -TOE_OFF_PITCH * smoothstep(u);
            // The toes stay flat while the hind foot rolls over the ball.
            (pitch, geo.ball, Contact::Ball, -pitch)
        };
        let rot = pitch_rotation(pitch);
        // The pivot stays where it was with the foot flat: no sliding.
        let pivot_world = plant + pivot;
        let ankle = pivot_world - rot * pivot;
        FootTarget {
            ankle,
            rotation: Some(rot),
            ankle_angle: 0.0,
            toe_bend,
            contact,
        }
    }

    /// Pelvis position and rotation without its height (y is the rest height).
    fn pelvis_flat(&self, t: f64) -> PelvisTarget {
        let p = &self.params;
        let w = std::f64::consts::TAU / p.t_cycle;
        PelvisTarget {
            position: DVec3::new(
                0.5 * p.lateral_displacement * (w * (t - 0.28 * p.t_cycle)).cos(),
                self.root_rest.y,
                self.root_rest.z + p.velocity * t,
            ),
            // Left heel strike: the left hip is forward, the pelvis turned to the right.
            yaw: -p.pelvic_rotation * (w * t).cos(),
            // Peaks just after double support of the left foot (≈ 15 % of the cycle): the
            // right (swing) hip drops.
            list: p.pelvic_tilt * (w * t + 0.2 * std::f64::consts::PI).sin(),
        }
    }

    /// Root height at which the hip of `side` is `d` from the ankle `ankle`, given the
    /// pelvis without its height. Returns `None` when even a straight leg is too short
    /// horizontally.
    fn height_for(&self, side: Side, pelvis: &PelvisTarget, ankle: DVec3, d: f64) -> Option<f64> {
        let hip_off = pelvis.rotation() * self.legs[side.index()].hip_from_root;
        let hip_xz = DVec3::new(pelvis.position.x + hip_off.x, 0.0, pelvis.position.z + hip_off.z);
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
    pub fn pelvis(&self, t: f64) -> PelvisTarget {
        let p = &self.params;
        let mut pelvis = self.pelvis_flat(t);
        let mut weighted = 0.0;
        let mut weight = 0.0;
        let mut ceiling = f64::INFINITY;
        for side in Side::BOTH {
            let (k, tau) = self.cycle_of(side, t);
            if tau >= p.t_stance {
                continue;
            }
            let foot = self.stance_foot(side, k, tau);
            let knee = self.stance_knee.eval(tau / p.t_stance);
            let d = self.knee_distance(side, knee);
            // Never straighter than 3°: the knee must not snap straight.
            let l = self.knee_distance(side, 3f64.to_radians());
            // Weight: the leg that struck most recently takes over smoothly during the
            // double support that follows its heel strike.
            let w = if tau < p.t_ds {
                smoothstep(tau / p.t_ds)
            } else if tau > p.t_step {
                1.0 - smoothstep((tau - p.t_step) / p.t_ds)
            } else {
                1.0
            };
            if let Some(y) = self.height_for(side, &pelvis, foot.ankle, d) {
                weighted += w * y;
                weight += w;
            }
            if let Some(y) = self.height_for(side, &pelvis, foot.ankle, l) {
                ceiling = ceiling.min(y);
            }
        }
        let mut y = if weight > 0.0 { weighted / weight } else { self.root_rest.y };
        if ceiling.is_finite() {
            // A smooth minimum (within 3 mm of the hard one), so the pelvis never kinks.
            let k = 0.003;
            y = 0.5 * (y + ceiling - ((y - ceiling).powi(2) + k * k).sqrt());
        }
        pelvis.position.y = y;
        pelvis
    }

    /// Hip centre of `side` for a pelvis (world, m).
    pub fn hip(&self, side: Side, pelvis: &PelvisTarget) -> DVec3 {
        pelvis.position + pelvis.rotation() * self.legs[side.index()].hip_from_root
    }

    /// The foot of `side` at time `t`.
    pub fn foot(&self, side: Side, t: f64) -> FootTarget {
        let p = &self.params;
        let (k, tau) = self.cycle_of(side, t);
        if tau < p.t_stance {
            return self.stance_foot(side, k, tau);
        }
        let sw = &self.swing[side.index()];
        let shift = DVec3::new(0.0, 0.0, 2.0 * p.step_length * k as f64);
        let since_toe_off = tau - p.t_stance;
        let s = sw.s0 + sw.timing.distance(since_toe_off);
        let u = sw.table.param_at(s);
        let ankle = sw.table.spline().eval(u) + shift;
        let toe_release = (since_toe_off / (0.3 * p.t_swing)).clamp(0.0, 1.0);
        FootTarget {
            ankle,
            rotation: None,
            ankle_angle: sw.ankle_angle.eval(since_toe_off),
            toe_bend: TOE_OFF_PITCH * (1.0 - smoothstep(toe_release)),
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
    pub fn solve_leg(&self, side: Side, pelvis: &PelvisTarget, foot: &FootTarget, out: &mut LimbSolution) {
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

    /// Builds the swing of `side` for cycle 0: toe off → next heel strike.
    fn build_swing(&self, side: Side) -> Result<SwingPath, PlanError> {
        let p = self.params;
        let h = p.body_height;
        let geo = &self.legs[side.index()];
        let t_hs0 = self.first_heel_strike(side);
        let t_to = t_hs0 + p.t_stance;
        let t_hs1 = t_hs0 + p.t_cycle;
        let a_to = self.stance_foot(side, 0, p.t_stance).ankle;
        let a_hs = self.stance_foot(side, 1, 0.0).ankle;
        // Leg configurations through the swing (thigh angle from the vertical, knee
        // flexion; degrees), after adult normal-walking kinematics, knee scaled with speed.
        let speed = (p.velocity / 1.3).clamp(0.4, 1.8);
        let knee_scale = 0.9 + 0.1 * speed;
        let keys: [(f64, f64, f64); 4] = [
            (0.2, 3.0, 58.0),
            (0.4, 12.0, 58.0),
            (0.6, 18.0, 42.0),
            (0.8, 20.0, 12.0),
        ];
        let l1 = geo.rig.upper_length();
        let l2 = geo.rig.lower_length();
        let mut interior: Vec<DVec3> = keys
            .iter()
            .map(|&(sigma, thigh, knee)| {
                let t = t_to + sigma * p.t_swing;
                let pelvis = self.pelvis(t);
                let hip = self.hip(side, &pelvis);
                let a = thigh.to_radians();
                let b = a - (knee * knee_scale).to_radians();
                let template = hip + DVec3::new(0.0, -a.cos() * l1 - b.cos() * l2, a.sin() * l1 + b.sin() * l2);
                DVec3::new(self.foot_x[side.index()], template.y, template.z)
            })
            .collect();
        // Blend the template's end mismatch in linearly so the path meets toe off and heel
        // strike exactly.
        let first = {
            let pelvis = self.pelvis(t_to);
            let hip = self.hip(side, &pelvis);
            let a = (-8.0f64).to_radians();
            let b = a - (35.0f64).to_radians();
            hip + DVec3::new(0.0, -a.cos() * l1 - b.cos() * l2, a.sin() * l1 + b.sin() * l2)
        };
        let last = {
            let pelvis = self.pelvis(t_hs1);
            let hip = self.hip(side, &pelvis);
            let a = 20.0f64.to_radians();
            hip + DVec3::new(0.0, -a.cos() * (l1 + l2), a.sin() * (l1 + l2))
        };
        for (i, &(sigma, _, _)) in keys.iter().enumerate() {
            let fix = (a_to - first) * (1.0 - sigma) + (a_hs - last) * sigma;
            interior[i].y += fix.y;
            interior[i].z += fix.z;
            // Never let the template pull the ankle backwards or below its rest height.
            // (A step shorter than the margins has an empty range: keep the lower bound.)
            let lo = a_to.z + 0.02 * h;
            interior[i].z = interior[i].z.clamp(lo, (a_hs.z - 0.02 * h).max(lo));
        }
        let mut swing = self.swing_from(side, a_to, &interior, a_hs, t_to, t_hs1)?;
        // Clearance: lift the interior control points until the lowest point of the foot
        // stays above the clearance in mid swing.
        for _ in 0..6 {
            let mut lift = vec![0.0f64; interior.len()];
            let mut any = false;
            for n in 1..40 {
                let sigma = n as f64 / 40.0;
                if !(0.12..=0.88).contains(&sigma) {
                    continue;
                }
                let t = t_to + sigma * p.t_swing;
                let low = self.lowest_swing_point(side, &swing, t);
                let deficit = CLEARANCE * h - low;
                if deficit > 0.0 {
                    any = true;
                    for (i, &(ks, _, _)) in keys.iter().enumerate() {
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
            swing = self.swing_from(side, a_to, &interior, a_hs, t_to, t_hs1)?;
        }
        Ok(swing)
    }

    fn swing_from(
        &self,
        side: Side,
        a_to: DVec3,
        interior: &[DVec3],
        a_hs: DVec3,
        t_to: f64,
        t_hs1: f64,
    ) -> Result<SwingPath, PlanError> {
        let p = self.params;
        // Phantom end points make the path leave toe off upwards-forwards and arrive at heel
        // strike along the ground, without affecting the points it passes through.
        let lead = a_to - (interior[0] - a_to).normalize_or(DVec3::Z) * 0.05;
        let trail = a_hs + DVec3::new(0.0, 0.0, 0.05);
        let mut pts = vec![lead, a_to];
        pts.extend_from_slice(interior);
        pts.push(a_hs);
        pts.push(trail);
        let spline = CardinalSpline::new(&pts, 0.0)?;
        let table = ArcLengthTable::new(spline, 1e-9)?;
        let s0 = table.length_at(1.0);
        let s1 = table.length_at((pts.len() - 2) as f64);
        let span = TimeSpan::new(0.0, p.t_swing)?;
        let timing = VelocityCurve::ease_in_out(s1 - s0, span, SWING_EASE * p.t_swing, SWING_EASE * p.t_swing)?;
        // Ankle angle: from its toe-off value, plantarflexed early in swing, to neutral by
        // mid swing and to its heel-strike value; measured on the IK solutions at both ends.
        let angle_at = |t: f64| -> f64 {
            let pelvis = self.pelvis(t);
            let foot = self.foot_nominal(side, t);
            let mut sol = LimbSolution::default();
            self.solve_leg(side, &pelvis, &foot, &mut sol);
            ankle_pitch(&sol)
        };
        let a0 = angle_at(t_to - 1e-9);
        let a1 = angle_at(t_hs1 + 1e-9);
        let ankle_angle = TimedCardinal::new(
            &[
                (0.0, a0),
                (0.15 * p.t_swing, a0 + 0.25 * (a1 - a0) - 8f64.to_radians()),
                (0.5 * p.t_swing, a1 - 2f64.to_radians()),
                (p.t_swing, a1),
            ],
            0.0,
        )?;
        let _ = self.legs[side.index()].side;
        Ok(SwingPath {
            table,
            s0,
            timing,
            ankle_angle,
        })
    }

    /// The stance foot at `t` regardless of phase (for measuring the ends of a swing).
    fn foot_nominal(&self, side: Side, t: f64) -> FootTarget {
        let (k, tau) = self.cycle_of(side, t);
        if tau < self.params.t_stance {
            self.stance_foot(side, k, tau)
        } else {
            self.stance_foot(side, k, self.params.t_stance - 1e-9)
        }
    }

    fn lowest_swing_point(&self, side: Side, swing: &SwingPath, t: f64) -> f64 {
        let p = &self.params;
        let since = t - self.first_heel_strike(side) - p.t_stance;
        let s = swing.s0 + swing.timing.distance(since);
        let ankle = swing.table.spline().eval(swing.table.param_at(s));
        let pelvis = self.pelvis(t);
        let foot = FootTarget {
            ankle,
            rotation: None,
            ankle_angle: swing.ankle_angle.eval(since),
            toe_bend: 0.0,
            contact: Contact::Swing,
        };
        let mut sol = LimbSolution::default();
        self.solve_leg(side, &pelvis, &foot, &mut sol);
        let rot = pelvis.rotation() * swing_foot_rotation(&sol, foot.ankle_angle);
        self.foot_points(side)
            .iter()
            .map(|q| (ankle + rot * *q).y)
            .fold(f64::INFINITY, f64::min)
    }
}

/// The foot's rotation (limb frame) in swing: the shank's rotation followed by the ankle
/// angle about the shank's revolute (left) axis.
pub fn swing_foot_rotation(sol: &LimbSolution, ankle_angle: f64) -> DQuat {
    let shank = sol.root_rot * sol.mid_rot;
    shank * DQuat::from_rotation_x(-ankle_angle)
}

/// The ankle angle of a solution: the foot's rotation relative to the shank, as the angle
/// about the left axis (positive = toes up relative to rest).
pub fn ankle_pitch(sol: &LimbSolution) -> f64 {
    let (_, x, _) = sol.end_rot.to_euler(glam::EulerRot::YXZ);
    -x
}

fn placeholder_swing() -> Result<SwingPath, PlanError> {
    let spline = CardinalSpline::new(&[DVec3::ZERO, DVec3::Z], 0.0)?;
    let table = ArcLengthTable::new(spline, 1e-9)?;
    Ok(SwingPath {
        table,
        s0: 0.0,
        timing: VelocityCurve::new(&[(0.0, 0.0), (1.0, 0.0)])?,
        ankle_angle: TimedCardinal::new(&[(0.0, 0.0), (1.0, 0.0)], 0.0)?,
    })
}
