//! The headless pipeline: for each frame index, pose → camera → raster → encode → write.
//!
//! Each frame is a pure function of (scene, index): time is `index / fps`, never an
//! accumulated step. Output goes through an [`crate::encode`] sink:
//!
//! * sinks that take frames in any order (PNG sequence, contact sheet) get them straight
//!   from the rayon workers, one pixmap per worker;
//! * in-order sinks (APNG, GIF, MP4) get them chunk by chunk: a chunk of frames renders in
//!   parallel into a fixed set of pixmaps while the previous chunk is written — from one
//!   thread in index order (MP4), or from all threads nearly in order for sinks that
//!   compress in the caller's thread (APNG, GIF) — so memory stays flat however long the
//!   clip (two chunks of at most 256 MiB together);
//! * the GIF palette is built from a handful of frames spread over the range, rendered
//!   first.
//!
//! The output bytes are independent of the thread count. On an error or an interrupt
//! ([`INTERRUPTED`], set by the command line's SIGINT/SIGTERM handler) the sink is aborted:
//! no temporary or partial file is left.

use std::ops::Range;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;
use tiny_skia::Pixmap;

use crate::camera::Camera;
use crate::encode::{self, EncodeError, Frame, FrameOrder, FrameSink, OutputFormat, SinkOptions};
use crate::gait::plan::Contact;
use crate::gait::WalkPlan;
use crate::motion::{Animator, MotionError};
use crate::render::hud::HudCurves;
use crate::render::{legs_of, ClipData, Footprint, FrameInput, Renderer, Samples};
use crate::scene::{Hud, Scene, Trail};
use crate::skeleton::{Pose, Side, WorldPose};

/// Errors of a render run.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The motion could not be built.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The requested frame range is not inside the scene.
    #[error("--frames {start}..{end}: {why}; the scene has frames 0..{count}")]
    Range {
        /// First frame asked for.
        start: usize,
        /// End (exclusive).
        end: usize,
        /// Frames in the scene.
        count: usize,
        /// What is wrong.
        why: &'static str,
    },
    /// The output could not be opened, encoded or written.
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// A pixmap of the requested size could not be made.
    #[error("cannot allocate a {0}×{1} frame")]
    Alloc(u32, u32),
    /// The run was interrupted (SIGINT/SIGTERM); the partial output was removed.
    #[error("interrupted; the partial output was removed")]
    Interrupted,
}

/// Timings of one run, for the final line and `--stats`.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// Frames written.
    pub frames: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Output format (`png`, `apng`, `gif`, `mp4`, `sheet`).
    pub format: &'static str,
    /// Wall-clock time, seconds.
    pub wall: f64,
    /// CPU time spent posing (summed over workers), seconds.
    pub pose: f64,
    /// CPU time spent rasterising, seconds.
    pub raster: f64,
    /// CPU time spent encoding, seconds.
    pub encode: f64,
    /// Time spent writing files (or piping to ffmpeg), seconds.
    pub write: f64,
    /// Bytes of output written.
    pub bytes: u64,
    /// Peak resident memory of the process (`VmHWM`), bytes; 0 where unknown.
    pub peak_memory: u64,
}

impl Stats {
    /// Frames per second, end to end.
    pub fn fps(&self) -> f64 {
        self.frames as f64 / self.wall.max(1e-9)
    }

    /// One line of JSON.
    pub fn to_json(&self) -> String {
        format!(
            "{{\"frames\":{},\"width\":{},\"height\":{},\"format\":\"{}\",\"wall_s\":{:.6},\
             \"frames_per_s\":{:.1},\"pose_s\":{:.6},\"raster_s\":{:.6},\"encode_s\":{:.6},\
             \"write_s\":{:.6},\"bytes\":{},\"peak_memory_bytes\":{},\"threads\":{}}}",
            self.frames,
            self.width,
            self.height,
            self.format,
            self.wall,
            self.fps(),
            self.pose,
            self.raster,
            self.encode,
            self.write,
            self.bytes,
            self.peak_memory,
            rayon::current_num_threads()
        )
    }
}

/// Peak resident set size of this process (`VmHWM` in `/proc/self/status`), bytes.
pub fn peak_memory() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

/// Set by the signal handler; checked before each frame.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Everything needed to evaluate frames of one scene.
pub struct FrameSource<'a> {
    scene: &'a Scene,
    animator: Animator,
    clip: ClipData,
}

