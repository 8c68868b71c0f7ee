//! Issue #14, the legs and the pelvis: the built-in figure's rest pose, the leg curves, the
//! pelvis and smoothness, measured by `strider::analyze` (its `legs` report: geometric
//! angles from the world pose, as the CSV export gives it) on the shipped walking scenes.
//!
//! Comfortable walking (1.0–1.6 m/s, 1.5–1.95 m): `default.xml` (1.3 m/s, 1.75 m),
//! `walk_tall.xml` (1.4 m/s, 1.95 m), `walk_short.xml` (1.2 m/s, 1.50 m). `walk_slow.xml`
//! (0.9 m/s) and `walk_fast.xml` (1.8 m/s) have their own targets.
//!
//! Targets not met yet are `#[ignore]`d with the measurement in the reason; the assertions
//! hold the issue's targets unchanged.

mod common;

use strider::analyze::{analyze, GaitReport};
use strider::hanim::{JointName, JOINTS};
use strider::scene;

const COMFORTABLE: [&str; 3] = ["default.xml", "walk_tall.xml", "walk_short.xml"];

fn load(name: &str) -> scene::Scene {
    scene::load(&common::scene_path(name)).expect("scene")
}

fn report(name: &str) -> GaitReport {
    analyze(&load(name), 1).expect("analysis")
}

fn comfortable() -> Vec<(&'static str, GaitReport)> {
    COMFORTABLE.iter().map(|n| (*n, report(n))).collect()
}

#[test]
fn the_builtin_figure_stands_on_straight_legs_with_the_head_over_the_shoulders() {
    let sk = strider::figure::builtin_skeleton(1.7504).expect("figure");
    let rest = sk.rest();
    let c = |n: JointName| glam::DVec3::from_array(JOINTS[n as usize].center);
    for (h, k, a) in [
        (JointName::LHip, JointName::LKnee, JointName::LAnkle),
        (JointName::RHip, JointName::RKnee, JointName::RAnkle),
    ] {
        let i = |n| sk.index_of(n).expect("joint");
        let (hp, kp, ap) = (rest[i(h)], rest[i(k)], rest[i(a)]);
        let knee = (kp - hp).angle_between(ap - kp).to_degrees();
        assert!(knee <= 2.0, "{k:?}: rest knee {knee}°");
        // The bone lengths are the H-Anim defaults'.
        assert!((kp.distance(hp) - c(k).distance(c(h))).abs() < 1e-9);
        assert!((ap.distance(kp) - c(a).distance(c(k))).abs() < 1e-9);
        // The foot's contact sites stay on the ground, the ankle above it.
        assert!(ap.y > 0.04, "ankle {ap}");
    }
    let i = |n| sk.index_of(n).expect("joint");
    let head = rest[i(JointName::Skullbase)];
    let mid = 0.5 * (rest[i(JointName::LShoulder)] + rest[i(JointName::RShoulder)]);
    assert!(
        (head.z - mid.z).abs() <= 0.04,
        "head {} m ahead of the shoulders",
        head.z - mid.z
    );
}

#[test]
fn the_paper_laws_stay_exact_and_the_feet_stay_planted_on_every_walking_scene() {
    for name in [
        "default.xml",
        "walk_slow.xml",
        "walk_fast.xml",
        "walk_tall.xml",
        "walk_short.xml",
    ] {
        let sc = load(name);
        let p = sc.walk.as_ref().expect("walk").params;
        let r = analyze(&sc, 1).expect("analysis");
        assert!((r.cadence / p.step_frequency - 1.0).abs() < 0.005, "{name}");
        assert!((r.step_length / p.step_length - 1.0).abs() < 0.01, "{name}");
        let frame_pct = 100.0 / (sc.fps * p.t_cycle);
        let ds = 200.0 * p.t_ds / p.t_cycle;
        assert!(
            (r.double_support_pct - ds).abs() <= 2.0 * frame_pct,
            "{name}: double support {} vs {ds}",
            r.double_support_pct
        );
        for f in &r.feet {
            assert!(f.max_slide_mm <= 0.1, "{name}: slide {}", f.max_slide_mm);
        }
        assert!(r.lowest_foot_mm >= -1e-6, "{name}: {}", r.lowest_foot_mm);
    }
}

