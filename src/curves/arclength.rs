//! Arc length of Cardinal splines and its inverse.
//!
//! (The accuracy argument is on [`ArcLengthTable`], where it is rendered publicly.)

use super::cardinal::{CardinalSpline, Piecewise};
use super::{CurveError, SplinePoint};

/// Default absolute arc-length tolerance, in the points' unit (metres for paths).
pub const DEFAULT_ARC_TOLERANCE: f64 = 1e-9;

/// Table entries per spline segment in [`ArcLengthTable`].
pub const TABLE_SUBDIVISIONS: usize = 8;

/// Maximum halvings in adaptive quadrature; see the module's accuracy argument.
const MAX_DEPTH: u32 = 30;

/// Newton/bisection iteration cap: bisection alone halves a bracket of at most one table
/// step 100 times, far past `f64` resolution, so the cap is never what stops a valid search.
const MAX_INVERSE_ITERATIONS: u32 = 100;

/// 8-point Gauss–Legendre nodes on `[-1, 1]` (positive half) and their weights.
const GL_NODES: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_WEIGHTS: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// One 8-point Gauss–Legendre panel over `[a, b]`.
pub(crate) fn gauss8(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut sum = 0.0;
    for (x, w) in GL_NODES.iter().zip(GL_WEIGHTS) {
        let dx = half * x;
        sum += w * (f(mid - dx) + f(mid + dx));
    }
    sum * half
}

/// `∫_a^b f` to absolute accuracy `tol` (see the module's accuracy argument).
pub(crate) fn integrate(f: &impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    adaptive(f, a, b, gauss8(f, a, b), tol, MAX_DEPTH)
}

fn adaptive(f: &impl Fn(f64) -> f64, a: f64, b: f64, whole: f64, tol: f64, depth: u32) -> f64 {
    let m = 0.5 * (a + b);
    let left = gauss8(f, a, m);
    let right = gauss8(f, m, b);
    let halves = left + right;
    let diff = (halves - whole).abs();
    if depth == 0 || diff <= tol || diff <= 64.0 * f64::EPSILON * halves.abs() {
        return halves;
    }
    adaptive(f, a, m, left, 0.5 * tol, depth - 1) + adaptive(f, m, b, right, 0.5 * tol, depth - 1)
}

/// `∫ |p'|` over `[u0, u1]` within one segment `seg` of `pieces`, as local `s` values.
fn segment_length<P: SplinePoint>(
    pieces: &Piecewise<P>,
    seg: usize,
    s0: f64,
    s1: f64,
    tol: f64,
) -> f64 {
    // Integrating in local `s` (h = 1 for uniform splines) keeps the panel arithmetic exact at
    // segment boundaries.
    let speed = |s: f64| pieces.deriv_seg(seg, s).norm();
    integrate(&speed, s0, s1, tol)
}

fn check_tolerance(tolerance: f64) -> Result<(), CurveError> {
    if tolerance.is_finite() && tolerance > 0.0 {
        Ok(())
    } else {
        Err(CurveError::BadTolerance { tolerance })
    }
}

impl<P: SplinePoint> CardinalSpline<P> {
    /// Total arc length, within absolute `tolerance` (point units; see the accuracy argument
    /// on [`ArcLengthTable`]).
    pub fn arc_length(&self, tolerance: f64) -> Result<f64, CurveError> {
        self.arc_length_between(0.0, self.param_end(), tolerance)
    }

    /// Arc length between parameters `u0 ≤ u1` (both clamped to `[0, n − 1]`; reversed
    /// bounds give the negated length), within absolute `tolerance`.
    pub fn arc_length_between(&self, u0: f64, u1: f64, tolerance: f64) -> Result<f64, CurveError> {
        check_tolerance(tolerance)?;
        super::check_finite("parameter", 0, u0)?;
        super::check_finite("parameter", 1, u1)?;
        if u1 < u0 {
            return self.arc_length_between(u1, u0, tolerance).map(|l| -l);
        }
        let pieces = self.pieces();
        let end = self.param_end();
        let (u0, u1) = (u0.clamp(0.0, end), u1.clamp(0.0, end));
        let (i0, i1) = (
            (u0.floor() as usize).min(pieces.segments() - 1),
            (u1.ceil() as usize).max(1) - 1,
        );
        let count = (i1 + 1).saturating_sub(i0).max(1) as f64;
        let mut total = 0.0;
        for seg in i0..=i1 {
            let s0 = (u0 - seg as f64).clamp(0.0, 1.0);
            let s1 = (u1 - seg as f64).clamp(0.0, 1.0);
            if s1 > s0 {
                total += segment_length(pieces, seg, s0, s1, tolerance / count);
            }
        }
        Ok(total)
    }
}

