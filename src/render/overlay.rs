//! Overlays: ankle and pelvis trajectories, the frame/time label, the gait-phase strip and
//! the curve HUD ([`super::hud`]).
//!
//! Trajectories are sampled once per clip on a fixed time grid (`k · dt`, the same for
//! every frame, so a trail never shimmers as frames advance) and drawn in world space
//! through the camera: they stay where the feet went while a following camera glides.

use std::fmt::Write as _;

use glam::DVec3;

use super::colour::{color, rgba_u8, tint};
use super::display_list::DisplayList;
use super::hud;
use super::input::FrameInput;
use super::marks::{dot, fill_rect, trail, OverlayScratch};
use super::text::{Anchor, HAlign, VAlign};
use crate::scene::{Rgba, Trail};

/// Colour of the route line in the top view.
const ROUTE_COLOUR: Rgba = Rgba::rgb(0x8a, 0x84, 0x78);

/// Draws all overlays the scene asks for.
pub(crate) fn draw_overlays(r: &mut OverlayScratch, list: &mut DisplayList, f: &FrameInput<'_>) {
    let o = f.overlay;
    if !f.clip.route.is_empty() {
        // The route the walk follows, under the trails.
        r.points.clear();
        for p in &f.clip.route {
            let q = f.camera.project(*p);
            r.points.push((q.x, q.y));
        }
        let ui = f.image.height as f32 / 480.0;
        trail(&mut r.points, list, ROUTE_COLOUR, false, 1.5 * ui);
    }
    let has_trail = match o.trail {
        Trail::None => false,
        Trail::Seconds(_) => !f.clip.samples.pelvis.is_empty(),
        Trail::All => !f.clip.path.is_empty(),
    };
    if has_trail {
        let s = &f.clip.samples;
        let ui = f.image.height as f32 / 480.0;
        let now = |which: usize| -> DVec3 {
            match which {
                0 => f.clip.legs[0].map(|l| f.world.pos[l.ankle]),
                1 => f.clip.legs[1].map(|l| f.world.pos[l.ankle]),
                _ => None,
            }
            .unwrap_or(f.world.pos[0])
        };
        let curves = [
            (
                o.ankles && f.clip.legs[0].is_some(),
                &s.left,
                o.left_color,
                0,
            ),
            (
                o.ankles && f.clip.legs[1].is_some(),
                &s.right,
                o.right_color,
                1,
            ),
            (o.pelvis, &s.pelvis, o.pelvis_color, 2),
        ];
        for (on, pts, col, which) in curves {
            if !on {
                continue;
            }
            r.points.clear();
            let fade = match o.trail {
                Trail::Seconds(len) => {
                    for p in &pts[s.range(f.t - len, f.t)] {
                        let q = f.camera.project(*p);
                        r.points.push((q.x, q.y));
                    }
                    true
                }
                // The whole path from time 0, thinned with age (see `trail_grid`).
                _ => {
                    f.clip.path.drawn(f.t, |p| {
                        let q = f.camera.project(p[which]);
                        r.points.push((q.x, q.y));
                    });
                    false
                }
            };
            let cur = f.camera.project(now(which));
            r.points.push((cur.x, cur.y));
            trail(&mut r.points, list, col, fade, 2.0 * ui);
            dot(list, cur.x, cur.y, 3.2 * ui, col);
        }
    }
    if o.phase_strip && !f.clip.samples.stance.is_empty() {
        phase_strip(r, list, f);
    }
    if o.hud != crate::scene::Hud::None && !f.clip.hud.values.is_empty() {
        hud::draw_hud(r, list, f);
    }
    if o.label {
        label(r, list, f);
    }
}