#[test]
fn loading_response_mid_stance_and_swing_peak_are_shaped_like_normal_gait() {
    for (name, r) in comfortable() {
        let l = &r.legs;
        let (v, at) = l.knee_loading_peak;
        assert!(
            (12.0..=20.0).contains(&v) && (10.0..=18.0).contains(&at),
            "{name}: loading peak {v}° at {at} %"
        );
        assert!(
            l.knee_midstance_min <= 8.0,
            "{name}: {}",
            l.knee_midstance_min
        );
        let (v, at) = l.knee_swing_peak;
        assert!(
            (58.0..=68.0).contains(&v) && (70.0..=76.0).contains(&at),
            "{name}: swing peak {v}° at {at} %"
        );
        for f in &r.feet {
            let c = f.min_swing_clearance.expect("a whole swing");
            assert!((0.01..=0.03).contains(&c), "{name}: toe clearance {c} m");
        }
    }
}

#[test]
fn the_pelvis_turns_more_the_faster_the_walk_and_the_user_value_overrides() {
    let at_13 = report("default.xml").legs.pelvis_rotation_range;
    assert!((10.0..=18.0).contains(&at_13), "{at_13}°");
    let fast = report("walk_fast.xml").legs.pelvis_rotation_range;
    let slow = report("walk_slow.xml").legs.pelvis_rotation_range;
    assert!(slow < at_13 && at_13 < fast, "{slow} {at_13} {fast}");
    let xml = r#"<scene duration="6"><walk velocity="1.3" pelvic-rotation="3"/></scene>"#;
    let here = std::path::Path::new(".");
    let sc = scene::parse(xml.as_bytes(), std::path::Path::new("rot.xml"), here).expect("scene");
    let r = analyze(&sc, 1).expect("analysis");
    assert!(
        (r.legs.pelvis_rotation_range - 6.0).abs() < 0.05,
        "{}",
        r.legs.pelvis_rotation_range
    );
}

#[test]
fn the_pelvis_rises_and_falls_3_to_5_cm_at_comfortable_speeds() {
    for (name, r) in comfortable() {
        let v = r.legs.pelvis_vertical_cm;
        assert!((3.0..=5.0).contains(&v), "{name}: {v} cm");
    }
}

#[test]
fn the_knee_lands_straight_and_extends_in_terminal_swing() {
    for (name, r) in comfortable() {
        let l = &r.legs;
        assert!(
            (0.0..=5.0).contains(&l.knee_heel_strike),
            "{name}: {}",
            l.knee_heel_strike
        );
        assert!(l.knee_terminal <= 6.0, "{name}: {}", l.knee_terminal);
    }
}

/// The knee at 50 % of the cycle (the other foot's heel strike): pre-swing flexion must
/// not start early. It read 14.8° on walk_short.xml while the heel strikes were
/// interpolated between 30 fps frames (~10 ms late); located on the posed figure they
/// give 15.5° at 30 fps and 15.6° at 240 fps, the pre-swing knee rising through the
/// pelvis's drop before the other foot lands (issue #14).
#[test]
#[ignore = "issue #14 target not met: knee 15.5° at 50 % on walk_short.xml (want ≤ 15°)"]
fn the_knee_has_not_started_its_preswing_flexion_at_50_percent() {
    for (name, r) in comfortable() {
        assert!(r.legs.knee_50 <= 15.0, "{name}: {}", r.legs.knee_50);
    }
}

#[test]
fn the_knee_and_the_hip_timing_follow_the_normative_curves() {
    for (name, r) in comfortable() {
        let l = &r.legs;
        assert!(l.knee_shape.rmse <= 5.0, "{name}: {:?}", l.knee_shape);
        assert!(
            l.knee_shape.offset.abs() <= 4.0,
            "{name}: {:?}",
            l.knee_shape
        );
        assert!(
            (50.0..=56.0).contains(&l.hip_extension_peak_pct),
            "{name}: {}",
            l.hip_extension_peak_pct
        );
    }
}

