//! Writes a synthetic motion as BVH plus the CSV of joint positions strider's forward
//! kinematics gives, for `scripts/blender_bvh_check.sh`.
//!
//! Usage: `cargo run --example bvh_blender_fixture [OUT_DIR]` (default
//! `target/bvh_check`). Writes `builtin.bvh`/`builtin.csv` (the built-in LOA1 figure)
//! and `loa3.bvh`/`loa3.csv` (the 94-joint H-Anim LOA3 reference figure).

use std::f64::consts::TAU;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3, EulerRot};
use strider::export::bvh::{write_bvh, write_positions_csv};
use strider::figure;
use strider::skeleton::{Pose, Skeleton};

/// Smooth pseudo-random motion: every joint swings about all three axes (up to ±45°
/// about Y and Z, ±60° about X) at its own frequency and phase; the root walks along +Z
/// at 1.2 m/s with a vertical bob and turns slowly.
fn synthetic(sk: &Skeleton, frames: usize, fps: f64) -> Vec<Pose> {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let params: Vec<[f64; 6]> = (0..sk.len())
        .map(|_| [rnd(), rnd(), rnd(), rnd(), rnd(), rnd()])
        .collect();
    (0..frames)
        .map(|f| {
            let t = f as f64 / fps;
            let local = params
                .iter()
                .map(|p| {
                    let w = 0.5 + 1.5 * p[0];
                    DQuat::from_euler(
                        EulerRot::YXZ,
                        45f64.to_radians() * (TAU * w * t + TAU * p[1]).sin() * p[3],
                        60f64.to_radians() * (TAU * w * t + TAU * p[2]).sin() * p[4].max(0.3),
                        45f64.to_radians() * (TAU * w * t + TAU * p[3]).cos() * p[5],
                    )
                })
                .collect();
            Pose {
                root_position: sk.rest()[0]
                    + DVec3::new(
                        0.05 * (TAU * t).sin(),
                        0.03 * (2.0 * TAU * t).sin(),
                        1.2 * t,
                    ),
                local,
            }
        })
        .collect()
}

fn write(sk: &Skeleton, dir: &Path, stem: &str) -> std::io::Result<()> {
    let fps = 30.0;
    let poses = synthetic(sk, 60, fps);
    let mut bvh = BufWriter::new(File::create(dir.join(format!("{stem}.bvh")))?);
    write_bvh(sk, &poses, fps, &mut bvh)?;
    let mut csv = BufWriter::new(File::create(dir.join(format!("{stem}.csv")))?);
    write_positions_csv(sk, &poses, fps, &mut csv)?;
    println!(
        "{}: {} joints, {} frames",
        dir.join(stem).display(),
        sk.len(),
        poses.len()
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bvh_check"));
    std::fs::create_dir_all(&dir)?;
    write(&figure::builtin_skeleton(1.75)?, &dir, "builtin")?;
    let loa3 = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/figures/HAnim1SpecificationLOA3Invisible.x3d");
    let sk = figure::load_file(&loa3)?.build(None, "loa3")?;
    write(&sk, &dir, "loa3")?;
    Ok(())
}
