//! The command line: argument definitions and dispatch. `main.rs` only calls [`main`].

pub mod check;
mod common;
pub use common::{cancel, load_scene, usage, Usage};
pub mod frames;
pub mod ik;
pub mod info;
pub mod join;
pub mod meta;
pub mod outputs;
pub mod plan;
pub mod report;
pub mod validate;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Parser, Subcommand};

use strider::encode::{OutputFormat, SinkOptions};
use strider::pipeline::{self, Progress};
use strider::scene;

use self::frames::{parse_frames, FrameSpec};

/// The exit codes, shown under `--help` (and in the README).
pub const EXIT_CODES: &str = "\
Exit codes:
  0    done
  1    the run failed (one `error: …` line on stderr: a bad scene, an unwritable output, ffmpeg …)
  2    usage error: unknown flags, bad values (--frames 5..x, --size 10, --format jpg,
       --sheet-frames 0, --quality 99 …), a frame range outside the scene, an output path
       that is an input of the run
  130  interrupted (SIGINT/SIGTERM): stops within a second, no partial file is left";

/// strider: realistic human walking from a few locomotion parameters, rendered headless.
#[derive(Debug, Parser)]
#[command(name = "strider", version, about, long_about = None, after_help = EXIT_CODES)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Also allow a scene's `<figure src>` to be a file in DIR (repeatable). By default a
    /// figure must be inside the scene's own directory tree, so a scene from an untrusted
    /// source cannot make strider read a file elsewhere.
    #[arg(long = "figure-dir", value_name = "DIR", global = true)]
    pub figure_dirs: Vec<PathBuf>,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene (or the built-in default walk) to frames, a still, a clip or a sheet.
    #[command(after_help = EXIT_CODES)]
    Render(RenderArgs),
    /// Describe a scene: frames, fps, duration, image size, figure, walk parameters, gait
    /// cycle and steady stretch (what a CI matrix needs to size its shards).
    #[command(after_help = EXIT_CODES)]
    Info(info::InfoArgs),
    /// Solve one limb with its root at the origin (scripting and debugging).
    #[command(after_help = EXIT_CODES)]
    Ik(ik::IkArgs),
    /// Measure a scene's walk: timing, foot slide, clearance, pelvis, knee and hip curves.
    #[command(after_help = EXIT_CODES)]
    Analyze(AnalyzeArgs),
    /// Export a scene's motion (world joint positions per frame) to a file.
    #[command(after_help = EXIT_CODES)]
    Export(ExportArgs),
    /// Plot a scene's walk: ankle velocity and distance (the paper's Fig. 1), knee and hip
    /// flexion against normative curves, as PNG figures.
    #[command(after_help = EXIT_CODES)]
    Plot(PlotArgs),
    /// Write one self-contained, offline HTML page of a scene's walk: the clip, a frame
    /// scrubber that moves a marker over the figures, the figures of `plot`, a contact
    /// sheet and the `analyze` table.
    #[command(after_help = EXIT_CODES)]
    Report(report::ReportArgs),
    /// Render scenes and compare their frames with reference images (golden tests of your
    /// own scenes).
    ///
    /// Exact, within a tolerance, or perceptual; diff images, candidate frames, JSON and
    /// JUnit reports.
    #[command(after_help = check::CHECK_HELP)]
    Check(check::CheckArgs),
    /// Split a scene's frames into shards for a cluster: print the ranges and write a job
    /// file (a Kubernetes Indexed Job, a Slurm array script with a join job, a GitHub
    /// Actions matrix).
    #[command(after_help = EXIT_CODES)]
    Plan(plan::PlanArgs),
    /// Join the PNG frames of a sharded render into the APNG, GIF or MP4 one render would
    /// have written.
    #[command(after_help = EXIT_CODES)]
    Join(join::JoinArgs),
    /// Check scene files without rendering them: every error found (file:line:column),
    /// the warnings a render would print; exit 0 valid, 1 invalid.
    #[command(after_help = validate::VALIDATE_HELP)]
    Validate(validate::ValidateArgs),
    /// Print (or write) an XML Schema (XSD 1.0) of the scene format, for editors that
    /// complete and check scenes.
    #[command(after_help = EXIT_CODES)]
    Schema(meta::SchemaArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    #[command(after_help = EXIT_CODES)]
    Completions(meta::CompletionsArgs),
    /// Print the man page (roff), or write one per command into a directory.
    #[command(after_help = EXIT_CODES)]
    Man(meta::ManArgs),
}

