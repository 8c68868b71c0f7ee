//! Scripted low-level motion in scenes (`<path>`, `<keyframes>`, `<goal>`) and the CSV
//! export: the closed-form properties, and the loader's errors with their positions.

mod common;

use std::path::Path;

use glam::{DQuat, DVec3, EulerRot};
use strider::export::csv::{write_csv, HEADER};
use strider::hanim::JointName;
use strider::motion::Animator;
use strider::scene::{self, Scene};
use strider::skeleton::WorldPose;

fn parse(src: &str) -> Scene {
    match scene::parse(src.as_bytes(), Path::new("t.xml"), Path::new(".")) {
        Ok(s) => s,
        Err(e) => panic!("scene does not load: {e}"),
    }
}

fn parse_err(src: &str) -> String {
    match scene::parse(src.as_bytes(), Path::new("t.xml"), Path::new(".")) {
        Ok(_) => panic!("scene loaded but should not"),
        Err(e) => e.to_string(),
    }
}

/// CSV rows: (frame, time, joint, position).
fn export(sc: &Scene) -> (String, Vec<(usize, f64, String, DVec3)>) {
    let mut buf = Vec::new();
    write_csv(sc, 0..sc.frame_count, &mut buf).expect("export");
    let text = String::from_utf8(buf).expect("utf-8");
    let rows = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 6, "row `{l}`");
            let n = |i: usize| f[i].parse::<f64>().expect("a number");
            (
                f[0].parse().expect("frame"),
                n(1),
                f[2].to_string(),
                DVec3::new(n(3), n(4), n(5)),
            )
        })
        .collect();
    (text, rows)
}

fn joint_rows(rows: &[(usize, f64, String, DVec3)], joint: &str) -> Vec<(f64, DVec3)> {
    rows.iter()
        .filter(|r| r.2 == joint)
        .map(|r| (r.1, r.3))
        .collect()
}

fn world_at(sc: &Scene, a: &Animator, t: f64) -> WorldPose {
    let sk = &sc.skeleton;
    let mut pose = sk.rest_pose();
    let mut world = WorldPose::default();
    a.world_at(sk, t, &mut pose, &mut world);
    world
}

const REACH: &str = r#"<scene fps="30" duration="2">
  <path joint="r_wrist" tension="0.5" start="0.25">
    <point x="-0.1984" y="0.8661" z="-0.0583"/>
    <point x="-0.2300" y="1.0000" z="0.2200"/>
    <point x="-0.2000" y="1.2200" z="0.3800"/>
    <velocity><key t="0" v="0"/><key t="0.75" v="VPEAK"/><key t="1.5" v="0"/></velocity>
  </path>
</scene>"#;

/// The reach scene with the velocity peak that makes the triangle's area the path length.
fn reach_scene() -> (Scene, f64) {
    let probe = parse_err(&REACH.replace("VPEAK", "1"));
    // "… covers 0.75 m but the path is L m long …"
    let l: f64 = probe
        .split("the path is ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no length in `{probe}`"));
    let vpeak = l / 0.75;
    (
        parse(&REACH.replace("VPEAK", &format!("{vpeak:.17}"))),
        vpeak,
    )
}

#[test]
fn an_exported_wrist_on_a_path_is_at_s_of_t_along_it() {
    let (sc, vpeak) = reach_scene();
    let motion = &sc.script.paths[0].motion;
    let (_, rows) = export(&sc);
    let wrist = joint_rows(&rows, "r_wrist");
    assert_eq!(wrist.len(), sc.frame_count);
    for (t, p) in wrist {
        // S(t) in closed form: the integral of the triangle velocity curve from t0 = 0.25 s.
        let tau = (t - 0.25).clamp(0.0, 1.5);
        let s = if tau <= 0.75 {
            0.5 * vpeak / 0.75 * tau * tau
        } else {
            let r = 1.5 - tau;
            vpeak * 0.75 - 0.5 * vpeak / 0.75 * r * r
        };
        assert!(
            (motion.distance(t) - s).abs() < 1e-9,
            "S({t}) = {} vs {s}",
            motion.distance(t)
        );
        let on_path = motion.table().point_at_length(s);
        assert!(
            p.distance(on_path) < 1e-4,
            "t = {t}: wrist {p} vs path {on_path} ({} m)",
            p.distance(on_path)
        );
    }
}

