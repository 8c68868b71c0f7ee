//! The double interpolant (Steketee and Badler 1985; Memişoğlu et al. §4.1): a position curve
//! in space plus a kinetic curve (velocity `V(t)` or distance `S(t)`) that says how far along
//! the position curve the body is at each time.

use glam::DVec3;

use super::arclength::{ArcLengthTable, DEFAULT_ARC_TOLERANCE};
use super::cardinal::{CardinalSpline, Piecewise};
use super::error::{check_finite, check_times, CurveError};

/// Allowed disagreement between a kinetic curve's distance and the path's arc length, metres:
/// `10⁻⁶ · max(path length, 1 m)` (1 µm per metre; far below anything visible, far above the
/// 1 nm arc-length accuracy, so curves built from the measured length always pass).
pub fn length_tolerance(path_length: f64) -> f64 {
    1e-6 * path_length.max(1.0)
}

/// A closed time interval `[start, end]` in seconds, `start < end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeSpan {
    start: f64,
    end: f64,
}

impl TimeSpan {
    /// The span `[start, end]` seconds; both finite and `start < end`.
    pub fn new(start: f64, end: f64) -> Result<Self, CurveError> {
        check_finite("span start", 0, start)?;
        check_finite("span end", 0, end)?;
        if end <= start {
            return Err(CurveError::EmptySpan { start, end });
        }
        Ok(TimeSpan { start, end })
    }

    /// Start, seconds.
    pub fn start(&self) -> f64 {
        self.start
    }

    /// End, seconds.
    pub fn end(&self) -> f64 {
        self.end
    }

    /// `end − start`, seconds.
    pub fn duration(&self) -> f64 {
        self.end - self.start
    }
}

/// A piecewise-linear velocity curve `V(t)` through keys `(t_i, v_i)` (seconds, m/s), as in the
/// paper ("velocity curves are straight lines"). Its integral, the distance curve, is exact:
/// piecewise quadratic.
///
/// Outside the key range the body is at rest: `V = 0`, and the distance holds at 0 before the
/// first key and at the total after the last.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityCurve {
    times: Vec<f64>,
    speeds: Vec<f64>,
    /// `∫ V` from the first key to key `i`, metres.
    cumulative: Vec<f64>,
}

impl VelocityCurve {
    /// Builds the curve from keys `(time s, velocity m/s)`: at least 2, times finite and
    /// strictly increasing, velocities finite and `≥ 0`.
    pub fn new(keys: &[(f64, f64)]) -> Result<Self, CurveError> {
        if keys.len() < 2 {
            return Err(CurveError::TooFewPoints {
                what: "velocity keys",
                got: keys.len(),
                min: 2,
            });
        }
        let (times, speeds): (Vec<f64>, Vec<f64>) = keys.iter().copied().unzip();
        check_times(&times)?;
        for (i, (&time, &velocity)) in times.iter().zip(&speeds).enumerate() {
            check_finite("velocity", i, velocity)?;
            if velocity < 0.0 {
                return Err(CurveError::NegativeVelocity {
                    index: i,
                    time,
                    velocity,
                });
            }
        }
        let mut cumulative = vec![0.0];
        for i in 0..times.len() - 1 {
            // Trapezoid: exact for a linear piece.
            let d = 0.5 * (speeds[i] + speeds[i + 1]) * (times[i + 1] - times[i]);
            cumulative.push(cumulative[i] + d);
        }
        Ok(VelocityCurve {
            times,
            speeds,
            cumulative,
        })
    }

