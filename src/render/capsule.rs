//! Shaded capsules rasterised directly from their distance field.
//!
//! A limb is the set of points within `r(h)` of the segment a–b (the radius varies linearly
//! from `ra` to `rb`, so perspective tapers limbs). For each pixel centre in the capsule's
//! bounding box: the distance to the segment gives the coverage (a one-pixel anti-aliasing
//! ramp across the edge) and the offset from the bone axis towards the light gives the
//! shade — a gradient across the limb that also wraps the round ends. This does in one pass
//! what a tiny-skia gradient fill does in several pipeline stages, about 4× faster for the
//! figure (the limbs were the largest share of the frame), and the shading is exact for
//! tapered capsules.
//!
//! Plain `f32` arithmetic in a fixed order (no fused multiply-add), so pixels are the same
//! on every machine and thread count.

use super::canvas::Band;

/// Linear colour stops for one capsule, 0–255 per channel.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shade {
    /// Colour on the lit edge.
    pub lit: [f32; 3],
    /// Colour on the dark edge.
    pub dark: [f32; 3],
    /// Unit direction (image space) from the axis towards the light, across the bone.
    pub light: (f32, f32),
}

/// Pixels evaluated together. The distance field and the blend of a chunk are fixed-size
/// loops without branches, which the compiler turns into SIMD code; a pixel outside the
/// shape gets coverage 0, and blending with coverage 0 leaves it exactly as it was, so a
/// chunk may run past the shape's edge.
const LANES: usize = 8;

/// 0, 1, … as `f32`: lane j's column is `x as f32 + LANE_OFFSETS[j]`, exactly
/// `(x + j) as f32` for columns below 2²⁴, but one conversion per chunk instead of one per
/// lane (the baseline x86-64 target has no vector conversion from 64-bit integers).
const LANE_OFFSETS: [f32; LANES] = {
    let mut o = [0f32; LANES];
    let mut j = 0;
    while j < LANES {
        o[j] = j as f32;
        j += 1;
    }
    o
};

/// Where the rows of the image cross a stadium: the points within `reach` of the segment
/// a–b (pixels), the hull of the two end discs and the straight part. Everything that does
/// not change from row to row (the reciprocals of the segment's slopes, the straight
/// part's half width) is worked out once per shape, so a row costs two square roots and a
/// few multiplications — it is done for every row of every limb.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stadium {
    a: (f32, f32),
    b: (f32, f32),
    reach2: f32,
    straight: Straight,
}

/// The straight part of a [`Stadium`], by the segment's direction.
#[derive(Debug, Clone, Copy)]
enum Straight {
    /// A point (a = b): only the end discs.
    None,
    /// Horizontal: the straight part spans the row between the end points where the row
    /// is within `reach` of the line.
    Horizontal { reach: f32 },
    /// Vertical: the straight part is `xc ± half` on the rows the segment spans.
    Vertical { half: f32, bb: f32, by: f32 },
    /// Slanted: the row is within reach of the line over `xc ± half` around its crossing
    /// `xc = a.x + dxdy · (y − a.y)`, and projects inside the segment between
    /// `a.x − dydx · (y − a.y)` and that plus `bb_bx`.
    Slanted {
        dxdy: f32,
        half: f32,
        dydx: f32,
        bb_bx: f32,
    },
}

impl Stadium {
    /// The stadium of the segment a–b grown by `reach` (pixels).
    pub(crate) fn new(a: (f32, f32), b: (f32, f32), reach: f32) -> Stadium {
        let (bx, by) = (b.0 - a.0, b.1 - a.1);
        let bb = bx * bx + by * by;
        let len = bb.sqrt();
        let straight = if len <= 1e-6 {
            Straight::None
        } else if by.abs() <= 1e-6 * len {
            Straight::Horizontal { reach }
        } else {
            let half = reach * len / by.abs();
            if bx.abs() > 1e-6 * len {
                Straight::Slanted {
                    dxdy: bx / by,
                    half,
                    dydx: by / bx,
                    bb_bx: bb / bx,
                }
            } else {
                Straight::Vertical { half, bb, by }
            }
        };
        Stadium {
            a,
            b,
            reach2: reach * reach,
            straight,
        }
    }