/// Per-worker scratch: reused across frames so a frame allocates nothing new.
pub struct Scratch {
    pixmap: Option<Pixmap>,
    pose: Pose,
    world: WorldPose,
    renderer: Renderer,
}

/// Step of the trajectory and contact samples, s (a 60 Hz grid, finer for faster clips).
fn sample_step(fps: f64) -> f64 {
    (1.0 / fps).min(1.0 / 60.0)
}

/// Knee flexion of `side` at `t` from the plan's targets, degrees: the law of cosines on
/// the hip–ankle distance (what the leg's IK solves exactly).
fn knee_flexion(plan: &WalkPlan, side: Side, t: f64) -> f64 {
    let hip = plan.hip(side, &plan.pelvis(t));
    let d = hip.distance(plan.foot(side, t).ankle);
    let rig = plan.rig(side);
    let (a, b) = (rig.upper_length(), rig.lower_length());
    let inner = ((a * a + b * b - d * d) / (2.0 * a * b))
        .clamp(-1.0, 1.0)
        .acos();
    180.0 - inner.to_degrees()
}

/// The curve HUD's values at the sample times, and an axis that fits one cycle of the
/// walk's steady stretch (its fastest and most flexed part), so it does not depend on the
/// frames rendered.
fn hud_curves(plan: &WalkPlan, s: &Samples, hud: Hud) -> HudCurves {
    let n = s.pelvis.len();
    let speed = |pts: &[DVec3], k: usize| -> f64 {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        if b == a {
            return 0.0;
        }
        pts[a].distance(pts[b]) / ((b - a) as f64 * s.dt)
    };
    let values: Vec<[f64; 2]> = match hud {
        Hud::None => return HudCurves::default(),
        Hud::AnkleSpeed => (0..n)
            .map(|k| [speed(&s.left, k), speed(&s.right, k)])
            .collect(),
        Hud::Knee => (0..n)
            .map(|k| {
                let t = s.time(k);
                [
                    knee_flexion(plan, Side::Left, t),
                    knee_flexion(plan, Side::Right, t),
                ]
            })
            .collect(),
    };
    let p = plan.params();
    let (s0, _) = plan.steady_span();
    let t0 = if s0.is_finite() { s0 } else { plan.origin() };
    let steps = 200;
    let dt = p.t_cycle / steps as f64;
    let peak = (0..=steps)
        .map(|i| {
            let t = t0 + i as f64 * dt;
            match hud {
                Hud::AnkleSpeed => Side::BOTH
                    .iter()
                    .map(|&side| {
                        let a = plan.foot(side, t - 0.5 * s.dt).ankle;
                        let b = plan.foot(side, t + 0.5 * s.dt).ankle;
                        a.distance(b) / s.dt
                    })
                    .fold(0.0f64, f64::max),
                _ => Side::BOTH
                    .iter()
                    .map(|&side| knee_flexion(plan, side, t))
                    .fold(0.0f64, f64::max),
            }
        })
        .fold(0.0f64, f64::max);
    let (axis_max, grid_step) = HudCurves::axis_for(peak);
    HudCurves {
        values,
        axis_max,
        grid_step,
    }
}

