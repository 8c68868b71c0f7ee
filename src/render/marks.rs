//! The marks the overlays are made of — trails, dots and pixel-snapped rectangles — shared
//! by the trajectories and phase strip ([`super::overlay`]) and the curve HUD
//! ([`super::hud`]), and the scratch buffers they draw with. Positions are image pixels
//! (+y down).

use tiny_skia::Color;

use super::colour::{color, tint};
use super::display_list::DisplayList;
use super::text::TextRenderer;
use crate::scene::Rgba;

/// Reusable buffers for drawing overlays; kept by the renderer across frames.
#[derive(Debug, Default)]
pub(crate) struct OverlayScratch {
    /// Scratch for overlay polylines (projected points, pixels).
    pub points: Vec<(f32, f32)>,
    /// Scratch for the label text.
    pub label: String,
    /// Text with the bundled font; its glyph cache lives as long as the scratch.
    pub text: TextRenderer,
}

/// Draws the polyline `points` (projected, pixels; thinned in place) as a line `width`
/// pixels wide, fading in from its oldest point when `fade` (rasterised from its distance
/// field, see [`super::capsule::polyline`]: a tiny-skia stroke of these thin anti-aliased
/// lines was a fifth of the frame).
pub(crate) fn trail(
    points: &mut Vec<(f32, f32)>,
    list: &mut DisplayList,
    col: Rgba,
    fade: bool,
    width: f32,
) {
    // Drop steps under ~2 px: they cost edges and add nothing visible.
    let mut n = 0;
    for i in 0..points.len() {
        let p = points[i];
        let keep = n == 0 || i + 1 == points.len() || {
            let q = points[n - 1];
            (p.0 - q.0).abs() + (p.1 - q.1).abs() >= 2.0
        };
        if keep {
            points[n] = p;
            n += 1;
        }
    }
    points.truncate(n);
    if n < 2 {
        return;
    }
    let rgb = [f32::from(col.r), f32::from(col.g), f32::from(col.b)];
    let fade = fade && {
        let (a, b) = (points[0], points[n - 1]);
        (b.0 - a.0).hypot(b.1 - a.1) > 2.0
    };
    let alpha = if fade { 0.9 } else { 0.85 };
    list.polyline(points, width, rgb, alpha, fade);
}

/// A filled dot with a light rim, marking where a trajectory is now.
pub(crate) fn dot(list: &mut DisplayList, x: f32, y: f32, rad: f32, col: Rgba) {
    list.disc(x, y, rad, color(col, 1.0));
    list.ring(x, y, rad, 1.2, tint(col, 0.85, 1.0));
}

/// A rectangle snapped to whole pixels: crisp edges, filled directly (see
/// [`super::fill::rect`]; tiny-skia's pipeline for these few translucent rows was a tenth
/// of the frame).
pub(crate) fn fill_rect(list: &mut DisplayList, x: f32, y: f32, w: f32, h: f32, c: Color) {
    let (l, t) = (x.round(), y.round());
    let (r, b) = ((x + w).round().max(l + 1.0), (y + h).round().max(t + 1.0));
    if [l, t, r, b].iter().all(|v| v.is_finite()) {
        list.rect(l as i32, t as i32, r as i32, b as i32, c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trail_drops_steps_under_two_pixels_but_keeps_its_ends() {
        let col = Rgba::rgb(10, 20, 30);
        let mut list = DisplayList::default();
        let mut points = vec![
            (0.0, 0.0),
            (0.5, 0.5),
            (1.0, 1.0),
            (3.0, 0.0),
            (3.5, 0.0),
            (10.0, 0.0),
            (10.5, 0.0),
        ];
        trail(&mut points, &mut list, col, true, 2.0);
        assert_eq!(
            points,
            vec![(0.0, 0.0), (1.0, 1.0), (3.0, 0.0), (10.0, 0.0), (10.5, 0.0)]
        );
        assert_eq!(list.len(), 1, "one polyline");
        // A single point draws nothing.
        let mut one = vec![(4.0, 4.0)];
        trail(&mut one, &mut list, col, false, 2.0);
        assert_eq!(list.len(), 1);
    }

    #[test]
    fn rectangles_snap_to_whole_pixels_and_skip_non_finite_ones() {
        let mut list = DisplayList::default();
        // [1.4, 3.6) × [2.6, 2.7): columns 1–3, and at least the one row 3.
        fill_rect(&mut list, 1.4, 2.6, 2.2, 0.1, Color::BLACK);
        fill_rect(&mut list, f32::NAN, 0.0, 4.0, 4.0, Color::BLACK);
        fill_rect(&mut list, 0.0, 0.0, f32::INFINITY, 4.0, Color::BLACK);
        assert_eq!(list.len(), 1, "non-finite rectangles are dropped");
        let mut pixmap = tiny_skia::Pixmap::new(6, 6).expect("pixmap");
        pixmap.fill(Color::WHITE);
        let mut raster = crate::render::display_list::RasterScratch::default();
        list.raster_pixmap(&mut pixmap, &mut raster);
        for (i, px) in pixmap.data().chunks_exact(4).enumerate() {
            let (x, y) = (i % 6, i / 6);
            let black = (1..4).contains(&x) && y == 3;
            let want = if black { [0, 0, 0, 255] } else { [255; 4] };
            assert_eq!(px, want, "pixel ({x}, {y})");
        }
    }
}
