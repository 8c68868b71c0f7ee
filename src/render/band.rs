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

/// Rows in a band: the unit of rasterisation (see the module documentation).
pub const BAND_ROWS: u32 = 64;

/// Rows `[y0, y1)` of an image `width` × `height` pixels, RGBA8 (premultiplied, opaque),
/// row-major, whole rows. Raster functions take image coordinates and touch only the rows
/// of the band.
pub struct Band<'a> {
    data: &'a mut [u8],
    width: u32,
    height: u32,
    y0: u32,
    y1: u32,
}

impl<'a> Band<'a> {
    /// The band of `data.len() / (4 · width)` rows starting at image row `y0`, of an image
    /// `width` × `height`. `None` when `data` is not whole rows or runs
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
        let i = (y - self.y0 as usize) * stride;
        &mut self.data[i..i + stride]
    }

    /// The band's rows, for pixel indices relative to its first row.
    pub(crate) fn data_mut(&mut self) -> &mut [u8] {
        &mut *self.data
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
}
