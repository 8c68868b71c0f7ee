//! `strider check`: render scenes and compare their frames with reference images.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use strider::check::{self, Budget, CheckOptions, ClipReport, Comparison, UpdateMode};
use strider::pipeline::{FrameSource, Timing};

use super::common::{cancel, load_scene, usage};
use super::frames::FrameSpec;

/// `strider check --help`, after the options.
pub const CHECK_HELP: &str = "\
References: DIR/<scene-stem>/frame_NNNN.png, the files `strider render SCENE -o DIR/<stem>`
writes (with the same --size and --frames). A directory of scenes is checked scene by scene,
one reference directory each. A missing reference fails its frame.

Comparison (--mode):
  exact       every channel of every pixel equal (the default)
  tolerance   a pixel differs when a channel differs by more than --threshold (0-255); the
              frame passes when at most --max-diff-pixels (or --max-diff-ratio) pixels differ
  perceptual  YIQ colour distance above --perceptual-threshold (0-1, default 0.1);
              anti-aliased pixels are left out unless --include-aa; budget as above

With --out OUT, each failing frame leaves OUT/diffs/<stem>/frame_NNNN.png (expected |
difference | actual; red: differs, yellow: anti-aliasing) and OUT/candidates/<stem>/
frame_NNNN.png (the frame as rendered now): `cp -r OUT/candidates/. DIR/` accepts them.

--update none|missing|changed|all writes references (missing ones; also failing ones;
every one whose bytes differ). With CI set in the environment it refuses unless --force.

Exit codes:
  0    every frame matches (or its reference was written as --update asked)
  1    a frame differs or has no reference
  2    error: bad options, a scene that does not load, a golden directory that is missing,
       or references of another size or not PNG; nothing is compared
  130  interrupted";

/// `--mode` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Every channel of every pixel equal.
    Exact,
    /// A per-channel threshold and a budget of differing pixels.
    Tolerance,
    /// YIQ colour distance with anti-aliasing detection.
    Perceptual,
}

/// `--update` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum UpdateArg {
    /// Write no reference.
    None,
    /// Write the missing references.
    Missing,
    /// Write the missing references and those that fail the comparison.
    Changed,
    /// Rewrite every reference whose bytes are not the frame's.
    All,
}

impl UpdateArg {
    fn mode(self) -> UpdateMode {
        match self {
            UpdateArg::None => UpdateMode::None,
            UpdateArg::Missing => UpdateMode::Missing,
            UpdateArg::Changed => UpdateMode::Changed,
            UpdateArg::All => UpdateMode::All,
        }
    }
}

/// `strider check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Scene files (XML), or directories of scenes (their `*.xml` files).
    #[arg(required = true, value_name = "SCENE|DIR")]
    pub scenes: Vec<PathBuf>,
    /// The reference directory: `DIR/<scene-stem>/frame_NNNN.png`. It must exist unless
    /// --update writes references.
    #[arg(long, value_name = "DIR")]
    pub golden: PathBuf,
    /// Frames: `N` (one), `A..B` (A included, B excluded), `A..` or `..B`; default all.
    #[arg(long, value_name = "N|A..B", allow_hyphen_values = true)]
    pub frames: Option<String>,
    /// Image size WxH in pixels, overriding the scenes' (as `render --size`).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// How frames are compared.
    #[arg(long, value_enum, default_value = "exact")]
    pub mode: ModeArg,
    /// --mode tolerance: the largest per-channel difference that is not a difference,
    /// 0-255 (default 0).
    #[arg(long, value_name = "N")]
    pub threshold: Option<u8>,
    /// --mode perceptual: the YIQ colour distance threshold, 0 to 1 (default 0.1).
    #[arg(long, value_name = "T")]
    pub perceptual_threshold: Option<f64>,
    /// --mode perceptual: count anti-aliased pixels as differing (no anti-aliasing
    /// detection).
    #[arg(long)]
    pub include_aa: bool,
    /// --mode tolerance or perceptual: differing pixels a frame may have (default 0).
    #[arg(long, value_name = "N", conflicts_with = "max_diff_ratio")]
    pub max_diff_pixels: Option<u64>,
    /// --mode tolerance or perceptual: the fraction of a frame's pixels that may differ,
    /// 0 to 1 (e.g. 0.001).
    #[arg(long, value_name = "R")]
    pub max_diff_ratio: Option<f64>,
    /// Directory for diff images and candidate frames of failing frames (created if
    /// missing): `OUT/diffs/<stem>/` and `OUT/candidates/<stem>/`.
    #[arg(long, value_name = "OUT")]
    pub out: Option<PathBuf>,
    /// Write the results as JSON to FILE (`-`: standard output).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write the results as JUnit XML to FILE.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Which references to write.
    #[arg(long, value_enum, default_value = "none")]
    pub update: UpdateArg,
    /// Write references even though CI is set in the environment.
    #[arg(long)]
    pub force: bool,
}

