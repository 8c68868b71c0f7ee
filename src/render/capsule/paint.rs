//! Painting capsules: a limb's shaded fill and the polyline, both straight from their
//! distance fields.
//!
//! A [`Capsule`] is one limb prepared for one band: its per-shape constants worked out
//! once, then painted row by row, each row's visible columns as the occlusion plan
//! ([`super::plan`]) hands them — core pixels take their shade, rim pixels are blended by
//! their coverage. [`polyline`] paints a trail as a line of its own width, each pixel once
//! by its nearest segment.

use super::geometry::{ceil_i32, floor_i32, RowSpan, Stadium};
use crate::render::band::Band;
use crate::render::pixel::{load_px, mix_px, round_byte, unit_byte};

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

/// Pixels evaluated together on a capsule's rim, where each needs its distance. Rims are a
/// pixel or two wide, so narrower chunks than the core's waste fewer lanes.
const RIM_LANES: usize = 4;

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
        // little-endian pixel. Alpha 255: the band stays opaque, and the blend treats all
        // four bytes of a pixel alike. Computed per lane rather than looked up in a table:
        // the arithmetic vectorises (one multiply-add and a rounding per channel), while a
        // table lookup is eight scalar loads and lane extractions per chunk (and every limb
        // has its own colours: the shade follows its depth).
        let step = [0, 1, 2].map(|ch| s.dark[ch] - s.lit[ch]);
        let shade = |k: f32| -> u32 {
            let ch = |ch: usize| u32::from(round_byte(s.lit[ch] + step[ch] * k));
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
            let ch = |ch: usize| u32::from(round_byte(base[ch] - slope[ch] * ql));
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
                    let dst = load_px(d);
                    d.copy_from_slice(&mix_px(dst, s, c).to_le_bytes());
                }
                x += RIM_LANES;
            }
            for x in x..to {
                let (cov, k) = field(x as f32 + 0.5 - a.0, py);
                let c = u32::from(unit_byte(cov));
                let d = &mut row[x * 4..x * 4 + 4];
                let dst = load_px(d);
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
/// band, every pixel of it (no occlusion: see [`CapsulePlan`](super::plan::CapsulePlan)).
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

/// Reusable buffers for [`polyline`]; all empty (every `slot` 0) between calls.
#[derive(Debug, Default)]
pub(crate) struct LineScratch {
    /// Arc length at each point of the line, pixels.
    lengths: Vec<f32>,
    /// Per pixel of the band (row-major, from its first row): 1 + the index in `hits` of
    /// its nearest segment so far, 0 when no segment has reached it. Entries are reset as `hits` is drained, so the
    /// buffer is cleared in time proportional to the line, not to the band.
    slot: Vec<u32>,
    /// The pixels the line covers: pixel index (in the band), distance² (pixels²) to the nearest
    /// segment, and the arc length (pixels) of the nearest point on it.
    hits: Vec<(u32, f32, f32)>,
}

/// Paints the polyline `pts` as a line `width` pixels wide in `rgb` (0–255 per channel)
/// with opacity `alpha`, fading in from transparent at its first point when `fade` (by arc
/// length), onto the opaque pixels of `band` (clipped to its rows).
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
    if n == 2 && !fade {
        // One segment (a grid line) is every pixel's nearest: no record of hits needed.
        return segment(band, pts[0], pts[1], reach, rgb, alpha);
    }
    let (w, h) = (band.width() as i32, band.height() as i32);
    let (band_top, band_end) = band.rows();
    // Pixel indices are relative to the band's first row.
    slot.resize(w as usize * (band_end - band_top) as usize, 0);
    hits.clear();
    let data = band.data_mut();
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
        let (y0, y1) = (
            y0.clamp(band_top as i32, band_end as i32),
            y1.clamp(band_top as i32, band_end as i32),
        );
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
    for &(p, d2, arc) in hits.iter() {
        slot[p as usize] = 0;
        let fade = fade.then(|| arc / total);
        blend_line(data, p as usize, d2, reach, alpha, fade, rgb);
    }
}

/// Paints the one segment a–b (pixels) as [`polyline`] paints a line of two points
/// without a fade, to the same bytes: each pixel centre within `reach` of the segment is
/// blended once by its distance, computed by the same expression. Only the pixels near
/// the segment are visited — on each row the columns within `reach` of the infinite line
/// (grown by a rounding margin) — instead of a chunk of lanes per row and an exact stadium
/// span, which made a perspective grid of ~50 long thin lines cost more than the figure.
fn segment(
    band: &mut Band<'_>,
    a: (f32, f32),
    b: (f32, f32),
    reach: f32,
    rgb: [f32; 3],
    alpha: f32,
) {
    let reach2 = reach * reach;
    let (w, h) = (band.width() as i32, band.height() as i32);
    let (band_top, band_end) = band.rows();
    let centres = |lo: f32, hi: f32, size: i32| {
        let first = ceil_i32(lo - reach - 0.5).max(0);
        let end = floor_i32(hi + reach - 0.5).saturating_add(1).min(size);
        (first, end)
    };
    let (y0, y1) = centres(a.1.min(b.1), a.1.max(b.1), h);
    let (y0, y1) = (
        y0.clamp(band_top as i32, band_end as i32),
        y1.clamp(band_top as i32, band_end as i32),
    );
    if y0 >= y1 {
        return;
    }
    let (x0, x1) = centres(a.0.min(b.0), a.0.max(b.0), w);
    let (bx, by) = (b.0 - a.0, b.1 - a.1);
    let bb = bx * bx + by * by;
    let inv_bb = if bb > 1e-9 { 1.0 / bb } else { 0.0 };
    let len = bb.sqrt();
    // A centre within `reach` of the segment is within `reach` of its line: on the row at
    // yc, within `half` of the line's x there. Rows of a (nearly) horizontal segment take
    // the box's columns.
    const MARGIN: f32 = 0.01;
    let slanted = by.abs() > 1e-6 * len;
    let (dxdy, half) = if slanted {
        (bx / by, reach * len / by.abs() + MARGIN)
    } else {
        (0.0, 0.0)
    };
    let data = band.data_mut();
    for y in y0..y1 {
        let yc = y as f32 + 0.5;
        let qy = yc - a.1;
        let (xs, xe) = if slanted {
            let xl = a.0 + dxdy * qy;
            (
                ceil_i32(xl - half - 0.5).max(x0),
                floor_i32(xl + half - 0.5).saturating_add(1).min(x1),
            )
        } else {
            (x0, x1)
        };
        let row = (y - band_top as i32) as usize * w as usize;
        for x in xs..xe {
            let qx = x as f32 + 0.5 - a.0;
            let t = ((qx * bx + qy * by) * inv_bb).clamp(0.0, 1.0);
            let (dx, dy) = (qx - bx * t, qy - by * t);
            let d2 = dx * dx + dy * dy;
            if d2 < reach2 {
                blend_line(data, row + x as usize, d2, reach, alpha, None, rgb);
            }
        }
    }
}