    /// The part of the row at height `yc` (pixels) inside the stadium: an interval
    /// `(lo, hi)` of x (pixels), or `None` when the row misses it. Exact up to rounding;
    /// [`Stadium::columns`] widens it.
    pub(crate) fn span(&self, yc: f32) -> Option<(f32, f32)> {
        let (a, b) = (self.a, self.b);
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for c in [a, b] {
            let dy = yc - c.1;
            let h2 = self.reach2 - dy * dy;
            if h2 > 0.0 {
                let h = h2.sqrt();
                lo = lo.min(c.0 - h);
                hi = hi.max(c.0 + h);
            }
        }
        let py = yc - a.1;
        let part = match self.straight {
            Straight::None => None,
            Straight::Horizontal { reach } => {
                (py.abs() < reach).then_some((a.0.min(b.0), a.0.max(b.0)))
            }
            Straight::Vertical { half, bb, by } => (0.0..=bb)
                .contains(&(py * by))
                .then_some((a.0 - half, a.0 + half)),
            Straight::Slanted {
                dxdy,
                half,
                dydx,
                bb_bx,
            } => {
                let xc = a.0 + dxdy * py;
                let xt0 = a.0 - py * dydx;
                let xt1 = xt0 + bb_bx;
                Some(((xc - half).max(xt0.min(xt1)), (xc + half).min(xt0.max(xt1))))
            }
        };
        if let Some((s0, s1)) = part.filter(|(s0, s1)| s0 < s1) {
            lo = lo.min(s0);
            hi = hi.max(s1);
        }
        (lo < hi).then_some((lo, hi))
    }

    /// Pixel columns `[xs, xe)` of the row at `yc` whose centres may be inside the
    /// stadium, clipped to `[0, w)`. The margin of 0.01 px covers rounding in
    /// [`Stadium::span`]: a distance field changes by at most the distance moved, so a
    /// centre the span misses by rounding is within 10⁻⁴ px of the edge and gets no
    /// visible coverage.
    pub(crate) fn columns(&self, yc: f32, w: i32) -> Option<(i32, i32)> {
        let (lo, hi) = self.span(yc)?;
        // Pixel x has its centre at x + 0.5: columns with lo < x + 0.5 < hi.
        const MARGIN: f32 = 0.01;
        let xs = ceil_i32(lo - 0.5 - MARGIN).max(0);
        let xe = floor_i32(hi - 0.5 + MARGIN).saturating_add(1).min(w);
        (xs < xe).then_some((xs, xe))
    }
}

impl Stadium {
    /// Pixel columns `[xs, xe)` of the row at `yc` whose centres are surely inside the
    /// stadium: [`Stadium::span`] shrunk by the same margin [`Stadium::columns`] grows it
    /// by. Not clipped to the image (the caller intersects it with clipped columns).
    pub(crate) fn inner_columns(&self, yc: f32) -> Option<(i32, i32)> {
        let (lo, hi) = self.span(yc)?;
        const MARGIN: f32 = 0.01;
        let xs = ceil_i32(lo - 0.5 + MARGIN);
        let xe = floor_i32(hi - 0.5 - MARGIN).saturating_add(1);
        (xs < xe).then_some((xs, xe))
    }
}

/// `v.floor() as i32` without the library call (the baseline x86-64 target has no
/// rounding instruction, and these run once per row): truncation, one step down for a
/// negative non-integer. Saturates like the cast; NaN gives 0.
#[inline]
fn floor_i32(v: f32) -> i32 {
    let t = v as i32;
    if (t as f32) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `v.ceil() as i32` without the library call, as [`floor_i32`].
#[inline]
fn ceil_i32(v: f32) -> i32 {
    let t = v as i32;
    if (t as f32) < v {
        t.saturating_add(1)
    } else {
        t
    }
}

/// A capsule's columns on one image row: `[xs, xe)` may hold pixel centres inside it,
/// `[cs, ce)` are surely fully covered (its core; empty when `cs >= ce`). Both clipped to
/// the image.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowSpan {
    pub xs: u32,
    pub xe: u32,
    pub cs: u32,
    pub ce: u32,
}

/// A capsule a–b (x, y, radius; pixels) prepared for one band: what does not change from
/// row to row.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Capsule {
    a: (f32, f32, f32),
    b: (f32, f32, f32),
    shade: Shade,
    /// The band rows `[y0, y1)` it may reach (image rows).
    y0: i32,
    y1: i32,
    width: i32,
    outer: Stadium,
    /// Pixel centres within `r − 0.5` of the axis are fully covered: there a pixel needs
    /// only its shade, not its distance, and its colour replaces what was there. `None`
    /// for limbs too thin to have one.
    core: Option<Stadium>,
    /// b − a, the reciprocal of its length² (0 for a point), the change of radius from a to
    /// b and the reciprocal of a's radius: the field's per-shape constants.
    bx: f32,
    by: f32,
    inv_bb: f32,
    dr: f32,
    inv_r: f32,
}

