//! The upper body of the walk measured as a lab would (`strider::analyze`, geometric
//! angles between joint centres, see `src/analyze/upper.rs`) against issue #14's targets.
//! Comfortable-walking targets hold at 1.0–1.6 m/s and heights 1.5–1.95 m; smoothness
//! holds on every shipped walking scene.

mod common;

use strider::analyze::{analyze, upper::UpperReport};
use strider::scene;

fn load(name: &str) -> scene::Scene {
    scene::load(&common::scene_path(name)).expect("scene")
}

fn upper(name: &str) -> UpperReport {
    analyze(&load(name), 1).expect("analysis").upper
}

/// The shipped walks at comfortable speeds and heights (checked below).
const COMFORTABLE: [&str; 3] = ["default.xml", "walk_short.xml", "walk_tall.xml"];

fn within(name: &str, what: &str, v: f64, lo: f64, hi: f64) {
    assert!(
        (lo..=hi).contains(&v),
        "{name}: {what} {v:.2} outside {lo}–{hi}"
    );
}

#[test]
fn the_comfortable_walks_are_at_comfortable_speeds_and_heights() {
    for name in COMFORTABLE {
        let p = load(name).walk.expect("walk").params;
        within(name, "speed m/s", p.velocity, 1.0, 1.6);
        within(name, "height m", p.body_height, 1.5, 1.95);
    }
}

#[test]
fn the_trunk_leans_twice_per_stride_and_lists() {
    for name in COMFORTABLE {
        let u = upper(name);
        within(name, "trunk lean range °", u.trunk_lean_range, 2.0, 7.0);
        within(
            name,
            "trunk obliquity range °",
            u.trunk_obliquity_range,
            1.5,
            6.0,
        );
    }
}

#[test]
fn the_trunk_is_nearly_upright_on_average_not_leaning_back() {
    // The built-in figure's rest trunk line leans 4.2° back (H-Anim 200x centres); walking,
    // it is upright within 2°, as the two motion-capture walkers are (−0.5° and −2.8°).
    for name in COMFORTABLE
        .iter()
        .chain(&["walk_slow.xml", "walk_fast.xml"])
    {
        let u = upper(name);
        within(name, "mean trunk lean", u.trunk_lean_mean, -2.0, 2.0);
    }
}

#[test]
fn the_thorax_counter_rotates_against_the_pelvis() {
    for name in COMFORTABLE {
        let u = upper(name);
        assert!(
            u.thorax_pelvis_correlation < -0.5,
            "{name}: the thorax turns with the pelvis (correlation {:.2})",
            u.thorax_pelvis_correlation
        );
        // Counter-rotation: the thorax against the pelvis turns more than the pelvis.
        assert!(
            u.thorax_pelvis_rotation_range > u.pelvis_rotation_range,
            "{name}: thorax − pelvis {:.1}° vs pelvis {:.1}°",
            u.thorax_pelvis_rotation_range,
            u.pelvis_rotation_range
        );
    }
}

/// Needs the pelvis rotation from data (the other half of issue #14: the plan's pelvis
/// still turns a fixed ±3°, which leaves thorax − pelvis at 9.9°).
#[test]
fn thorax_minus_pelvis_rotation_is_in_the_normal_range() {
    for name in COMFORTABLE {
        let u = upper(name);
        within(
            name,
            "thorax − pelvis rotation range °",
            u.thorax_pelvis_rotation_range,
            10.0,
            22.0,
        );
    }
}

/// Needs the built-in figure's rest pose with the head over the shoulders (the other half
/// of issue #14): the skull base rides on the spine joint of the built-in figure, so its
/// offset from the shoulders is the rest pose's (18.8° and 6.2 cm forward today).
#[test]
fn the_head_is_over_the_shoulders() {
    for name in COMFORTABLE {
        let u = upper(name);
        within(
            name,
            "neck line from vertical °",
            u.neck_from_vertical_max,
            0.0,
            12.0,
        );
        within(name, "head ahead cm (min)", u.head_ahead_cm.0, -4.0, 4.0);
        within(name, "head ahead cm (max)", u.head_ahead_cm.1, -4.0, 4.0);
    }
}

#[test]
fn the_head_is_stabilised_but_follows_the_trunk_partly() {
    for name in COMFORTABLE {
        let u = upper(name);
        assert!(
            u.head_pitch_range > 0.5 && u.head_pitch_range < u.trunk_lean_range,
            "{name}: head pitch range {:.2}° vs trunk {:.2}°",
            u.head_pitch_range,
            u.trunk_lean_range
        );
    }
}

#[test]
fn the_arms_swing_in_front_and_behind_the_trunk_with_nearly_straight_elbows_at_the_back() {
    for name in COMFORTABLE {
        let u = upper(name);
        within(name, "arm forward °", u.arm_forward_max, 15.0, 30.0);
        within(name, "arm back °", u.arm_back_max, 15.0, 30.0);
        within(name, "elbow min °", u.elbow_range.0, 0.0, 10.0);
        within(name, "elbow max °", u.elbow_range.1, 25.0, 45.0);
    }
}

#[test]
fn arm_swing_grows_with_speed() {
    let [slow, default, fast] = ["walk_slow.xml", "default.xml", "walk_fast.xml"].map(upper);
    let amp = |u: &UpperReport| u.arm_forward_max + u.arm_back_max;
    assert!(amp(&slow) < amp(&default) && amp(&default) < amp(&fast));
    let el = |u: &UpperReport| u.elbow_range.1 - u.elbow_range.0;
    assert!(el(&slow) < el(&default) && el(&default) < el(&fast));
    for u in [&slow, &fast] {
        assert!(u.elbow_range.0 <= 10.0, "elbow min {:.1}", u.elbow_range.0);
    }
}

#[test]
fn no_upper_body_joint_jumps_at_100_and_400_fps() {
    for name in [
        "default.xml",
        "walk_slow.xml",
        "walk_fast.xml",
        "walk_short.xml",
        "walk_tall.xml",
        "walk_start_stop.xml",
    ] {
        for fps in [100.0, 400.0] {
            let mut sc = load(name);
            sc.fps = fps;
            let u = analyze(&sc, 1).expect("analysis").upper;
            assert!(
                u.max_velocity_jump.0 <= 0.5,
                "{name} at {fps} fps: {:.3} m/s ({})",
                u.max_velocity_jump.0,
                u.max_velocity_jump.1
            );
        }
    }
}

#[test]
fn a_figure_standing_before_its_start_holds_its_upper_body_still() {
    let r = analyze(&load("walk_start_stop.xml"), 1).expect("analysis");
    // The whole figure stands still until the start (the upper body included).
    assert!(
        r.still_at_start >= 0.5 - 1.0 / 30.0 - 1e-9,
        "{}",
        r.still_at_start
    );
    assert!(r.still_at_end > 0.0);
}
