//! Discs, rings and ellipses rasterised straight from their distance fields, like the limbs
//! in [`super::capsule`]: one pass over the shape's bounding box, no path building, edge
//! scanning or pipeline per shape (tiny-skia's anti-aliased path fill cost more than the
//! few hundred pixels of a dot, a head or a shadow).
//!
//! Edges get the same one-pixel coverage ramp as the limbs (`0.5 − signed distance`,
//! pixels). Colours are blended the way tiny-skia's low-precision pipeline does — the
//! colour premultiplied and rounded to 0–255, scaled by the coverage and composited with
//! its `(v + 255) >> 8` division — so the inside of a solid shape has the bytes a tiny-skia
//! fill gave it (gradients agree up to the rounding of their parameter); the pixel
//! arithmetic is [`super::pixel`]'s.
//!
//! Each shape paints the pixels of one [`Band`], clipped to its rows. Image space, pixels,
//! +y down; an ellipse is the image of the unit circle under an affine [`Transform`]
//! (`x' = sx·x + kx·y + tx`, `y' = ky·x + sy·y + ty`).

use tiny_skia::{Color, Transform};

use super::band::Band;
use super::pixel::{load_px, over_cov, over_px, pack, premultiplied, round_byte, scale_px};

/// Pixels evaluated together by the vectorised fields.
const LANES: usize = 8;

/// Integer pixel rows and columns `[x0, x1) × [y0, y1)` whose centres may lie within the
/// image of the unit circle under `ts` grown by `pad` pixels, clipped to the band.
fn bounds(band: &Band<'_>, ts: &Transform, pad: f32) -> Option<(usize, usize, usize, usize)> {
    let hx = ts.sx.hypot(ts.kx) + pad;
    let hy = ts.ky.hypot(ts.sy) + pad;
    let w = band.width() as f32;
    let (top, end) = band.rows();
    let (top, end) = (top as f32, end as f32);
    let x0 = (ts.tx - hx).floor().clamp(0.0, w);
    let x1 = (ts.tx + hx).ceil().clamp(0.0, w);
    let y0 = (ts.ty - hy).floor().clamp(top, end);
    let y1 = (ts.ty + hy).ceil().clamp(top, end);
    // NaN fails the comparisons: nothing is drawn.
    (x0 < x1 && y0 < y1).then_some((x0 as usize, x1 as usize, y0 as usize, y1 as usize))
}

/// The inverse of the linear part of `ts` (row-major `[a, b, c, d]`: `u = a·x + b·y`,
/// `v = c·x + d·y`), or `None` when it is degenerate.
fn inverse(ts: &Transform) -> Option<[f32; 4]> {
    let det = ts.sx * ts.sy - ts.kx * ts.ky;
    if !det.is_finite() || det.abs() < 1e-9 {
        return None;
    }
    let k = 1.0 / det;
    Some([ts.sy * k, -ts.kx * k, -ts.ky * k, ts.sx * k])
}

/// Calls `f(pixel, u, v, edge)` for every pixel of the box around the ellipse `ts`, with
/// `(u, v)` the pixel centre in the unit circle's coordinates and `edge` its signed
/// distance to the rim, pixels (negative inside; first-order: `(ρ − 1) / |∇ρ|`).
fn each_pixel(band: &mut Band<'_>, ts: &Transform, mut f: impl FnMut(&mut [u8], f32, f32, f32)) {
    let Some([a, b, c, d]) = inverse(ts) else {
        return;
    };
    let Some((x0, x1, y0, y1)) = bounds(band, ts, 1.0) else {
        return;
    };
    for y in y0..y1 {
        let py = y as f32 + 0.5 - ts.ty;
        let row = band.row_mut(y);
        for x in x0..x1 {
            let px = x as f32 + 0.5 - ts.tx;
            let (u, v) = (a * px + b * py, c * px + d * py);
            let rho = (u * u + v * v).sqrt();
            // ∇ρ = Mᵀ·(u, v)/ρ for the inverse M: its length scales unit-circle distance
            // into pixels.
            let (gx, gy) = (a * u + c * v, b * u + d * v);
            let g = (gx * gx + gy * gy).sqrt();
            let edge = if g > 1e-9 {
                (rho - 1.0) * rho / g
            } else {
                -1.0
            };
            f(&mut row[x * 4..x * 4 + 4], u, v, edge);
        }
    }
}

