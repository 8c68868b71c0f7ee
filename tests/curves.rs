//! Curve mathematics checked against closed forms and laws that hold for all inputs.
//!
//! The property tests draw their cases from a fixed seed (`common::proptest_config`), so
//! every run checks the same 256 cases per property and a failure is never a matter of
//! chance; the cases proptest once shrank a failure to are replayed first, from
//! `tests/curves.proptest-regressions` (commit new lines it adds there). For a longer search,
//! with new random cases each time:
//!
//! ```sh
//! PROPTEST_CASES=20000 PROPTEST_RNG_SEED=$RANDOM$RANDOM cargo test --test curves
//! ```
//!
//! (the seed of a failing run reproduces it; `PROPTEST_CASES` alone searches further from
//! the fixed seed).

mod common;

use glam::{DQuat, DVec2, DVec3, EulerRot};
use proptest::prelude::*;
use strider::curves::*;

const TOL: f64 = DEFAULT_ARC_TOLERANCE;

fn vec3() -> impl Strategy<Value = DVec3> {
    (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn points3(min: usize) -> impl Strategy<Value = Vec<DVec3>> {
    prop::collection::vec(vec3(), min..8)
}

/// Strictly increasing key times with gaps in [0.1, 2] s.
fn times(n: usize) -> impl Strategy<Value = Vec<f64>> {
    (-3.0..3.0f64, prop::collection::vec(0.1..2.0f64, n - 1)).prop_map(|(t0, gaps)| {
        let mut t = vec![t0];
        for g in gaps {
            t.push(t[t.len() - 1] + g);
        }
        t
    })
}

fn wavy_path() -> CardinalSpline<DVec3> {
    CardinalSpline::new(
        &[
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.3, 0.1, 0.5),
            DVec3::new(0.0, 0.2, 1.0),
            DVec3::new(-0.4, 0.0, 1.6),
            DVec3::new(0.1, -0.1, 2.4),
        ],
        0.2,
    )
    .unwrap()
}

/// `∫ V` by Simpson's rule on each key interval: exact for a linear `V`, and a different code
/// path from the curve's own closed-form integral.
fn simpson_distance(v: &VelocityCurve, t: f64) -> f64 {
    let ts = v.times();
    let mut total = 0.0;
    for w in ts.windows(2) {
        let (a, b) = (w[0], w[1].min(t));
        if b <= a {
            break;
        }
        // Sample inside the open interval so a key's own value never comes from the neighbour.
        let m = 0.5 * (a + b);
        let (fa, fm, fb) = (
            v.velocity(a + (b - a) * 1e-12),
            v.velocity(m),
            v.velocity(b - (b - a) * 1e-12),
        );
        total += (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    }
    total
}

proptest! {
    #![proptest_config(common::proptest_config(256))]

    #[test]
    fn spline_passes_through_control_points(p in points3(2), tau in -1.0..=1.0f64) {
        let s = CardinalSpline::new(&p, tau).unwrap();
        for (i, q) in p.iter().enumerate() {
            prop_assert_eq!(s.eval(i as f64), *q);
        }
    }

    #[test]
    fn timed_spline_passes_through_keys(p in points3(2), tau in -1.0..=1.0f64, seed in times(8)) {
        let keys: Vec<(f64, DVec3)> = seed.iter().copied().zip(p.iter().copied()).collect();
        let c = TimedCardinal::new(&keys, tau).unwrap();
        for (t, q) in &keys {
            prop_assert_eq!(c.eval(*t), *q);
        }
    }

    #[test]
    fn tangents_are_tension_scaled_chords(p in points3(3), tau in -1.0..=1.0f64) {
        let s = CardinalSpline::new(&p, tau).unwrap();
        let n = p.len();
        for i in 0..n {
            let want = if i == 0 {
                (p[1] - p[0]) * (1.0 - tau)
            } else if i == n - 1 {
                (p[n - 1] - p[n - 2]) * (1.0 - tau)
            } else {
                (p[i + 1] - p[i - 1]) * ((1.0 - tau) / 2.0)
            };
            prop_assert!((s.derivative(i as f64) - want).length() < 1e-12, "i = {}", i);
            prop_assert!((s.tangents()[i] - want).length() < 1e-12);
        }
    }

    #[test]
    fn timed_tangents_are_per_second_chords(
        ys in prop::collection::vec(-3.0..3.0f64, 8), tau in -1.0..=1.0f64, t in times(8),
    ) {
        let keys: Vec<(f64, f64)> = t.iter().copied().zip(ys.iter().copied()).collect();
        let c = TimedCardinal::new(&keys, tau).unwrap();
        let k = 1.0 - tau;
        for i in 1..7 {
            let want = k * (ys[i + 1] - ys[i - 1]) / (t[i + 1] - t[i - 1]);
            prop_assert!((c.derivative(t[i]) - want).abs() < 1e-10);
        }
        prop_assert!((c.derivative(t[0]) - k * (ys[1] - ys[0]) / (t[1] - t[0])).abs() < 1e-10);
        prop_assert!((c.derivative(t[7]) - k * (ys[7] - ys[6]) / (t[7] - t[6])).abs() < 1e-10);
    }

    #[test]
    fn derivative_matches_finite_difference(p in points3(2), tau in -1.0..=1.0f64, f in 0.01..0.99f64) {
        let s = CardinalSpline::new(&p, tau).unwrap();
        let u = f * s.param_end();
        let h = 1e-6;
        let fd = (s.eval(u + h) - s.eval(u - h)) / (2.0 * h);
        // Central difference error h²/6·|p'''| plus rounding ~1e-10: both far below 1e-6.
        prop_assert!((fd - s.derivative(u)).length() < 1e-6, "{} vs {}", fd, s.derivative(u));
    }

    #[test]
    fn timed_derivative_matches_finite_difference(
        ys in prop::collection::vec((-3.0..3.0f64, -3.0..3.0f64), 6), t in times(6),
        f in 0.01..0.99f64, tau in -1.0..=1.0f64,
    ) {
        let keys: Vec<(f64, DVec2)> =
            t.iter().copied().zip(ys.iter().map(|&(a, b)| DVec2::new(a, b))).collect();
        let c = TimedCardinal::new(&keys, tau).unwrap();
        let x = t[0] + f * (t[5] - t[0]);
        let h = 1e-6;
        let fd = (c.eval(x + h) - c.eval(x - h)) / (2.0 * h);
        // Tolerance: h²/6·|p'''| with |p'''| up to ~1e4 for 0.1 s gaps, plus rounding.
        prop_assert!((fd - c.derivative(x)).length() < 1e-5, "{} vs {}", fd, c.derivative(x));
    }

    #[test]
    fn c1_at_joins(p in points3(3), tau in -1.0..=1.0f64) {
        let s = CardinalSpline::new(&p, tau).unwrap();
        let e = 1e-9;
        for (i, &q) in p.iter().enumerate().take(p.len() - 1).skip(1) {
            let u = i as f64;
            // Value: both one-sided limits equal the control point (O(e) apart).
            prop_assert!((s.eval(u - e) - q).length() < 1e-7);
            prop_assert!((s.eval(u + e) - q).length() < 1e-7);
            // Derivative: left and right limits agree (second derivative bounded, so O(e)).
            let (l, r) = (s.derivative(u - e), s.derivative(u + e));
            prop_assert!((l - r).length() < 1e-6, "join {}: {} vs {}", i, l, r);
        }
    }

    #[test]
    fn timed_c1_at_joins(ys in prop::collection::vec(-3.0..3.0f64, 6), t in times(6), tau in -1.0..=1.0f64) {
        let keys: Vec<(f64, f64)> = t.iter().copied().zip(ys.iter().copied()).collect();
        let c = TimedCardinal::new(&keys, tau).unwrap();
        let e = 1e-9;
        for i in 1..5 {
            prop_assert!((c.eval(t[i] - e) - ys[i]).abs() < 1e-6);
            prop_assert!((c.derivative(t[i] - e) - c.derivative(t[i] + e)).abs() < 1e-4);
        }
    }

    #[test]
    fn straight_spline_length_is_line_length(
        a in vec3(), dir in vec3(), n in 2usize..8, tau in 0.0..=1.0f64,
    ) {
        prop_assume!(dir.length() > 1e-3);
        // Evenly spaced collinear points: tangents are (1 − τ)·step, the cubic stays monotone
        // along the line for τ in [−2, 1], so the length is the distance end to end.
        let pts: Vec<DVec3> = (0..n).map(|i| a + dir * i as f64).collect();
        let s = CardinalSpline::new(&pts, tau).unwrap();
        let want = dir.length() * (n - 1) as f64;
        let got = s.arc_length(TOL).unwrap();
        prop_assert!((got - want).abs() <= TOL + 1e-12 * want, "{} vs {}", got, want);
        let table = ArcLengthTable::new(s, TOL).unwrap();
        prop_assert!((table.length() - want).abs() <= TOL + 1e-12 * want);
    }

    #[test]
    fn one_d_length_is_total_variation(ys in prop::collection::vec(-3.0..3.0f64, 2..6)) {
        // τ = 1: zero tangents, each piece is a monotone smoothstep from y_i to y_{i+1}.
        let s = CardinalSpline::new(&ys, 1.0).unwrap();
        let want: f64 = ys.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
        prop_assert!((s.arc_length(TOL).unwrap() - want).abs() <= TOL + 1e-12);
    }

    #[test]
    fn inverse_arc_length_round_trip(p in points3(2), tau in -0.5..=1.0f64, f in 0.0..=1.0f64) {
        let table = ArcLengthTable::new(CardinalSpline::new(&p, tau).unwrap(), TOL).unwrap();
        let s = f * table.length();
        let u = table.param_at(s);
        // Stated: |L(u) − s| ≤ 3·tol; length_at adds at most 2·tol; checked independently
        // with a much tighter quadrature too.
        prop_assert!((table.length_at(u) - s).abs() <= 5.0 * TOL, "{} vs {}", table.length_at(u), s);
        let exact = table.spline().arc_length_between(0.0, u, 1e-13).unwrap();
        prop_assert!((exact - s).abs() <= 3.0 * TOL + 1e-12, "{} vs {}", exact, s);
    }

    #[test]
    fn table_length_agrees_with_direct_quadrature(p in points3(2), tau in -1.0..=1.0f64, f in 0.0..=1.0f64) {
        let spline = CardinalSpline::new(&p, tau).unwrap();
        let u = f * spline.param_end();
        let direct = spline.arc_length_between(0.0, u, 1e-13).unwrap();
        let table = ArcLengthTable::new(spline, TOL).unwrap();
        prop_assert!((table.length_at(u) - direct).abs() <= 2.0 * TOL + 1e-12);
    }

    #[test]
    fn piecewise_linear_distance_is_exact_integral(
        vs in prop::collection::vec(0.0..3.0f64, 2..7), seed in times(7), f in 0.0..=1.0f64,
    ) {
        let keys: Vec<(f64, f64)> = seed.iter().copied().zip(vs.iter().copied()).collect();
        let v = VelocityCurve::new(&keys).unwrap();
        let t = v.start() + f * (v.end() - v.start());
        let want = simpson_distance(&v, t);
        prop_assert!((v.distance(t) - want).abs() < 1e-9, "{} vs {}", v.distance(t), want);
    }

    #[test]
    fn monotone_distance_curve_never_runs_backwards(
        steps in prop::collection::vec(prop_oneof![Just(0.0), 0.0..2.0f64], 1..7), seed in times(8),
    ) {
        let mut s = vec![0.0];
        for d in &steps {
            s.push(s[s.len() - 1] + d);
        }
        let keys: Vec<(f64, f64)> = seed.iter().copied().zip(s.iter().copied()).collect();
        let c = DistanceCurve::new(&keys).unwrap();
        for (t, d) in &keys {
            prop_assert_eq!(c.distance(*t), *d);
        }
        let (t0, t1) = (c.start(), c.end());
        let mut prev = c.distance(t0);
        for k in 1..=2000 {
            let t = t0 + (t1 - t0) * k as f64 / 2000.0;
            let now = c.distance(t);
            prop_assert!(now >= prev - 1e-12, "backwards at {}: {} < {}", t, now, prev);
            prop_assert!(c.velocity(t) >= 0.0);
            prev = now;
        }
    }

    #[test]
    fn ease_profile_covers_distance_exactly(
        d in 0.0..3.0f64, t0 in -2.0..2.0f64, len in 0.1..2.0f64, a in 0.0..=1.0f64, b in 0.0..=1.0f64,
    ) {
        let span = TimeSpan::new(t0, t0 + len).unwrap();
        // Split the window so ease_in + ease_out ≤ duration.
        let (ein, eout) = (a * len * 0.5, b * len * 0.5);
        let v = VelocityCurve::ease_in_out(d, span, ein, eout).unwrap();
        prop_assert!((v.total_distance() - d).abs() <= 1e-12 * d.max(1.0));
        prop_assert_eq!(v.start(), span.start());
        prop_assert!((v.end() - span.end()).abs() < 1e-12);
        if ein > 0.0 { prop_assert_eq!(v.velocity(t0), 0.0); }
        if eout > 0.0 { prop_assert_eq!(v.velocity(v.end()), 0.0); }
    }

    #[test]
    fn keyframe_track_hits_keys_and_never_flips(
        angles in prop::collection::vec((-4.0..4.0f64, -4.0..4.0f64, -4.0..4.0f64), 2..6),
        seed in times(6), tau in 0.0..=1.0f64,
    ) {
        let keys: Vec<EulerKey> = angles
            .iter()
            .zip(&seed)
            .map(|(&(x, y, z), &t)| EulerKey::new(t, x, y, z))
            .collect();
        let track = KeyframeTrack::new(&keys, tau).unwrap();
        for k in &keys {
            let want = DQuat::from_euler(EulerRot::YXZ, k.ry, k.rx, k.rz);
            prop_assert!(track.rotation(k.time).dot(want) > 1.0 - 1e-12, "key at {}", k.time);
        }
        // Sampled 1 ms apart, consecutive rotations are close and on the same hemisphere:
        // the angle between them is bounded by the Euler-rate magnitude times dt.
        let (t0, t1) = (track.start() - 0.1, track.end() + 0.1);
        let n = ((t1 - t0) / 1e-3) as usize;
        let mut prev = track.rotation(t0);
        for i in 1..=n {
            let q = track.rotation(t0 + (t1 - t0) * i as f64 / n as f64);
            prop_assert!(q.dot(prev) > 0.99, "flip near sample {}", i);
            prev = q;
        }
    }
}

#[test]
fn degrees_across_180_are_taken_literally() {
    let d = f64::to_radians;
    let keys = [
        EulerKey::new(0.0, 0.0, d(170.0), 0.0),
        EulerKey::new(1.0, 0.0, d(190.0), 0.0),
    ];
    let track = KeyframeTrack::new(&keys, 0.0).unwrap();
    // Two keys, τ = 0: linear in time, so the midpoint is 180°, not 0°.
    assert!((track.euler(0.5).y - d(180.0)).abs() < 1e-12);
    let want = DQuat::from_rotation_y(d(180.0));
    assert!(track.rotation(0.5).dot(want).abs() > 1.0 - 1e-12);
    // Held before and after.
    assert_eq!(track.euler(-1.0).y, d(170.0));
    assert_eq!(track.euler(5.0).y, d(190.0));
    assert_eq!(track.euler_rate(5.0), DVec3::ZERO);
}

#[test]
fn single_key_track_is_constant() {
    let track = KeyframeTrack::new(&[EulerKey::new(2.0, 0.1, 0.2, 0.3)], 0.0).unwrap();
    let want = DQuat::from_euler(EulerRot::YXZ, 0.2, 0.1, 0.3);
    for t in [-5.0, 2.0, 9.0] {
        assert!(track.rotation(t).dot(want) > 1.0 - 1e-15);
    }
}

#[test]
fn constant_velocity_gives_equal_arc_length_in_equal_time() {
    let path = wavy_path();
    let len = path.arc_length(1e-12).unwrap();
    let (t0, t1) = (1.0, 4.0);
    let v = VelocityCurve::new(&[(t0, len / (t1 - t0)), (t1, len / (t1 - t0))]).unwrap();
    let di = DoubleInterpolant::new(path.clone(), v, TimeSpan::new(t0, t1).unwrap()).unwrap();
    let n = 30;
    let want = len / n as f64;
    for k in 0..n {
        let ta = t0 + (t1 - t0) * k as f64 / n as f64;
        let tb = t0 + (t1 - t0) * (k + 1) as f64 / n as f64;
        let piece = path
            .arc_length_between(di.path_param(ta), di.path_param(tb), 1e-12)
            .unwrap();
        assert!(
            (piece - want).abs() < 1e-8,
            "interval {k}: {piece} vs {want}"
        );
    }
}

#[test]
fn straight_path_with_ease_profile_matches_closed_form() {
    // Along a straight line traversed uniformly in u, position = start + dir · S(t) with the
    // trapezoid's S in closed form: accelerate a = v/ease over the first `ease` seconds.
    let (a, b) = (DVec3::new(0.1, 0.0, 0.0), DVec3::new(0.1, 0.0, 1.4));
    let path = CardinalSpline::catmull_rom(&[a, b]).unwrap();
    let span = TimeSpan::new(2.0, 3.0).unwrap();
    let (ease, d) = (0.25, 1.4);
    let v = VelocityCurve::ease_in_out(d, span, ease, ease).unwrap();
    let cruise = d / (1.0 - ease);
    let di = DoubleInterpolant::new(path, v, span).unwrap();
    for k in 0..=100 {
        let t = 2.0 + k as f64 / 100.0;
        let local = t - 2.0;
        let s = if local <= ease {
            0.5 * cruise / ease * local * local
        } else if local <= 1.0 - ease {
            0.5 * cruise * ease + cruise * (local - ease)
        } else {
            let r = 1.0 - local;
            d - 0.5 * cruise / ease * r * r
        };
        let want = a + (b - a).normalize() * s;
        assert!((di.position(t) - want).length() < 1e-8, "t = {t}");
        assert!((di.distance(t) - s).abs() < 1e-12, "t = {t}");
    }
    assert_eq!(di.position(0.0), a);
    assert_eq!(di.position(10.0), b);
    assert_eq!(di.velocity(10.0), DVec3::ZERO);
    assert!((di.tangent(2.5) - DVec3::Z).length() < 1e-12);
}

#[test]
fn velocity_vector_matches_finite_difference_of_position() {
    let path = wavy_path();
    let len = ArcLengthTable::new(path.clone(), TOL).unwrap().length();
    let span = TimeSpan::new(0.0, 2.0).unwrap();
    let v = VelocityCurve::ease_in_out(len, span, 0.5, 0.7).unwrap();
    let di = DoubleInterpolant::new(path, v, span).unwrap();
    let h = 1e-5;
    for k in 1..40 {
        let t = 2.0 * k as f64 / 40.0;
        let fd = (di.position(t + h) - di.position(t - h)) / (2.0 * h);
        // Position accuracy 3 nm → finite-difference noise ≤ 6e-9/2e-5 = 3e-4.
        assert!(
            (fd - di.velocity(t)).length() < 1e-3,
            "t = {t}: {fd} vs {}",
            di.velocity(t)
        );
    }
}

#[test]
fn path_timing_can_start_at_an_offset() {
    let path = wavy_path();
    let len = ArcLengthTable::new(path.clone(), TOL).unwrap().length();
    let local =
        VelocityCurve::ease_in_out(len, TimeSpan::new(0.0, 1.5).unwrap(), 0.3, 0.3).unwrap();
    let di = DoubleInterpolant::starting_at(path.clone(), local.clone(), 10.0).unwrap();
    assert_eq!(di.span(), TimeSpan::new(10.0, 11.5).unwrap());
    assert_eq!(di.position(9.0), path.points()[0]);
    assert_eq!(di.position(12.0), path.points()[4]);
    assert!((di.distance(10.75) - local.distance(0.75)).abs() < 1e-12);
}

#[test]
fn distance_curve_drives_a_path() {
    let path = wavy_path();
    let len = ArcLengthTable::new(path.clone(), TOL).unwrap().length();
    let keys = [(0.0, 0.0), (0.5, 0.1 * len), (1.0, 0.9 * len), (1.5, len)];
    let di = DoubleInterpolant::new(
        path,
        DistanceCurve::new(&keys).unwrap(),
        TimeSpan::new(0.0, 1.5).unwrap(),
    )
    .unwrap();
    for (t, s) in keys {
        assert!((di.distance(t) - s).abs() < 1e-12);
        let exact = di
            .path()
            .arc_length_between(0.0, di.path_param(t), 1e-13)
            .unwrap();
        assert!((exact - s).abs() <= 3.0 * TOL + 1e-12);
    }
}

#[test]
fn errors_carry_the_numbers() {
    let path = wavy_path();
    let len = ArcLengthTable::new(path.clone(), TOL).unwrap().length();
    let span = TimeSpan::new(0.0, 1.0).unwrap();

    let short = VelocityCurve::new(&[(0.0, 1.0), (1.0, 1.0)]).unwrap();
    match DoubleInterpolant::new(path.clone(), short, span) {
        Err(CurveError::LengthMismatch {
            path_length,
            curve_distance,
            tolerance,
        }) => {
            assert!((path_length - len).abs() < 1e-12);
            assert_eq!(curve_distance, 1.0);
            assert_eq!(tolerance, length_tolerance(len));
            let msg = CurveError::LengthMismatch {
                path_length,
                curve_distance,
                tolerance,
            }
            .to_string();
            assert!(
                msg.contains("1 m") && msg.contains(&format!("{path_length}")),
                "{msg}"
            );
        }
        other => panic!("expected LengthMismatch, got {other:?}"),
    }

    let late = VelocityCurve::new(&[(0.5, len), (1.5, len)]).unwrap();
    assert_eq!(
        DoubleInterpolant::new(path.clone(), late, span),
        Err(CurveError::NotCovered {
            needed_start: 0.0,
            needed_end: 1.0,
            curve_start: 0.5,
            curve_end: 1.5
        })
    );

    assert_eq!(
        VelocityCurve::new(&[(0.0, 1.0), (1.0, -0.5)]),
        Err(CurveError::NegativeVelocity {
            index: 1,
            time: 1.0,
            velocity: -0.5
        })
    );
    assert_eq!(
        VelocityCurve::new(&[(0.0, 1.0), (1.0, 1.0), (0.5, 1.0)]),
        Err(CurveError::TimesNotIncreasing {
            index: 2,
            previous: 1.0,
            time: 0.5
        })
    );
    assert!(matches!(
        VelocityCurve::new(&[(0.0, 1.0), (f64::NAN, 1.0)]),
        Err(CurveError::NonFinite { what: "key time", index: 1, value }) if value.is_nan()
    ));
    assert_eq!(
        VelocityCurve::new(&[(0.0, 1.0), (1.0, f64::INFINITY)]),
        Err(CurveError::NonFinite {
            what: "velocity",
            index: 1,
            value: f64::INFINITY
        })
    );
    assert_eq!(
        DistanceCurve::new(&[(0.0, 1.0), (1.0, 0.5)]),
        Err(CurveError::DistanceDecreasing {
            index: 1,
            previous: 1.0,
            distance: 0.5
        })
    );
    assert_eq!(
        VelocityCurve::ease_in_out(1.0, span, 0.6, 0.6),
        Err(CurveError::BadEase {
            ease_in: 0.6,
            ease_out: 0.6,
            duration: 1.0
        })
    );
    assert_eq!(
        VelocityCurve::ease_in_out(-1.0, span, 0.1, 0.1),
        Err(CurveError::NegativeDistance { distance: -1.0 })
    );
    assert_eq!(
        TimeSpan::new(2.0, 1.0),
        Err(CurveError::EmptySpan {
            start: 2.0,
            end: 1.0
        })
    );
    assert_eq!(
        CardinalSpline::new(&[DVec3::ZERO, DVec3::new(0.0, f64::NEG_INFINITY, 0.0)], 0.0),
        Err(CurveError::NonFinite {
            what: "control point",
            index: 1,
            value: f64::NEG_INFINITY
        })
    );
    assert_eq!(
        ArcLengthTable::new(path, 0.0),
        Err(CurveError::BadTolerance { tolerance: 0.0 })
    );
    assert_eq!(
        KeyframeTrack::new(&[], 0.0),
        Err(CurveError::TooFewPoints {
            what: "keyframes",
            got: 0,
            min: 1
        })
    );
}

#[test]
fn eased_motion_starts_and_ends_at_rest_on_the_path_ends() {
    let path = wavy_path();
    let span = TimeSpan::new(0.3, 0.73).unwrap();
    let di = DoubleInterpolant::eased(path.clone(), span, 0.1, 0.15).unwrap();
    assert_eq!(di.speed(0.3), 0.0);
    assert_eq!(di.speed(0.73), 0.0);
    assert_eq!(di.position(0.3), path.points()[0]);
    assert_eq!(di.position(0.73), path.points()[4]);
    assert!((di.distance(0.73) - di.path_length()).abs() < 1e-15);
    // Tiny ramps that cannot move the window ends still give a valid curve.
    let v = VelocityCurve::ease_in_out(1.0, TimeSpan::new(1e6, 1e6 + 1.0).unwrap(), 1e-12, 0.0);
    assert!(v.is_ok(), "{v:?}");
}

/// `∫ speed` over `[0, u]` by brute force: 8-point Gauss–Legendre on `panels` equal panels per
/// segment, aligned with the segments (the speed has a kink at each control point). With
/// panels far narrower than any dip, an independent reference for the adaptive quadrature.
fn brute_force_length(s: &CardinalSpline<DVec3>, u: f64, panels: usize) -> f64 {
    const NODES: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const WEIGHTS: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let mut total = 0.0;
    for seg in 0..s.segment_count() {
        let (a, b) = (seg as f64, (seg as f64 + 1.0).min(u));
        if b <= a {
            break;
        }
        let h = (b - a) / panels as f64;
        for i in 0..panels {
            let mid = a + h * (i as f64 + 0.5);
            let sum: f64 = NODES
                .iter()
                .zip(WEIGHTS)
                .map(|(x, w)| w * (s.speed(mid - 0.5 * h * x) + s.speed(mid + 0.5 * h * x)))
                .sum();
            total += 0.5 * h * sum;
        }
    }
    total
}

/// The case proptest shrank `table_length_agrees_with_direct_quadrature` to (about one run in
/// 300 failed): repeated control points and τ ≈ 1 give a speed of 2·10⁻⁴ at u = 5 against ~30
/// around it, a dip of half-width ~10⁻⁵ that the partial step of `length_at` used to miss by
/// 3.6 nm at 1 nm tolerance.
#[test]
fn the_table_resolves_a_near_cusp_after_repeated_points() {
    let p = [
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::new(-3.748388015588707, 0.0, 4.816667419976005),
        DVec3::new(-4.807852612972553, -1.8797581250054347, 0.0),
        DVec3::new(-4.460422155847916, 1.024052641103455, 4.163448376689977),
    ];
    let (tau, f) = (0.9996560306107063, 0.8411207804057661);
    let spline = CardinalSpline::new(&p, tau).unwrap();
    let u = f * spline.param_end();
    let reference = brute_force_length(&spline, u, 1 << 17);
    let direct = spline.arc_length_between(0.0, u, 1e-13).unwrap();
    assert!(
        (direct - reference).abs() <= 1e-11,
        "{direct} vs {reference}"
    );
    let table = ArcLengthTable::new(spline, TOL).unwrap();
    let got = table.length_at(u);
    assert!((got - reference).abs() <= 2.0 * TOL, "{got} vs {reference}");
    // The inverse lands on it too.
    let back = table.param_at(reference);
    let at = brute_force_length(table.spline(), back, 1 << 17);
    assert!(
        (at - reference).abs() <= 3.0 * TOL + 1e-11,
        "{at} vs {reference}"
    );
}