/// Builds the per-clip render data for frames `range` of `scene`.
fn clip_data(scene: &Scene, animator: &Animator, range: &Range<usize>) -> ClipData {
    let sk = &scene.skeleton;
    let legs = legs_of(sk);
    let hip_width = match legs {
        [Some(l), Some(r)] => (sk.rest()[l.hip] - sk.rest()[r.hip]).length(),
        _ => 0.0,
    }
    .max(0.05 * sk.height());
    let mut clip = ClipData {
        legs,
        hip_width,
        ..ClipData::default()
    };
    let Some(plan) = animator.plan() else {
        return clip;
    };
    let fps = scene.fps;
    let t_a = range.start as f64 / fps;
    let t_b = range.end.saturating_sub(1) as f64 / fps;
    let o = &scene.overlay;
    let mut back: f64 = 0.0;
    let mut fwd: f64 = 0.0;
    let mut want = false;
    match o.trail {
        Trail::None => {}
        Trail::Seconds(s) => {
            back = back.max(s);
            want = true;
        }
        Trail::All => {
            back = back.max(t_a);
            want = true;
        }
    }
    if o.phase_strip || o.hud != Hud::None {
        back = back.max(0.5 * o.phase_window);
        fwd = fwd.max(0.5 * o.phase_window);
        want = true;
    }
    if want {
        let dt = sample_step(fps);
        let k0 = ((t_a - back) / dt).floor() as i64;
        let k1 = ((t_b + fwd) / dt).ceil() as i64;
        let n = (k1 - k0 + 1).max(0) as usize;
        let mut s = Samples {
            t0: k0 as f64 * dt,
            dt,
            left: Vec::with_capacity(n),
            right: Vec::with_capacity(n),
            pelvis: Vec::with_capacity(n),
            stance: Vec::with_capacity(n),
        };
        for k in k0..=k1 {
            let t = k as f64 * dt;
            let l = plan.foot(Side::Left, t);
            let r = plan.foot(Side::Right, t);
            s.left.push(l.ankle);
            s.right.push(r.ankle);
            s.pelvis.push(plan.pelvis(t).position);
            s.stance
                .push([l.contact != Contact::Swing, r.contact != Contact::Swing]);
        }
        clip.hud = hud_curves(plan, &s, o.hud);
        clip.samples = s;
    }
    if scene.look.footprints {
        for side in Side::BOTH {
            let [heel, _, toe] = plan.foot_points(side);
            // Every plant from the one the foot stands on at t = 0 to the last one that has
            // begun (a standing position before a start shows from the first frame).
            for (t_hs, t_flat) in plan.plants_between(side, 0.0, t_b) {
                let foot = plan.foot(side, t_flat);
                let (Contact::Flat, Some(q)) = (foot.contact, foot.rotation) else {
                    continue;
                };
                let flat = |v: DVec3| DVec3::new(v.x, 0.0, v.z);
                clip.footprints.push(Footprint {
                    t: t_hs,
                    side,
                    heel: flat(foot.ankle + q * heel),
                    toe: flat(foot.ankle + q * toe),
                });
            }
        }
        clip.footprints.sort_by(|a, b| a.t.total_cmp(&b.t));
    }
    clip
}

impl<'a> FrameSource<'a> {
    /// Builds the motion for `scene`, with overlay data for all its frames.
    pub fn new(scene: &'a Scene) -> Result<FrameSource<'a>, PipelineError> {
        FrameSource::for_range(scene, 0..scene.frame_count)
    }

    /// Builds the motion for `scene`, with overlay data for frames `range` only.
    pub fn for_range(
        scene: &'a Scene,
        range: Range<usize>,
    ) -> Result<FrameSource<'a>, PipelineError> {
        let animator = Animator::new(scene)?;
        let clip = clip_data(scene, &animator, &range);
        Ok(FrameSource {
            scene,
            animator,
            clip,
        })
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        self.scene
    }

    /// The motion.
    pub fn animator(&self) -> &Animator {
        &self.animator
    }

    /// The per-clip render data.
    pub fn clip(&self) -> &ClipData {
        &self.clip
    }

    /// Fresh scratch buffers for one worker (the pixmap is made on first use).
    pub fn scratch(&self) -> Result<Scratch, PipelineError> {
        Ok(self.fresh_scratch())
    }

    fn fresh_scratch(&self) -> Scratch {
        Scratch {
            pixmap: None,
            pose: self.scene.skeleton.rest_pose(),
            world: WorldPose::default(),
            renderer: Renderer::new(),
        }
    }

    /// A pixmap of the scene's image size.
    pub fn new_pixmap(&self) -> Result<Pixmap, PipelineError> {
        let img = &self.scene.image;
        Pixmap::new(img.width, img.height).ok_or(PipelineError::Alloc(img.width, img.height))
    }

    /// Poses the figure for frame `index` (time `index / fps`), into `scratch`.
    pub fn pose(&self, index: usize, scratch: &mut Scratch) {
        let t = index as f64 / self.scene.fps;
        let sk = &self.scene.skeleton;
        self.animator.pose_at(sk, t, &mut scratch.pose);
        sk.forward(&scratch.pose, &mut scratch.world);
    }

