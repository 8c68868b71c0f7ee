//! Text labels with fontdue and the embedded DejaVu Sans.
//!
//! [`TextRenderer::draw`] lays a line out and records its glyphs, placed in the image,
//! into a [`DisplayList`]; rasterising the list blends them into each band they reach.
//! [`TextRenderer::draw_on`] does both for a whole pixmap (the charts of
//! [`crate::plot`]).
//!
//! Glyphs are rasterised once per (character, pixel size) and kept in the [`TextRenderer`]'s
//! cache, which the caller owns: keep one renderer per worker (clone it; clones share the
//! parsed font) and per-frame labels cost only the blending. Glyph origins are snapped to whole
//! pixels, so the output is a pure function of (text, position, size, colour).

use std::collections::HashMap;
use std::sync::Arc;

use tiny_skia::{ColorU8, Pixmap};

use super::display_list::{DisplayList, RasterScratch};
use super::glyph::{Glyph, PlacedGlyph};

/// DejaVu Sans, subset to ASCII, Latin-1 and a few signs (Bitstream Vera licence, see
/// `assets/fonts/LICENSE-DejaVu.txt`; how the subset was made: `assets/fonts/README.md`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Horizontal alignment of the text box relative to the anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HAlign {
    /// The box's left edge is at `x`.
    #[default]
    Left,
    /// The box is centred on `x`.
    Center,
    /// The box's right edge is at `x`.
    Right,
}

/// Vertical alignment of the text box relative to the anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VAlign {
    /// The box's top edge is at `y`.
    #[default]
    Top,
    /// The box is centred on `y`.
    Middle,
    /// The box's bottom edge is at `y`.
    Bottom,
}

/// Which point of the text box is placed at `(x, y)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Anchor {
    /// Horizontal alignment.
    pub h: HAlign,
    /// Vertical alignment.
    pub v: VAlign,
}

impl Anchor {
    /// Top-left corner at the point.
    pub const TOP_LEFT: Anchor = Anchor {
        h: HAlign::Left,
        v: VAlign::Top,
    };
    /// Top-right corner at the point.
    pub const TOP_RIGHT: Anchor = Anchor {
        h: HAlign::Right,
        v: VAlign::Top,
    };
    /// Centre of the box at the point.
    #[cfg(test)]
    pub const CENTER: Anchor = Anchor {
        h: HAlign::Center,
        v: VAlign::Middle,
    };
}

/// Pixel rectangle covered by a drawn label (may extend outside the image, which clips).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextBox {
    /// Left edge, pixels.
    pub x: i32,
    /// Top edge, pixels.
    pub y: i32,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}

/// A glyph placed on a line: bitmap origin relative to the line's origin on the baseline.
struct Placed {
    key: (char, u32),
    x: i32,
    y: i32,
}

/// A laid-out line: glyph placements and the box, relative to the origin on the baseline.
struct Layout {
    glyphs: Vec<Placed>,
    left: i32,
    top: i32,
    right: i32,
    bottom: i32,
}

/// Draws and measures single-line text. Cheap to clone (the parsed font is shared).
#[derive(Clone)]
pub struct TextRenderer {
    cache: HashMap<(char, u32), Arc<Glyph>>,
}

/// The embedded font, parsed on first use and shared by every renderer for the rest of
/// the process. fontdue builds every glyph's outline when it loads a font: for the full
/// DejaVu Sans (6253 glyphs) that was ~30 ms and ~20 MB, as long as dozens of frames,
/// which is why the embedded font is a 249-glyph subset (well under a millisecond).
fn font() -> &'static fontdue::Font {
    static FONT: std::sync::OnceLock<fontdue::Font> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        // The font is a fixed asset checked by the tests; failing to parse it is a build
        // defect, not a user error.
        #[allow(clippy::expect_used)]
        fontdue::Font::from_bytes(DEJAVU_SANS, fontdue::FontSettings::default())
            .expect("the embedded DejaVu Sans parses")
    })
}

impl std::fmt::Debug for TextRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TextRenderer")
            .field("cached_glyphs", &self.cache.len())
            .finish()
    }
}

impl Default for TextRenderer {
    fn default() -> Self {
        Self::new()
    }
}

impl TextRenderer {
    /// A renderer with an empty glyph cache. The embedded font is parsed when text is first
    /// measured or drawn, once per process.
    pub fn new() -> Self {
        TextRenderer {
            cache: HashMap::new(),
        }
    }

    /// Number of rasterised glyphs in the cache.
    #[cfg(test)]
    pub fn cached_glyphs(&self) -> usize {
        self.cache.len()
    }

