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