impl Capsule {
    /// The capsule a–b with shading `shade`, for `band`; `None` when it misses the band.
    pub(crate) fn new(
        band: &Band<'_>,
        a: (f32, f32, f32),
        b: (f32, f32, f32),
        shade: &Shade,
    ) -> Option<Capsule> {
        let (w, h) = (band.width() as i32, band.height() as i32);
        let rmax = a.2.max(b.2);
        let y0 = ((a.1.min(b.1) - rmax - 1.0).floor() as i32).max(0);
        let y1 = ((a.1.max(b.1) + rmax + 1.0).ceil() as i32).min(h);
        let (y0, y1) = band.clip_rows(y0, y1);
        if y0 >= y1 || a.0.max(b.0) + rmax + 1.0 < 0.0 || a.0.min(b.0) - rmax - 1.0 > w as f32 {
            return None;
        }
        let rmin = a.2.min(b.2);
        let (bx, by) = (b.0 - a.0, b.1 - a.1);
        let bb = bx * bx + by * by;
        Some(Capsule {
            bx,
            by,
            inv_bb: if bb > 1e-9 { 1.0 / bb } else { 0.0 },
            dr: b.2 - a.2,
            inv_r: 1.0 / a.2.max(0.5),
            a,
            b,
            shade: *shade,
            y0,
            y1,
            width: w,
            outer: Stadium::new((a.0, a.1), (b.0, b.1), rmax + 0.5),
            core: (rmin > 1.0).then(|| Stadium::new((a.0, a.1), (b.0, b.1), rmin - 0.5)),
        })
    }

    /// The band rows `[y0, y1)` the capsule may reach.
    pub(crate) fn rows(&self) -> (i32, i32) {
        (self.y0, self.y1)
    }

    /// The capsule's columns on row `y`, or `None` when the row misses it. The core's
    /// columns shrink by the margin the outer ones grow by, so rounding can only hand a
    /// core pixel to the rim, never a rim pixel to the core.
    pub(crate) fn row(&self, y: i32) -> Option<RowSpan> {
        let yc = y as f32 + 0.5;
        let (xs, xe) = self.outer.columns(yc, self.width)?;
        let (cs, ce) = self
            .core
            .and_then(|c| c.inner_columns(yc))
            .map(|(cs, ce)| (cs.max(xs), ce.min(xe)))
            .filter(|(cs, ce)| cs < ce)
            .unwrap_or((xs, xs));
        Some(RowSpan {
            xs: xs as u32,
            xe: xe as u32,
            cs: cs as u32,
            ce: ce as u32,
        })
    }

    /// Paints the columns `visible` (sorted, disjoint, within the row's `[xs, xe)`) of row
    /// `y`, whose columns are `span`: core pixels take their shade, rim pixels are blended
    /// source-over by their coverage, each exactly once.
    pub(crate) fn paint_row(
        &self,
        band: &mut Band<'_>,
        y: i32,
        span: RowSpan,
        visible: &[(u32, u32)],
    ) {
        // Orthographic views give every limb one radius: its field divides by a constant,
        // and a multiplication by the reciprocal is several times cheaper per lane than a
        // division (the field is most of a frame's raster time).
        if self.a.2 == self.b.2 {
            self.paint_row_impl::<false>(band, y, span, visible)
        } else {
            self.paint_row_impl::<true>(band, y, span, visible)
        }
    }

