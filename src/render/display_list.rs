//! A frame as a display list, rasterised band by band.
//!
//! Drawing a frame has two steps. [`super::Renderer`] first *records* it: the ground,
//! shadows, figure and overlays are worked out once (projections, sorting, trail points,
//! text layout) into a [`DisplayList`] of raster operations in painter's order, all in
//! image pixels. The list is then *rasterised* into [`Band`]s: horizontal strips of
//! [`BAND_ROWS`] rows, each painted by every operation that reaches it, clipped to its
//! rows (why bands: see [`super::band`]).
//!
//! The list sits above the raster primitives — fills, shapes, capsules and glyphs, which
//! paint into a band and know nothing of the list — and dispatches each operation to one
//! of them; the recording side (figure, ground, overlays, text layout) sits above the list.
//!
//! Every operation computes each pixel from the image coordinates of its centre, exactly
//! as if the band were the whole image, so a pixel does not depend on which band it is in.
//! Nothing goes through tiny-skia's path pipeline: polygons (the perspective ground, checker
//! squares, mesh triangles) are filled by exact area coverage ([`poly`]).

use tiny_skia::{Color, Transform};

use super::band::{Band, BAND_ROWS};
use super::capsule::{self, CapsulePlan, LineScratch, Shade};
use super::glyph::{self, PlacedGlyph};
use super::poly::{self, PolyScratch};
use super::{fill, shapes};

/// One raster operation, image pixels (+y down).
#[derive(Debug, Clone)]
enum Op {
    /// Rows `[0, end)` set to the colour ([`fill::clear_rows`]).
    ClearRows {
        end: u32,
        c: Color,
    },
    /// The whole image set to the colour.
    Fill {
        c: Color,
    },
    /// A shaded capsule, painted through the band's [`CapsulePlan`] (only what no later
    /// capsule covers).
    Capsule {
        a: (f32, f32, f32),
        b: (f32, f32, f32),
        shade: Shade,
    },
    /// A polyline over `points[range]` ([`capsule::polyline`]).
    Polyline {
        range: std::ops::Range<usize>,
        width: f32,
        rgb: [f32; 3],
        alpha: f32,
        fade: bool,
        /// Rows the line can reach: `[top, bottom]`, pixels.
        top: f32,
        bottom: f32,
    },
    Disc {
        x: f32,
        y: f32,
        r: f32,
        c: Color,
    },
    Ring {
        x: f32,
        y: f32,
        r: f32,
        width: f32,
        c: Color,
    },
    ShadedDisc {
        xyr: (f32, f32, f32),
        focal: (f32, f32),
        c0: Color,
        c1: Color,
    },
    Ellipse {
        ts: Transform,
        c: Color,
    },
    SoftEllipse {
        ts: Transform,
        c: Color,
    },
    Rect {
        l: i32,
        t: i32,
        r: i32,
        b: i32,
        c: Color,
    },
    RectAa {
        l: f32,
        t: f32,
        r: f32,
        b: f32,
        c: Color,
    },
    /// Glyphs `glyphs[range]` in one colour.
    Glyphs {
        range: std::ops::Range<usize>,
        colour: tiny_skia::ColorU8,
    },
    /// The closed contours `contours[range]` (ranges of `points`) filled as one polygon
    /// ([`poly::fill`]); `bounds` are the pixels they can touch (left, top, right, bottom).
    Polygon {
        range: std::ops::Range<usize>,
        bounds: (i32, i32, i32, i32),
        c: Color,
    },
    /// A filled triangle ([`poly::fill`]), the mesh look's unit: its own points, so a
    /// figure of many thousand triangles needs no look-ups.
    Triangle {
        p: [(f32, f32); 3],
        bounds: (i32, i32, i32, i32),
        c: Color,
    },
}

/// Reusable buffers for rasterising a [`DisplayList`] into bands.
#[derive(Debug, Default)]
pub struct RasterScratch {
    line: LineScratch,
    capsules: CapsulePlan,
    poly: PolyScratch,
}

/// A frame's raster operations in painter's order, image pixels; reused across frames
/// (clearing keeps the allocations).
#[derive(Debug, Default)]
pub struct DisplayList {
    ops: Vec<Op>,
    points: Vec<(f32, f32)>,
    glyphs: Vec<PlacedGlyph>,
    /// Contours of polygons: ranges of `points`; those from `open_contours` on belong to
    /// the polygon being built ([`DisplayList::contour`]).
    contours: Vec<std::ops::Range<usize>>,
    open_contours: usize,
    /// The image size the list is recorded for (for polygons' pixel bounds).
    size: (u32, u32),
    /// How many of `ops` are capsules.
    capsule_count: usize,
}

