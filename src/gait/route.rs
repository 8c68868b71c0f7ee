//! Routes: the ground path a walk follows, as a warp from path space to the world.
//!
//! The walk plan computes the walk in **path space**: +Z is the distance travelled along
//! the walk's path, +X the lateral offset (the figure's left), +Y up, metres. Without a
//! route path space is the world. A route is a Cardinal spline through ground points
//! (world x, z) with a tension, parametrised by its arc length `s` (m, 0 at the first
//! point): position `r(s)`, unit heading `h(s)`, left normal `n(s)`, signed curvature
//! `κ(s)` (1/m, positive turning left, towards +X of the heading). The frame at `s`
//! ([`RouteFrame`]) takes the path-space point `(d, y, s + e)` to
//! `r(s) + d·n(s) + y·up + e·h(s)`: a rigid transform (translation and yaw). Beyond the
//! route's ends the path continues straight along the end headings.
//!
//! The route is tabulated once at load on a uniform grid of [`GRID`] metres of arc
//! length (position, heading angle, curvature), so evaluating it costs the same whatever
//! its length: one index and a cubic Hermite piece.

use glam::{DQuat, DVec2, DVec3};

use crate::curves::{ArcLengthTable, CardinalSpline, CurveError};

/// Arc-length spacing of the route's table, m.
pub const GRID: f64 = 0.02;

/// Longest route accepted, m (a walk of the longest scene at the highest speed covers
/// 18 km).
pub const MAX_LENGTH: f64 = 20_000.0;

/// Tension range of a route's Cardinal spline (0 is Catmull–Rom; towards 1 the tangents
/// at the points shrink to zero and the route turns on the spot at each point, which a
/// walk cannot follow).
pub const TENSION_RANGE: (f64, f64) = (0.0, 0.9);

/// Half width of the window the lean's curvature is averaged over, m of arc length (about
/// a step: the body leans into a turn, not into each knot of the spline).
pub const LEAN_WINDOW: f64 = 0.4;

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.80665;

/// Largest lean into a turn, radians (8°): tighter turns at the walk's speed are warned
/// about (the figure leans this much and no more).
pub const MAX_LEAN: f64 = 8.0 * std::f64::consts::PI / 180.0;

/// Errors building a route. Point indices are 0-based, in document order.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RouteError {
    /// Fewer than two points.
    #[error("a route needs at least 2 points, it has {count}")]
    TooFewPoints {
        /// Points given.
        count: usize,
    },
    /// A point repeats the one before it.
    #[error("point {index} repeats point {} (x = {x}, z = {z}); consecutive points must differ", index - 1)]
    Coincident {
        /// The repeating point.
        index: usize,
        /// Its coordinates, m.
        x: f64,
        /// Its coordinates, m.
        z: f64,
    },
    /// The tension is out of [`TENSION_RANGE`].
    #[error("tension = {tension} is out of range; valid: {} to {}", TENSION_RANGE.0, TENSION_RANGE.1)]
    Tension {
        /// The tension given.
        tension: f64,
    },
    /// Somewhere the route turns tighter than a step can follow.
    #[error(
        "the route turns on a radius of {radius:.3} m near point {index} ({at:.2} m along \
         the route); a walk with steps of {step_length:.3} m can follow radii of at least \
         one step length, {step_length:.3} m (tighter turns yaw the feet more than 57° a step)"
    )]
    TooTight {
        /// The point nearest to the tightest place.
        index: usize,
        /// Radius of curvature there, m.
        radius: f64,
        /// Arc length there, m.
        at: f64,
        /// The walk's step length, m (the least radius).
        step_length: f64,
    },
    /// The route is longer than [`MAX_LENGTH`].
    #[error("the route is {length:.0} m long; valid: at most {MAX_LENGTH} m")]
    TooLong {
        /// Its length, m.
        length: f64,
    },
    /// The spline could not be built (non-finite points).
    #[error("route spline: {0}")]
    Curve(#[from] CurveError),
}

