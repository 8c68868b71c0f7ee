//! Ground that is not flat: a height profile along the walk's path.
//!
//! The terrain is laid out along the path distance `s` (metres travelled along the walk's
//! path; for a straight walk `s` is the world `z`) and is uniform across it: a ramp or a
//! flight of stairs spans the whole width, so the height `h(s, d)` does not depend on the
//! lateral offset `d`. Heights are metres above the plane y = 0 (+Y up).
//!
//! A terrain is a sequence of features in path order ([`Feature`]): each starts at its own
//! `start` on the height where the previous one ended, and after the last one the ground
//! continues flat. Everything is resolved when the terrain is built ([`Terrain::new`]): the
//! profile is a list of linear pieces, the step edges (nosings) a list of points, and
//! every query is a lookup.

/// Steepest ramp accepted, degrees either way: walking ramps are built at up to ~5°
/// (1:12) and people walk slopes up to ~15°; beyond it gait becomes climbing or a
/// controlled slide, which this walker does not do.
pub const MAX_RAMP_DEG: f64 = 15.0;
/// Tallest stair riser accepted, m (building codes allow 0.15–0.20 m; above 0.25 m a step
/// is a climb). The walk planner also checks each riser against the figure's legs.
pub const MAX_RISER: f64 = 0.25;
/// Range of stair treads accepted, m (codes ask for ≥ 0.25 m; a tread longer than 0.60 m is
/// a row of landings, walked with ordinary steps between them). The walk planner also checks
/// that the figure's foot fits on the tread.
pub const TREAD_RANGE: (f64, f64) = (0.20, 0.60);
/// Most steps in one flight.
pub const MAX_STEP_COUNT: u32 = 100;
/// Longest ramp or landing accepted, m.
pub const MAX_LENGTH: f64 = 1000.0;

/// One feature of the ground, in path order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feature {
    /// A plane sloping from `start` for `length` metres (horizontal distance along the path)
    /// at `angle` radians (positive rises), then the ground continues flat at its top.
    Ramp {
        /// Path distance where the slope begins, m.
        start: f64,
        /// Horizontal length of the slope, m (> 0).
        length: f64,
        /// Slope, radians; positive climbs, negative descends; |angle| ≤ [`MAX_RAMP_DEG`].
        angle: f64,
    },
    /// A flight of `count` steps: the first riser at `start`, one every `tread` metres, each
    /// `riser` metres up (or down); then the ground continues flat at the last step's level.
    Stairs {
        /// Path distance of the first riser, m.
        start: f64,
        /// Height of each step, m (0 < riser ≤ [`MAX_RISER`]).
        riser: f64,
        /// Horizontal depth of each tread, m, within [`TREAD_RANGE`].
        tread: f64,
        /// Number of risers (1 to [`MAX_STEP_COUNT`]).
        count: u32,
        /// Whether the steps climb (`true`) or descend.
        up: bool,
        /// Length of the flat top (or bottom) after the last riser before the next
        /// feature may start, m (at least `tread`).
        landing: f64,
    },
}

impl Feature {
    fn start(&self) -> f64 {
        match *self {
            Feature::Ramp { start, .. } | Feature::Stairs { start, .. } => start,
        }
    }

    /// Path distance where the feature ends (the next one may start there), m.
    fn end(&self) -> f64 {
        match *self {
            Feature::Ramp { start, length, .. } => start + length,
            Feature::Stairs {
                start,
                tread,
                count,
                landing,
                ..
            } => start + tread * f64::from(count - 1) + landing,
        }
    }
}

/// A step edge (nosing): the top corner of a riser, path distance and height, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Path distance of the riser, m.
    pub s: f64,
    /// Height of the corner (the higher of the two treads the riser joins), m.
    pub top: f64,
    /// Height of the lower tread, m.
    pub bottom: f64,
    /// Index of the feature (in [`Terrain::features`]) the edge belongs to.
    pub feature: usize,
}

/// Why a terrain was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("ground feature {index}: {message}")]
pub struct TerrainError {
    /// Index of the offending feature, in path order.
    pub index: usize,
    /// What is wrong, and what would be valid.
    pub message: String,
}

/// A linear piece of the profile: `h(s) = h0 + slope · (s − s0)` from `s0` to the next
/// piece's `s0`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    s0: f64,
    h0: f64,
    slope: f64,
}

