//! `strider join`: the PNG frames of a sharded render (`render --shard I/N -o DIR`) into
//! the APNG, GIF or MP4 one `render` of the same scene and flags would have written.

use std::path::PathBuf;

use strider::encode::{OutputFormat, SinkOptions};
use strider::pipeline::{self, JoinJob};

use super::common::{cancel, load_scene, usage, ClipArgs};
use super::{frames_arg, parse_size, FormatArg};

/// `strider join`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("frames", |a| a.help("The frames of the clip, as given to `render` (the whole range the shards split)")),
    mut_arg("size", |a| a.help("Image size WxH the shards were rendered at (`render --size`)")),
    mut_arg("cycles", |a| a.help("The shards were rendered with `--cycles N`")),
)]
pub struct JoinArgs {
    /// Scene file (XML) the shards rendered (without it, the built-in default scene): it
    /// gives the clip's frames, size and rate.
    pub scene: Option<PathBuf>,
    /// A directory of the shards' `frame_NNNN.png` files (repeatable; a frame found in
    /// several is taken from the first).
    #[arg(long = "from", value_name = "DIR", required = true)]
    pub from: Vec<PathBuf>,
    /// The clip: a `.apng`, `.gif` or `.mp4` file (written to a temporary and renamed).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
    /// Output format (apng, gif or mp4); without it, chosen from FILE's extension.
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// `--frames`, `--size`, `--cycles`, `--quality`, `--loop`.
    #[command(flatten)]
    pub shared: ClipArgs,
}

/// Runs `strider join`.
pub fn run(args: &JoinArgs, figure_dirs: &[PathBuf]) -> anyhow::Result<()> {
    let spec = frames_arg(args.shared.frames.as_deref())?;
    let size = args.shared.size.as_deref().map(parse_size).transpose()?;
    let format = OutputFormat::from_path_and_flag(&args.output, args.format.map(FormatArg::name))
        .map_err(|e| usage(e.to_string()))?;
    if !matches!(
        format,
        OutputFormat::Apng | OutputFormat::Gif | OutputFormat::Mp4
    ) {
        return Err(usage(format!(
            "-o {}: join writes one clip file (.apng, .gif or .mp4, or --format apng|gif|mp4)",
            args.output.display()
        )));
    }
    super::outputs::check_outputs(args.scene.as_deref(), &[("-o", &args.output)])?;
    let mut scene = load_scene(args.scene.as_deref(), figure_dirs)?;
    if let Some((w, h)) = size {
        scene.image.width = w;
        scene.image.height = h;
    }
    let timing = match args.shared.cycles {
        None => pipeline::Timing::Scene,
        Some(n) => {
            let animator = strider::motion::Animator::build(&scene, cancel())?;
            pipeline::Timing::cycles(&scene, &animator, n).map_err(|e| usage(e.to_string()))?
        }
    };
    let range = spec.resolve(timing.frame_count(&scene)).map_err(usage)?;
    let mut options = SinkOptions {
        fps: timing.fps(&scene),
        ..SinkOptions::default()
    };
    if let Some(q) = args.shared.quality {
        options.mp4.crf = q;
    }
    options.gif.plays = args.shared.loop_count;
    options.apng_plays = u32::from(args.shared.loop_count);
    let job = JoinJob {
        dirs: &args.from,
        range: range.clone(),
        size: (scene.image.width, scene.image.height),
        format,
        output: &args.output,
        options,
        cancel: cancel().clone(),
    };
    let started = std::time::Instant::now();
    let stats = pipeline::join(&job, &pipeline::Silent)?;
    eprintln!(
        "joined {} frames ({}..{}) in {:.3} s to {} ({} bytes)",
        range.len(),
        range.start,
        range.end,
        started.elapsed().as_secs_f64(),
        args.output.display(),
        stats.bytes_written
    );
    Ok(())
}