/// Export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// `frame,time,joint,x,y,z` rows, world metres, 6 decimals.
    Csv,
    /// BioVision hierarchy and motion.
    Bvh,
}

/// `strider export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// Scene file (XML).
    pub scene: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: ExportFormat,
    /// Output file; written to a temporary file beside it and renamed, so no partial file
    /// is ever left.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
    /// Frames: `N` (one), `A..B` (A included, B excluded), `A..` or `..B`; default all.
    #[arg(long, value_name = "N|A..B", allow_hyphen_values = true)]
    pub frames: Option<String>,
}

/// The `--frames` value (all frames when absent); a bad one is a usage error.
fn frames_arg(frames: Option<&str>) -> anyhow::Result<FrameSpec> {
    Ok(frames
        .map(parse_frames)
        .transpose()
        .map_err(usage)?
        .unwrap_or(FrameSpec::Span(None, None)))
}

fn export(args: &ExportArgs, figure_dirs: &[PathBuf]) -> anyhow::Result<()> {
    let spec = frames_arg(args.frames.as_deref())?;
    outputs::check_outputs(Some(&args.scene), &[("-o", &args.output)])?;
    let scene = load_scene(Some(&args.scene), figure_dirs)?;
    let range = spec.resolve(scene.frame_count).map_err(usage)?;
    let mut animator = strider::motion::Animator::build(&scene, cancel())?;
    animator.check_reach(
        &scene,
        range.clone().map(|i| i as f64 / scene.fps),
        cancel(),
    )?;
    for w in animator.warnings() {
        eprintln!("{w}");
    }
    match args.format {
        ExportFormat::Csv => write_file_atomically(&args.output, |out| {
            strider::export::csv::write_csv_with(&scene, &animator, range.clone(), cancel(), out)
                .map_err(anyhow::Error::from)
        })?,
        ExportFormat::Bvh => write_file_atomically(&args.output, |out| {
            let sk = &scene.skeleton;
            // Streamed: one pose at a time, whatever the number of frames.
            let pose_of = |k: usize, pose: &mut strider::skeleton::Pose| {
                if cancel().is_cancelled() {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::Interrupted,
                        "interrupted; the partial output was removed",
                    ));
                }
                animator.pose_at(sk, (range.start + k) as f64 / scene.fps, pose);
                Ok(())
            };
            strider::export::bvh::write_bvh_with(sk, range.len(), scene.fps, pose_of, out)
                .map_err(anyhow::Error::from)
        })?,
    }
    eprintln!(
        "exported {} frames of {} to {}",
        range.len(),
        scene.source,
        args.output.display()
    );
    Ok(())
}

/// Streams `write` into a new temporary file beside `path` (unique name, created
/// exclusively), syncs it and renames it to `path`; on any error the temporary file is
/// removed and `path` is untouched. The one atomic-write routine, `encode::atomic`.
fn write_file_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    strider::encode::atomic::write_atomically(path, write)
}