/// A solid ellipse in `c` with an anti-aliased rim.
pub(crate) fn ellipse(band: &mut Band<'_>, ts: &Transform, c: Color) {
    let src = pack(premultiplied(c));
    each_pixel(band, ts, |px, _, _, edge| {
        over_cov(px, src, 0.5 - edge);
    });
}

/// A soft ellipse: `c` with its alpha at the centre, fading linearly to nothing at the rim
/// (tiny-skia's two-stop radial gradient, low precision). The rim has no visible edge, so it
/// needs no coverage ramp.
pub(crate) fn soft_ellipse(band: &mut Band<'_>, ts: &Transform, c: Color) {
    let alpha = c.alpha();
    let rgb = [c.red(), c.green(), c.blue()].map(|v| (v * 255.0 + 0.5) as u16);
    let rgb_px = pack([rgb[0], rgb[1], rgb[2], 255]);
    let Some([a, b, cc, d]) = inverse(ts) else {
        return;
    };
    let Some((x0, x1, y0, y1)) = bounds(band, ts, 1.0) else {
        return;
    };
    // Eight pixels at a time, branch-free so the field vectorises. Outside the rim the
    // gradient's alpha is negative and clamps to 0, and blending a zero source leaves a
    // pixel as it was, so no pixel needs a test.
    for y in y0..y1 {
        let py = y as f32 + 0.5 - ts.ty;
        let row = band.row_mut(y);
        let mut x = x0;
        while x < x1 {
            let n = LANES.min(x1 - x);
            let mut ga = [0u16; LANES];
            for (j, g) in ga.iter_mut().enumerate() {
                let px = (x + j) as f32 + 0.5 - ts.tx;
                let (u, v) = (a * px + b * py, cc * px + d * py);
                let t = (u * u + v * v).sqrt();
                // The gradient's alpha at t (tiny-skia rounds halves up, this to even).
                *g = round_byte((t * -alpha + alpha) * 255.0);
            }
            for (j, &ga) in ga.iter().enumerate().take(n) {
                let px = &mut row[(x + j) * 4..(x + j) * 4 + 4];
                // The colour scaled by the gradient's alpha; its own alpha byte becomes
                // `(255 · ga + 255) >> 8`, which is `ga`.
                let src = scale_px(rgb_px, u32::from(ga));
                px.copy_from_slice(&over_px(load_px(px), src).to_le_bytes());
            }
            x += n;
        }
    }
}

/// Calls `f(pixel, dx, dy, d)` for the pixels of the box around the disc of radius `r`
/// (pixels) at `(x, y)`, grown by `pad`: `(dx, dy)` is the pixel centre relative to the
/// disc's centre and `d` its distance from it.
fn each_disc_pixel(
    band: &mut Band<'_>,
    (x, y, r): (f32, f32, f32),
    pad: f32,
    mut f: impl FnMut(&mut [u8], f32, f32, f32),
) {
    let ts = Transform::from_row(r, 0.0, 0.0, r, x, y);
    let Some((x0, x1, y0, y1)) = bounds(band, &ts, pad) else {
        return;
    };
    for py in y0..y1 {
        let dy = py as f32 + 0.5 - y;
        let row = band.row_mut(py);
        for px in x0..x1 {
            let dx = px as f32 + 0.5 - x;
            let d = (dx * dx + dy * dy).sqrt();
            f(&mut row[px * 4..px * 4 + 4], dx, dy, d);
        }
    }
}

