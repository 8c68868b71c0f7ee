//! The figures `strider plot` draws and their layout: the ankle figures (two stacked
//! panels, left and right ankle, stance shaded) and the joint figures (the walk's curve over
//! the normative band, stance and swing marked).

use tiny_skia::{ColorU8, Pixmap};

use super::chart::{Axis, Canvas, Key, Panel, INK, LABEL_PX, LEGEND_PX, TICK_PX};
use super::data::{AnkleCurves, AnkleSeries, JointCurves, WalkCurves};
use super::sizes::{FILES, HEIGHT, WIDTH};
use crate::gait::Contact;
use crate::render::text::{Anchor, HAlign, TextRenderer, VAlign};
use crate::skeleton::Side;

/// Renders the figures of [`FILES`], in order, from the walk's curves.
pub(super) fn render(curves: &WalkCurves) -> Vec<(&'static str, Pixmap)> {
    let mut text = TextRenderer::new();
    let knee = JointFigure {
        title: "Knee flexion over the gait cycle",
        joint: "Knee",
        curves: &curves.knee,
        toe_off: curves.toe_off,
        y_label: "",
        walk_label: "",
        norm_label: "normative mean",
        band_label: Some("±1 SD (Fukuchi et al. 2018)"),
    };
    let hip = JointFigure {
        title: "Hip flexion over the gait cycle",
        joint: "Hip",
        curves: &curves.hip,
        toe_off: curves.toe_off,
        ..knee
    };
    let trunk = JointFigure {
        title: "Trunk lean over the gait cycle",
        joint: "Trunk",
        curves: &curves.trunk,
        toe_off: curves.toe_off,
        y_label: "Trunk lean, + forward (°)",
        walk_label: "strider walk (hip–shoulder line)",
        norm_label: "Van Criekinge 2023 thorax",
        band_label: Some("±1 SD of the range (Chung 2010)"),
    };
    let shoulder = JointFigure {
        title: "Arm swing over the gait cycle",
        joint: "Shoulder",
        curves: &curves.shoulder,
        toe_off: curves.toe_off,
        y_label: "Left arm vs trunk line, + forward (°)",
        walk_label: "strider walk (left arm)",
        norm_label: "Van Criekinge 2023, centred",
        band_label: None,
    };
    let elbow = JointFigure {
        title: "Elbow flexion over the gait cycle",
        joint: "Elbow",
        curves: &curves.elbow,
        toe_off: curves.toe_off,
        y_label: "Elbow flexion (°)",
        walk_label: "strider walk (left elbow)",
        norm_label: "Van Criekinge 2023, from 4°",
        band_label: None,
    };
    let ankle = JointFigure {
        title: "Ankle dorsiflexion over the gait cycle",
        joint: "Ankle",
        curves: &curves.ankle,
        toe_off: curves.toe_off,
        y_label: "Ankle dorsiflexion, + toes up (°)",
        walk_label: "strider walk (left ankle, 0 at rest)",
        norm_label: "normative mean",
        band_label: Some("±1 SD (Fukuchi et al. 2018)"),
    };
    let foot_pitch = JointFigure {
        title: "Foot pitch over the gait cycle",
        joint: "Foot",
        curves: &curves.foot_pitch,
        toe_off: curves.toe_off,
        y_label: "Hind-foot pitch, + toe up (°)",
        walk_label: "strider walk (left heel→ball line)",
        norm_label: "normative mean (Fukuchi et al. 2018)",
        band_label: None,
    };
    let pelvis_obliquity = JointFigure {
        title: "Pelvic obliquity over the gait cycle",
        joint: "Pelvis",
        curves: &curves.pelvis_obliquity,
        toe_off: curves.toe_off,
        y_label: "Obliquity, + left side up (°)",
        walk_label: "strider walk (hip line)",
        norm_label: "normative mean (Fukuchi et al. 2018)",
        band_label: None,
    };
    let pelvis_rotation = JointFigure {
        title: "Pelvic rotation over the gait cycle",
        curves: &curves.pelvis_rotation,
        y_label: "Rotation, + left side forward (°)",
        ..pelvis_obliquity
    };
    vec![
        (
            FILES[0],
            ankle_figure(&curves.ankles, Quantity::Velocity, &mut text),
        ),
        (
            FILES[1],
            ankle_figure(&curves.ankles, Quantity::Distance, &mut text),
        ),
        (FILES[2], joint_figure(&knee, &mut text)),
        (FILES[3], joint_figure(&hip, &mut text)),
        (FILES[4], joint_figure(&trunk, &mut text)),
        (FILES[5], joint_figure(&shoulder, &mut text)),
        (FILES[6], joint_figure(&elbow, &mut text)),
        (FILES[7], joint_figure(&ankle, &mut text)),
        (FILES[8], joint_figure(&foot_pitch, &mut text)),
        (FILES[9], joint_figure(&pelvis_obliquity, &mut text)),
        (FILES[10], joint_figure(&pelvis_rotation, &mut text)),
    ]
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Velocity,
    Distance,
}

