//! The swings: toe off to the next heel strike. Each swing's ankle path is a Cardinal
//! spline through leg configurations of normal walking (thigh and knee angles through the
//! swing), lifted until the foot clears the ground; its timing is a velocity curve fitted
//! so the ankle passes each configuration when it is due ([`fit_velocity`]): the double
//! interpolant. The foot turns from its toe-off to its heel-strike orientation through the
//! shank-relative ankle curve.
//!
//! World space (H-Anim axes, metres), times in seconds, angles in radians.

use glam::{DQuat, DVec3};

use super::steps::Phase;
use super::{
    ankle_euler, euler_quat, smoothstep, stance, Contact, FootTarget, PelvisTarget, PlanError,
    WalkPlan,
};
use crate::curves::{
    fit_velocity, ArcLengthTable, CardinalSpline, CurveError, TimedCardinal, VelocityCurve,
};
use crate::ik::LimbSolution;
use crate::skeleton::Side;

/// Smallest clearance of the swing foot's lowest point in mid swing, m per m of height.
const CLEARANCE: f64 = 0.012 / 1.75;

/// Least knee flexion a swing leg reaches for its path with, radians (the stance legs'
/// least, so the leg lands on the knee it reached with).
const SWING_KNEE_MIN: f64 = 1.0 * std::f64::consts::PI / 180.0;

/// Width of the soft reach limit of a swing ankle, m.
const REACH_SOFTNESS: f64 = 0.005;

/// Most the landing foot pitches toes-up beyond its heel-strike pitch before contact, rad.
const LANDING_EXTRA_PITCH: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// One swing, from toe off to the next heel strike (the steady one is built for the stride
/// leaving cycle 0 and moved forward by whole strides).
#[derive(Debug, Clone)]
pub(super) struct SwingPath {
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
    /// How far beyond the landing point the path must aim at heel strike for the soft reach
    /// limit to bring the foot exactly onto it (world, m), blended in over the last fifth
    /// of the swing.
    land_correction: DVec3,
}

impl SwingPath {
    /// Where the path aims past its landing point at heel strike (world, m; see
    /// `land_correction`).
    pub(super) fn land_correction(&self) -> DVec3 {
        self.land_correction
    }

    /// How far along its path the swing is `since` seconds after toe off, as a fraction of
    /// the path's length (0 at toe off, 1 at heel strike; held outside).
    pub(super) fn progress(&self, since: f64) -> f64 {
        let total = self.timing.total_distance();
        if total > 0.0 {
            (self.timing.distance(since) / total).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// A swing that stands still at the origin, in the plan until the real ones are built.
pub(super) fn placeholder() -> Result<SwingPath, PlanError> {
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
        land_correction: DVec3::ZERO,
    })
}

/// The foot's rotation (limb frame) in swing: the shank's rotation followed by the ankle's
/// local rotation (YXZ Euler angles x, y, z).
pub fn swing_foot_rotation(sol: &LimbSolution, ankle: DVec3) -> DQuat {
    sol.root_rot * sol.mid_rot * euler_quat(ankle)
}

impl WalkPlan {
    /// Builds the steady swing of each side (the one leaving the plant of cycle 0; every
    /// other steady swing is it moved forward by whole strides) and measures its toe-off to
    /// heel-strike distance. Needs the footsteps and the pelvis height series.
    pub(super) fn build_steady_swings(&mut self) -> Result<(), PlanError> {
        let params = self.params;
        for side in Side::BOTH {
            self.swing[side.index()] = self.build_swing(side, 0)?;
            let t_hs = self.first_heel_strike(side);
            let a_to = self
                .stance_foot_adjusted(side, 0, params.t_stance - 1e-9, t_hs + params.t_stance)
                .ankle;
            self.steady_swing_len[side.index()] =
                a_to.distance(self.stance_foot(side, 1, 0.0).ankle);
        }
        Ok(())
    }
    /// The swing that leaves the plant of cycle `k` of `side`, and how far it is moved
    /// forward from the path it was built on.
    pub(super) fn swing_of(&self, side: Side, k: i64) -> (&SwingPath, DVec3) {
        if let Some(sw) = self.transient.as_ref().and_then(|tr| tr.swing(side, k)) {
            return (sw, DVec3::ZERO);
        }
        let shift = DVec3::new(0.0, 0.0, 2.0 * self.params.step_length * k as f64);
        (&self.swing[side.index()], shift)
    }