/// The comparison the flags ask for; flags of another mode are a usage error.
fn comparison(args: &CheckArgs) -> anyhow::Result<Comparison> {
    let flag_for = |set: bool, flag: &str, mode: &str| -> anyhow::Result<()> {
        if set {
            return Err(usage(format!(
                "{flag} applies to --mode {mode}, not --mode {}",
                match args.mode {
                    ModeArg::Exact => "exact",
                    ModeArg::Tolerance => "tolerance",
                    ModeArg::Perceptual => "perceptual",
                }
            )));
        }
        Ok(())
    };
    let budget = match (args.max_diff_pixels, args.max_diff_ratio) {
        (_, Some(r)) if !(0.0..=1.0).contains(&r) => {
            return Err(usage(format!(
                "--max-diff-ratio {r}: a fraction of the pixels, from 0 to 1"
            )))
        }
        (_, Some(r)) => Budget::Ratio(r),
        (Some(n), None) => Budget::Count(n),
        (None, None) => Budget::Count(0),
    };
    let budget_set = args.max_diff_pixels.is_some() || args.max_diff_ratio.is_some();
    let c = match args.mode {
        ModeArg::Exact => {
            flag_for(args.threshold.is_some(), "--threshold", "tolerance")?;
            flag_for(
                budget_set,
                "--max-diff-pixels/--max-diff-ratio",
                "tolerance or perceptual",
            )?;
            flag_for(
                args.perceptual_threshold.is_some(),
                "--perceptual-threshold",
                "perceptual",
            )?;
            flag_for(args.include_aa, "--include-aa", "perceptual")?;
            Comparison::Exact
        }
        ModeArg::Tolerance => {
            flag_for(
                args.perceptual_threshold.is_some(),
                "--perceptual-threshold",
                "perceptual",
            )?;
            flag_for(args.include_aa, "--include-aa", "perceptual")?;
            Comparison::Tolerance {
                threshold: args.threshold.unwrap_or(0),
                budget,
            }
        }
        ModeArg::Perceptual => {
            flag_for(args.threshold.is_some(), "--threshold", "tolerance")?;
            let t = args
                .perceptual_threshold
                .unwrap_or(check::DEFAULT_PERCEPTUAL_THRESHOLD);
            if !(0.0..=1.0).contains(&t) {
                return Err(usage(format!(
                    "--perceptual-threshold {t}: a colour distance from 0 to 1 (default 0.1)"
                )));
            }
            Comparison::Perceptual {
                threshold: t,
                aa: !args.include_aa,
                budget,
            }
        }
    };
    c.validate().map_err(|e| usage(e.to_string()))?;
    Ok(c)
}

/// The scene files the arguments name: files as given, directories' `*.xml` sorted, each
/// with the stem its references are filed under (which must be unique).
fn scene_files(args: &[PathBuf]) -> anyhow::Result<Vec<(String, PathBuf)>> {
    let mut files = Vec::new();
    for arg in args {
        if arg.is_dir() {
            let rd = std::fs::read_dir(arg).map_err(|e| {
                anyhow::anyhow!("{}: cannot read the directory: {e}", arg.display())
            })?;
            let mut found: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file() && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("xml"))
                })
                .collect();
            if found.is_empty() {
                return Err(usage(format!(
                    "{}: the directory holds no scene files (*.xml)",
                    arg.display()
                )));
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(arg.clone());
        }
    }
    let mut seen: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut out = Vec::new();
    for f in files {
        let stem = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.is_empty())
            .ok_or_else(|| usage(format!("{}: not a scene file name", f.display())))?;
        if let Some(other) = seen.insert(stem.clone(), f.clone()) {
            return Err(usage(format!(
                "{} and {} would share the reference directory <golden>/{stem}; check them in \
                 separate runs with their own --golden",
                other.display(),
                f.display()
            )));
        }
        out.push((stem, f));
    }
    Ok(out)
}

/// Writes a report to FILE atomically, or to standard output for `-`.
fn write_report(path: &Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())?;
        if !text.ends_with('\n') {
            out.write_all(b"\n")?;
        }
        return Ok(());
    }
    strider::encode::atomic::write_atomically(path, |out| {
        out.write_all(text.as_bytes())?;
        if !text.ends_with('\n') {
            out.write_all(b"\n")?;
        }
        Ok::<(), anyhow::Error>(())
    })
    .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}

