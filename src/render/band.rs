//! Bands: horizontal strips of a frame, the unit every raster primitive paints into.
//!
//! A [`Band`] is rows `[y0, y1)` of an image, RGBA8 (premultiplied, opaque), addressed in
//! image coordinates: a primitive computes each pixel from the image coordinates of its
//! centre, exactly as if the band were the whole image, and touches only the band's rows,
//! so a pixel does not depend on which band it is in.
//!
//! Why bands: a PNG sequence never needs the whole frame at once. A band of [`BAND_ROWS`]
//! rows (330 KB at 1280 pixels wide) stays in the core's cache from the moment it is cleared
//! until the PNG encoder has filtered and compressed it, where a whole frame (3.7 MB at
//! 1280×720) is written out to memory by the raster and read back by the encoder. Other
//! outputs paint the same bands into a whole frame.
//!
//! This module depends on nothing else in [`crate::render`]: the primitives (fills, shapes,
//! capsules, glyphs) paint into bands, and the display list above them hands bands out.

use tiny_skia::{PixmapMut, Transform};

/// Rows in a band: the unit of rasterisation (see the module documentation).
pub const BAND_ROWS: u32 = 64;

/// Rows tiny-skia may draw above and below a band, in buffers that have them.
///
/// tiny-skia clips a path to its pixmap, and where a clipped anti-aliased hairline ends it
/// fades as a real end would: drawn into the band alone, a line crossing from one band to
/// the next had a faint gap at the seam. Drawn into the band grown by these rows, the
/// clipped ends fall outside the rows that are kept.
pub const TINY_MARGIN: u32 = 4;

/// Rows `[y0, y1)` of an image `width` × `height` pixels, RGBA8 (premultiplied, opaque),
/// row-major, whole rows, possibly with [`TINY_MARGIN`] scratch rows above and below
/// (whose content is never kept). Raster functions take image coordinates and touch only
/// the rows of the band; tiny-skia paths may also draw into the margins.
pub struct Band<'a> {
    data: &'a mut [u8],
    width: u32,
    height: u32,
    y0: u32,
    y1: u32,
    /// Scratch rows in `data` before row `y0`.
    margin: u32,
    /// Whether `data` has `margin` scratch rows after row `y1 - 1` too.
    margins: bool,
}

impl<'a> Band<'a> {
    /// The band of `data.len() / (4 · width)` rows starting at image row `y0`, of an image
    /// `width` × `height`, without margins. `None` when `data` is not whole rows or runs
    /// past the image.
    pub fn new(data: &'a mut [u8], width: u32, height: u32, y0: u32) -> Option<Band<'a>> {
        let stride = width as usize * 4;
        if stride == 0 || data.len() % stride != 0 {
            return None;
        }
        let rows = u32::try_from(data.len() / stride).ok()?;
        let y1 = y0.checked_add(rows)?;
        (y1 <= height).then_some(Band {
            data,
            width,
            height,
            y0,
            y1,
            margin: 0,
            margins: false,
        })
    }

    /// The band of image rows `[y0, y0 + rows)` in a buffer of `TINY_MARGIN + rows +
    /// TINY_MARGIN` whole rows (resized to that). `None` when the rows run past the image.
    pub fn with_margins(
        buf: &'a mut Vec<u8>,
        width: u32,
        height: u32,
        y0: u32,
        rows: u32,
    ) -> Option<Band<'a>> {
        let y1 = y0.checked_add(rows).filter(|&y1| y1 <= height)?;
        let stride = width as usize * 4;
        buf.resize((rows + 2 * TINY_MARGIN) as usize * stride, 0);
        Some(Band {
            data: buf.as_mut_slice(),
            width,
            height,
            y0,
            y1,
            margin: TINY_MARGIN,
            margins: true,
        })
    }

    /// Image width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height, pixels (not the band's).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The band's image rows `[y0, y1)`.
    pub fn rows(&self) -> (u32, u32) {
        (self.y0, self.y1)
    }