/// The left foot's colour.
const LEFT: ColorU8 = ColorU8::from_rgba(31, 119, 180, 255);
/// The right foot's colour.
const RIGHT: ColorU8 = ColorU8::from_rgba(217, 95, 2, 255);
/// Secondary text and marks.
const MUTED: ColorU8 = ColorU8::from_rgba(90, 90, 90, 255);
/// Stance shading.
const STANCE: ColorU8 = ColorU8::from_rgba(0, 0, 0, 14);
/// The normative ±1 SD band.
const BAND: ColorU8 = ColorU8::from_rgba(120, 120, 120, 60);
/// The normative mean.
const NORM: ColorU8 = ColorU8::from_rgba(60, 60, 60, 255);

// Layout of the plot area in the figure, pixels.
const MARGIN_LEFT: f32 = 84.0;
const MARGIN_RIGHT: f32 = 28.0;
const PLOT_TOP: f32 = 78.0;
const MARGIN_BOTTOM: f32 = 58.0;
/// Room above each ankle panel for its tag, pixels.
const ANKLE_HEADING: f32 = 20.0;

/// The horizontal axis of each figure of [`FILES`], in order, as [`render`] draws it from
/// `curves`: the pixel columns of the axis's ends and the rows of the plot area.
pub(super) fn axes(curves: &WalkCurves) -> Vec<super::FigureAxis> {
    let t_end = curves.ankles.time.last().copied().unwrap_or(1.0);
    let left = MARGIN_LEFT;
    let right = WIDTH as f32 - MARGIN_RIGHT;
    let bottom = HEIGHT as f32 - MARGIN_BOTTOM;
    FILES
        .iter()
        .enumerate()
        .map(|(k, &name)| {
            if k < 2 {
                // The ankle figures: two panels, from the first's top to the second's bottom.
                super::FigureAxis {
                    name,
                    quantity: super::XQuantity::Time,
                    lo: 0.0,
                    hi: t_end,
                    left,
                    right,
                    top: PLOT_TOP + ANKLE_HEADING,
                    bottom,
                }
            } else {
                super::FigureAxis {
                    name,
                    quantity: super::XQuantity::CyclePercent,
                    lo: 0.0,
                    hi: 100.0,
                    left,
                    right,
                    top: PLOT_TOP + 4.0,
                    bottom,
                }
            }
        })
        .collect()
}

fn ankle_figure(s: &AnkleSeries, q: Quantity, text: &mut TextRenderer) -> Pixmap {
    let mut c = Canvas::new(WIDTH, HEIGHT, text);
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
    let heading = ANKLE_HEADING;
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
    curves: &'a JointCurves,
    /// Toe-off, % of the cycle.
    toe_off: f64,
    /// The vertical axis's label; empty for "<joint> flexion (°)".
    y_label: &'a str,
    /// The walk's legend entry; empty for "strider walk (left <joint>)".
    walk_label: &'a str,
    /// The normative curve's legend entry.
    norm_label: &'a str,
    /// The band's legend entry; `None` draws no band (no SD in the source).
    band_label: Option<&'a str>,
}

fn joint_figure(f: &JointFigure<'_>, text: &mut TextRenderer) -> Pixmap {
    let mut c = Canvas::new(WIDTH, HEIGHT, text);
    let JointCurves {
        pct,
        walk,
        norm_pct,
        mean,
        sd,
    } = f.curves;
    let lo_band: Vec<f64> = mean.iter().zip(sd).map(|(m, s)| m - s).collect();
    let hi_band: Vec<f64> = mean.iter().zip(sd).map(|(m, s)| m + s).collect();
    let (lo, hi) = lo_band
        .iter()
        .chain(&hi_band)
        .chain(walk)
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
    let walk_label = if f.walk_label.is_empty() {
        format!("strider walk (left {})", f.joint.to_lowercase())
    } else {
        f.walk_label.to_string()
    };
    let mut keys = vec![
        (Key::Line(LEFT, 2.4, false), walk_label.as_str()),
        (Key::Line(NORM, 1.6, true), f.norm_label),
    ];
    if let Some(b) = f.band_label {
        keys.push((Key::Swatch(BAND), b));
    }
    c.legend(&keys, PLOT_TOP - 26.0);
    c.vspan(&panel, 0.0, f.toe_off, STANCE);
    c.grid(&panel);
    if f.band_label.is_some() {
        c.band(&panel, norm_pct, &lo_band, &hi_band, BAND);
    }
    c.line(&panel, norm_pct, mean, NORM, 1.6, true);
    c.vline(&panel, f.toe_off, MUTED, 1.2, true);
    c.line(&panel, pct, walk, LEFT, 2.4, false);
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
    let y_label = if f.y_label.is_empty() {
        format!("{} flexion (°)", f.joint)
    } else {
        f.y_label.to_string()
    };
    c.vtext(&y_label, 22.0, 0.5 * (panel.top + panel.bottom), LABEL_PX);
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
