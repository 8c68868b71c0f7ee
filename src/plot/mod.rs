//! `strider plot`: publication-style figures of a scene's walk, drawn with tiny-skia.
//!
//! * `ankle_velocity.png` — the paper's Fig. 1 (a), (b): forward velocity of the left and
//!   right ankles against time over the first two gait cycles.
//! * `ankle_distance.png` — Fig. 1 (c), (d): distance travelled by each ankle, with the
//!   ease-in/ease-out of every step.
//! * `knee.png`, `hip.png` — the walk's left knee and hip flexion over the normalised
//!   cycle, measured on the posed figure by [`crate::analyze()`], against the normative mean
//!   ±1 SD (`assets/gait/SOURCES.md`), with the walk's toe-off marked.
//! * `trunk.png`, `shoulder.png`, `elbow.png` — the trunk line's lean, the left arm
//!   against the trunk line and the left elbow flexion over the cycle, measured by
//!   [`crate::analyze::upper`], against Van Criekinge et al. 2023's mean curves with
//!   geometric offsets (the trunk with a band from Chung et al. 2010's range SD; the source
//!   has no SD for the arm).
//! * `ankle.png`, `foot_pitch.png`, `pelvis_obliquity.png`, `pelvis_rotation.png` — the
//!   left ankle's dorsiflexion (0 at rest), the left hind foot's pitch, and the pelvis's
//!   hip line (+ left side up, + left side forward), measured by
//!   [`crate::analyze::legs`], against the normative means (the ankle with its ±1 SD).
//!
//! The ankle curves come from the walk plan ([`WalkPlan::foot`]): the targets the legs are
//! solved for, before any `<path>`/`<keyframes>` script. Every figure is [`WIDTH`]×[`HEIGHT`].
//!
//! The module is in three parts: `data` (the curves computed from the walk), `figures`
//! (which figures, their layout and colours) and `chart` (a small chart toolkit: axes,
//! ticks, panels, lines, bands, legend).
//!
//! [`WalkPlan::foot`]: crate::gait::WalkPlan::foot

mod chart;
mod data;
mod error;
mod figures;
mod sizes;

pub use self::error::PlotError;
pub use self::sizes::{CYCLES, FILES, HEIGHT, SAMPLE_RATE, WIDTH};

use std::io::Write;
use std::path::{Path, PathBuf};

use tiny_skia::Pixmap;

pub use self::data::{ankle_series, AnkleCurves, AnkleSeries};

use crate::encode::atomic::write_atomically;
use crate::encode::{encode_png, Frame};
use crate::scene::Scene;

/// Renders the figures of the scene (see the module documentation), in the order of
/// [`FILES`]. Nothing is written.
pub fn render_plots(scene: &Scene) -> Result<Vec<(&'static str, Pixmap)>, PlotError> {
    let curves = data::walk_curves(scene)?;
    Ok(figures::render(&curves))
}

/// What a figure's horizontal axis measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XQuantity {
    /// Scene time, s (the ankle figures: from 0 over the first [`CYCLES`] cycles).
    Time,
    /// The left gait cycle, % from heel strike (the joint figures).
    CyclePercent,
}

/// Where a figure's horizontal axis lies in its image, so a marker can be laid over the
/// PNG at a value: the value `lo` is at pixel column `left`, `hi` at `right`, linearly
/// between; the plot area spans rows `top` to `bottom` (all panels of a figure).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureAxis {
    /// The figure's file name (one of [`FILES`]).
    pub name: &'static str,
    /// What the axis measures.
    pub quantity: XQuantity,
    /// The value at the left end.
    pub lo: f64,
    /// The value at the right end.
    pub hi: f64,
    /// Pixel column of `lo`.
    pub left: f32,
    /// Pixel column of `hi`.
    pub right: f32,
    /// Top row of the plot area, pixels.
    pub top: f32,
    /// Bottom row of the plot area, pixels.
    pub bottom: f32,
}

/// One rendered figure with its horizontal axis.
#[derive(Debug, Clone)]
pub struct Figure {
    /// The figure's file name (one of [`FILES`]).
    pub name: &'static str,
    /// The image, [`WIDTH`]×[`HEIGHT`].
    pub pixmap: Pixmap,
    /// Its horizontal axis.
    pub axis: FigureAxis,
}

/// As [`render_plots`], with each figure's horizontal axis (for laying a marker over it).
pub fn render_figures(scene: &Scene) -> Result<Vec<Figure>, PlotError> {
    let curves = data::walk_curves(scene)?;
    Ok(figures::render(&curves)
        .into_iter()
        .zip(figures::axes(&curves))
        .map(|((name, pixmap), axis)| Figure { name, pixmap, axis })
        .collect())
}

/// Renders the scene's figures and writes them into `dir` (created if missing), each
/// through a temporary file of its own and a rename (the atomic-write routine of every
/// output, `encode::atomic`). Returns the paths written. The motion build and the
/// analysis stop (an error, nothing written) once the thread's current flag
/// ([`crate::pipeline::Cancel::current`]) is set.
pub fn plot_scene(scene: &Scene, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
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
        // Through a temporary and a rename: never a truncated PNG.
        let dst = dir.join(name);
        write_atomically(&dst, |out| out.write_all(&bytes)).map_err(|e| io(&dst, e))?;
        written.push(dst);
    }
    Ok(written)
}
