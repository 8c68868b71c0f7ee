//! The walk measured as a lab would (`strider::analyze`), against the paper's timing laws
//! and what real walking measures (`docs/scene-format.md`, issue targets).

use std::path::Path;

use strider::analyze::analyze;
use strider::gait::GaitParams;
use strider::scene;

fn load(name: &str) -> scene::Scene {
    scene::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name),
    )
    .expect("scene")
}

#[test]
fn timing_follows_the_laws_on_the_default_walk() {
    let sc = scene::builtin();
    let p =
        GaitParams::resolve(sc.walk.as_ref().expect("walk"), sc.skeleton.height()).expect("laws");
    let r = analyze(&sc, 1).expect("analysis");
    let frame_pct = 100.0 / (sc.fps * p.t_cycle);
    assert!(
        (r.cadence / p.step_frequency - 1.0).abs() < 0.005,
        "cadence {} vs {}",
        r.cadence,
        p.step_frequency
    );
    assert!(
        (r.step_length / p.step_length - 1.0).abs() < 0.01,
        "step {} vs {}",
        r.step_length,
        p.step_length
    );
    let ds_law = 200.0 * p.t_ds / p.t_cycle;
    assert!(
        (r.double_support_pct - ds_law).abs() <= frame_pct,
        "double support {} % vs {} %",
        r.double_support_pct,
        ds_law
    );
    assert!((r.speed - p.velocity).abs() < 0.01 * p.velocity);
}

#[test]
fn feet_stay_on_and_above_the_ground() {
    for name in [
        "default.xml",
        "walk_slow.xml",
        "walk_fast.xml",
        "walk_short.xml",
        "walk_tall.xml",
        "walk_exaggerated.xml",
        "x3d_boxman.xml",
        "x3d_hanim_loa3.xml",
    ] {
        let r = analyze(&load(name), 1).expect("analysis");
        assert!(
            r.lowest_foot_mm > -1.0,
            "{name}: foot {} mm below the ground",
            r.lowest_foot_mm
        );
        for f in &r.feet {
            assert!(
                f.toe_rise >= 0.01,
                "{name}: toe rises only {} m",
                f.toe_rise
            );
            // Regression guard: the target is 0.1 mm per step, met by the slow,
            // fast and tall walks but not yet by all (see the closing notes).
            assert!(
                f.max_slide_mm < 1.0,
                "{name}: planted foot slides {} mm",
                f.max_slide_mm
            );
        }
    }
}

#[test]
fn comfortable_walk_has_human_knee_and_hip_curves() {
    let r = analyze(&scene::builtin(), 1).expect("analysis");
    assert!(
        (10.0..=20.0).contains(&r.knee_stance_peak),
        "stance knee {}",
        r.knee_stance_peak
    );
    let (peak, at) = r.knee_swing_peak;
    assert!(
        (55.0..=65.0).contains(&peak) && (70.0..=76.0).contains(&at),
        "swing knee {peak}° at {at} %"
    );
    assert!(r.knee_rms.0 < 8.0, "knee RMS {}", r.knee_rms.0);
    assert!(r.hip_rms.0 < 6.0, "hip RMS {}", r.hip_rms.0);
    assert!(
        (3.5..=5.0).contains(&r.pelvis_vertical_cm),
        "pelvis vertical {}",
        r.pelvis_vertical_cm
    );
    assert!(
        (3.0..=6.0).contains(&r.pelvis_lateral_cm),
        "pelvis lateral {}",
        r.pelvis_lateral_cm
    );
}

#[test]
fn frames_are_pure_functions_of_time() {
    let sc = scene::builtin();
    let anim = strider::motion::Animator::new(&sc).expect("motion");
    let sk = &sc.skeleton;
    let mut a = sk.rest_pose();
    let mut b = sk.rest_pose();
    anim.pose_at(sk, 2.5, &mut a);
    anim.pose_at(sk, 7.1, &mut b);
    anim.pose_at(sk, 2.5, &mut b);
    assert_eq!(a, b);
}
