//! `strider report`: one self-contained, offline HTML page of a scene's walk.
//!
//! The page ([`build_report`]) holds, every image embedded as a `data:` URI (no network, no
//! other file, no script framework):
//!
//! * a frame scrubber: an `<input type=range>` over the clip's frames that shows frame N
//!   (each frame a small embedded PNG) and moves a vertical marker over every figure to
//!   that frame's place on its axis (a small inline script; `index.html#frame=N` opens at
//!   frame N);
//! * the clip as an animated PNG (it plays without any script);
//! * the figures of `strider plot` ([`crate::plot`]): the ankle velocity and distance (the
//!   paper's Fig. 1) and the knee, hip, trunk, arm and elbow curves against their normative
//!   bands;
//! * a contact sheet of the whole scene ([`crate::encode::encode_sheet`]);
//! * the table of `strider analyze` ([`crate::analyze()`]).
//!
//! The page is a pure function of the scene and the options: no time stamp, no path, no
//! hash-map order, numbers in fixed formats, so identical input gives identical bytes.
//!
//! The frames are the scene's own frames at the report's size: frame N of the page is
//! frame N of `strider render --size WxH` of the whole scene. Over the first
//! [`crate::plot::CYCLES`] gait cycles by default (the span of the ankle figures), every
//! k-th frame when more than [`ReportOptions::max_frames`] are asked for (the clip then
//! plays at `fps / k`, in real time).

mod base64;
mod html;

use std::ops::Range;

use rayon::prelude::*;

use crate::analyze::{self, AnalyzeError};
use crate::encode::{self, EncodeError, Frame, SheetOptions};
use crate::frame::{FrameError, FrameSource, Scratch, Timing};
use crate::motion::{Animator, MotionError};
use crate::pipeline::Cancel;
use crate::plot::{self, PlotError};
use crate::scene::Scene;

pub use self::base64::encode as base64_encode;

/// Width of the report's frames when no size is given, pixels (the height keeps the
/// scene's aspect ratio).
pub const DEFAULT_WIDTH: u32 = 320;

/// What the report shows and at which size.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportOptions {
    /// Size of the clip's, the scrubber's and the sheet's frames, pixels; `None` is
    /// [`DEFAULT_WIDTH`] wide at the scene's aspect ratio.
    pub size: Option<(u32, u32)>,
    /// The frames of the clip and the scrubber; `None` is the first
    /// [`crate::plot::CYCLES`] gait cycles (the span of the ankle figures), within the
    /// scene.
    pub frames: Option<Range<usize>>,
    /// Most frames in the clip: a longer range is shown every k-th frame (at least 1).
    pub max_frames: usize,
    /// Frames on the contact sheet, spread evenly over the whole scene (at least 1).
    pub sheet_frames: usize,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            size: None,
            frames: None,
            max_frames: 120,
            sheet_frames: 12,
        }
    }
}

/// Errors of a report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// An option is out of range (a frame range outside the scene, a zero count).
    #[error("{0}")]
    Options(String),
    /// The motion could not be built.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The walk could not be analysed (no walk, too short).
    #[error(transparent)]
    Analyze(#[from] AnalyzeError),
    /// The figures could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A frame could not be rendered.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// A frame, the clip or the sheet could not be encoded.
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// The run was interrupted.
    #[error("interrupted; no report was written")]
    Interrupted,
}

/// The report's frame size for a scene of `width × height` (see [`ReportOptions::size`]).
pub fn default_size(width: u32, height: u32) -> (u32, u32) {
    let h = (f64::from(DEFAULT_WIDTH) * f64::from(height) / f64::from(width.max(1))).round();
    (DEFAULT_WIDTH, (h as u32).clamp(1, crate::scene::MAX_SIDE))
}

/// The frame indices of the clip: `range` every k-th frame, k the smallest step that keeps
/// at most `max_frames` of them.
pub fn clip_indices(range: Range<usize>, max_frames: usize) -> Vec<usize> {
    let step = range.len().div_ceil(max_frames.max(1)).max(1);
    range.step_by(step).collect()
}

