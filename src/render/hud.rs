//! The curve HUD: a small chart in the top-right corner plotting a curve of both legs —
//! the ankles' speed (the paper's velocity curves, its Fig. 1) or the knees' flexion —
//! over the phase window centred on now, with now marked and the current values dotted.
//!
//! The values come from the clip's samples (the same time grid as the trajectories), and
//! the axis from the whole walk, not from the frames being rendered: a frame looks the same
//! whatever range it is rendered in.

use std::fmt::Write as _;

use super::colour::{color, rgba_u8, tint};
use super::display_list::DisplayList;
use super::input::FrameInput;
use super::marks::{dot, fill_rect, trail, OverlayScratch};
use super::text::{Anchor, HAlign, VAlign};
use crate::scene::Hud;

// The HUD's per-clip curves, at their path here (they are defined with the clip data).
pub use super::input::HudCurves;

/// Draws the HUD (only called when the scene asks for one and the clip has its values).
pub(crate) fn draw_hud(r: &mut OverlayScratch, list: &mut DisplayList, f: &FrameInput<'_>) {
    let o = f.overlay;
    let s = &f.clip.samples;
    let hud = &f.clip.hud;
    let (w, h) = (f.image.width as f32, f.image.height as f32);
    let ui = h / 480.0;
    let font = (10.0 * ui).round().max(8.0);
    let margin = (10.0 * ui).round().max(5.0);
    let gap = (4.0 * ui).round().max(3.0);
    // The card: a third of the width, at least 120 px if the frame has them.
    let card_w = (0.34 * w).max(120.0_f32.min(w - 2.0 * margin));
    let card_h = (0.2 * h).max(60.0_f32.min(h - 2.0 * margin));
    let (cx0, cy0) = (w - margin - card_w, margin);
    if card_w < 60.0 || card_h < 40.0 {
        return;
    }
    fill_rect(
        list,
        cx0,
        cy0,
        card_w,
        card_h,
        tint(f.image.background, 0.5, 0.85),
    );
    let (title, unit) = match o.hud {
        Hud::AnkleSpeed => ("ankle speed", "m/s"),
        Hud::Knee => ("knee flexion", "°"),
        Hud::None => return,
    };
    let ink = rgba_u8(o.text_color);
    r.text.draw(
        list,
        title,
        cx0 + gap,
        cy0 + gap,
        font,
        ink,
        Anchor::TOP_LEFT,
    );
    // The plot area, right of the axis labels and under the title.
    let label_w = r.text.measure("0.00", font).0 as f32 + gap;
    let px0 = cx0 + gap + label_w;
    let px1 = cx0 + card_w - gap;
    // Under the title, with room for the top grid value's half height.
    let py0 = cy0 + gap + 1.6 * font + gap;
    let py1 = cy0 + card_h - gap;
    if px1 - px0 < 20.0 || py1 - py0 < 15.0 {
        return;
    }
    let half = 0.5 * o.phase_window;
    let (ta, tb) = (f.t - half, f.t + half);
    let to_x = |t: f64| px0 + ((t - ta) / (tb - ta)) as f32 * (px1 - px0);
    let to_y = |v: f64| py1 - (v / hud.axis_max).clamp(0.0, 1.0) as f32 * (py1 - py0);
    // Grid lines with their values.
    let grid = tint(o.text_color, 0.8, 0.5);
    let mut v = 0.0;
    while v <= hud.axis_max + 1e-9 {
        let y = to_y(v);
        fill_rect(list, px0, y - 0.5, px1 - px0, 1.0, grid);
        r.label.clear();
        if hud.grid_step < 1.0 - 1e-9 {
            let _ = write!(r.label, "{v:.1}");
        } else {
            let _ = write!(r.label, "{v:.0}");
        }
        let text = std::mem::take(&mut r.label);
        r.text.draw(
            list,
            &text,
            px0 - gap,
            y,
            font,
            ink,
            Anchor {
                h: HAlign::Right,
                v: VAlign::Middle,
            },
        );
        r.label = text;
        v += hud.grid_step;
    }
    r.text.draw(
        list,
        unit,
        cx0 + card_w - gap,
        cy0 + gap,
        font,
        ink,
        Anchor::TOP_RIGHT,
    );
    // Both legs' curves over the window, and where they are now.
    let range = s.range(ta, tb);
    let now = s.range(f.t, f.t);
    let cols = [o.left_color, o.right_color];
    for (side, &col) in cols.iter().enumerate() {
        r.points.clear();
        for k in range.clone() {
            if let Some(v) = hud.at(k) {
                r.points.push((to_x(s.time(k)), to_y(v[side])));
            }
        }
        trail(&mut r.points, list, col, false, 1.6 * ui);
        if let Some((k, v)) = now.clone().next().and_then(|k| Some((k, hud.at(k)?))) {
            dot(list, to_x(s.time(k)), to_y(v[side]), 2.6 * ui, col);
        }
    }
    // Now.
    let xn = to_x(f.t);
    fill_rect(
        list,
        xn - 0.5 * ui,
        py0,
        ui.max(1.0),
        py1 - py0,
        color(o.text_color, 0.8),
    );
}
