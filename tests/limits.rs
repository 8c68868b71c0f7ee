//! The figure's joint limits constrain the walk and goal-directed motion (issue #14, item 6):
//! the IK chooses a swivel within them where one exists, and where none does, the motion is
//! drawn as computed and a warning names the joint, the axis, the amount and the time.

mod common;

use common::TempDir;
use strider::figure::{builtin_raw, to_xml, RawJoint};
use strider::hanim::JointName;
use strider::motion::Animator;
use strider::scene;
use strider::skeleton::JointLimits;

/// The built-in figure with `edit` applied to every joint, written into `dir` as
/// `fig.xml`, and a walking scene that uses it.
fn walking_scene_with(dir: &TempDir, edit: &dyn Fn(&mut RawJoint)) -> scene::Scene {
    fn visit(j: &mut RawJoint, edit: &dyn Fn(&mut RawJoint)) {
        edit(j);
        for c in &mut j.children {
            visit(c, edit);
        }
    }
    let mut fig = builtin_raw();
    visit(&mut fig.root, edit);
    std::fs::write(dir.join("fig.xml"), to_xml(&fig)).expect("figure written");
    let scene =
        r#"<scene fps="30" duration="3"><figure src="fig.xml"/><walk velocity="1.3"/></scene>"#;
    let path = dir.join("walk.xml");
    std::fs::write(&path, scene).expect("scene written");
    scene::load(&path).expect("the scene loads")
}

fn deg(lo: f64, hi: f64) -> Option<(f64, f64)> {
    Some((lo.to_radians(), hi.to_radians()))
}

#[test]
fn the_shipped_walks_stay_within_the_built_in_figures_anatomical_ranges() {
    for name in [
        "default.xml",
        "walk_slow.xml",
        "walk_fast.xml",
        "walk_short.xml",
        "walk_tall.xml",
        "walk_start_stop.xml",
        "walk_exaggerated.xml",
    ] {
        let sc = scene::load(&common::scene_path(name)).expect("scene");
        let a = Animator::new(&sc).expect("motion");
        let outside: Vec<&String> = a
            .warnings()
            .iter()
            .filter(|w| w.contains("leaves its limit"))
            .collect();
        assert!(outside.is_empty(), "{name}: {outside:?}");
    }
}

#[test]
fn a_knee_that_cannot_bend_far_enough_is_reported_with_the_amount_and_the_time() {
    let dir = TempDir::new("limits-knee");
    let sc = walking_scene_with(&dir, &|j| {
        if matches!(j.name, JointName::LKnee | JointName::RKnee) {
            j.limits = JointLimits {
                x: deg(-5.0, 40.0),
                y: None,
                z: None,
            };
        }
    });
    let a = Animator::new(&sc).expect("the run goes on");
    for knee in ["l_knee", "r_knee"] {
        let w = a
            .warnings()
            .iter()
            .find(|w| w.contains(&format!("the {knee} joint leaves its limit on x")))
            .unwrap_or_else(|| panic!("no warning for {knee}: {:?}", a.warnings()));
        // The swing knee flexes ~66°: 40° is exceeded by ~26°.
        let by: f64 = w
            .split("by up to ")
            .nth(1)
            .and_then(|r| r.split('°').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no amount in {w}"));
        assert!((15.0..=35.0).contains(&by), "{w}");
        assert!(w.contains(" s; outside at "), "{w}");
        assert!(w.contains("(-5.0° to 40.0°)"), "{w}");
    }
}

#[test]
fn the_walk_swivels_the_leg_to_keep_a_hip_within_a_rotation_limit() {
    // A hip that must stay turned out by at least 4° (y, about the vertical): the knee-forward
    // swivel breaks it, a turned-out knee keeps it; no warning, and every sampled hip within.
    let dir = TempDir::new("limits-hip");
    let turned_out = |j: &mut RawJoint| match j.name {
        JointName::LHip => j.limits.y = deg(4.0, 45.0),
        JointName::RHip => j.limits.y = deg(-45.0, -4.0),
        _ => {}
    };
    let sc = walking_scene_with(&dir, &turned_out);
    let a = Animator::new(&sc).expect("motion");
    let hips: Vec<&String> = a
        .warnings()
        .iter()
        .filter(|w| w.contains("_hip joint"))
        .collect();
    assert!(hips.is_empty(), "{hips:?}");
    let sk = &sc.skeleton;
    let plain = Animator::new(&scene::builtin()).expect("motion");
    let mut pose = sk.rest_pose();
    let mut base = sk.rest_pose();
    let mut swivelled = 0;
    for i in 0..90 {
        let t = 1.0 + i as f64 / 30.0;
        a.pose_at(sk, t, &mut pose);
        plain.pose_at(&scene::builtin().skeleton, t, &mut base);
        for (name, lo, hi) in [(JointName::LHip, 4.0, 45.0), (JointName::RHip, -45.0, -4.0)] {
            let j = sk.index_of(name).expect("hip");
            let q = pose.local[j];
            let lim = sk.limits()[j].to_ik().expect("limited");
            assert!(lim.contains(q), "{name} at {t} s outside {lo}..{hi}");
            if q.angle_between(base.local[j]) > 1e-6 {
                swivelled += 1;
            }
        }
    }
    assert!(swivelled > 0, "the limit changed nothing");
}
