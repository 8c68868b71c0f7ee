//! The pelvis: its forward travel, the gait determinants that turn, list and sway it, and
//! its height, the constraint height the stance legs ask for (compass gait with
//! stance-knee flexion and reach caps) fitted over the cycle by a Fourier series.
//!
//! World space (H-Anim axes, metres), angles in radians, times in scene seconds.

use glam::DVec3;

use super::steps::Phase;
use super::{smoothstep, stance, Contact, PelvisTarget, WalkPlan};
use crate::skeleton::Side;

/// Harmonics of the cycle kept in the pelvis height.
pub const HEIGHT_HARMONICS: usize = 14;

/// Knee flexion a swing leg about to land may reach its landing point with, radians: real
/// legs land on a nearly straight knee (0–5°).
const LANDING_KNEE: f64 = 1.0 * std::f64::consts::PI / 180.0;

/// Least knee flexion a stance leg is ever asked to hold, radians: near full extension the
/// knee angle is ill-conditioned (1 mm of reach is several degrees), so the pelvis never
/// pulls a stance knee straighter than this.
pub(super) const STANCE_KNEE_MIN: f64 = 3.0 * std::f64::consts::PI / 180.0;

impl WalkPlan {
    /// The pelvis's forward travel at `t`, m from the rest position.
    fn travel(&self, t: f64) -> f64 {
        if let Some(d) = self.transient.as_ref().and_then(|tr| tr.travel_at(t)) {
            return d;
        }
        self.params.velocity * (t - self.timeline.origin) + self.offset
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

    /// The pelvis at time `t`: compass gait with stance-knee flexion. Each foot in stance
    /// asks for the height that gives its knee the target flexion; during double support
    /// the two are blended from the trailing to the leading leg, and no stance leg is ever
    /// stretched past 99.5 % of its length.
    pub(super) fn pelvis_raw(&self, t: f64) -> PelvisTarget {
        let p = &self.params;
        let mut pelvis = self.pelvis_flat(t);
        let mut weighted = 0.0;
        let mut weight = 0.0;
        let mut ceiling = f64::INFINITY;
        for side in Side::BOTH {
            // Never straighter than STANCE_KNEE_MIN: the knee must not snap straight.
            let l = self.knee_distance(side, STANCE_KNEE_MIN);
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
                    let reach = self.knee_distance(side, LANDING_KNEE);
                    // The leg must reach its landing point when it lands, from where the
                    // hip will be then, not from where it is now (which would pull the
                    // pelvis down before heel strike instead of in double support).
                    let at_strike = self.pelvis_flat(t + remaining);
                    if let Some(y) = self.height_for(side, &at_strike, landing.ankle, reach) {
                        ceiling = ceiling.min(y + 0.3 * smoothstep(remaining / lead).powi(2));
                    }
                }
                continue;
            }
            let foot = self.stance_foot(side, k, tau);
            // A trailing foot rolls further than nominal (`stance::planned_roll`): the
            // pelvis is asked for with the foot rolled that far, so its heel rises to keep
            // the knee on target instead of the pelvis dropping for it
            // (`stance_foot_adjusted` then rolls it further still where it needs).
            let capped = if foot.contact == Contact::Ball && !last {
                self.rolled_foot(side, k, stance::planned_roll(tau / p.t_stance))
            } else {
                foot
            };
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
            if let Some(y) = self.height_for(side, &pelvis, capped.ankle, d) {
                weighted += w * y;
                weight += w;
            }
            // A trailing leg in pre-swing rolls its foot as far as it needs (see
            // `stance_foot_adjusted`), so its cap is lifted out of the way, smoothly, once the
            // other foot is down.
            if let Some(y) = self.height_for(side, &pelvis, capped.ankle, l) {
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

    /// The pelvis at time `t` in path space on flat ground (m and rad; [`WalkPlan::pelvis`]
    /// adds the terrain). Its height is the legs' constraint
    /// height (compass gait with stance-knee flexion and reach caps) low-passed over the
    /// cycle (a Fourier series of [`HEIGHT_HARMONICS`] harmonics fitted at load time),
    /// lowered by the largest amount the smoothing rose above a leg's reach: smooth to
    /// every derivative, and every leg target stays reachable. Around a start or a stop the
    /// same constraint height smoothed in time takes over, cross-faded over a cycle.
    pub(super) fn pelvis_path(&self, t: f64) -> PelvisTarget {
        #[cfg(test)]
        super::counts::PELVIS.with(|c| c.set(c.get() + 1));
        if let Some(sp) = &self.speed {
            return sp.pelvis(t);
        }
        let mut pelvis = self.pelvis_flat(t);
        let w = std::f64::consts::TAU / self.params.t_cycle;
        let phase = t - self.timeline.origin;
        let mut y = self.height_series[0];
        for k in 1..=HEIGHT_HARMONICS {
            let (s, c) = (k as f64 * w * phase).sin_cos();
            y += self.height_series[2 * k - 1] * c + self.height_series[2 * k] * s;
        }
        if let Some((yt, wt)) = self.transient.as_ref().and_then(|tr| tr.height_at(t)) {
            y += (yt - y) * wt;
        }
        pelvis.position.y = y;
        pelvis
    }

    /// Fits the pelvis height series to the raw constraint height over one cycle.
    ///
    /// The series follows the raw height as closely as its harmonics allow while staying
    /// at or below it (a leg's reach is a ceiling): where a fit rises above the raw height
    /// the target is lowered there, locally, and the series fitted again, until what is
    /// left above is under 0.1 mm; that remainder is then taken off the mean. Lowering the
    /// whole series by its worst overshoot instead would crouch every stance knee: near a
    /// straight knee, 5 mm of pelvis height is ~12° of knee flexion.
    pub(super) fn fit_height(&mut self) {
        let n = 256;
        let tc = self.params.t_cycle;
        let w = std::f64::consts::TAU / tc;
        let o = self.timeline.origin;
        let raw: Vec<f64> = (0..n)
            .map(|i| self.pelvis_raw(o + i as f64 * tc / n as f64).position.y)
            .collect();
        let fit = |target: &[f64]| {
            let mut coef = vec![0.0; 2 * HEIGHT_HARMONICS + 1];
            coef[0] = target.iter().sum::<f64>() / n as f64;
            for k in 1..=HEIGHT_HARMONICS {
                let (mut a, mut b) = (0.0, 0.0);
                for (i, y) in target.iter().enumerate() {
                    let (s, c) = (k as f64 * w * i as f64 * tc / n as f64).sin_cos();
                    a += y * c;
                    b += y * s;
                }
                coef[2 * k - 1] = 2.0 * a / n as f64;
                coef[2 * k] = 2.0 * b / n as f64;
            }
            coef
        };
        let mut target = raw.clone();
        let mut over = 0.0f64;
        for _ in 0..200 {
            self.height_series = fit(&target);
            over = 0.0;
            for (i, r) in raw.iter().enumerate() {
                let d = self.pelvis_path(o + i as f64 * tc / n as f64).position.y - r;
                if d > 0.0 {
                    target[i] -= d;
                }
                over = over.max(d);
            }
            if over < 1e-4 {
                break;
            }
        }
        // The raw height never exceeds a leg's reach; where the smooth one still does,
        // lower it.
        self.height_series[0] -= over;
    }

    /// Hip centre of `side` for a pelvis (world, m).
    pub fn hip(&self, side: Side, pelvis: &PelvisTarget) -> DVec3 {
        pelvis.position + pelvis.rotation() * self.legs[side.index()].hip_from_root
    }
}

#[cfg(test)]
mod tests {
    use super::super::testkit::{plan_of, times, LONG, START_STOP, STEADY};
    use super::super::Contact;
    use super::*;

    #[test]
    fn the_pelvis_repeats_every_cycle_one_stride_further_on() {
        let plan = plan_of(STEADY);
        let p = plan.params;
        let stride = p.velocity * p.t_cycle;
        assert!((stride - 2.0 * p.step_length).abs() < 1e-12);
        for t in times(-3.0, 3.0, 2000) {
            let (a, b) = (plan.pelvis(t), plan.pelvis(t + p.t_cycle));
            assert!((b.position.y - a.position.y).abs() < 1e-12, "t = {t}");
            assert!((b.position.x - a.position.x).abs() < 1e-12, "t = {t}");
            assert!((b.yaw - a.yaw).abs() < 1e-12 && (b.list - a.list).abs() < 1e-12);
            assert!(
                (b.position.z - a.position.z - stride).abs() < 1e-12,
                "t = {t}"
            );
        }
        // The same in the steady stretch of a walk that starts later (phase from its origin),
        // from one height-table sample into it (see the transient tests).
        let plan = plan_of(LONG);
        let (a, b) = plan.steady_span();
        for t in times(a + p.t_cycle / 256.0, b - p.t_cycle, 1000) {
            let (u, v) = (plan.pelvis(t), plan.pelvis(t + p.t_cycle));
            assert!((v.position.y - u.position.y).abs() < 1e-12, "t = {t}");
            assert!((v.yaw - u.yaw).abs() < 1e-12 && (v.list - u.list).abs() < 1e-12);
        }
    }

    #[test]
    fn the_height_series_stays_at_or_below_the_constraint_height_it_was_fitted_to() {
        let plan = plan_of(STEADY);
        let tc = plan.params.t_cycle;
        let mut gap: f64 = 0.0;
        for i in 0..256 {
            let t = i as f64 * tc / 256.0;
            let (smooth, raw) = (plan.pelvis(t).position.y, plan.pelvis_raw(t).position.y);
            assert!(smooth <= raw + 1e-12, "t = {t}: {smooth} above {raw}");
            gap = gap.max(raw - smooth);
        }
        // … and close to it: fourteen harmonics follow the constraint height within a few cm.
        assert!(gap < 0.03, "{gap}");
    }

    #[test]
    fn no_stance_leg_is_stretched_past_its_reach() {
        for xml in [STEADY, START_STOP, LONG] {
            let plan = plan_of(xml);
            for side in Side::BOTH {
                let rig = plan.rig(side);
                let reach = rig.upper_length() + rig.lower_length();
                for t in times(-1.0, 16.0, 17000) {
                    let foot = plan.foot(side, t);
                    if foot.contact == Contact::Swing {
                        continue;
                    }
                    let d = plan.hip(side, &plan.pelvis(t)).distance(foot.ankle);
                    assert!(d <= reach, "{side:?} t = {t}: {d} m of {reach} m");
                }
            }
        }
    }

    #[test]
    fn rotation_list_and_sway_have_the_amplitudes_of_the_parameters() {
        let plan = plan_of(STEADY);
        let p = plan.params;
        let n = 20000;
        let (mut yaw, mut list): (f64, f64) = (0.0, 0.0);
        let (mut x_min, mut x_max) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut list_peak = 0.0;
        for t in times(0.0, p.t_cycle, n) {
            let q = plan.pelvis(t);
            yaw = yaw.max(q.yaw.abs());
            if q.list > list {
                list_peak = t;
            }
            list = list.max(q.list.abs());
            x_min = x_min.min(q.position.x);
            x_max = x_max.max(q.position.x);
        }
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b;
        assert!(
            close(yaw, p.pelvic_rotation),
            "{yaw} vs {}",
            p.pelvic_rotation
        );
        assert!(close(list, p.pelvic_tilt), "{list} vs {}", p.pelvic_tilt);
        let sway = x_max - x_min;
        assert!(
            close(sway, p.lateral_displacement),
            "{sway} vs {}",
            p.lateral_displacement
        );
        // At the left heel strike the left hip is forward (the pelvis turned to the right).
        let q = plan.pelvis(0.0);
        assert!((q.yaw + p.pelvic_rotation).abs() < 1e-15);
        assert!(plan.hip(Side::Left, &q).z > plan.hip(Side::Right, &q).z);
        // The right (swing) hip drops most just after the left foot's double support.
        assert!((list_peak / p.t_cycle - 0.15).abs() < 1e-3, "{list_peak}");
        let q = plan.pelvis(list_peak);
        assert!(plan.hip(Side::Right, &q).y < plan.hip(Side::Left, &q).y);
    }

    #[test]
    fn the_pelvis_travels_at_the_walking_speed_in_steady_walking_and_never_backwards() {
        let plan = plan_of(STEADY);
        let p = plan.params;
        for t in times(-2.0, 4.0, 600) {
            let z = plan.pelvis(t).position.z - plan.root_rest.z;
            assert!((z - p.velocity * t).abs() < 1e-12, "t = {t}");
        }
        let plan = plan_of(LONG);
        let (a, b) = plan.steady_span();
        let z_a = plan.pelvis(a).position.z;
        for t in times(a, b, 600) {
            let d = plan.pelvis(t).position.z - z_a;
            assert!((d - p.velocity * (t - a)).abs() < 1e-9, "t = {t}");
        }
        for xml in [START_STOP, LONG] {
            let plan = plan_of(xml);
            let mut prev = f64::NEG_INFINITY;
            for t in times(-1.0, 16.0, 17000) {
                let z = plan.pelvis(t).position.z;
                assert!(z >= prev, "t = {t}: back from {prev} to {z}");
                prev = z;
            }
        }
    }
}
