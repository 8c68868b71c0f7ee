//! Overlays: ankle and pelvis trajectories, the frame/time label, the gait-phase strip and
//! the curve HUD ([`super::hud`]).
//!
//! Trajectories are sampled once per clip on a fixed time grid (`k · dt`, the same for
//! every frame, so a trail never shimmers as frames advance) and drawn in world space
//! through the camera: they stay where the feet went while a following camera glides.

use std::fmt::Write as _;

use glam::DVec3;

use super::canvas::DisplayList;
use super::text::Anchor;
use super::{color, tint, FrameInput, Renderer};
use crate::scene::Trail;
use crate::skeleton::{Leg, Side};

/// Trajectory and contact samples at times `t0 + k · dt`.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    /// Time of sample 0, s (a multiple of `dt`).
    pub t0: f64,
    /// Sample spacing, s.
    pub dt: f64,
    /// Left ankle centre, world, m.
    pub left: Vec<DVec3>,
    /// Right ankle centre, world, m.
    pub right: Vec<DVec3>,
    /// Pelvis (HumanoidRoot) centre, world, m.
    pub pelvis: Vec<DVec3>,
    /// Whether each foot (left, right) is on the ground.
    pub stance: Vec<[bool; 2]>,
}

impl Samples {
    /// Index range of the samples with times in `[a, b]`, clamped to what exists.
    pub fn range(&self, a: f64, b: f64) -> std::ops::Range<usize> {
        let n = self.pelvis.len();
        if n == 0 || self.dt <= 0.0 {
            return 0..0;
        }
        let i = ((a - self.t0) / self.dt).ceil().clamp(0.0, n as f64) as usize;
        let j = (((b - self.t0) / self.dt).floor() + 1.0).clamp(0.0, n as f64) as usize;
        i..j.max(i)
    }

    /// Time of sample `k`, s.
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.dt
    }
}

/// One planted foot, on the ground plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Heel strike, s: the print appears then.
    pub t: f64,
    /// Which foot.
    pub side: Side,
    /// Heel contact point, world, m (y = 0).
    pub heel: DVec3,
    /// Toe tip, world, m (y = 0).
    pub toe: DVec3,
}

/// What the renderer needs about a whole clip, computed once before its frames.
#[derive(Debug, Clone, Default)]
pub struct ClipData {
    /// Leg indices of each side (left, right), when the figure has legs.
    pub legs: [Option<Leg>; 2],
    /// Distance between the hip centres at rest, m (for far-side shading).
    pub hip_width: f64,
    /// Trajectory and contact samples; empty when the figure does not walk.
    pub samples: Samples,
    /// Footprints in heel-strike order.
    pub footprints: Vec<Footprint>,
    /// The curve HUD's values (left, right) at the sample times, and its axis.
    pub hud: super::hud::HudCurves,
}

/// Draws all overlays the scene asks for.
pub(crate) fn draw_overlays(r: &mut Renderer, list: &mut DisplayList, f: &FrameInput<'_>) {
    let o = f.overlay;
    if o.trail != Trail::None && !f.clip.samples.pelvis.is_empty() {
        let s = &f.clip.samples;
        let ui = f.image.height as f32 / 480.0;
        let (from, fade) = match o.trail {
            Trail::Seconds(len) => (f.t - len, true),
            // The whole path starts at time 0, even if samples reach back further.
            _ => (0.0, false),
        };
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
            let range = s.range(from, f.t);
            r.points.clear();
            for p in &pts[range] {
                let q = f.camera.project(*p);
                r.points.push((q.x, q.y));
            }
            let cur = f.camera.project(now(which));
            r.points.push((cur.x, cur.y));
            trail(r, list, col, fade, 2.0 * ui);
            dot(list, cur.x, cur.y, 3.2 * ui, col);
        }
    }
    if o.phase_strip && !f.clip.samples.stance.is_empty() {
        phase_strip(r, list, f);
    }
    if o.hud != crate::scene::Hud::None && !f.clip.hud.values.is_empty() {
        super::hud::draw_hud(r, list, f);
    }
    if o.label {
        label(r, list, f);
    }
}

/// Draws the polyline in `r.points` as a line `width` pixels wide, fading in from its
/// oldest point when `fade` (rasterised from its distance field, see
/// [`super::capsule::polyline`]: a tiny-skia stroke of these thin anti-aliased lines was a
/// fifth of the frame).
pub(super) fn trail(
    r: &mut Renderer,
    list: &mut DisplayList,
    col: crate::scene::Rgba,
    fade: bool,
    width: f32,
) {
    // Drop steps under ~2 px: they cost edges and add nothing visible.
    let mut n = 0;
    for i in 0..r.points.len() {
        let p = r.points[i];
        let keep = n == 0 || i + 1 == r.points.len() || {
            let q = r.points[n - 1];
            (p.0 - q.0).abs() + (p.1 - q.1).abs() >= 2.0
        };
        if keep {
            r.points[n] = p;
            n += 1;
        }
    }
    r.points.truncate(n);
    if n < 2 {
        return;
    }
    let rgb = [f32::from(col.r), f32::from(col.g), f32::from(col.b)];
    let fade = fade && {
        let (a, b) = (r.points[0], r.points[n - 1]);
        (b.0 - a.0).hypot(b.1 - a.1) > 2.0
    };
    let alpha = if fade { 0.9 } else { 0.85 };
    list.polyline(&r.points, width, rgb, alpha, fade);
}

/// A filled dot with a light rim, marking where a trajectory is now.
pub(super) fn dot(list: &mut DisplayList, x: f32, y: f32, rad: f32, col: crate::scene::Rgba) {
    list.disc(x, y, rad, color(col, 1.0));
    list.ring(x, y, rad, 1.2, tint(col, 0.85, 1.0));
}

/// A rectangle snapped to whole pixels: crisp edges, filled directly (see
/// [`super::fill::rect`]; tiny-skia's pipeline for these few translucent rows was a tenth
/// of the frame).
pub(super) fn fill_rect(
    list: &mut DisplayList,
    x: f32,
    y: f32,
    w: f32,
    h: f32,
    c: tiny_skia::Color,
) {
    let (l, t) = (x.round(), y.round());
    let (r, b) = ((x + w).round().max(l + 1.0), (y + h).round().max(t + 1.0));
    if [l, t, r, b].iter().all(|v| v.is_finite()) {
        list.rect(l as i32, t as i32, r as i32, b as i32, c);
    }
}

/// The gait-phase strip along the bottom: one row per foot, solid where it is on the
/// ground (stance), light where it swings, over a window centred on now (the marker).
fn phase_strip(r: &mut Renderer, list: &mut DisplayList, f: &FrameInput<'_>) {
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
                h: super::text::HAlign::Right,
                v: super::text::VAlign::Middle,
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

pub(super) fn rgba_u8(c: crate::scene::Rgba) -> tiny_skia::ColorU8 {
    tiny_skia::ColorU8::from_rgba(c.r, c.g, c.b, c.a)
}

/// `frame 0123   4.10 s` in the top-left corner.
fn label(r: &mut Renderer, list: &mut DisplayList, f: &FrameInput<'_>) {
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