    fn glyph(&mut self, c: char, px: f32) -> Arc<Glyph> {
        let key = (c, px.to_bits());
        if let Some(g) = self.cache.get(&key) {
            return Arc::clone(g);
        }
        let (m, coverage) = font().rasterize(c, px);
        let glyph = Arc::new(Glyph {
            left: m.xmin,
            top: -(m.ymin + m.height as i32),
            width: m.width,
            height: m.height,
            coverage,
            advance: m.advance_width,
        });
        self.cache.insert(key, Arc::clone(&glyph));
        glyph
    }

    fn layout(&mut self, text: &str, px: f32) -> Layout {
        let px = if px.is_finite() {
            px.clamp(1.0, 1000.0)
        } else {
            12.0
        };
        let (ascent, descent) = match font().horizontal_line_metrics(px) {
            Some(lm) => (lm.ascent, lm.descent),
            None => (px * 0.8, -px * 0.2),
        };
        let mut out = Layout {
            glyphs: Vec::with_capacity(text.len()),
            left: 0,
            top: -(ascent.ceil() as i32),
            right: 0,
            bottom: (-descent).ceil() as i32,
        };
        let mut pen = 0.0f32;
        let mut prev: Option<char> = None;
        for c in text.chars().filter(|c| !c.is_control()) {
            if let Some(p) = prev {
                pen += font().horizontal_kern(p, c, px).unwrap_or(0.0);
            }
            let g = self.glyph(c, px);
            let x = pen.round() as i32 + g.left;
            if g.width > 0 && g.height > 0 {
                out.left = out.left.min(x);
                out.right = out.right.max(x + g.width as i32);
                out.top = out.top.min(g.top);
                out.bottom = out.bottom.max(g.top + g.height as i32);
                out.glyphs.push(Placed {
                    key: (c, px.to_bits()),
                    x,
                    y: g.top,
                });
            }
            pen += g.advance;
            prev = Some(c);
        }
        out.right = out.right.max(pen.ceil() as i32);
        out
    }

    /// Width and height of the box [`draw`](Self::draw) fills for `text` at `px` pixels:
    /// the advance width by the font's ascent + descent, grown to hold every glyph's ink.
    pub fn measure(&mut self, text: &str, px: f32) -> (u32, u32) {
        let l = self.layout(text, px);
        ((l.right - l.left) as u32, (l.bottom - l.top) as u32)
    }

    /// [`draw`](Self::draw) straight onto a whole pixmap (charts, tests): records the text
    /// and rasterises it.
    #[allow(clippy::too_many_arguments)]
    pub fn draw_on(
        &mut self,
        pixmap: &mut Pixmap,
        text: &str,
        x: f32,
        y: f32,
        px: f32,
        colour: ColorU8,
        anchor: Anchor,
    ) -> TextBox {
        let mut list = DisplayList::default();
        let bx = self.draw(&mut list, text, x, y, px, colour, anchor);
        list.raster_pixmap(pixmap, &mut RasterScratch::default());
        bx
    }

