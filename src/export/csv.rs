//! CSV export of world joint positions.
//!
//! ```text
//! frame,time,joint,x,y,z
//! 0,0.000000,HumanoidRoot,0.000000,0.823800,0.027700
//! ```
//!
//! One row per frame and joint, joints in skeleton (depth-first) order with their H-Anim 1.1
//! names, then the foot contact sites `l_heel`, `l_toe`, `r_heel`, `r_toe` (those the
//! figure has). `time` is `frame / fps` in seconds; `x y z` are world positions in metres
//! (H-Anim frame: +Y up, +Z forward, +X the figure's left), all with 6 decimals.

use std::io::{self, Write};
use std::ops::Range;

use crate::motion::{Animator, MotionError};
use crate::pipeline::{self, PipelineError};
use crate::scene::Scene;
use crate::skeleton::WorldPose;

/// The CSV header line (without the newline).
pub const HEADER: &str = "frame,time,joint,x,y,z";

/// The contact sites written after the joints, in this order.
pub const SITES: [&str; 4] = ["l_heel", "l_toe", "r_heel", "r_toe"];

/// Errors of an export.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The motion could not be built.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The frame range is not inside the scene.
    #[error(transparent)]
    Frames(PipelineError),
    /// Writing failed.
    #[error("writing the export: {0}")]
    Io(#[from] io::Error),
    /// SIGINT/SIGTERM arrived.
    #[error("interrupted")]
    Interrupted,
}

/// Writes frames `frames` of `scene` as CSV to `out` (see the module docs for the format).
/// Builds the scene's motion first; use [`write_csv_with`] to reuse an [`Animator`].
pub fn write_csv(
    scene: &Scene,
    frames: Range<usize>,
    out: &mut impl Write,
) -> Result<(), ExportError> {
    let animator = Animator::new(scene)?;
    write_csv_with(scene, &animator, frames, &pipeline::Cancel::new(), out)
}

/// As [`write_csv`], with the motion already built.
pub fn write_csv_with(
    scene: &Scene,
    animator: &Animator,
    frames: Range<usize>,
    cancel: &pipeline::Cancel,
    out: &mut impl Write,
) -> Result<(), ExportError> {
    pipeline::check_range(&frames, scene.frame_count).map_err(ExportError::Frames)?;
    let sk = &scene.skeleton;
    let sites: Vec<(usize, &str)> = SITES
        .iter()
        .filter_map(|n| sk.site_index(n).map(|i| (i, *n)))
        .collect();
    let mut pose = sk.rest_pose();
    let mut world = WorldPose::default();
    writeln!(out, "{HEADER}")?;
    for f in frames {
        if cancel.is_cancelled() {
            return Err(ExportError::Interrupted);
        }
        let t = f as f64 / scene.fps;
        animator.pose_at(sk, t, &mut pose);
        sk.forward(&pose, &mut world);
        for (i, name) in sk.names().iter().enumerate() {
            row(out, f, t, name.as_str(), world.pos[i].to_array())?;
        }
        for &(i, name) in &sites {
            row(out, f, t, name, sk.site_world(i, &world).to_array())?;
        }
    }
    out.flush()?;
    Ok(())
}

fn row(out: &mut impl Write, f: usize, t: f64, name: &str, p: [f64; 3]) -> io::Result<()> {
    // Rounding can give "-0.000000"; write it as 0.
    let c = |v: f64| if v.abs() < 5e-7 { 0.0 } else { v };
    writeln!(
        out,
        "{f},{t:.6},{name},{:.6},{:.6},{:.6}",
        c(p[0]),
        c(p[1]),
        c(p[2])
    )
}
