//! Turning on the spot (`<walk><turn t angle/>`, issue #15): a step turn while standing,
//! measured on the drawn figure's world joints.

use std::path::Path;

use glam::DVec3;
use strider::gait::Contact;
use strider::hanim::JointName;
use strider::motion::{Animator, FrameState};
use strider::scene::{self, Scene};
use strider::skeleton::Side;

fn parse(xml: &str) -> Scene {
    scene::parse(xml.as_bytes(), Path::new("turn.xml"), Path::new(".")).expect("scene")
}

/// `scenes/turn_on_spot.xml` (stand, turn 180° left, walk, stop, turn 90° right) at 100
/// frames a second.
fn turn_on_spot() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/turn_on_spot.xml");
    let xml = std::fs::read_to_string(path).expect("scenes/turn_on_spot.xml");
    parse(&xml.replace("fps=\"30\"", "fps=\"100\""))
}

fn frames(sc: &Scene) -> Vec<FrameState> {
    let animator = Animator::new(sc).expect("motion");
    (0..sc.frame_count)
        .map(|i| {
            let mut st = FrameState::new(&sc.skeleton);
            animator.sample(&sc.skeleton, i as f64 / sc.fps, &mut st);
            st
        })
        .collect()
}

/// The heading of the pelvis's forward axis in the ground plane, rad (0 = +Z, positive to
/// the figure's left).
fn heading(st: &FrameState) -> f64 {
    let f = st.world.rot[0] * DVec3::Z;
    f.x.atan2(f.z)
}

fn wrap(a: f64) -> f64 {
    a - (a / std::f64::consts::TAU).round() * std::f64::consts::TAU
}

#[test]
fn a_half_turn_takes_four_steps_with_the_planted_foot_fixed_and_ends_turned() {
    let sc = turn_on_spot();
    let animator = Animator::new(&sc).expect("motion");
    let plan = animator.plan().expect("walk");
    let windows = plan.turn_windows();
    assert_eq!(windows.len(), 2);
    let fs = frames(&sc);
    for (k, &(from, to, angle, _)) in windows.iter().enumerate() {
        let (i0, i1) = (
            (from * sc.fps) as usize,
            ((to * sc.fps).ceil() as usize).min(fs.len() - 1),
        );
        // Steps: each foot's lift offs in the window, from the drawn motion's contacts.
        let mut steps = 0;
        let mut worst: f64 = 0.0;
        let mut closest: f64 = f64::INFINITY;
        for side in Side::BOTH {
            let leg = sc.skeleton.leg(side).expect("leg");
            let mut anchor: Option<(DVec3, DVec3)> = None;
            for st in &fs[i0..=i1] {
                let contact = st.walk.feet[side.index()].contact;
                let heel = sc.skeleton.site_world(leg.heel, &st.world);
                let toe = sc.skeleton.site_world(leg.toe, &st.world);
                if contact == Contact::Swing {
                    if anchor.take().is_some() {
                        steps += 1;
                    }
                    continue;
                }
                // Planted: heel and toe tip stay where they were set down.
                let (h0, t0) = *anchor.get_or_insert((heel, toe));
                worst = worst.max(h0.distance(heel)).max(t0.distance(toe));
            }
        }
        for st in &fs[i0..=i1] {
            let ankles = [Side::Left, Side::Right]
                .map(|s| st.world.pos[sc.skeleton.leg(s).expect("leg").ankle]);
            let d = ankles[0] - ankles[1];
            closest = closest.min(d.x.hypot(d.z));
        }
        let want = if angle.abs() > 3.0 { 4 } else { 3 };
        assert_eq!(
            steps,
            want,
            "turn {k} ({:.0}°): {steps} steps",
            angle.to_degrees()
        );
        assert!(
            worst <= 1e-4,
            "turn {k}: a planted foot moves {} mm",
            worst * 1e3
        );
        assert!(
            closest > 0.08,
            "turn {k}: the ankles come within {closest} m"
        );
        // Before and after: the heading has turned by the angle, and the figure is still.
        let before = heading(&fs[i0.saturating_sub(1)]);
        let after = heading(&fs[(i1 + 1).min(fs.len() - 1)]);
        assert!(
            wrap(after - before - angle).abs() < 0.5f64.to_radians(),
            "turn {k}: heading {:.2}° → {:.2}°, want {:.1}°",
            before.to_degrees(),
            after.to_degrees(),
            angle.to_degrees()
        );
        // And the head turns ahead of the pelvis in mid turn.
        let mid = &fs[(i0 + i1) / 2];
        let head = sc.skeleton.index_of(JointName::Skullbase);
        if let Some(h) = head {
            let f = mid.world.rot[h] * DVec3::Z;
            let lead = wrap(f.x.atan2(f.z) - heading(mid));
            assert!(
                lead * angle.signum() > 0.0,
                "turn {k}: head {:.1}° from the pelvis",
                lead.to_degrees()
            );
        }
    }
    // After the half turn the walk goes the other way (−Z).
    let a = fs[400].world.pos[0];
    let b = fs[650].world.pos[0];
    let d = b - a;
    assert!(d.z < -2.5 && d.x.abs() < 0.05, "walked {d:?}");
}