/// The route's rigid frame at one arc length: path space → world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteFrame {
    /// Arc length the frame belongs to, m (the path-space z it maps onto the route).
    pub s: f64,
    /// World position of the route at `s` (y = 0), m.
    pub origin: DVec3,
    /// Heading angle about +Y, rad: the heading is `(sin ψ, 0, cos ψ)` (0 along +Z,
    /// positive turning the front to the figure's left, as a pelvis yaw).
    pub yaw: f64,
}

impl RouteFrame {
    /// The rotation of the frame (about +Y by [`RouteFrame::yaw`]).
    pub fn rotation(&self) -> DQuat {
        DQuat::from_rotation_y(self.yaw)
    }

    /// A path-space point in the world: `origin + R(yaw) (p − s·ẑ)`.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.origin + self.rotation() * (p - DVec3::new(0.0, 0.0, self.s))
    }

    /// A world point back in path space (the inverse of [`RouteFrame::apply`]).
    pub fn unapply(&self, w: DVec3) -> DVec3 {
        self.rotation().inverse() * (w - self.origin) + DVec3::new(0.0, 0.0, self.s)
    }
}

/// A route, tabulated. See the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    points: Vec<DVec2>,
    tension: f64,
    length: f64,
    /// Position (x, z) at `i × GRID`.
    pos: Vec<DVec2>,
    /// Heading angle (unwrapped) at `i × GRID`, rad.
    yaw: Vec<f64>,
    /// Curvature at `i × GRID` (the heading angle's derivative), 1/m.
    kappa: Vec<f64>,
    /// Curvature averaged over ±[`LEAN_WINDOW`] at `i × GRID`, 1/m.
    kappa_smooth: Vec<f64>,
}

fn hermite(p0: f64, m0: f64, p1: f64, m1: f64, u: f64) -> f64 {
    let u2 = u * u;
    let u3 = u2 * u;
    (2.0 * u3 - 3.0 * u2 + 1.0) * p0
        + (u3 - 2.0 * u2 + u) * m0
        + (-2.0 * u3 + 3.0 * u2) * p1
        + (u3 - u2) * m1
}