    /// Calls `draw` with the renderer and the frame input of frame `index` as posed in
    /// `scratch`.
    fn with_input<R>(
        &self,
        index: usize,
        scratch: &mut Scratch,
        draw: impl FnOnce(&mut Renderer, &FrameInput<'_>) -> R,
    ) -> R {
        let t = index as f64 / self.scene.fps;
        let sk = &self.scene.skeleton;
        let follow = self.animator.smoothed_root(sk, t);
        let camera = Camera::new(
            &self.scene.camera,
            &self.scene.image,
            sk.height(),
            Some(follow),
        );
        let input = FrameInput {
            index,
            t,
            image: &self.scene.image,
            look: &self.scene.look,
            overlay: &self.scene.overlay,
            camera: &camera,
            skeleton: sk,
            world: &scratch.world,
            clip: &self.clip,
        };
        draw(&mut scratch.renderer, &input)
    }

    /// Rasterises the frame posed in `scratch` into `pixmap` (of the image's size).
    pub fn raster_into(&self, index: usize, scratch: &mut Scratch, pixmap: &mut Pixmap) {
        self.with_input(index, scratch, |r, input| r.draw(pixmap, input));
    }

    /// Rasterises the frame posed in `scratch` band by band, calling `emit(y0, rows)` with
    /// each band from the top (see [`Renderer::draw_bands`]); the bands together are the
    /// bytes [`raster_into`](Self::raster_into) gives. Stops at `emit`'s first error.
    pub fn raster_bands<E>(
        &self,
        index: usize,
        scratch: &mut Scratch,
        emit: impl FnMut(u32, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        self.with_input(index, scratch, |r, input| r.draw_bands(input, emit))
    }

    /// Renders frame `index` completely; the pixels are in the returned pixmap.
    ///
    /// # Panics
    /// If a pixmap of the image's size cannot be allocated (the scene limits make this an
    /// out-of-memory condition).
    pub fn render<'s>(&self, index: usize, scratch: &'s mut Scratch) -> &'s Pixmap {
        let mut pixmap = match scratch.pixmap.take() {
            Some(p) => p,
            None => self.new_pixmap().expect("a frame-sized pixmap"),
        };
        self.pose(index, scratch);
        self.raster_into(index, scratch, &mut pixmap);
        scratch.pixmap.insert(pixmap)
    }
}

/// Checks a `--frames` range against the scene.
pub fn check_range(range: &Range<usize>, count: usize) -> Result<(), PipelineError> {
    let err = |why| PipelineError::Range {
        start: range.start,
        end: range.end,
        count,
        why,
    };
    if range.start >= range.end {
        return Err(err("the range is empty or reversed"));
    }
    if range.end > count {
        return Err(err("the range ends past the last frame"));
    }
    Ok(())
}

/// Encodes an opaque RGBA pixmap as PNG (fast compression, Up filter), from its bytes.
pub fn encode_png(pixmap: &Pixmap, out: &mut Vec<u8>) -> Result<(), EncodeError> {
    encode::encode_png(&Frame::from_pixmap(pixmap), out)
}

/// Reports progress: a bar on a terminal, plain lines otherwise.
pub trait Progress: Sync {
    /// Called after each finished frame with the number done so far.
    fn tick(&self, done: usize, total: usize);
}

/// No progress output.
pub struct Silent;

impl Progress for Silent {
    fn tick(&self, _done: usize, _total: usize) {}
}

/// What to render and where.
#[derive(Debug, Clone)]
pub struct Job<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Frames to render (half-open).
    pub range: Range<usize>,
    /// Output file or directory.
    pub output: &'a Path,
    /// Output format.
    pub format: OutputFormat,
    /// Frames on a contact sheet, spread evenly over the range (including both ends).
    pub sheet_frames: usize,
}

