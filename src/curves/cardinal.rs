//! Cardinal splines: piecewise cubic Hermite curves whose tangents come from the neighbouring
//! control points, scaled by `1 − τ`.

use super::error::{check_finite, check_times, CurveError};
use super::point::SplinePoint;

/// Piecewise cubic in power form over knots: on segment `i`, with `s = (t − t_i) / h_i` in
/// `[0, 1]`, the value is `a + b s + c s² + d s³`.
///
/// Power form makes evaluation and differentiation a handful of multiplies, which matters for
/// arc-length quadrature (hundreds of speed evaluations per inverse lookup).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Piecewise<P> {
    /// Knot values (parameter or seconds), strictly increasing, at least 2.
    knots: Vec<f64>,
    /// Values at the knots, returned exactly at the knots.
    values: Vec<P>,
    /// Tangents at the knots, per unit knot parameter.
    tangents: Vec<P>,
    /// `[a, b, c, d]` per segment.
    coeffs: Vec<[P; 4]>,
}

impl<P: SplinePoint> Piecewise<P> {
    /// Hermite pieces through `values` at `knots` with the given per-unit-knot `tangents`.
    /// Callers have validated the inputs (same lengths ≥ 2, increasing finite knots).
    pub(crate) fn hermite(knots: Vec<f64>, values: Vec<P>, tangents: Vec<P>) -> Self {
        let coeffs = (0..knots.len() - 1)
            .map(|i| {
                let h = knots[i + 1] - knots[i];
                let (p0, p1) = (values[i], values[i + 1]);
                let (m0, m1) = (tangents[i] * h, tangents[i + 1] * h);
                let c = (p1 - p0) * 3.0 - m0 * 2.0 - m1;
                let d = (p0 - p1) * 2.0 + m0 + m1;
                [p0, m0, c, d]
            })
            .collect();
        Piecewise {
            knots,
            values,
            tangents,
            coeffs,
        }
    }

    /// Cardinal tangents `m_i = (1 − τ)(p_{i+1} − p_{i−1}) / (t_{i+1} − t_{i−1})` with phantom
    /// end points reflected through the ends (`p_{−1} = 2p_0 − p_1`, `t_{−1} = 2t_0 − t_1`),
    /// which gives the end tangents `(1 − τ)(p_1 − p_0) / (t_1 − t_0)` and their mirror.
    pub(crate) fn cardinal(knots: Vec<f64>, values: Vec<P>, tension: f64) -> Self {
        let n = values.len();
        let k = 1.0 - tension;
        let tangents = (0..n)
            .map(|i| {
                let (lo, hi) = (i.saturating_sub(1), (i + 1).min(n - 1));
                (values[hi] - values[lo]) * (k / (knots[hi] - knots[lo]))
            })
            .collect();
        Self::hermite(knots, values, tangents)
    }

    pub(crate) fn knots(&self) -> &[f64] {
        &self.knots
    }

    pub(crate) fn values(&self) -> &[P] {
        &self.values
    }

    pub(crate) fn tangents(&self) -> &[P] {
        &self.tangents
    }

    pub(crate) fn segments(&self) -> usize {
        self.coeffs.len()
    }

    pub(crate) fn start(&self) -> f64 {
        self.knots[0]
    }