/// The ground's height profile along the path, resolved. See the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    features: Vec<Feature>,
    /// Pieces in increasing `s0`; the first starts at −∞ (flat at 0).
    pieces: Vec<Piece>,
    edges: Vec<Edge>,
}

impl Default for Terrain {
    fn default() -> Terrain {
        Terrain::flat()
    }
}

impl Terrain {
    /// The plane y = 0.
    pub fn flat() -> Terrain {
        Terrain {
            features: Vec::new(),
            pieces: vec![Piece {
                s0: f64::NEG_INFINITY,
                h0: 0.0,
                slope: 0.0,
            }],
            edges: Vec::new(),
        }
    }

    /// Builds the profile of `features`, in path order. Each must be finite and within the
    /// bounds of this module's constants, and start at or after the end of the previous one.
    pub fn new(features: Vec<Feature>) -> Result<Terrain, TerrainError> {
        let mut pieces = vec![Piece {
            s0: f64::NEG_INFINITY,
            h0: 0.0,
            slope: 0.0,
        }];
        let mut edges = Vec::new();
        let mut h = 0.0;
        let mut prev_end = f64::NEG_INFINITY;
        for (index, f) in features.iter().enumerate() {
            let err = |message: String| TerrainError { index, message };
            let start = f.start();
            if !start.is_finite() || start.abs() > MAX_LENGTH {
                return Err(err(format!(
                    "start = {start} m; valid: −{MAX_LENGTH} to {MAX_LENGTH} m"
                )));
            }
            if start < prev_end {
                return Err(err(format!(
                    "starts at {start} m, before the previous feature ends at {prev_end} m; \
                     features go in path order, each starting at or after the previous one's end"
                )));
            }
            match *f {
                Feature::Ramp { length, angle, .. } => {
                    if !(length > 0.0 && length <= MAX_LENGTH) {
                        return Err(err(format!(
                            "ramp length = {length} m; valid: greater than 0 and at most \
                             {MAX_LENGTH} m"
                        )));
                    }
                    let deg = angle.to_degrees();
                    if deg.is_nan() || deg.abs() > MAX_RAMP_DEG || angle == 0.0 {
                        return Err(err(format!(
                            "ramp angle = {deg}°; valid: −{MAX_RAMP_DEG}° to {MAX_RAMP_DEG}°, \
                             not 0 (steeper is not walking)"
                        )));
                    }
                    let slope = angle.tan();
                    pieces.push(Piece {
                        s0: start,
                        h0: h,
                        slope,
                    });
                    h += slope * length;
                    pieces.push(Piece {
                        s0: start + length,
                        h0: h,
                        slope: 0.0,
                    });
                }
                Feature::Stairs {
                    riser,
                    tread,
                    count,
                    up,
                    landing,
                    ..
                } => {
                    if !(riser > 0.0 && riser <= MAX_RISER) {
                        return Err(err(format!(
                            "riser = {riser} m; valid: greater than 0 and at most {MAX_RISER} m \
                             (taller is climbing, not walking)"
                        )));
                    }
                    if !(TREAD_RANGE.0..=TREAD_RANGE.1).contains(&tread) {
                        return Err(err(format!(
                            "tread = {tread} m; valid: {} to {} m",
                            TREAD_RANGE.0, TREAD_RANGE.1
                        )));
                    }
                    if !(1..=MAX_STEP_COUNT).contains(&count) {
                        return Err(err(format!(
                            "count = {count}; valid: 1 to {MAX_STEP_COUNT}"
                        )));
                    }
                    if !(landing >= tread && landing <= MAX_LENGTH) {
                        return Err(err(format!(
                            "landing = {landing} m; valid: the tread ({tread} m) to {MAX_LENGTH} m"
                        )));
                    }
                    for i in 0..count {
                        let s = start + tread * f64::from(i);
                        let next = if up { h + riser } else { h - riser };
                        edges.push(Edge {
                            s,
                            top: h.max(next),
                            bottom: h.min(next),
                            feature: index,
                        });
                        h = next;
                        pieces.push(Piece {
                            s0: s,
                            h0: h,
                            slope: 0.0,
                        });
                    }
                }
            }
            prev_end = f.end();
        }
        Ok(Terrain {
            features,
            pieces,
            edges,
        })
    }

    /// Whether the ground is the plane y = 0 (no features).
    pub fn is_flat(&self) -> bool {
        self.features.is_empty()
    }

    /// The features, in path order.
    pub fn features(&self) -> &[Feature] {
        &self.features
    }