#[test]
fn constant_velocity_on_a_straight_path_is_uniform_and_moves_the_root_exactly() {
    let sc = parse(
        r#"<scene fps="20" duration="2">
  <path joint="HumanoidRoot">
    <point x="0" y="0.8238" z="0"/><point x="0" y="0.8238" z="1"/>
    <velocity><key t="0" v="0.5"/><key t="2" v="0.5"/></velocity>
  </path>
</scene>"#,
    );
    let a = Animator::new(&sc).expect("motion");
    let motion = &sc.script.paths[0].motion;
    let sk = &sc.skeleton;
    let mut pose = sk.rest_pose();
    for i in 0..sc.frame_count {
        let t = i as f64 / sc.fps;
        a.pose_at(sk, t, &mut pose);
        assert_eq!(pose.root_position, motion.position(t), "root at t = {t}");
        let expected = DVec3::new(0.0, 0.8238, 0.5 * t);
        assert!(
            pose.root_position.distance(expected) < 1e-8,
            "t = {t}: {} vs {expected}",
            pose.root_position
        );
    }
    // Uniform: equal steps between frames.
    let (_, rows) = export(&sc);
    let root = joint_rows(&rows, "HumanoidRoot");
    for w in root.windows(2) {
        let step = w[1].1.z - w[0].1.z;
        assert!((step - 0.5 / 20.0).abs() < 2e-6, "step {step}");
    }
}

#[test]
fn keyframes_hit_their_key_angles_at_key_times() {
    let sc = parse(
        r#"<scene fps="10" duration="2">
  <keyframes joint="skullbase" tension="0.3">
    <key t="0" rx="0" ry="10" rz="0"/>
    <key t="0.5" rx="-20" ry="30" rz="5"/>
    <key t="1.5" rx="15" ry="-10" rz="-5"/>
  </keyframes>
</scene>"#,
    );
    let a = Animator::new(&sc).expect("motion");
    let sk = &sc.skeleton;
    let head = sk.index_of(JointName::Skullbase).expect("skullbase");
    let mut pose = sk.rest_pose();
    for (t, rx, ry, rz) in [
        (0.0, 0.0, 10.0, 0.0),
        (0.5, -20.0, 30.0, 5.0),
        (1.5, 15.0, -10.0, -5.0),
        (1.9, 15.0, -10.0, -5.0),
    ] {
        a.pose_at(sk, t, &mut pose);
        let want = DQuat::from_euler(
            EulerRot::YXZ,
            f64::to_radians(ry),
            f64::to_radians(rx),
            f64::to_radians(rz),
        );
        assert!(
            pose.local[head].angle_between(want) < 1e-9,
            "t = {t}: {:?} vs {want:?}",
            pose.local[head]
        );
    }
}

#[test]
fn a_reachable_goal_arrives_on_time_and_holds() {
    let sc = parse(
        r#"<scene fps="30" duration="2">
  <goal joint="l_wrist" start="0.2" t="1.0" x="0.25" y="1.15" z="0.30"/>
</scene>"#,
    );
    let a = Animator::new(&sc).expect("motion");
    assert!(a.warnings().is_empty(), "{:?}", a.warnings());
    let sk = &sc.skeleton;
    let wrist = sk.index_of(JointName::LWrist).expect("l_wrist");
    let target = DVec3::new(0.25, 1.15, 0.30);
    let rest = sk.rest()[wrist];
    // Before the start: the rest pose.
    let w = world_at(&sc, &a, 0.1);
    assert!(w.pos[wrist].distance(rest) < 1e-12);
    // On the way: strictly between, eased (slow at the start).
    let early = world_at(&sc, &a, 0.3).pos[wrist].distance(rest);
    let mid = world_at(&sc, &a, 0.6).pos[wrist].distance(rest);
    assert!(early > 0.0 && early < 0.1 * mid, "early {early}, mid {mid}");
    for t in [1.0, 1.5, 59.0 / 30.0] {
        let p = world_at(&sc, &a, t).pos[wrist];
        assert!(
            p.distance(target) < 1e-6,
            "t = {t}: {p} ({} m off)",
            p.distance(target)
        );
    }
}