    /// An ease-in/ease-out profile (the paper's Fig. 1 ankle curves): starting at rest at
    /// `span.start()`, accelerate linearly for `ease_in` seconds, cruise, decelerate linearly for
    /// `ease_out` seconds to rest at `span.end()`, covering exactly `distance` metres.
    ///
    /// The cruise speed is `distance / (T − (ease_in + ease_out)/2)` with `T` the span's
    /// duration. `ease_in + ease_out = T` gives a triangle; `ease_in = 0` starts at cruise
    /// speed (likewise `ease_out = 0` ends at it).
    pub fn ease_in_out(
        distance: f64,
        span: TimeSpan,
        ease_in: f64,
        ease_out: f64,
    ) -> Result<Self, CurveError> {
        check_finite("distance", 0, distance)?;
        check_finite("ease-in", 0, ease_in)?;
        check_finite("ease-out", 0, ease_out)?;
        if distance < 0.0 {
            return Err(CurveError::NegativeDistance { distance });
        }
        let duration = span.duration();
        if ease_in < 0.0 || ease_out < 0.0 || ease_in + ease_out > duration {
            return Err(CurveError::BadEase {
                ease_in,
                ease_out,
                duration,
            });
        }
        let cruise = distance / (duration - 0.5 * (ease_in + ease_out));
        let (t0, t1) = (span.start(), span.end());
        let mut keys = Vec::with_capacity(4);
        if ease_in > 0.0 {
            keys.push((t0, 0.0));
        }
        keys.push((t0 + ease_in, cruise));
        let cruise_end = t1 - ease_out;
        // Skip a second cruise key that would coincide with the first (triangle profile).
        if cruise_end > t0 + ease_in {
            keys.push((cruise_end, cruise));
        }
        if ease_out > 0.0 {
            keys.push((t1, 0.0));
        }
        // An ease time too small to move `t0` or `t1` in floating point would repeat a key
        // time; drop such keys (the distance changes by at most rounding).
        keys.dedup_by(|later, earlier| later.0 <= earlier.0);
        if keys.len() < 2 {
            // Both ramps rounded away: cruise across the window.
            keys = vec![(t0, cruise), (t1, cruise)];
        }
        Self::new(&keys)
    }

    /// The same curve with every key time shifted by `offset` seconds.
    pub fn shifted(&self, offset: f64) -> Result<Self, CurveError> {
        check_finite("time offset", 0, offset)?;
        let keys: Vec<(f64, f64)> = self
            .times
            .iter()
            .zip(&self.speeds)
            .map(|(&t, &v)| (t + offset, v))
            .collect();
        Self::new(&keys)
    }

    /// Key times, seconds.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Key velocities, m/s.
    pub fn velocities(&self) -> &[f64] {
        &self.speeds
    }

    /// First key time, seconds.
    pub fn start(&self) -> f64 {
        self.times[0]
    }

    /// Last key time, seconds.
    pub fn end(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// Distance over the whole key range, metres.
    pub fn total_distance(&self) -> f64 {
        self.cumulative[self.cumulative.len() - 1]
    }

    fn segment(&self, t: f64) -> usize {
        self.times
            .partition_point(|&k| k <= t)
            .clamp(1, self.times.len() - 1)
            - 1
    }

    /// `V(t)` in m/s; 0 outside the key range.
    pub fn velocity(&self, t: f64) -> f64 {
        if !(t >= self.start() && t <= self.end()) {
            return 0.0;
        }
        let i = self.segment(t);
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let (v0, v1) = (self.speeds[i], self.speeds[i + 1]);
        v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
    }

    /// `∫ V` from the first key to `t`, metres (exact piecewise quadratic); 0 before the first
    /// key, the total after the last.
    pub fn distance(&self, t: f64) -> f64 {
        if t <= self.start() {
            return 0.0;
        }
        if t >= self.end() {
            return self.total_distance();
        }
        let i = self.segment(t);
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let (v0, v1) = (self.speeds[i], self.speeds[i + 1]);
        let dt = t - t0;
        // ∫_0^dt (v0 + a τ) dτ = v0·dt + a·dt²/2 with a = (v1 − v0)/(t1 − t0).
        self.cumulative[i] + v0 * dt + 0.5 * ((v1 - v0) / (t1 - t0)) * dt * dt
    }
}

/// A distance curve `S(t)` given directly by keys `(t_i, s_i)` (seconds, metres), interpolated
/// by a Fritsch–Carlson monotone cubic so it never runs backwards between non-decreasing keys
/// (a Cardinal spline through the same keys can overshoot and reverse).
///
/// Outside the key range it holds the end distance (the body is at rest, `V = 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceCurve {
    pieces: Piecewise<f64>,
}