/// The frame indices a job renders: the whole range, or for a contact sheet
/// `sheet_frames` indices spread evenly over it.
pub fn job_indices(job: &Job<'_>) -> Vec<usize> {
    let r = &job.range;
    if job.format != OutputFormat::Sheet || job.sheet_frames >= r.len() {
        return r.clone().collect();
    }
    let n = job.sheet_frames.max(1);
    if n == 1 {
        return vec![r.start];
    }
    let span = (r.len() - 1) as f64;
    let mut v: Vec<usize> = (0..n)
        .map(|i| r.start + (span * i as f64 / (n - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

fn format_name(f: OutputFormat) -> &'static str {
    match f {
        OutputFormat::PngSequence => "png",
        OutputFormat::Apng => "apng",
        OutputFormat::Gif => "gif",
        OutputFormat::Mp4 => "mp4",
        OutputFormat::Sheet => "sheet",
    }
}

/// Nanosecond counters shared by the workers.
#[derive(Default)]
struct Timers {
    pose: AtomicU64,
    raster: AtomicU64,
}

fn add(c: &AtomicU64, since: Instant) -> Instant {
    let now = Instant::now();
    let n = u64::try_from((now - since).as_nanos()).unwrap_or(u64::MAX);
    c.fetch_add(n, Ordering::Relaxed);
    now
}

/// A pool of worker scratch, so rayon's per-split initialisation reuses buffers (and
/// glyph caches) instead of making new ones.
struct Pool<'s, 'a> {
    source: &'s FrameSource<'a>,
    free: Mutex<Vec<(Scratch, Option<Pixmap>)>>,
}

impl Pool<'_, '_> {
    fn take(&self) -> (Scratch, Option<Pixmap>) {
        let popped = self.free.lock().ok().and_then(|mut v| v.pop());
        match popped {
            Some(s) => s,
            // `scratch` cannot fail; the pixmap is made (and its failure reported) on use.
            None => (self.source.fresh_scratch(), None),
        }
    }

    fn give(&self, s: (Scratch, Option<Pixmap>)) {
        if let Ok(mut v) = self.free.lock() {
            v.push(s);
        }
    }
}

struct Lease<'p, 's, 'a> {
    pool: &'p Pool<'s, 'a>,
    item: Option<(Scratch, Option<Pixmap>)>,
}

impl Drop for Lease<'_, '_, '_> {
    fn drop(&mut self) {
        if let Some(i) = self.item.take() {
            self.pool.give(i);
        }
    }
}

fn check_interrupt() -> Result<(), PipelineError> {
    if INTERRUPTED.load(Ordering::Relaxed) {
        Err(PipelineError::Interrupted)
    } else {
        Ok(())
    }
}

/// Renders a job through its encode sink. On any error or interrupt the sink is aborted
/// (nothing partial is left) and the error returned.
pub fn run(job: &Job<'_>, progress: &dyn Progress) -> Result<Stats, PipelineError> {
    let scene = job.scene;
    check_range(&job.range, scene.frame_count)?;
    check_interrupt()?;
    let started = Instant::now();
    let source = FrameSource::for_range(scene, job.range.clone())?;
    let indices = job_indices(job);
    let timers = Timers::default();
    let pool = Pool {
        source: &source,
        free: Mutex::new(Vec::new()),
    };
    // GIF: the palette comes from a few frames spread over the clip.
    let samples: Vec<Pixmap> = if job.format.needs_sample_frames() {
        let n = indices.len().min(5);
        let picks: Vec<usize> = (0..n)
            .map(|i| indices[(i * (indices.len() - 1)) / (n - 1).max(1)])
            .collect();
        picks
            .par_iter()
            .map(|&i| {
                let mut pix = source.new_pixmap()?;
                render_one(&pool, &timers, i, &mut pix)?;
                Ok::<_, PipelineError>(pix)
            })
            .collect::<Result<_, _>>()?
    } else {
        Vec::new()
    };
    let frames: Vec<Frame<'_>> = samples.iter().map(Frame::from_pixmap).collect();
    let options = SinkOptions {
        fps: scene.fps,
        frame_count: u32::try_from(indices.len()).unwrap_or(u32::MAX),
        first_index: u32::try_from(indices[0]).unwrap_or(u32::MAX),
        ..SinkOptions::default()
    };
    let sink = encode::open_sink(job.format, job.output, &options, &frames)?;
    drop(frames);
    drop(samples);
    let done = AtomicUsize::new(0);
    let total = indices.len();
    let tick = || {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress.tick(n, total);
    };
    let result = match sink.order() {
        FrameOrder::Any => indices.par_iter().try_for_each_init(
            || Lease {
                pool: &pool,
                item: Some(pool.take()),
            },
            |lease, &i| -> Result<(), PipelineError> {
                check_interrupt()?;
                let Some((scratch, pixmap)) = lease.item.as_mut() else {
                    return Ok(());
                };
                if sink.takes_bands() {
                    // Each band goes from the raster to the encoder while it is in cache;
                    // the frame never exists whole.
                    let mut painter = BandPainter {
                        source: &source,
                        index: i,
                        scratch,
                        timers: &timers,
                    };
                    sink.write_bands(frame_index(i), &mut painter)?;
                    tick();
                    return Ok(());
                }
                let mut pix = match pixmap.take() {
                    Some(p) => p,
                    None => source.new_pixmap()?,
                };
                let t = Instant::now();
                source.pose(i, scratch);
                let t = add(&timers.pose, t);
                source.raster_into(i, scratch, &mut pix);
                add(&timers.raster, t);
                let written = sink.write(frame_index(i), &Frame::from_pixmap(&pix));
                *pixmap = Some(pix);
                written?;
                tick();
                Ok(())
            },
        ),
        order @ (FrameOrder::InOrder | FrameOrder::InOrderConcurrent) => in_order(
            &source,
            &pool,
            &timers,
            &indices,
            sink.as_ref(),
            &tick,
            order == FrameOrder::InOrderConcurrent,
        ),
    };
    let result = result.and_then(|()| {
        check_interrupt()?;
        Ok(sink.finish()?)
    });
    let sink_stats = match result {
        Ok(s) => s,
        Err(e) => {
            // A PNG sequence keeps the frames it finished (each complete, renamed into place)
            // and the files that were there before: only temporaries go. Single-file
            // outputs discard their unfinished temporary; an existing file is untouched.
            if job.format == OutputFormat::PngSequence {
                sink.cleanup();
            } else {
                sink.abort();
            }
            return Err(e);
        }
    };
    Ok(Stats {
        frames: done.into_inner(),
        width: scene.image.width,
        height: scene.image.height,
        format: format_name(job.format),
        wall: started.elapsed().as_secs_f64(),
        pose: timers.pose.load(Ordering::Relaxed) as f64 * 1e-9,
        raster: timers.raster.load(Ordering::Relaxed) as f64 * 1e-9,
        encode: sink_stats.encode_seconds,
        write: sink_stats.write_seconds,
        bytes: sink_stats.bytes_written,
        peak_memory: peak_memory(),
    })
}

/// Frame `index` of `source` posed and painted band by band, for sinks that encode bands
/// as they come ([`FrameSink::write_bands`]). Pose and raster time go to `timers` (the
/// time `emit` takes is the sink's, not the raster's).
struct BandPainter<'p, 's, 'a> {
    source: &'p FrameSource<'a>,
    index: usize,
    scratch: &'s mut Scratch,
    timers: &'p Timers,
}

