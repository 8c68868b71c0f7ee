//! Direct pixel fills on the frame's opaque RGBA pixmap, for shapes so simple that a
//! tiny-skia pipeline costs more than the pixels themselves.
//!
//! [`rect`] reproduces tiny-skia's non-anti-aliased rectangle fill bit for bit: the colour
//! premultiplied and rounded to 0–255 as its low-precision pipeline holds it, blended
//! source-over with its `(v + 255) >> 8` division by 255. Coordinates are whole pixels,
//! image space (+y down).

use tiny_skia::{Color, Pixmap};

/// `c` premultiplied by its alpha, 0–255 per channel, as tiny-skia's pipeline holds it.
pub(crate) fn premultiplied(c: Color) -> [u16; 4] {
    let p = c.premultiply();
    [p.red(), p.green(), p.blue(), p.alpha()].map(|v| (v * 255.0 + 0.5) as u16)
}

/// Source-over of the premultiplied colour `src` onto the pixel `px` (tiny-skia's
/// `source_over_rgba`, low precision).
#[inline(always)]
pub(crate) fn over(px: &mut [u8], src: [u16; 4]) {
    let inv = 255 - src[3];
    for (d, s) in px.iter_mut().zip(src) {
        *d = (s + ((u16::from(*d) * inv + 255) >> 8)) as u8;
    }
}

/// Fills the pixels `[l, r) × [t, b)` (clipped to the pixmap) with `c`, source-over.
pub(crate) fn rect(pixmap: &mut Pixmap, l: i32, t: i32, r: i32, b: i32, c: Color) {
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let (l, r) = (l.clamp(0, w) as usize, r.clamp(0, w) as usize);
    let (t, b) = (t.clamp(0, h) as usize, b.clamp(0, h) as usize);
    if l >= r || t >= b {
        return;
    }
    let src = premultiplied(c);
    let stride = w as usize * 4;
    let data = pixmap.data_mut();
    for y in t..b {
        let row = &mut data[y * stride + l * 4..y * stride + r * 4];
        if src[3] == 255 {
            // Opaque: a plain copy (tiny-skia's memset).
            let px = src.map(|v| v as u8);
            for p in row.chunks_exact_mut(4) {
                p.copy_from_slice(&px);
            }
        } else {
            for p in row.chunks_exact_mut(4) {
                over(p, src);
            }
        }
    }
}