/// Moving average of `v` over `±half` samples (the window shrinks at the ends).
fn box_average(v: &[f64], half: usize) -> Vec<f64> {
    let n = v.len();
    let mut prefix = vec![0.0; n + 1];
    for i in 0..n {
        prefix[i + 1] = prefix[i] + v[i];
    }
    (0..n)
        .map(|i| {
            let a = i.saturating_sub(half);
            let b = (i + half + 1).min(n);
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

impl Route {
    /// Builds and tabulates the route through `points` (world (x, z), m) with Cardinal
    /// `tension` (see [`TENSION_RANGE`]), for a walk of `step_length` m: every radius of
    /// curvature must be at least one step length.
    pub fn new(points: &[DVec2], tension: f64, step_length: f64) -> Result<Route, RouteError> {
        if points.len() < 2 {
            return Err(RouteError::TooFewPoints {
                count: points.len(),
            });
        }
        if !(TENSION_RANGE.0..=TENSION_RANGE.1).contains(&tension) {
            return Err(RouteError::Tension { tension });
        }
        for (i, w) in points.windows(2).enumerate() {
            if (w[1] - w[0]).length() < 1e-6 {
                return Err(RouteError::Coincident {
                    index: i + 1,
                    x: w[1].x,
                    z: w[1].y,
                });
            }
        }
        // Phantom end points chosen so that the end tangents are those of the parabola
        // through the first (last) three points: the reflected ends of a plain Cardinal
        // spline aim the end tangent along the first chord, which bends the end segment
        // (a circle's ends came out on half its radius).
        let m = points.len();
        let phantom = |a: DVec2, b: DVec2, c: Option<DVec2>| match c {
            Some(c) => 3.0 * a - 3.0 * b + c,
            None => 2.0 * a - b,
        };
        let mut ext = Vec::with_capacity(m + 2);
        ext.push(phantom(points[0], points[1], points.get(2).copied()));
        ext.extend_from_slice(points);
        ext.push(phantom(
            points[m - 1],
            points[m - 2],
            m.checked_sub(3).map(|i| points[i]),
        ));
        let spline = CardinalSpline::new(&ext, tension)?;
        let table = ArcLengthTable::new(spline, 1e-7)?;
        // Route arc length 0 is the first real point (parameter 1).
        let s0 = table.length_at(1.0);
        let length = table.length_at(m as f64) - s0;
        if length > MAX_LENGTH {
            return Err(RouteError::TooLong { length });
        }
        let n = (length / GRID).ceil() as usize + 1;
        let mut pos = Vec::with_capacity(n);
        let mut yaw: Vec<f64> = Vec::with_capacity(n);
        let mut params = Vec::with_capacity(n);
        for i in 0..n {
            let s = (i as f64 * GRID).min(length);
            let u = table.param_at(s0 + s);
            let spline = table.spline();
            pos.push(spline.eval(u));
            let d = spline.derivative(u);
            let mut a = d.x.atan2(d.y);
            if let Some(&prev) = yaw.last() {
                // Unwrap: the heading turns continuously.
                let tau = std::f64::consts::TAU;
                a += ((prev - a) / tau).round() * tau;
            }
            yaw.push(a);
            params.push(u);
        }
        // Curvature: the heading angle's rate along the route (central differences).
        let kappa: Vec<f64> = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                if a == b {
                    0.0
                } else {
                    (yaw[b] - yaw[a]) / ((b - a) as f64 * GRID)
                }
            })
            .collect();
        let half = (LEAN_WINDOW / GRID).round() as usize / 2;
        let kappa_smooth = box_average(&box_average(&kappa, half), half);
        let route = Route {
            points: points.to_vec(),
            tension,
            length,
            pos,
            yaw,
            kappa,
            kappa_smooth,
        };
        // The tightest place, away from the ends (where the difference is one-sided).
        if let Some((i, k)) = route
            .kappa
            .iter()
            .enumerate()
            .map(|(i, k)| (i, k.abs()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
        {
            if k * step_length > 1.0 {
                let u: f64 = params[i] - 1.0;
                return Err(RouteError::TooTight {
                    index: (u.max(0.0).round() as usize).min(points.len() - 1),
                    radius: 1.0 / k,
                    at: i as f64 * GRID,
                    step_length,
                });
            }
        }
        Ok(route)
    }

    /// The points it was built through (world (x, z), m).
    pub fn points(&self) -> &[DVec2] {
        &self.points
    }

    /// The spline's tension.
    pub fn tension(&self) -> f64 {
        self.tension
    }

    /// Arc length from the first point to the last, m.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Grid cell and fraction within it for arc length `s` (clamped to the route).
    fn cell(&self, s: f64) -> (usize, f64) {
        let last = self.pos.len() - 1;
        let x = (s.clamp(0.0, self.length) / GRID).max(0.0);
        let i = (x.floor() as usize).min(last.saturating_sub(1));
        (i, (x - i as f64).clamp(0.0, 1.0))
    }

    /// The frame at arc length `s` (m, any value: straight on beyond the ends).
    pub fn frame(&self, s: f64) -> RouteFrame {
        let (i, u) = self.cell(s);
        let j = (i + 1).min(self.pos.len() - 1);
        let h = (j - i) as f64 * GRID;
        // Cubic Hermite pieces: position with the heading as its tangent, the heading
        // angle with the curvature as its rate (C¹ in both).
        let tan = |k: usize| DVec2::new(self.yaw[k].sin(), self.yaw[k].cos()) * h;
        let (ti, tj) = (tan(i), tan(j));
        let x = hermite(self.pos[i].x, ti.x, self.pos[j].x, tj.x, u);
        let z = hermite(self.pos[i].y, ti.y, self.pos[j].y, tj.y, u);
        let yaw = hermite(
            self.yaw[i],
            self.kappa[i] * h,
            self.yaw[j],
            self.kappa[j] * h,
            u,
        );
        let mut origin = DVec3::new(x, 0.0, z);
        let over = if s < 0.0 {
            s
        } else if s > self.length {
            s - self.length
        } else {
            0.0
        };
        if over != 0.0 {
            origin += DVec3::new(yaw.sin(), 0.0, yaw.cos()) * over;
        }
        RouteFrame { s, origin, yaw }
    }

    /// Signed curvature at `s` (1/m, positive turning left); 0 beyond the ends.
    pub fn curvature(&self, s: f64) -> f64 {
        if !(0.0..=self.length).contains(&s) {
            return 0.0;
        }
        let (i, u) = self.cell(s);
        let j = (i + 1).min(self.kappa.len() - 1);
        self.kappa[i] + (self.kappa[j] - self.kappa[i]) * u
    }

    /// Curvature averaged over about a step (±[`LEAN_WINDOW`]), 1/m: what the body
    /// leans into. 0 beyond the ends.
    pub fn curvature_smoothed(&self, s: f64) -> f64 {
        if !(0.0..=self.length).contains(&s) {
            return 0.0;
        }
        let (i, u) = self.cell(s);
        let j = (i + 1).min(self.kappa_smooth.len() - 1);
        let (a, b) = (self.kappa_smooth[i], self.kappa_smooth[j]);
        a + (b - a) * (u * u * (3.0 - 2.0 * u))
    }

    /// The lean into the turn at `s` for a walk at `velocity` m/s, rad (positive leaning
    /// to the figure's left): `tan θ = v² κ / g` with the smoothed curvature, bounded by
    /// [`MAX_LEAN`] (see [`Route::lean_excess`] for where the bound is reached).
    pub fn lean(&self, s: f64, velocity: f64) -> f64 {
        let want = (velocity * velocity * self.curvature_smoothed(s) / GRAVITY).atan();
        want.clamp(-MAX_LEAN, MAX_LEAN)
    }

    /// The stretches of the route where a walk at `velocity` m/s would lean more than
    /// [`MAX_LEAN`]: each as (arc length where it starts, m; the most lean wanted there,
    /// rad).
    pub fn lean_excess(&self, velocity: f64) -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = Vec::new();
        let mut inside = false;
        for (i, k) in self.kappa_smooth.iter().enumerate() {
            let want = (velocity * velocity * k.abs() / GRAVITY).atan();
            if want > MAX_LEAN {
                match (inside, out.last_mut()) {
                    (true, Some(last)) => last.1 = last.1.max(want),
                    _ => out.push((i as f64 * GRID, want)),
                }
                inside = true;
            } else {
                inside = false;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(radius: f64, quarter_points: usize) -> Vec<DVec2> {
        // A half circle from the origin heading +Z, turning left (centre at +X).
        (0..=2 * quarter_points)
            .map(|i| {
                let a = std::f64::consts::PI * i as f64 / (2 * quarter_points) as f64;
                DVec2::new(radius - radius * a.cos(), radius * a.sin())
            })
            .collect()
    }

    #[test]
    fn a_straight_route_along_z_is_the_identity() {
        let r = Route::new(&[DVec2::ZERO, DVec2::new(0.0, 5.0)], 0.0, 0.7).unwrap();
        assert!((r.length() - 5.0).abs() < 1e-6);
        for i in -10..80 {
            let s = i as f64 * 0.1;
            let f = r.frame(s);
            let p = DVec3::new(0.3, 0.9, s + 0.2);
            assert!((f.apply(p) - p).length() < 1e-6, "s = {s}");
            assert!(f.unapply(f.apply(p)).distance(p) < 1e-12);
        }
    }

    #[test]
    fn a_circle_has_its_curvature_and_its_frames_are_on_it() {
        let r = Route::new(&circle(2.0, 8), 0.0, 0.7).unwrap();
        assert!((r.length() - std::f64::consts::PI * 2.0).abs() < 0.01);
        for i in 5..60 {
            let s = i as f64 * 0.1;
            let f = r.frame(s);
            // On the circle, centre (2, 0): radius 2 within a few mm (the spline is not
            // exactly a circle).
            let c = DVec3::new(2.0, 0.0, 0.0);
            assert!((f.origin.distance(c) - 2.0).abs() < 0.005, "s = {s}");
            assert!(
                (r.curvature(s) - 0.5).abs() < 0.05,
                "κ {} at {s}",
                r.curvature(s)
            );
            // The heading is the tangent: perpendicular to the radius.
            let h = DVec3::new(f.yaw.sin(), 0.0, f.yaw.cos());
            assert!(h.dot((f.origin - c).normalize()).abs() < 0.01);
            // A point to the left (inside) is nearer the centre.
            let inner = f.apply(DVec3::new(0.1, 0.0, s));
            assert!((inner.distance(c) - 1.9).abs() < 0.006);
        }
    }

    #[test]
    fn frames_are_continuous_along_the_route_and_beyond_its_ends() {
        let r = Route::new(&circle(2.0, 3), 0.0, 0.7).unwrap();
        let mut prev = r.frame(-1.0);
        let ds = 0.001;
        let mut s = -1.0 + ds;
        while s < r.length() + 1.0 {
            let f = r.frame(s);
            assert!(f.origin.distance(prev.origin) < 1.01 * ds, "s = {s}");
            assert!((f.yaw - prev.yaw).abs() < 0.6 * ds * 1.5, "s = {s}");
            prev = f;
            s += ds;
        }
    }

    #[test]
    fn bad_routes_are_refused_naming_the_point() {
        let e = Route::new(&[DVec2::ZERO], 0.0, 0.7).unwrap_err();
        assert_eq!(e, RouteError::TooFewPoints { count: 1 });
        let pts = [DVec2::ZERO, DVec2::new(0.0, 1.0), DVec2::new(0.0, 1.0)];
        let e = Route::new(&pts, 0.0, 0.7).unwrap_err();
        assert!(matches!(e, RouteError::Coincident { index: 2, .. }), "{e}");
        let e = Route::new(&[DVec2::ZERO, DVec2::Y], 0.95, 0.7).unwrap_err();
        assert!(matches!(e, RouteError::Tension { .. }), "{e}");
        // A hairpin: radius ~0.3 m.
        let pts = [
            DVec2::ZERO,
            DVec2::new(0.0, 2.0),
            DVec2::new(0.6, 2.0),
            DVec2::new(0.6, 0.0),
        ];
        let e = Route::new(&pts, 0.0, 0.7).unwrap_err();
        match e {
            RouteError::TooTight { index, radius, .. } => {
                assert!(index == 1 || index == 2, "{index}");
                assert!(radius < 0.7);
            }
            e => panic!("{e}"),
        }
        assert!(e.to_string().contains("at least one step length"));
        // The same at a step length the radius allows.
        assert!(Route::new(&circle(2.0, 4), 0.0, 1.7).is_ok());
        assert!(Route::new(&circle(2.0, 4), 0.0, 2.3).is_err());
    }

    #[test]
    fn the_lean_follows_v_squared_over_g_r_and_is_bounded_with_a_report() {
        let r = Route::new(&circle(2.0, 8), 0.0, 0.7).unwrap();
        let lean = r.lean(3.0, 1.2);
        let want = (1.44f64 / (GRAVITY * 2.0)).atan();
        assert!((lean - want).abs() < 0.1 * want, "{lean} vs {want}");
        assert!(r.lean_excess(1.2).is_empty());
        let fast = r.lean_excess(2.0);
        assert_eq!(fast.len(), 1);
        assert!(fast[0].1 > MAX_LEAN);
        assert_eq!(r.lean(3.0, 2.0), MAX_LEAN);
        // Straight: no lean.
        let s = Route::new(&[DVec2::ZERO, DVec2::new(1.0, 5.0)], 0.0, 0.7).unwrap();
        assert!(s.lean(2.0, 1.5).abs() < 1e-9);
    }
}