/// `strider analyze`.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// Scene file (XML). Without it, the built-in default scene.
    pub scene: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn analyze(args: &AnalyzeArgs, figure_dirs: &[PathBuf]) -> anyhow::Result<()> {
    let scene = load_scene(args.scene.as_deref(), figure_dirs)?;
    // The motion first, so walk errors keep their own message.
    let animator = strider::motion::Animator::build(&scene, cancel())?;
    let report = strider::analyze::analyze_cancellable(&scene, &animator, 1, cancel())?;
    if args.json {
        println!("{}", report.to_json());
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

/// `strider plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// Scene file (XML). Without it, the built-in default scene.
    pub scene: Option<PathBuf>,
    /// Output directory (created if missing) for `ankle_velocity.png`,
    /// `ankle_distance.png`, `knee.png`, `hip.png`, `trunk.png`, `shoulder.png`,
    /// `elbow.png`, `ankle.png`, `foot_pitch.png`, `pelvis_obliquity.png` and
    /// `pelvis_rotation.png`.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

fn plot(args: &PlotArgs, figure_dirs: &[PathBuf]) -> anyhow::Result<()> {
    let scene = load_scene(args.scene.as_deref(), figure_dirs)?;
    let written = strider::plot::plot_scene(&scene, &args.output)
        .with_context(|| format!("plotting {}", scene.source))?;
    for path in &written {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// `--format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// A PNG sequence in a directory (`OUT/frame_0000.png`, …).
    #[value(alias = "png-sequence", alias = "pngs")]
    Png,
    /// One animated PNG.
    Apng,
    /// One animated GIF.
    Gif,
    /// H.264 MP4 through ffmpeg.
    Mp4,
    /// A contact sheet (one `.png`).
    Sheet,
}

impl FormatArg {
    fn name(self) -> &'static str {
        match self {
            FormatArg::Png => "png",
            FormatArg::Apng => "apng",
            FormatArg::Gif => "gif",
            FormatArg::Mp4 => "mp4",
            FormatArg::Sheet => "sheet",
        }
    }
}

/// `strider render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Scene file (XML). Without it, the built-in default scene is rendered.
    pub scene: Option<PathBuf>,
    /// Output: a directory for a PNG sequence (`OUT/frame_0000.png`, …), a `.png` for one
    /// frame (a still), a `.apng`, `.gif` or `.mp4` file, or (with `--format sheet`) a
    /// `.png` contact sheet.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: PathBuf,
    /// Output format; without it, chosen from OUT (directory → png, one-frame .png → still,
    /// .apng, .gif, .mp4).
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Frames on a contact sheet, spread evenly over the range (at least 1).
    #[arg(long, value_name = "N", default_value_t = 12)]
    pub sheet_frames: usize,
    /// Print timings, bytes written and peak memory as one line of JSON on stderr.
    #[arg(long)]
    pub stats: bool,
    /// Write the `--stats` JSON line to FILE (it must not be an input or the output).
    #[arg(long, value_name = "FILE")]
    pub stats_file: Option<PathBuf>,
    /// `--frames`, `--size`, `--cycles`, `--quality`, `--loop`.
    #[command(flatten)]
    pub shared: common::ClipArgs,
    /// PNG sequence: first remove the `frame_NNNN.png` files in OUT outside the rendered
    /// range (nothing else is touched).
    #[arg(long)]
    pub clean: bool,
    /// Render only shard I of N (0 ≤ I < N) of the frames (of the `--frames` range when
    /// given): a contiguous piece, into a directory output (a PNG sequence; `strider join`
    /// makes the clip). `auto` reads I and N from STRIDER_SHARD_INDEX/STRIDER_SHARD_COUNT,
    /// a Slurm array (SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT) or a Kubernetes Indexed
    /// Job (JOB_COMPLETION_INDEX, with STRIDER_SHARD_COUNT).
    #[arg(long, value_name = "I/N|auto")]
    pub shard: Option<String>,
}

/// Parses `WxH`.
pub fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let Some((w, h)) = s.split_once(['x', 'X']) else {
        return Err(usage(format!(
            "--size `{s}`: expected WxH in pixels, e.g. 1280x720"
        )));
    };
    let side = |x: &str| -> anyhow::Result<u32> {
        match x.trim().parse::<u32>() {
            Ok(v) if (1..=scene::MAX_SIDE).contains(&v) => Ok(v),
            _ => Err(usage(format!(
                "--size `{s}`: `{x}` is not a whole number of pixels from 1 to {}",
                scene::MAX_SIDE
            ))),
        }
    };
    let (w, h) = (side(w)?, side(h)?);
    if u64::from(w) * u64::from(h) > scene::MAX_PIXELS {
        return Err(usage(format!(
            "--size `{s}`: {w}×{h} exceeds the limit of {} pixels per frame",
            scene::MAX_PIXELS
        )));
    }
    Ok((w, h))
}