#[test]
fn a_turn_on_the_spot_moves_every_joint_smoothly() {
    let sc = turn_on_spot();
    let fs = frames(&sc);
    let animator = Animator::new(&sc).expect("motion");
    let windows = animator.plan().expect("walk").turn_windows();
    let dt = 1.0 / sc.fps;
    for &(from, to, _, _) in &windows {
        let (i0, i1) = (
            (from * sc.fps) as usize,
            ((to * sc.fps).ceil() as usize).min(fs.len() - 2),
        );
        let mut worst: (f64, usize, usize) = (0.0, 0, 0);
        for i in i0.max(1)..=i1 {
            for j in 0..fs[i].world.pos.len() {
                let v0 = (fs[i].world.pos[j] - fs[i - 1].world.pos[j]) / dt;
                let v1 = (fs[i + 1].world.pos[j] - fs[i].world.pos[j]) / dt;
                let jump = (v1 - v0).length();
                if jump > worst.0 {
                    worst = (jump, j, i);
                }
            }
        }
        assert!(
            worst.0 <= 0.5,
            "joint {} jumps {} m/s at {} s",
            worst.1,
            worst.0,
            worst.2 as f64 * dt
        );
    }
}

#[test]
fn a_turn_where_the_figure_does_not_stand_is_an_error_at_the_turn() {
    for (walk, says) in [
        // Walking from the first frame: it never stands before the stop.
        (
            r#"<walk velocity="1.3"><turn t="1" angle="90"/></walk>"#,
            "valid: none",
        ),
        // During the standing start's steps.
        (
            r#"<walk velocity="1.3" start="standing" start-at="1"><turn t="0.5" angle="90"/></walk>"#,
            "ending by start-at",
        ),
        // Overlapping the previous turn.
        (
            r#"<walk velocity="1.3" start="standing" start-at="8"><turn t="0.5" angle="90"/><turn t="1" angle="90"/></walk>"#,
            "before the previous turn's steps end",
        ),
    ] {
        let xml = format!("<scene duration=\"10\">\n  {walk}\n</scene>");
        let sc = parse(&xml);
        let err = match Animator::new(&sc) {
            Ok(_) => panic!("accepted: {walk}"),
            Err(e) => e.to_string(),
        };
        assert!(err.starts_with("turn.xml:2:"), "names the <turn>: {err}");
        assert!(err.contains("<turn>") && err.contains(says), "{err}");
    }
    // Out of range, too small, out of order, or with a route: errors at load.
    for walk in [
        r#"<walk start="standing" start-at="8"><turn t="1" angle="200"/></walk>"#,
        r#"<walk start="standing" start-at="8"><turn t="1" angle="2"/></walk>"#,
        r#"<walk start="standing" start-at="8"><turn t="3" angle="90"/><turn t="1" angle="90"/></walk>"#,
        r#"<walk start="standing" start-at="8"><route><point x="0" z="0"/><point x="0" z="9"/></route><turn t="1" angle="90"/></walk>"#,
    ] {
        let xml = format!("<scene duration=\"10\">\n  {walk}\n</scene>");
        let err = match scene::parse(xml.as_bytes(), Path::new("turn.xml"), Path::new(".")) {
            Ok(_) => panic!("accepted: {walk}"),
            Err(e) => e.to_string(),
        };
        assert!(err.contains("turn.xml:2:"), "{err}");
        assert!(err.contains("turn") || err.contains("angle"), "{err}");
    }
}

