//! Arc length of Cardinal splines and its inverse.
//!
//! (The accuracy argument is on [`ArcLengthTable`], where it is rendered publicly.)

use super::cardinal::{CardinalSpline, Piecewise};
use super::error::CurveError;
use super::point::SplinePoint;

/// Default absolute arc-length tolerance, in the points' unit (metres for paths).
pub const DEFAULT_ARC_TOLERANCE: f64 = 1e-9;

/// Table entries per spline segment in [`ArcLengthTable`].
pub const TABLE_SUBDIVISIONS: usize = 8;

/// Maximum halvings in adaptive quadrature; see the module's accuracy argument.
const MAX_DEPTH: u32 = 30;

/// Newton/bisection iteration cap: bisection alone halves a bracket of at most one table
/// step 100 times, far past `f64` resolution, so the cap is never what stops a valid search.
const MAX_INVERSE_ITERATIONS: u32 = 100;

/// Bisection cap when locating speed dips: a bracket of at most 3 (one segment either side)
/// halved 100 times is below `f64` resolution at any `s` of interest; the loop stops earlier
/// once the midpoint rounds to an end.
const BISECTIONS: u32 = 100;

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

/// `∫_a^b f` to absolute accuracy `tol` (see the module's accuracy argument), for an
/// integrand whose near-singularities are `dips` (none: `&[]`): a panel is not accepted while
/// one of them is too close to it (see [`SpeedDip::too_close`]).
fn integrate(f: &impl Fn(f64) -> f64, a: f64, b: f64, tol: f64, dips: &[SpeedDip]) -> f64 {
    if a == b {
        return 0.0;
    }
    adaptive(f, a, b, gauss8(f, a, b), tol, MAX_DEPTH, dips)
}

fn adaptive(
    f: &impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    whole: f64,
    tol: f64,
    depth: u32,
    dips: &[SpeedDip],
) -> f64 {
    let m = 0.5 * (a + b);
    let left = gauss8(f, a, m);
    let right = gauss8(f, m, b);
    let halves = left + right;
    let diff = (halves - whole).abs();
    let converged = diff <= tol || diff <= 64.0 * f64::EPSILON * halves.abs();
    if depth == 0 || (converged && !dips.iter().any(|d| d.too_close(a, b, tol))) {
        return halves;
    }
    adaptive(f, a, m, left, 0.5 * tol, depth - 1, dips)
        + adaptive(f, m, b, right, 0.5 * tol, depth - 1, dips)
}

/// A local minimum of one segment's squared speed `q(s) = |p'(s)|²` that may come close to
/// zero: a cusp, or a dip narrower than a quadrature panel, where the speed's branch points
/// (the complex zeros of `q`) lie near the real axis (see "Speed dips" in the accuracy
/// argument on [`ArcLengthTable`]). Values are in the segment's local parameter `s` (one unit
/// per segment) and point units.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SpeedDip {
    /// Local `s` of the minimum; may lie outside `[0, 1]` (the cubic continued).
    at: f64,
    /// Lower bound on the distance (in the complex `s` plane) from `at` to the nearest zero of
    /// `q`, i.e. to the nearest branch point of the speed; 0 at a cusp.
    width: f64,
    /// Estimate (within a small factor) of how much the dip's rounded bottom adds to the
    /// integral over a unit interval compared with a sharp kink, in point units: what a
    /// quadrature blind to the branch points can miss.
    mass: f64,
}

/// A panel is accepted only if every branch point is at least this fraction of its width
/// away (see "Speed dips" in the accuracy argument on [`ArcLengthTable`]).
const DIP_CLEARANCE: f64 = 0.25;

/// A dip whose mass is at most this fraction of a panel's tolerance is taken as a sharp
/// kink (or, outside the panel, as no feature at all): the quadrature may miss all of it.
const NEGLIGIBLE_MASS: f64 = 1.0 / 1024.0;

impl SpeedDip {
    /// Whether a panel `[a, b]` integrated to `tol` must be split further because this dip's
    /// branch points are closer to it than [`DIP_CLEARANCE`] of its width (and the dip is not
    /// negligible at `tol`).
    fn too_close(&self, a: f64, b: f64, tol: f64) -> bool {
        let c = self.at.clamp(a, b);
        (self.at - c).hypot(self.width) < DIP_CLEARANCE * (b - a)
            && self.mass > NEGLIGIBLE_MASS * tol
    }
}

