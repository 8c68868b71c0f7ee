//! The command line: argument definitions and dispatch. `main.rs` only calls [`main`].

pub mod ik;

use std::io::IsTerminal;
use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};

use strider::encode::OutputFormat;
use strider::pipeline::{self, Progress};
use strider::scene::{self, Scene};

/// strider: realistic human walking from a few locomotion parameters, rendered headless.
#[derive(Debug, Parser)]
#[command(name = "strider", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene (or the built-in default walk) to frames.
    Render(RenderArgs),
    /// Solve one limb with its root at the origin (scripting and debugging).
    Ik(ik::IkArgs),
    /// Measure a scene's walk: timing, foot slide, clearance, pelvis, knee and hip curves.
    Analyze(AnalyzeArgs),
    /// Export a scene's motion (world joint positions per frame) to a file.
    Export(ExportArgs),
    /// Plot a scene's walk: ankle velocity and distance (the paper's Fig. 1), knee and hip
    /// flexion against normative curves, as PNG figures.
    Plot(PlotArgs),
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
    /// Half-open frame range A..B (A included, B excluded), e.g. `0..240`.
    #[arg(long, value_name = "A..B", allow_hyphen_values = true)]
    pub frames: Option<String>,
}

fn export(args: &ExportArgs) -> anyhow::Result<()> {
    let scene = load_scene(Some(&args.scene))?;
    let range = match &args.frames {
        Some(f) => parse_range(f)?,
        None => 0..scene.frame_count,
    };
    pipeline::check_range(&range, scene.frame_count)?;
    let animator = strider::motion::Animator::new(&scene)?;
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
            let poses: Vec<strider::skeleton::Pose> = range
                .clone()
                .map(|i| {
                    let mut pose = sk.rest_pose();
                    animator.pose_at(sk, i as f64 / scene.fps, &mut pose);
                    pose
                })
                .collect();
            strider::export::bvh::write_bvh(sk, &poses, scene.fps, out).map_err(anyhow::Error::from)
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

fn analyze(args: &AnalyzeArgs) -> anyhow::Result<()> {
    let scene = load_scene(args.scene.as_deref())?;
    // The motion first, so walk errors keep their own message.
    let animator = strider::motion::Animator::new(&scene)?;
    let report = strider::analyze::analyze_with(&scene, &animator, 1)?;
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
    /// `ankle_distance.png`, `knee.png`, `hip.png`, `trunk.png`, `shoulder.png` and
    /// `elbow.png`.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

fn plot(args: &PlotArgs) -> anyhow::Result<()> {
    let scene = load_scene(args.scene.as_deref())?;
    let written = strider::plot::plot_scene(&scene, &args.output)
        .with_context(|| format!("plotting {}", scene.source))?;
    for path in &written {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// `strider render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Scene file (XML). Without it, the built-in default scene is rendered.
    pub scene: Option<PathBuf>,
    /// Output: a directory for a PNG sequence (`OUT/frame_0000.png`, …), or a `.apng`,
    /// `.gif` or `.mp4` file, or (with `--format sheet`) a `.png` contact sheet.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: PathBuf,
    /// Output format; without it, chosen from OUT (directory → png, .apng, .gif, .mp4).
    #[arg(long, value_name = "png|apng|gif|mp4|sheet")]
    pub format: Option<String>,
    /// Frames on a contact sheet, spread evenly over the range.
    #[arg(long, value_name = "N", default_value_t = 12)]
    pub sheet_frames: usize,
    /// Print timings and peak memory as one line of JSON on stderr, or write it to FILE.
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    pub stats: Option<PathBuf>,
    /// Half-open frame range A..B (A included, B excluded), e.g. `0..240`.
    #[arg(long, value_name = "A..B", allow_hyphen_values = true)]
    pub frames: Option<String>,
    /// Image size WxH in pixels, overriding the scene's, e.g. `1280x720`.
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
}

/// Parses `A..B` (half-open).
pub fn parse_range(s: &str) -> anyhow::Result<Range<usize>> {
    let Some((a, b)) = s.split_once("..") else {
        bail!("--frames `{s}`: expected A..B, e.g. 0..240 (A included, B excluded)");
    };
    let num = |x: &str, which: &str| -> anyhow::Result<usize> {
        x.trim().parse::<usize>().map_err(|_| {
            anyhow::anyhow!("--frames `{s}`: {which} `{x}` is not a whole number ≥ 0; expected A..B, e.g. 0..240")
        })
    };
    let (a, b) = (num(a, "start")?, num(b, "end")?);
    if a >= b {
        bail!("--frames `{s}`: the range is empty or reversed; A must be less than B");
    }
    Ok(a..b)
}

/// Parses `WxH`.
pub fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let Some((w, h)) = s.split_once(['x', 'X']) else {
        bail!("--size `{s}`: expected WxH in pixels, e.g. 1280x720");
    };
    let side = |x: &str| -> anyhow::Result<u32> {
        match x.trim().parse::<u32>() {
            Ok(v) if (1..=scene::MAX_SIDE).contains(&v) => Ok(v),
            _ => bail!(
                "--size `{s}`: `{x}` is not a whole number of pixels from 1 to {}",
                scene::MAX_SIDE
            ),
        }
    };
    let (w, h) = (side(w)?, side(h)?);
    if u64::from(w) * u64::from(h) > scene::MAX_PIXELS {
        bail!(
            "--size `{s}`: {w}×{h} exceeds the limit of {} pixels per frame",
            scene::MAX_PIXELS
        );
    }
    Ok((w, h))
}

/// Loads the scene argument or the built-in scene.
pub fn load_scene(path: Option<&Path>) -> anyhow::Result<Scene> {
    match path {
        Some(p) => Ok(scene::load(p)?),
        None => Ok(scene::builtin()),
    }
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

fn render(args: &RenderArgs) -> anyhow::Result<()> {
    let mut scene = load_scene(args.scene.as_deref())?;
    if let Some(s) = &args.size {
        let (w, h) = parse_size(s)?;
        scene.image.width = w;
        scene.image.height = h;
    }
    let range = match &args.frames {
        Some(f) => parse_range(f)?,
        None => 0..scene.frame_count,
    };
    pipeline::check_range(&range, scene.frame_count)?;
    if args.sheet_frames == 0 {
        bail!("--sheet-frames 0: a contact sheet needs at least one frame");
    }
    let format = OutputFormat::from_path_and_flag(&args.output, args.format.as_deref())?;
    // The motion, built once: unreachable goals and paths are warnings; say them, then
    // render anyway.
    let source = pipeline::FrameSource::for_range(&scene, range.clone())?;
    for w in source.animator().warnings() {
        eprintln!("{w}");
    }
    let job = pipeline::Job {
        scene: &scene,
        range: range.clone(),
        output: &args.output,
        format,
        sheet_frames: args.sheet_frames,
        cancel: cancel().clone(),
    };
    let progress = TermProgress::new(pipeline::job_indices(&job).len());
    // No context wrapper: pipeline errors already start with the file (and line:column)
    // they are about, which is what a reader of a CI log looks for first.
    let stats = pipeline::run_with(&job, &source, &progress)?;
    drop(progress);
    eprintln!(
        "rendered {} frames in {:.3} s ({:.0} frames/s) to {}",
        stats.frames,
        stats.wall,
        stats.fps(),
        args.output.display()
    );
    match args.stats.as_deref() {
        None => {}
        Some(p) if p == Path::new("-") => eprintln!("{}", stats.to_json()),
        Some(p) => std::fs::write(p, format!("{}\n", stats.to_json()))
            .with_context(|| format!("writing --stats {}", p.display()))?,
    }
    Ok(())
}

/// The flag the signal handler sets and every command's work polls.
fn cancel() -> &'static pipeline::Cancel {
    static CANCEL: std::sync::OnceLock<pipeline::Cancel> = std::sync::OnceLock::new();
    CANCEL.get_or_init(pipeline::Cancel::new)
}

/// SIGINT/SIGTERM while rendering: stop starting frames; frames in flight finish their
/// atomic write, temporaries are removed and the exit code is 130. A second signal exits
/// at once. Only `render` installs it: the other commands keep the default (die at once).
fn install_interrupt_handler() {
    let _ = cancel();
    let _ = ctrlc::set_handler(|| {
        if cancel().cancel() {
            eprintln!("error: interrupted twice; exiting now");
            std::process::exit(130);
        }
    });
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
    let result = match &cli.command {
        Command::Render(a) => {
            install_interrupt_handler();
            render(a)
        }
        Command::Ik(a) => ik::run(a, &mut std::io::stdout().lock()),
        Command::Analyze(a) => analyze(a),
        Command::Export(a) => export(a),
        Command::Plot(a) => plot(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            if cancel().is_cancelled() {
                130
            } else {
                1
            }
        }
    }
}