impl DistanceCurve {
    /// Builds the curve from keys `(time s, distance m)`: at least 2, times finite and strictly
    /// increasing, distances finite and non-decreasing.
    pub fn new(keys: &[(f64, f64)]) -> Result<Self, CurveError> {
        if keys.len() < 2 {
            return Err(CurveError::TooFewPoints {
                what: "distance keys",
                got: keys.len(),
                min: 2,
            });
        }
        let (times, dists): (Vec<f64>, Vec<f64>) = keys.iter().copied().unzip();
        check_times(&times)?;
        for (i, &d) in dists.iter().enumerate() {
            check_finite("distance", i, d)?;
            if i > 0 && d < dists[i - 1] {
                return Err(CurveError::DistanceDecreasing {
                    index: i,
                    previous: dists[i - 1],
                    distance: d,
                });
            }
        }
        let tangents = fritsch_carlson(&times, &dists);
        Ok(DistanceCurve {
            pieces: Piecewise::hermite(times, dists, tangents),
        })
    }

    /// First key time, seconds.
    pub fn start(&self) -> f64 {
        self.pieces.start()
    }

    /// Last key time, seconds.
    pub fn end(&self) -> f64 {
        self.pieces.end()
    }

    /// Key times, seconds.
    pub fn times(&self) -> &[f64] {
        self.pieces.knots()
    }

    /// Key distances, metres.
    pub fn distances(&self) -> &[f64] {
        self.pieces.values()
    }

    /// The same curve with every key time shifted by `offset` seconds.
    pub fn shifted(&self, offset: f64) -> Result<Self, CurveError> {
        check_finite("time offset", 0, offset)?;
        let keys: Vec<(f64, f64)> = self
            .times()
            .iter()
            .zip(self.distances())
            .map(|(&t, &s)| (t + offset, s))
            .collect();
        Self::new(&keys)
    }

    /// `S(t)` in metres, held at the end keys outside the key range.
    pub fn distance(&self, t: f64) -> f64 {
        self.pieces.eval(t)
    }

    /// `dS/dt` in m/s (`≥ 0`); 0 outside the key range.
    pub fn velocity(&self, t: f64) -> f64 {
        if !(t >= self.start() && t <= self.end()) {
            return 0.0;
        }
        // Tiny negative values from rounding must not show as running backwards.
        self.pieces.deriv_clamped(t).max(0.0)
    }
}

/// Fritsch–Carlson (1980) tangents for monotone data: start from the mean of the adjacent
/// secants (zero at a local extremum or flat piece, one-sided secant at the ends), then scale
/// each interval's pair so `α² + β² ≤ 9`, which is sufficient for a monotone cubic. Scaling
/// only shrinks tangents, so intervals already fixed stay fixed.
fn fritsch_carlson(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let secant: Vec<f64> = (0..n - 1)
        .map(|i| (y[i + 1] - y[i]) / (t[i + 1] - t[i]))
        .collect();
    let mut m = vec![0.0; n];
    m[0] = secant[0];
    m[n - 1] = secant[n - 2];
    for i in 1..n - 1 {
        m[i] = if secant[i - 1] * secant[i] <= 0.0 {
            0.0
        } else {
            0.5 * (secant[i - 1] + secant[i])
        };
    }
    for i in 0..n - 1 {
        if secant[i] == 0.0 {
            m[i] = 0.0;
            m[i + 1] = 0.0;
            continue;
        }
        let a = m[i] / secant[i];
        let b = m[i + 1] / secant[i];
        let r2 = a * a + b * b;
        if r2 > 9.0 {
            let k = 3.0 / r2.sqrt();
            m[i] = k * a * secant[i];
            m[i + 1] = k * b * secant[i];
        }
    }
    m
}

/// The kinetic half of a double interpolant: how far along the path the body is over time.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedProfile {
    /// A piecewise-linear velocity curve, integrated exactly.
    Velocity(VelocityCurve),
    /// A monotone distance curve given directly.
    Distance(DistanceCurve),
}

impl SpeedProfile {
    /// First key time, seconds.
    pub fn start(&self) -> f64 {
        match self {
            SpeedProfile::Velocity(v) => v.start(),
            SpeedProfile::Distance(d) => d.start(),
        }
    }

    /// Last key time, seconds.
    pub fn end(&self) -> f64 {
        match self {
            SpeedProfile::Velocity(v) => v.end(),
            SpeedProfile::Distance(d) => d.end(),
        }
    }

    /// The same profile with every key time shifted by `offset` seconds.
    pub fn shifted(&self, offset: f64) -> Result<Self, CurveError> {
        Ok(match self {
            SpeedProfile::Velocity(v) => SpeedProfile::Velocity(v.shifted(offset)?),
            SpeedProfile::Distance(d) => SpeedProfile::Distance(d.shifted(offset)?),
        })
    }

