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
//! (The few tiny-skia paths — perspective ground, mesh triangles — are translated into the
//! band, which rounds differently by a few millionths of a pixel; the band layout is fixed,
//! so a frame's bytes are still the same on every run and thread count.)

use tiny_skia::{Color, FillRule, Paint, Path, Stroke, Transform};

use super::band::{Band, BAND_ROWS, TINY_MARGIN};
use super::capsule::{self, CapsulePlan, LineScratch, Shade};
use super::glyph::{self, PlacedGlyph};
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
    /// A tiny-skia path `paths[index]`, filled (anti-aliased, non-zero winding).
    FillPath {
        index: usize,
        c: Color,
    },
    /// A tiny-skia path `paths[index]`, stroked `width` pixels wide (anti-aliased).
    StrokePath {
        index: usize,
        c: Color,
        width: f32,
    },
}

/// Reusable buffers for rasterising a [`DisplayList`] into bands.
#[derive(Debug, Default)]
pub struct RasterScratch {
    line: LineScratch,
    capsules: CapsulePlan,
}

/// A frame's raster operations in painter's order, image pixels; reused across frames
/// (clearing keeps the allocations).
#[derive(Debug, Default)]
pub struct DisplayList {
    ops: Vec<Op>,
    points: Vec<(f32, f32)>,
    glyphs: Vec<PlacedGlyph>,
    paths: Vec<Path>,
    /// How many of `ops` are capsules.
    capsule_count: usize,
}

impl DisplayList {
    /// Empties the list for the next frame.
    pub(crate) fn clear(&mut self) {
        self.ops.clear();
        self.points.clear();
        self.glyphs.clear();
        self.paths.clear();
        self.capsule_count = 0;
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

    pub(crate) fn fill_path(&mut self, path: Path, c: Color) {
        self.paths.push(path);
        self.ops.push(Op::FillPath {
            index: self.paths.len() - 1,
            c,
        });
    }

    pub(crate) fn stroke_path(&mut self, path: Path, c: Color, width: f32) {
        self.paths.push(path);
        self.ops.push(Op::StrokePath {
            index: self.paths.len() - 1,
            c,
            width,
        });
    }

    /// Whether any operation goes through tiny-skia (and so needs bands with margins).
    fn has_paths(&self) -> bool {
        !self.paths.is_empty()
    }

    /// Rasterises the list into a whole pixmap of the image's size, band by band: the same
    /// bands as [`super::Renderer::draw_bands`], so the same bytes. Lists with tiny-skia
    /// paths are painted through `scratch` (a band with margins) and copied in.
    pub(crate) fn raster_pixmap(
        &self,
        pixmap: &mut tiny_skia::Pixmap,
        raster: &mut RasterScratch,
        scratch: &mut Vec<u8>,
    ) {
        let (w, h) = (pixmap.width(), pixmap.height());
        let band_bytes = BAND_ROWS as usize * w as usize * 4;
        let with_paths = self.has_paths();
        for (i, rows) in pixmap.data_mut().chunks_mut(band_bytes).enumerate() {
            let y0 = i as u32 * BAND_ROWS;
            if with_paths {
                let n = (rows.len() / (w as usize * 4)) as u32;
                if let Some(mut band) = Band::with_margins(scratch, w, h, y0, n) {
                    self.raster(&mut band, raster);
                    rows.copy_from_slice(band.data());
                }
            } else if let Some(mut band) = Band::new(rows, w, h, y0) {
                self.raster(&mut band, raster);
            }
        }
    }

    /// Paints band `y0 .. y0 + rows` into `buf` (resized to the band with margins) and
    /// returns its rows.
    pub(crate) fn raster_band<'b>(
        &self,
        buf: &'b mut Vec<u8>,
        width: u32,
        height: u32,
        y0: u32,
        rows: u32,
        raster: &mut RasterScratch,
    ) -> &'b [u8] {
        let stride = width as usize * 4;
        match Band::with_margins(buf, width, height, y0, rows) {
            Some(mut band) => self.raster(&mut band, raster),
            None => return &[],
        }
        let start = TINY_MARGIN as usize * stride;
        &buf[start..start + rows as usize * stride]
    }

    /// Paints every operation into `band`, in order, clipped to its rows.
    pub(crate) fn raster(&self, band: &mut Band<'_>, scratch: &mut RasterScratch) {
        let RasterScratch { line, capsules } = scratch;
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
                Op::FillPath { index, c } => {
                    let path = &self.paths[*index];
                    let b = path.bounds();
                    if b.bottom() + 1.0 < y0 || b.top() - 1.0 > y1 {
                        continue;
                    }
                    if let Some((mut pm, ts)) = band.tiny() {
                        pm.fill_path(path, &paint_of(*c), FillRule::Winding, ts, None);
                    }
                }
                Op::StrokePath { index, c, width } => {
                    let path = &self.paths[*index];
                    let b = path.bounds();
                    if b.bottom() + width + 1.0 < y0 || b.top() - width - 1.0 > y1 {
                        continue;
                    }
                    if let Some((mut pm, ts)) = band.tiny() {
                        let stroke = Stroke {
                            width: *width,
                            ..Stroke::default()
                        };
                        pm.stroke_path(path, &paint_of(*c), &stroke, ts, None);
                    }
                }
            }
        }
    }
}

/// An anti-aliased solid paint.
fn paint_of(c: Color) -> Paint<'static> {
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    paint.set_color(c);
    paint
}