/// A Cardinal spline with a cumulative arc-length table, for fast arc length and inverse arc
/// length (distance → parameter) lookups.
///
/// Built once in `O(segments)`; each lookup is a binary search plus a few short quadratures.
/// Accuracy: [`length_at`](Self::length_at) within `2·tolerance`; [`param_at`](Self::param_at)
/// returns `u` with `|L(u) − s| ≤ 3·tolerance`, hence a point within `3·tolerance` of the exact
/// one (argument below).
///
/// # Accuracy argument
///
/// On each segment the speed `|p'(u)|` is the norm of a quadratic polynomial in `u`: analytic
/// wherever `p' ≠ 0`, and Lipschitz (a kink, never a jump) at an isolated cusp where `p' = 0`.
///
/// The quadrature is adaptive 8-point Gauss–Legendre (exact for polynomials of degree 15). On an
/// interval it compares the one-panel estimate `Q₁` with the two-half-panel estimate `Q₂` and
/// accepts `Q₂` when `|Q₂ − Q₁| ≤ tol`, otherwise it recurses into both halves with `tol / 2`
/// each, so the accepted pieces' estimates sum to at most the requested `tol`. For a smooth
/// integrand the error of `Q₂` is about `2⁻¹⁶` of that of `Q₁`, so `|Q₂ − Q₁|` bounds the error
/// of `Q₂` with a wide margin (the standard assumption of adaptive quadrature: it can be fooled
/// only by features narrower than a panel that all 16 nodes miss, which a cubic's speed does not
/// have). Near a cusp the integrand is Lipschitz with constant `L = max|p''|`, so a rule with
/// positive weights exact for constants errs by at most `L·w²` on a panel of width `w` (at
/// most `L·w²/4` for the integral and `L·w²/2` for the rule, each against the midpoint
/// value); that falls by 4 per halving while the tolerance falls by 2, so the recursion
/// terminates. Two guards keep it finite in floating point: a depth limit of 30 halvings
/// (`MAX_DEPTH`; panel width `2⁻³⁰` of a segment, error ≲ `L·10⁻¹⁸`), and acceptance once
/// `|Q₂ − Q₁|` is at rounding level (64 ulp of `|Q₂|`), so the
/// effective tolerance is never below about `10⁻¹⁴` relative.
///
/// [`ArcLengthTable`] stores cumulative lengths at [`TABLE_SUBDIVISIONS`] equal parameter
/// steps per segment, each step integrated with `tol / (number of steps)`: every stored
/// cumulative length is within `tol` of the true one. A partial step is integrated with `tol`,
/// so [`ArcLengthTable::length_at`] is within `2·tol`.
///
/// The inverse ([`ArcLengthTable::param_at`]) finds the step whose cumulative lengths bracket
/// `s`, then solves `f(u) = L(u) − s = 0` by Newton's method (`f' = |p'(u)| ≥ 0`, so `f` is
/// non-decreasing) inside the bracket, falling back to bisection whenever a Newton step leaves
/// the bracket or the speed vanishes. It stops when `|f(u)| ≤ tol`, so the returned `u`
/// satisfies `|L(u) − s| ≤ 3·tol` (table + partial integral + stopping test). Because a chord is
/// never longer than its arc, the returned point is within `3·tol` (in space) of the exact
/// point at arc length `s`. Where the speed is bounded below by `v`, the parameter itself is
/// within `3·tol / v`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArcLengthTable<P> {
    spline: CardinalSpline<P>,
    tolerance: f64,
    /// Cumulative arc length at `u = k / TABLE_SUBDIVISIONS`, `k = 0 ..= segments · SUB`.
    cumulative: Vec<f64>,
}

impl<P: SplinePoint> ArcLengthTable<P> {
    /// Tabulates `spline` with absolute accuracy `tolerance` (point units, e.g. metres;
    /// [`DEFAULT_ARC_TOLERANCE`] is 1 nm).
    pub fn new(spline: CardinalSpline<P>, tolerance: f64) -> Result<Self, CurveError> {
        check_tolerance(tolerance)?;
        let steps = spline.segment_count() * TABLE_SUBDIVISIONS;
        let step_tol = tolerance / steps as f64;
        let mut cumulative = Vec::with_capacity(steps + 1);
        cumulative.push(0.0);
        let mut total = 0.0;
        for k in 0..steps {
            let (seg, s0, s1) = Self::step_bounds(k);
            total += segment_length(spline.pieces(), seg, s0, s1, step_tol);
            cumulative.push(total);
        }
        Ok(ArcLengthTable {
            spline,
            tolerance,
            cumulative,
        })
    }

    /// Segment and local `[s0, s1]` of table step `k`.
    fn step_bounds(k: usize) -> (usize, f64, f64) {
        let seg = k / TABLE_SUBDIVISIONS;
        let j = k % TABLE_SUBDIVISIONS;
        let sub = TABLE_SUBDIVISIONS as f64;
        (seg, j as f64 / sub, (j + 1) as f64 / sub)
    }

    /// The tabulated spline.
    pub fn spline(&self) -> &CardinalSpline<P> {
        &self.spline
    }