    /// Draws `text` (one line; control characters are skipped) at `px` pixels in `colour`
    /// (its alpha is honoured), with `anchor`'s point of the text box at `(x, y)`: records
    /// its glyphs into `list`, which blends them source-over onto the premultiplied pixels
    /// of the bands it is rasterised into. Returns the box (same size as
    /// [`measure`](Self::measure)). Parts outside the image are clipped.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &mut self,
        list: &mut DisplayList,
        text: &str,
        x: f32,
        y: f32,
        px: f32,
        colour: ColorU8,
        anchor: Anchor,
    ) -> TextBox {
        let layout = self.layout(text, px);
        let (w, h) = (layout.right - layout.left, layout.bottom - layout.top);
        let snap = |v: f32| if v.is_finite() { v.round() as i32 } else { 0 };
        let box_x = match anchor.h {
            HAlign::Left => snap(x),
            HAlign::Center => snap(x - w as f32 / 2.0),
            HAlign::Right => snap(x) - w,
        };
        let box_y = match anchor.v {
            VAlign::Top => snap(y),
            VAlign::Middle => snap(y - h as f32 / 2.0),
            VAlign::Bottom => snap(y) - h,
        };
        // Origin (pen start on the baseline) in image coordinates.
        let ox = box_x - layout.left;
        let oy = box_y - layout.top;
        let cache = &self.cache;
        list.glyphs(
            layout.glyphs.iter().filter_map(|placed| {
                cache.get(&placed.key).map(|g| PlacedGlyph {
                    glyph: Arc::clone(g),
                    x: ox + placed.x,
                    y: oy + placed.y,
                })
            }),
            colour,
        );
        TextBox {
            x: box_x,
            y: box_y,
            width: w as u32,
            height: h as u32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn canvas() -> Pixmap {
        let mut p = Pixmap::new(200, 80).expect("pixmap");
        p.fill(tiny_skia::Color::from_rgba8(250, 250, 245, 255));
        p
    }

    #[test]
    fn ink_stays_inside_the_measured_box() {
        let mut tr = TextRenderer::new();
        let black = ColorU8::from_rgba(0, 0, 0, 255);
        for anchor in [
            Anchor::TOP_LEFT,
            Anchor::CENTER,
            Anchor::TOP_LEFT,
            Anchor::TOP_RIGHT,
        ] {
            let mut p = canvas();
            let bg = p.data()[..4].to_vec();
            let text = "Walk 1.4 m/s — Ågj";
            let bx = tr.draw_on(&mut p, text, 100.0, 40.0, 14.0, black, anchor);
            assert_eq!((bx.width, bx.height), tr.measure(text, 14.0));
            let mut inside = 0;
            for (i, px) in p.data().chunks_exact(4).enumerate() {
                let (x, y) = ((i % 200) as i32, (i / 200) as i32);
                let in_box = x >= bx.x
                    && x < bx.x + bx.width as i32
                    && y >= bx.y
                    && y < bx.y + bx.height as i32;
                if px != bg.as_slice() {
                    assert!(in_box, "ink at ({x},{y}) outside {bx:?} for {anchor:?}");
                    inside += 1;
                }
            }
            assert!(inside > 50, "expected visible text, got {inside} pixels");
        }
    }

    #[test]
    fn the_subset_font_has_every_character_strider_draws() {
        // Labels, strip and HUD text are ASCII plus the degree sign; Latin-1 and the
        // typographic signs are kept for text a scene may carry later.
        let wanted = (' '..='~')
            .chain('\u{a0}'..='\u{ff}')
            .chain("°×·–—‘’“”•…′″←↑→↓−≈≤≥".chars());
        for c in wanted {
            assert_ne!(
                font().lookup_glyph_index(c),
                0,
                "no glyph for {c:?} (U+{:04X})",
                c as u32
            );
        }
        // And it is the subset, not the 6253-glyph font.
        assert!(
            font().glyph_count() < 300,
            "{} glyphs",
            font().glyph_count()
        );
    }

    #[test]
    fn deterministic_and_cached() {
        let mut tr = TextRenderer::new();
        let red = ColorU8::from_rgba(200, 30, 30, 255);
        let mut a = canvas();
        let mut b = canvas();
        tr.draw_on(&mut a, "frame 12", 5.0, 5.0, 16.0, red, Anchor::TOP_LEFT);
        let cached = tr.cached_glyphs();
        let mut other = tr.clone();
        other.draw_on(&mut b, "frame 12", 5.0, 5.0, 16.0, red, Anchor::TOP_LEFT);
        assert_eq!(a.data(), b.data());
        assert_eq!(
            other.cached_glyphs(),
            cached,
            "no new glyphs for the same label"
        );
    }

    #[test]
    fn translucent_colour_blends() {
        let mut tr = TextRenderer::new();
        let mut p = canvas();
        tr.draw_on(
            &mut p,
            "I",
            10.0,
            10.0,
            40.0,
            ColorU8::from_rgba(0, 0, 0, 128),
            Anchor::TOP_LEFT,
        );
        let darkest = p.data().chunks_exact(4).map(|px| px[0]).min().unwrap_or(0);
        assert!(
            (120..=130).contains(&darkest),
            "half-transparent black over 250 → ~125, got {darkest}"
        );
        assert!(
            p.data().chunks_exact(4).all(|px| px[3] == 255),
            "stays opaque"
        );
    }

    #[test]
    fn clipped_at_the_edges_without_panic() {
        let mut tr = TextRenderer::new();
        let mut p = canvas();
        let black = ColorU8::from_rgba(0, 0, 0, 255);
        tr.draw_on(&mut p, "edge", -10.0, -5.0, 20.0, black, Anchor::TOP_LEFT);
        tr.draw_on(&mut p, "edge", 195.0, 75.0, 20.0, black, Anchor::TOP_LEFT);
        tr.draw_on(&mut p, "", 10.0, 10.0, f32::NAN, black, Anchor::CENTER);
    }
}
