//! `strider plot`: publication-style figures of a scene's walk, drawn with tiny-skia.
//!
//! * `ankle_velocity.png` — the paper's Fig. 1 (a), (b): forward velocity of the left and
//!   right ankles against time over the first two gait cycles.
//! * `ankle_distance.png` — Fig. 1 (c), (d): distance travelled by each ankle, with the
//!   ease-in/ease-out of every step.
//! * `knee.png`, `hip.png` — the walk's left knee and hip flexion over the normalised
//!   cycle, measured on the posed figure by [`crate::analyze`], against the normative mean
//!   ±1 SD (`assets/gait/SOURCES.md`), with the walk's toe-off marked.
//!
//! The ankle curves come from the walk plan ([`WalkPlan::foot`]): the targets the legs are
//! solved for, before any `<path>`/`<keyframes>` script. Every figure is [`WIDTH`]×[`HEIGHT`].

use std::path::Path;

use tiny_skia::{
    Color, ColorU8, FillRule, FilterQuality, LineCap, LineJoin, Mask, Paint, PathBuilder, Pixmap,
    PixmapPaint, Rect, Stroke, StrokeDash, Transform,
};

use crate::analyze::{self, AnalyzeError};
use crate::encode::{encode_png, EncodeError, Frame};
use crate::gait::{Contact, WalkPlan};
use crate::motion::{Animator, MotionError};
use crate::render::text::{Anchor, HAlign, TextRenderer, VAlign};
use crate::scene::Scene;
use crate::skeleton::Side;

/// Width of every figure, pixels.
pub const WIDTH: u32 = 800;
/// Height of every figure, pixels.
pub const HEIGHT: u32 = 500;
/// Sampling rate of the ankle curves, Hz.
pub const SAMPLE_RATE: f64 = 240.0;
/// Gait cycles shown by the ankle figures.
pub const CYCLES: f64 = 2.0;
/// The files `strider plot` writes, in order.
pub const FILES: [&str; 4] = [
    "ankle_velocity.png",
    "ankle_distance.png",
    "knee.png",
    "hip.png",
];

