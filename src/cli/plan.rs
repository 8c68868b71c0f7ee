//! `strider plan`: splits a scene's frames into shards ([`strider::pipeline::shard_ranges`]),
//! prints the ranges and writes a ready job file for a cluster: a Kubernetes Indexed Job
//! manifest, a Slurm submit script (a job array and a join job that depends on it), or a
//! GitHub Actions matrix (JSON). Each shard runs `strider render … --shard auto`, which
//! finds its index in the variables its scheduler sets.

use std::io::Write;
use std::path::{Path, PathBuf};
use strider::json;

use strider::encode::OutputFormat;
use strider::pipeline::{self, shard};

use super::common::{load_scene, usage, ClipArgs};
use super::{frames_arg, parse_size};

/// The job file's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// A Kubernetes Indexed Job manifest (YAML), `kubectl apply -f FILE`.
    Kubernetes,
    /// A Slurm submit script, `sh FILE`: an sbatch job array and a dependent join job.
    Slurm,
    /// A GitHub Actions matrix (JSON) for `strategy.matrix: ${{ fromJSON(…) }}`.
    Github,
}

impl Target {
    fn default_file(self) -> &'static str {
        match self {
            Target::Kubernetes => "strider-job.yaml",
            Target::Slurm => "strider-slurm.sh",
            Target::Github => "strider-matrix.json",
        }
    }
}

/// `strider plan`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("frames", |a| a.help("Frames to split, as for `render` (default all)")),
    mut_arg("size", |a| a.help("Image size WxH, as for `render`")),
    mut_arg("cycles", |a| a.help("Seamless loop of N gait cycles, as for `render`")),
    mut_arg("quality", |a| a.help("MP4 quality for the join, as for `render`")),
    mut_arg("loop_count", |a| a.help("GIF/APNG plays for the join, as for `render`")),
)]
pub struct PlanArgs {
    /// Scene file (XML), as the cluster's jobs will see the path. Without it, the built-in
    /// default scene.
    pub scene: Option<PathBuf>,
    /// Number of shards (1 to the number of frames).
    #[arg(long, value_name = "N")]
    pub shards: usize,
    /// The scheduler to write a job file for.
    #[arg(long = "for", value_enum, value_name = "kubernetes|slurm|github")]
    pub target: Target,
    /// The job file; default `strider-job.yaml`, `strider-slurm.sh` or
    /// `strider-matrix.json` (written to a temporary and renamed).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Directory the shards write their `frame_NNNN.png` files to (shared by all shards).
    #[arg(long, value_name = "DIR", default_value = "frames")]
    pub frames_dir: PathBuf,
    /// The clip the join writes (.apng, .gif or .mp4).
    #[arg(long, value_name = "FILE", default_value = "clip.gif")]
    pub clip: PathBuf,
    /// The strider program the jobs run.
    #[arg(long, value_name = "PATH", default_value = "strider")]
    pub bin: String,
    /// Job name (Kubernetes metadata name, Slurm job names).
    #[arg(long, value_name = "NAME", default_value = "strider")]
    pub name: String,
    /// Kubernetes: the container image that has strider.
    #[arg(long, value_name = "IMAGE", default_value = "strider:latest")]
    pub image: String,
    /// Kubernetes: the PersistentVolumeClaim mounted at /work (the working directory)
    /// that holds the scene and the frames.
    #[arg(long, value_name = "NAME", default_value = "strider-work")]
    pub claim: String,
    /// `--frames`, `--size`, `--cycles`, `--quality`, `--loop`.
    #[command(flatten)]
    pub shared: ClipArgs,
}

/// A path as text for a job file (which must be text).
fn text(flag: &str, p: &Path) -> anyhow::Result<String> {
    p.to_str()
        .map(str::to_string)
        .ok_or_else(|| usage(format!("{flag} {}: not valid UTF-8", p.display())))
}