#[test]
fn frames_of_a_turning_scene_are_a_function_of_their_time() {
    let sc = turn_on_spot();
    let a = Animator::new(&sc).expect("motion");
    let b = Animator::new(&sc).expect("motion");
    let mut x = FrameState::new(&sc.skeleton);
    for i in (0..sc.frame_count).rev().step_by(13) {
        a.sample(&sc.skeleton, i as f64 / sc.fps, &mut x);
        let mut y = FrameState::new(&sc.skeleton);
        b.sample(&sc.skeleton, i as f64 / sc.fps, &mut y);
        assert_eq!(x.world, y.world, "frame {i}");
    }
}

#[test]
fn analyze_reports_each_turn_on_the_spot() {
    let sc = turn_on_spot();
    let r = strider::analyze::analyze(&sc, 1).expect("analysis");
    assert_eq!(r.turns.len(), 2);
    for (t, (angle, steps)) in r.turns.iter().zip([(180.0, 4), (-90.0, 3)]) {
        assert_eq!(t.angle, angle, "{t:?}");
        assert_eq!(t.steps, steps, "{t:?}");
        assert!((t.turned - angle).abs() < 0.5, "{t:?}");
        assert!(t.slide_mm <= 0.1, "{t:?}");
        assert!(t.closest_ankles_m > 0.08, "{t:?}");
    }
    assert!(r.to_text().contains("turns on the spot"));
    assert!(r.to_json().contains("\"turns\":[{"));
    let plain = strider::analyze::analyze(&scene::builtin(), 1).expect("analysis");
    assert!(plain.turns.is_empty() && !plain.to_json().contains("\"turns\""));
}

#[test]
fn in_a_turn_each_knee_points_along_its_foot() {
    // A foot turned under the hip turns its knee with it (not forward of the pelvis,
    // which would twist the ankle): the knee's offset from the hip–ankle line heads
    // where the foot does.
    let sc = turn_on_spot();
    let fs = frames(&sc);
    let animator = Animator::new(&sc).expect("motion");
    let mut worst: f64 = 0.0;
    let mut seen = 0;
    for (from, to, _, _) in animator.plan().expect("walk").turn_windows() {
        for st in &fs[(from * sc.fps) as usize..((to * sc.fps) as usize).min(fs.len())] {
            for side in Side::BOTH {
                let leg = sc.skeleton.leg(side).expect("leg");
                let p = &st.world.pos;
                let (h, k, a) = (p[leg.hip], p[leg.knee], p[leg.ankle]);
                let u = (a - h).normalize();
                let off = (k - h) - u * (k - h).dot(u);
                if off.x.hypot(off.z) < 0.01 {
                    continue;
                }
                let toe = sc.skeleton.site_world(leg.toe, &st.world) - a;
                let e = wrap(off.x.atan2(off.z) - toe.x.atan2(toe.z));
                worst = worst.max(e.abs());
                seen += 1;
            }
        }
    }
    assert!(seen > 100, "{seen} samples");
    assert!(
        worst < 5f64.to_radians(),
        "a knee points {:.1}° off its foot",
        worst.to_degrees()
    );
}
