//! The stance foot: heel strike, the rocker about the heel, foot flat, heel off, the rocker
//! about the ball with the toes flat and then about the toe tip, toe off; the roll a trailing
//! leg needs in pre-swing; and the stance-knee flexion the pelvis height is made to give.
//!
//! World space (H-Anim axes, metres); foot pitch in radians, positive toe up; times within
//! a stance as fractions of the stance time.

use glam::{DQuat, DVec3};

use super::{smoothstep, Contact, FootTarget, PelvisTarget, WalkPlan};
use crate::curves::{CurveError, TimedCardinal};
use crate::skeleton::Side;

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
/// Knee flexion of a figure standing still, radians (relaxed, not locked).
const STAND_KNEE: f64 = 6.0 * std::f64::consts::PI / 180.0;

/// Roll of the foot after heel off by fraction of stance (0 → 1 at toe off).
fn nominal_roll(f: f64) -> f64 {
    // The heel rises slowly at first and fastest just before toe off, as in real gait.
    smoothstep((f - HEEL_OFF) / (1.0 - HEEL_OFF)).powf(1.3)
}

/// Rotation of the foot for a pitch (positive = toe up) about the figure's left axis.
fn pitch_rotation(pitch: f64) -> DQuat {
    DQuat::from_rotation_x(-pitch)
}

/// The stance-knee flexion target by fraction of stance (radians) for a walk at `velocity`
/// m/s: ~2° at heel strike, a loading-response peak (growing with speed), ~4° at
/// mid-stance, then flexing into toe off.
pub(super) fn stance_knee_curve(velocity: f64) -> Result<TimedCardinal<f64>, CurveError> {
    let speed = (velocity / 1.3).clamp(0.4, 1.8);
    // Keys by fraction of stance.
    let deg = |d: f64| d.to_radians();
    let load = 15.0 * (0.7 + 0.3 * speed);
    TimedCardinal::new(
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
    )
}

impl WalkPlan {
    /// Stance-knee flexion target of the plant of cycle `k` at fraction `f` of its stance
    /// and time `t`, radians: the gait's curve, eased towards a relaxed standing knee as
    /// the walk starts or stops. The flexion into toe off is kept whole, so the first step
    /// leaves the ground like any other.
    pub(super) fn knee_target(&self, side: Side, k: i64, f: f64, t: f64) -> f64 {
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

    /// The stance foot of `side` in cycle `k`, `tau` seconds after heel strike.
    pub(super) fn stance_foot(&self, side: Side, k: i64, tau: f64) -> FootTarget {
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
    pub(super) fn stance_foot_adjusted(&self, side: Side, k: i64, tau: f64, t: f64) -> FootTarget {
        self.stance_foot_with(side, k, tau, t, || self.pelvis(t))
    }

    /// [`stance_foot_adjusted`](Self::stance_foot_adjusted) with the pelvis at `t` given
    /// (evaluated only when the pre-swing roll needs it).
    pub(super) fn stance_foot_with(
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
                    .is_some_and(|tr| tr.is_custom(side, k));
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

    pub(super) fn knee_distance(&self, side: Side, flexion: f64) -> f64 {
        let rig = &self.legs[side.index()].rig;
        let (l1, l2) = (rig.upper_length(), rig.lower_length());
        (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * flexion.cos()).sqrt()
    }
}