/// The (at most two) speed dips of one segment that can come within [`DIP_CLEARANCE`] of a
/// panel inside `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SegmentDips {
    dips: [SpeedDip; 2],
    count: usize,
}

impl SegmentDips {
    const NONE: SegmentDips = SegmentDips {
        dips: [SpeedDip {
            at: 0.0,
            width: 0.0,
            mass: 0.0,
        }; 2],
        count: 0,
    };

    fn as_slice(&self) -> &[SpeedDip] {
        &self.dips[..self.count]
    }
}

/// `u · v` from norms alone (polarisation), for any [`SplinePoint`].
fn dot<P: SplinePoint>(u: P, v: P) -> f64 {
    let (a, b) = ((u + v).norm(), (u - v).norm());
    0.25 * (a - b) * (a + b)
}

/// Bisection for the point where `below` turns false in `(lo, hi)`, given it holds at `lo`
/// and not at `hi`, to `f64` resolution.
fn bisect(below: impl Fn(f64) -> bool, mut lo: f64, mut hi: f64) -> (f64, f64) {
    for _ in 0..BISECTIONS {
        let m = 0.5 * (lo + hi);
        if m <= lo || m >= hi {
            break;
        }
        if below(m) {
            lo = m;
        } else {
            hi = m;
        }
    }
    (lo, hi)
}

/// Real roots of `a x² + b x + c` (any coefficient may be 0; a constant has none), unsorted.
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a == 0.0 {
        return if b == 0.0 { Vec::new() } else { vec![-c / b] };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 || !disc.is_finite() {
        return Vec::new();
    }
    // The stable pair: no cancellation between `b` and the root of the discriminant.
    let q = -0.5 * (b + disc.sqrt().copysign(b));
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}

/// The speed dips of segment `seg` (see [`SpeedDip`]).
///
/// `p'(s) = A + B s + C s²`, so `q(s) = |p'(s)|²` is a quartic whose local minima are the real
/// roots where the cubic `q'/2 = p'·p''` turns from negative to positive. The cubic's own
/// turning points (roots of a quadratic) cut the window `[-1, 2]` into monotone pieces, each
/// holding at most one root, found by bisection. A minimum farther than one segment from
/// `[0, 1]` is farther than [`DIP_CLEARANCE`] of any panel's width from that panel.
fn speed_dips<P: SplinePoint>(pieces: &Piecewise<P>, seg: usize) -> SegmentDips {
    const WINDOW: (f64, f64) = (-1.0, 2.0);
    let d0 = pieces.deriv_seg(seg, 0.0);
    let dm = pieces.deriv_seg(seg, 0.5);
    let d1 = pieces.deriv_seg(seg, 1.0);
    let c = (d1 + d0 - dm * 2.0) * 2.0;
    let b = d1 - d0 - c;
    let a = d0;
    // q(s) = q0 + q1 s + q2 s² + q3 s³ + q4 s⁴.
    let q1 = 2.0 * dot(a, b);
    let q2 = b.norm().powi(2) + 2.0 * dot(a, c);
    let q3 = 2.0 * dot(b, c);
    let q4 = c.norm().powi(2);
    let g = |s: f64| ((2.0 * q4 * s + 1.5 * q3) * s + q2) * s + 0.5 * q1;
    let mut cuts: Vec<f64> = quadratic_roots(6.0 * q4, 3.0 * q3, q2)
        .into_iter()
        .filter(|&r| r > WINDOW.0 && r < WINDOW.1)
        .collect();
    cuts.push(WINDOW.0);
    cuts.push(WINDOW.1);
    cuts.sort_by(f64::total_cmp);
    let mut out = SegmentDips::NONE;
    for w in cuts.windows(2) {
        let (l, r) = (w[0], w[1]);
        if out.count == out.dips.len() || !(g(l) < 0.0 && g(r) > 0.0) {
            continue;
        }
        let (lo, hi) = bisect(|s| g(s) < 0.0, l, r);
        let at = 0.5 * (lo + hi);
        let speed = pieces.deriv_seg(seg, at).norm();
        let width = branch_distance(speed, [q2, q3, q4], at);
        // Near the minimum the speed is ≈ sqrt(v² + b² t²), w = v / b: it exceeds the kink
        // b|t| by at most ≈ v·w (ln(2/w) + 1) over a unit interval.
        let mass = if speed == 0.0 || width == 0.0 {
            0.0
        } else {
            speed * width * ((2.0 / width).ln().max(0.0) + 1.0)
        };
        out.dips[out.count] = SpeedDip { at, width, mass };
        out.count += 1;
    }
    out
}