    /// The swing foot `since` seconds after toe off, at absolute time `t`, with the path
    /// moved by `shift`. The foot keeps its toe-off orientation as it leaves the ground and
    /// settles into its heel-strike orientation before landing, blending in between into the
    /// shank-relative ankle curve: the toe never scuffs and the heel lands without slapping.
    pub(super) fn swing_target(
        &self,
        side: Side,
        sw: &SwingPath,
        since: f64,
        t: f64,
        shift: DVec3,
    ) -> FootTarget {
        let mut sol = LimbSolution::default();
        self.swing_target_with(side, sw, since, shift, &self.pelvis_path(t), &mut sol)
    }

    /// [`swing_target`](Self::swing_target) for a given pelvis; `sol` receives the leg's
    /// solution for the ankle with the foot rigid on the shank.
    pub(super) fn swing_target_with(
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
        let path = sw.table.spline().eval(sw.table.param_at(s)) + shift;
        let ankle = self.within_reach(
            side,
            pelvis,
            path + sw.land_correction * smoothstep((since / p.t_swing - 0.8) / 0.2),
        );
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
        // The foot lands already turning toes-down at the heel rocker's rate (C¹ at heel
        // strike): before it, the landing orientation is the heel-strike pitch plus a
        // little more toe-up that decays into that rate (at most LANDING_EXTRA_PITCH; real
        // feet peak ~1.5° above their heel-strike pitch just before contact, but more here
        // turns the heel on the ground before contact, a measurable slide).
        let rate = -stance::heel_strike_pitch_rate(p.t_stance);
        let before = since - p.t_swing;
        let extra = LANDING_EXTRA_PITCH * (1.0 - (rate * before / LANDING_EXTRA_PITCH).exp());
        let landing = sw.foot_at_heel_strike * DQuat::from_rotation_x(-extra);
        // (The foot leaves toe off without turning on: going on at the roll's rate turns the
        // toe tip on the ground, a measurable slide.)
        let rotation = sw
            .foot_at_toe_off
            .slerp(relative, leave)
            .slerp(landing, land);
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

    /// The swing ankle target `ankle` pulled in, smoothly, to within the leg's reach from
    /// its hip: a path point further than a knee of `SWING_KNEE_MIN` allows is brought onto
    /// a soft limit (a tanh knee of `REACH_SOFTNESS`), so the knee straightens gradually in
    /// terminal swing instead of snapping straight where the path leaves the reach sphere.
    /// At heel strike the path aims past the landing point by what the limit takes off
    /// (`land_correction`), so the foot lands exactly on it.
    fn within_reach(&self, side: Side, pelvis: &PelvisTarget, ankle: DVec3) -> DVec3 {
        let hip = self.hip(side, pelvis);
        let v = ankle - hip;
        let d = v.length();
        let limit = self.knee_distance(side, SWING_KNEE_MIN) - REACH_SOFTNESS;
        if d <= limit {
            return ankle;
        }
        let soft = limit + REACH_SOFTNESS * ((d - limit) / REACH_SOFTNESS).tanh();
        hip + v * (soft / d)
    }

    /// The point the soft reach limit maps onto `ankle` (the inverse of
    /// [`within_reach`](Self::within_reach) for a pelvis): where the swing path must aim
    /// at heel strike for the foot to land exactly on `ankle`.
    pub(super) fn reach_preimage(&self, side: Side, pelvis: &PelvisTarget, ankle: DVec3) -> DVec3 {
        let hip = self.hip(side, pelvis);
        let v = ankle - hip;
        let d = v.length();
        let limit = self.knee_distance(side, SWING_KNEE_MIN) - REACH_SOFTNESS;
        if d <= limit {
            return ankle;
        }
        // A landing point is within a stance knee's reach, inside the limit's asymptote;
        // the clamp only guards the inverse.
        let u = ((d - limit) / REACH_SOFTNESS).min(1.0 - 1e-9);
        hip + v * ((limit + REACH_SOFTNESS * u.atanh()) / d)
    }

    /// Builds the swing of `side` that leaves the plant of cycle `k`: toe off → next heel
    /// strike.
    pub(super) fn build_swing(&self, side: Side, k: i64) -> Result<SwingPath, PlanError> {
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
        let (thigh0, knee0) = sagittal(self.hip(side, &self.pelvis_path(t_to)), a_to);
        let (thigh1, knee1) = sagittal(self.hip(side, &self.pelvis_path(t_hs1)), a_hs);
        let mut interior: Vec<DVec3> = keys
            .iter()
            .map(|&(sigma, hip_frac, knee_frac, bump)| {
                let t = t_to + sigma * p.t_swing;
                let hip = self.hip(side, &self.pelvis_path(t));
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
        for _ in 0..12 {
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
        swing.land_correction = self.reach_preimage(side, &self.pelvis_path(t_hs1), a_hs) - a_hs;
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
        let trail = before + DVec3::new(0.0, -1.0, 0.8).normalize() * (2.0 * a_hs.distance(before));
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
            let pelvis = self.pelvis_path(t);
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
        let foot_at_toe_off = self
            .stance_foot_adjusted(side, k, p.t_stance - 1e-9, t_to - 1e-9)
            .rotation
            .unwrap_or(DQuat::IDENTITY);
        Ok(SwingPath {
            table,
            s0,
            timing,
            ankle_euler,
            toe_bend_at_toe_off: self
                .stance_foot_adjusted(side, k, p.t_stance - 1e-9, t_to - 1e-9)
                .toe_bend,
            foot_at_toe_off,
            foot_at_heel_strike: self
                .stance_foot(side, k + 1, 0.0)
                .rotation
                .unwrap_or(DQuat::IDENTITY),
            land_correction: DVec3::ZERO,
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

#[cfg(test)]
mod tests {
    use super::super::testkit::{plan_of, times, LONG, START_STOP, STEADY};
    use super::*;

    /// Every swing of `side` in the walk: the cycle it leaves, its toe-off and heel-strike
    /// times, s.
    fn swings(plan: &WalkPlan, side: Side) -> Vec<(i64, f64, f64)> {
        let p = plan.params;
        let first = plan.first_heel_strike(side);
        (-3..16)
            .map(|k| {
                let t_to = first + k as f64 * p.t_cycle + p.t_stance;
                (k, t_to, t_to + p.t_swing)
            })
            .filter(|&(k, t_to, _)| {
                matches!(plan.phase(side, t_to + 1e-6), Phase::Swing { k: got, .. } if got == k)
            })
            .filter(|&(_, t_to, _)| t_to < 16.0)
            .collect()
    }

    #[test]
    fn a_swing_leaves_from_the_toe_off_ankle_and_lands_on_the_heel_strike_ankle() {
        for xml in [STEADY, START_STOP, LONG] {
            let plan = plan_of(xml);
            for side in Side::BOTH {
                let all = swings(&plan, side);
                assert!(all.len() >= 3, "{side:?}: {all:?}");
                for (k, t_to, t_hs) in all {
                    let before = plan.foot(side, t_to - 1e-9);
                    let after = plan.foot(side, t_to + 1e-9);
                    assert_eq!(before.contact, Contact::Ball);
                    assert_eq!(after.contact, Contact::Swing);
                    let d = before.ankle.distance(after.ankle);
                    assert!(d <= 1e-6, "{side:?} toe off {k}: {d} m");
                    let before = plan.foot(side, t_hs - 1e-9);
                    let after = plan.foot(side, t_hs + 1e-9);
                    assert_eq!(before.contact, Contact::Swing);
                    assert_eq!(after.contact, Contact::Heel);
                    let d = before.ankle.distance(after.ankle);
                    assert!(d <= 1e-6, "{side:?} heel strike {}: {d} m", k + 1);
                    // The foot turns continuously through both too.
                    let turn = |a: &FootTarget, b: &FootTarget| {
                        a.rotation
                            .map_or(f64::NAN, |r| r.angle_between(b.rotation.unwrap_or(r)))
                    };
                    let (a, b) = (plan.foot(side, t_to - 1e-9), plan.foot(side, t_to + 1e-9));
                    assert!(turn(&a, &b) < 1e-6, "{side:?} toe off {k}");
                    assert!(
                        turn(&before, &after) < 1e-6,
                        "{side:?} heel strike {}",
                        k + 1
                    );
                }
            }
        }
    }

    #[test]
    fn the_ankle_only_moves_forward_in_the_air() {
        for xml in [STEADY, START_STOP, LONG] {
            let plan = plan_of(xml);
            for side in Side::BOTH {
                for (k, t_to, t_hs) in swings(&plan, side) {
                    let mut prev = plan.foot(side, t_to).ankle.z;
                    for t in times(t_to, t_hs - 1e-9, 500) {
                        let z = plan.foot(side, t).ankle.z;
                        assert!(z >= prev - 1e-12, "{side:?} swing {k} at {t}: {prev} → {z}");
                        prev = z;
                    }
                }
            }
        }
    }

    #[test]
    fn the_foot_clears_the_ground_in_mid_swing() {
        for xml in [STEADY, START_STOP, LONG] {
            let plan = plan_of(xml);
            let p = plan.params;
            let want = CLEARANCE * p.body_height;
            for side in Side::BOTH {
                let points = plan.foot_points(side);
                // The ground: the lowest point of the foot standing flat.
                let ground = points
                    .iter()
                    .map(|q| (plan.plant(side, 0) + *q).y)
                    .fold(f64::INFINITY, f64::min);
                for (k, t_to, _) in swings(&plan, side) {
                    let mut lowest = f64::INFINITY;
                    // Full clearance is asked through mid swing (less while the toe lifts
                    // and as the heel comes down).
                    for sigma in times(0.3, 0.65, 200) {
                        let foot = plan.foot(side, t_to + sigma * p.t_swing);
                        let rot = foot.rotation.unwrap_or(DQuat::IDENTITY);
                        for q in points {
                            lowest = lowest.min((foot.ankle + rot * q).y - ground);
                        }
                    }
                    assert!(
                        lowest >= want - 2.5e-4,
                        "{side:?} swing {k}: {lowest} m above the ground, want {want} m"
                    );
                }
            }
        }
    }

    #[test]
    fn steady_swings_are_one_path_moved_a_stride_at_a_time() {
        let plan = plan_of(STEADY);
        let p = plan.params;
        let stride = DVec3::new(0.0, 0.0, 2.0 * p.step_length);
        for side in Side::BOTH {
            let first = plan.first_heel_strike(side);
            for k in [-2, 1, 5] {
                for sigma in times(0.01, 0.99, 50) {
                    let t0 = first + p.t_stance + sigma * p.t_swing;
                    let a = plan.foot(side, t0);
                    let b = plan.foot(side, t0 + k as f64 * p.t_cycle);
                    let d = (b.ankle - a.ankle - stride * k as f64).length();
                    assert!(d < 1e-9, "{side:?} k {k} σ {sigma}: {d} m, {a:?} {b:?}");
                }
            }
            // It lands where the next plant's heel strike is.
            let land = plan.foot(side, first + p.t_cycle - 1e-9);
            let strike = plan.stance_foot(side, 1, 0.0);
            assert!(land.ankle.distance(strike.ankle) < 1e-6);
        }
    }
}