#[test]
fn an_unreachable_goal_warns_with_the_miss_and_the_run_goes_on() {
    let src = r#"<scene fps="30" duration="1.5">
  <goal joint="r_wrist" t="1.0" x="-0.2" y="1.4" z="1.5"/>
</scene>"#;
    let sc = parse(src);
    let a = Animator::new(&sc).expect("the run goes on");
    assert_eq!(a.warnings().len(), 1, "{:?}", a.warnings());
    let w = &a.warnings()[0];
    let sk = &sc.skeleton;
    let rest = sk.rest();
    let [s, e, wr] = [JointName::RShoulder, JointName::RElbow, JointName::RWrist]
        .map(|j| sk.index_of(j).expect("arm"));
    let reach = rest[s].distance(rest[e]) + rest[e].distance(rest[wr]);
    let target = DVec3::new(-0.2, 1.4, 1.5);
    let miss = rest[s].distance(target) - reach;
    assert!(w.starts_with("t.xml:2:3: warning:"), "{w}");
    assert!(
        w.contains(&format!("{miss:.4} m")),
        "{w} (expected {miss:.4} m)"
    );
    // The limb points at the target, fully stretched.
    let p = world_at(&sc, &a, 1.2).pos[wr];
    let dir = (p - rest[s]).normalize();
    assert!(dir.angle_between((target - rest[s]).normalize()) < 1e-6);
    assert!((p.distance(rest[s]) - reach).abs() < 1e-6);
    // Export still works.
    let (_, rows) = export(&sc);
    assert!(!rows.is_empty());
}

#[test]
fn a_path_on_an_unsupported_joint_is_a_located_error_listing_the_valid_ones() {
    let e = parse_err(
        "<scene>\n  <path joint=\"l_knee\">\n    <point x=\"0\" y=\"0\" z=\"0\"/>\n  </path>\n</scene>",
    );
    assert!(e.starts_with("t.xml:2:9:"), "{e}");
    assert!(e.contains("l_knee"), "{e}");
    for j in ["HumanoidRoot", "l_ankle", "r_ankle", "l_wrist", "r_wrist"] {
        assert!(e.contains(j), "{e} lacks {j}");
    }
}

#[test]
fn a_velocity_curve_of_the_wrong_length_names_both_lengths_at_the_velocity_element() {
    let e = parse_err(
        r#"<scene>
  <path joint="HumanoidRoot">
    <point x="0" y="0.8" z="0"/><point x="0" y="0.8" z="1"/>
    <velocity><key t="0" v="1"/><key t="2" v="1"/></velocity>
  </path>
</scene>"#,
    );
    assert!(e.starts_with("t.xml:4:5:"), "{e}");
    assert!(e.contains("covers 2 m") && e.contains("path is 1"), "{e}");
}

#[test]
fn keyframes_on_a_joint_the_figure_lacks_name_the_joint_and_line() {
    let e = parse_err(
        "<scene>\n\n  <keyframes joint=\"l_thumb1\"><key t=\"0\"/></keyframes>\n</scene>",
    );
    assert!(e.starts_with("t.xml:3:14:"), "{e}");
    assert!(e.contains("no joint `l_thumb1`"), "{e}");
}

#[test]
fn an_unknown_attribute_in_point_suggests_the_right_one() {
    let e = parse_err(
        "<scene>\n  <path joint=\"r_wrist\">\n    <point x=\"0\" y=\"1\" zz=\"0\"/>\n  </path>\n</scene>",
    );
    assert!(e.starts_with("t.xml:3:24:"), "{e}");
    assert!(
        e.contains("unknown attribute `zz`") && e.contains("did you mean `z`"),
        "{e}"
    );
}