/// The gait-phase strip along the bottom: one row per foot, solid where it is on the
/// ground (stance), light where it swings, over a window centred on now (the marker).
fn phase_strip(r: &mut OverlayScratch, list: &mut DisplayList, f: &FrameInput<'_>) {
    let o = f.overlay;
    let s = &f.clip.samples;
    let (w, h) = (f.image.width as f32, f.image.height as f32);
    let ui = h / 480.0;
    // Small frames keep legible minimums.
    let font = (11.0 * ui).round().max(9.0);
    let margin = (10.0 * ui).round().max(5.0);
    let row_h = (7.0 * ui).round().max(6.0);
    let gap = (4.0 * ui).round().max(3.0);
    let label_w = r.text.measure("right", font).0 as f32 + 2.0 * gap;
    let x0 = margin + label_w;
    let x1 = w - margin;
    if x1 - x0 < 20.0 {
        return;
    }
    let y_bottom = h - margin;
    let y_rows = [y_bottom - 2.0 * row_h - gap, y_bottom - row_h];
    let half = 0.5 * o.phase_window;
    let (ta, tb) = (f.t - half, f.t + half);
    let to_x = |t: f64| x0 + ((t - ta) / (tb - ta)) as f32 * (x1 - x0);
    // A translucent card behind the strip keeps it legible over the ground.
    fill_rect(
        list,
        margin - gap,
        y_rows[0] - gap,
        x1 - margin + 2.0 * gap,
        y_bottom - y_rows[0] + 2.0 * gap,
        tint(f.image.background, 0.5, 0.8),
    );
    let cols = [o.left_color, o.right_color];
    let range = s.range(ta, tb);
    for side in 0..2 {
        let y = y_rows[side];
        fill_rect(list, x0, y, x1 - x0, row_h, tint(cols[side], 0.78, 1.0));
        // Runs of stance samples, each a bar from its first to its last sample time.
        let mut run: Option<f64> = None;
        let mut prev_t = ta;
        for k in range.clone() {
            let tk = s.time(k);
            let on = s.stance[k][side];
            match (on, run) {
                (true, None) => run = Some(tk),
                (false, Some(t_start)) => {
                    let xa = to_x(t_start.max(ta));
                    let xb = to_x(prev_t.min(tb));
                    fill_rect(
                        list,
                        xa,
                        y,
                        (xb - xa).max(1.0),
                        row_h,
                        color(cols[side], 1.0),
                    );
                    run = None;
                }
                _ => {}
            }
            prev_t = tk;
        }
        if let Some(t_start) = run {
            let xa = to_x(t_start.max(ta));
            let xb = to_x(prev_t.min(tb));
            fill_rect(
                list,
                xa,
                y,
                (xb - xa).max(1.0),
                row_h,
                color(cols[side], 1.0),
            );
        }
        let name = if side == 0 { "left" } else { "right" };
        r.text.draw(
            list,
            name,
            x0 - gap,
            y + 0.5 * row_h,
            font,
            rgba_u8(o.text_color),
            Anchor {
                h: HAlign::Right,
                v: VAlign::Middle,
            },
        );
    }
    // Now.
    let xn = to_x(f.t);
    fill_rect(
        list,
        xn - 0.75 * ui,
        y_rows[0] - gap,
        1.5 * ui,
        y_bottom - y_rows[0] + 2.0 * gap,
        color(o.text_color, 1.0),
    );
}

/// `frame 0123   4.10 s` in the top-left corner.
fn label(r: &mut OverlayScratch, list: &mut DisplayList, f: &FrameInput<'_>) {
    let ui = f.image.height as f32 / 480.0;
    let font = (13.0 * ui).round().max(10.0);
    let margin = (10.0 * ui).round().max(5.0);
    r.label.clear();
    let _ = write!(r.label, "frame {:04}   t = {:.2} s", f.index, f.t);
    let text = std::mem::take(&mut r.label);
    r.text.draw(
        list,
        &text,
        margin,
        margin,
        font,
        rgba_u8(f.overlay.text_color),
        Anchor::TOP_LEFT,
    );
    r.label = text;
}
