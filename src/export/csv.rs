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
//!
//! [`PositionsCsv`] is the one writer of this format: [`write_csv`] (`strider export`) and
//! [`write_positions_csv`] (the expected positions for `scripts/blender_bvh_check.py`,
//! re-exported from [`crate::export::bvh`]) both write through it, each with its
//! [`CsvNumbers`].

use std::io::{self, Write};
use std::ops::Range;

use crate::motion::{Animator, MotionError};
use crate::pipeline::{self, PipelineError};
use crate::scene::Scene;
use crate::skeleton::{Pose, Skeleton, WorldPose};

/// The CSV header line (without the newline).
pub const HEADER: &str = "frame,time,joint,x,y,z";

/// The contact sites written after the joints, in this order.
pub const SITES: [&str; 4] = ["l_heel", "l_toe", "r_heel", "r_toe"];

/// How [`PositionsCsv`] writes the coordinates (`time` always has 6 decimals).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CsvNumbers {
    /// Decimals of `x`, `y`, `z`.
    pub decimals: usize,
    /// Coordinates smaller than this in magnitude are written as `0` (so rounding never
    /// gives `-0.000…`); `None` writes every value as it rounds.
    pub zero_below: Option<f64>,
}

impl CsvNumbers {
    /// `strider export`: 6 decimals (µm), `-0.000000` written as `0.000000`.
    pub const EXPORT: CsvNumbers = CsvNumbers {
        decimals: 6,
        zero_below: Some(5e-7),
    };
    /// [`write_positions_csv`]: 7 decimals (0.1 µm), values as they round.
    pub const FK_CHECK: CsvNumbers = CsvNumbers {
        decimals: 7,
        zero_below: None,
    };
}

/// Writes the `frame,time,joint,x,y,z` format: the header when created, then one
/// [`row`](Self::row) per frame and joint.
#[derive(Debug)]
pub struct PositionsCsv<'w, W: Write> {
    out: &'w mut W,
    numbers: CsvNumbers,
}

impl<'w, W: Write> PositionsCsv<'w, W> {
    /// Writes the header ([`HEADER`]) to `out`.
    pub fn new(out: &'w mut W, numbers: CsvNumbers) -> io::Result<Self> {
        writeln!(out, "{HEADER}")?;
        Ok(PositionsCsv { out, numbers })
    }

    /// One row: frame number, time in seconds, joint (or site) name, world position in
    /// metres.
    pub fn row(&mut self, frame: usize, time: f64, joint: &str, p: [f64; 3]) -> io::Result<()> {
        let c = |v: f64| match self.numbers.zero_below {
            Some(eps) if v.abs() < eps => 0.0,
            _ => v,
        };
        let d = self.numbers.decimals;
        writeln!(
            self.out,
            "{frame},{time:.6},{joint},{:.d$},{:.d$},{:.d$}",
            c(p[0]),
            c(p[1]),
            c(p[2])
        )
    }
}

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
    let cancel = pipeline::Cancel::current();
    let animator = Animator::build(scene, &cancel)?;
    write_csv_with(scene, &animator, frames, &cancel, out)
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
    let mut csv = PositionsCsv::new(out, CsvNumbers::EXPORT)?;
    for f in frames {
        if cancel.is_cancelled() {
            return Err(ExportError::Interrupted);
        }
        let t = f as f64 / scene.fps;
        animator.pose_at(sk, t, &mut pose);
        sk.forward(&pose, &mut world);
        for (i, name) in sk.names().iter().enumerate() {
            csv.row(f, t, name.as_str(), world.pos[i].to_array())?;
        }
        for &(i, name) in &sites {
            csv.row(f, t, name, sk.site_world(i, &world).to_array())?;
        }
    }
    out.flush()?;
    Ok(())
}

/// Writes the CSV of expected joint positions used by `scripts/blender_bvh_check.py`:
/// header `frame,time,joint,x,y,z`, one row per frame and joint (no sites); `time` in
/// seconds (`frame / fps`), positions in metres in the H-Anim humanoid frame, from
/// strider's forward kinematics of `frames` (poses of `skeleton`), with
/// [`CsvNumbers::FK_CHECK`].
pub fn write_positions_csv(
    skeleton: &Skeleton,
    frames: &[Pose],
    fps: f64,
    out: &mut impl Write,
) -> io::Result<()> {
    let mut csv = PositionsCsv::new(out, CsvNumbers::FK_CHECK)?;
    let mut world = WorldPose::default();
    for (f, pose) in frames.iter().enumerate() {
        skeleton.forward(pose, &mut world);
        let t = f as f64 / fps;
        for (j, p) in world.pos.iter().enumerate() {
            csv.row(f, t, skeleton.names()[j].as_str(), p.to_array())?;
        }
    }
    Ok(())
}