/// `s` quoted for a POSIX shell (as is when it has only safe characters).
pub fn sh_quote(s: &str) -> String {
    let safe = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./=:,+@%".contains(&b));
    if safe {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn sh_line(words: &[String]) -> String {
    words
        .iter()
        .map(|w| sh_quote(w))
        .collect::<Vec<_>>()
        .join(" ")
}

fn json_list(words: &[String]) -> String {
    let items: Vec<String> = words.iter().map(|w| json::string(w)).collect();
    format!("[{}]", items.join(", "))
}

/// Runs `strider plan`.
pub fn run(args: &PlanArgs, figure_dirs: &[PathBuf]) -> anyhow::Result<()> {
    let spec = frames_arg(args.shared.frames.as_deref())?;
    let size = args.shared.size.as_deref().map(parse_size).transpose()?;
    if args.shards == 0 {
        return Err(usage("--shards 0: the shard count must be at least 1"));
    }
    match OutputFormat::from_path_and_flag(&args.clip, None) {
        Ok(OutputFormat::Apng | OutputFormat::Gif | OutputFormat::Mp4) => {}
        _ => {
            return Err(usage(format!(
                "--clip {}: the join writes a .apng, .gif or .mp4 file",
                args.clip.display()
            )))
        }
    }
    if args.name.is_empty()
        || args.name.len() > 63
        || !args
            .name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-')
        || args.name.starts_with('-')
        || args.name.ends_with('-')
    {
        return Err(usage(format!(
            "--name `{}`: 1 to 63 lowercase letters, digits and inner `-` (a Kubernetes name)",
            args.name
        )));
    }
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(args.target.default_file()));
    super::outputs::check_outputs(args.scene.as_deref(), &[("-o", &output)])?;
    let mut scene = load_scene(args.scene.as_deref(), figure_dirs)?;
    if let Some((w, h)) = size {
        scene.image.width = w;
        scene.image.height = h;
    }
    let count = match args.shared.cycles {
        None => scene.frame_count,
        Some(n) => {
            let animator = strider::motion::Animator::build(&scene, super::cancel())?;
            pipeline::Timing::cycles(&scene, &animator, n)
                .map_err(|e| usage(e.to_string()))?
                .frame_count(&scene)
        }
    };
    let range = spec.resolve(count).map_err(usage)?;
    let ranges = shard::shard_ranges(range.clone(), args.shards).map_err(|e| {
        usage(match e {
            shard::ShardError::TooManyShards { frames, .. } => format!(
                "--shards {}: more shards than the {frames} frame(s) of {}..{}; at most {frames}",
                args.shards, range.start, range.end
            ),
            e => e.to_string(),
        })
    })?;

    // The commands every shard and the join run.
    let mut common: Vec<String> = Vec::new();
    if let Some(s) = &args.scene {
        common.push(text("scene", s)?);
    }
    let mut shared: Vec<String> = Vec::new();
    for d in figure_dirs {
        shared.extend(["--figure-dir".to_string(), text("--figure-dir", d)?]);
    }
    if let Some(f) = &args.shared.frames {
        shared.push(format!("--frames={f}"));
    }
    if let Some(s) = &args.shared.size {
        shared.extend(["--size".to_string(), s.clone()]);
    }
    if let Some(n) = args.shared.cycles {
        shared.extend(["--cycles".to_string(), n.to_string()]);
    }
    let frames_dir = text("--frames-dir", &args.frames_dir)?;
    let mut render = vec![args.bin.clone(), "render".to_string()];
    render.extend(common.iter().cloned());
    render.extend(["-o".to_string(), frames_dir.clone()]);
    render.extend(shared.iter().cloned());
    render.extend(["--shard".to_string(), "auto".to_string()]);
    let mut join = vec![args.bin.clone(), "join".to_string()];
    join.extend(common.iter().cloned());
    join.extend([
        "--from".to_string(),
        frames_dir,
        "-o".to_string(),
        text("--clip", &args.clip)?,
    ]);
    join.extend(shared.iter().cloned());
    if let Some(q) = args.shared.quality {
        join.extend(["--quality".to_string(), q.to_string()]);
    }
    // 0, the default, loops forever: nothing to pass on.
    if let Some(l) = Some(args.shared.loop_count).filter(|&l| l != 0) {
        join.extend(["--loop".to_string(), l.to_string()]);
    }

    let n = args.shards;
    let what = format!(
        "{}: frames {}..{} as {n} shard(s)",
        args.scene
            .as_deref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "the built-in scene".to_string()),
        range.start,
        range.end,
    );
    let body = match args.target {
        Target::Kubernetes => kubernetes(args, n, &render, &join, &what),
        Target::Slurm => slurm(args, n, &render, &join, &what),
        Target::Github => github(&ranges, n),
    };
    strider::encode::atomic::write_atomically(&output, |out| {
        out.write_all(body.as_bytes()).map_err(anyhow::Error::from)
    })?;

    let mut stdout = std::io::stdout().lock();
    writeln!(stdout, "{what}")?;
    for (i, r) in ranges.iter().enumerate() {
        writeln!(
            stdout,
            "shard {i}/{n}: frames {}..{} ({} frames)",
            r.start,
            r.end,
            r.len()
        )?;
    }
    writeln!(stdout, "render: {}", sh_line(&render))?;
    writeln!(stdout, "join:   {}", sh_line(&join))?;
    let how = match args.target {
        Target::Kubernetes => format!(
            "a Kubernetes Indexed Job; kubectl apply -f {}",
            output.display()
        ),
        Target::Slurm => format!(
            "a Slurm job array and its join job; sh {}",
            output.display()
        ),
        Target::Github => "a GitHub Actions matrix; see the README".to_string(),
    };
    eprintln!("wrote {} ({how})", output.display());
    Ok(())
}

