//! The stance foot: heel strike, the rocker about the heel, foot flat, heel off, the rocker
//! about the ball with the toes flat and then about the toe tip, toe off; the roll a trailing
//! leg needs in pre-swing; and the stance-knee flexion the pelvis height is made to give.
//!
//! World space (H-Anim axes, metres); foot pitch in radians, positive toe up; times within
//! a stance as fractions of the stance time.

use glam::{DQuat, DVec3};

use super::{smoothstep, Contact, FootTarget, PelvisTarget, WalkPlan};
use crate::curves::{CurveError, DistanceCurve, TimedCardinal};
use crate::skeleton::Side;

/// Foot pitch at heel strike (toe up), radians (WBDS foot pitch: 21° at heel strike).
const HEEL_STRIKE_PITCH: f64 = 21.0 * std::f64::consts::PI / 180.0;
/// Hind-foot pitch at toe off (heel up), radians.
const TOE_OFF_PITCH: f64 = 52.0 * std::f64::consts::PI / 180.0;
/// Foot flat, as a fraction of stance (≈ 12 % of the cycle at comfortable speed, as the
/// WBDS foot-pitch curve reaches 0°).
const FOOT_FLAT: f64 = 0.19;
/// Heel off, as a fraction of stance (≈ 37 % of the cycle).
const HEEL_OFF: f64 = 0.55;
/// Start of the toe rocker, as a fraction of stance (pre-swing, ≈ 53 % of the cycle).
const TOE_ROCK: f64 = 0.85;
/// Furthest the trailing foot rolls in pre-swing, in units of the nominal toe-off roll
/// (1.6 ≈ 83° of hind-foot pitch). Past it the hip would need the ankle to whip round the
/// ball faster than a foot does; the leg straightens and the toe leaves the ground instead.
pub(super) const MAX_ROLL: f64 = 1.6;
/// Width over which the pre-swing roll's extra (beyond nominal) blends in, in units of the
/// nominal toe-off roll.
const ROLL_BLEND: f64 = 0.04;

/// A smooth `max(x, 0)`: `(x + √(x² + k²)) / 2`, never below it (so the foot always rolls
/// at least as far as the knee needs: near full extension a lag of a millimetre would
/// stretch the leg straight), at most `k/2` above it; `k = 0` is the hard maximum.
fn soft_excess(x: f64, k: f64) -> f64 {
    0.5 * (x + (x * x + k * k).sqrt())
}

/// Pitch of the toes about the toe tip at toe off, radians.
const TOE_ROCK_PITCH: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// Knee flexion of a figure standing still, radians (relaxed, not locked).
const STAND_KNEE: f64 = 6.0 * std::f64::consts::PI / 180.0;

/// Roll of the foot after heel off by fraction of stance (0 → 1 at toe off).
pub(super) fn nominal_roll(f: f64) -> f64 {
    // The heel rises slowly at first and fastest at toe off, as in real gait: a fit
    // (within 2° of pitch) of the WBDS foot-pitch curve from heel off (≈ 34 % of the cycle:
    // −1°) through opposite heel strike (50 %: −10°) to toe off (61 %: −51°). It leaves
    // foot flat with zero rate (C¹) and is monotone.
    let u = ((f - HEEL_OFF) / (1.0 - HEEL_OFF)).clamp(0.0, 1.0);
    let u2 = u * u;
    0.435 * u2 + 0.087 * u2 * u + 0.478 * u2 * u2 * u
}

/// How much further than nominal a trailing foot rolls by toe off (ramped in from heel
/// off), in units of the nominal toe-off roll (0.3 ≈ 16° more heel rise): the pelvis is
/// planned for it, so the trailing leg keeps its knee off full extension by raising the
/// heel instead of pulling the pelvis down.
const PRESWING_EXTRA_ROLL: f64 = 0.3;

/// The roll the walk plans for a trailing foot at fraction `f` of stance: nominal plus
/// [`PRESWING_EXTRA_ROLL`] ramped in from heel off; grows monotonically.
pub(super) fn planned_roll(f: f64) -> f64 {
    (nominal_roll(f) + PRESWING_EXTRA_ROLL * heel_rise_ramp(f)).min(MAX_ROLL)
}