/// A lower bound on the distance from a minimum `at` of `q` (where `q = speed²`, `q' = 0`) to
/// the nearest complex zero of `q`, whose `s²`, `s³`, `s⁴` coefficients are `q2, q3, q4`.
///
/// With the Taylor expansion `q(at + t) = speed² + k2 t² + k3 t³ + k4 t⁴`, `q ≠ 0` wherever
/// `F(|t|) = k2 |t|² + |k3| |t|³ + k4 |t|⁴ < speed²`: the root `r` of `F(r) = speed²` is the
/// bound. With `r_j = (speed² / k_j)^(1/j)`, each term is at most `speed²` at `min r_j` and
/// their sum is below `speed²` at a third of it, so `r` is bracketed and found by bisection.
fn branch_distance(speed: f64, [q2, q3, q4]: [f64; 3], at: f64) -> f64 {
    let k = [
        (q2 + (3.0 * q3 + 6.0 * q4 * at) * at).max(0.0),
        (q3 + 4.0 * q4 * at).abs(),
        q4,
    ];
    let v2 = speed * speed;
    if v2 == 0.0 {
        return 0.0;
    }
    let upper = k
        .iter()
        .zip([2.0, 3.0, 4.0])
        .filter(|(&kj, _)| kj > 0.0)
        .map(|(&kj, j)| (v2 / kj).powf(1.0 / j))
        .fold(f64::INFINITY, f64::min);
    if !upper.is_finite() {
        return upper;
    }
    let f = |r: f64| ((k[2] * r + k[1]) * r + k[0]) * r * r;
    bisect(|r| f(r) < v2, upper / 3.0, upper).0
}

/// `∫ |p'|` over `[s0, s1]` (local `s`) within one segment `seg` of `pieces`, whose speed dips
/// are `dips`, to absolute accuracy `tol`.
fn segment_length<P: SplinePoint>(
    pieces: &Piecewise<P>,
    seg: usize,
    dips: &SegmentDips,
    s0: f64,
    s1: f64,
    tol: f64,
) -> f64 {
    // Integrating in local `s` (h = 1 for uniform splines) keeps the panel arithmetic exact at
    // segment boundaries.
    let speed = |s: f64| pieces.deriv_seg(seg, s).norm();
    integrate_speed(&speed, s0, s1, tol, dips.as_slice())
}