/// A solid disc of radius `r` (pixels) at `(x, y)` in `c`.
pub(crate) fn disc(band: &mut Band<'_>, x: f32, y: f32, r: f32, c: Color) {
    let src = pack(premultiplied(c));
    each_disc_pixel(band, (x, y, r), 1.0, |px, _, _, d| {
        over_cov(px, src, r + 0.5 - d);
    });
}

/// A ring `width` pixels wide centred on the circle of radius `r` at `(x, y)`, in `c` (a
/// stroked circle).
pub(crate) fn ring(band: &mut Band<'_>, x: f32, y: f32, r: f32, width: f32, c: Color) {
    let src = pack(premultiplied(c));
    let hw = 0.5 * width;
    each_disc_pixel(band, (x, y, r), hw + 1.0, |px, _, _, d| {
        over_cov(px, src, hw + 0.5 - (d - r).abs());
    });
}

/// A disc of radius `r` at `(x, y)` shaded by a radial gradient from `c0` at the focal
/// point `focal` (in units of `r` from the centre, inside the disc) to `c1` on the rim:
/// tiny-skia's two-point conical gradient from a point to the disc's circle. `c0` and `c1`
/// are opaque.
pub(crate) fn shaded_disc(
    band: &mut Band<'_>,
    (x, y, r): (f32, f32, f32),
    focal: (f32, f32),
    c0: Color,
    c1: Color,
) {
    let to = |c: Color| [c.red(), c.green(), c.blue()];
    let (c0, c1) = (to(c0), to(c1));
    let factor = [c1[0] - c0[0], c1[1] - c0[1], c1[2] - c0[2]];
    let (fx, fy) = focal;
    // A point p lies on the circle of the gradient's parameter t: centre f·(1 − t), radius
    // t, so |p − f + f·t|² = t², a quadratic with a = |f|² − 1 < 0 whose positive root is t.
    let qa = 1.0 - (fx * fx + fy * fy);
    if qa <= 0.0 {
        return;
    }
    let inv_r = 1.0 / r.max(1e-6);
    let ts = Transform::from_row(r, 0.0, 0.0, r, x, y);
    let Some((x0, x1, y0, y1)) = bounds(band, &ts, 1.0) else {
        return;
    };
    // Eight pixels at a time, branch-free so the field vectorises: outside the disc the
    // coverage byte is 0, and blending with coverage 0 leaves a pixel as it was; a
    // coverage byte of 255 blends to the opaque colour itself.
    for py in y0..y1 {
        let dy = py as f32 + 0.5 - y;
        let row = band.row_mut(py);
        let mut px0 = x0;
        while px0 < x1 {
            let n = LANES.min(x1 - px0);
            let mut cov = [0u16; LANES];
            let mut col = [[0u16; 3]; LANES];
            for j in 0..LANES {
                let dx = (px0 + j) as f32 + 0.5 - x;
                let d = (dx * dx + dy * dy).sqrt();
                cov[j] = round_byte((r + 0.5 - d) * 255.0);
                let (ux, uy) = (dx * inv_r - fx, dy * inv_r - fy);
                let hb = fx * ux + fy * uy;
                let c = ux * ux + uy * uy;
                let t = ((hb + (hb * hb + qa * c).sqrt()) / qa).clamp(0.0, 1.0);
                for i in 0..3 {
                    col[j][i] = round_byte((t * factor[i] + c0[i]) * 255.0);
                }
            }
            for j in 0..n {
                let p = &mut row[(px0 + j) * 4..(px0 + j) * 4 + 4];
                let [r_, g_, b_] = col[j];
                let src = scale_px(pack([r_, g_, b_, 255]), u32::from(cov[j]));
                p.copy_from_slice(&over_px(load_px(p), src).to_le_bytes());
            }
            px0 += n;
        }
    }
}
