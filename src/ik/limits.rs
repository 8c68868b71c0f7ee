//! Joint limits (YXZ Euler ranges) and their analytic feasible swivel-angle intervals.
//!
//! Every entry of a joint rotation that depends on the swivel angle ψ has the form
//! `α cos ψ + β sin ψ + γ` ([`TrigMat`]). A YXZ Euler limit boundary (`x = x_b`, `y = y_b` or
//! `z = z_b`) is then one equation `A cos ψ + B sin ψ + C = 0` with at most two roots. Between two
//! consecutive roots (over all joints) feasibility cannot change, so one test per sub-interval
//! gives the exact feasible set, for both Euler solution families of every joint at once.

use super::error::IkError;
use glam::{DMat3, DQuat};
use std::f64::consts::{PI, TAU};

/// Per-axis limits of one joint's local rotation as YXZ Euler angles
/// (`q = Ry(y) * Rx(x) * Rz(z)`), radians, `[min, max]` with `min <= max`.
///
/// An angle `a` is inside `[min, max]` when some `a + 2πk` is; a range of width ≥ 2π is free.
/// A rotation is within limits when **either** of its two YXZ Euler solutions
/// (`x` and `π − x`) is inside all three ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Range of the X (middle) Euler angle, radians.
    pub x: [f64; 2],
    /// Range of the Y (first) Euler angle, radians.
    pub y: [f64; 2],
    /// Range of the Z (last) Euler angle, radians.
    pub z: [f64; 2],
}

/// Limits for the three joints of a limb; `None` = unconstrained.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimbLimits {
    /// Proximal spherical joint (hip / shoulder), local rotation in the limb frame.
    pub root: Option<JointLimits>,
    /// Revolute joint (knee / elbow), local rotation in the root's frame.
    pub mid: Option<JointLimits>,
    /// Distal spherical joint (ankle / wrist), local rotation in the mid's frame.
    pub end: Option<JointLimits>,
}

fn range_ok(r: [f64; 2]) -> bool {
    r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]
}

fn free(r: [f64; 2]) -> bool {
    r[1] - r[0] >= TAU
}

/// `a` inside `[lo, hi]` modulo 2π.
fn in_range(a: f64, r: [f64; 2]) -> bool {
    if free(r) {
        return true;
    }
    let t = (a - r[0]).rem_euclid(TAU);
    t <= r[1] - r[0] + 1e-12 || t >= TAU - 1e-12
}

impl JointLimits {
    /// No limit on any axis.
    pub const FREE: JointLimits = JointLimits {
        x: [-PI, PI],
        y: [-PI, PI],
        z: [-PI, PI],
    };

    /// Checks that every bound is finite and `min <= max`.
    pub fn validate(&self, joint: &'static str) -> Result<(), IkError> {
        for (axis, r) in [("x", self.x), ("y", self.y), ("z", self.z)] {
            if !range_ok(r) {
                return Err(IkError::InvalidLimits { joint, axis });
            }
        }
        Ok(())
    }

    /// Whether a local rotation (given as a matrix, same space as the quaternion form) is within
    /// the limits, for either YXZ Euler family.
    pub fn contains_mat(&self, m: &DMat3) -> bool {
        // R = Ry Rx Rz: R12 = -sin x, R02 = sin y cos x, R22 = cos y cos x,
        // R10 = cos x sin z, R11 = cos x cos z (row, column).
        let r12 = m.z_axis.y;
        let x1 = (-r12).clamp(-1.0, 1.0).asin();
        let x2 = PI - x1;
        let ok_x1 = in_range(x1, self.x);
        let ok_x2 = in_range(x2, self.x);
        if !ok_x1 && !ok_x2 {
            return false;
        }
        let (r02, r22) = (m.z_axis.x, m.z_axis.z);
        let (r10, r11) = (m.x_axis.y, m.y_axis.y);
        if ok_x1 && in_range(r02.atan2(r22), self.y) && in_range(r10.atan2(r11), self.z) {
            return true;
        }
        ok_x2 && in_range((-r02).atan2(-r22), self.y) && in_range((-r10).atan2(-r11), self.z)
    }

    /// Whether a local rotation is within the limits (see [`JointLimits::contains_mat`]).
    pub fn contains(&self, q: DQuat) -> bool {
        self.contains_mat(&DMat3::from_quat(q))
    }
}

/// A rotation matrix whose entries are `α cos ψ + β sin ψ + γ`: `M(ψ) = g + cos ψ·a + sin ψ·b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrigMat {
    /// Constant part γ.
    pub g: DMat3,
    /// Coefficients α of cos ψ.
    pub a: DMat3,
    /// Coefficients β of sin ψ.
    pub b: DMat3,
}