/// `∫ speed` over `[s0, s1]` to absolute accuracy `tol`, given the speed's dips: split at each
/// dip inside that is narrower than [`DIP_CLEARANCE`] of the interval (a cusp, or nearly one:
/// a kink inside a panel can be missed by both of its estimates alike), then integrated piece by
/// piece with shares of `tol` in proportion to their lengths, each guarded by all the dips.
fn integrate_speed(
    speed: &impl Fn(f64) -> f64,
    s0: f64,
    s1: f64,
    tol: f64,
    dips: &[SpeedDip],
) -> f64 {
    let len = s1 - s0;
    let mut cuts = [s0, s1, s1, s1];
    let mut n = 1;
    for d in dips {
        if d.at > s0 && d.at < s1 && d.width < DIP_CLEARANCE * len {
            cuts[n] = d.at;
            n += 1;
        }
    }
    if n == 1 {
        return integrate(speed, s0, s1, tol, dips);
    }
    cuts[n] = s1;
    let cuts = &mut cuts[..=n];
    cuts.sort_by(f64::total_cmp);
    cuts.windows(2)
        .map(|w| integrate(speed, w[0], w[1], tol * ((w[1] - w[0]) / len), dips))
        .sum()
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
        super::error::check_finite("parameter", 0, u0)?;
        super::error::check_finite("parameter", 1, u1)?;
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
                let dips = speed_dips(pieces, seg);
                total += segment_length(pieces, seg, &dips, s0, s1, tolerance / count);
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
/// of `Q₂` with a wide margin — the standard assumption of adaptive quadrature, which holds
/// while the integrand's complex singularities stay well away from the panel compared with its
/// width. The speed's singularities are its branch points, the complex zeros of `|p'|²`; where
/// one comes close to the real axis the rule is guarded ("Speed dips" below). Near a cusp the
/// integrand is Lipschitz with constant `L = max|p''|`, so a rule with positive weights exact
/// for constants errs by at most `L·w²` on a panel of width `w` (at most `L·w²/4` for the
/// integral and `L·w²/2` for the rule, each against the midpoint value); that falls by 4 per
/// halving while the tolerance falls by 2, so the recursion terminates. Two guards keep it
/// finite in floating point: a depth limit of 30 halvings (`MAX_DEPTH`; panel width `2⁻³⁰` of
/// a segment, error ≲ `L·10⁻¹⁸`), and acceptance once `|Q₂ − Q₁|` is at rounding level (64 ulp
/// of `|Q₂|`), so the effective tolerance is never below about `10⁻¹⁴` relative.
///
/// # Speed dips
///
/// The termination argument above is not an accuracy argument: a panel with a kink near one
/// end (or a dip narrower than the panel) can have one- and two-panel estimates that agree
/// closely while both miss the feature alike. The speed can come close to zero without
/// reaching it — tension near 1 (short tangents), repeated control points. Near a minimum
/// `s*` of speed `v` it is `≈ √(v² + b²(s − s*)²)`, a dip of half-width `w = v/b` whose branch
/// points lie about `w` off the real axis; what its rounded bottom adds over a sharp kink is
/// up to `≈ v·w·ln(1/w)` (a 7-point spline with τ ≈ 0.9997 missed 3.6 nm at 1 nm tolerance;
/// the case is a test in `tests/curves.rs`). So each segment's local minima of `|p'|²` are
/// found (the real roots of its cubic derivative, by bisection between the cubic's turning
/// points), each with a lower bound on its distance to the nearest zero of `|p'|²` (from the
/// Taylor coefficients there). Then:
///
/// * an interval is first split at each minimum inside it that is narrower than a quarter of
///   it (`DIP_CLEARANCE`): cusps and near-cusps become panel ends, where `|s − s*|·b` is
///   smooth on either side;
/// * a panel is accepted only when every such zero is at least a quarter of the panel's width
///   away, unless the dip's estimated mass `v·w·(ln(2/w) + 1)` is below `1/1024` of the
///   panel's tolerance (an exact cusp, collinear points: a kink as far as the tolerance
///   goes).
///
/// With that clearance the error estimate held in randomised checks of over 10⁵ hyperbolic
/// dips and kinks against their closed-form integral (tolerances 10⁻¹³ … 10⁻⁶, distances
/// 10⁻⁹ … 3 panel widths, beside and inside the interval): worst error 0.06·tol, against
/// 3·10⁸·tol without the guard (a unit test,
/// `the_guarded_rule_meets_its_tolerance_on_random_dips`, runs 3000 of them). The rules only
/// add break points and halvings next to a narrow dip (about `log₂(panel / w)` levels, within
/// the depth limit) and change no panel where no dip is that close: the shipped scenes' paths
/// have none.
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
    /// The speed dips of each segment.
    dips: Vec<SegmentDips>,
}