    /// The step edges (nosings) in path order.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    fn piece(&self, s: f64) -> &Piece {
        // The last piece starting at or before s (at a riser, the tread after it).
        let i = self.pieces.partition_point(|p| p.s0 <= s);
        &self.pieces[i.saturating_sub(1)]
    }

    /// Ground height at path distance `s` and lateral offset `d` (m; `d` is unused: ramps
    /// and stairs span the whole width). At a riser, the height of the tread after it.
    pub fn height(&self, s: f64, _d: f64) -> f64 {
        let p = self.piece(s);
        if p.slope == 0.0 {
            p.h0
        } else {
            p.h0 + p.slope * (s - p.s0)
        }
    }

    /// Slope `dh/ds` at `s` (0 on treads and flat ground; at a ramp's ends, the slope of the
    /// piece that starts there).
    pub fn slope(&self, s: f64) -> f64 {
        self.piece(s).slope
    }

    /// Unit surface normal at `s` in path space (x lateral, y up, z along the path).
    pub fn normal(&self, s: f64) -> [f64; 3] {
        let g = self.slope(s);
        let n = (1.0 + g * g).sqrt();
        [0.0, 1.0 / n, -g / n]
    }

    /// The profile's breakpoints (ramp ends and risers) within `[a, b]`, in order.
    pub fn breaks_between(&self, a: f64, b: f64) -> impl Iterator<Item = f64> + '_ {
        self.pieces
            .iter()
            .map(|p| p.s0)
            .filter(move |&s| s >= a && s <= b)
    }

    /// The height low-passed by a triangle filter of half-width `w` m (the profile boxed
    /// twice over `w`): continuous with a continuous slope (C¹) even across risers, and
    /// equal to the height on a uniform ramp or plane at least `w` from its ends.
    pub fn smoothed(&self, s: f64, w: f64) -> f64 {
        if self.is_flat() {
            return 0.0;
        }
        // ∫ h(s + u) (w − |u|) / w² du over u ∈ [−w, w], exactly, piece by piece.
        let mut sum = 0.0;
        for (i, p) in self.pieces.iter().enumerate() {
            let a = p.s0.max(s - w);
            let b = self.pieces.get(i + 1).map_or(f64::INFINITY, |q| q.s0);
            let b = b.min(s + w);
            if b <= a {
                continue;
            }
            // Split at u = 0 where the weight's slope changes sign.
            for (lo, hi, sign) in [(a, b.min(s), 1.0), (a.max(s), b, -1.0)] {
                if hi <= lo {
                    continue;
                }
                // h(x) = c0 + g x (x absolute), weight = (w + sign (x − s)) / w².
                let g = p.slope;
                let c0 = if p.s0.is_finite() {
                    p.h0 - g * p.s0
                } else {
                    p.h0
                };
                let k0 = w - sign * s;
                let k1 = sign;
                // ∫ (c0 + g x)(k0 + k1 x) dx = c0 k0 x + (c0 k1 + g k0) x²/2 + g k1 x³/3.
                let prim = |x: f64| {
                    c0 * k0 * x + (c0 * k1 + g * k0) * x * x / 2.0 + g * k1 * x * x * x / 3.0
                };
                sum += prim(hi) - prim(lo);
            }
        }
        sum / (w * w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stairs(up: bool) -> Terrain {
        Terrain::new(vec![Feature::Stairs {
            start: 2.0,
            riser: 0.17,
            tread: 0.28,
            count: 6,
            up,
            landing: 0.28,
        }])
        .expect("stairs")
    }

    #[test]
    fn flat_is_zero_everywhere() {
        let t = Terrain::flat();
        assert!(t.is_flat());
        for s in [-1e6, -1.0, 0.0, 3.3, 1e6] {
            assert_eq!(t.height(s, 0.0), 0.0);
            assert_eq!(t.slope(s), 0.0);
            assert_eq!(t.smoothed(s, 0.3), 0.0);
        }
    }

    #[test]
    fn a_ramp_rises_by_length_times_tan_and_continues_flat() {
        let a = 6f64.to_radians();
        let t = Terrain::new(vec![Feature::Ramp {
            start: 2.0,
            length: 4.0,
            angle: a,
        }])
        .expect("ramp");
        assert_eq!(t.height(1.999, 0.0), 0.0);
        assert!((t.height(4.0, 0.0) - 2.0 * a.tan()).abs() < 1e-12);
        assert!((t.height(9.0, 5.0) - 4.0 * a.tan()).abs() < 1e-12);
        assert_eq!(t.slope(3.0), a.tan());
        assert_eq!(t.slope(7.0), 0.0);
        let n = t.normal(3.0);
        assert!((n[1] - a.cos()).abs() < 1e-12 && (n[2] + a.sin()).abs() < 1e-12);
        assert!(t.edges().is_empty());
    }

    #[test]
    fn stairs_have_one_edge_per_riser_a_tread_apart() {
        for up in [true, false] {
            let t = stairs(up);
            assert_eq!(t.edges().len(), 6);
            for (i, e) in t.edges().iter().enumerate() {
                assert!((e.s - (2.0 + 0.28 * i as f64)).abs() < 1e-12);
                assert!((e.top - e.bottom - 0.17).abs() < 1e-12);
                // The tread after the riser is at the new level.
                let after = t.height(e.s + 0.1, 0.0);
                let before = t.height(e.s - 0.1, 0.0);
                assert!((after - before - if up { 0.17 } else { -0.17 }).abs() < 1e-12);
            }
            let top = t.height(10.0, 0.0);
            assert!((top - if up { 1.02 } else { -1.02 }).abs() < 1e-12);
        }
    }

    #[test]
    fn the_smoothed_height_is_c1_and_exact_on_a_uniform_slope() {
        let t = stairs(true);
        let w = 0.28;
        // On a staircase a triangle filter a tread wide is the line through the treads'
        // midpoints.
        for i in 0..20 {
            let s = 2.0 + w + 0.07 * i as f64;
            if s > 2.0 + 5.0 * w - w {
                break;
            }
            let want = 0.17 * ((s - 2.0) / w + 0.5);
            assert!((t.smoothed(s, w) - want).abs() < 1e-9, "s = {s}");
        }
        // C¹: no jump in value or slope anywhere.
        let d = 1e-4;
        let mut last_slope = None::<f64>;
        for i in 0..4000 {
            let s = 1.0 + i as f64 * 1e-3;
            let (a, b, c) = (t.smoothed(s - d, w), t.smoothed(s, w), t.smoothed(s + d, w));
            assert!((c - b).abs() < 2e-3 * 1.0 + 1e-9, "jump at {s}");
            let slope = (c - a) / (2.0 * d);
            if let Some(l) = last_slope {
                assert!((slope - l).abs() < 0.05, "slope jump at {s}: {l} → {slope}");
            }
            last_slope = Some(slope);
        }
        // Unsmoothed it jumps by a riser: the check above can fail.
        assert!((t.height(2.0, 0.0) - t.height(2.0 - 1e-9, 0.0) - 0.17).abs() < 1e-12);
    }

    #[test]
    fn bad_features_are_refused_with_their_bound() {
        let e = Terrain::new(vec![Feature::Ramp {
            start: 0.0,
            length: 2.0,
            angle: 20f64.to_radians(),
        }])
        .expect_err("too steep");
        assert!(e.message.contains("15"), "{e}");
        let e = Terrain::new(vec![Feature::Stairs {
            start: 0.0,
            riser: 0.3,
            tread: 0.3,
            count: 3,
            up: true,
            landing: 0.3,
        }])
        .expect_err("too tall");
        assert!(e.message.contains("0.25"), "{e}");
        let e = Terrain::new(vec![
            Feature::Ramp {
                start: 0.0,
                length: 2.0,
                angle: 0.1,
            },
            Feature::Ramp {
                start: 1.0,
                length: 2.0,
                angle: -0.1,
            },
        ])
        .expect_err("overlap");
        assert_eq!(e.index, 1);
    }

    #[test]
    fn features_compose_each_on_the_previous_height() {
        let t = Terrain::new(vec![
            Feature::Ramp {
                start: 1.0,
                length: 2.0,
                angle: 0.1,
            },
            Feature::Stairs {
                start: 4.0,
                riser: 0.15,
                tread: 0.3,
                count: 2,
                up: false,
                landing: 1.0,
            },
        ])
        .expect("terrain");
        let top = 2.0 * 0.1f64.tan();
        assert!((t.height(3.5, 0.0) - top).abs() < 1e-12);
        assert!((t.height(10.0, 0.0) - (top - 0.3)).abs() < 1e-12);
        assert_eq!(t.edges()[0].top, top);
        assert_eq!(t.edges()[0].feature, 1);
    }
}
