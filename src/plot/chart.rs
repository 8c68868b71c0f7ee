//! A small chart toolkit on tiny-skia: axes with "nice" ticks and labels, panels that map
//! data to pixels, lines, bands, spans, a legend, and upright or rotated text.
//!
//! Coordinates: data values in the panel's axis units map to pixels of the canvas (origin
//! top left, y down); lengths and font sizes are in pixels.

use tiny_skia::{
    Color, ColorU8, FillRule, FilterQuality, LineCap, LineJoin, Mask, Paint, PathBuilder, Pixmap,
    PixmapPaint, Rect, Stroke, StrokeDash, Transform,
};

use crate::render::text::{Anchor, HAlign, TextRenderer, VAlign};

/// Text and frame colour.
pub(super) const INK: ColorU8 = ColorU8::from_rgba(34, 34, 34, 255);
/// Grid line colour.
pub(super) const GRID: ColorU8 = ColorU8::from_rgba(230, 230, 230, 255);

/// Title size, pixels.
pub(super) const TITLE_PX: f32 = 19.0;
/// Axis label size, pixels.
pub(super) const LABEL_PX: f32 = 14.0;
/// Tick label size, pixels.
pub(super) const TICK_PX: f32 = 12.0;
/// Legend text size, pixels.
pub(super) const LEGEND_PX: f32 = 13.0;

/// An axis range with its tick step, in data units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Axis {
    /// Lowest value shown.
    pub lo: f64,
    /// Highest value shown.
    pub hi: f64,
    /// Distance between ticks.
    pub step: f64,
}

/// A "nice" step (1, 2, 2.5 or 5 × 10ⁿ) dividing `range` into about `target` intervals.
fn nice_step(range: f64, target: usize) -> f64 {
    let raw = (range / target.max(1) as f64).max(1e-12);
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

impl Axis {
    /// Exactly `lo..hi`, ticks at nice multiples inside.
    pub fn exact(lo: f64, hi: f64, target: usize) -> Axis {
        Axis {
            lo,
            hi,
            step: nice_step(hi - lo, target),
        }
    }

    /// `lo..hi` widened to whole steps.
    pub fn nice(lo: f64, hi: f64, target: usize) -> Axis {
        let step = nice_step(hi - lo, target);
        // Values within a hair of a step stay on it.
        let a = (lo / step + 1e-9).floor() * step;
        let b = (hi / step - 1e-9).ceil() * step;
        Axis {
            lo: a,
            hi: b.max(a + step),
            step,
        }
    }

    /// The tick values: the multiples of the step within the range.
    pub fn ticks(&self) -> Vec<f64> {
        let first = (self.lo / self.step - 1e-9).ceil() as i64;
        let last = (self.hi / self.step + 1e-9).floor() as i64;
        (first..=last).map(|k| k as f64 * self.step).collect()
    }

    /// Decimals a tick label needs to show the step exactly (at most 6).
    pub fn decimals(&self) -> usize {
        (0..6)
            .find(|&d| {
                let s = self.step * 10f64.powi(d as i32);
                (s - s.round()).abs() < 1e-6
            })
            .unwrap_or(6)
    }
}

/// A tick label with a typographic minus and no `-0`.
fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let zero = s
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.');
    if zero {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "\u{2212}")
    }
}

/// A plot area: its rectangle on the canvas (pixels) and its axes.
pub(super) struct Panel {
    /// Left edge, pixels.
    pub left: f32,
    /// Top edge, pixels.
    pub top: f32,
    /// Right edge, pixels.
    pub right: f32,
    /// Bottom edge, pixels.
    pub bottom: f32,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis (up).
    pub y: Axis,
}

impl Panel {
    /// Pixel column of the value `x`.
    pub fn px(&self, x: f64) -> f32 {
        let f = (x - self.x.lo) / (self.x.hi - self.x.lo);
        self.left + f as f32 * (self.right - self.left)
    }