    /// Image rows `[t, b)` clipped to the band, as `i32` (empty when `t >= b`).
    pub(crate) fn clip_rows(&self, t: i32, b: i32) -> (i32, i32) {
        let (y0, y1) = (self.y0 as i32, self.y1 as i32);
        (t.clamp(y0, y1), b.clamp(y0, y1))
    }

    fn stride(&self) -> usize {
        self.width as usize * 4
    }

    /// Image row `y`, which must be one of the band's.
    pub(crate) fn row_mut(&mut self, y: usize) -> &mut [u8] {
        let stride = self.stride();
        let i = (y - self.y0 as usize + self.margin as usize) * stride;
        &mut self.data[i..i + stride]
    }

    /// The band's rows (without margins).
    pub fn data(&self) -> &[u8] {
        let stride = self.stride();
        let start = self.margin as usize * stride;
        &self.data[start..start + (self.y1 - self.y0) as usize * stride]
    }

    /// The band's rows (without margins), for pixel indices relative to its first row.
    pub(crate) fn data_mut(&mut self) -> &mut [u8] {
        let stride = self.stride();
        let start = self.margin as usize * stride;
        let len = (self.y1 - self.y0) as usize * stride;
        &mut self.data[start..start + len]
    }

    /// The band with its margins as a tiny-skia pixmap, and the transform from image to
    /// pixmap pixels.
    pub(crate) fn tiny(&mut self) -> Option<(PixmapMut<'_>, Transform)> {
        let extra = if self.margins { 2 * self.margin } else { 0 };
        let rows = self.y1 - self.y0 + extra;
        let top = self.y0 as f32 - self.margin as f32;
        let ts = Transform::from_translate(0.0, -top);
        PixmapMut::from_bytes(self.data, self.width, rows).map(|p| (p, ts))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_band_is_whole_rows_inside_the_image() {
        let mut data = vec![0u8; 3 * 4 * 2];
        assert!(Band::new(&mut data, 3, 10, 8).is_some(), "rows 8 and 9");
        assert!(
            Band::new(&mut data, 3, 10, 9).is_none(),
            "row 10 is past the image"
        );
        assert!(
            Band::new(&mut data[..20], 3, 10, 0).is_none(),
            "not whole rows"
        );
        assert!(Band::new(&mut data, 0, 10, 0).is_none(), "no columns");
        let band = Band::new(&mut data, 3, 10, 4).expect("band");
        assert_eq!((band.width(), band.height(), band.rows()), (3, 10, (4, 6)));
        assert_eq!(band.clip_rows(-5, 5), (4, 5));
        assert_eq!(band.clip_rows(5, 50), (5, 6));
        assert_eq!(band.clip_rows(7, 2), (6, 4), "empty stays empty");
    }

    #[test]
    fn margins_are_scratch_rows_around_the_band() {
        let mut buf = Vec::new();
        let mut band = Band::with_margins(&mut buf, 2, 100, 10, 3).expect("band");
        assert_eq!(band.rows(), (10, 13));
        // Image row 11 is the band's second row, after the margin.
        band.row_mut(11).fill(7);
        let data = band.data();
        assert_eq!(data.len(), 3 * 2 * 4);
        assert!(data[..8].iter().all(|&b| b == 0) && data[8..16].iter().all(|&b| b == 7));
        let (pixmap, ts) = band.tiny().expect("pixmap");
        assert_eq!((pixmap.width(), pixmap.height()), (2, 3 + 2 * TINY_MARGIN));
        assert_eq!((ts.tx, ts.ty), (0.0, TINY_MARGIN as f32 - 10.0));
        assert_eq!(buf.len(), (3 + 2 * TINY_MARGIN) as usize * 2 * 4);
        let start = (TINY_MARGIN as usize + 1) * 8;
        assert!(buf[start..start + 8].iter().all(|&b| b == 7));
        assert!(
            Band::with_margins(&mut buf, 2, 100, 98, 3).is_none(),
            "past the image"
        );
    }
}