    /// [`Capsule::paint_row`], for a tapered capsule (`TAPER`: the radii at a and b
    /// differ) or not.
    fn paint_row_impl<const TAPER: bool>(
        &self,
        band: &mut Band<'_>,
        y: i32,
        span: RowSpan,
        visible: &[(u32, u32)],
    ) {
        let (a, s) = (self.a, &self.shade);
        let (bx, by, inv_bb, dr, inv_r) = (self.bx, self.by, self.inv_bb, self.dr, self.inv_r);
        // The gradient from the lit (k = 0) to the dark edge (k = 1) as a packed
        // little-endian pixel. Alpha 255: the pixmap stays opaque, and the blend treats all
        // four bytes of a pixel alike. Computed per lane rather than looked up in a table:
        // the arithmetic vectorises (one multiply-add and a rounding per channel), while a
        // table lookup is eight scalar loads and lane extractions per chunk (and every limb
        // has its own colours: the shade follows its depth).
        let step = [0, 1, 2].map(|ch| s.dark[ch] - s.lit[ch]);
        let shade = |k: f32| -> u32 {
            let ch = |ch: usize| u32::from(byte(s.lit[ch] + step[ch] * k));
            ch(0) | ch(1) << 8 | ch(2) << 16 | 0xff << 24
        };
        // Coverage and shade of the pixel whose centre is `px` right of a (pixels), on the
        // row `py` below a: the distance to the axis gives a one-pixel ramp across the
        // edge, the offset from the axis towards the light the shade (−1 dark edge … 1 lit
        // edge).
        let field = |px: f32, py: f32| -> (f32, f32) {
            let t = ((px * bx + py * by) * inv_bb).clamp(0.0, 1.0);
            let (qx, qy) = (px - bx * t, py - by * t);
            let d = (qx * qx + qy * qy).sqrt();
            let ql = qx * s.light.0 + qy * s.light.1;
            let (cov, u) = if TAPER {
                let r = a.2 + dr * t;
                ((r + 0.5 - d).clamp(0.0, 1.0), ql / r.max(0.5))
            } else {
                ((a.2 + 0.5 - d).clamp(0.0, 1.0), ql * inv_r)
            };
            let u = u.clamp(-1.0, 1.0);
            (cov, 0.5 - 0.5 * u)
        };
        // The shade alone, for a fully covered pixel: `field`'s second value by the same
        // operations in the same order, without the distance and its square root.
        let shade_at = |px: f32, py: f32| -> f32 {
            let t = ((px * bx + py * by) * inv_bb).clamp(0.0, 1.0);
            let (qx, qy) = (px - bx * t, py - by * t);
            let ql = qx * s.light.0 + qy * s.light.1;
            let u = if TAPER {
                ql / (a.2 + dr * t).max(0.5)
            } else {
                ql * inv_r
            };
            0.5 - 0.5 * u.clamp(-1.0, 1.0)
        };
        let py = y as f32 + 0.5 - a.1;
        // A core pixel's colour. Inside the core |q| ≤ r − 0.5, so |u| < 1 and the shade
        // needs no clamp; for an untapered limb it folds into one multiply-add per channel
        // on the offset `ql` towards the light (`lit + step · (0.5 − 0.5 · ql / r)`), and
        // `ql` is `p · light − t · (b · light)` for the clamped `t`.
        let (py_by, py_ly) = (py * by, py * s.light.1);
        let b_l = bx * s.light.0 + by * s.light.1;
        let base = [0, 1, 2].map(|ch| s.lit[ch] + 0.5 * step[ch]);
        let slope = [0, 1, 2].map(|ch| 0.5 * step[ch] * inv_r);
        let core_px = |px: f32| -> u32 {
            if TAPER {
                return shade(shade_at(px, py));
            }
            let t = ((px * bx + py_by) * inv_bb).clamp(0.0, 1.0);
            let ql = px * s.light.0 + py_ly - t * b_l;
            let ch = |ch: usize| u32::from(byte(base[ch] - slope[ch] * ql));
            ch(0) | ch(1) << 8 | ch(2) << 16 | 0xff << 24
        };
        let row = band.row_mut(y as usize);
        // Blends the columns [from, to) by their coverage, RIM_LANES at a time. Coverage
        // rounded to a byte, then blended in integers; whole pixels as `u32` lanes, so the
        // coverage needs no spreading over the four channels.
        let rim = |row: &mut [u8], from: usize, to: usize| {
            let mut x = from;
            while x + RIM_LANES <= to {
                let xf = x as f32;
                let mut cb = [0u32; RIM_LANES];
                let mut src = [0u32; RIM_LANES];
                for j in 0..RIM_LANES {
                    let (cov, k) = field(xf + LANE_OFFSETS[j] + 0.5 - a.0, py);
                    cb[j] = u32::from(unit_byte(cov));
                    src[j] = shade(k);
                }
                let chunk = &mut row[x * 4..(x + RIM_LANES) * 4];
                for (d, (s, c)) in chunk.chunks_exact_mut(4).zip(src.into_iter().zip(cb)) {
                    let dst = u32::from_le_bytes([d[0], d[1], d[2], d[3]]);
                    d.copy_from_slice(&mix_px(dst, s, c).to_le_bytes());
                }
                x += RIM_LANES;
            }
            for x in x..to {
                let (cov, k) = field(x as f32 + 0.5 - a.0, py);
                let c = u32::from(unit_byte(cov));
                let d = &mut row[x * 4..x * 4 + 4];
                let dst = u32::from_le_bytes([d[0], d[1], d[2], d[3]]);
                d.copy_from_slice(&mix_px(dst, shade(k), c).to_le_bytes());
            }
        };
        // Sets the core columns [from, to) to their shade, LANES at a time; the last chunk
        // ends at `to` and may overlap the one before, which it rewrites with the same
        // values.
        let core = |row: &mut [u8], from: usize, to: usize| {
            if to < from + LANES {
                for x in from..to {
                    let c = core_px(x as f32 + 0.5 - a.0);
                    row[x * 4..x * 4 + 4].copy_from_slice(&c.to_le_bytes());
                }
                return;
            }
            let mut x = from;
            loop {
                let x0 = x.min(to - LANES);
                let xf = x0 as f32;
                let mut src = [0u32; LANES];
                for (j, src) in src.iter_mut().enumerate() {
                    *src = core_px(xf + LANE_OFFSETS[j] + 0.5 - a.0);
                }
                for (d, s) in row[x0 * 4..(x0 + LANES) * 4].chunks_exact_mut(4).zip(src) {
                    d.copy_from_slice(&s.to_le_bytes());
                }
                if x0 + LANES >= to {
                    break;
                }
                x += LANES;
            }
        };
        let (cs, ce) = (span.cs as usize, span.ce as usize);
        for &(vs, ve) in visible {
            let (vs, ve) = (vs as usize, ve as usize);
            if cs >= ce {
                rim(row, vs, ve);
                continue;
            }
            let (c0, c1) = (vs.max(cs), ve.min(ce));
            if c0 < c1 {
                core(row, c0, c1);
            }
            rim(row, vs, ve.min(cs));
            rim(row, vs.max(ce), ve);
        }
    }
}