    /// Pixel row of the value `y`.
    pub fn py(&self, y: f64) -> f32 {
        let f = (y - self.y.lo) / (self.y.hi - self.y.lo);
        self.bottom - f as f32 * (self.bottom - self.top)
    }

    fn rect(&self) -> Option<Rect> {
        Rect::from_ltrb(self.left, self.top, self.right, self.bottom)
    }

    /// A clip mask of the panel's rectangle for a `width` × `height` canvas.
    fn mask(&self, width: u32, height: u32) -> Option<Mask> {
        let mut m = Mask::new(width, height)?;
        let path = PathBuilder::from_rect(self.rect()?);
        m.fill_path(&path, FillRule::Winding, false, Transform::identity());
        Some(m)
    }
}

/// A legend entry's key.
pub(super) enum Key {
    /// A line: colour, width in pixels, dashed.
    Line(ColorU8, f32, bool),
    /// A filled swatch.
    Swatch(ColorU8),
}

/// A figure being drawn: a white pixmap and the text renderer that writes on it.
pub(super) struct Canvas<'t> {
    /// The figure.
    pub pixmap: Pixmap,
    /// Text for titles, labels and legends.
    pub text: &'t mut TextRenderer,
}

fn paint(colour: ColorU8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(
        colour.red(),
        colour.green(),
        colour.blue(),
        colour.alpha(),
    ));
    p.anti_alias = true;
    p
}

fn stroke(width: f32, dashed: bool) -> Stroke {
    Stroke {
        width,
        line_cap: if dashed {
            LineCap::Butt
        } else {
            LineCap::Round
        },
        line_join: LineJoin::Round,
        dash: if dashed {
            StrokeDash::new(vec![7.0, 4.0], 0.0)
        } else {
            None
        },
        ..Stroke::default()
    }
}

