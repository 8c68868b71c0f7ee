//! BVH export/import: round trip through strider's own reader, and hand-written files.

use std::path::Path;

use glam::{DQuat, DVec3, EulerRot};
use strider::export::bvh::{read_bvh, write_bvh, write_positions_csv, Channel};
use strider::figure;
use strider::skeleton::{Pose, Skeleton, WorldPose};

/// A small deterministic generator (xorshift64*), so the test needs no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Random rotations per joint (up to ±170° about Y, ±80° about X, ±170° about Z) and a
/// moving, turning root.
fn random_poses(sk: &Skeleton, frames: usize, seed: u64) -> Vec<Pose> {
    let mut rng = Rng(seed);
    (0..frames)
        .map(|f| {
            let local = (0..sk.len())
                .map(|_| {
                    DQuat::from_euler(
                        EulerRot::YXZ,
                        rng.range(-3.0, 3.0),
                        rng.range(-1.4, 1.4),
                        rng.range(-3.0, 3.0),
                    )
                })
                .collect();
            Pose {
                root_position: sk.rest()[0]
                    + DVec3::new(
                        rng.range(-0.1, 0.1),
                        rng.range(-0.05, 0.05),
                        0.05 * f as f64,
                    ),
                local,
            }
        })
        .collect()
}

fn round_trip(sk: &Skeleton, seed: u64) -> f64 {
    let poses = random_poses(sk, 25, seed);
    let mut buf = Vec::new();
    write_bvh(sk, &poses, 30.0, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let clip = read_bvh(&text).unwrap();
    assert_eq!(clip.len(), poses.len());
    assert!((clip.frame_time - 1.0 / 30.0).abs() < 1e-9);
    assert_eq!(clip.joints.len(), sk.len());
    let mut world = WorldPose::default();
    let mut worst = 0.0f64;
    for (f, pose) in poses.iter().enumerate() {
        sk.forward(pose, &mut world);
        let got = clip.joint_positions(f);
        for (j, (name, p)) in got.iter().enumerate() {
            assert_eq!(name, sk.names()[j].as_str());
            worst = worst.max(p.distance(world.pos[j]));
        }
    }
    worst
}

#[test]
fn round_trip_builtin_figure() {
    let sk = figure::builtin_skeleton(1.75).unwrap();
    let worst = round_trip(&sk, 0x5eed);
    eprintln!("worst joint error {worst:e} m");
    assert!(worst < 1e-6, "worst joint error {worst} m");
}

#[test]
fn round_trip_loa3_figure_with_94_joints() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/figures/HAnim1SpecificationLOA3Invisible.x3d");
    let sk = figure::load_file(&path)
        .unwrap()
        .build(None, "loa3")
        .unwrap();
    assert_eq!(sk.len(), 94);
    let worst = round_trip(&sk, 42);
    // 94 joints, chains up to 20 deep, random rotations: still well under a micrometre.
    eprintln!("worst joint error {worst:e} m");
    assert!(worst < 1e-6, "worst joint error {worst} m");
}

#[test]
fn hierarchy_uses_hanim_names_and_end_sites() {
    let sk = figure::builtin_skeleton(1.75).unwrap();
    let mut buf = Vec::new();
    write_bvh(&sk, &[sk.rest_pose()], 24.0, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.starts_with("HIERARCHY\nROOT HumanoidRoot\n{\n\tOFFSET 0.000000000 0.000000000 0.000000000\n\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"), "{text}");
    assert!(text.contains("JOINT l_knee"));
    assert!(text.contains("Frame Time: 0.041666667"));
    let clip = read_bvh(&text).unwrap();
    // Leaves: two metatarsals (the toe joints), skullbase, two wrists.
    let leaves: Vec<&str> = clip
        .joints
        .iter()
        .filter(|j| j.end_site.is_some())
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(
        leaves,
        [
            "l_metatarsal",
            "r_metatarsal",
            "skullbase",
            "l_wrist",
            "r_wrist"
        ]
    );
    let toe_site = clip
        .joints
        .iter()
        .find(|j| j.name == "l_metatarsal")
        .unwrap();
    let tip = toe_site.end_site.unwrap();
    assert!(tip.z > 0.03, "the foot's end site points forward: {tip}");
    // Rest frame: every joint at its rest centre.
    for (j, (_, p)) in clip.joint_positions(0).iter().enumerate() {
        assert!(p.distance(sk.rest()[j]) < 1e-6);
    }
}