/// Blends pixel `p` of `data` (an index in pixels), at distance² `d2` from a line whose
/// coverage ramp ends `reach` from its axis, towards `rgb` by `alpha` × its coverage (×
/// `fade` when given).
#[inline(always)]
fn blend_line(
    data: &mut [u8],
    p: usize,
    d2: f32,
    reach: f32,
    alpha: f32,
    fade: Option<f32>,
    rgb: [f32; 3],
) {
    let cov = (reach - d2.sqrt()).min(1.0);
    if cov <= 0.0 {
        return;
    }
    let mut k = alpha * cov;
    if let Some(f) = fade {
        k *= f;
    }
    let j = p * 4;
    for (d, src) in data[j..j + 4].iter_mut().zip(rgb) {
        let dst = f32::from(*d);
        // In 0.5..=255.5 (`alpha`, coverage and fade are at most 1), where truncation
        // through i32 is the saturating cast's result without its range checks.
        *d = (dst + (src - dst) * k + 0.5) as i32 as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pixel of the band, with the segment's distance expression and blend: what
    /// [`segment`] must give while visiting only the pixels near the line.
    fn reference(band: &mut Band<'_>, a: (f32, f32), b: (f32, f32), reach: f32, alpha: f32) {
        let rgb = [20.0, 90.0, 200.0];
        let (w, (top, end)) = (band.width() as usize, band.rows());
        let (bx, by) = (b.0 - a.0, b.1 - a.1);
        let bb = bx * bx + by * by;
        let inv_bb = if bb > 1e-9 { 1.0 / bb } else { 0.0 };
        let data = band.data_mut();
        for y in top..end {
            let qy = y as f32 + 0.5 - a.1;
            for x in 0..w {
                let qx = x as f32 + 0.5 - a.0;
                let t = ((qx * bx + qy * by) * inv_bb).clamp(0.0, 1.0);
                let (dx, dy) = (qx - bx * t, qy - by * t);
                let d2 = dx * dx + dy * dy;
                if d2 < reach * reach {
                    let p = (y - top) as usize * w + x;
                    blend_line(data, p, d2, reach, alpha, None, rgb);
                }
            }
        }
    }

    #[test]
    fn a_segment_paints_exactly_the_pixels_every_pixel_would_give() {
        // Segments at every angle (horizontal, vertical, nearly each, steep and shallow
        // diagonals), partly outside the image, one a point, in two bands of one image.
        let (w, h) = (96u32, 80u32);
        let mut segs = vec![
            ((3.2, 10.5), (90.7, 10.5)),
            ((40.5, -5.0), (40.5, 85.0)),
            ((2.0, 30.0), (94.0, 30.4)),
            ((50.0, 2.0), (50.3, 78.0)),
            ((48.0, 40.0), (48.0, 40.0)),
            ((-20.0, 90.0), (120.0, -15.0)),
        ];
        for k in 0..24 {
            let ang = k as f32 * 0.2618 + 0.05;
            let (c, s) = (ang.cos(), ang.sin());
            segs.push((
                (47.3 - 45.0 * c, 39.1 - 45.0 * s),
                (47.3 + 30.0 * c, 39.1 + 30.0 * s),
            ));
        }
        for &(a, b) in &segs {
            for (reach, alpha) in [(1.0, 1.0), (1.25, 0.4), (2.3, 0.8)] {
                for (y0, rows) in [(0u32, 64u32), (64, 16)] {
                    let mut got = vec![200u8; (w * rows * 4) as usize];
                    let mut want = got.clone();
                    let Some(mut band) = Band::new(&mut got, w, h, y0) else {
                        panic!("band");
                    };
                    segment(&mut band, a, b, reach, [20.0, 90.0, 200.0], alpha);
                    let Some(mut band) = Band::new(&mut want, w, h, y0) else {
                        panic!("band");
                    };
                    reference(&mut band, a, b, reach, alpha);
                    assert!(
                        got == want,
                        "segment {a:?}–{b:?}, reach {reach}, rows from {y0}"
                    );
                }
            }
        }
    }
}