/// Paints the capsule a–b (x, y, radius; pixels) with `shade` source-over onto an opaque
/// pixmap, every pixel of it (no occlusion: see [`CapsulePlan`]).
#[cfg(test)]
pub(crate) fn fill(band: &mut Band<'_>, a: (f32, f32, f32), b: (f32, f32, f32), s: &Shade) {
    let Some(cap) = Capsule::new(band, a, b, s) else {
        return;
    };
    let (y0, y1) = cap.rows();
    for y in y0..y1 {
        if let Some(span) = cap.row(y) {
            cap.paint_row(band, y, span, &[(span.xs, span.xe)]);
        }
    }
}

/// Which pixels of a band's capsules are still visible at the end of the frame.
///
/// A capsule's core replaces its pixels outright, so whatever was painted under a later
/// capsule's core is lost: those pixels of an earlier capsule need not be painted at all.
/// Side views put the far limbs behind the torso and the torso's own capsules overlap at
/// every joint (the default walk paints each core pixel about twice), so capsules are
/// planned once per band, nearest first — each row's columns less the cores of the
/// capsules painted after it — and then painted in order with only their visible columns.
/// The pixels are exactly those of painting everything: a skipped pixel's value is
/// overwritten whole by a later core, whatever it was.
#[derive(Debug, Default)]
pub(crate) struct CapsulePlan {
    capsules: Vec<Option<Capsule>>,
    /// Per capsule, its planned rows in `rows`.
    ranges: Vec<std::ops::Range<u32>>,
    rows: Vec<PlannedRow>,
    /// Visible column intervals, `[start, end)`.
    pieces: Vec<(u32, u32)>,
    /// Per band row: the union of the cores planned so far (sorted, disjoint).
    cover: Vec<Vec<(u32, u32)>>,
}

/// One row of a planned capsule.
#[derive(Debug, Clone, Copy)]
struct PlannedRow {
    y: i32,
    span: RowSpan,
    /// Its visible columns in `CapsulePlan::pieces`.
    pieces: (u32, u32),
}

impl CapsulePlan {
    /// Plans the capsules `caps` (a–b, shade; in painting order) for `band`.
    pub(crate) fn plan<'c>(
        &mut self,
        band: &Band<'_>,
        caps: impl Iterator<Item = ((f32, f32, f32), (f32, f32, f32), &'c Shade)>,
        n: usize,
    ) {
        self.capsules.clear();
        self.capsules.resize(n, None);
        self.ranges.clear();
        self.ranges.resize(n, 0..0);
        self.rows.clear();
        self.pieces.clear();
        let (top, end) = band.rows();
        let band_rows = (end - top) as usize;
        if self.cover.len() < band_rows {
            self.cover.resize_with(band_rows, Vec::new);
        }
        for c in &mut self.cover[..band_rows] {
            c.clear();
        }
        // Prepared in painting order, then planned nearest (last painted) first.
        for (slot, (a, b, s)) in self.capsules.iter_mut().zip(caps) {
            *slot = Capsule::new(band, a, b, s);
        }
        for i in (0..n).rev() {
            let Some(cap) = self.capsules[i] else {
                continue;
            };
            let first = self.rows.len() as u32;
            let (y0, y1) = cap.rows();
            for y in y0..y1 {
                let Some(span) = cap.row(y) else {
                    continue;
                };
                let cover = &mut self.cover[(y as u32 - top) as usize];
                let p0 = self.pieces.len() as u32;
                subtract(span.xs, span.xe, cover, &mut self.pieces);
                let p1 = self.pieces.len() as u32;
                if p1 > p0 {
                    self.rows.push(PlannedRow {
                        y,
                        span,
                        pieces: (p0, p1),
                    });
                }
                if span.cs < span.ce {
                    insert(cover, span.cs, span.ce);
                }
            }
            self.ranges[i] = first..self.rows.len() as u32;
        }
    }

    /// Paints capsule `i` (its index among the planned ones) into `band`.
    pub(crate) fn paint(&self, band: &mut Band<'_>, i: usize) {
        let (Some(Some(cap)), Some(range)) = (self.capsules.get(i), self.ranges.get(i)) else {
            return;
        };
        for r in &self.rows[range.start as usize..range.end as usize] {
            let visible = &self.pieces[r.pieces.0 as usize..r.pieces.1 as usize];
            cap.paint_row(band, r.y, r.span, visible);
        }
    }
}

/// Appends to `out` the parts of `[xs, xe)` outside the sorted, disjoint intervals `cover`.
fn subtract(xs: u32, xe: u32, cover: &[(u32, u32)], out: &mut Vec<(u32, u32)>) {
    let mut x = xs;
    for &(c0, c1) in cover {
        if c1 <= x {
            continue;
        }
        if c0 >= xe {
            break;
        }
        if c0 > x {
            out.push((x, c0));
        }
        x = x.max(c1);
        if x >= xe {
            return;
        }
    }
    if x < xe {
        out.push((x, xe));
    }
}

