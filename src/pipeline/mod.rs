//! The headless pipeline: for each frame index, pose → camera → raster → encode → write.
//!
//! Each frame is a pure function of (scene, index): time is `index / fps` (or, for a
//! seamless loop, as the source's [`Timing`] says), never an accumulated step. Output goes through an [`crate::encode`] sink:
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
//! (the job's [`Cancel`], set by the command line's SIGINT/SIGTERM handler) the sink is aborted:
//! no temporary or partial file is left.

pub mod join;
pub mod shard;
mod stats;

use std::ops::Range;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use tiny_skia::Pixmap;

pub use self::join::{join, JoinError, JoinJob};
pub use self::shard::{shard_range, shard_ranges, ShardError, ShardSpec};
pub use self::stats::{peak_memory, Stats};
pub use crate::frame::{FrameError, FrameSource, FrameTimes, Scratch, Timing, TimingError};

use crate::encode::{self, EncodeError, Frame, FrameOrder, FrameSink, OutputFormat, SinkOptions};
use crate::scene::Scene;

/// A cancellation flag shared between a run and whoever may stop it (a signal handler, a
/// UI): cheap to clone, checked by the run before each frame and before finishing.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A flag that is not set.
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// Asks the run to stop; returns whether it had been asked already.
    pub fn cancel(&self) -> bool {
        self.0.swap(true, Ordering::SeqCst)
    }

    /// Whether the run has been asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// `Err(Interrupted)` once cancelled.
    pub fn check(&self) -> Result<(), PipelineError> {
        if self.is_cancelled() {
            Err(PipelineError::Interrupted)
        } else {
            Ok(())
        }
    }

    /// Runs `f` with this flag as the calling thread's current one ([`Cancel::current`]),
    /// then restores the previous one (also when `f` panics). The stages whose signatures
    /// take no flag poll the current one: XML parsing (scene, figure and X3D files), the
    /// X3D importer, [`crate::motion::Animator::new`] and [`crate::plot::plot_scene`].
    /// The command line runs every command inside the scope of its signal handler's flag.
    pub fn scope<R>(&self, f: impl FnOnce() -> R) -> R {
        struct Restore(Option<Cancel>);
        impl Drop for Restore {
            fn drop(&mut self) {
                let previous = self.0.take();
                CURRENT.with(|c| *c.borrow_mut() = previous);
            }
        }
        let previous = CURRENT.with(|c| c.borrow_mut().replace(self.clone()));
        let _restore = Restore(previous);
        f()
    }

    /// The calling thread's current flag: the one of the innermost [`Cancel::scope`]
    /// around the call, else a flag that is never set.
    pub fn current() -> Cancel {
        CURRENT.with(|c| c.borrow().clone()).unwrap_or_default()
    }
}

thread_local! {
    /// The flag of the innermost [`Cancel::scope`] on this thread.
    static CURRENT: std::cell::RefCell<Option<Cancel>> = const { std::cell::RefCell::new(None) };
}