fn kubernetes(args: &PlanArgs, n: usize, render: &[String], join: &[String], what: &str) -> String {
    format!(
        "\
# Written by `strider plan --for kubernetes`: {what}.
# Each pod renders its shard (--shard auto reads JOB_COMPLETION_INDEX and
# STRIDER_SHARD_COUNT) into the shared volume. When the Job has completed, join:
#   {join}
apiVersion: batch/v1
kind: Job
metadata:
  name: {name}
spec:
  completionMode: Indexed
  completions: {n}
  parallelism: {n}
  backoffLimit: {backoff}
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: strider
          image: {image}
          workingDir: /work
          command: {command}
          env:
            - name: STRIDER_SHARD_COUNT
              value: \"{n}\"
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: {claim}
",
        join = sh_line(join),
        name = args.name,
        backoff = 2 * n,
        image = json::string(&args.image),
        command = json_list(render),
        claim = json::string(&args.claim),
    )
}

fn slurm(args: &PlanArgs, n: usize, render: &[String], join: &[String], what: &str) -> String {
    format!(
        "\
#!/bin/sh
# Written by `strider plan --for slurm`: {what}.
# Run it with `sh FILE` from the directory the paths are relative to: it submits a job
# array of {n} tasks (each renders its shard; --shard auto reads SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT) and a join job that starts when every task has succeeded.
set -eu
array_id=$(sbatch --parsable <<'STRIDER_RENDER'
#!/bin/sh
#SBATCH --job-name={name}-render
#SBATCH --array=0-{last}
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output={name}-render-%A_%a.out
exec {render}
STRIDER_RENDER
)
array_id=${{array_id%%;*}}
echo \"render array: $array_id\"
join_id=$(sbatch --parsable --dependency=afterok:\"$array_id\" <<'STRIDER_JOIN'
#!/bin/sh
#SBATCH --job-name={name}-join
#SBATCH --ntasks=1
#SBATCH --output={name}-join-%j.out
exec {join}
STRIDER_JOIN
)
join_id=${{join_id%%;*}}
echo \"join: $join_id\"
",
        name = args.name,
        last = n - 1,
        render = sh_line(render),
        join = sh_line(join),
    )
}

fn github(ranges: &[std::ops::Range<usize>], n: usize) -> String {
    let rows: Vec<String> = ranges
        .iter()
        .enumerate()
        .map(|(i, r)| {
            format!(
                "    {{\"index\": {i}, \"count\": {n}, \"shard\": \"{i}/{n}\", \"frames\": \"{}..{}\"}}",
                r.start, r.end
            )
        })
        .collect();
    format!("{{\n  \"include\": [\n{}\n  ]\n}}\n", rows.join(",\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting() {
        assert_eq!(sh_quote("frames/a-b_1.png"), "frames/a-b_1.png");
        assert_eq!(sh_quote("a b"), "'a b'");
        assert_eq!(sh_quote("it's"), "'it'\\''s'");
        assert_eq!(sh_quote(""), "''");
        assert_eq!(sh_quote("$HOME"), "'$HOME'");
        assert_eq!(json::string("a\"b\\c\n"), "\"a\\\"b\\\\c\\n\"");
    }
}