struct TermProgress {
    bar: Option<indicatif::ProgressBar>,
    every: usize,
}

impl TermProgress {
    fn new(total: usize) -> TermProgress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} frames {per_sec} eta {eta}",
            ) {
                b.set_style(style);
            }
            b
        });
        TermProgress {
            bar,
            every: (total / 10).max(1),
        }
    }
}

impl Progress for TermProgress {
    fn tick(&self, done: usize, total: usize) {
        match &self.bar {
            Some(b) => b.set_position(done as u64),
            // indicatif hides its bar off a terminal (CI): plain lines instead.
            None if done % self.every == 0 && done < total => {
                eprintln!("rendered {done}/{total} frames")
            }
            None => {}
        }
    }
}

impl Drop for TermProgress {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// What `render` writes: a pipeline format, or one PNG still.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    Format(OutputFormat),
    Still,
}

fn is_png_file(path: &Path) -> bool {
    !path.is_dir()
        && path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
}

/// `--shard`: the piece of `range` this shard renders. Only a PNG sequence can be sharded
/// (the join reads its frames), and `--clean` would remove the other shards' frames.
fn shard_of(
    spec: &str,
    range: std::ops::Range<usize>,
    args: &RenderArgs,
) -> anyhow::Result<std::ops::Range<usize>> {
    let spec: pipeline::ShardSpec = spec
        .parse()
        .map_err(|e: pipeline::ShardError| usage(e.to_string()))?;
    let png_dir = match args.format {
        Some(f) => f == FormatArg::Png,
        None => OutputFormat::from_path_and_flag(&args.output, None)
            .is_ok_and(|f| f == OutputFormat::PngSequence),
    };
    if !png_dir {
        return Err(usage(format!(
            "--shard with -o {}: a shard writes PNG frames into a directory (-o DIR); \
             `strider join` then makes the clip",
            args.output.display()
        )));
    }
    if args.clean {
        return Err(usage(
            "--clean with --shard: it would remove the other shards' frames from the shared \
             directory",
        ));
    }
    let (index, count) = spec
        .resolve(|k| std::env::var(k).ok())
        .map_err(|e| usage(e.to_string()))?;
    pipeline::shard_range(range, index, count).map_err(|e| usage(e.to_string()))
}