#[test]
fn overlapping_goals_and_goals_on_other_joints_are_errors() {
    let e = parse_err(
        "<scene>\n  <goal joint=\"l_wrist\" t=\"1\" x=\"0\" y=\"1\" z=\"0\"/>\n  <goal joint=\"l_wrist\" start=\"0.5\" t=\"2\" x=\"0\" y=\"1\" z=\"0\"/>\n</scene>",
    );
    assert!(
        e.starts_with("t.xml:3:3:") && e.contains("before the previous goal"),
        "{e}"
    );
    let e = parse_err(
        "<scene>\n  <goal joint=\"skullbase\" t=\"1\" x=\"0\" y=\"1\" z=\"0\"/>\n</scene>",
    );
    assert!(e.starts_with("t.xml:2:9:") && e.contains("l_wrist"), "{e}");
}

#[test]
fn csv_has_the_header_one_row_per_frame_and_joint_and_six_decimals() {
    let sc = parse(r#"<scene fps="10" duration="0.5"><walk velocity="1.2"/></scene>"#);
    let (text, rows) = export(&sc);
    assert_eq!(text.lines().next(), Some(HEADER));
    assert_eq!(HEADER, "frame,time,joint,x,y,z");
    let per_frame = sc.skeleton.len() + 4;
    assert_eq!(rows.len(), sc.frame_count * per_frame);
    let names: Vec<&str> = rows[..per_frame].iter().map(|r| r.2.as_str()).collect();
    assert_eq!(names[0], "HumanoidRoot");
    assert_eq!(
        &names[per_frame - 4..],
        &["l_heel", "l_toe", "r_heel", "r_toe"]
    );
    for line in text.lines().skip(1) {
        for field in line.split(',').skip(3).chain(line.split(',').nth(1)) {
            let decimals = field.split_once('.').map(|(_, d)| d.len());
            assert_eq!(decimals, Some(6), "`{field}` in `{line}`");
        }
    }
}

#[test]
fn the_export_command_writes_csv_and_a_bvh_that_reimports_where_the_csv_says() {
    let dir = common::TempDir::new("script-export");
    let scene_path = common::scene_path("default.xml");
    let run = |format: &str, out: &Path| {
        common::strider()
            .arg("export")
            .arg(&scene_path)
            .args(["--format", format, "--frames", "0..45", "-o"])
            .arg(out)
            .output()
            .expect("run strider")
    };
    let csv_path = dir.join("motion.csv");
    let bvh_path = dir.join("motion.bvh");
    for (format, path) in [("csv", &csv_path), ("bvh", &bvh_path)] {
        common::assert_success(&run(format, path));
    }
    let text = std::fs::read_to_string(&csv_path).expect("csv written");
    // The walking default figure: 20 joints + 4 contact sites per frame.
    assert_eq!(text.lines().count(), 1 + 45 * 24);
    let clip = strider::export::bvh::read_bvh(&std::fs::read_to_string(&bvh_path).expect("bvh"))
        .expect("our BVH reads back");
    let mut worst = 0.0f64;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let frame: usize = f[0].parse().expect("frame");
        let joint = f[2];
        if joint.ends_with("_heel") || joint.ends_with("_toe") {
            continue;
        }
        let want = glam::DVec3::new(
            f[3].parse().expect("x"),
            f[4].parse().expect("y"),
            f[5].parse().expect("z"),
        );
        let got = clip
            .joint_positions(frame)
            .into_iter()
            .find(|(n, _)| n == joint)
            .map(|(_, p)| p)
            .expect("joint in the BVH");
        worst = worst.max(got.distance(want));
    }
    assert!(worst < 1e-4, "BVH joints are {worst} m from the CSV");
    let leftovers: Vec<_> = common::files_in(&dir)
        .into_iter()
        .filter(|n| n != "motion.csv" && n != "motion.bvh")
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