    pub(crate) fn end(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// Segment index and local `s` for `t` inside `[start, end]` (clamped). A knot belongs to
    /// the segment it starts, so values at knots are the stored points exactly.
    pub(crate) fn locate(&self, t: f64) -> (usize, f64) {
        let last = self.segments() - 1;
        let i = self.knots.partition_point(|&k| k <= t).clamp(1, last + 1) - 1;
        let h = self.knots[i + 1] - self.knots[i];
        let s = ((t - self.knots[i]) / h).clamp(0.0, 1.0);
        (i, s)
    }

    /// Value on segment `i` at local `s`.
    pub(crate) fn eval_seg(&self, i: usize, s: f64) -> P {
        let [a, b, c, d] = self.coeffs[i];
        a + (b + (c + d * s) * s) * s
    }

    /// Derivative with respect to the knot parameter on segment `i` at local `s`.
    pub(crate) fn deriv_seg(&self, i: usize, s: f64) -> P {
        let [_, b, c, d] = self.coeffs[i];
        let h = self.knots[i + 1] - self.knots[i];
        (b + (c * 2.0 + d * (3.0 * s)) * s) * (1.0 / h)
    }

    /// Value at `t`, clamped to the end values outside the knot range; exact at the knots.
    pub(crate) fn eval(&self, t: f64) -> P {
        if t >= self.end() {
            return self.values[self.values.len() - 1];
        }
        let (i, s) = self.locate(t);
        self.eval_seg(i, s)
    }

    /// Derivative at `t` with `t` clamped into the knot range (one-sided at the ends).
    pub(crate) fn deriv_clamped(&self, t: f64) -> P {
        let (i, s) = self.locate(t);
        self.deriv_seg(i, s)
    }
}

fn check_points<P: SplinePoint>(points: &[P]) -> Result<(), CurveError> {
    if points.len() < 2 {
        return Err(CurveError::TooFewPoints {
            what: "control points",
            got: points.len(),
            min: 2,
        });
    }
    for (i, p) in points.iter().enumerate() {
        if let Some(value) = p.non_finite_component() {
            return Err(CurveError::NonFinite {
                what: "control point",
                index: i,
                value,
            });
        }
    }
    Ok(())
}

/// Checks a tension τ: finite and in `[-1, 1]`.
pub(crate) fn check_tension(tension: f64) -> Result<(), CurveError> {
    check_finite("tension", 0, tension)?;
    if !(-1.0..=1.0).contains(&tension) {
        return Err(CurveError::TensionOutOfRange { tension });
    }
    Ok(())
}

/// A uniform-parameter Cardinal spline through `n ≥ 2` control points, for paths.
///
/// The parameter `u` runs over `[0, n − 1]`; control point `i` sits at `u = i` exactly.
/// Tangents (per unit `u`) are `m_i = (1 − τ)/2 · (p_{i+1} − p_{i−1})`; at the ends a phantom
/// point is reflected through the end point (`p_{−1} = 2p_0 − p_1`), so
/// `m_0 = (1 − τ)(p_1 − p_0)` and `m_{n−1} = (1 − τ)(p_{n−1} − p_{n−2})`. τ = 0 is Catmull–Rom;
/// with two points and τ = 0 the spline is the straight line traversed at constant speed.
///
/// Outside `[0, n − 1]`, `u` is clamped: [`eval`](Self::eval) returns the end point and
/// [`derivative`](Self::derivative) the end tangent (so a direction stays defined).
#[derive(Debug, Clone, PartialEq)]
pub struct CardinalSpline<P> {
    pieces: Piecewise<P>,
    tension: f64,
}

impl<P: SplinePoint> CardinalSpline<P> {
    /// Builds the spline through `points` (at least 2, finite) with tension `tension` in
    /// `[-1, 1]` (0 = Catmull–Rom; 1 = zero tangents; negative overshoots more).
    pub fn new(points: &[P], tension: f64) -> Result<Self, CurveError> {
        check_points(points)?;
        check_tension(tension)?;
        let knots = (0..points.len()).map(|i| i as f64).collect();
        Ok(CardinalSpline {
            pieces: Piecewise::cardinal(knots, points.to_vec(), tension),
            tension,
        })
    }

    /// A Catmull–Rom spline (τ = 0) through `points`.
    pub fn catmull_rom(points: &[P]) -> Result<Self, CurveError> {
        Self::new(points, 0.0)
    }

    /// The control points.
    pub fn points(&self) -> &[P] {
        self.pieces.values()
    }

    /// The tangents at the control points, per unit `u` (same unit as the points).
    pub fn tangents(&self) -> &[P] {
        self.pieces.tangents()
    }

    /// The tension τ.
    pub fn tension(&self) -> f64 {
        self.tension
    }

    /// Number of cubic segments, `n − 1`.
    pub fn segment_count(&self) -> usize {
        self.pieces.segments()
    }

    /// The last parameter value, `n − 1`.
    pub fn param_end(&self) -> f64 {
        self.pieces.end()
    }

    /// The point at parameter `u` (clamped to `[0, n − 1]`).
    pub fn eval(&self, u: f64) -> P {
        self.pieces.eval(u)
    }

    /// `dp/du` at parameter `u` (clamped to `[0, n − 1]`; at an interior control point the
    /// value from the segment it starts, which equals the other side's: the spline is C¹).
    pub fn derivative(&self, u: f64) -> P {
        self.pieces.deriv_clamped(u)
    }

    /// Speed `|dp/du|` (point units per unit `u`) at clamped `u`.
    pub fn speed(&self, u: f64) -> f64 {
        self.derivative(u).norm()
    }

    pub(crate) fn pieces(&self) -> &Piecewise<P> {
        &self.pieces
    }
}

/// A Cardinal spline over non-uniform key times, for keyframes: `n ≥ 2` keys `(t_i, p_i)`
/// with strictly increasing times in seconds.
///
/// Tangents per second: `m_i = (1 − τ)(p_{i+1} − p_{i−1}) / (t_{i+1} − t_{i−1})`; at the ends
/// the phantom key is reflected in both time and value, giving
/// `m_0 = (1 − τ)(p_1 − p_0)/(t_1 − t_0)` and the mirror at the last key. With two keys and
/// τ = 0 the curve is linear in time.
///
/// Outside `[t_0, t_{n−1}]` the curve holds its end value: [`eval`](Self::eval) returns the
/// first/last point and [`derivative`](Self::derivative) returns zero. At `t_{n−1}` itself the
/// derivative is the one-sided one from inside.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedCardinal<P> {
    pieces: Piecewise<P>,
    tension: f64,
}