fn render(args: &RenderArgs, figure_dirs: &[PathBuf]) -> anyhow::Result<()> {
    // Every command-line value first: a usage error costs nothing and writes nothing.
    let spec = frames_arg(args.shared.frames.as_deref())?;
    let size = args.shared.size.as_deref().map(parse_size).transpose()?;
    if args.sheet_frames == 0 {
        return Err(usage(
            "--sheet-frames 0: a contact sheet needs at least one frame",
        ));
    }
    let mut outs: Vec<(&str, &Path)> = vec![("-o", &args.output)];
    if let Some(f) = &args.stats_file {
        outs.push(("--stats-file", f));
    }
    outputs::check_outputs(args.scene.as_deref(), &outs)?;
    let mut scene = load_scene(args.scene.as_deref(), figure_dirs)?;
    if let Some((w, h)) = size {
        scene.image.width = w;
        scene.image.height = h;
    }
    // The motion, built once: unreachable goals and paths are warnings; say them, then
    // render anyway. Without --cycles the range is checked first (it needs no motion).
    let (animator, timing, range) = match args.shared.cycles {
        None => {
            let range = spec.resolve(scene.frame_count).map_err(usage)?;
            let animator = strider::motion::Animator::build(&scene, cancel())?;
            (animator, pipeline::Timing::Scene, range)
        }
        Some(n) => {
            let animator = strider::motion::Animator::build(&scene, cancel())?;
            let timing =
                pipeline::Timing::cycles(&scene, &animator, n).map_err(|e| usage(e.to_string()))?;
            let range = spec.resolve(timing.frame_count(&scene)).map_err(usage)?;
            (animator, timing, range)
        }
    };
    let range = match &args.shard {
        None => range,
        Some(s) => shard_of(s, range, args)?,
    };
    // Reach is checked at the frames rendered only: one frame of a long scene costs one
    // frame's poses, not the scene's.
    let mut animator = animator;
    animator.check_reach(
        &scene,
        range.clone().map(|i| timing.time(&scene, i)),
        cancel(),
    )?;
    let target = if args.format.is_none() && is_png_file(&args.output) {
        if range.len() != 1 {
            return Err(usage(format!(
                "{}: a .png output is one still image, but {} frames were asked for: pass \
                 --frames N for one frame, --format sheet for a contact sheet or --format apng \
                 for an animated PNG, or give a directory for a PNG sequence",
                args.output.display(),
                range.len()
            )));
        }
        Target::Still
    } else {
        let flag = args.format.map(FormatArg::name);
        Target::Format(
            OutputFormat::from_path_and_flag(&args.output, flag)
                .map_err(|e| usage(e.to_string()))?,
        )
    };
    if args.clean && target != Target::Format(OutputFormat::PngSequence) {
        return Err(usage(
            "--clean applies to a PNG sequence (a directory output)",
        ));
    }
    if target == Target::Format(OutputFormat::PngSequence) {
        let (w, h) = (scene.image.width, scene.image.height);
        let count = timing.frame_count(&scene);
        if args.clean {
            let removed = outputs::clean_frames(&args.output, &range)?;
            if removed > 0 {
                eprintln!(
                    "removed {removed} frame file(s) outside {}..{} from {}",
                    range.start,
                    range.end,
                    args.output.display()
                );
            }
        } else if let Some(w) = outputs::stale_frames_warning(&args.output, &range, count, (w, h)) {
            eprintln!("{w}");
        }
    }
    let source = pipeline::FrameSource::from_parts(&scene, animator, range.clone(), timing);
    for w in source.warnings() {
        eprintln!("{w}");
    }
    let stats = match target {
        Target::Still => outputs::write_still(&source, range.start, &args.output)?,
        Target::Format(format) => {
            let job = pipeline::Job {
                scene: &scene,
                range: range.clone(),
                output: &args.output,
                format,
                sheet_frames: args.sheet_frames,
                cancel: cancel().clone(),
            };
            let mut options = SinkOptions::default();
            if let Some(q) = args.shared.quality {
                options.mp4.crf = q;
            }
            options.gif.plays = args.shared.loop_count;
            options.apng_plays = u32::from(args.shared.loop_count);
            let progress = TermProgress::new(pipeline::job_indices(&job).len());
            // No context wrapper: pipeline errors already start with the file (and
            // line:column) they are about, which is what a reader of a CI log looks for first.
            let stats = pipeline::run_with_options(&job, &source, &progress, &options)?;
            drop(progress);
            stats
        }
    };
    eprintln!(
        "rendered {} frames in {:.3} s ({:.0} frames/s) to {}",
        stats.frames,
        stats.wall,
        stats.fps(),
        args.output.display()
    );
    if args.stats {
        eprintln!("{}", stats.to_json());
    }
    if let Some(p) = &args.stats_file {
        strider::encode::atomic::write_atomically(p, |out| {
            use std::io::Write;
            writeln!(out, "{}", stats.to_json()).map_err(anyhow::Error::from)
        })
        .with_context(|| format!("writing --stats-file {}", p.display()))?;
    }
    Ok(())
}