impl encode::BandSource for BandPainter<'_, '_, '_> {
    fn size(&self) -> (u32, u32) {
        let img = &self.source.scene.image;
        (img.width, img.height)
    }

    fn paint(
        &mut self,
        emit: &mut dyn FnMut(&[u8]) -> Result<(), EncodeError>,
    ) -> Result<(), EncodeError> {
        let t = Instant::now();
        self.source.pose(self.index, self.scratch);
        let t = add(&self.timers.pose, t);
        let mut emitting = std::time::Duration::ZERO;
        let result = self
            .source
            .raster_bands(self.index, self.scratch, |_, rows| {
                let e = Instant::now();
                let r = emit(rows);
                emitting += e.elapsed();
                r
            });
        let raster = t.elapsed().saturating_sub(emitting);
        let n = u64::try_from(raster.as_nanos()).unwrap_or(u64::MAX);
        self.timers.raster.fetch_add(n, Ordering::Relaxed);
        result
    }
}

fn frame_index(i: usize) -> u32 {
    u32::try_from(i).unwrap_or(u32::MAX)
}

/// Renders one frame into `pix`.
fn render_one(
    pool: &Pool<'_, '_>,
    timers: &Timers,
    index: usize,
    pix: &mut Pixmap,
) -> Result<(), PipelineError> {
    check_interrupt()?;
    let mut lease = Lease {
        pool,
        item: Some(pool.take()),
    };
    if let Some((scratch, _)) = lease.item.as_mut() {
        let t = Instant::now();
        pool.source.pose(index, scratch);
        let t = add(&timers.pose, t);
        pool.source.raster_into(index, scratch, pix);
        add(&timers.raster, t);
    }
    Ok(())
}