/// Errors of `strider plot`.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The scene has no walk.
    #[error("the scene has no <walk>: nothing to plot")]
    NoWalk,
    /// The motion could not be built.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The knee and hip curves could not be measured.
    #[error("measuring the knee and hip curves")]
    Analyze(#[from] AnalyzeError),
    /// The output path exists and is not a directory.
    #[error("{0}: exists and is not a directory; give a directory for the plots")]
    NotADirectory(String),
    /// Creating the directory or writing a file failed.
    #[error("{path}: {source}")]
    Write {
        /// The file or directory.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error(transparent)]
    Encode(#[from] EncodeError),
}

/// One ankle's curves, sampled at the times of [`AnkleSeries::time`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AnkleCurves {
    /// Forward (world z) position of the ankle joint centre, m.
    pub z: Vec<f64>,
    /// Forward velocity by central differences of `z`, m/s.
    pub velocity: Vec<f64>,
    /// Distance travelled since the first sample, `z − z(t0)`, m.
    pub distance: Vec<f64>,
    /// The foot's phase at each sample.
    pub contact: Vec<Contact>,
}

/// The data of the ankle figures (Fig. 1 of the paper).
#[derive(Debug, Clone, PartialEq)]
pub struct AnkleSeries {
    /// Sample times, s, from 0 every `1 / SAMPLE_RATE` over [`CYCLES`] cycles.
    pub time: Vec<f64>,
    /// Left then right ankle.
    pub feet: [AnkleCurves; 2],
    /// Cycle duration, s.
    pub t_cycle: f64,
    /// Stance duration, s.
    pub t_stance: f64,
    /// Walking speed, m/s.
    pub velocity: f64,
}

fn walk_plan(animator: &Animator) -> Result<&WalkPlan, PlotError> {
    animator.plan().ok_or(PlotError::NoWalk)
}

/// Samples both ankles of the scene's walk plan at [`SAMPLE_RATE`] over the first
/// [`CYCLES`] gait cycles (t = 0 is the left heel strike).
pub fn ankle_series(scene: &Scene) -> Result<AnkleSeries, PlotError> {
    if scene.walk.is_none() {
        return Err(PlotError::NoWalk);
    }
    let animator = Animator::new(scene)?;
    Ok(plan_series(walk_plan(&animator)?))
}

fn plan_series(plan: &WalkPlan) -> AnkleSeries {
    let p = plan.params();
    let h = 1.0 / SAMPLE_RATE;
    let n = (CYCLES * p.t_cycle * SAMPLE_RATE).round() as usize + 1;
    let time: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
    let feet = Side::BOTH.map(|side| {
        let z_at = |t: f64| plan.foot(side, t).ankle.z;
        // Positions from one sample before to one after, for central differences.
        let zs: Vec<f64> = (0..n + 2).map(|i| z_at((i as f64 - 1.0) * h)).collect();
        let z: Vec<f64> = zs[1..=n].to_vec();
        let velocity = (1..=n)
            .map(|i| (zs[i + 1] - zs[i - 1]) / (2.0 * h))
            .collect();
        let distance = z.iter().map(|v| v - z[0]).collect();
        let contact = time.iter().map(|&t| plan.foot(side, t).contact).collect();
        AnkleCurves {
            z,
            velocity,
            distance,
            contact,
        }
    });
    AnkleSeries {
        time,
        feet,
        t_cycle: p.t_cycle,
        t_stance: p.t_stance,
        velocity: p.velocity,
    }
}

/// Renders the four figures of the scene (see the module documentation), in the order of
/// [`FILES`]. Nothing is written.
pub fn render_plots(scene: &Scene) -> Result<Vec<(&'static str, Pixmap)>, PlotError> {
    if scene.walk.is_none() {
        return Err(PlotError::NoWalk);
    }
    let animator = Animator::new(scene)?;
    let plan = walk_plan(&animator)?;
    let series = plan_series(plan);
    // Sample the figure at ≥ 120 Hz so events and curves are well resolved.
    let per_frame = (120.0 / scene.fps).ceil().max(1.0) as usize;
    let report = analyze::analyze(scene, per_frame)?;
    let toe_off = 100.0 * plan.params().t_stance / plan.params().t_cycle;
    let mut text = TextRenderer::new();
    let norm = analyze::normative();
    let pct: Vec<f64> = (0..report.knee_curve.len())
        .map(|i| 100.0 * i as f64 / (report.knee_curve.len().max(2) - 1) as f64)
        .collect();
    let knee = JointFigure {
        title: "Knee flexion over the gait cycle",
        joint: "Knee",
        pct: &pct,
        walk: &report.knee_curve,
        norm_pct: norm.iter().map(|s| s.pct).collect(),
        mean: norm.iter().map(|s| s.knee).collect(),
        sd: norm.iter().map(|s| s.knee_sd).collect(),
        toe_off,
    };
    let hip = JointFigure {
        title: "Hip flexion over the gait cycle",
        joint: "Hip",
        pct: &pct,
        walk: &report.hip_curve,
        norm_pct: norm.iter().map(|s| s.pct).collect(),
        mean: norm.iter().map(|s| s.hip).collect(),
        sd: norm.iter().map(|s| s.hip_sd).collect(),
        toe_off,
    };
    Ok(vec![
        (
            FILES[0],
            ankle_figure(&series, Quantity::Velocity, &mut text),
        ),
        (
            FILES[1],
            ankle_figure(&series, Quantity::Distance, &mut text),
        ),
        (FILES[2], joint_figure(&knee, &mut text)),
        (FILES[3], joint_figure(&hip, &mut text)),
    ])
}

/// Renders the scene's figures and writes them into `dir` (created if missing), each
/// through a temporary file and a rename. Returns the paths written.
pub fn plot_scene(scene: &Scene, dir: &Path) -> Result<Vec<std::path::PathBuf>, PlotError> {
    if dir.exists() && !dir.is_dir() {
        return Err(PlotError::NotADirectory(dir.display().to_string()));
    }
    let figures = render_plots(scene)?;
    let mut encoded = Vec::with_capacity(figures.len());
    for (name, pixmap) in &figures {
        let mut bytes = Vec::new();
        encode_png(&Frame::from_pixmap(pixmap), &mut bytes)?;
        encoded.push((*name, bytes));
    }
    let io = |path: &Path, source| PlotError::Write {
        path: path.display().to_string(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut written = Vec::new();
    for (name, bytes) in encoded {
        // Through a temporary name and a rename: never a truncated PNG.
        let tmp = dir.join(format!(".{name}.tmp"));
        let dst = dir.join(name);
        if let Err(e) = std::fs::write(&tmp, &bytes).and_then(|()| std::fs::rename(&tmp, &dst)) {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(&dst, e));
        }
        written.push(dst);
    }
    Ok(written)
}

// ---------------------------------------------------------------------------------------
// Figures.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Velocity,
    Distance,
}

const LEFT: ColorU8 = ColorU8::from_rgba(31, 119, 180, 255);
const RIGHT: ColorU8 = ColorU8::from_rgba(217, 95, 2, 255);
const INK: ColorU8 = ColorU8::from_rgba(34, 34, 34, 255);
const MUTED: ColorU8 = ColorU8::from_rgba(90, 90, 90, 255);
const GRID: ColorU8 = ColorU8::from_rgba(230, 230, 230, 255);
const STANCE: ColorU8 = ColorU8::from_rgba(0, 0, 0, 14);
const BAND: ColorU8 = ColorU8::from_rgba(120, 120, 120, 60);
const NORM: ColorU8 = ColorU8::from_rgba(60, 60, 60, 255);

const TITLE_PX: f32 = 19.0;
const LABEL_PX: f32 = 14.0;
const TICK_PX: f32 = 12.0;
const LEGEND_PX: f32 = 13.0;

const MARGIN_LEFT: f32 = 84.0;
const MARGIN_RIGHT: f32 = 28.0;
const PLOT_TOP: f32 = 78.0;
const MARGIN_BOTTOM: f32 = 58.0;

fn ankle_figure(s: &AnkleSeries, q: Quantity, text: &mut TextRenderer) -> Pixmap {
    let mut c = Canvas::new(text);
    let (title, ylabel) = match q {
        Quantity::Velocity => ("Forward velocity of the ankles", "Velocity (m/s)"),
        Quantity::Distance => ("Distance travelled by the ankles", "Distance (m)"),
    };
    let pick = |f: &AnkleCurves| -> Vec<f64> {
        match q {
            Quantity::Velocity => f.velocity.clone(),
            Quantity::Distance => f.distance.clone(),
        }
    };
    let data = [pick(&s.feet[0]), pick(&s.feet[1])];
    let (lo, hi) = data
        .iter()
        .flatten()
        .fold((0.0f64, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
    let t_end = s.time.last().copied().unwrap_or(1.0);
    let x = Axis::exact(0.0, t_end, 9);
    let y = Axis::nice(lo, hi.max(lo + 1e-6), 4);
    c.title(title);
    c.legend(
        &[
            (Key::Line(LEFT, 2.0, false), "left ankle"),
            (Key::Line(RIGHT, 2.0, false), "right ankle"),
            (
                Key::Swatch(ColorU8::from_rgba(0, 0, 0, 28)),
                "stance (foot on the ground)",
            ),
        ],
        PLOT_TOP - 26.0,
    );
    let bottom = HEIGHT as f32 - MARGIN_BOTTOM;
    let heading = 20.0;
    let gap = 14.0;
    let h = (bottom - PLOT_TOP - 2.0 * heading - gap) / 2.0;
    let tags = match q {
        Quantity::Velocity => ["(a) Left ankle", "(b) Right ankle"],
        Quantity::Distance => ["(c) Left ankle", "(d) Right ankle"],
    };
    let mut panels = Vec::new();
    for (k, side) in Side::BOTH.iter().enumerate() {
        let top = PLOT_TOP + heading + k as f32 * (h + heading + gap);
        let panel = Panel {
            left: MARGIN_LEFT,
            top,
            right: WIDTH as f32 - MARGIN_RIGHT,
            bottom: top + h,
            x,
            y,
        };
        let f = &s.feet[side.index()];
        // Stance spans.
        let mut start: Option<f64> = None;
        for (i, &t) in s.time.iter().enumerate() {
            let on = f.contact[i] != Contact::Swing;
            match (on, start) {
                (true, None) => start = Some(t),
                (false, Some(t0)) => {
                    c.vspan(&panel, t0, t, STANCE);
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(t0) = start {
            c.vspan(&panel, t0, t_end, STANCE);
        }
        c.grid(&panel);
        let colour = if k == 0 { LEFT } else { RIGHT };
        if q == Quantity::Velocity {
            // The walking speed, for scale.
            c.hline(&panel, s.velocity, MUTED, 1.0, true);
        }
        c.line(&panel, &s.time, &data[k], colour, 2.0, false);
        c.axes(&panel, k == 1);
        c.text.draw_on(
            &mut c.pixmap,
            tags[k],
            panel.left,
            panel.top - 5.0,
            LABEL_PX,
            INK,
            Anchor {
                h: HAlign::Left,
                v: VAlign::Bottom,
            },
        );
        if q == Quantity::Velocity && k == 0 {
            let label = format!("walking speed {:.2} m/s", s.velocity);
            // Over the first stance, where the ankle is slow.
            let yy = panel.py(s.velocity) - 3.0;
            c.text.draw_on(
                &mut c.pixmap,
                &label,
                panel.left + 6.0,
                yy,
                TICK_PX,
                MUTED,
                Anchor {
                    h: HAlign::Left,
                    v: VAlign::Bottom,
                },
            );
        }
        panels.push(panel);
    }
    let (p0, p1) = (&panels[0], &panels[1]);
    c.vtext(ylabel, 22.0, 0.5 * (p0.top + p1.bottom), LABEL_PX);
    c.text.draw_on(
        &mut c.pixmap,
        "Time (s)",
        0.5 * (p1.left + p1.right),
        HEIGHT as f32 - 8.0,
        LABEL_PX,
        INK,
        Anchor {
            h: HAlign::Center,
            v: VAlign::Bottom,
        },
    );
    c.pixmap
}

struct JointFigure<'a> {
    title: &'a str,
    joint: &'a str,
    pct: &'a [f64],
    walk: &'a [f64],
    norm_pct: Vec<f64>,
    mean: Vec<f64>,
    sd: Vec<f64>,
    toe_off: f64,
}

fn joint_figure(f: &JointFigure<'_>, text: &mut TextRenderer) -> Pixmap {
    let mut c = Canvas::new(text);
    let lo_band: Vec<f64> = f.mean.iter().zip(&f.sd).map(|(m, s)| m - s).collect();
    let hi_band: Vec<f64> = f.mean.iter().zip(&f.sd).map(|(m, s)| m + s).collect();
    let (lo, hi) = lo_band
        .iter()
        .chain(&hi_band)
        .chain(f.walk)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let x = Axis::exact(0.0, 100.0, 6);
    let y = Axis::nice(lo, hi.max(lo + 1e-6), 8);
    let panel = Panel {
        left: MARGIN_LEFT,
        top: PLOT_TOP + 4.0,
        right: WIDTH as f32 - MARGIN_RIGHT,
        bottom: HEIGHT as f32 - MARGIN_BOTTOM,
        x,
        y,
    };
    c.title(f.title);
    let walk_label = format!("strider walk (left {})", f.joint.to_lowercase());
    c.legend(
        &[
            (Key::Line(LEFT, 2.4, false), walk_label.as_str()),
            (Key::Line(NORM, 1.6, true), "normative mean"),
            (Key::Swatch(BAND), "±1 SD (Fukuchi et al. 2018)"),
        ],
        PLOT_TOP - 26.0,
    );
    c.vspan(&panel, 0.0, f.toe_off, STANCE);
    c.grid(&panel);
    c.band(&panel, &f.norm_pct, &lo_band, &hi_band, BAND);
    c.line(&panel, &f.norm_pct, &f.mean, NORM, 1.6, true);
    c.vline(&panel, f.toe_off, MUTED, 1.2, true);
    c.line(&panel, f.pct, f.walk, LEFT, 2.4, false);
    c.axes(&panel, true);
    // Phase labels along the top of the plot.
    let ty = panel.top + 6.0;
    let top_anchor = Anchor {
        h: HAlign::Center,
        v: VAlign::Top,
    };
    c.text.draw_on(
        &mut c.pixmap,
        "stance",
        panel.px(0.5 * f.toe_off),
        ty,
        LEGEND_PX,
        MUTED,
        top_anchor,
    );
    c.text.draw_on(
        &mut c.pixmap,
        "swing",
        panel.px(0.5 * (f.toe_off + 100.0)),
        ty,
        LEGEND_PX,
        MUTED,
        top_anchor,
    );
    c.text.draw_on(
        &mut c.pixmap,
        &format!("toe-off {:.0} %", f.toe_off),
        panel.px(f.toe_off) + 5.0,
        panel.bottom - 6.0,
        TICK_PX,
        MUTED,
        Anchor {
            h: HAlign::Left,
            v: VAlign::Bottom,
        },
    );
    c.vtext(
        &format!("{} flexion (°)", f.joint),
        22.0,
        0.5 * (panel.top + panel.bottom),
        LABEL_PX,
    );
    c.text.draw_on(
        &mut c.pixmap,
        "Gait cycle (% from heel strike)",
        0.5 * (panel.left + panel.right),
        HEIGHT as f32 - 8.0,
        LABEL_PX,
        INK,
        Anchor {
            h: HAlign::Center,
            v: VAlign::Bottom,
        },
    );
    c.pixmap
}

// ---------------------------------------------------------------------------------------
// A small chart toolkit.

/// An axis range with its tick step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    step: f64,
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
    fn exact(lo: f64, hi: f64, target: usize) -> Axis {
        Axis {
            lo,
            hi,
            step: nice_step(hi - lo, target),
        }
    }

    /// `lo..hi` widened to whole steps.
    fn nice(lo: f64, hi: f64, target: usize) -> Axis {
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

    fn ticks(&self) -> Vec<f64> {
        let first = (self.lo / self.step - 1e-9).ceil() as i64;
        let last = (self.hi / self.step + 1e-9).floor() as i64;
        (first..=last).map(|k| k as f64 * self.step).collect()
    }

    fn decimals(&self) -> usize {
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

struct Panel {
    left: f32,
    top: f32,
    right: f32,
    bottom: f32,
    x: Axis,
    y: Axis,
}

impl Panel {
    fn px(&self, x: f64) -> f32 {
        let f = (x - self.x.lo) / (self.x.hi - self.x.lo);
        self.left + f as f32 * (self.right - self.left)
    }

    fn py(&self, y: f64) -> f32 {
        let f = (y - self.y.lo) / (self.y.hi - self.y.lo);
        self.bottom - f as f32 * (self.bottom - self.top)
    }

    fn rect(&self) -> Option<Rect> {
        Rect::from_ltrb(self.left, self.top, self.right, self.bottom)
    }

    fn mask(&self) -> Option<Mask> {
        let mut m = Mask::new(WIDTH, HEIGHT)?;
        let path = PathBuilder::from_rect(self.rect()?);
        m.fill_path(&path, FillRule::Winding, false, Transform::identity());
        Some(m)
    }
}

enum Key {
    Line(ColorU8, f32, bool),
    Swatch(ColorU8),
}

struct Canvas<'t> {
    pixmap: Pixmap,
    text: &'t mut TextRenderer,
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
    fn new(text: &'t mut TextRenderer) -> Canvas<'t> {
        // WIDTH × HEIGHT are small non-zero constants.
        #[allow(clippy::expect_used)]
        let mut pixmap = Pixmap::new(WIDTH, HEIGHT).expect("a figure-sized pixmap");
        pixmap.fill(Color::WHITE);
        Canvas { pixmap, text }
    }

    fn title(&mut self, s: &str) {
        self.text.draw_on(
            &mut self.pixmap,
            s,
            WIDTH as f32 / 2.0,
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
    fn legend(&mut self, entries: &[(Key, &str)], y: f32) {
        let key_w = 26.0;
        let pad = 8.0;
        let spacing = 26.0;
        let widths: Vec<f32> = entries
            .iter()
            .map(|(_, s)| self.text.measure(s, LEGEND_PX).0 as f32)
            .collect();
        let total: f32 = widths.iter().map(|w| key_w + pad + w).sum::<f32>()
            + spacing * (entries.len().saturating_sub(1)) as f32;
        let mut x = (WIDTH as f32 - total) / 2.0;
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
    fn grid(&mut self, p: &Panel) {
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
    fn axes(&mut self, p: &Panel, x_labels: bool) {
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
        let mask = p.mask();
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

    fn line(&mut self, p: &Panel, xs: &[f64], ys: &[f64], colour: ColorU8, w: f32, dash: bool) {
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

    fn hline(&mut self, p: &Panel, y: f64, colour: ColorU8, w: f32, dash: bool) {
        let mut pb = PathBuilder::new();
        let yy = p.py(y).round() + 0.5;
        pb.move_to(p.left, yy);
        pb.line_to(p.right, yy);
        self.stroke_clipped(p, pb, colour, &stroke(w, dash));
    }

    fn vline(&mut self, p: &Panel, x: f64, colour: ColorU8, w: f32, dash: bool) {
        let mut pb = PathBuilder::new();
        let xx = p.px(x).round() + 0.5;
        pb.move_to(xx, p.top);
        pb.line_to(xx, p.bottom);
        self.stroke_clipped(p, pb, colour, &stroke(w, dash));
    }

    /// A shaded band between `lo` and `hi`.
    fn band(&mut self, p: &Panel, xs: &[f64], lo: &[f64], hi: &[f64], colour: ColorU8) {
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
            let mask = p.mask();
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
    fn vspan(&mut self, p: &Panel, x0: f64, x1: f64, colour: ColorU8) {
        let a = p.px(x0.max(p.x.lo)).max(p.left);
        let b = p.px(x1.min(p.x.hi)).min(p.right);
        if let Some(r) = Rect::from_ltrb(a, p.top, b, p.bottom) {
            self.pixmap
                .fill_rect(r, &paint(colour), Transform::identity(), None);
        }
    }

    /// Text rotated a quarter turn anticlockwise (reading upwards), centred on `(cx, cy)`.
    fn vtext(&mut self, s: &str, cx: f32, cy: f32, px: f32) {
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