/// Runs `strider check`: 0 all match, 1 a frame failed, 2 an error (printed), 130
/// interrupted.
pub fn main(args: &CheckArgs, figure_dirs: &[PathBuf]) -> i32 {
    match run(args, figure_dirs) {
        Ok(true) => 0,
        Ok(false) => 1,
        Err(e) => {
            eprintln!("error: {}", super::error_chain(&e));
            if cancel().is_cancelled() {
                130
            } else {
                2
            }
        }
    }
}

/// Whether `CI` is set in the environment (to anything).
fn in_ci() -> bool {
    std::env::var_os("CI").is_some()
}

fn run(args: &CheckArgs, figure_dirs: &[PathBuf]) -> anyhow::Result<bool> {
    // Every command-line value first: a usage error costs nothing and writes nothing.
    let spec: FrameSpec = super::frames_arg(args.frames.as_deref())?;
    let size = args.size.as_deref().map(super::parse_size).transpose()?;
    let comparison = comparison(args)?;
    let update = args.update.mode();
    if update != UpdateMode::None && in_ci() && !args.force {
        return Err(usage(format!(
            "--update {}: CI is set, and references are not written in CI; pass --force to \
             write them anyway, or --out DIR to collect the candidate frames",
            update.name()
        )));
    }
    let scenes = scene_files(&args.scenes)?;
    let mut outs: Vec<(&str, &Path)> = Vec::new();
    if let Some(p) = args.json.as_deref().filter(|p| p.as_os_str() != "-") {
        outs.push(("--json", p));
    }
    if let Some(p) = &args.junit {
        outs.push(("--junit", p));
    }
    for (_, file) in &scenes {
        super::outputs::check_outputs(Some(file), &outs)?;
    }
    let golden = &args.golden;
    match std::fs::metadata(golden) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(usage(format!(
                "--golden {}: not a directory; references are DIR/<scene-stem>/frame_NNNN.png",
                golden.display()
            )))
        }
        Err(_) if update != UpdateMode::None => {}
        Err(e) => {
            return Err(usage(format!(
                "--golden {}: the golden directory is missing ({e}); make references with \
                 `strider render SCENE -o {}/<scene-stem>`, or pass --update missing",
                golden.display(),
                golden.display()
            )))
        }
    }
    // Every scene loaded and every reference looked at before the first frame is drawn.
    let mut loaded = Vec::new();
    for (stem, file) in &scenes {
        let mut scene = load_scene(Some(file), figure_dirs)?;
        if let Some((w, h)) = size {
            scene.image.width = w;
            scene.image.height = h;
        }
        let range = spec
            .resolve(scene.frame_count)
            .map_err(|e| usage(format!("{}: {e}", file.display())))?;
        let refs = golden.join(stem);
        check::check_references(
            &refs,
            range.clone(),
            (scene.image.width, scene.image.height),
            update,
        )?;
        loaded.push((stem.clone(), scene, range, refs));
    }
    let mut reports: Vec<ClipReport> = Vec::new();
    for (stem, scene, range, refs) in &loaded {
        let mut animator = strider::motion::Animator::build(scene, cancel())?;
        animator.check_reach(scene, range.clone().map(|i| i as f64 / scene.fps), cancel())?;
        let source = FrameSource::from_parts(scene, animator, range.clone(), Timing::Scene);
        for w in source.warnings() {
            eprintln!("{w}");
        }
        let options = CheckOptions {
            comparison,
            update,
            diff_dir: args.out.as_ref().map(|o| o.join("diffs").join(stem)),
            candidate_dir: args.out.as_ref().map(|o| o.join("candidates").join(stem)),
            cancel: cancel().clone(),
        };
        let report = check::check_clip(&source, range.clone(), refs, stem, &options)?;
        eprint!("{}", check::report::to_text(&report));
        reports.push(report);
    }
    let passed = reports.iter().all(ClipReport::passed);
    let written: usize = reports
        .iter()
        .map(|r| r.count(check::FrameStatus::Created) + r.count(check::FrameStatus::Updated))
        .sum();
    if written > 0 {
        eprintln!(
            "wrote {written} reference(s) under {}; look at them (e.g. git diff) before \
             committing",
            golden.display()
        );
    }
    if let Some(p) = &args.json {
        write_report(p, &check::report::to_json(&reports))?;
    }
    if let Some(p) = &args.junit {
        write_report(p, &check::report::to_junit(&reports))?;
    }
    if !passed {
        if let Some(out) = &args.out {
            eprintln!(
                "diff images and candidate frames are in {}; if the new frames are right, \
                 `cp -r {}/candidates/. {}/` makes them the references",
                out.display(),
                out.display(),
                golden.display()
            );
        }
    }
    Ok(passed)
}