#[test]
fn positions_csv_matches_fk() {
    let sk = figure::builtin_skeleton(1.75).unwrap();
    let poses = random_poses(&sk, 3, 7);
    let mut buf = Vec::new();
    write_positions_csv(&sk, &poses, 30.0, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "frame,time,joint,x,y,z");
    assert_eq!(lines.len(), 1 + 3 * sk.len());
    assert!(lines[1].starts_with("0,0.000000,HumanoidRoot,"));
}

/// A hand-written file in the common ZXY order with position channels on the root, a
/// non-zero root offset (added to the channels) and a joint without channels.
const HAND: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 1 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 0.5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Head
    {
      OFFSET 0 0.5 0
      CHANNELS 0
      End Site
      {
        OFFSET 0 0.2 0
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.1
0 0 0 0 0 0 0 0 0
1 0 2  90 0 0  0 90 0
";

#[test]
fn hand_written_zxy_file() {
    let clip = read_bvh(HAND).unwrap();
    assert_eq!(clip.joints.len(), 3);
    assert_eq!(
        clip.joints[0].channels,
        [
            Channel::Xposition,
            Channel::Yposition,
            Channel::Zposition,
            Channel::Zrotation,
            Channel::Xrotation,
            Channel::Yrotation
        ]
    );
    let p0 = clip.joint_positions(0);
    assert!(p0[2].1.distance(DVec3::new(0.0, 2.0, 0.0)) < 1e-12);
    // Frame 1: hips at (1, 1, 2) rolled 90° about Z (the spine points along −X); the
    // spine pitched 90° about its X, so the head points along +Z.
    let p1 = clip.joint_positions(1);
    assert!(
        p1[0].1.distance(DVec3::new(1.0, 1.0, 2.0)) < 1e-12,
        "{:?}",
        p1[0]
    );
    assert!(
        p1[1].1.distance(DVec3::new(0.5, 1.0, 2.0)) < 1e-12,
        "{:?}",
        p1[1]
    );
    assert!(
        p1[2].1.distance(DVec3::new(0.5, 1.0, 2.5)) < 1e-12,
        "{:?}",
        p1[2]
    );
}

#[test]
fn zxy_composition_order() {
    // Spine: Z then X then Y in file order is Rz·Rx·Ry.
    let text = HAND.replace("0 0 0  0 90 0", "0 0 0  30 40 50");
    let clip = read_bvh(&text).unwrap();
    let q = DQuat::from_rotation_z(30f64.to_radians())
        * DQuat::from_rotation_x(40f64.to_radians())
        * DQuat::from_rotation_y(50f64.to_radians());
    let hips = DQuat::from_rotation_z(90f64.to_radians());
    let p = clip.joint_positions(1);
    let expected = DVec3::new(1.0, 1.0, 2.0)
        + hips * DVec3::new(0.0, 0.5, 0.0)
        + hips * q * DVec3::new(0.0, 0.5, 0.0);
    assert!(
        p[2].1.distance(expected) < 1e-12,
        "{:?} vs {expected}",
        p[2]
    );
}

#[test]
fn errors_carry_line_numbers() {
    let cases = [
        (
            HAND.replace("CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation"),
            9,
            "unknown channel",
        ),
        (
            HAND.replace("Frames: 2", "Frames: 3"),
            25,
            "ends in frame 2",
        ),
        (
            HAND.replace(
                "OFFSET 0 0.5 0\n    CHANNELS 3",
                "OFFSET 0 x 0\n    CHANNELS 3",
            ),
            8,
            "finite number",
        ),
        (
            HAND.replace("Frame Time: 0.1", "Frame Time: -1"),
            23,
            "positive",
        ),
        (
            HAND.replace("HIERARCHY", "HIERARCHIE"),
            1,
            "expected `HIERARCHY`",
        ),
        (HAND.replace("Frames: 2", "Frames: 1"), 25, "does not match"),
    ];
    for (text, line, want) in cases {
        let err = read_bvh(&text).unwrap_err();
        assert_eq!(err.line, line, "{err}");
        assert!(err.to_string().contains(want), "{err}");
        assert!(
            err.to_string().starts_with(&format!("line {line}: ")),
            "{err}"
        );
    }
}

/// The positions CSV and `strider export --format csv` are one writer with two number
/// styles: 7 decimals as they round, 6 decimals with `-0` tidied.
#[test]
fn positions_csv_keeps_seven_decimals_and_the_export_six() {
    let sk = figure::builtin_skeleton(1.75).unwrap();
    let poses = random_poses(&sk, 2, 3);
    let mut buf = Vec::new();
    write_positions_csv(&sk, &poses, 30.0, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let row: Vec<&str> = text.lines().nth(2).unwrap().split(',').collect();
    assert_eq!(row[..3], ["0", "0.000000", sk.names()[1].as_str()]);
    for v in &row[3..] {
        assert_eq!(v.split('.').nth(1).map(str::len), Some(7), "{v}");
    }
    let scene = strider::scene::builtin();
    let mut buf = Vec::new();
    strider::export::csv::write_csv(&scene, 0..1, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert_eq!(text.lines().next(), Some(strider::export::csv::HEADER));
    for line in text.lines().skip(1) {
        for v in line.split(',').skip(3) {
            assert_eq!(v.split('.').nth(1).map(str::len), Some(6), "{line}");
            assert!(!v.starts_with("-0.000000"), "{line}");
        }
    }
}

/// Runs `strider export` of the default scene's first frames to `out`.
fn export(format: &str, out: &Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_strider"))
        .arg("export")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.xml"))
        .args(["--format", format, "--frames", "0..40", "-o"])
        .arg(out)
        .output()
        .unwrap()
}

fn export_dir(name: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("bvh-export")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[cfg(unix)]
#[test]
fn export_never_follows_a_link_at_the_old_temporary_name() {
    let dir = export_dir("planted");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    std::os::unix::fs::symlink(&victim, dir.join(".walk.bvh.tmp")).unwrap();
    let out = dir.join("walk.bvh");
    let o = export("bvh", &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    let clip = read_bvh(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(clip.len(), 40);
    let link = std::fs::symlink_metadata(dir.join(".walk.bvh.tmp")).unwrap();
    assert!(link.file_type().is_symlink());
}

#[test]
fn parallel_exports_to_one_file_each_leave_it_complete() {
    let dir = export_dir("parallel");
    let reference = dir.join("ref.csv");
    assert!(export("csv", &reference).status.success());
    let want = std::fs::read(&reference).unwrap();
    let out = dir.join("walk.csv");
    for round in 0..3 {
        let outputs: Vec<std::process::Output> = std::thread::scope(|s| {
            let runs: Vec<_> = (0..3).map(|_| s.spawn(|| export("csv", &out))).collect();
            runs.into_iter().map(|r| r.join().unwrap()).collect()
        });
        for o in &outputs {
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        assert!(
            std::fs::read(&out).unwrap() == want,
            "round {round}: not one run's file"
        );
        assert_eq!(names_in(&dir), ["ref.csv", "walk.csv"], "round {round}");
    }
}

/// The streamed writer (one pose at a time, for `strider export`) writes the bytes the
/// slice writer does, and stops at the first error of its pose source.
#[test]
fn streamed_bvh_is_the_slice_writer_byte_for_byte() {
    let sk = figure::builtin_skeleton(1.75).unwrap();
    let poses = random_poses(&sk, 40, 7);
    let mut whole = Vec::new();
    write_bvh(&sk, &poses, 30.0, &mut whole).unwrap();
    let mut streamed = Vec::new();
    strider::export::bvh::write_bvh_with(
        &sk,
        poses.len(),
        30.0,
        |k, pose| {
            pose.clone_from(&poses[k]);
            Ok(())
        },
        &mut streamed,
    )
    .unwrap();
    assert_eq!(String::from_utf8(streamed), String::from_utf8(whole));
    let mut cut = Vec::new();
    let e = strider::export::bvh::write_bvh_with(
        &sk,
        poses.len(),
        30.0,
        |k, pose| {
            if k == 5 {
                return Err(std::io::Error::other("stop"));
            }
            pose.clone_from(&poses[k]);
            Ok(())
        },
        &mut cut,
    )
    .expect_err("the source's error");
    assert_eq!(e.to_string(), "stop");
    // The five frames before the error, then nothing.
    let text = String::from_utf8(cut).unwrap();
    let rows = text.split("Frame Time:").nth(1).unwrap().lines().count() - 1;
    assert_eq!(rows, 5, "{text}");
}
