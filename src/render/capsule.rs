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

use tiny_skia::Pixmap;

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

/// The part of the image row whose pixel centres lie at height `yc` (pixels) and within
/// `reach` of the segment a–b: an interval `(lo, hi)` of x (pixels), as the row crosses a
/// convex stadium — the hull of the two end discs and the straight part. `None` when the
/// row misses it. Exact up to rounding; callers widen it by a pixel.
pub(crate) fn row_span(yc: f32, a: (f32, f32), b: (f32, f32), reach: f32) -> Option<(f32, f32)> {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for c in [a, b] {
        let dy = yc - c.1;
        let h2 = reach * reach - dy * dy;
        if h2 > 0.0 {
            let h = h2.sqrt();
            lo = lo.min(c.0 - h);
            hi = hi.max(c.0 + h);
        }
    }
    let (bx, by) = (b.0 - a.0, b.1 - a.1);
    let bb = bx * bx + by * by;
    let len = bb.sqrt();
    let py = yc - a.1;
    if len > 1e-6 && by.abs() > 1e-6 * len {
        // The straight part: the row is within `reach` of the bone's line over
        // `xc ± reach · len / |by|` around the crossing `xc`, and projects inside the
        // segment (0 ≤ t ≤ 1) between the x of t = 0 and of t = 1.
        let xc = a.0 + bx / by * py;
        let half = reach * len / by.abs();
        let (mut s0, mut s1) = (xc - half, xc + half);
        if bx.abs() > 1e-6 * len {
            let xt0 = a.0 - py * by / bx;
            let xt1 = a.0 + (bb - py * by) / bx;
            s0 = s0.max(xt0.min(xt1));
            s1 = s1.min(xt0.max(xt1));
        } else if !(0.0..=bb).contains(&(py * by)) {
            s1 = s0;
        }
        if s0 < s1 {
            lo = lo.min(s0);
            hi = hi.max(s1);
        }
    } else if len > 1e-6 && py.abs() < reach {
        // A horizontal bone: its straight part spans the row between the end points.
        lo = lo.min(a.0.min(b.0));
        hi = hi.max(a.0.max(b.0));
    }
    (lo < hi).then_some((lo, hi))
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

/// Pixel columns `[xs, xe)` of the row at `yc` whose centres may be within `reach` of a–b,
/// clipped to `[0, w)`. The margin of 0.01 px covers rounding in [`row_span`]: the
/// distance field changes by at most the distance moved, so a centre the span misses by
/// rounding is within 10⁻⁴ px of the edge and gets no visible coverage.
pub(crate) fn row_columns(
    yc: f32,
    a: (f32, f32),
    b: (f32, f32),
    reach: f32,
    w: i32,
) -> Option<(i32, i32)> {
    let (lo, hi) = row_span(yc, a, b, reach)?;
    // Pixel x has its centre at x + 0.5: columns with lo < x + 0.5 < hi.
    const MARGIN: f32 = 0.01;
    let xs = ceil_i32(lo - 0.5 - MARGIN).max(0);
    let xe = floor_i32(hi - 0.5 + MARGIN).saturating_add(1).min(w);
    (xs < xe).then_some((xs, xe))
}

/// Paints the capsule a–b (x, y, radius; pixels) source-over onto an opaque pixmap.
pub(crate) fn fill(pixmap: &mut Pixmap, a: (f32, f32, f32), b: (f32, f32, f32), s: &Shade) {
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let rmax = a.2.max(b.2);
    let y0 = ((a.1.min(b.1) - rmax - 1.0).floor() as i32).max(0);
    let y1 = ((a.1.max(b.1) + rmax + 1.0).ceil() as i32).min(h);
    if y0 >= y1 || a.0.max(b.0) + rmax + 1.0 < 0.0 || a.0.min(b.0) - rmax - 1.0 > w as f32 {
        return;
    }
    let (bx, by) = (b.0 - a.0, b.1 - a.1);
    let bb = bx * bx + by * by;
    let inv_bb = if bb > 1e-9 { 1.0 / bb } else { 0.0 };
    let dr = b.2 - a.2;
    let stride = pixmap.width() as usize * 4;
    let data = pixmap.data_mut();
    // The gradient from the lit to the dark edge quantised to 1/255 of the shade (the
    // step is at most 0.4 of a level for the figure's stops), as a packed little-endian
    // pixel. Alpha 255: the pixmap stays opaque, and the blend treats all four bytes of a
    // pixel alike. Computed per lane rather than looked up in a 256-entry table: the
    // arithmetic vectorises, while a table lookup is eight scalar loads and lane
    // extractions per chunk; it is the same expression, so the same bytes as the table.
    let shade = |i: u16| -> u32 {
        let k = f32::from(i) / 255.0;
        let ch = |ch: usize| u32::from(byte(s.lit[ch] + (s.dark[ch] - s.lit[ch]) * k));
        ch(0) | ch(1) << 8 | ch(2) << 16 | 0xff << 24
    };
    // Coverage and shade of the pixel whose centre is `px` right of a (pixels), on the row
    // `py` below a: the distance to the axis gives a one-pixel ramp across the edge, the
    // offset from the axis towards the light the shade (−1 dark edge … 1 lit edge).
    let field = |px: f32, py: f32| -> (f32, f32) {
        let t = ((px * bx + py * by) * inv_bb).clamp(0.0, 1.0);
        let (qx, qy) = (px - bx * t, py - by * t);
        let r = a.2 + dr * t;
        let d = (qx * qx + qy * qy).sqrt();
        let cov = (r + 0.5 - d).clamp(0.0, 1.0);
        let u = ((qx * s.light.0 + qy * s.light.1) / r.max(0.5)).clamp(-1.0, 1.0);
        (cov, 0.5 - 0.5 * u)
    };
    // Coverage rounded to a byte, then blended in integers: 16-bit lanes vectorise twice
    // as wide as `f32` ones. With the shade's quantisation the result is within a level of the
    // exact `f32` blend inside the limb, and within two on a few rim pixels.
    let blend = |px: &mut [u8], cov: f32, k: f32| {
        let (c, src) = (unit_byte(cov), shade(unit_byte(k)).to_le_bytes());
        for (d, src) in px.iter_mut().zip(src) {
            *d = mix(*d, u16::from(src), c);
        }
    };
    for y in y0..y1 {
        let yc = y as f32 + 0.5;
        let Some((xs, xe)) = row_columns(yc, (a.0, a.1), (b.0, b.1), rmax + 0.5, w) else {
            continue;
        };
        let py = yc - a.1;
        let row = &mut data[y as usize * stride..(y as usize + 1) * stride];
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
                src[j] = shade(unit_byte(k[j]));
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
    pixmap: &mut Pixmap,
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
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    slot.resize(w as usize * h as usize, 0);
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
        let (x0, x1) = centres(a.0.min(b.0), a.0.max(b.0), w);
        let (bx, by) = (b.0 - a.0, b.1 - a.1);
        let bb = bx * bx + by * by;
        let inv_bb = if bb > 1e-9 { 1.0 / bb } else { 0.0 };
        // Most steps are a few pixels long, so their bounding box is about as tight as
        // the rows' exact spans and much cheaper to find; long diagonal ones use the spans.
        let long = bx.abs().min(by.abs()) > 4.0 * reach;
        let (arc0, seg_len) = (lengths[i], lengths[i + 1] - lengths[i]);
        for y in y0..y1 {
            let yc = y as f32 + 0.5;
            let (xs, xe) = if long {
                // Only the part of the row near the segment.
                match row_columns(yc, a, b, reach, w) {
                    Some(span) => span,
                    None => continue,
                }
            } else {
                (x0, x1)
            };
            let qy = yc - a.1;
            let row = y as usize * w as usize;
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
    let data = pixmap.data_mut();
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