/// Errors of a render run.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The motion could not be built, or a frame could not be allocated.
    #[error(transparent)]
    Frame(#[from] FrameError),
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
    /// The run was interrupted (SIGINT/SIGTERM); the partial output was removed.
    #[error("interrupted; the partial output was removed")]
    Interrupted,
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
    /// Stops the run (it then returns [`PipelineError::Interrupted`] and leaves nothing
    /// partial behind).
    pub cancel: Cancel,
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

/// The frames a GIF's one palette is built from: at most five of `indices` (the frames of
/// the clip, in order), spread evenly from the first to the last. A join of shards
/// ([`join()`]) samples the same ones, so its palette is the one-process render's.
pub fn gif_sample_indices(indices: &[usize]) -> Vec<usize> {
    let n = indices.len().min(5);
    (0..n)
        .map(|i| indices[(i * (indices.len() - 1)) / (n - 1).max(1)])
        .collect()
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

impl Timers {
    fn add(&self, times: FrameTimes) {
        add(&self.pose, times.pose);
        add(&self.raster, times.raster);
    }
}

fn add(c: &AtomicU64, d: Duration) {
    let n = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
    c.fetch_add(n, Ordering::Relaxed);
}

/// A pool of worker scratch, so rayon's per-split initialisation reuses buffers (and
/// glyph caches) instead of making new ones.
struct Pool<'s, 'a> {
    source: &'s FrameSource<'a>,
    /// The run's cancellation flag, checked before each frame.
    cancel: &'s Cancel,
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

/// Renders a job through its encode sink. On any error or interrupt the sink is aborted
/// (nothing partial is left) and the error returned.
pub fn run(job: &Job<'_>, progress: &dyn Progress) -> Result<Stats, PipelineError> {
    check_range(&job.range, job.scene.frame_count)?;
    job.cancel.check()?;
    let started = Instant::now();
    let source = FrameSource::for_range(job.scene, job.range.clone())?;
    run_from(job, &source, progress, started, &SinkOptions::default())
}

/// As [`run`], with the frame source already built (for `job.scene`, with overlay data
/// covering `job.range`), so a caller that wanted the motion's warnings does not build it
/// twice.
pub fn run_with(
    job: &Job<'_>,
    source: &FrameSource<'_>,
    progress: &dyn Progress,
) -> Result<Stats, PipelineError> {
    run_with_options(job, source, progress, &SinkOptions::default())
}

/// As [`run_with`], with the format settings of `options` (GIF, MP4, APNG loop count);
/// its `fps`, `frame_count` and `first_index` are ignored (the run sets them from the
/// job and the source's [`Timing`]). The range is checked against the source's frame
/// count ([`FrameSource::frame_count`]: the scene's, or a seamless loop's).
pub fn run_with_options(
    job: &Job<'_>,
    source: &FrameSource<'_>,
    progress: &dyn Progress,
    options: &SinkOptions,
) -> Result<Stats, PipelineError> {
    check_range(&job.range, source.frame_count())?;
    job.cancel.check()?;
    run_from(job, source, progress, Instant::now(), options)
}

fn run_from(
    job: &Job<'_>,
    source: &FrameSource<'_>,
    progress: &dyn Progress,
    started: Instant,
    base_options: &SinkOptions,
) -> Result<Stats, PipelineError> {
    let scene = job.scene;
    let cancel = &job.cancel;
    if job.format == OutputFormat::Mp4 && source.has_alpha() {
        // Known before any frame: refuse now, not after rendering the clip.
        return Err(EncodeError::Mp4Alpha {
            path: job.output.to_path_buf(),
        }
        .into());
    }
    let indices = job_indices(job);
    if job.format == OutputFormat::Sheet {
        // Known before any frame: refuse a sheet too large to write now, not after
        // rendering its frames.
        encode::check_sheet_fits(
            job.output,
            &encode::SheetOptions::default(),
            u32::try_from(indices.len()).unwrap_or(u32::MAX),
            scene.image.width,
            scene.image.height,
        )?;
    }
    let timers = Timers::default();
    let pool = Pool {
        source,
        cancel,
        free: Mutex::new(Vec::new()),
    };
    // GIF: the palette comes from a few frames spread over the clip.
    let samples: Vec<Pixmap> = if job.format.needs_sample_frames() {
        gif_sample_indices(&indices)
            .par_iter()
            .map(|&i| {
                let mut pix = source.new_pixmap().map_err(PipelineError::from)?;
                render_one(&pool, &timers, i, &mut pix)?;
                Ok::<_, PipelineError>(pix)
            })
            .collect::<Result<_, _>>()?
    } else {
        Vec::new()
    };
    let frames: Vec<Frame<'_>> = samples.iter().map(Frame::from_pixmap).collect();
    let options = SinkOptions {
        fps: source.timing().fps(scene),
        frame_count: u32::try_from(indices.len()).unwrap_or(u32::MAX),
        first_index: u32::try_from(indices[0]).unwrap_or(u32::MAX),
        ..base_options.clone()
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
                cancel.check()?;
                let Some((scratch, pixmap)) = lease.item.as_mut() else {
                    return Ok(());
                };
                if sink.takes_bands() {
                    // Each band goes from the raster to the encoder while it is in cache;
                    // the frame never exists whole.
                    let mut painter = BandPainter {
                        source,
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
                    None => source.new_pixmap().map_err(PipelineError::from)?,
                };
                timers.add(source.render_into(i, scratch, &mut pix));
                let written = sink.write(frame_index(i), &Frame::from_pixmap(&pix));
                *pixmap = Some(pix);
                written?;
                tick();
                Ok(())
            },
        ),
        order @ (FrameOrder::InOrder | FrameOrder::InOrderConcurrent) => in_order(
            source,
            &pool,
            &timers,
            &indices,
            sink.as_ref(),
            &tick,
            order == FrameOrder::InOrderConcurrent,
        ),
    };
    let result = result.and_then(|()| {
        cancel.check()?;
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
        let img = &self.source.scene().image;
        (img.width, img.height)
    }

    fn paint(
        &mut self,
        emit: &mut dyn FnMut(&[u8]) -> Result<(), EncodeError>,
    ) -> Result<(), EncodeError> {
        let mut emitting = Duration::ZERO;
        let times = self
            .source
            .render_bands(self.index, self.scratch, |_, rows| {
                let e = Instant::now();
                let r = emit(rows);
                emitting += e.elapsed();
                r
            })?;
        self.timers.add(FrameTimes {
            pose: times.pose,
            raster: times.raster.saturating_sub(emitting),
        });
        Ok(())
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
    pool.cancel.check()?;
    let mut lease = Lease {
        pool,
        item: Some(pool.take()),
    };
    if let Some((scratch, _)) = lease.item.as_mut() {
        timers.add(pool.source.render_into(index, scratch, pix));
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
    let cancel = pool.cancel;
    let image = &source.scene().image;
    let chunk = in_order_chunk(rayon::current_num_threads(), image.width, image.height);
    let alloc = |n: usize| -> Result<Vec<Pixmap>, PipelineError> {
        (0..n).map(|_| Ok(source.new_pixmap()?)).collect()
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
        cancel.check()?;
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