/// Bytes the two chunks of frames of an in-order render may hold between them.
const IN_ORDER_FRAME_BUDGET: usize = 256 << 20;

/// Frames per chunk of an in-order render: two per thread, so every thread has a frame
/// while the previous chunk is written, but no more than keeps both chunks of `width` ×
/// `height` RGBA frames within [`IN_ORDER_FRAME_BUDGET`] (at least one frame a chunk: a
/// 4K frame is 33 MB, the largest allowed 151 MB).
fn in_order_chunk(threads: usize, width: u32, height: u32) -> usize {
    let frame = (width as usize * height as usize * 4).max(1);
    (2 * threads)
        .clamp(2, 32)
        .min(IN_ORDER_FRAME_BUDGET / (2 * frame))
        .max(1)
}

/// In-order sinks: chunks render in parallel into one set of pixmaps while the previous
/// chunk is written, in order, from the other set.
fn in_order(
    source: &FrameSource<'_>,
    pool: &Pool<'_, '_>,
    timers: &Timers,
    indices: &[usize],
    sink: &dyn FrameSink,
    tick: &(dyn Fn() + Sync),
    concurrent: bool,
) -> Result<(), PipelineError> {
    let image = &source.scene().image;
    let chunk = in_order_chunk(rayon::current_num_threads(), image.width, image.height);
    let alloc = |n: usize| -> Result<Vec<Pixmap>, PipelineError> {
        (0..n).map(|_| source.new_pixmap()).collect()
    };
    let n0 = chunk.min(indices.len());
    let mut front = alloc(n0)?;
    let mut back = alloc(chunk.min(indices.len().saturating_sub(n0)))?;
    let render_chunk = |slots: &mut [Pixmap], idx: &[usize]| -> Result<(), PipelineError> {
        slots
            .par_iter_mut()
            .zip(idx.par_iter())
            .try_for_each(|(slot, &i)| render_one(pool, timers, i, slot))
    };
    let write_one = |pix: &Pixmap, i: usize| -> Result<(), PipelineError> {
        check_interrupt()?;
        sink.write(frame_index(i), &Frame::from_pixmap(pix))?;
        tick();
        Ok(())
    };
    let write_chunk = |slots: &[Pixmap], idx: &[usize]| -> Result<(), PipelineError> {
        if concurrent {
            // In order of index as far as the pool's threads allow (rayon splits the chunk
            // into halves): the sink orders the rest.
            slots
                .par_iter()
                .zip(idx.par_iter())
                .try_for_each(|(pix, &i)| write_one(pix, i))
        } else {
            slots
                .iter()
                .zip(idx)
                .try_for_each(|(pix, &i)| write_one(pix, i))
        }
    };
    let chunks: Vec<&[usize]> = indices.chunks(chunk).collect();
    render_chunk(&mut front[..chunks[0].len()], chunks[0])?;
    for k in 0..chunks.len() {
        let cur = chunks[k];
        match chunks.get(k + 1) {
            Some(next) => {
                let (w, r) = rayon::join(
                    || write_chunk(&front[..cur.len()], cur),
                    || render_chunk(&mut back[..next.len()], next),
                );
                w?;
                r?;
                std::mem::swap(&mut front, &mut back);
            }
            None => write_chunk(&front[..cur.len()], cur)?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_order_chunks_are_two_frames_a_thread_within_the_memory_budget() {
        // Default and HD sizes: two frames per thread (at least 2, at most 32).
        assert_eq!(in_order_chunk(2, 640, 480), 4);
        assert_eq!(in_order_chunk(1, 1280, 720), 2);
        assert_eq!(in_order_chunk(64, 320, 240), 32);
        // 4K on 8 threads: 16 frames a chunk would be 1 GB over two chunks; 4 stay in 256 MiB.
        assert_eq!(in_order_chunk(8, 3840, 2160), 4);
        // The largest allowed frame (151 MB): one at a time, even over budget.
        assert_eq!(in_order_chunk(2, 8192, 4608), 1);
        for (t, w, h) in [(2, 640, 480), (8, 3840, 2160), (4, 5000, 3000)] {
            let c = in_order_chunk(t, w, h);
            assert!(c == 1 || 2 * c * (w * h * 4) as usize <= IN_ORDER_FRAME_BUDGET);
        }
    }
}