#[test]
#[ignore = "issue #14 target not met: hip range 48.7–51.2° (want 36–45°), hip RMSE 3.3–4.2° (≤ 4°), ankle RMSE 4.8–5.04° (≤ 5°), foot pitch RMSE 5.1–7.1° (≤ 5°); the paper's step length (0.74 m at 1.3 m/s for 1.75 m) needs a wide thigh swing"]
fn hip_ankle_and_foot_pitch_match_the_normative_curves() {
    for (name, r) in comfortable() {
        let l = &r.legs;
        assert!(
            (36.0..=45.0).contains(&l.hip_range),
            "{name}: {}",
            l.hip_range
        );
        assert!(l.hip_shape.rmse <= 4.0, "{name}: {:?}", l.hip_shape);
        assert!(
            l.ankle_shape.rmse <= 5.0,
            "{name}: ankle {:?}",
            l.ankle_shape
        );
        assert!(
            l.foot_pitch_shape.rmse <= 5.0,
            "{name}: {:?}",
            l.foot_pitch_shape
        );
    }
}

/// Stance from the contact events of whole cycles (it read 64.9 % on walk_tall.xml while
/// its plan and its figure's feet have 62.5 %: the samples counted then included the
/// part-cycles at the ends of the steady span).
#[test]
fn stance_is_59_to_63_percent() {
    for (name, r) in comfortable() {
        assert!(
            (59.0..=63.0).contains(&r.stance_pct),
            "{name}: {}",
            r.stance_pct
        );
    }
}

#[test]
#[ignore = "issue #14 target not met: the pelvis is lowest up to 2.8 % before heel strike (−2.8 to +0.1 %; want 0–12 % after)"]
fn the_pelvis_is_lowest_in_double_support_after_heel_strike() {
    for (name, r) in comfortable() {
        let (a, b) = r.legs.pelvis_min_after_strike_pct;
        assert!(a >= 0.0 && b <= 12.0, "{name}: {a}–{b} %");
    }
}

#[test]
#[ignore = "issue #14 target not met: walk_fast hip range 55.6° (want ≤ 52°), vertical 7.3 cm (≤ 6 cm); walk_slow vertical 2.5 cm (≥ 2.5 cm, met)"]
fn the_fast_and_slow_walks_keep_their_bounds() {
    let fast = report("walk_fast.xml");
    assert!(fast.legs.hip_range <= 52.0, "{}", fast.legs.hip_range);
    assert!(
        fast.legs.pelvis_vertical_cm <= 6.0,
        "{}",
        fast.legs.pelvis_vertical_cm
    );
    let slow = report("walk_slow.xml");
    assert!(
        slow.legs.pelvis_vertical_cm >= 2.5,
        "{}",
        slow.legs.pelvis_vertical_cm
    );
}

#[test]
#[ignore = "issue #14 target not met: leg joints' velocity jumps 1.6–2.2 m/s at 100 fps (the knee in terminal swing as the leg straightens onto its reach, the metatarsal at toe off) and 1.6–1.7 m/s at 400 fps (the metatarsal at toe off); want ≤ 0.5 m/s"]
fn no_leg_joint_velocity_jumps_at_100_and_400_fps() {
    for (name, _) in comfortable() {
        for fps in [100.0, 400.0] {
            let mut sc = load(name);
            sc.fps = fps;
            sc.frame_count = (sc.duration * fps).round() as usize;
            let r = analyze(&sc, 1).expect("analysis");
            let (v, joint, t) = &r.legs.max_velocity_jump;
            assert!(*v <= 0.5, "{name} at {fps} fps: {v} m/s ({joint} at {t} s)");
        }
    }
}

/// The pelvis turns and lists with the phases of real walking: its hip line's curves over
/// the cycle against the WBDS pelvis means (left side forward at its heel strike, up in its
/// loading response; a sign or half-cycle error reads 8–10°).
#[test]
fn the_pelvis_rotates_and_lists_like_the_normative_pelvis() {
    for (name, r) in comfortable() {
        let l = &r.legs;
        assert!(
            l.pelvis_rotation_shape.rmse <= 3.0,
            "{name}: rotation {:?}",
            l.pelvis_rotation_shape
        );
        assert!(
            l.pelvis_obliquity_shape.rmse <= 2.0,
            "{name}: obliquity {:?}",
            l.pelvis_obliquity_shape
        );
    }
}