impl<'t> Canvas<'t> {
    /// A white `width` × `height` canvas. The figures' sizes are small non-zero constants;
    /// a zero side panics.
    pub fn new(width: u32, height: u32, text: &'t mut TextRenderer) -> Canvas<'t> {
        #[allow(clippy::expect_used)]
        let mut pixmap = Pixmap::new(width, height).expect("a figure-sized pixmap");
        pixmap.fill(Color::WHITE);
        Canvas { pixmap, text }
    }

    /// The figure's title, centred at the top.
    pub fn title(&mut self, s: &str) {
        let centre = self.pixmap.width() as f32 / 2.0;
        self.text.draw_on(
            &mut self.pixmap,
            s,
            centre,
            14.0,
            TITLE_PX,
            INK,
            Anchor {
                h: HAlign::Center,
                v: VAlign::Top,
            },
        );
    }

    /// A horizontal legend centred on the figure, its row centred on `y`.
    pub fn legend(&mut self, entries: &[(Key, &str)], y: f32) {
        let key_w = 26.0;
        let pad = 8.0;
        let spacing = 26.0;
        let widths: Vec<f32> = entries
            .iter()
            .map(|(_, s)| self.text.measure(s, LEGEND_PX).0 as f32)
            .collect();
        let total: f32 = widths.iter().map(|w| key_w + pad + w).sum::<f32>()
            + spacing * (entries.len().saturating_sub(1)) as f32;
        let mut x = (self.pixmap.width() as f32 - total) / 2.0;
        for ((key, label), w) in entries.iter().zip(widths) {
            match key {
                Key::Line(colour, width, dashed) => {
                    let mut pb = PathBuilder::new();
                    pb.move_to(x + 1.0, y);
                    pb.line_to(x + key_w - 1.0, y);
                    if let Some(path) = pb.finish() {
                        self.pixmap.stroke_path(
                            &path,
                            &paint(*colour),
                            &stroke(*width, *dashed),
                            Transform::identity(),
                            None,
                        );
                    }
                }
                Key::Swatch(colour) => {
                    if let Some(r) = Rect::from_xywh(x, y - 6.0, key_w, 12.0) {
                        self.pixmap
                            .fill_rect(r, &paint(*colour), Transform::identity(), None);
                    }
                }
            }
            self.text.draw_on(
                &mut self.pixmap,
                label,
                x + key_w + pad,
                y,
                LEGEND_PX,
                INK,
                Anchor {
                    h: HAlign::Left,
                    v: VAlign::Middle,
                },
            );
            x += key_w + pad + w + spacing;
        }
    }

    /// Light grid lines at every tick.
    pub fn grid(&mut self, p: &Panel) {
        let mut pb = PathBuilder::new();
        for t in p.y.ticks() {
            let y = p.py(t).round() + 0.5;
            pb.move_to(p.left, y);
            pb.line_to(p.right, y);
        }
        for t in p.x.ticks() {
            let x = p.px(t).round() + 0.5;
            pb.move_to(x, p.top);
            pb.line_to(x, p.bottom);
        }
        if let Some(path) = pb.finish() {
            let mut s = stroke(1.0, false);
            s.line_cap = LineCap::Butt;
            self.pixmap
                .stroke_path(&path, &paint(GRID), &s, Transform::identity(), None);
        }
    }

    /// The frame, outward ticks and tick labels (x labels only when `x_labels`).
    pub fn axes(&mut self, p: &Panel, x_labels: bool) {
        let (l, t) = (p.left.round() + 0.5, p.top.round() + 0.5);
        let (r, b) = (p.right.round() + 0.5, p.bottom.round() + 0.5);
        let mut pb = PathBuilder::new();
        pb.move_to(l, t);
        pb.line_to(r, t);
        pb.line_to(r, b);
        pb.line_to(l, b);
        pb.close();
        let tick = 5.0;
        for v in p.y.ticks() {
            let y = p.py(v).round() + 0.5;
            pb.move_to(l - tick, y);
            pb.line_to(l, y);
        }
        for v in p.x.ticks() {
            let x = p.px(v).round() + 0.5;
            pb.move_to(x, b);
            pb.line_to(x, b + tick);
        }
        if let Some(path) = pb.finish() {
            let mut s = stroke(1.0, false);
            s.line_cap = LineCap::Butt;
            s.line_join = LineJoin::Miter;
            self.pixmap
                .stroke_path(&path, &paint(INK), &s, Transform::identity(), None);
        }
        let yd = p.y.decimals();
        for v in p.y.ticks() {
            self.text.draw_on(
                &mut self.pixmap,
                &tick_label(v, yd),
                l - tick - 4.0,
                p.py(v),
                TICK_PX,
                INK,
                Anchor {
                    h: HAlign::Right,
                    v: VAlign::Middle,
                },
            );
        }
        if x_labels {
            let xd = p.x.decimals();
            for v in p.x.ticks() {
                self.text.draw_on(
                    &mut self.pixmap,
                    &tick_label(v, xd),
                    p.px(v),
                    b + tick + 3.0,
                    TICK_PX,
                    INK,
                    Anchor {
                        h: HAlign::Center,
                        v: VAlign::Top,
                    },
                );
            }
        }
    }

    fn stroke_clipped(&mut self, p: &Panel, pb: PathBuilder, colour: ColorU8, s: &Stroke) {
        let mask = p.mask(self.pixmap.width(), self.pixmap.height());
        if let Some(path) = pb.finish() {
            self.pixmap.stroke_path(
                &path,
                &paint(colour),
                s,
                Transform::identity(),
                mask.as_ref(),
            );
        }
    }

    /// A polyline through `(xs, ys)`, clipped to the panel.
    pub fn line(&mut self, p: &Panel, xs: &[f64], ys: &[f64], colour: ColorU8, w: f32, dash: bool) {
        let mut pb = PathBuilder::new();
        for (i, (&x, &y)) in xs.iter().zip(ys).enumerate() {
            if i == 0 {
                pb.move_to(p.px(x), p.py(y));
            } else {
                pb.line_to(p.px(x), p.py(y));
            }
        }
        self.stroke_clipped(p, pb, colour, &stroke(w, dash));
    }

    /// A horizontal line at `y` across the panel.
    pub fn hline(&mut self, p: &Panel, y: f64, colour: ColorU8, w: f32, dash: bool) {
        let mut pb = PathBuilder::new();
        let yy = p.py(y).round() + 0.5;
        pb.move_to(p.left, yy);
        pb.line_to(p.right, yy);
        self.stroke_clipped(p, pb, colour, &stroke(w, dash));
    }

    /// A vertical line at `x` across the panel.
    pub fn vline(&mut self, p: &Panel, x: f64, colour: ColorU8, w: f32, dash: bool) {
        let mut pb = PathBuilder::new();
        let xx = p.px(x).round() + 0.5;
        pb.move_to(xx, p.top);
        pb.line_to(xx, p.bottom);
        self.stroke_clipped(p, pb, colour, &stroke(w, dash));
    }

    /// A shaded band between `lo` and `hi`.
    pub fn band(&mut self, p: &Panel, xs: &[f64], lo: &[f64], hi: &[f64], colour: ColorU8) {
        let mut pb = PathBuilder::new();
        for (i, (&x, &y)) in xs.iter().zip(hi).enumerate() {
            if i == 0 {
                pb.move_to(p.px(x), p.py(y));
            } else {
                pb.line_to(p.px(x), p.py(y));
            }
        }
        for (&x, &y) in xs.iter().zip(lo).rev() {
            pb.line_to(p.px(x), p.py(y));
        }
        pb.close();
        if let Some(path) = pb.finish() {
            let mask = p.mask(self.pixmap.width(), self.pixmap.height());
            self.pixmap.fill_path(
                &path,
                &paint(colour),
                FillRule::Winding,
                Transform::identity(),
                mask.as_ref(),
            );
        }
    }

    /// A full-height shaded span from `x0` to `x1` (clipped to the panel).
    pub fn vspan(&mut self, p: &Panel, x0: f64, x1: f64, colour: ColorU8) {
        let a = p.px(x0.max(p.x.lo)).max(p.left);
        let b = p.px(x1.min(p.x.hi)).min(p.right);
        if let Some(r) = Rect::from_ltrb(a, p.top, b, p.bottom) {
            self.pixmap
                .fill_rect(r, &paint(colour), Transform::identity(), None);
        }
    }

    /// Text rotated a quarter turn anticlockwise (reading upwards), centred on `(cx, cy)`.
    pub fn vtext(&mut self, s: &str, cx: f32, cy: f32, px: f32) {
        let (w, h) = self.text.measure(s, px);
        let Some(mut tmp) = Pixmap::new(w + 2, h + 2) else {
            return;
        };
        self.text
            .draw_on(&mut tmp, s, 1.0, 1.0, px, INK, Anchor::TOP_LEFT);
        let (w, h) = (tmp.width() as f32, tmp.height() as f32);
        let transform = Transform::from_translate((cx - h / 2.0).round(), (cy + w / 2.0).round())
            .pre_rotate(-90.0);
        let paint = PixmapPaint {
            quality: FilterQuality::Nearest,
            ..PixmapPaint::default()
        };
        self.pixmap
            .draw_pixmap(0, 0, tmp.as_ref(), &paint, transform, None);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_and_labels() {
        assert_eq!(nice_step(2.16, 9), 0.25);
        assert_eq!(nice_step(100.0, 6), 20.0);
        let a = Axis::nice(-12.3, 61.0, 6);
        assert_eq!((a.lo, a.hi, a.step), (-20.0, 80.0, 20.0));
        assert_eq!(a.ticks(), vec![-20.0, 0.0, 20.0, 40.0, 60.0, 80.0]);
        let d = Axis::nice(0.0, 2.97, 4);
        assert_eq!((d.lo, d.hi), (0.0, 3.0));
        assert_eq!(Axis::exact(0.0, 2.16, 9).decimals(), 2);
        assert_eq!(tick_label(-0.0, 1), "0.0");
        assert_eq!(tick_label(-5.0, 0), "\u{2212}5");
    }
}