impl<P: SplinePoint> ArcLengthTable<P> {
    /// Tabulates `spline` with absolute accuracy `tolerance` (point units, e.g. metres;
    /// [`DEFAULT_ARC_TOLERANCE`] is 1 nm).
    pub fn new(spline: CardinalSpline<P>, tolerance: f64) -> Result<Self, CurveError> {
        check_tolerance(tolerance)?;
        let steps = spline.segment_count() * TABLE_SUBDIVISIONS;
        let step_tol = tolerance / steps as f64;
        let pieces = spline.pieces();
        let dips: Vec<SegmentDips> = (0..pieces.segments())
            .map(|seg| speed_dips(pieces, seg))
            .collect();
        let mut cumulative = Vec::with_capacity(steps + 1);
        cumulative.push(0.0);
        let mut total = 0.0;
        for k in 0..steps {
            let (seg, s0, s1) = Self::step_bounds(k);
            total += segment_length(pieces, seg, &dips[seg], s0, s1, step_tol);
            cumulative.push(total);
        }
        Ok(ArcLengthTable {
            spline,
            tolerance,
            cumulative,
            dips,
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
            + segment_length(
                self.spline.pieces(),
                seg,
                &self.dips[seg],
                s0,
                s.max(s0),
                self.tolerance,
            )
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
            let f = segment_length(pieces, seg, &self.dips[seg], s_lo, x, self.tolerance) - target;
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
        let got = integrate(&f, 0.0, 1.0, 1e-12, &[]);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    /// `∫_a^b √(w² + (t − x0)²) dt`, the closed form.
    fn hyperbola_integral(w: f64, x0: f64, a: f64, b: f64) -> f64 {
        let antiderivative = |t: f64| {
            let u = t - x0;
            let tail = if w > 0.0 {
                w * w * (u / w).asinh()
            } else {
                0.0
            };
            0.5 * (u * (w * w + u * u).sqrt() + tail)
        };
        antiderivative(b) - antiderivative(a)
    }

    /// The dip of `scale · √(w² + (t − x0)²)`: branch points at `x0 ± iw`, speed `scale·w`.
    fn hyperbola_dip(scale: f64, w: f64, x0: f64) -> SpeedDip {
        let mass = if w > 0.0 {
            scale * w * w * ((2.0 / w).ln().max(0.0) + 1.0)
        } else {
            0.0
        };
        SpeedDip {
            at: x0,
            width: w,
            mass,
        }
    }

    #[test]
    fn a_dip_near_the_end_fools_the_plain_rule_but_not_the_guarded_one() {
        // A dip of half-width 1e-6 at t = 0.004: both estimates of every panel miss it alike.
        let (w, x0, tol) = (1e-6, 0.004, 1e-12);
        let f = |t: f64| (w * w + (t - x0) * (t - x0)).sqrt();
        let want = hyperbola_integral(w, x0, 0.0, 1.0);
        let plain = integrate(&f, 0.0, 1.0, tol, &[]);
        assert!((plain - want).abs() > 1e6 * tol, "{plain} vs {want}");
        let dip = hyperbola_dip(1.0, w, x0);
        let guarded = integrate_speed(&f, 0.0, 1.0, tol, &[dip]);
        assert!((guarded - want).abs() <= tol, "{guarded} vs {want}");
        // A dip far from the interval changes nothing: the same panels, the same sum.
        let far = SpeedDip { at: 3.0, ..dip };
        assert_eq!(
            integrate_speed(&f, 0.0, 1.0, tol, &[far]).to_bits(),
            plain.to_bits()
        );
    }

    #[test]
    fn the_guarded_rule_meets_its_tolerance_on_random_dips() {
        // Hyperbolic dips and exact kinks of every width, inside and beside [0, 1], against
        // their closed form (the accuracy argument's randomised check, in small).
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..3000 {
            let tol = 10f64.powf(-13.0 + 7.0 * uniform());
            let scale = 10f64.powf(-1.0 + 3.0 * uniform());
            let d = 10f64.powf(-9.0 + 9.5 * uniform());
            let (x0, w) = match case % 4 {
                0 => (uniform(), d),
                1 => {
                    let angle = uniform() * std::f64::consts::FRAC_PI_2;
                    (-d * angle.cos(), d * angle.sin())
                }
                2 => (1.0 + d * uniform(), d * uniform()),
                _ => (uniform(), 0.0),
            };
            let f = |t: f64| scale * (w * w + (t - x0) * (t - x0)).sqrt();
            let want = scale * hyperbola_integral(w, x0, 0.0, 1.0);
            let got = integrate_speed(&f, 0.0, 1.0, tol, &[hyperbola_dip(scale, w, x0)]);
            let allowed = tol.max(1e-14 * want.abs());
            assert!(
                (got - want).abs() <= allowed,
                "case {case}: w {w:e} at {x0}, scale {scale}, tol {tol:e}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn speed_dips_find_a_near_cusp_and_bound_its_branch_points() {
        // p'(s) = (6s(1 − s), ε(1 − 6s(1 − s))): speed ε at s = 0, zeros of |p'|² at s ≈ ±iε/6.
        let eps = 1e-4;
        let m = DVec2::new(0.0, eps);
        let pieces = Piecewise::hermite(vec![0.0, 1.0], vec![DVec2::ZERO, DVec2::X], vec![m, m]);
        let dips = speed_dips(&pieces, 0);
        let near: Vec<&SpeedDip> = dips
            .as_slice()
            .iter()
            .filter(|d| d.at.abs() < 0.01)
            .collect();
        assert_eq!(near.len(), 1, "{dips:?}");
        let d = near[0];
        assert!(d.at.abs() < 1e-6, "{d:?}");
        let distance = eps / 6.0;
        assert!(
            d.width <= distance && d.width > 0.5 * distance,
            "{d:?} vs {distance}"
        );
        assert!(d.mass > 0.0 && d.mass < 1e-7, "{d:?}");
        // The straight line at constant speed has none.
        let line = Piecewise::hermite(
            vec![0.0, 1.0],
            vec![DVec2::ZERO, DVec2::X],
            vec![DVec2::X, DVec2::X],
        );
        assert_eq!(speed_dips(&line, 0).count, 0);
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