    /// Distance from the first key to `t`, metres (held outside the key range).
    fn cumulative(&self, t: f64) -> f64 {
        match self {
            SpeedProfile::Velocity(v) => v.distance(t),
            SpeedProfile::Distance(d) => d.distance(t) - d.distances()[0],
        }
    }

    /// Speed at `t`, m/s.
    fn speed(&self, t: f64) -> f64 {
        match self {
            SpeedProfile::Velocity(v) => v.velocity(t),
            SpeedProfile::Distance(d) => d.velocity(t),
        }
    }
}

impl From<VelocityCurve> for SpeedProfile {
    fn from(v: VelocityCurve) -> Self {
        SpeedProfile::Velocity(v)
    }
}

impl From<DistanceCurve> for SpeedProfile {
    fn from(d: DistanceCurve) -> Self {
        SpeedProfile::Distance(d)
    }
}

/// A body moving along a 3-D Cardinal path (model space, metres) with timing from a
/// [`SpeedProfile`] over a [`TimeSpan`] (scene seconds).
///
/// With `S(t) = ∫_{span.start}^{t} V` (or `S(t) − S(span.start)` for a distance curve), the
/// position at `t` is the point at arc length `S(t)` along the path. Before `span.start()` the
/// body rests at the first control point, after `span.end()` at the last (velocity zero in
/// both). `S` is clamped to `[0, path length]`, so a profile within the length tolerance of the
/// path never leaves it.
#[derive(Debug, Clone, PartialEq)]
pub struct DoubleInterpolant {
    table: ArcLengthTable<DVec3>,
    profile: SpeedProfile,
    span: TimeSpan,
    /// Profile's cumulative distance at `span.start()`, metres.
    offset: f64,
}

impl DoubleInterpolant {
    /// Moves along `path` over `span` with timing from `profile` (key times in scene
    /// seconds).
    ///
    /// Errors: [`CurveError::NotCovered`] if the profile's keys do not cover `span`;
    /// [`CurveError::LengthMismatch`] if the profile's distance over `span` differs from the
    /// path's arc length by more than [`length_tolerance`].
    pub fn new(
        path: CardinalSpline<DVec3>,
        profile: impl Into<SpeedProfile>,
        span: TimeSpan,
    ) -> Result<Self, CurveError> {
        Self::with_table(
            ArcLengthTable::new(path, DEFAULT_ARC_TOLERANCE)?,
            profile,
            span,
        )
    }

    /// As [`new`](Self::new), reusing an arc-length table already built for the path (for
    /// example to measure its length before making the velocity curve); the table's tolerance
    /// sets the position accuracy (`3 ×` tolerance).
    pub fn with_table(
        table: ArcLengthTable<DVec3>,
        profile: impl Into<SpeedProfile>,
        span: TimeSpan,
    ) -> Result<Self, CurveError> {
        let profile = profile.into();
        if profile.start() > span.start() || profile.end() < span.end() {
            return Err(CurveError::NotCovered {
                needed_start: span.start(),
                needed_end: span.end(),
                curve_start: profile.start(),
                curve_end: profile.end(),
            });
        }
        let offset = profile.cumulative(span.start());
        let curve_distance = profile.cumulative(span.end()) - offset;
        let path_length = table.length();
        let tolerance = length_tolerance(path_length);
        if (curve_distance - path_length).abs() > tolerance {
            return Err(CurveError::LengthMismatch {
                path_length,
                curve_distance,
                tolerance,
            });
        }
        Ok(DoubleInterpolant {
            table,
            profile,
            span,
            offset,
        })
    }

    /// The walk's swing-foot motion: along `path` over `span`, at rest at both ends, with a
    /// [`VelocityCurve::ease_in_out`] profile (`ease_in`, `ease_out` seconds) that covers the
    /// path's measured length exactly.
    pub fn eased(
        path: CardinalSpline<DVec3>,
        span: TimeSpan,
        ease_in: f64,
        ease_out: f64,
    ) -> Result<Self, CurveError> {
        let table = ArcLengthTable::new(path, DEFAULT_ARC_TOLERANCE)?;
        let profile = VelocityCurve::ease_in_out(table.length(), span, ease_in, ease_out)?;
        Self::with_table(table, profile, span)
    }

