//! The headless pipeline: for each frame index, pose → camera → raster → encode → write.
//!
//! Each frame is a pure function of (scene, index): time is `index / fps`, never an
//! accumulated step. Frames render in parallel with rayon, one pixmap and one encode
//! buffer per worker; output is independent of the thread count.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rayon::prelude::*;
use tiny_skia::Pixmap;

use crate::camera::Camera;
use crate::motion::{Animator, MotionError};
use crate::render::Renderer;
use crate::scene::Scene;
use crate::skeleton::{Pose, WorldPose};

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
    /// Writing output failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: String,
        /// The reason.
        source: std::io::Error,
    },
    /// The output path exists and is not a directory.
    #[error("{0}: exists and is not a directory; give a directory for a PNG sequence")]
    NotADirectory(String),
    /// A pixmap of the requested size could not be made.
    #[error("cannot allocate a {0}×{1} frame")]
    Alloc(u32, u32),
    /// The run was interrupted (SIGINT/SIGTERM); frames finished before it are complete.
    #[error("interrupted; no partial files were left")]
    Interrupted,
}

/// Timings of one run, for the final line and `--stats`.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// Frames written.
    pub frames: usize,
    /// Wall-clock time, seconds.
    pub wall: f64,
    /// CPU time spent posing (summed over workers), seconds.
    pub pose: f64,
    /// CPU time spent rasterising, seconds.
    pub raster: f64,
    /// CPU time spent encoding, seconds.
    pub encode: f64,
    /// CPU time spent writing files, seconds.
    pub write: f64,
}

/// Set by the signal handler; checked before each frame.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Everything needed to evaluate frames of one scene.
pub struct FrameSource<'a> {
    scene: &'a Scene,
    animator: Animator,
}

/// Per-worker scratch: reused across frames so a frame allocates nothing new.
pub struct Scratch {
    pixmap: Pixmap,
    pose: Pose,
    world: WorldPose,
    renderer: Renderer,
}

