//! Direct pixel fills of a [`Band`] of the frame (opaque RGBA), for shapes so simple that
//! a tiny-skia pipeline costs more than the pixels themselves.
//!
//! [`rect`] reproduces tiny-skia's non-anti-aliased rectangle fill bit for bit: the colour
//! premultiplied and rounded to 0–255 as its low-precision pipeline holds it, blended
//! source-over with its `(v + 255) >> 8` division by 255. Coordinates are whole pixels,
//! image space (+y down).

use tiny_skia::Color;

use super::band::Band;
use super::pixel::{over, premultiplied};

/// Sets the image rows `[0, end)` (clipped to the band's rows) to `c`, replacing what was
/// there, with the bytes [`tiny_skia::Pixmap::fill`] writes (the premultiplied colour
/// rounded to 0–255); sixteen pixels per store loop step.
pub(crate) fn clear_rows(band: &mut Band<'_>, end: u32, c: Color) {
    let px = premultiplied(c).map(|v| v as u8);
    let pattern: [u8; 64] = std::array::from_fn(|i| px[i % 4]);
    let (top, band_end) = band.rows();
    let rows = end.min(band_end).saturating_sub(top) as usize;
    let len = rows * band.width() as usize * 4;
    let mut chunks = band.data_mut()[..len].chunks_exact_mut(64);
    for chunk in &mut chunks {
        chunk.copy_from_slice(&pattern);
    }
    for p in chunks.into_remainder().chunks_exact_mut(4) {
        p.copy_from_slice(&px);
    }
}

/// Fills the pixels `[l, r) × [t, b)` (clipped to the image's columns and the band's rows)
/// with `c`, source-over.
pub(crate) fn rect(band: &mut Band<'_>, l: i32, t: i32, r: i32, b: i32, c: Color) {
    let w = band.width() as i32;
    let (l, r) = (l.clamp(0, w) as usize, r.clamp(0, w) as usize);
    let (t, b) = band.clip_rows(t, b);
    let (t, b) = (t as usize, b as usize);
    if l >= r || t >= b {
        return;
    }
    let src = premultiplied(c);
    for y in t..b {
        let row = &mut band.row_mut(y)[l * 4..r * 4];
        if src[3] == 255 {
            // Opaque: a plain copy (tiny-skia's memset).
            let px = src.map(|v| v as u8);
            for p in row.chunks_exact_mut(4) {
                p.copy_from_slice(&px);
            }
        } else {
            // Four pixels at a time as one flat 16-lane blend, which vectorises (a pixel
            // at a time does not); the same arithmetic as [`over`], so the same bytes.
            let src16: [u16; 16] = std::array::from_fn(|i| src[i % 4]);
            let inv = 255 - src[3];
            let mut quads = row.chunks_exact_mut(16);
            for q in &mut quads {
                for (d, s) in q.iter_mut().zip(src16) {
                    *d = (s + ((u16::from(*d) * inv + 255) >> 8)) as u8;
                }
            }
            for p in quads.into_remainder().chunks_exact_mut(4) {
                over(p, src);
            }
        }
    }
}

/// Fills the rectangle `[l, r) × [t, b)` (pixels, fractional) with `c`, source-over and
/// anti-aliased by exact area coverage: a pixel gets the fraction of its square inside
/// the rectangle (the product of its overlaps across and down), so an axis-aligned bar
/// costs one blend per pixel instead of tiny-skia's supersampled path fill. Edge pixels
/// differ from tiny-skia's 4× vertical, 1/256-horizontal supersampling by a few levels.
pub(crate) fn rect_aa(band: &mut Band<'_>, l: f32, t: f32, r: f32, b: f32, c: Color) {
    let (w, h) = (band.width() as i32, band.height() as i32);
    if !(l < r && t < b) {
        return;
    }
    // Pixels [first, end) that overlap [lo, hi), clipped to [0, size).
    let span = |lo: f32, hi: f32, size: i32| {
        let first = (lo.floor() as i32).max(0);
        let end = (hi.ceil() as i32).min(size);
        (first, end)
    };
    // The part of pixel `i` (the square [i, i + 1)) inside [lo, hi).
    let overlap =
        |i: i32, lo: f32, hi: f32| (hi.min(i as f32 + 1.0) - lo.max(i as f32)).clamp(0.0, 1.0);
    let (x0, x1) = span(l, r, w);
    let (y0, y1) = span(t, b, h);
    let (y0, y1) = band.clip_rows(y0, y1);
    if x0 >= x1 || y0 >= y1 {
        return;
    }
    let src = premultiplied(c);
    // Columns wholly inside [l, r): their coverage is the row's.
    let (xi0, xi1) = (
        (l.ceil() as i32).clamp(x0, x1),
        (r.floor() as i32).clamp(x0, x1),
    );
    let (xi0, xi1) = (xi0, xi1.max(xi0));
    let blend = |px: &mut [u8], cov: f32| {
        if cov >= 1.0 {
            over(px, src);
        } else if cov > 0.0 {
            // Coverage as a byte scales the premultiplied colour, as tiny-skia's
            // low-precision pipeline does.
            let k = (cov * 255.0 + 0.5) as u16;
            over(px, src.map(|s| (s * k + 255) >> 8));
        }
    };
    let opaque = src.map(|v| v as u8);
    for y in y0..y1 {
        let cy = overlap(y, t, b);
        let row = band.row_mut(y as usize);
        for x in (x0..xi0).chain(xi1..x1) {
            blend(
                &mut row[x as usize * 4..x as usize * 4 + 4],
                cy * overlap(x, l, r),
            );
        }
        let inside = &mut row[xi0 as usize * 4..xi1 as usize * 4];
        if cy >= 1.0 && src[3] == 255 {
            // Most of a band: a plain copy.
            for px in inside.chunks_exact_mut(4) {
                px.copy_from_slice(&opaque);
            }
        } else {
            for px in inside.chunks_exact_mut(4) {
                blend(px, cy);
            }
        }
    }
}
