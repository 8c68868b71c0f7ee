//! The figure's joint limits checked on the motion: where the walk or the script takes a
//! joint outside its limits (because no swivel of the limb's IK meets them, or because a
//! keyframe or the upper body's data curves go there), a warning names the joint, the axis,
//! the amount and the time. Nothing is clamped: the motion is drawn as computed.
//!
//! Limits are YXZ Euler ranges of each joint's local rotation relative to rest
//! ([`crate::skeleton::JointLimits`]); a rotation is within them when either of its two
//! YXZ Euler solutions is.

use glam::{DQuat, EulerRot};
use std::f64::consts::{PI, TAU};

use crate::skeleton::{Pose, Skeleton};

/// Most instants checked, spread evenly over the scene (every frame of a scene with fewer
/// frames), so the check costs the same for any scene length.
pub const MAX_CHECKED_INSTANTS: usize = 4000;

/// A violation smaller than this is rounding, not a motion outside the limit, radians.
const TOLERANCE: f64 = 1e-6;

/// How far `a` lies outside `[lo, hi]` modulo a full turn, radians (0 inside).
fn outside(a: f64, [lo, hi]: [f64; 2]) -> f64 {
    if hi - lo >= TAU {
        return 0.0;
    }
    let t = (a - lo).rem_euclid(TAU);
    if t <= hi - lo {
        return 0.0;
    }
    // Past the upper bound by t − (hi − lo), or before the lower one by TAU − t.
    (t - (hi - lo)).min(TAU - t)
}

/// The worst axis of `q` against `limits`: (excess in radians, axis name, the angle on that
/// axis), for the YXZ Euler family that is closer to within the limits.
fn violation(q: DQuat, limits: &crate::ik::JointLimits) -> (f64, char, f64) {
    let (y, x, z) = q.to_euler(EulerRot::YXZ);
    let families = [(x, y, z), (PI - x, y + PI, z + PI)];
    let mut best = (f64::INFINITY, 'x', 0.0);
    for (x, y, z) in families {
        let axes = [
            ('x', x, outside(x, limits.x)),
            ('y', y, outside(y, limits.y)),
            ('z', z, outside(z, limits.z)),
        ];
        let worst = axes
            .iter()
            .copied()
            .fold(('x', x, 0.0), |w, a| if a.2 > w.2 { a } else { w });
        if worst.2 < best.0 {
            best = (worst.2, worst.0, worst.1);
        }
    }
    best
}

/// Angle in degrees wrapped to (−180°, 180°].
fn degrees(a: f64) -> f64 {
    let d = (a + PI).rem_euclid(TAU) - PI;
    d.to_degrees()
}

/// One joint's worst violation: (excess rad, axis, the angle on it rad, time s, how many
/// instants were outside).
type Worst = (f64, char, f64, f64, usize);

/// Checks the pose `pose_at` gives at each of `times` (s) against the skeleton's limits and
/// returns one warning per joint that leaves them, in joint order: the axis, the limit, the
/// largest excess and when it happens, and at how many of the instants.
pub fn limit_warnings(
    sk: &Skeleton,
    times: &[f64],
    pose_at: &mut dyn FnMut(f64, &mut Pose),
) -> Vec<String> {
    let limits: Vec<Option<crate::ik::JointLimits>> =
        sk.limits().iter().map(|l| l.to_ik()).collect();
    if limits.iter().all(Option::is_none) || times.is_empty() {
        return Vec::new();
    }
    let mut worst: Vec<Option<Worst>> = vec![None; limits.len()];
    let mut pose = sk.rest_pose();
    for &t in times {
        pose_at(t, &mut pose);
        for (j, lim) in limits.iter().enumerate() {
            let (Some(lim), Some(&q)) = (lim, pose.local.get(j)) else {
                continue;
            };
            let (excess, axis, angle) = violation(q, lim);
            if excess <= TOLERANCE {
                continue;
            }
            let w = worst[j].get_or_insert((0.0, axis, angle, t, 0));
            w.4 += 1;
            if excess > w.0 {
                (w.0, w.1, w.2, w.3) = (excess, axis, angle, t);
            }
        }
    }
    let names = sk.names();
    worst
        .iter()
        .enumerate()
        .filter_map(|(j, w)| {
            let (excess, axis, angle, t, count) = (*w)?;
            let lim = limits[j]?;
            let [lo, hi] = match axis {
                'x' => lim.x,
                'y' => lim.y,
                _ => lim.z,
            };
            Some(format!(
                "warning: the {} joint leaves its limit on {axis} ({:.1}° to {:.1}°) by up to \
                 {:.1}° ({axis} = {:.1}° at {t:.3} s; outside at {count} of {} checked instants)",
                names[j],
                lo.to_degrees(),
                hi.to_degrees(),
                excess.to_degrees(),
                degrees(angle),
                times.len(),
            ))
        })
        .collect()
}

/// The instants checked for a scene of `frame_count` frames at `fps`: every frame up to
/// [`MAX_CHECKED_INSTANTS`], else that many spread evenly over the same span, s.
pub fn checked_instants(frame_count: usize, fps: f64) -> Vec<f64> {
    if frame_count == 0 || fps.is_nan() || fps <= 0.0 {
        return Vec::new();
    }
    let n = frame_count.min(MAX_CHECKED_INSTANTS);
    let last = (frame_count - 1) as f64;
    (0..n)
        .map(|i| {
            let f = if n == 1 {
                0.0
            } else {
                last * i as f64 / (n - 1) as f64
            };
            f / fps
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outside_measures_the_distance_past_either_bound_modulo_a_turn() {
        let r = [(-5f64).to_radians(), 150f64.to_radians()];
        assert_eq!(outside(0.0, r), 0.0);
        assert!((outside((-7f64).to_radians(), r) - 2f64.to_radians()).abs() < 1e-12);
        assert!((outside(155f64.to_radians(), r) - 5f64.to_radians()).abs() < 1e-12);
        // −200° is 160°: 10° past the upper bound.
        assert!((outside((-200f64).to_radians(), r) - 10f64.to_radians()).abs() < 1e-12);
        assert_eq!(outside(3.0, [-PI, PI]), 0.0);
    }

    #[test]
    fn a_rotation_outside_on_one_axis_reports_that_axis_and_amount() {
        let lim = crate::ik::JointLimits {
            x: [(-5f64).to_radians(), 150f64.to_radians()],
            y: [-PI, PI],
            z: [-PI, PI],
        };
        let q = DQuat::from_rotation_x((-12f64).to_radians());
        let (excess, axis, angle) = violation(q, &lim);
        assert_eq!(axis, 'x');
        assert!((excess - 7f64.to_radians()).abs() < 1e-9, "{excess}");
        assert!((angle - (-12f64).to_radians()).abs() < 1e-9);
        let inside = DQuat::from_rotation_x(40f64.to_radians());
        assert!(violation(inside, &lim).0 <= TOLERANCE);
    }

    #[test]
    fn checked_instants_are_every_frame_or_a_bounded_even_spread() {
        assert_eq!(checked_instants(3, 10.0), vec![0.0, 0.1, 0.2]);
        let many = checked_instants(1_000_000, 100.0);
        assert_eq!(many.len(), MAX_CHECKED_INSTANTS);
        assert_eq!(many[0], 0.0);
        assert!((many[MAX_CHECKED_INSTANTS - 1] - 999_999.0 / 100.0).abs() < 1e-9);
        assert!(checked_instants(0, 30.0).is_empty());
    }
}
