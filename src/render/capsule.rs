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

/// Paints the capsule a–b (x, y, radius; pixels) source-over onto an opaque pixmap.
pub(crate) fn fill(band: &mut Band<'_>, a: (f32, f32, f32), b: (f32, f32, f32), s: &Shade) {
    // Orthographic views give every limb one radius: its field divides by a constant, and a
    // multiplication by the reciprocal is several times cheaper per lane than a division
    // (the field is most of a frame's raster time).
    if a.2 == b.2 {
        fill_impl::<false>(band, a, b, s)
    } else {
        fill_impl::<true>(band, a, b, s)
    }
}

/// [`fill`], for a tapered capsule (`TAPER`: the radii at a and b differ) or not.
fn fill_impl<const TAPER: bool>(
    band: &mut Band<'_>,
    a: (f32, f32, f32),
    b: (f32, f32, f32),
    s: &Shade,
) {
    let (w, h) = (band.width() as i32, band.height() as i32);
    let rmax = a.2.max(b.2);
    let y0 = ((a.1.min(b.1) - rmax - 1.0).floor() as i32).max(0);
    let y1 = ((a.1.max(b.1) + rmax + 1.0).ceil() as i32).min(h);
    let (y0, y1) = band.clip_rows(y0, y1);
    if y0 >= y1 || a.0.max(b.0) + rmax + 1.0 < 0.0 || a.0.min(b.0) - rmax - 1.0 > w as f32 {
        return;
    }
    let (bx, by) = (b.0 - a.0, b.1 - a.1);
    let bb = bx * bx + by * by;
    let inv_bb = if bb > 1e-9 { 1.0 / bb } else { 0.0 };
    let dr = b.2 - a.2;
    let inv_r = 1.0 / a.2.max(0.5);
    // The gradient from the lit (k = 0) to the dark edge (k = 1) as a packed little-endian
    // pixel. Alpha 255: the pixmap stays opaque, and the blend treats all four bytes of a
    // pixel alike. Computed per lane rather than looked up in a table: the arithmetic
    // vectorises (one multiply-add and a rounding per channel), while a table lookup is
    // eight scalar loads and lane extractions per chunk.
    let step = [0, 1, 2].map(|ch| s.dark[ch] - s.lit[ch]);
    let shade = |k: f32| -> u32 {
        let ch = |ch: usize| u32::from(byte(s.lit[ch] + step[ch] * k));
        ch(0) | ch(1) << 8 | ch(2) << 16 | 0xff << 24
    };
    // Coverage and shade of the pixel whose centre is `px` right of a (pixels), on the row
    // `py` below a: the distance to the axis gives a one-pixel ramp across the edge, the
    // offset from the axis towards the light the shade (−1 dark edge … 1 lit edge).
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
    // Coverage rounded to a byte, then blended in integers: 16-bit lanes vectorise twice
    // as wide as `f32` ones. The result is the exact `f32` blend inside the limb, and within
    // a level of it on the rim.
    let blend = |px: &mut [u8], cov: f32, k: f32| {
        let (c, src) = (unit_byte(cov), shade(k).to_le_bytes());
        for (d, src) in px.iter_mut().zip(src) {
            *d = mix(*d, u16::from(src), c);
        }
    };
    let stadium = Stadium::new((a.0, a.1), (b.0, b.1), rmax + 0.5);
    for y in y0..y1 {
        let yc = y as f32 + 0.5;
        let Some((xs, xe)) = stadium.columns(yc, w) else {
            continue;
        };
        let py = yc - a.1;
        let row = band.row_mut(y as usize);
        let mut x = xs as usize;
        while x < xe as usize {
            let Some(chunk) = row
                .get_mut(x * 4..(x + LANES) * 4)
                .and_then(|c| <&mut [u8; LANES * 4]>::try_from(c).ok())
            else {
                // Fewer than LANES pixels left before the image edge.
                for xi in x..xe as usize {
                    let (cov, k) = field(xi as f32 + 0.5 - a.0, py);
                    blend(&mut row[xi * 4..xi * 4 + 4], cov, k);
                }
                break;
            };
            let mut cov = [0f32; LANES];
            let mut k = [0f32; LANES];
            let xf = x as f32;
            for j in 0..LANES {
                (cov[j], k[j]) = field(xf + LANE_OFFSETS[j] + 0.5 - a.0, py);
            }
            let mut cb = [0u32; LANES];
            let mut src = [0u32; LANES];
            for j in 0..LANES {
                cb[j] = u32::from(unit_byte(cov[j]));
                src[j] = shade(k[j]);
            }
            if cb == [255; LANES] {
                // Inside the limb (most of its pixels): the colour replaces what was there.
                for (d, s) in chunk.chunks_exact_mut(4).zip(src) {
                    d.copy_from_slice(&s.to_le_bytes());
                }
            } else {
                // Whole pixels as `u32` lanes: the coverage needs no spreading over the
                // four channels, which the byte-wise blend did through the stack.
                for (d, (s, c)) in chunk.chunks_exact_mut(4).zip(src.into_iter().zip(cb)) {
                    let dst = u32::from_le_bytes([d[0], d[1], d[2], d[3]]);
                    d.copy_from_slice(&mix_px(dst, s, c).to_le_bytes());
                }
            }
            x += LANES;
        }
    }
}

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
/// exact shift identity for 0 ≤ x ≤ 255², so in `u16` lanes.
#[inline(always)]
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
