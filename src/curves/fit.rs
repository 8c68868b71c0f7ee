//! Fitting a kinetic curve to a path: the velocity curve that carries a body along an
//! arc-length table through its control points at given times.

use super::arclength::ArcLengthTable;
use super::error::CurveError;
use super::motion::VelocityCurve;
use super::point::SplinePoint;

/// The velocity curve (the paper's straight-line pieces of speed) that takes a body along
/// the path of `table` through its control points at given times: zero speed at the end
/// (ease out), `v_start` m/s at the start, and a key at each interior control point's time
/// whose speeds are the least-squares fit (with a penalty on their second differences, so
/// the speed rises once and falls once) that makes the body pass each control point when
/// it is due. The curve is then corrected so its distance is exactly the path's length.
///
/// * `table`: the path, a Cardinal spline with one phantom control point at each end (they
///   set the end tangents; the path proper runs from parameter 1 to `n − 2`), so the
///   spline has `sigmas.len() + 4` control points. Lengths in metres.
/// * `sigmas`: the times of the interior control points (parameters 2 … `n − 3`) as
///   increasing fractions of `t_swing`, each in `(0, 1)`.
/// * `t_swing`: the time to cover the path, seconds; the curve's keys run from 0 to it.
/// * `v_start`: the speed at time 0, m/s (≥ 0); it covers part of the first segment.
///
/// The returned curve's [`VelocityCurve::total_distance`] is the length between
/// parameters 1 and `n − 2` (to rounding) and every key speed is ≥ 0. When the fit, shifted
/// to cover the length exactly, would need a negative speed (a short path left fast), the
/// interior speeds are scaled instead; if even stopping right after the first key would go
/// too far, the start speed itself is lowered and the interior speeds are zero (the only
/// case where the curve does not start at `v_start`).
///
/// Errors come from building the [`VelocityCurve`] (non-finite input, times not
/// increasing).
pub fn fit_velocity<P: SplinePoint>(
    table: &ArcLengthTable<P>,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curves::CardinalSpline;
    use glam::DVec3;

    /// A straight path along +x through `points` (m), with phantoms one segment beyond
    /// each end.
    fn line(points: &[f64]) -> ArcLengthTable<f64> {
        let n = points.len();
        let mut pts = vec![2.0 * points[0] - points[1]];
        pts.extend_from_slice(points);
        pts.push(2.0 * points[n - 1] - points[n - 2]);
        ArcLengthTable::new(CardinalSpline::new(&pts, 0.0).expect("spline"), 1e-12).expect("table")
    }

    /// `len` metres in five equal segments.
    fn even_line(len: f64) -> ArcLengthTable<f64> {
        line(&(0..=5).map(|i| len * i as f64 / 5.0).collect::<Vec<_>>())
    }

    /// Length of the path proper (between the phantom segments), m.
    fn proper_length<P: SplinePoint>(table: &ArcLengthTable<P>) -> f64 {
        let n = table.spline().points().len();
        table.length_at((n - 2) as f64) - table.length_at(1.0)
    }

    const SIGMAS: [f64; 4] = [0.2, 0.4, 0.6, 0.8];

    /// The contract every fit keeps: keys at 0, the control points' times and the end;
    /// the distance is the path's length; no speed below zero; at rest at the end.
    fn check_contract<P: SplinePoint>(
        table: &ArcLengthTable<P>,
        sigmas: &[f64],
        t: f64,
        v: &VelocityCurve,
    ) {
        let mut want = vec![0.0];
        want.extend(sigmas.iter().map(|s| s * t));
        want.push(t);
        assert_eq!(v.times(), &want[..]);
        let len = proper_length(table);
        assert!(
            (v.total_distance() - len).abs() <= 1e-9,
            "covers {} m of {len} m",
            v.total_distance()
        );
        assert!(
            v.velocities().iter().all(|&s| s >= 0.0),
            "{:?}",
            v.velocities()
        );
        assert_eq!(v.velocities().last(), Some(&0.0));
        assert_eq!(v.velocity(t), 0.0);
    }

    #[test]
    fn a_speed_profile_the_path_was_made_from_is_found_again() {
        // Speeds falling linearly from 1 m/s to 0 over 1 s, control points every 0.2 s:
        // the segments are what those speeds cover, the second differences are zero, so the
        // least-squares fit (smoothness penalty included) is exactly that profile.
        let speeds = [1.0, 0.8, 0.6, 0.4, 0.2, 0.0];
        let mut points = vec![0.0];
        for w in speeds.windows(2) {
            points.push(points[points.len() - 1] + 0.5 * (w[0] + w[1]) * 0.2);
        }
        let table = line(&points);
        let v = fit_velocity(&table, &SIGMAS, 1.0, 1.0).expect("fit");
        check_contract(&table, &SIGMAS, 1.0, &v);
        for (got, want) in v.velocities().iter().zip(speeds) {
            assert!((got - want).abs() < 1e-9, "{:?}", v.velocities());
        }
        // So the body passes every control point at its time.
        for (i, s) in SIGMAS.iter().enumerate() {
            let due = table.length_at((i + 2) as f64) - table.length_at(1.0);
            assert!((v.distance(*s) - due).abs() < 1e-9, "point {i}");
        }
    }

    #[test]
    fn a_curved_path_is_covered_to_the_nanometre_from_rest_and_from_a_start_speed() {
        // A swing-like arc: up and forward, then down onto the ground.
        let pts: Vec<DVec3> = [
            (0.0, -0.20, -0.05),
            (0.0, 0.0, 0.0),
            (0.0, 0.05, 0.12),
            (0.0, 0.08, 0.30),
            (0.0, 0.07, 0.50),
            (0.0, 0.04, 0.66),
            (0.0, 0.02, 0.76),
            (0.0, 0.0, 0.80),
            (0.0, -0.05, 0.82),
        ]
        .iter()
        .map(|&(x, y, z)| DVec3::new(x, y, z))
        .collect();
        let table = ArcLengthTable::new(CardinalSpline::new(&pts, 0.0).expect("spline"), 1e-9)
            .expect("table");
        let sigmas = [0.15, 0.30, 0.45, 0.60, 0.88];
        for v_start in [0.0, 0.3, 1.2] {
            let v = fit_velocity(&table, &sigmas, 0.4, v_start).expect("fit");
            check_contract(&table, &sigmas, 0.4, &v);
            assert_eq!(v.velocities()[0], v_start);
            // One hump: from rest the speed rises to a single peak, then only falls.
            let s = v.velocities();
            let peak = if v_start == 0.0 {
                let p = (0..s.len())
                    .max_by(|&a, &b| s[a].total_cmp(&s[b]))
                    .unwrap_or(0);
                assert!(s[..=p].windows(2).all(|w| w[1] >= w[0]), "{s:?}");
                p
            } else {
                (0..s.len())
                    .max_by(|&a, &b| s[a].total_cmp(&s[b]))
                    .unwrap_or(0)
            };
            assert!(s[peak..].windows(2).all(|w| w[1] <= w[0]), "{s:?}");
        }
    }

    #[test]
    fn a_plain_fit_keeps_the_start_speed_and_every_interior_speed_positive() {
        let table = even_line(0.2);
        let v = fit_velocity(&table, &SIGMAS, 1.0, 0.5).expect("fit");
        check_contract(&table, &SIGMAS, 1.0, &v);
        assert_eq!(v.velocities()[0], 0.5);
        // No interior speed had to be cut to zero.
        assert!(
            v.velocities()[1..5].iter().all(|&s| s > 0.0),
            "{:?}",
            v.velocities()
        );
    }

    #[test]
    fn a_short_swing_left_fast_scales_its_interior_speeds_and_keeps_the_start_speed() {
        // 0.2 m in 1 s leaving at 1 m/s: the fit wants a negative speed at the first
        // control point; it is cut to zero and the remaining interior speeds are scaled
        // (shifting them all down would run backwards).
        let table = even_line(0.2);
        let v = fit_velocity(&table, &SIGMAS, 1.0, 1.0).expect("fit");
        check_contract(&table, &SIGMAS, 1.0, &v);
        let s = v.velocities();
        assert_eq!(s[0], 1.0, "{s:?}");
        assert_eq!(s[1], 0.0, "{s:?}");
        assert!(s[2..5].iter().all(|&x| x > 0.0), "{s:?}");
    }

    #[test]
    fn a_swing_too_short_for_its_start_speed_slows_the_start() {
        // Even stopping at the first control point, 3 m/s over its 0.2 s would cover 0.3 m
        // of a 0.2 m path: the start speed drops to what covers the path by then.
        let table = even_line(0.2);
        let v = fit_velocity(&table, &SIGMAS, 1.0, 3.0).expect("fit");
        check_contract(&table, &SIGMAS, 1.0, &v);
        let s = v.velocities();
        assert!((s[0] - 0.2 / (0.5 * 0.2)).abs() < 1e-12, "{s:?}");
        assert!(s[1..].iter().all(|&x| x == 0.0), "{s:?}");
    }
}
