//! What the subcommands share: usage errors and loading the scene argument.

use std::path::{Path, PathBuf};

use strider::scene::{self, Scene};

/// A usage error: a bad command-line value or combination; the process exits 2.
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// A [`Usage`] error as an `anyhow::Error`.
pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Usage(msg.into()))
}

/// Loads the scene argument or the built-in scene.
pub fn load_scene(path: Option<&Path>, figure_dirs: &[PathBuf]) -> anyhow::Result<Scene> {
    match path {
        Some(p) => Ok(scene::load_with(p, figure_dirs)?),
        None => Ok(scene::builtin()),
    }
}

/// The flag the signal handler sets and every command's work polls.
pub fn cancel() -> &'static strider::pipeline::Cancel {
    static CANCEL: std::sync::OnceLock<strider::pipeline::Cancel> = std::sync::OnceLock::new();
    CANCEL.get_or_init(strider::pipeline::Cancel::new)
}

/// The clip options `render`, `join` and `plan` share (flattened into each, so they parse,
/// check and read the same everywhere); `join` and `plan` reword their help.
#[derive(Debug, Clone, clap::Args)]
pub struct ClipArgs {
    /// Frames: `N` (one), `A..B` (A included, B excluded), `A..` or `..B`; default all.
    #[arg(long, value_name = "N|A..B", allow_hyphen_values = true)]
    pub frames: Option<String>,
    /// Image size WxH in pixels, overriding the scene's, e.g. `1280x720`.
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Render N whole gait cycles of the steady walk, frame times spread over exactly N
    /// cycles, so a GIF/APNG/MP4 loops without a jump (`--frames` then counts the loop's
    /// frames).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub cycles: Option<u32>,
    /// MP4 quality: the x264 CRF, 0 (lossless) to 51 (worst); default 20.
    #[arg(long, value_name = "CRF", value_parser = clap::value_parser!(u8).range(0..=51))]
    pub quality: Option<u8>,
    /// GIF/APNG: how many times the clip plays; 0 (the default) loops forever.
    #[arg(long = "loop", value_name = "N", default_value_t = 0)]
    pub loop_count: u16,
}