/// How long a command may take to stop after SIGINT/SIGTERM before it is stopped at once.
const GRACE: std::time::Duration = std::time::Duration::from_millis(600);

/// SIGINT/SIGTERM: the work stops at its next check of [`cancel`] (before each frame, each
/// exported frame, every few hundred poses of the motion build), removes its temporaries
/// and exits 130. A stage that has not stopped within [`GRACE`] (a slow frame, a write
/// to an ffmpeg that stopped reading), or a second signal, ends the process at once:
/// ffmpeg is killed, every temporary removed ([`strider::encode::atomic::abandon_outputs`]),
/// exit 130. Installed for every command.
fn install_interrupt_handler() {
    let _ = cancel();
    let _ = ctrlc::set_handler(|| {
        if cancel().cancel() {
            exit_now("interrupted twice");
        }
        std::thread::spawn(|| {
            std::thread::sleep(GRACE);
            exit_now("interrupted");
        });
    });
}

/// Kills the writers this process started, removes its temporaries and exits 130.
fn exit_now(why: &str) -> ! {
    strider::encode::atomic::abandon_outputs();
    eprintln!("error: {why}; exiting now, no partial file left");
    std::process::exit(130);
}

/// The error and its causes, `: `-separated, leaving out a cause whose text the message
/// already contains (many of our messages quote their source, e.g. `path: reason`).
pub fn error_chain(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    // A panic is a bug, not bad input: say so on one `error:` line (outputs are written to
    // temporary names and renamed when complete, so none is left half-written in place).
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string());
        let at = info
            .location()
            .map(|l| format!(" ({}:{})", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "error: internal error, a bug in strider (please report it with the scene): {msg}{at}"
        );
    }));
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    install_interrupt_handler();
    // Inside the handler's flag's scope: the stages that take no flag (XML and X3D
    // parsing, plot) poll it too. `Err(code)`: a command with its own exit codes.
    let dispatched: Result<anyhow::Result<()>, i32> = cancel().scope(|| {
        Ok(match &cli.command {
            Command::Render(a) => render(a, &cli.figure_dirs),
            Command::Info(a) => info::run(a, &cli.figure_dirs),
            Command::Ik(a) => ik::run(a, &mut std::io::stdout().lock()),
            Command::Analyze(a) => analyze(a, &cli.figure_dirs),
            Command::Export(a) => export(a, &cli.figure_dirs),
            Command::Plot(a) => plot(a, &cli.figure_dirs),
            Command::Report(a) => report::run(a, &cli.figure_dirs),
            // Its own exit codes: 1 is a differing frame, 2 any error.
            Command::Check(a) => return Err(check::main(a, &cli.figure_dirs)),
            Command::Plan(a) => plan::run(a, &cli.figure_dirs),
            Command::Join(a) => join::run(a, &cli.figure_dirs),
            // Its own exit codes: 1 is an invalid scene.
            Command::Validate(a) => return Err(validate::main(a, &cli.figure_dirs)),
            Command::Schema(a) => meta::schema(a),
            Command::Completions(a) => meta::completions(a),
            Command::Man(a) => meta::man(a),
        })
    });
    let result = match dispatched {
        Ok(r) => r,
        Err(code) if code != 130 && cancel().is_cancelled() => {
            // validate or check, stopped mid-file: an interruption, not a verdict.
            eprintln!("error: interrupted; no partial file left");
            return 130;
        }
        Err(code) => return code,
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            let chain = error_chain(&e);
            if cancel().is_cancelled() && !chain.contains("interrupted") {
                // A stage stopped by the interruption (ffmpeg killed, a write refused)
                // reports that, not the failure it caused.
                eprintln!("error: interrupted; no partial file left");
            } else {
                eprintln!("error: {chain}");
            }
            if cancel().is_cancelled() {
                130
            } else if e.downcast_ref::<Usage>().is_some() {
                2
            } else {
                1
            }
        }
    }
}