impl TrigMat {
    /// The matrix at swivel angle `psi` (radians).
    pub fn eval(&self, psi: f64) -> DMat3 {
        let (s, c) = psi.sin_cos();
        self.g + self.a * c + self.b * s
    }

    /// `(α, β, γ)` of entry (row, col).
    fn entry(&self, row: usize, col: usize) -> [f64; 3] {
        [
            self.a.col(col)[row],
            self.b.col(col)[row],
            self.g.col(col)[row],
        ]
    }
}

/// Maximum number of feasible intervals kept (more than the boundary equations can produce).
pub const MAX_INTERVALS: usize = 32;
const MAX_ROOTS: usize = 2 * 6 * 2 + 2;

/// A set of closed swivel-angle intervals inside `[0, 2π]`, sorted, non-overlapping,
/// radians. Fixed capacity: no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwivelIntervals {
    len: usize,
    lo: [f64; MAX_INTERVALS],
    hi: [f64; MAX_INTERVALS],
}

impl Default for SwivelIntervals {
    fn default() -> Self {
        Self::new()
    }
}

impl SwivelIntervals {
    /// The empty set.
    pub const fn new() -> Self {
        SwivelIntervals {
            len: 0,
            lo: [0.0; MAX_INTERVALS],
            hi: [0.0; MAX_INTERVALS],
        }
    }

    /// The whole circle `[0, 2π]`.
    pub fn full() -> Self {
        let mut s = Self::new();
        s.push(0.0, TAU);
        s
    }

    /// Makes this the whole circle `[0, 2π]`.
    pub fn set_full(&mut self) {
        self.len = 1;
        self.lo[0] = 0.0;
        self.hi[0] = TAU;
    }

    /// Removes every interval.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Number of intervals.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no swivel angle is feasible.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Interval `i` as `(lo, hi)`, radians in `[0, 2π]`.
    pub fn get(&self, i: usize) -> Option<(f64, f64)> {
        (i < self.len).then(|| (self.lo[i], self.hi[i]))
    }

    /// Iterates the intervals as `(lo, hi)`.
    pub fn iter(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        (0..self.len).map(|i| (self.lo[i], self.hi[i]))
    }

    /// Appends `[lo, hi]` (must come after the previous interval); merges touching intervals.
    fn push(&mut self, lo: f64, hi: f64) {
        if self.len > 0 && self.hi[self.len - 1] >= lo {
            self.hi[self.len - 1] = hi;
        } else if self.len < MAX_INTERVALS {
            self.lo[self.len] = lo;
            self.hi[self.len] = hi;
            self.len += 1;
        }
    }

    /// Whether angle `psi` (radians, any value; taken modulo 2π) is in the set.
    pub fn contains(&self, psi: f64) -> bool {
        let p = psi.rem_euclid(TAU);
        self.iter().any(|(lo, hi)| p >= lo && p <= hi)
    }

    /// Distance from `psi` to the nearest point of the set along the circle, radians
    /// (0 inside); `None` when empty.
    pub fn distance(&self, psi: f64) -> Option<f64> {
        self.nearest(psi).map(|q| circ_dist(psi, q))
    }

    /// The feasible angle nearest to `psi` along the circle (itself if inside), radians in
    /// `[0, 2π)`; endpoints are pulled 1e-9 rad inside (less for tiny intervals) so the
    /// result is strictly feasible. `None` when empty.
    pub fn nearest(&self, psi: f64) -> Option<f64> {
        let p = psi.rem_euclid(TAU);
        let mut best: Option<(f64, f64)> = None;
        for (lo, hi) in self.iter() {
            if p >= lo && p <= hi {
                return Some(p);
            }
            let inset = (0.5 * (hi - lo)).min(1e-9);
            for q in [lo + inset, hi - inset] {
                let dq = circ_dist(p, q);
                if best.is_none_or(|(bd, _)| dq < bd) {
                    best = Some((dq, q));
                }
            }
        }
        best.map(|(_, q)| q)
    }
}

