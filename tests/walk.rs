//! The walk measured as a lab would (`strider::analyze`), against the paper's timing laws
//! and what real walking measures (`docs/scene-format.md`, issue targets).

mod common;

use strider::analyze::analyze;
use strider::scene;

fn load(name: &str) -> scene::Scene {
    scene::load(&common::scene_path(name)).expect("scene")
}

#[test]
fn timing_follows_the_laws_on_the_default_walk() {
    let sc = scene::builtin();
    let p = sc.walk.as_ref().expect("walk").params;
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
        "walk_start_stop.xml",
    ] {
        let r = analyze(&load(name), 1).expect("analysis");
        assert!(
            r.lowest_foot_mm > -1.0,
            "{name}: foot {} mm below the ground",
            r.lowest_foot_mm
        );
        for f in &r.feet {
            assert!(
                f.toe_rise.is_some_and(|r| r >= 0.01),
                "{name}: toe rises only {:?} m",
                f.toe_rise
            );
            // The target: a planted foot never slides (0.1 mm per step).
            assert!(
                f.max_slide_mm <= 0.1,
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
        // Issue #14's target: 58–68° at 70–76 %.
        (58.0..=68.0).contains(&peak) && (70.0..=76.0).contains(&at),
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

/// The start/stop example scene and the same walk without its transitions.
fn start_stop_and_steady() -> (scene::Scene, scene::Scene) {
    let sc = load("walk_start_stop.xml");
    let mut steady = sc.clone();
    if let Some(w) = steady.walk.as_mut() {
        w.params.start_at = None;
        w.params.stop_at = None;
    }
    (sc, steady)
}

#[test]
fn a_standing_start_and_a_stop_are_still_then_walk_then_still() {
    let (sc, _) = start_stop_and_steady();
    let w = sc.walk.clone().expect("walk");
    let (start_at, stop_at) = (
        w.params.start_at.expect("start"),
        w.params.stop_at.expect("stop"),
    );
    let r = analyze(&sc, 1).expect("analysis");
    // Exactly still (every joint within 0.1 mm) until start-at, to the frame.
    assert!(
        (r.still_at_start - start_at).abs() <= 1.0 / sc.fps + 1e-9,
        "still for {} s, start-at {start_at}",
        r.still_at_start
    );
    // Standing still again within 2¾ cycles of stop-at (up to half a cycle to the next
    // heel strike, three steps, the pelvis settling and the arms coming to rest), and to
    // the end.
    let p = w.params;
    let still_from = sc.duration - r.still_at_end;
    assert!(
        still_from > stop_at && still_from < stop_at + 2.75 * p.t_cycle,
        "still from {still_from} s, stop-at {stop_at} s, cycle {} s",
        p.t_cycle
    );
    // The steady stretch between still measures like the laws.
    assert!(r.steady_span.1 - r.steady_span.0 > 2.0 * p.t_cycle);
    assert!(r.feet.iter().all(|f| f.toe_rise.is_some()));
    assert!(
        (r.cadence / p.step_frequency - 1.0).abs() < 0.005,
        "{}",
        r.cadence
    );
    assert!(
        (r.step_length / p.step_length - 1.0).abs() < 0.01,
        "{}",
        r.step_length
    );
    assert!((r.speed / p.velocity - 1.0).abs() < 0.01, "{}", r.speed);
    // No jolts through the transitions: the worst velocity change from one frame to the
    // next is no worse than steady walking's (the toe-off roll).
    let steady = analyze(&scene::builtin(), 1).expect("analysis");
    assert!(
        r.max_velocity_jump.0 < 1.1 * steady.max_velocity_jump.0,
        "{:?} vs steady {:?}",
        r.max_velocity_jump,
        steady.max_velocity_jump
    );
}

#[test]
fn the_pelvis_speeds_up_and_slows_down_without_going_back() {
    let (sc, _) = start_stop_and_steady();
    let anim = strider::motion::Animator::new(&sc).expect("motion");
    let plan = anim.plan().expect("plan");
    let v = plan.params().velocity;
    let dt = 1.0 / 240.0;
    let n = (sc.duration / dt) as usize;
    let z: Vec<f64> = (0..n)
        .map(|i| plan.pelvis(i as f64 * dt).position.z)
        .collect();
    let speeds: Vec<f64> = z.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
    assert!(
        speeds.iter().all(|&s| s >= 0.0),
        "the pelvis moves backwards"
    );
    assert!(
        speeds.iter().all(|&s| s <= 1.25 * v),
        "the pelvis overshoots its speed"
    );
    // Acceleration stays human: well under 0.5 g.
    let worst = speeds
        .windows(2)
        .map(|w| ((w[1] - w[0]) / dt).abs())
        .fold(0.0f64, f64::max);
    assert!(worst < 5.0, "pelvis acceleration {worst} m/s²");
    // It ends standing over both feet, side by side and flat.
    let t_end = sc.duration;
    let l = plan.foot(strider::skeleton::Side::Left, t_end);
    let r = plan.foot(strider::skeleton::Side::Right, t_end);
    assert!(
        (l.ankle.z - r.ankle.z).abs() < 1e-9,
        "feet not side by side"
    );
    assert_eq!(l.contact, strider::gait::Contact::Flat);
    assert_eq!(r.contact, strider::gait::Contact::Flat);
}

#[test]
fn between_the_transitions_the_walk_is_the_steady_walk() {
    let (sc, steady) = start_stop_and_steady();
    let a = strider::motion::Animator::new(&sc).expect("motion");
    let b = strider::motion::Animator::new(&steady).expect("motion");
    let (s0, s1) = a.plan().expect("plan").steady_span();
    let shift = a.plan().expect("plan").origin();
    assert!(s1 - s0 > 1.0, "steady span {s0}..{s1}");
    let sk = &sc.skeleton;
    let (mut pa, mut pb) = (sk.rest_pose(), sk.rest_pose());
    let mut dz = None;
    let mut t = s0;
    while t <= s1 {
        a.pose_at(sk, t, &mut pa);
        b.pose_at(sk, t - shift, &mut pb);
        // The same walk to rounding (the two evaluate their phases from different time
        // origins): within a micro-radian and a micrometre …
        for (qa, qb) in pa.local.iter().zip(&pb.local) {
            let d = (*qa - *qb).length().min((*qa + *qb).length());
            assert!(d < 1e-6, "t {t}: {qa:?} vs {qb:?}");
        }
        let d = pa.root_position - pb.root_position;
        assert!(d.x.abs() < 1e-6 && d.y.abs() < 1e-6, "t {t}: {d:?}");
        // … moved forward by a constant.
        let dz0 = *dz.get_or_insert(d.z);
        assert!((d.z - dz0).abs() < 1e-6, "t {t}: {} vs {dz0}", d.z);
        t += 0.01;
    }
}

#[test]
fn a_figure_that_never_starts_is_measured_without_infinities() {
    let mut sc = load("walk_start_stop.xml");
    if let Some(w) = sc.walk.as_mut() {
        w.params.start_at = Some(3000.0);
        w.params.stop_at = None;
    }
    let r = analyze(&sc, 1).expect("analysis");
    assert!(r.feet.iter().all(|f| f.toe_rise.is_none()));
    assert!(r.still_at_start >= sc.duration - 2.0 / sc.fps);
    let json = r.to_json();
    assert!(!json.contains("inf") && !json.contains("NaN"), "{json}");
    assert!(json.contains("\"toe_rise_m\":null"), "{json}");
}

/// Stance and double support are measured from the contact events of whole cycles, so
/// they do not depend on the frame rate or on where the clip cuts the cycle (counting
/// the samples of the steady span read walk_tall.xml's stance as 64.9 % at 30 fps and
/// 64.0 % at 200 fps: the part-cycles at the span's ends).
#[test]
fn stance_and_double_support_do_not_depend_on_the_frame_rate_and_follow_the_plan() {
    for name in ["walk_tall.xml", "default.xml", "walk_short.xml"] {
        let mut sc = load(name);
        let p = sc.walk.as_ref().expect("walk").params;
        let plan_stance = 100.0 * p.t_stance / p.t_cycle;
        let plan_ds = 200.0 * p.t_ds / p.t_cycle;
        let r30 = analyze(&sc, 1).expect("analysis");
        sc.fps = 240.0;
        let r240 = analyze(&sc, 1).expect("analysis");
        for r in [&r30, &r240] {
            // The contact threshold (0.5 mm) meets a landing heel ~3 ms early.
            assert!(
                (r.stance_pct - plan_stance).abs() <= 0.5,
                "{name}: stance {} vs plan {plan_stance}",
                r.stance_pct
            );
            assert!(
                (r.double_support_pct - plan_ds).abs() <= 1.0,
                "{name}: double support {} vs plan {plan_ds}",
                r.double_support_pct
            );
        }
        assert!(
            (r30.stance_pct - r240.stance_pct).abs() <= 0.05,
            "{name}: {} at 30 fps, {} at 240 fps",
            r30.stance_pct,
            r240.stance_pct
        );
    }
}

/// Every joint's own largest velocity jump is reported, and the largest of them is the
/// reported maximum.
#[test]
fn each_joints_largest_velocity_jump_is_reported() {
    let sc = load("default.xml");
    let r = analyze(&sc, 1).expect("analysis");
    assert_eq!(r.velocity_jumps.len(), sc.skeleton.len());
    let (joint, top) = r
        .velocity_jumps
        .iter()
        .fold((String::new(), 0.0f64), |best, (j, v)| {
            if *v > best.1 {
                (j.clone(), *v)
            } else {
                best
            }
        });
    assert_eq!(top, r.max_velocity_jump.0);
    assert_eq!(joint, r.max_velocity_jump.1);
    assert!(r
        .velocity_jumps
        .iter()
        .all(|(_, v)| v.is_finite() && *v >= 0.0));
    let json = r.to_json();
    assert!(
        json.contains("\"velocity_jumps_m_per_s\":{\"HumanoidRoot\":"),
        "{json}"
    );
}