impl DisplayList {
    /// Empties the list for the next frame.
    pub(crate) fn clear(&mut self) {
        self.ops.clear();
        self.points.clear();
        self.glyphs.clear();
        self.contours.clear();
        self.open_contours = 0;
        self.capsule_count = 0;
    }

    /// Sets the image size (pixels) the next operations are recorded for.
    pub(crate) fn set_size(&mut self, width: u32, height: u32) {
        self.size = (width, height);
    }

    /// Number of operations recorded.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    pub(crate) fn clear_rows(&mut self, end: u32, c: Color) {
        self.ops.push(Op::ClearRows { end, c });
    }

    pub(crate) fn fill(&mut self, c: Color) {
        self.ops.push(Op::Fill { c });
    }

    pub(crate) fn capsule(&mut self, a: (f32, f32, f32), b: (f32, f32, f32), shade: &Shade) {
        self.ops.push(Op::Capsule {
            a,
            b,
            shade: *shade,
        });
        self.capsule_count += 1;
    }

    pub(crate) fn polyline(
        &mut self,
        pts: &[(f32, f32)],
        width: f32,
        rgb: [f32; 3],
        alpha: f32,
        fade: bool,
    ) {
        if pts.len() < 2 {
            return;
        }
        let start = self.points.len();
        self.points.extend_from_slice(pts);
        let (top, bottom) = pts
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(t, b), p| {
                (t.min(p.1), b.max(p.1))
            });
        let reach = 0.5 * width + 1.0;
        self.ops.push(Op::Polyline {
            range: start..self.points.len(),
            width,
            rgb,
            alpha,
            fade,
            top: top - reach,
            bottom: bottom + reach,
        });
    }

    pub(crate) fn disc(&mut self, x: f32, y: f32, r: f32, c: Color) {
        self.ops.push(Op::Disc { x, y, r, c });
    }

    pub(crate) fn ring(&mut self, x: f32, y: f32, r: f32, width: f32, c: Color) {
        self.ops.push(Op::Ring { x, y, r, width, c });
    }

    pub(crate) fn shaded_disc(
        &mut self,
        xyr: (f32, f32, f32),
        focal: (f32, f32),
        c0: Color,
        c1: Color,
    ) {
        self.ops.push(Op::ShadedDisc { xyr, focal, c0, c1 });
    }

    pub(crate) fn ellipse(&mut self, ts: &Transform, c: Color) {
        self.ops.push(Op::Ellipse { ts: *ts, c });
    }

    pub(crate) fn soft_ellipse(&mut self, ts: &Transform, c: Color) {
        self.ops.push(Op::SoftEllipse { ts: *ts, c });
    }

    pub(crate) fn rect(&mut self, l: i32, t: i32, r: i32, b: i32, c: Color) {
        self.ops.push(Op::Rect { l, t, r, b, c });
    }

    pub(crate) fn rect_aa(&mut self, l: f32, t: f32, r: f32, b: f32, c: Color) {
        self.ops.push(Op::RectAa { l, t, r, b, c });
    }

    pub(crate) fn glyphs(
        &mut self,
        glyphs: impl Iterator<Item = PlacedGlyph>,
        colour: tiny_skia::ColorU8,
    ) {
        let start = self.glyphs.len();
        self.glyphs.extend(glyphs);
        self.ops.push(Op::Glyphs {
            range: start..self.glyphs.len(),
            colour,
        });
    }

    /// Adds a closed contour (image pixels; the last point joins the first) to the polygon
    /// being built; [`fill_contours`](Self::fill_contours) fills them all as one.
    pub(crate) fn contour(&mut self, pts: impl IntoIterator<Item = (f32, f32)>) {
        let start = self.points.len();
        self.points.extend(pts);
        if self.points.len() - start < 3 {
            self.points.truncate(start);
            return;
        }
        self.contours.push(start..self.points.len());
    }

    /// Fills the contours added since the last call as one polygon in `c` (non-zero
    /// winding, exact area coverage); nothing when there are none or they miss the image.
    pub(crate) fn fill_contours(&mut self, c: Color) {
        let range = self.open_contours..self.contours.len();
        self.open_contours = self.contours.len();
        let (w, h) = self.size;
        let pts = self.contours[range.clone()]
            .iter()
            .flat_map(|r| self.points[r.clone()].iter().copied());
        if let Some(bounds) = poly::pixel_bounds(pts, w, h) {
            self.ops.push(Op::Polygon { range, bounds, c });
        }
    }

    /// A filled triangle (image pixels; either orientation) in `c`, exact area coverage.
    pub(crate) fn triangle(&mut self, p: [(f32, f32); 3], c: Color) {
        let (w, h) = self.size;
        if let Some(bounds) = poly::pixel_bounds(p.into_iter(), w, h) {
            self.ops.push(Op::Triangle { p, bounds, c });
        }
    }

    /// Rasterises the list into a whole pixmap of the image's size, band by band: the same
    /// bands as [`super::Renderer::draw_bands`], so the same bytes.
    pub(crate) fn raster_pixmap(&self, pixmap: &mut tiny_skia::Pixmap, raster: &mut RasterScratch) {
        let (w, h) = (pixmap.width(), pixmap.height());
        let band_bytes = BAND_ROWS as usize * w as usize * 4;
        for (i, rows) in pixmap.data_mut().chunks_mut(band_bytes).enumerate() {
            let y0 = i as u32 * BAND_ROWS;
            if let Some(mut band) = Band::new(rows, w, h, y0) {
                self.raster(&mut band, raster);
            }
        }
    }

    /// Paints band `y0 .. y0 + rows` into `buf` (resized to the band) and returns its rows
    /// (empty when they run past the image).
    pub(crate) fn raster_band<'b>(
        &self,
        buf: &'b mut Vec<u8>,
        width: u32,
        height: u32,
        y0: u32,
        rows: u32,
        raster: &mut RasterScratch,
    ) -> &'b [u8] {
        buf.resize(rows as usize * width as usize * 4, 0);
        match Band::new(buf, width, height, y0) {
            Some(mut band) => self.raster(&mut band, raster),
            None => return &[],
        }
        buf
    }

    /// Paints every operation into `band`, in order, clipped to its rows.
    pub(crate) fn raster(&self, band: &mut Band<'_>, scratch: &mut RasterScratch) {
        let RasterScratch {
            line,
            capsules,
            poly,
        } = scratch;
        capsules.plan(
            band,
            self.ops.iter().filter_map(|op| match op {
                Op::Capsule { a, b, shade } => Some((*a, *b, shade)),
                _ => None,
            }),
            self.capsule_count,
        );
        let mut capsule = 0;
        let (y0, y1) = band.rows();
        let (band_top, band_end) = (y0 as i32, y1 as i32);
        let (y0, y1) = (y0 as f32, y1 as f32);
        for op in &self.ops {
            match op {
                Op::ClearRows { end, c } => fill::clear_rows(band, *end, *c),
                Op::Fill { c } => fill::clear_rows(band, band.height(), *c),
                Op::Capsule { .. } => {
                    capsules.paint(band, capsule);
                    capsule += 1;
                }
                Op::Polyline {
                    range,
                    width,
                    rgb,
                    alpha,
                    fade,
                    top,
                    bottom,
                } => {
                    if *bottom >= y0 && *top <= y1 {
                        capsule::polyline(
                            band,
                            &self.points[range.clone()],
                            line,
                            *width,
                            *rgb,
                            *alpha,
                            *fade,
                        );
                    }
                }
                Op::Disc { x, y, r, c } => shapes::disc(band, *x, *y, *r, *c),
                Op::Ring { x, y, r, width, c } => shapes::ring(band, *x, *y, *r, *width, *c),
                Op::ShadedDisc { xyr, focal, c0, c1 } => {
                    shapes::shaded_disc(band, *xyr, *focal, *c0, *c1)
                }
                Op::Ellipse { ts, c } => shapes::ellipse(band, ts, *c),
                Op::SoftEllipse { ts, c } => shapes::soft_ellipse(band, ts, *c),
                Op::Rect { l, t, r, b, c } => fill::rect(band, *l, *t, *r, *b, *c),
                Op::RectAa { l, t, r, b, c } => fill::rect_aa(band, *l, *t, *r, *b, *c),
                Op::Glyphs { range, colour } => {
                    glyph::blit(band, &self.glyphs[range.clone()], *colour)
                }
                Op::Polygon { range, bounds, c } => {
                    if bounds.3 > band_top && bounds.1 < band_end {
                        let contours = &self.contours[range.clone()];
                        poly::fill(band, &self.points, contours, *bounds, *c, poly);
                    }
                }
                Op::Triangle { p, bounds, c } => {
                    if bounds.3 > band_top && bounds.1 < band_end {
                        let whole = std::slice::from_ref(&(0..3));
                        poly::fill(band, p, whole, *bounds, *c, poly);
                    }
                }
            }
        }
    }
}