/// The `n` indices of a contact sheet spread evenly over `0..count` (both ends included),
/// as `strider render --format sheet` picks them.
fn sheet_indices(count: usize, n: usize) -> Vec<usize> {
    if n >= count {
        return (0..count).collect();
    }
    if n <= 1 {
        return vec![0];
    }
    let span = (count - 1) as f64;
    let mut v: Vec<usize> = (0..n)
        .map(|i| (span * i as f64 / (n - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// One frame of the clip as the page shows it.
#[derive(Debug, Clone)]
pub(crate) struct ClipFrame {
    /// The frame's index in the scene.
    pub index: usize,
    /// Scene time, s.
    pub time: f64,
    /// Place in the left gait cycle, % from heel strike.
    pub cycle_pct: f64,
    /// The frame as a PNG.
    pub png: Vec<u8>,
}

/// Everything the page shows, before it is written out as HTML.
pub(crate) struct Contents {
    pub title: String,
    pub size: (u32, u32),
    pub fps: f64,
    pub clip_fps: f64,
    pub frames: Vec<ClipFrame>,
    pub apng: Vec<u8>,
    pub sheet: Vec<u8>,
    pub sheet_indices: Vec<usize>,
    pub scene_frames: usize,
    pub figures: Vec<(plot::FigureAxis, Vec<u8>)>,
    pub analysis: String,
}

/// Builds the report page of `scene` (see the module documentation): the whole of
/// `index.html`. `title` names the scene on the page (e.g. its file name; nothing else of
/// the caller's, so the same scene gives the same bytes wherever it lies). Renders with
/// rayon's threads; stops with [`ReportError::Interrupted`] once `cancel` is set.
pub fn build_report(
    scene: &Scene,
    title: &str,
    options: &ReportOptions,
    cancel: &Cancel,
) -> Result<String, ReportError> {
    if options.max_frames == 0 {
        return Err(ReportError::Options(
            "--max-frames 0: the clip needs at least one frame".into(),
        ));
    }
    if options.sheet_frames == 0 {
        return Err(ReportError::Options(
            "--sheet-frames 0: a contact sheet needs at least one frame".into(),
        ));
    }
    let mut scene = scene.clone();
    let (w, h) = options
        .size
        .unwrap_or_else(|| default_size(scene.image.width, scene.image.height));
    scene.image.width = w;
    scene.image.height = h;
    let scene = &scene;
    let interrupted = |c: &Cancel| {
        if c.is_cancelled() {
            Err(ReportError::Interrupted)
        } else {
            Ok(())
        }
    };
    let mut animator = Animator::build(scene, cancel).map_err(|e| {
        if cancel.is_cancelled() {
            ReportError::Interrupted
        } else {
            ReportError::Motion(e)
        }
    })?;
    let gait = analyze::analyze_with(scene, &animator, 1)?;
    interrupted(cancel)?;
    let Some(plan) = animator.plan() else {
        return Err(AnalyzeError::NoWalk.into());
    };
    let (t_cycle, origin) = (plan.params().t_cycle, plan.origin());
    let count = scene.frame_count;
    let range = match &options.frames {
        Some(r) => {
            if r.start >= r.end || r.end > count {
                return Err(ReportError::Options(format!(
                    "--frames {}..{}: {}; the scene has frames 0..{count}",
                    r.start,
                    r.end,
                    if r.start >= r.end {
                        "the range is empty or reversed"
                    } else {
                        "the range ends past the last frame"
                    }
                )));
            }
            r.clone()
        }
        None => {
            let end = (plot::CYCLES * t_cycle * scene.fps).ceil() as usize + 1;
            0..end.clamp(1, count.max(1))
        }
    };
    let indices = clip_indices(range, options.max_frames);
    let sheet_at = sheet_indices(count, options.sheet_frames);
    animator
        .check_reach(
            scene,
            indices
                .iter()
                .chain(&sheet_at)
                .map(|&i| Timing::Scene.time(scene, i)),
            cancel,
        )
        .map_err(|e| {
            if cancel.is_cancelled() {
                ReportError::Interrupted
            } else {
                ReportError::Motion(e)
            }
        })?;
    let figures = plot::render_figures(scene)?;
    interrupted(cancel)?;
    // Overlay data (trails, footprints) for the whole scene: the frames are those of a
    // render of the whole scene.
    let source = FrameSource::from_parts(scene, animator, 0..count, Timing::Scene);
    let render = |scratch: &mut Option<Scratch>, i: usize| -> Result<Vec<u8>, ReportError> {
        interrupted(cancel)?;
        // `FrameSource::scratch` cannot fail; its `Result` is for the API's future.
        let Some(scratch) = scratch.as_mut() else {
            return Err(FrameError::Alloc(w, h).into());
        };
        let pixmap = source.render(i, scratch)?;
        Ok(pixmap.data().to_vec())
    };
    // The clip's frames as PNGs (what the scrubber shows and the APNG is made of).
    let pngs: Vec<Vec<u8>> = indices
        .par_iter()
        .map_init(
            || source.scratch().ok(),
            |scratch, &i| {
                let rgba = render(scratch, i)?;
                let mut png = Vec::new();
                encode::encode_png_with(
                    &Frame::new(w, h, &rgba)?,
                    encode::PngFilter::Adaptive,
                    &mut png,
                )?;
                Ok(png)
            },
        )
        .collect::<Result<_, ReportError>>()?;
    let step = if indices.len() > 1 {
        indices[1] - indices[0]
    } else {
        1
    };
    let clip_fps = scene.fps / step as f64;
    let apng = encode::apng_from_pngs(&pngs, (w, h), clip_fps, 0)?;
    let sheet_rgba: Vec<Vec<u8>> = sheet_at
        .par_iter()
        .map_init(|| source.scratch().ok(), |scratch, &i| render(scratch, i))
        .collect::<Result<_, _>>()?;
    let sheet_frames: Vec<Frame<'_>> = sheet_rgba
        .iter()
        .map(|rgba| Frame::new(w, h, rgba))
        .collect::<Result<_, _>>()?;
    let sheet = encode::encode_sheet(&SheetOptions::default(), &sheet_frames)?;
    interrupted(cancel)?;
    let frames = indices
        .iter()
        .zip(pngs)
        .map(|(&index, png)| {
            let time = Timing::Scene.time(scene, index);
            ClipFrame {
                index,
                time,
                cycle_pct: 100.0 * ((time - origin) / t_cycle).rem_euclid(1.0),
                png,
            }
        })
        .collect();
    let figures = figures
        .iter()
        .map(|f| {
            let mut png = Vec::new();
            encode::encode_png_with(
                &Frame::from_pixmap(&f.pixmap),
                encode::PngFilter::Adaptive,
                &mut png,
            )?;
            Ok((f.axis, png))
        })
        .collect::<Result<_, ReportError>>()?;
    let contents = Contents {
        title: title.to_string(),
        size: (w, h),
        fps: scene.fps,
        clip_fps,
        frames,
        apng,
        sheet,
        sheet_indices: sheet_at,
        scene_frames: count,
        figures,
        analysis: gait.to_text(),
    };
    Ok(html::page(&contents))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_indices_step_to_fit() {
        assert_eq!(clip_indices(0..5, 120), vec![0, 1, 2, 3, 4]);
        assert_eq!(clip_indices(0..10, 4), vec![0, 3, 6, 9]);
        assert_eq!(clip_indices(10..16, 3), vec![10, 12, 14]);
        assert_eq!(clip_indices(3..4, 1), vec![3]);
    }

    #[test]
    fn sheet_indices_spread_over_the_scene() {
        assert_eq!(sheet_indices(300, 4), vec![0, 100, 199, 299]);
        assert_eq!(sheet_indices(3, 12), vec![0, 1, 2]);
        assert_eq!(sheet_indices(50, 1), vec![0]);
    }

    #[test]
    fn default_size_keeps_the_aspect() {
        assert_eq!(default_size(640, 480), (320, 240));
        assert_eq!(default_size(1920, 1080), (320, 180));
        assert_eq!(default_size(100, 1), (320, 3));
    }
}