    /// The absolute tolerance the table was built with (point units).
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Total arc length (point units), within `tolerance`.
    pub fn length(&self) -> f64 {
        self.cumulative[self.cumulative.len() - 1]
    }

    /// Arc length from `u = 0` to `u` (clamped to `[0, n − 1]`), within `2·tolerance`.
    pub fn length_at(&self, u: f64) -> f64 {
        let end = self.spline.param_end();
        if u.is_nan() {
            return f64::NAN;
        }
        let u = u.clamp(0.0, end);
        if u >= end {
            return self.length();
        }
        let steps = self.cumulative.len() - 1;
        let k = ((u * TABLE_SUBDIVISIONS as f64).floor() as usize).min(steps - 1);
        let (seg, s0, _) = Self::step_bounds(k);
        let s = u - seg as f64;
        self.cumulative[k]
            + segment_length(self.spline.pieces(), seg, s0, s.max(s0), self.tolerance)
    }

    /// The parameter `u` at arc length `s` from the start (`s` clamped to `[0, length]`):
    /// `|L(u) − s| ≤ 3·tolerance`. Where the path stands still (zero-length pieces) any `u`
    /// with that length may be returned. NaN gives NaN.
    pub fn param_at(&self, s: f64) -> f64 {
        if s.is_nan() {
            return f64::NAN;
        }
        let total = self.length();
        if s <= 0.0 {
            return 0.0;
        }
        if s >= total {
            return self.spline.param_end();
        }
        // First table entry strictly above s; the bracketing step is the one before it.
        let k = self
            .cumulative
            .partition_point(|&c| c <= s)
            .clamp(1, self.cumulative.len() - 1)
            - 1;
        let (seg, s_lo, s_hi) = Self::step_bounds(k);
        let (l_lo, l_hi) = (self.cumulative[k], self.cumulative[k + 1]);
        let pieces = self.spline.pieces();
        let target = s - l_lo;
        if l_hi <= l_lo {
            return seg as f64 + s_lo;
        }
        let (mut lo, mut hi) = (s_lo, s_hi);
        // Start from linear interpolation in the step: exact for constant speed.
        let mut x = s_lo + (s_hi - s_lo) * (target / (l_hi - l_lo));
        for _ in 0..MAX_INVERSE_ITERATIONS {
            let f = segment_length(pieces, seg, s_lo, x, self.tolerance) - target;
            if f.abs() <= self.tolerance {
                break;
            }
            if f < 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let speed = pieces.deriv_seg(seg, x).norm();
            let newton = x - f / speed;
            // Newton only if it stays strictly inside the bracket (also rejects speed 0 → ±inf
            // and NaN); otherwise bisect, which always halves the bracket.
            x = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo <= f64::EPSILON * 4.0 {
                break;
            }
        }
        seg as f64 + x
    }

    /// The point at arc length `s` from the start (clamped to `[0, length]`), within
    /// `3·tolerance` of the exact point.
    pub fn point_at_length(&self, s: f64) -> P {
        self.spline.eval(self.param_at(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn gauss8_is_exact_to_degree_15() {
        for k in 0..=15 {
            let got = gauss8(&|x: f64| x.powi(k), 0.0, 1.0);
            let want = 1.0 / (k as f64 + 1.0);
            assert!((got - want).abs() < 1e-15, "x^{k}: {got} vs {want}");
        }
        let got = gauss8(&|x: f64| x.powi(16), 0.0, 1.0);
        assert!((got - 1.0 / 17.0).abs() > 1e-12, "degree 16 is not exact");
    }

    #[test]
    fn adaptive_handles_a_kink() {
        // |x − 1/3| on [0, 1]: a Lipschitz kink like a cusp's speed.
        let f = |x: f64| (x - 1.0 / 3.0).abs();
        let want = (1.0 / 9.0 + 4.0 / 9.0) / 2.0;
        let got = integrate(&f, 0.0, 1.0, 1e-12);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    #[test]
    fn quarter_circle_approximation_close_to_quadrature_reference() {
        // A crude reference: a dense polyline (chords underestimate by O(h²)).
        let pts: Vec<DVec2> = (0..=6)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_2 / 6.0;
                DVec2::new(a.cos(), a.sin())
            })
            .collect();
        let s = CardinalSpline::new(&pts, 0.0).unwrap();
        let n = 200_000;
        let poly: f64 = (0..n)
            .map(|i| {
                let u0 = 6.0 * i as f64 / n as f64;
                let u1 = 6.0 * (i + 1) as f64 / n as f64;
                (s.eval(u1) - s.eval(u0)).length()
            })
            .sum();
        let l = s.arc_length(1e-12).unwrap();
        assert!((l - poly).abs() < 1e-9, "{l} vs polyline {poly}");
        assert!((l - std::f64::consts::FRAC_PI_2).abs() < 1e-2);
    }
}
