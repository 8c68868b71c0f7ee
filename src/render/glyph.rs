//! Glyph bitmaps placed in the image, and their blend into a band: the raster half of
//! text. Laying text out and rasterising glyphs with the font is [`super::text`]'s job; it
//! records [`PlacedGlyph`]s into the display list, which paints them here.

use std::sync::Arc;

use tiny_skia::ColorU8;

use super::band::Band;

/// A rasterised glyph: coverage bitmap and metrics, pixels.
#[derive(Debug)]
pub(crate) struct Glyph {
    /// Offset of the bitmap's left edge from the pen position, pixels.
    pub left: i32,
    /// Offset of the bitmap's top edge from the baseline (negative = above), pixels.
    pub top: i32,
    /// Bitmap width, pixels.
    pub width: usize,
    /// Bitmap height, pixels.
    pub height: usize,
    /// Coverage 0–255, row-major, `width` × `height`.
    pub coverage: Vec<u8>,
    /// How far the pen moves after the glyph, pixels.
    pub advance: f32,
}

/// A glyph bitmap placed in the image: its top-left pixel.
#[derive(Debug, Clone)]
pub(crate) struct PlacedGlyph {
    /// The glyph.
    pub glyph: Arc<Glyph>,
    /// Its bitmap's left column, image pixels.
    pub x: i32,
    /// Its bitmap's top row, image pixels.
    pub y: i32,
}

/// Blends `glyphs` in `colour` (its alpha honoured) source-over into `band`, clipped to its
/// rows and the image's columns.
pub(crate) fn blit(band: &mut Band<'_>, glyphs: &[PlacedGlyph], colour: ColorU8) {
    let pw = band.width() as i32;
    let (top, end) = band.rows();
    let ca = u32::from(colour.alpha());
    let src = [
        u32::from(colour.red()),
        u32::from(colour.green()),
        u32::from(colour.blue()),
    ];
    for placed in glyphs {
        let g = &placed.glyph;
        let (gx, gy) = (placed.x, placed.y);
        let (r0, r1) = band.clip_rows(gy, gy.saturating_add(g.height as i32));
        debug_assert!(r0 >= top as i32 && r1 <= end as i32);
        for py in r0..r1 {
            let row_index = (py - gy) as usize;
            let cov_row = &g.coverage[row_index * g.width..(row_index + 1) * g.width];
            let row = band.row_mut(py as usize);
            for (col, &cov) in cov_row.iter().enumerate() {
                let px_x = gx + col as i32;
                if cov == 0 || px_x < 0 || px_x >= pw {
                    continue;
                }
                // Source alpha = coverage × colour alpha; premultiplied source-over.
                let a = (u32::from(cov) * ca + 127) / 255;
                if a == 0 {
                    continue;
                }
                let inv = 255 - a;
                let d = &mut row[px_x as usize * 4..px_x as usize * 4 + 4];
                for c in 0..3 {
                    d[c] = ((src[c] * a + u32::from(d[c]) * inv + 127) / 255) as u8;
                }
                d[3] = ((255 * a + u32::from(d[3]) * inv + 127) / 255) as u8;
            }
        }
    }
}