/// 0 at heel off → 1 at toe off, smoothly (zero rate at both ends), by fraction of stance.
pub(super) fn heel_rise_ramp(f: f64) -> f64 {
    smoothstep((f - HEEL_OFF) / (1.0 - HEEL_OFF))
}

/// Heel-rocker pitch fraction at `u` (0 at heel strike → 1 at foot flat): 1 → 0, fastest at
/// heel strike and easing onto the flat foot (a cubic Hermite with end slopes −1 and 0), as
/// the WBDS foot pitch falls: 21°, 17.7°, 13.1°, 8.3°, 4.1°, 1.2° every 2 % of the cycle.
pub(super) fn heel_rocker(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) - (u3 - 2.0 * u2 + u)
}

/// Rate of the heel-rocker pitch at heel strike, radians per second of a stance lasting
/// `t_stance` s (negative: the toes come down). The swing foot lands rotating at this rate.
pub(super) fn heel_strike_pitch_rate(t_stance: f64) -> f64 {
    -HEEL_STRIKE_PITCH / (FOOT_FLAT * t_stance)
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

/// The fraction of stance from heel off on where `curve` is least (sampled every 0.1 %).
pub(super) fn least_knee_after_heel_off(curve: &TimedCardinal<f64>) -> f64 {
    let n = 1000;
    (0..=n)
        .map(|i| HEEL_OFF + (1.0 - HEEL_OFF) * i as f64 / n as f64)
        .fold((HEEL_OFF, f64::INFINITY), |(best_f, best), f| {
            let v = curve.eval(f);
            if v < best {
                (f, v)
            } else {
                (best_f, best)
            }
        })
        .0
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
            let pitch = HEEL_STRIKE_PITCH * heel_rocker(f / FOOT_FLAT);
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
    pub(super) fn rolled_foot(&self, side: Side, k: i64, roll: f64) -> FootTarget {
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
        self.stance_foot_with(side, k, tau, t, || self.pelvis_path(t))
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
        // A step of the steady stretch takes its roll from the steady pattern's table (the
        // live roll made monotone: the heel never comes down again before toe off). Other
        // walking steps roll at least that far, and never less than their knee needs.
        let (span_a, span_b) = self.steady_span();
        let table = match &self.preswing_roll[side.index()] {
            Some(table) if !self.is_transition_step(side, k) => Some(table.distance(f)),
            _ => None,
        };
        let roll = match table {
            Some(r) if (span_a..=span_b).contains(&t) => r,
            Some(r) => r.max(self.preswing_roll_live(side, k, tau, t, &pelvis(), nominal)),
            None => self.preswing_roll_live(side, k, tau, t, &pelvis(), nominal),
        };
        self.rolled_foot(side, k, roll)
    }

    /// Whether cycle `k` of `side` is a step of a start or a stop that rolls its own way
    /// (a standing foot, or a swing built for a transition).
    /// The stance foot with its pre-swing roll computed for the pelvis `pelvis` (the same
    /// frame as the plant), at least the steady pattern's: for a pattern evaluated under
    /// another pelvis (a speed change), whose trailing leg would otherwise be pulled straight.
    pub(super) fn stance_foot_live(
        &self,
        side: Side,
        k: i64,
        tau: f64,
        t: f64,
        pelvis: &PelvisTarget,
    ) -> FootTarget {
        let nominal = self.stance_foot(side, k, tau);
        if tau / self.params.t_stance < HEEL_OFF || nominal.contact != Contact::Ball {
            return nominal;
        }
        let live = self.preswing_roll_live(side, k, tau, t, pelvis, nominal);
        let roll = match &self.preswing_roll[side.index()] {
            Some(table) => table.distance(tau / self.params.t_stance).max(live),
            None => live,
        };
        self.rolled_foot(side, k, roll)
    }

    fn is_transition_step(&self, side: Side, k: i64) -> bool {
        self.is_standing(side, k)
            || self
                .transient
                .as_ref()
                .is_some_and(|tr| tr.is_custom(side, k))
    }

    /// The pre-swing roll computed at the instant (see [`Self::stance_foot_with`]): as far
    /// as the knee target needs, at least nominally (less in the steps of a start or a stop).
    fn preswing_roll_live(
        &self,
        side: Side,
        k: i64,
        tau: f64,
        t: f64,
        pelvis: &PelvisTarget,
        nominal: FootTarget,
    ) -> f64 {
        let f = tau / self.params.t_stance;
        let hip = self.hip(side, pelvis);
        // Aimed at the knee target from its least value on (before it, the target still
        // falls towards mid-stance extension, and following it would roll the foot back).
        let f_aim = f.max(self.stance_knee_min_f);
        let want = self.knee_distance(side, self.knee_target(side, k, f_aim, t));
        let nominal_roll_f = nominal_roll(f);
        let distance = |roll: f64| hip.distance(self.rolled_foot(side, k, roll).ankle);
        // The distance falls monotonically as the foot rolls: bisect for the roll that
        // gives the knee its target, within [lo, hi].
        let bisect = |mut lo: f64, mut hi: f64| {
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if distance(mid) > want {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            hi
        };
        if self.is_transition_step(side, k) && hip.distance(nominal.ankle) <= want {
            // In the steps of a start or a stop (the hip still, or again, nearly over the
            // foot), the foot rolls less than nominal: only as far as the knee needs to
            // flex towards toe off, not the full roll of a trailing leg, which would fold
            // the knee past 60° on the spot.
            if distance(0.0) <= want {
                return 0.0;
            }
            return bisect(0.0, nominal_roll_f);
        }
        // Further than nominal when the hip has moved away, blended in (C¹: the roll's rate
        // never jumps where the extra roll starts); the blend itself grows in from heel
        // off, where the foot leaves flat at the nominal roll.
        let top = MAX_ROLL.max(nominal_roll_f);
        let need = if distance(nominal_roll_f) <= want {
            nominal_roll_f
        } else if distance(top) > want {
            top
        } else {
            bisect(nominal_roll_f, top)
        };
        // (A start's or a stop's step rolls less than nominal when its hip is near, so its
        // roll meets nominal exactly there: no blend.)
        let blend = if self.is_transition_step(side, k) {
            0.0
        } else {
            ROLL_BLEND * heel_rise_ramp(f)
        };
        (nominal_roll_f + soft_excess(need - nominal_roll_f, blend)).min(top)
    }

    /// Builds the steady pattern's pre-swing roll of each foot by fraction of stance: the
    /// live roll (as far as the knee target needs against the steady pelvis) sampled from
    /// heel off to toe off, its running maximum (a foot whose hip drops towards the other
    /// heel strike would otherwise let its heel down again), through a monotone C¹ cubic.
    /// Needs the pelvis; the swings need it.
    pub(super) fn build_preswing_rolls(&mut self) -> Result<(), CurveError> {
        let p = self.params;
        let n = 256;
        let mut tables = [None, None];
        // Measured on the steady pattern itself: the same plan without its start and stop
        // (the steady stretch of a walk with them is this pattern, moved by the offset).
        let mut steady = self.clone();
        steady.timeline.start_at = None;
        steady.timeline.stop_step = None;
        steady.transient = None;
        for side in Side::BOTH {
            let t0 = steady.first_heel_strike(side);
            let mut best = 0.0f64;
            let mut keys = Vec::with_capacity(n + 1);
            for i in 0..=n {
                let f = HEEL_OFF + (1.0 - HEEL_OFF) * i as f64 / n as f64;
                let tau = f * p.t_stance;
                let t = t0 + tau;
                let nominal = steady.stance_foot(side, 0, tau);
                let roll = steady.preswing_roll_live(side, 0, tau, t, &steady.pelvis(t), nominal);
                best = best.max(roll);
                keys.push((f, best));
            }
            tables[side.index()] = Some(DistanceCurve::new(&keys)?);
        }
        self.preswing_roll = tables;
        Ok(())
    }

    pub(super) fn knee_distance(&self, side: Side, flexion: f64) -> f64 {
        let rig = &self.legs[side.index()].rig;
        let (l1, l2) = (rig.upper_length(), rig.lower_length());
        (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * flexion.cos()).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::super::steps::Phase;
    use super::super::testkit::{plan_of, times, LONG, START_STOP, STEADY};
    use super::*;

    /// World heel, ball (toe joint) and toe tip of a foot target, by forward kinematics of
    /// its ankle, rotation and toe bend, as the animator poses the foot.
    fn contact_points(plan: &WalkPlan, side: Side, foot: &FootTarget) -> [DVec3; 3] {
        let [heel, ball, toe] = plan.foot_points(side);
        let rot = foot.rotation.expect("a stance foot has its rotation");
        let ball_w = foot.ankle + rot * ball;
        let toes = rot * DQuat::from_rotation_x(-foot.toe_bend);
        [
            foot.ankle + rot * heel,
            ball_w,
            ball_w + toes * (toe - ball),
        ]
    }

    /// The same points with the foot flat on the plant of cycle `k`.
    fn flat_points(plan: &WalkPlan, side: Side, k: i64) -> [DVec3; 3] {
        plan.foot_points(side).map(|q| plan.plant(side, k) + q)
    }

    /// Pitch of a foot rotation about the figure's left axis (positive = toe up), rad.
    fn pitch(foot: &FootTarget) -> f64 {
        let (axis, angle) = foot.rotation.expect("rotation").to_axis_angle();
        if angle.abs() < 1e-12 {
            return 0.0;
        }
        assert!(axis.x.abs() > 1.0 - 1e-9, "pitch about +x only: {axis}");
        -axis.x * angle
    }

    #[test]
    fn the_heel_does_not_move_while_the_foot_rolls_down_onto_it() {
        let plan = plan_of(STEADY);
        let ts = plan.params.t_stance;
        for side in Side::BOTH {
            for k in [-1, 0, 3] {
                let heel = flat_points(&plan, side, k)[0];
                for f in times(0.0, FOOT_FLAT, 400).filter(|&f| f < FOOT_FLAT) {
                    let foot = plan.stance_foot(side, k, f * ts);
                    assert_eq!(foot.contact, Contact::Heel, "f = {f}");
                    let [h, _, toe] = contact_points(&plan, side, &foot);
                    assert!(
                        h.distance(heel) <= 1e-9,
                        "f = {f}: heel moved {}",
                        h.distance(heel)
                    );
                    assert!(f == 0.0 || toe.y > heel.y, "the toe comes down from above");
                }
                // It strikes toe up by the heel-strike pitch.
                let strike = plan.stance_foot(side, k, 0.0);
                assert!((pitch(&strike) - HEEL_STRIKE_PITCH).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_foot_is_flat_from_foot_flat_to_heel_off_and_joins_its_rockers_continuously() {
        let plan = plan_of(STEADY);
        let ts = plan.params.t_stance;
        for side in Side::BOTH {
            let k = 2;
            let plant = plan.plant(side, k);
            for f in times(FOOT_FLAT, HEEL_OFF, 300).filter(|&f| f < HEEL_OFF) {
                let foot = plan.stance_foot(side, k, f * ts);
                assert_eq!(foot.contact, Contact::Flat, "f = {f}");
                assert_eq!(foot.ankle, plant);
                assert_eq!(foot.rotation, Some(DQuat::IDENTITY));
                assert_eq!(foot.toe_bend, 0.0);
            }
            // The phases change at the constants, without a jump.
            let at = |f: f64| plan.stance_foot(side, k, f * ts);
            assert_eq!(at(FOOT_FLAT - 1e-9).contact, Contact::Heel);
            assert_eq!(at(HEEL_OFF).contact, Contact::Ball);
            assert!(at(FOOT_FLAT - 1e-9).ankle.distance(plant) < 1e-6);
            assert!(at(HEEL_OFF + 1e-9).ankle.distance(plant) < 1e-6);
        }
    }

    #[test]
    fn the_ball_and_then_the_toe_tip_do_not_move_in_the_ball_and_toe_rocker() {
        let plan = plan_of(STEADY);
        let ts = plan.params.t_stance;
        let rock_start = nominal_roll(TOE_ROCK);
        for side in Side::BOTH {
            let k = 1;
            let [_, ball, toe] = flat_points(&plan, side, k);
            for roll in times(0.0, MAX_ROLL, 800) {
                let foot = plan.rolled_foot(side, k, roll);
                assert_eq!(foot.contact, Contact::Ball);
                let [_, b, t] = contact_points(&plan, side, &foot);
                assert!(
                    t.distance(toe) <= 1e-9,
                    "roll {roll}: toe tip moved {}",
                    t.distance(toe)
                );
                assert!(
                    (pitch(&foot) + TOE_OFF_PITCH * roll).abs() < 1e-9,
                    "heel up"
                );
                if roll <= rock_start {
                    // Toes flat: the hind foot turns about the ball.
                    assert!(
                        b.distance(ball) <= 1e-9,
                        "roll {roll}: ball moved {}",
                        b.distance(ball)
                    );
                    assert!((foot.toe_bend - TOE_OFF_PITCH * roll).abs() < 1e-12);
                } else if roll > rock_start + 0.05 {
                    // The toes tip about the toe tip and lift the ball.
                    assert!(b.y > ball.y + 1e-4, "roll {roll}: ball still down");
                }
            }
            // The nominal roll reaches the toe-off configuration at the end of stance: the
            // hind foot at the toe-off pitch, the toes at the toe-rocker pitch.
            let off = plan.stance_foot(side, k, ts * (1.0 - 1e-12));
            assert!((pitch(&off) + TOE_OFF_PITCH).abs() < 1e-6);
            assert!((off.toe_bend - (TOE_OFF_PITCH - TOE_ROCK_PITCH)).abs() < 1e-6);
        }
    }

    #[test]
    fn the_adjusted_roll_keeps_the_toe_tip_and_stays_between_nominal_and_max_roll() {
        for xml in [STEADY, START_STOP, LONG] {
            let plan = plan_of(xml);
            let ts = plan.params.t_stance;
            for side in Side::BOTH {
                for t in times(-1.0, 16.0, 17000) {
                    let Phase::Stance { k, tau } = plan.phase(side, t) else {
                        continue;
                    };
                    let foot = plan.foot(side, t);
                    if foot.contact != Contact::Ball {
                        continue;
                    }
                    let toe = flat_points(&plan, side, k)[2];
                    let t_w = contact_points(&plan, side, &foot)[2];
                    assert!(t_w.distance(toe) <= 1e-9, "{side:?} t = {t}");
                    let roll = -pitch(&foot) / TOE_OFF_PITCH;
                    assert!(roll <= MAX_ROLL + 1e-9, "{side:?} t = {t}: roll {roll}");
                    if xml == STEADY {
                        // A trailing leg only ever rolls further than nominal.
                        assert!(
                            roll >= nominal_roll(tau / ts) - 1e-6,
                            "t = {t}: roll {roll}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_stance_foot_moves_continuously_in_time() {
        // The pre-swing roll follows the hip continuously: halving the time step halves the
        // largest step of the ankle (a jump would not shrink), below a foot's speeds.
        for xml in [STEADY, START_STOP] {
            let plan = plan_of(xml);
            for dt in [1e-4, 1e-5] {
                let mut worst: f64 = 0.0;
                for side in Side::BOTH {
                    let mut prev: Option<DVec3> = None;
                    for i in 0..(8.0 / dt) as usize {
                        let t = i as f64 * dt;
                        let foot = plan.foot(side, t);
                        if foot.contact == Contact::Swing {
                            prev = None;
                            continue;
                        }
                        if let Some(a) = prev {
                            worst = worst.max(a.distance(foot.ankle));
                        }
                        prev = Some(foot.ankle);
                    }
                }
                assert!(worst < 4.0 * dt, "dt {dt}: the ankle stepped {worst} m");
            }
        }
    }

    #[test]
    fn the_knee_target_is_the_gait_curve_walking_and_relaxed_standing() {
        let plan = plan_of(STEADY);
        let deg = |d: f64| d.to_radians();
        // At 1.3 m/s: 2° at heel strike, the 15° loading-response peak, 36° at toe off.
        for (f, want) in [(0.0, 2.0), (0.226, 15.0), (0.645, 4.0), (1.0, 36.0)] {
            assert!((plan.knee_target(Side::Left, 3, f, 2.0) - deg(want)).abs() < 1e-12);
        }
        // The peak grows with speed.
        let fast = plan_of(r#"<scene duration="4"><walk velocity="1.69"/></scene>"#);
        let load = 15.0 * (0.7 + 0.3 * 1.3);
        assert!((fast.knee_target(Side::Left, 3, 0.226, 2.0) - deg(load)).abs() < 1e-12);
        // Standing before a start and after a stop: relaxed, not the gait's flexion.
        let plan = plan_of(START_STOP);
        for f in [0.0, 0.1, 0.3, 0.5] {
            assert_eq!(plan.knee_target(Side::Left, -1, f, 0.0), STAND_KNEE);
            let kf = plan.final_cycle(Side::Right).expect("a stop");
            assert_eq!(plan.knee_target(Side::Right, kf, f, 20.0), STAND_KNEE);
        }
    }
}