impl<'a> FrameSource<'a> {
    /// Builds the motion for `scene`.
    pub fn new(scene: &'a Scene) -> Result<FrameSource<'a>, PipelineError> {
        Ok(FrameSource {
            scene,
            animator: Animator::new(scene)?,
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

    /// Fresh scratch buffers for one worker.
    pub fn scratch(&self) -> Result<Scratch, PipelineError> {
        let img = &self.scene.image;
        Ok(Scratch {
            pixmap: Pixmap::new(img.width, img.height)
                .ok_or(PipelineError::Alloc(img.width, img.height))?,
            pose: self.scene.skeleton.rest_pose(),
            world: WorldPose::default(),
            renderer: Renderer::new(),
        })
    }

    /// Poses the figure for frame `index` (time `index / fps`), into `scratch`.
    pub fn pose(&self, index: usize, scratch: &mut Scratch) {
        let t = index as f64 / self.scene.fps;
        let sk = &self.scene.skeleton;
        self.animator.pose_at(sk, t, &mut scratch.pose);
        sk.forward(&scratch.pose, &mut scratch.world);
    }

    /// Rasterises the posed frame in `scratch` into its pixmap.
    pub fn raster(&self, index: usize, scratch: &mut Scratch) {
        let t = index as f64 / self.scene.fps;
        let sk = &self.scene.skeleton;
        let follow = self.animator.smoothed_root(sk, t);
        let camera = Camera::new(
            &self.scene.camera,
            &self.scene.image,
            sk.height(),
            Some(follow),
        );
        scratch.renderer.draw(
            &mut scratch.pixmap,
            &self.scene.image,
            &camera,
            sk,
            &scratch.world,
        );
    }

    /// Renders frame `index` completely; the pixels are in the returned pixmap.
    pub fn render<'s>(&self, index: usize, scratch: &'s mut Scratch) -> &'s Pixmap {
        self.pose(index, scratch);
        self.raster(index, scratch);
        &scratch.pixmap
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

/// File name of frame `index` in a PNG sequence: `frame_0000.png` (wider when needed).
pub fn frame_file_name(index: usize) -> String {
    format!("frame_{index:04}.png")
}

/// Encodes an opaque RGBA pixmap as PNG with fast compression, straight from its bytes.
pub fn encode_png(pixmap: &Pixmap, out: &mut Vec<u8>) -> Result<(), png::EncodingError> {
    out.clear();
    let mut enc = png::Encoder::new(&mut *out, pixmap.width(), pixmap.height());
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    let mut w = enc.write_header()?;
    w.write_image_data(pixmap.data())?;
    w.finish()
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

/// Renders `range` of the scene into `dir` as a PNG sequence.
///
/// Every file is written under a temporary name in the same directory and renamed, so an
/// interrupted run never leaves a truncated PNG.
pub fn render_png_sequence(
    scene: &Scene,
    range: Range<usize>,
    dir: &Path,
    progress: &dyn Progress,
) -> Result<Stats, PipelineError> {
    check_range(&range, scene.frame_count)?;
    let source = FrameSource::new(scene)?;
    // Allocate one frame before touching the disk: a size that cannot be had fails here.
    drop(source.scratch()?);
    let created = prepare_dir(dir)?;
    let result = render_frames(&source, range, dir, progress);
    if result.is_err() && created {
        // A directory this run made and left empty goes too (fails harmlessly otherwise).
        let _ = std::fs::remove_dir(dir);
    }
    result
}

fn render_frames(
    source: &FrameSource,
    range: Range<usize>,
    dir: &Path,
    progress: &dyn Progress,
) -> Result<Stats, PipelineError> {
    let scene = source.scene();
    let started = Instant::now();
    let done = AtomicUsize::new(0);
    let total = range.len();
    let times = Mutex::new(Stats::default());
    let first_error: Mutex<Option<PipelineError>> = Mutex::new(None);
    range
        .clone()
        .into_par_iter()
        .try_for_each_init(
            || (source.scratch(), Vec::new(), [Duration::ZERO; 4]),
            |(scratch, buf, acc), index| -> Result<(), ()> {
                let fail = |e: PipelineError| {
                    if let Ok(mut slot) = first_error.lock() {
                        slot.get_or_insert(e);
                    }
                };
                if INTERRUPTED.load(Ordering::Relaxed) {
                    fail(PipelineError::Interrupted);
                    return Err(());
                }
                let scratch = match scratch {
                    Ok(s) => s,
                    Err(_) => {
                        fail(PipelineError::Alloc(scene.image.width, scene.image.height));
                        return Err(());
                    }
                };
                let t0 = Instant::now();
                source.pose(index, scratch);
                let t1 = Instant::now();
                source.raster(index, scratch);
                let t2 = Instant::now();
                if let Err(e) = encode_png(&scratch.pixmap, buf) {
                    fail(PipelineError::Io {
                        path: dir.display().to_string(),
                        source: std::io::Error::other(e),
                    });
                    return Err(());
                }
                let t3 = Instant::now();
                if let Err(e) = write_atomically(dir, &frame_file_name(index), buf) {
                    fail(e);
                    return Err(());
                }
                let t4 = Instant::now();
                acc[0] += t1 - t0;
                acc[1] += t2 - t1;
                acc[2] += t3 - t2;
                acc[3] += t4 - t3;
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress.tick(n, total);
                if n == total || n % 64 == 0 {
                    if let Ok(mut s) = times.lock() {
                        s.pose += acc[0].as_secs_f64();
                        s.raster += acc[1].as_secs_f64();
                        s.encode += acc[2].as_secs_f64();
                        s.write += acc[3].as_secs_f64();
                    }
                    *acc = [Duration::ZERO; 4];
                }
                Ok(())
            },
        )
        .ok();
    if let Ok(mut slot) = first_error.lock() {
        if let Some(e) = slot.take() {
            return Err(e);
        }
    }
    let mut stats = times.into_inner().unwrap_or_default();
    stats.frames = done.into_inner();
    stats.wall = started.elapsed().as_secs_f64();
    Ok(stats)
}

/// Makes the output directory; true when this call created it.
fn prepare_dir(dir: &Path) -> Result<bool, PipelineError> {
    if dir.is_dir() {
        return Ok(false);
    }
    if dir.exists() {
        return Err(PipelineError::NotADirectory(dir.display().to_string()));
    }
    std::fs::create_dir_all(dir).map_err(|source| PipelineError::Io {
        path: dir.display().to_string(),
        source: std::io::Error::new(
            source.kind(),
            format!("cannot create the output directory: {source}"),
        ),
    })?;
    Ok(true)
}

/// Writes `bytes` to `dir/name` through a temporary file and a rename.
pub fn write_atomically(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), PipelineError> {
    let tmp: PathBuf = dir.join(format!(".{name}.tmp"));
    let dst = dir.join(name);
    let io = |path: &Path, source| PipelineError::Io {
        path: path.display().to_string(),
        source,
    };
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        let why = std::io::Error::new(e.kind(), format!("cannot write: {e}"));
        return Err(io(&tmp, why));
    }
    std::fs::rename(&tmp, &dst).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        let why = std::io::Error::new(
            e.kind(),
            format!("cannot rename the finished frame into place: {e}"),
        );
        io(&dst, why)
    })
}