/// Adds `[s, e)` to the sorted, disjoint intervals `cover`, merging what it touches.
fn insert(cover: &mut Vec<(u32, u32)>, s: u32, e: u32) {
    // The first interval ending at or after s, and the first starting after e.
    let lo = cover.partition_point(|c| c.1 < s);
    let hi = cover.partition_point(|c| c.0 <= e);
    if lo == hi {
        cover.insert(lo, (s, e));
    } else {
        cover[lo] = (s.min(cover[lo].0), e.max(cover[hi - 1].1));
        if hi > lo + 1 {
            cover.drain(lo + 1..hi);
        }
    }
}

/// Pixels evaluated together on a capsule's rim, where each needs its distance. Rims are a
/// pixel or two wide, so narrower chunks than the core's waste fewer lanes.
const RIM_LANES: usize = 4;

/// `v` (0–255) rounded to the nearest integer, with float operations only (the compiler
/// vectorises these, not a saturating cast): adding 2²³ rounds a float in 0 ≤ v < 2²³ to
/// an integer, whose low mantissa bits are then the integer itself. Halves round to even.
#[inline(always)]
fn byte(v: f32) -> u16 {
    const MAGIC: f32 = 8_388_608.0;
    ((v.clamp(0.0, 255.0) + MAGIC).to_bits() & 0xff) as u16
}

/// A coverage or weight 0–1 as 0–255 (rounded to nearest, halves to even). Callers pass
/// values already clamped to 0–1 (the fields clamp them), so unlike [`byte`] it does not
/// clamp again; the mask keeps any value in a byte regardless.
#[inline(always)]
fn unit_byte(c: f32) -> u16 {
    const MAGIC: f32 = 8_388_608.0;
    ((c * 255.0 + MAGIC).to_bits() & 0xff) as u16
}

/// `dst` moved towards `src` by `c`/255, rounded to nearest: `(x + 128) / 255` by the
/// exact shift identity for 0 ≤ x ≤ 255², so in `u16` lanes. The reference for
/// [`mix_px`].
#[cfg(test)]
fn mix(dst: u8, src: u16, c: u16) -> u8 {
    let x = u16::from(dst) * (255 - c) + src * c + 128;
    ((x + (x >> 8)) >> 8) as u8
}

/// [`mix`] on the four channels of a packed pixel at once, two per `u32` in 16-bit halves
/// (`c` is 0–255): each half's `dst · (255 − c) + src · c + 128` is at most 255² + 128 and
/// its `x + (x >> 8)` at most 65 407, so nothing carries into the other half and every
/// channel gets exactly [`mix`]'s byte.
#[inline(always)]
fn mix_px(dst: u32, src: u32, c: u32) -> u32 {
    const LOW: u32 = 0x00ff_00ff;
    let half = |d: u32, s: u32| {
        let x = d * (255 - c) + s * c + 0x0080_0080;
        ((x + ((x >> 8) & LOW)) >> 8) & LOW
    };
    half(dst & LOW, src & LOW) | half((dst >> 8) & LOW, (src >> 8) & LOW) << 8
}

/// Reusable buffers for [`polyline`]; all empty (every `slot` 0) between calls.
#[derive(Debug, Default)]
pub(crate) struct LineScratch {
    /// Arc length at each point of the line, pixels.
    lengths: Vec<f32>,
    /// Per image pixel (row-major): 1 + the index in `hits` of its nearest segment so far,
    /// 0 when no segment has reached it. Entries are reset as `hits` is drained, so the
    /// buffer is cleared in time proportional to the line, not to the image.
    slot: Vec<u32>,
    /// The pixels the line covers: pixel index, distance² (pixels²) to the nearest
    /// segment, and the arc length (pixels) of the nearest point on it.
    hits: Vec<(u32, f32, f32)>,
}