    /// "Path timing starts at `t0`": `profile`'s key times are local (seconds since `t0`) and
    /// the span is its whole key range shifted by `t0`.
    pub fn starting_at(
        path: CardinalSpline<DVec3>,
        profile: impl Into<SpeedProfile>,
        t0: f64,
    ) -> Result<Self, CurveError> {
        let shifted = profile.into().shifted(t0)?;
        let span = TimeSpan::new(shifted.start(), shifted.end())?;
        Self::new(path, shifted, span)
    }

    /// The position curve.
    pub fn path(&self) -> &CardinalSpline<DVec3> {
        self.table.spline()
    }

    /// The arc-length table of the path.
    pub fn table(&self) -> &ArcLengthTable<DVec3> {
        &self.table
    }

    /// The kinetic curve.
    pub fn profile(&self) -> &SpeedProfile {
        &self.profile
    }

    /// The time span of the motion, seconds.
    pub fn span(&self) -> TimeSpan {
        self.span
    }

    /// Arc length of the path, metres.
    pub fn path_length(&self) -> f64 {
        self.table.length()
    }

    /// `S(t)`: distance travelled along the path at time `t` seconds, metres, in
    /// `[0, path length]`; 0 before the span, the path length after it.
    pub fn distance(&self, t: f64) -> f64 {
        if t <= self.span.start() {
            return 0.0;
        }
        if t >= self.span.end() {
            return self.path_length();
        }
        (self.profile.cumulative(t) - self.offset).clamp(0.0, self.path_length())
    }

    /// Speed `V(t)` along the path, m/s; 0 outside the span.
    pub fn speed(&self, t: f64) -> f64 {
        if t < self.span.start() || t > self.span.end() {
            return 0.0;
        }
        self.profile.speed(t)
    }

    /// The path parameter `u` at time `t` (see [`CardinalSpline`]).
    pub fn path_param(&self, t: f64) -> f64 {
        if t >= self.span.end() {
            return self.path().param_end();
        }
        self.table.param_at(self.distance(t))
    }

    /// Position at time `t` seconds, metres: the first control point before the span, the last
    /// after it; within `3 nm` of the exact point at arc length `S(t)` inside.
    pub fn position(&self, t: f64) -> DVec3 {
        self.path().eval(self.path_param(t))
    }

    /// Unit tangent of the path at the body's position (the direction of travel; the end
    /// tangents outside the span). Zero where the path's direction is undefined (a cusp or a
    /// zero-length path).
    pub fn tangent(&self, t: f64) -> DVec3 {
        self.path()
            .derivative(self.path_param(t))
            .try_normalize()
            .unwrap_or(DVec3::ZERO)
    }

    /// Velocity vector at time `t`, m/s: `V(t)` times the unit tangent; zero outside the span.
    pub fn velocity(&self, t: f64) -> DVec3 {
        let v = self.speed(t);
        if v == 0.0 {
            return DVec3::ZERO;
        }
        self.tangent(t) * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fritsch_carlson_limits_overshoot() {
        // A jump then flat: a plain cubic overshoots here.
        let c = DistanceCurve::new(&[(0.0, 0.0), (1.0, 0.0), (2.0, 1.0), (3.0, 1.0)]).unwrap();
        let mut prev = 0.0;
        for i in 0..=3000 {
            let s = c.distance(i as f64 / 1000.0);
            assert!(s >= prev - 1e-15 && s <= 1.0 + 1e-15, "at {i}: {s}");
            prev = s;
        }
    }

    #[test]
    fn ease_triangle_and_plain() {
        let span = TimeSpan::new(1.0, 3.0).unwrap();
        let tri = VelocityCurve::ease_in_out(2.0, span, 1.0, 1.0).unwrap();
        assert_eq!(tri.times(), &[1.0, 2.0, 3.0]);
        assert!((tri.velocity(2.0) - 2.0).abs() < 1e-12);
        let flat = VelocityCurve::ease_in_out(2.0, span, 0.0, 0.0).unwrap();
        assert_eq!(flat.velocities(), &[1.0, 1.0]);
        assert!((flat.total_distance() - 2.0).abs() < 1e-15);
    }
}
