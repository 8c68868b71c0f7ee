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

/// Paints the capsule a–b (x, y, radius; pixels) source-over onto an opaque pixmap.
pub(crate) fn fill(pixmap: &mut Pixmap, a: (f32, f32, f32), b: (f32, f32, f32), s: &Shade) {
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let rmax = a.2.max(b.2);
    let x0 = ((a.0.min(b.0) - rmax - 1.0).floor() as i32).max(0);
    let x1 = ((a.0.max(b.0) + rmax + 1.0).ceil() as i32).min(w);
    let y0 = ((a.1.min(b.1) - rmax - 1.0).floor() as i32).max(0);
    let y1 = ((a.1.max(b.1) + rmax + 1.0).ceil() as i32).min(h);
    if x0 >= x1 || y0 >= y1 {
        return;
    }
    let (bx, by) = (b.0 - a.0, b.1 - a.1);
    let bb = bx * bx + by * by;
    let inv_bb = if bb > 1e-9 { 1.0 / bb } else { 0.0 };
    let dr = b.2 - a.2;
    let stride = pixmap.width() as usize * 4;
    let data = pixmap.data_mut();
    // Rows cross the band of half-width rmax + 1 around the bone's line over this many
    // pixels either side of the line: scan only that part of the box (a diagonal limb
    // fills about half its bounding box).
    let len = bb.sqrt();
    let band = if by.abs() > 1e-3 * len.max(1e-3) {
        Some(((rmax + 1.5) * len / by.abs(), bx / by))
    } else {
        None
    };
    for y in y0..y1 {
        let py = y as f32 + 0.5 - a.1;
        let row = &mut data[y as usize * stride..(y as usize + 1) * stride];
        let (xs, xe) = match band {
            Some((half, slope)) => {
                let xc = a.0 + slope * py;
                (
                    ((xc - half).floor() as i32).max(x0),
                    ((xc + half).ceil() as i32 + 1).min(x1),
                )
            }
            None => (x0, x1),
        };
        for x in xs..xe {
            let px = x as f32 + 0.5 - a.0;
            let t = ((px * bx + py * by) * inv_bb).clamp(0.0, 1.0);
            let (qx, qy) = (px - bx * t, py - by * t);
            let r = a.2 + dr * t;
            let d2 = qx * qx + qy * qy;
            let rr = r + 0.5;
            if d2 >= rr * rr {
                continue;
            }
            let d = d2.sqrt();
            let cov = (r + 0.5 - d).min(1.0);
            if cov <= 0.0 {
                continue;
            }
            // Offset towards the light, −1 (dark edge) … 1 (lit edge).
            let u = ((qx * s.light.0 + qy * s.light.1) / r.max(0.5)).clamp(-1.0, 1.0);
            let k = 0.5 - 0.5 * u;
            let i = x as usize * 4;
            let px_ = &mut row[i..i + 4];
            for ((d, lit), dark) in px_.iter_mut().zip(s.lit).zip(s.dark) {
                let src = lit + (dark - lit) * k;
                let dst = f32::from(*d);
                *d = (dst + (src - dst) * cov + 0.5) as u8;
            }
            // The pixmap is opaque; alpha stays 255.
        }
    }
}

/// Distance² from `p` to segment `a + t·(b − a)`, and `t`.
#[inline]
fn seg_dist2(px: f32, py: f32, a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    let (bx, by) = (b.0 - a.0, b.1 - a.1);
    let (qx, qy) = (px - a.0, py - a.1);
    let bb = bx * bx + by * by;
    let t = if bb > 1e-9 {
        ((qx * bx + qy * by) / bb).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (dx, dy) = (qx - bx * t, qy - by * t);
    (dx * dx + dy * dy, t)
}

/// Paints the polyline `pts` as a line `width` pixels wide in `rgb` with opacity `alpha`,
/// fading in from transparent at its first point when `fade` (by arc length).
///
/// Each pixel is painted once, by the nearest of the segment and its two neighbours, so a
/// translucent line has no darker beads at its joints. `lengths` is scratch.
pub(crate) fn polyline(
    pixmap: &mut Pixmap,
    pts: &[(f32, f32)],
    lengths: &mut Vec<f32>,
    width: f32,
    rgb: [f32; 3],
    alpha: f32,
    fade: bool,
) {
    let n = pts.len();
    if n < 2 {
        return;
    }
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
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let stride = pixmap.width() as usize * 4;
    let data = pixmap.data_mut();
    for i in 0..n - 1 {
        let (a, b) = (pts[i], pts[i + 1]);
        let x0 = ((a.0.min(b.0) - reach - 1.0).floor() as i32).max(0);
        let x1 = ((a.0.max(b.0) + reach + 1.0).ceil() as i32).min(w);
        let y0 = ((a.1.min(b.1) - reach - 1.0).floor() as i32).max(0);
        let y1 = ((a.1.max(b.1) + reach + 1.0).ceil() as i32).min(h);
        let seg_len = lengths[i + 1] - lengths[i];
        for y in y0..y1 {
            let py = y as f32 + 0.5;
            for x in x0..x1 {
                let px = x as f32 + 0.5;
                let (d2, t) = seg_dist2(px, py, a, b);
                if d2 >= reach * reach {
                    continue;
                }
                // The previous segment owns ties; the next one owns pixels nearer to it.
                if i > 0 && seg_dist2(px, py, pts[i - 1], a).0 <= d2 {
                    continue;
                }
                if i + 2 < n && seg_dist2(px, py, b, pts[i + 2]).0 < d2 {
                    continue;
                }
                let cov = (reach - d2.sqrt()).min(1.0);
                if cov <= 0.0 {
                    continue;
                }
                let mut k = alpha * cov;
                if fade {
                    k *= (lengths[i] + seg_len * t) / total;
                }
                let j = y as usize * stride + x as usize * 4;
                let p = &mut data[j..j + 4];
                for (d, src) in p.iter_mut().zip(rgb) {
                    let dst = f32::from(*d);
                    *d = (dst + (src - dst) * k + 0.5) as u8;
                }
            }
        }
    }
}
