//! `strider report [SCENE] -o DIR`: one self-contained, offline `DIR/index.html` of a
//! scene's walk ([`strider::report`]).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;

use strider::report::{ReportError, ReportOptions};

use super::common::{cancel, load_scene, usage};
use super::frames::parse_frames;
use super::{outputs, parse_size};

/// `strider report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Scene file (XML). Without it, the built-in default scene.
    pub scene: Option<PathBuf>,
    /// Output directory (created if missing) for `index.html`, one file with every image
    /// embedded; written to a temporary file and renamed, so a failed run leaves no
    /// half-written report (and no directory it created).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
    /// Size WxH of the clip's and the sheet's frames; default 320 pixels wide at the
    /// scene's aspect ratio.
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Frames of the clip and the scrubber: `N`, `A..B`, `A..` or `..B`; default the first
    /// two gait cycles (the span of the ankle figures).
    #[arg(long, value_name = "N|A..B", allow_hyphen_values = true)]
    pub frames: Option<String>,
    /// Most frames in the clip; a longer range is shown every k-th frame (the clip still
    /// plays in real time).
    #[arg(long, value_name = "N", default_value_t = 120)]
    pub max_frames: usize,
    /// Frames on the contact sheet, spread evenly over the whole scene.
    #[arg(long, value_name = "N", default_value_t = 12)]
    pub sheet_frames: usize,
}

/// The scene's name on the page: its file name (not where it lies, so the same scene gives
/// the same page from any directory).
fn title(scene: Option<&Path>) -> String {
    match scene {
        Some(p) => p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| p.display().to_string()),
        None => "the built-in default scene".to_string(),
    }
}

/// Runs `strider report`.
pub fn run(args: &ReportArgs, figure_dirs: &[PathBuf]) -> anyhow::Result<()> {
    // Every command-line value first: a usage error costs nothing and writes nothing.
    let size = args.size.as_deref().map(parse_size).transpose()?;
    let spec = args
        .frames
        .as_deref()
        .map(parse_frames)
        .transpose()
        .map_err(usage)?;
    if args.max_frames == 0 {
        return Err(usage("--max-frames 0: the clip needs at least one frame"));
    }
    if args.sheet_frames == 0 {
        return Err(usage(
            "--sheet-frames 0: a contact sheet needs at least one frame",
        ));
    }
    let dir = &args.output;
    if dir.exists() && !dir.is_dir() {
        return Err(usage(format!(
            "-o {}: exists and is not a directory; the report is DIR/index.html",
            dir.display()
        )));
    }
    let index = dir.join("index.html");
    outputs::check_outputs(args.scene.as_deref(), &[("-o", &index)])?;
    let scene = load_scene(args.scene.as_deref(), figure_dirs)?;
    let frames = spec
        .map(|s| s.resolve(scene.frame_count))
        .transpose()
        .map_err(usage)?;
    let options = ReportOptions {
        size,
        frames,
        max_frames: args.max_frames,
        sheet_frames: args.sheet_frames,
    };
    let html =
        strider::report::build_report(&scene, &title(args.scene.as_deref()), &options, cancel())
            .map_err(|e| match e {
                ReportError::Options(m) => usage(m),
                e => anyhow::Error::from(e).context(format!("reporting on {}", scene.source)),
            })?;
    // Only now, with the whole page in memory, does anything touch the disk.
    let created = !dir.exists();
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let written = strider::encode::atomic::write_atomically(&index, |out| {
        out.write_all(html.as_bytes())
            .map_err(|e| anyhow::Error::from(e).context(format!("writing {}", index.display())))
    });
    if let Err(e) = written {
        if created {
            // Empty (the temporary is gone): remove what this run made.
            let _ = std::fs::remove_dir(dir);
        }
        return Err(e);
    }
    eprintln!("wrote {} ({} bytes)", index.display(), html.len());
    Ok(())
}