/// Paints the polyline `pts` as a line `width` pixels wide in `rgb` (0–255 per channel)
/// with opacity `alpha`, fading in from transparent at its first point when `fade` (by arc
/// length), onto an opaque pixmap.
///
/// Each pixel is painted once, by its nearest segment (the earlier one on a tie), so a
/// translucent line has no darker beads at its joints or where it crosses itself — as a
/// stroke fills its outline once. Every segment records its distance to the pixels in
/// its own tight span; the blend then visits each covered pixel once.
pub(crate) fn polyline(
    band: &mut Band<'_>,
    pts: &[(f32, f32)],
    scratch: &mut LineScratch,
    width: f32,
    rgb: [f32; 3],
    alpha: f32,
    fade: bool,
) {
    let n = pts.len();
    if n < 2 {
        return;
    }
    let LineScratch {
        lengths,
        slot,
        hits,
    } = scratch;
    lengths.clear();
    let mut acc = 0.0f32;
    lengths.push(0.0);
    for i in 1..n {
        acc += (pts[i].0 - pts[i - 1].0).hypot(pts[i].1 - pts[i - 1].1);
        lengths.push(acc);
    }
    let total = acc.max(1e-3);
    let hw = 0.5 * width;
    let reach = hw + 0.5;
    let reach2 = reach * reach;
    let (w, h) = (band.width() as i32, band.height() as i32);
    let (band_top, band_end) = band.rows();
    // Pixel indices are relative to the band's first row.
    slot.resize(w as usize * (band_end - band_top) as usize, 0);
    hits.clear();
    // Pixel centres x + 0.5 within `reach` of the interval lo–hi: columns or rows
    // [first, end), clipped to [0, size).
    let centres = |lo: f32, hi: f32, size: i32| {
        let first = ceil_i32(lo - reach - 0.5).max(0);
        let end = floor_i32(hi + reach - 0.5).saturating_add(1).min(size);
        (first, end)
    };
    for i in 0..n - 1 {
        let (a, b) = (pts[i], pts[i + 1]);
        let (y0, y1) = centres(a.1.min(b.1), a.1.max(b.1), h);
        let (y0, y1) = band.clip_rows(y0, y1);
        if y0 >= y1 {
            continue;
        }
        let (x0, x1) = centres(a.0.min(b.0), a.0.max(b.0), w);
        let (bx, by) = (b.0 - a.0, b.1 - a.1);
        let bb = bx * bx + by * by;
        let inv_bb = if bb > 1e-9 { 1.0 / bb } else { 0.0 };
        // Most steps are a few pixels long, so their bounding box is about as tight as
        // the rows' exact spans and much cheaper to find; long diagonal ones use the spans.
        let long = bx.abs().min(by.abs()) > 4.0 * reach;
        let stadium = long.then(|| Stadium::new(a, b, reach));
        let (arc0, seg_len) = (lengths[i], lengths[i + 1] - lengths[i]);
        for y in y0..y1 {
            let yc = y as f32 + 0.5;
            let (xs, xe) = match &stadium {
                // Only the part of the row near the segment.
                Some(st) => match st.columns(yc, w) {
                    Some(span) => span,
                    None => continue,
                },
                None => (x0, x1),
            };
            let qy = yc - a.1;
            let row = (y as usize - band_top as usize) * w as usize;
            // Distances of LANES pixels at a time, branch-free so they vectorise; then
            // only the pixels within reach are looked at one by one.
            let mut x = xs;
            while x < xe {
                let mut d2 = [0f32; LANES];
                let mut t = [0f32; LANES];
                for j in 0..LANES {
                    let qx = x as f32 + LANE_OFFSETS[j] + 0.5 - a.0;
                    t[j] = ((qx * bx + qy * by) * inv_bb).clamp(0.0, 1.0);
                    let (dx, dy) = (qx - bx * t[j], qy - by * t[j]);
                    d2[j] = dx * dx + dy * dy;
                }
                for j in 0..LANES.min((xe - x) as usize) {
                    if d2[j] >= reach2 {
                        continue;
                    }
                    let p = row + x as usize + j;
                    let arc = arc0 + seg_len * t[j];
                    match slot[p] {
                        0 => {
                            hits.push((p as u32, d2[j], arc));
                            slot[p] = hits.len() as u32;
                        }
                        k => {
                            let hit = &mut hits[k as usize - 1];
                            if d2[j] < hit.1 {
                                (hit.1, hit.2) = (d2[j], arc);
                            }
                        }
                    }
                }
                x += LANES as i32;
            }
        }
    }
    let data = band.data_mut();
    for &(p, d2, arc) in hits.iter() {
        slot[p as usize] = 0;
        let cov = (reach - d2.sqrt()).min(1.0);
        if cov <= 0.0 {
            continue;
        }
        let mut k = alpha * cov;
        if fade {
            k *= arc / total;
        }
        let j = p as usize * 4;
        for (d, src) in data[j..j + 4].iter_mut().zip(rgb) {
            let dst = f32::from(*d);
            *d = (dst + (src - dst) * k + 0.5) as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift), so the test needs no dependency.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    fn dist(p: (f32, f32), a: (f32, f32), b: (f32, f32)) -> f32 {
        let (bx, by) = (b.0 - a.0, b.1 - a.1);
        let bb = bx * bx + by * by;
        let t = if bb > 0.0 {
            (((p.0 - a.0) * bx + (p.1 - a.1) * by) / bb).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p.0 - a.0 - bx * t).hypot(p.1 - a.1 - by * t)
    }

    #[test]
    fn packed_blend_is_the_channel_blend_on_every_channel() {
        for c in 0..=255u16 {
            for d in 0..=255u8 {
                for s in (0..=255u16).step_by(3) {
                    let want = mix(d, s, c);
                    // The same channel in each of the four places, the others varied.
                    let dst = u32::from_le_bytes([d, 255 - d, d / 2, 255]);
                    let src = u32::from_le_bytes([s as u8, 255 - s as u8, (s / 3) as u8, 255]);
                    let got = mix_px(dst, src, u32::from(c)).to_le_bytes();
                    assert_eq!(got[0], want, "d {d} s {s} c {c}");
                    assert_eq!(got[1], mix(255 - d, 255 - s, c));
                    assert_eq!(got[2], mix(d / 2, s / 3, c));
                    assert_eq!(got[3], 255);
                }
            }
        }
    }

    /// A capsule's end points (x, y, radius; pixels) and shading.
    type TestCapsule = ((f32, f32, f32), (f32, f32, f32), Shade);

    /// Paints `caps` in order with every pixel of each (no occlusion).
    fn paint_all(band: &mut Band<'_>, caps: &[TestCapsule]) {
        for (a, b, s) in caps {
            fill(band, *a, *b, s);
        }
    }

    #[test]
    fn occluded_capsule_pixels_skipped_give_the_same_bytes_as_painting_everything() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let (w, h) = (96u32, 80u32);
        for case in 0..300 {
            let n = 2 + case % 12;
            let caps: Vec<_> = (0..n)
                .map(|k| {
                    let (r, r2) = (0.3 + rng.next() * 14.0, 0.3 + rng.next() * 14.0);
                    let mut pt = |r: f32| (rng.next() * 120.0 - 12.0, rng.next() * 100.0 - 10.0, r);
                    let a = pt(r);
                    // Tapered, uniform and degenerate (a = b) capsules.
                    let b = match k % 3 {
                        0 => pt(r2),
                        1 => pt(r),
                        _ => a,
                    };
                    let lit = [rng.next() * 255.0, rng.next() * 255.0, rng.next() * 255.0];
                    let dark = lit.map(|v| v * rng.next());
                    let angle = rng.next() * std::f32::consts::TAU;
                    let shade = Shade {
                        lit,
                        dark,
                        light: (angle.cos(), angle.sin()),
                    };
                    (a, b, shade)
                })
                .collect();
            // Bands of several heights and positions, over a noisy background.
            let (y0, rows) = [(0, h), (16, 32), (57, 23)][case % 3];
            let background: Vec<u8> = (0..(w * rows * 4) as usize)
                .map(|i| {
                    if i % 4 == 3 {
                        255
                    } else {
                        (rng.next() * 255.0) as u8
                    }
                })
                .collect();
            let mut want = background.clone();
            let mut got = background;
            paint_all(&mut Band::new(&mut want, w, h, y0).expect("band"), &caps);
            let mut band = Band::new(&mut got, w, h, y0).expect("band");
            let mut plan = CapsulePlan::default();
            plan.plan(&band, caps.iter().map(|(a, b, s)| (*a, *b, s)), caps.len());
            for i in 0..caps.len() {
                plan.paint(&mut band, i);
            }
            assert!(want == got, "case {case}: planned painting differs");
        }
    }

    #[test]
    fn interval_cover_merges_and_subtracts() {
        let mut cover = Vec::new();
        for (s, e) in [(10, 20), (30, 40), (20, 25), (50, 60), (5, 8), (24, 31)] {
            insert(&mut cover, s, e);
        }
        assert_eq!(cover, vec![(5, 8), (10, 40), (50, 60)]);
        let mut out = Vec::new();
        subtract(0, 70, &cover, &mut out);
        assert_eq!(out, vec![(0, 5), (8, 10), (40, 50), (60, 70)]);
        out.clear();
        subtract(12, 38, &cover, &mut out);
        assert!(out.is_empty());
        subtract(6, 12, &cover, &mut out);
        assert_eq!(out, vec![(8, 10)]);
    }

    #[test]
    fn stadium_columns_hold_every_pixel_within_reach_and_little_else() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let w = 64;
        for case in 0..4000 {
            let mut pt = || (rng.next() * 80.0 - 8.0, rng.next() * 80.0 - 8.0);
            let a = pt();
            // Horizontal, vertical, degenerate and slanted segments.
            let b = match case % 4 {
                0 => (pt().0, a.1),
                1 => (a.0, pt().1),
                2 => a,
                _ => pt(),
            };
            let reach = 0.5 + rng.next() * 12.0;
            let st = Stadium::new(a, b, reach);
            for y in 0..w {
                let yc = y as f32 + 0.5;
                let cols = st.columns(yc, w);
                for x in 0..w {
                    let d = dist((x as f32 + 0.5, yc), a, b);
                    let inside = cols.is_some_and(|(xs, xe)| (xs..xe).contains(&x));
                    assert!(
                        inside || d >= reach - 1e-3,
                        "case {case}: pixel ({x}, {y}) at {d} of a {reach} reach is outside {cols:?}"
                    );
                    assert!(
                        !inside || d <= reach + 0.05,
                        "case {case}: pixel ({x}, {y}) at {d} of a {reach} reach is in {cols:?}"
                    );
                }
            }
        }
    }
}