/// Angular distance on the circle, in `[0, π]`.
pub(crate) fn circ_dist(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

/// Roots in `[0, 2π)` of `a cos ψ + b sin ψ + c = 0`, appended to `roots`.
fn trig_roots(a: f64, b: f64, c: f64, roots: &mut [f64; MAX_ROOTS], n: &mut usize) {
    let rho = a.hypot(b);
    if !(rho > 1e-300) {
        return;
    }
    let q = -c / rho;
    if !(-1.0..=1.0).contains(&q) {
        return;
    }
    let phi = b.atan2(a);
    let w = q.acos();
    for r in [phi + w, phi - w] {
        if *n < MAX_ROOTS {
            roots[*n] = r.rem_euclid(TAU);
            *n += 1;
        }
    }
}

fn sort_small(v: &mut [f64]) {
    for i in 1..v.len() {
        let x = v[i];
        let mut j = i;
        while j > 0 && v[j - 1] > x {
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = x;
    }
}

#[allow(clippy::needless_range_loop)]
/// Builds a feasible set from breakpoints and a predicate tested once per sub-interval.
fn sweep(
    roots: &mut [f64; MAX_ROOTS],
    n: usize,
    out: &mut SwivelIntervals,
    mut ok: impl FnMut(f64) -> bool,
) {
    out.clear();
    sort_small(&mut roots[..n]);
    let mut prev = 0.0;
    for i in 0..=n {
        let next = if i < n { roots[i] } else { TAU };
        if next > prev && ok(0.5 * (prev + next)) {
            out.push(prev, next);
        }
        if next > prev {
            prev = next;
        }
    }
}

/// The point between `a` (where `ok` is `ok_a`) and `b` (where it is not) where `ok`
/// changes, to 1e-10 rad, on the side where `ok` holds.
fn boundary(mut a: f64, mut b: f64, ok_a: bool, ok: &mut impl FnMut(f64) -> bool) -> f64 {
    while (b - a).abs() > 1e-10 {
        let m = 0.5 * (a + b);
        if ok(m) == ok_a {
            a = m;
        } else {
            b = m;
        }
    }
    if ok_a {
        a
    } else {
        b
    }
}

/// Narrows `set` to its angles where `ok` holds, for a predicate with no closed form:
/// each interval is sampled at most `step` radians apart (and at its ends), and every
/// change between neighbouring samples is located by bisection to 1e-10 rad, on the side
/// where `ok` holds. Pieces where `ok` holds that fall between two failing samples are
/// missed.
pub(crate) fn restrict(set: &mut SwivelIntervals, step: f64, mut ok: impl FnMut(f64) -> bool) {
    let before = *set;
    set.clear();
    for (lo, hi) in before.iter() {
        let n = ((hi - lo) / step).ceil().max(1.0) as usize;
        let at = |i: usize| {
            if i == n {
                hi
            } else {
                lo + (hi - lo) * i as f64 / n as f64
            }
        };
        let mut prev = (lo, ok(lo));
        let mut start = prev.1.then_some(lo);
        for i in 1..=n {
            let x = at(i);
            let here = ok(x);
            if here != prev.1 {
                let edge = boundary(prev.0, x, prev.1, &mut ok);
                match start.take() {
                    Some(s) => set.push(s, edge),
                    None => start = Some(edge),
                }
            }
            prev = (x, here);
        }
        if let Some(s) = start {
            set.push(s, hi);
        }
    }
}

/// The ψ intervals in `[0, 2π]` where `a cos ψ + b sin ψ + c ∈ [lo, hi]`.
///
/// Example (ik.md): `(a, b, c) = (0.3, 0.4, 0.1)`, `[lo, hi] = [−0.2, 0.35]` gives
/// `[1.974492769, π] ∪ [4.996183090, 6.163282974]`.
pub fn trig_range_intervals(a: f64, b: f64, c: f64, lo: f64, hi: f64, out: &mut SwivelIntervals) {
    let mut roots = [0.0; MAX_ROOTS];
    let mut n = 0;
    trig_roots(a, b, c - lo, &mut roots, &mut n);
    trig_roots(a, b, c - hi, &mut roots, &mut n);
    sweep(&mut roots, n, out, |p| {
        let (s, co) = p.sin_cos();
        let v = a * co + b * s + c;
        v >= lo && v <= hi
    });
}

fn joint_roots(m: &TrigMat, lim: &JointLimits, roots: &mut [f64; MAX_ROOTS], n: &mut usize) {
    if !free(lim.x) {
        let [a, b, g] = m.entry(1, 2);
        for xb in lim.x {
            let sb = xb.sin();
            trig_roots(-a, -b, -g - sb, roots, n);
        }
    }
    for (r, (i0, j0), (i1, j1)) in [(lim.y, (0, 2), (2, 2)), (lim.z, (1, 0), (1, 1))] {
        if free(r) {
            continue;
        }
        let p = m.entry(i0, j0);
        let q = m.entry(i1, j1);
        for yb in r {
            let (s, c) = yb.sin_cos();
            trig_roots(
                p[0] * c - q[0] * s,
                p[1] * c - q[1] * s,
                p[2] * c - q[2] * s,
                roots,
                n,
            );
        }
    }
}

/// Feasible swivel intervals for up to two ψ-dependent joints (exact up to root rounding).
pub(crate) fn feasible_intervals(
    root: Option<(&TrigMat, &JointLimits)>,
    end: Option<(&TrigMat, &JointLimits)>,
    out: &mut SwivelIntervals,
) {
    let mut roots = [0.0; MAX_ROOTS];
    let mut n = 0;
    for (m, l) in [root, end].into_iter().flatten() {
        joint_roots(m, l, &mut roots, &mut n);
    }
    sweep(&mut roots, n, out, |p| {
        [root, end]
            .into_iter()
            .flatten()
            .all(|(m, l)| l.contains_mat(&m.eval(p)))
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::EulerRot;

    #[test]
    fn ik_md_interval_example() {
        let mut s = SwivelIntervals::new();
        trig_range_intervals(0.3, 0.4, 0.1, -0.2, 0.35, &mut s);
        assert_eq!(s.len(), 2, "{s:?}");
        let (a, b) = s.get(0).unwrap();
        let (c, d) = s.get(1).unwrap();
        assert!((a - 1.974492769).abs() < 1e-9, "{a}");
        assert!((b - PI).abs() < 1e-9, "{b}");
        assert!((c - 4.996183090).abs() < 1e-9, "{c}");
        assert!((d - 6.163282974).abs() < 1e-9, "{d}");
    }

    #[test]
    fn limits_both_families() {
        let lim = JointLimits {
            x: [0.2, 0.4],
            y: [-0.1, 0.1],
            z: [0.5, 0.6],
        };
        let q = DQuat::from_euler(EulerRot::YXZ, 0.05, 0.3, 0.55);
        assert!(lim.contains(q));
        // Same rotation written in the other family: y+π, π−x, z+π.
        let alt = JointLimits {
            x: [PI - 0.4, PI - 0.2],
            y: [0.05 + PI - 0.01, 0.05 + PI + 0.01],
            z: [0.55 + PI - 0.01, 0.55 + PI + 0.01],
        };
        assert!(alt.contains(q));
        assert!(!lim.contains(DQuat::from_euler(EulerRot::YXZ, 0.05, 0.5, 0.55)));
        assert!(!lim.contains(DQuat::from_euler(EulerRot::YXZ, 0.2, 0.3, 0.55)));
        assert!(!lim.contains(DQuat::from_euler(EulerRot::YXZ, 0.05, 0.3, 0.7)));
        assert!(JointLimits::FREE.contains(q));
    }

    #[test]
    fn nearest_and_distance() {
        let mut s = SwivelIntervals::new();
        s.push(1.0, 2.0);
        s.push(4.0, 5.0);
        assert_eq!(s.nearest(1.5), Some(1.5));
        assert!((s.nearest(2.4).unwrap() - 2.0).abs() < 1e-8);
        assert!((s.nearest(6.0).unwrap() - 5.0).abs() < 1e-8);
        assert!((s.nearest(0.2).unwrap() - 1.0).abs() < 1e-8);
        assert!((s.distance(-0.1).unwrap() - 1.1).abs() < 1e-8);
        assert_eq!(SwivelIntervals::new().nearest(1.0), None);
    }

    #[test]
    fn restrict_finds_the_predicates_intervals_to_bisection_precision() {
        use std::f64::consts::FRAC_PI_6;
        // sin ψ > 0.5 on (π/6, 5π/6); cos ψ > 0.9 around 0 (both ends of [0, 2π]).
        let mut s = SwivelIntervals::full();
        restrict(&mut s, PI / 360.0, |p| p.sin() > 0.5);
        assert_eq!(s.len(), 1);
        let (lo, hi) = s.get(0).unwrap();
        assert!((lo - FRAC_PI_6).abs() < 1e-9 && lo.sin() > 0.5, "{lo}");
        assert!(
            (hi - 5.0 * FRAC_PI_6).abs() < 1e-9 && hi.sin() > 0.5,
            "{hi}"
        );
        let mut s = SwivelIntervals::full();
        restrict(&mut s, PI / 360.0, |p| p.cos() > 0.9);
        assert_eq!(s.len(), 2);
        let w = 0.9f64.acos();
        let (a, b) = (s.get(0).unwrap(), s.get(1).unwrap());
        assert!(a.0 == 0.0 && (a.1 - w).abs() < 1e-9);
        assert!((b.0 - (TAU - w)).abs() < 1e-9 && b.1 == TAU);
        // Only within the set it is given; nothing when the predicate never holds.
        let mut s = SwivelIntervals::full();
        restrict(&mut s, PI / 360.0, |p| p.sin() > 0.5);
        restrict(&mut s, PI / 360.0, |p| p < 1.0);
        assert_eq!(s.len(), 1);
        assert!((s.get(0).unwrap().1 - 1.0).abs() < 1e-9);
        restrict(&mut s, PI / 360.0, |_| false);
        assert!(s.is_empty());
    }
}