impl<P: SplinePoint> TimedCardinal<P> {
    /// Builds the curve through `keys` = `(time in seconds, value)`, at least 2, with
    /// strictly increasing finite times, and tension `tension` in `[-1, 1]`.
    pub fn new(keys: &[(f64, P)], tension: f64) -> Result<Self, CurveError> {
        let (times, points): (Vec<f64>, Vec<P>) = keys.iter().copied().unzip();
        check_points(&points)?;
        check_times(&times)?;
        check_tension(tension)?;
        Ok(TimedCardinal {
            pieces: Piecewise::cardinal(times, points, tension),
            tension,
        })
    }

    /// Key times, seconds.
    pub fn times(&self) -> &[f64] {
        self.pieces.knots()
    }

    /// Key values.
    pub fn points(&self) -> &[P] {
        self.pieces.values()
    }

    /// Tangents at the keys, value units per second.
    pub fn tangents(&self) -> &[P] {
        self.pieces.tangents()
    }

    /// The tension τ.
    pub fn tension(&self) -> f64 {
        self.tension
    }

    /// First key time, seconds.
    pub fn start(&self) -> f64 {
        self.pieces.start()
    }

    /// Last key time, seconds.
    pub fn end(&self) -> f64 {
        self.pieces.end()
    }

    /// The value at time `t` seconds; the first/last key value outside the key range.
    pub fn eval(&self, t: f64) -> P {
        self.pieces.eval(t)
    }

    /// The rate of change per second at `t`; zero outside `[start, end]`.
    pub fn derivative(&self, t: f64) -> P {
        if t < self.start() || t > self.end() {
            P::ZERO
        } else {
            self.pieces.deriv_clamped(t)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn pts() -> Vec<DVec3> {
        vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.5, 0.2),
            DVec3::new(2.0, -0.3, 1.0),
            DVec3::new(2.5, 0.0, 3.0),
        ]
    }

    #[test]
    fn passes_through_points_exactly() {
        let s = CardinalSpline::new(&pts(), 0.3).unwrap();
        for (i, p) in pts().iter().enumerate() {
            assert_eq!(s.eval(i as f64), *p, "point {i}");
        }
    }

    #[test]
    fn tangents_are_scaled_chords() {
        let tau = 0.25;
        let p = pts();
        let s = CardinalSpline::new(&p, tau).unwrap();
        for i in 1..p.len() - 1 {
            let want = (p[i + 1] - p[i - 1]) * ((1.0 - tau) / 2.0);
            assert!(
                (s.derivative(i as f64) - want).length() < 1e-12,
                "tangent {i}"
            );
        }
        assert!((s.derivative(0.0) - (p[1] - p[0]) * (1.0 - tau)).length() < 1e-12);
        assert!((s.derivative(3.0) - (p[3] - p[2]) * (1.0 - tau)).length() < 1e-12);
    }

    #[test]
    fn clamps_outside() {
        let s = CardinalSpline::new(&pts(), 0.0).unwrap();
        assert_eq!(s.eval(-1.0), pts()[0]);
        assert_eq!(s.eval(7.0), pts()[3]);
        assert_eq!(s.derivative(9.0), s.derivative(3.0));
        let t = TimedCardinal::new(&[(1.0, 2.0), (3.0, 4.0)], 0.0).unwrap();
        assert_eq!(t.eval(0.0), 2.0);
        assert_eq!(t.eval(5.0), 4.0);
        assert_eq!(t.derivative(0.5), 0.0);
        assert_eq!(t.derivative(3.5), 0.0);
        assert!((t.derivative(3.0) - 1.0).abs() < 1e-12);
        assert!((t.eval(2.5) - 3.5).abs() < 1e-12, "two keys, τ = 0: linear");
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(
            CardinalSpline::new(&[1.0], 0.0),
            Err(CurveError::TooFewPoints {
                what: "control points",
                got: 1,
                min: 2
            })
        );
        assert_eq!(
            CardinalSpline::new(&[1.0, 2.0], 1.5),
            Err(CurveError::TensionOutOfRange { tension: 1.5 })
        );
        assert!(matches!(
            CardinalSpline::new(&[1.0, f64::NAN], 0.0),
            Err(CurveError::NonFinite { index: 1, .. })
        ));
        assert_eq!(
            TimedCardinal::new(&[(0.0, 1.0), (2.0, 1.0), (2.0, 3.0)], 0.0),
            Err(CurveError::TimesNotIncreasing {
                index: 2,
                previous: 2.0,
                time: 2.0
            })
        );
    }
}
