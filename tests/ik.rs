//! Integration tests of the limb IK against ik.md's vectors and invariants.
//!
//! The property tests draw their cases from a fixed seed (`common::proptest_config`), so
//! every run checks the same 400 cases per property and a failure is never a matter of
//! chance; the cases proptest once shrank a failure to are replayed first, from
//! `tests/ik.proptest-regressions` (commit new lines it adds there). For a longer search,
//! with new random cases each time:
//!
//! ```sh
//! PROPTEST_CASES=20000 PROPTEST_RNG_SEED=$RANDOM$RANDOM cargo test --test ik
//! ```
//!
//! (the seed of a failing run reproduces it; `PROPTEST_CASES` alone searches further from
//! the fixed seed).

mod common;

use glam::{DQuat, DVec3, EulerRot};
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};
use strider::ik::*;

const L1: f64 = 0.45;
const L2: f64 = 0.40;

fn straight_leg() -> LimbRig {
    LimbRig::new(
        DVec3::ZERO,
        DVec3::new(0.0, -L1, 0.0),
        DVec3::new(0.0, -L1 - L2, 0.0),
        DVec3::Z,
    )
    .unwrap()
}

/// H-Anim 200x default left leg (hip, knee, ankle), bent ~18° at rest; heel/toe sites.
fn hanim_leg() -> LimbRig {
    LimbRig::new(
        DVec3::new(0.0961, 0.9124, -0.0001),
        DVec3::new(0.1040, 0.4867, 0.0308),
        DVec3::new(0.1101, 0.0656, -0.0736),
        DVec3::Z,
    )
    .unwrap()
}

fn goal(target: Target, orientation: EndOrientation, swivel: Swivel) -> LimbGoal {
    LimbGoal {
        target,
        orientation,
        swivel,
        apply_limits: true,
        transport_frame: false,
    }
}

fn solve(rig: &LimbRig, g: &LimbGoal) -> LimbSolution {
    let mut out = LimbSolution::default();
    rig.solve(g, &mut out).unwrap();
    out
}

fn all_finite(s: &LimbSolution) -> bool {
    s.miss.is_finite()
        && s.flexion.is_finite()
        && s.swivel.is_finite()
        && s.mid.is_finite()
        && s.end.is_finite()
        && s.site.is_finite()
        && s.bend_dir.is_finite()
        && s.root_rot.is_finite()
        && s.mid_rot.is_finite()
        && s.end_rot.is_finite()
        && s.frame_u.is_finite()
        && s.frame_n.is_finite()
}

/// ik.md's u, v for reference axis a and goal direction n.
fn uv(a: DVec3, n: DVec3) -> (DVec3, DVec3) {
    let u = (a - n * a.dot(n)).normalize();
    (u, n.cross(u))
}

/// Rotation angle between two quaternions, accurate near 0 (radians).
fn qdist(a: DQuat, b: DQuat) -> f64 {
    let d = a.conjugate() * b;
    2.0 * d.xyz().length().atan2(d.w.abs())
}

/// Angle between two vectors, accurate near 0 (radians).
fn vdist(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

fn ang_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

#[test]
fn flexion_table() {
    let rig = straight_leg();
    let dir = DVec3::new(0.3, -0.8, 0.2).normalize();
    for (d, th) in [
        (0.10, 2.937112455),
        (0.30, 2.429420866),
        (0.50, 1.888620031),
        (0.60, 1.577740827),
        (0.70, 1.208773502),
        (0.80, 0.690648069),
    ] {
        let s = solve(&rig, &LimbGoal::position(dir * d, 0.3));
        assert!(s.reached, "d={d}");
        assert!(
            (s.flexion - th).abs() < 1e-9,
            "d={d}: {} vs {th}",
            s.flexion
        );
    }
    // d = L exactly (representable): straight.
    let s = solve(&rig, &LimbGoal::position(DVec3::new(0.0, -0.85, 0.0), 0.0));
    assert!(s.reached && s.flexion.abs() < 1e-6, "{s:?}");
}

#[test]
fn circle_at_d_0_6() {
    let rig = straight_leg();
    let n = DVec3::new(-0.2, -0.9, 0.4).normalize();
    let s = solve(&rig, &LimbGoal::position(n * 0.6, 1.0));
    let c = s.mid.dot(n);
    let r = (s.mid - n * c).length();
    assert!((c - 0.335416667).abs() < 1e-9, "{c}");
    assert!((r - 0.299992766).abs() < 1e-9, "{r}");
    assert!((r.atan2(c) - 0.729706089).abs() < 1e-9);
}

#[test]
fn out_of_reach() {
    let rig = straight_leg();
    let s = solve(&rig, &LimbGoal::position(DVec3::splat(0.6), 0.0));
    assert!(!s.reached);
    assert!(s.flexion.abs() < 1e-12);
    assert!(
        (s.end - DVec3::splat(0.490747729)).abs().max_element() < 1e-9,
        "{:?}",
        s.end
    );
    assert!((s.miss - (0.6 * 3f64.sqrt() - 0.85)).abs() < 1e-12);
}

#[test]
fn too_close() {
    let rig = straight_leg();
    let s = solve(&rig, &LimbGoal::position(DVec3::new(0.0, 0.0, -0.03), 0.0));
    assert!(!s.reached);
    assert!((s.flexion - PI).abs() < 1e-9, "{}", s.flexion);
    assert!(
        (s.end - DVec3::new(0.0, 0.0, -0.05)).length() < 1e-12,
        "{:?}",
        s.end
    );
    assert!((s.miss - 0.02).abs() < 1e-12);
}

#[test]
fn interval_example() {
    let mut s = SwivelIntervals::new();
    trig_range_intervals(0.3, 0.4, 0.1, -0.2, 0.35, &mut s);
    let got: Vec<_> = s.iter().collect();
    let want = [(1.974492769, PI), (4.996183090, 6.163282974)];
    assert_eq!(got.len(), 2, "{got:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g.0 - w.0).abs() < 1e-9 && (g.1 - w.1).abs() < 1e-9,
            "{got:?}"
        );
    }
}

#[test]
fn soft_reach_values() {
    for (d, want) in [
        (0.82, 0.818329475),
        (0.85, 0.834365124),
        (0.90, 0.845178749),
        (1.0, 0.849541552),
    ] {
        let s = soft_reach(d, 0.8075, 0.85);
        assert!((s - want).abs() < 1e-9, "s({d}) = {s}, want {want}");
    }
    // Monotone, never past the target, below L, C¹ at d_a.
    let mut prev = 0.0;
    for i in 0..2000 {
        let d = i as f64 * 0.001;
        let s = soft_reach(d, 0.8075, 0.85);
        assert!(s >= prev && s <= d && s < 0.85 + 1e-15);
        prev = s;
    }
    let h = 1e-7;
    let slope = (soft_reach(0.8075 + h, 0.8075, 0.85) - 0.8075) / h;
    assert!((slope - 1.0).abs() < 1e-5, "{slope}");
    // In the solver: never past the target, reports the miss.
    let rig = straight_leg().with_soft_reach(0.95).unwrap();
    let s = solve(&rig, &LimbGoal::position(DVec3::new(0.0, -0.82, 0.0), 0.0));
    assert!(!s.reached);
    assert!(
        (s.end.length() - 0.818329475).abs() < 1e-9,
        "{}",
        s.end.length()
    );
}

#[test]
fn rig_errors() {
    let z = DVec3::ZERO;
    let y = DVec3::NEG_Y;
    assert_eq!(
        LimbRig::new(z, z, y, DVec3::Z),
        Err(IkError::ZeroLength("upper"))
    );
    assert_eq!(
        LimbRig::new(z, y, y, DVec3::Z),
        Err(IkError::ZeroLength("lower"))
    );
    assert!(matches!(
        LimbRig::new(z, y, y * 2.0, DVec3::Y),
        Err(IkError::BadDirection(_))
    ));
    assert!(matches!(
        LimbRig::new(z, y, y * 2.0, DVec3::new(f64::NAN, 0.0, 0.0)),
        Err(IkError::NonFinite(_))
    ));
    assert!(straight_leg().with_soft_reach(1.0).is_err());
    assert!(straight_leg().with_reference(DVec3::ZERO, None).is_err());
    let bad = JointLimits {
        x: [1.0, -1.0],
        ..JointLimits::FREE
    };
    assert!(straight_leg()
        .with_limits(LimbLimits {
            root: Some(bad),
            ..Default::default()
        })
        .is_err());
    let rig = straight_leg();
    let mut out = LimbSolution::default();
    assert!(rig
        .solve(
            &LimbGoal::position(DVec3::new(f64::NAN, 0.0, 0.0), 0.0),
            &mut out
        )
        .is_err());
    let aim_site = goal(
        Target::Site(DVec3::ZERO),
        EndOrientation::Aim {
            axis: DVec3::Z,
            target: DVec3::Z,
        },
        Swivel::Angle(0.0),
    );
    assert_eq!(
        rig.solve(&aim_site, &mut out),
        Err(IkError::AimNeedsEndTarget)
    );
}

#[test]
fn hanim_leg_rest_round_trip() {
    let rig = hanim_leg();
    let rf = rig.rest_flexion();
    assert!((rf.to_degrees() - 18.0).abs() < 3.0, "{}", rf.to_degrees());
    assert!(rig.revolute_axis().x > 0.99, "{:?}", rig.revolute_axis());
    // Goal = rest ankle, pole = rest knee: every local rotation is the identity.
    let ankle = rig.rest_upper() + rig.rest_lower();
    let s = solve(
        &rig,
        &goal(
            Target::End(ankle),
            EndOrientation::Full(DQuat::IDENTITY),
            Swivel::Pole(rig.rest_upper()),
        ),
    );
    assert!(s.reached);
    assert!((s.flexion - rf).abs() < 1e-9);
    for q in [s.root_rot, s.mid_rot, s.end_rot] {
        assert!(qdist(q, DQuat::IDENTITY) < 1e-7, "{q:?}");
    }
}

#[test]
fn aim_goal_points_axis() {
    let rig = hanim_leg();
    let g = DVec3::new(0.05, -0.7, 0.25);
    let target = DVec3::new(0.3, -1.0, 1.0);
    let axis = DVec3::new(0.0, 0.0, 1.0);
    let s = solve(
        &rig,
        &goal(
            Target::End(g),
            EndOrientation::Aim { axis, target },
            Swivel::Angle(0.2),
        ),
    );
    assert!(s.reached);
    let (_, _, w) = rig.forward(s.root_rot, s.mid_rot, s.end_rot);
    let pointing = w * axis;
    assert!(vdist(pointing, target - s.end) < 1e-9);
}

#[test]
fn direction_goal_points_axis_with_the_least_rotation() {
    let rig = hanim_leg();
    let g = DVec3::new(0.05, -0.7, 0.25);
    // The sole normal (+Y at rest) tilted; the foot's heading is left free.
    let axis = DVec3::Y;
    let direction = DVec3::new(0.2, 1.0, 0.1);
    let s = solve(
        &rig,
        &goal(
            Target::End(g),
            EndOrientation::Direction { axis, direction },
            Swivel::Angle(0.2),
        ),
    );
    assert!(s.reached);
    assert!((s.swivel - 0.2).abs() < 1e-12, "no limits: ψ as asked");
    let (_, _, w) = rig.forward(s.root_rot, s.mid_rot, s.end_rot);
    assert!(vdist(w * axis, direction) < 1e-9);
    // The twist is free, so the end joint turns only as far as pointing needs: its angle is
    // the angle from where the rigid foot's axis points to the direction.
    let low = s.root_rot * s.mid_rot;
    let need = vdist(low * axis, direction);
    assert!((qdist(s.end_rot, DQuat::IDENTITY) - need).abs() < 1e-9);
    // Bad requests.
    let mut out = LimbSolution::default();
    for (target, axis, direction, want) in [
        (
            Target::End(g),
            DVec3::ZERO,
            direction,
            IkError::BadDirection("the orientation axis and direction"),
        ),
        (
            Target::End(g),
            axis,
            DVec3::ZERO,
            IkError::BadDirection("the orientation axis and direction"),
        ),
        (
            Target::End(g),
            axis,
            DVec3::new(f64::NAN, 1.0, 0.0),
            IkError::NonFinite("orientation direction"),
        ),
        (Target::Site(g), axis, direction, IkError::AimNeedsEndTarget),
    ] {
        let req = goal(
            target,
            EndOrientation::Direction { axis, direction },
            Swivel::Angle(0.0),
        );
        assert_eq!(rig.solve(&req, &mut out), Err(want));
    }
}

/// Aim and direction goals under end-joint limits: ψ is searched, and the one chosen is the
/// feasible one nearest the preferred ψ.
#[test]
fn end_limits_choose_the_swivel_of_aim_and_direction_goals() {
    let end = JointLimits {
        x: [-0.25, 0.25],
        y: [-0.25, 0.25],
        z: [-0.25, 0.25],
    };
    let rig = hanim_leg()
        .with_limits(LimbLimits {
            end: Some(end),
            ..Default::default()
        })
        .unwrap();
    let g = DVec3::new(0.05, -0.7, 0.25);
    let axis = DVec3::Y;
    // Where the rigid foot's sole normal points at ψ = 1.2: there the goal needs no ankle
    // rotation at all, while at the preferred ψ = 0 it needs more than the limits allow.
    let rigid = |psi: f64| {
        solve(
            &rig,
            &LimbGoal {
                apply_limits: false,
                ..LimbGoal::position(g, psi)
            },
        )
    };
    let at = rigid(1.2);
    let (_, _, w) = rig.forward(at.root_rot, at.mid_rot, at.end_rot);
    let direction = w * axis;
    let end_point = at.end;
    for orientation in [
        EndOrientation::Direction { axis, direction },
        EndOrientation::Aim {
            axis,
            target: end_point + 0.3 * direction,
        },
    ] {
        let req = |psi: f64, apply_limits: bool| LimbGoal {
            apply_limits,
            ..goal(Target::End(g), orientation, Swivel::Angle(psi))
        };
        let free = solve(&rig, &req(0.0, false));
        assert!(
            !free.limits_ok,
            "{orientation:?}: ψ = 0 must violate the ankle limits"
        );
        let s = solve(&rig, &req(0.0, true));
        assert!(s.reached && s.limits_ok, "{orientation:?}: {s:?}");
        assert!(end.contains(s.end_rot));
        assert!(s.swivel > 0.0 && s.swivel <= 1.2 + 1e-9, "{}", s.swivel);
        // Nearest: a little closer to the preferred ψ violates.
        let closer = solve(&rig, &req(s.swivel - 1e-6, false));
        assert!(
            !closer.limits_ok,
            "{orientation:?}: ψ {} is not the nearest",
            s.swivel
        );
        // The reported feasible set holds the chosen ψ and excludes the preferred one.
        assert!(s.feasible.contains(s.swivel) && !s.feasible.contains(0.0));
        // A feasible preferred ψ is kept.
        let keep = solve(&rig, &req(1.2, true));
        assert!(keep.limits_ok && (keep.swivel - 1.2).abs() < 1e-12);
    }
}

#[test]
fn site_goals() {
    let rig = hanim_leg()
        .with_site(DVec3::new(0.1086, 0.0001, -0.0368))
        .unwrap();
    // Rigid site (off the knee plane): reached by the rigid shank+foot.
    let g = DVec3::new(0.02, -0.8, 0.15);
    for orient in [
        EndOrientation::Rigid,
        EndOrientation::Full(DQuat::from_rotation_x(0.4)),
    ] {
        let s = solve(&rig, &goal(Target::Site(g), orient, Swivel::Angle(-0.3)));
        assert!(s.reached, "{orient:?} {s:?}");
        assert!((s.site - g).length() < 1e-9);
        let (m, e, w) = rig.forward(s.root_rot, s.mid_rot, s.end_rot);
        assert!((m - s.mid).length() < 1e-12 && (e - s.end).length() < 1e-12);
        if let EndOrientation::Full(q) = orient {
            assert!(qdist(w, q) < 1e-9);
        }
    }
}

#[test]
fn limits_choose_nearest_feasible() {
    // Root limited so only some swivels work.
    let lim = JointLimits {
        x: [-1.2, 0.3],
        y: [-0.3, 0.4],
        z: [-0.4, 0.4],
    };
    let rig = straight_leg()
        .with_limits(LimbLimits {
            root: Some(lim),
            ..Default::default()
        })
        .unwrap();
    let g = DVec3::new(0.05, -0.6, 0.2);
    let free = solve(
        &rig,
        &LimbGoal {
            apply_limits: false,
            ..LimbGoal::position(g, 0.0)
        },
    );
    assert!(free.limits_ok, "ψ = 0 should be feasible here");
    let s0 = solve(&rig, &LimbGoal::position(g, 0.0));
    assert_eq!(s0.swivel, 0.0);
    // A preferred ψ that violates the limits gets moved to the nearest feasible one.
    let bad = solve(
        &rig,
        &LimbGoal {
            apply_limits: false,
            ..LimbGoal::position(g, 2.5)
        },
    );
    assert!(!bad.limits_ok);
    let s = solve(&rig, &LimbGoal::position(g, 2.5));
    assert!(s.limits_ok && s.reached);
    assert!(s.feasible.distance(2.5).unwrap() > 0.0);
    assert!((ang_diff(s.swivel, 2.5) - s.feasible.distance(2.5).unwrap()).abs() < 1e-6);
    // Nothing feasible (knee limited to straight, goal needs a bend): best effort, flagged.
    let knee = JointLimits {
        x: [-0.01, 0.01],
        y: [-0.01, 0.01],
        z: [-0.01, 0.01],
    };
    let rig2 = straight_leg()
        .with_limits(LimbLimits {
            mid: Some(knee),
            ..Default::default()
        })
        .unwrap();
    let s = solve(&rig2, &LimbGoal::position(g, 0.7));
    assert!(s.reached && !s.limits_ok && s.feasible.is_empty());
    assert!((s.swivel - 0.7).abs() < 1e-15);
}

#[test]
fn swivel_continuous_through_reference_axis() {
    let rig = straight_leg();
    let pole = Swivel::Pole(DVec3::new(0.0, 1.0, 0.2));
    let path = |i: i32| DVec3::new(i as f64 * 0.002, 0.0, 1.0).normalize() * 0.6;
    let mut max_step = [0.0f64; 2];
    let mut max_bend_step = [0.0f64; 2];
    for (k, transport) in [false, true].into_iter().enumerate() {
        let mut out = LimbSolution::default();
        let mut prev: Option<(f64, DVec3)> = None;
        for i in -100..=100 {
            let g = LimbGoal {
                transport_frame: transport,
                ..goal(Target::End(path(i)), EndOrientation::Rigid, pole)
            };
            rig.solve(&g, &mut out).unwrap();
            assert!(out.reached);
            if let Some((p, b)) = prev {
                max_step[k] = max_step[k].max(ang_diff(out.swivel, p));
                max_bend_step[k] = max_bend_step[k].max((out.bend_dir - b).length());
            }
            prev = Some((out.swivel, out.bend_dir));
        }
    }
    // The fixed reference frame flips by π when the goal crosses the axis (so this test can fail)…
    assert!(max_step[0] > 1.5, "{max_step:?}");
    // …the transported frame does not; the knee itself moves smoothly either way.
    assert!(max_step[1] < 0.01, "{max_step:?}");
    assert!(
        max_bend_step[0] < 0.01 && max_bend_step[1] < 0.01,
        "{max_bend_step:?}"
    );

    // Swivel::Previous + transport: continuous knee along a loop through ±axis directions.
    let mut out = LimbSolution::default();
    let mut prev_b: Option<DVec3> = None;
    for i in 0..=720 {
        let t = i as f64 * PI / 360.0;
        let g = DVec3::new(t.sin() * 0.3, -0.2, t.cos()).normalize() * 0.7;
        let req = LimbGoal {
            transport_frame: true,
            ..goal(Target::End(g), EndOrientation::Rigid, Swivel::Previous)
        };
        rig.solve(&req, &mut out).unwrap();
        if let Some(b) = prev_b {
            assert!((out.bend_dir - b).length() < 0.05, "step {i}");
        }
        prev_b = Some(out.bend_dir);
    }
}

#[test]
fn no_nan_for_degenerate_inputs() {
    let equal = LimbRig::new(DVec3::ZERO, DVec3::NEG_Y, DVec3::NEG_Y * 2.0, DVec3::Z).unwrap();
    let rigs = [
        straight_leg(),
        hanim_leg(),
        hanim_leg().with_site(DVec3::new(0.15, 0.0, 0.15)).unwrap(),
        equal.clone(),
        equal.with_soft_reach(0.5).unwrap(),
        // Every joint limited: the ψ search of aim and direction goals runs too.
        hanim_leg()
            .with_limits(LimbLimits {
                root: Some(JointLimits {
                    x: [-1.2, 0.3],
                    y: [-0.3, 0.4],
                    z: [-0.4, 0.4],
                }),
                mid: None,
                end: Some(JointLimits {
                    x: [-0.3, 0.3],
                    y: [-0.2, 0.2],
                    z: [-0.3, 0.3],
                }),
            })
            .unwrap(),
    ];
    let pts = [
        DVec3::ZERO,
        DVec3::splat(1e-300),
        DVec3::new(0.0, 0.0, 5e-324),
        DVec3::splat(1e300),
        DVec3::new(-1.7e308, 1.7e308, 1.7e308),
        DVec3::Z,
        DVec3::new(0.0, 0.0, 0.6),
        DVec3::new(0.0, -0.85, 0.0),
    ];
    for rig in &rigs {
        for &g in &pts {
            for sw in [
                Swivel::Angle(1e300),
                Swivel::Pole(DVec3::ZERO),
                Swivel::Pole(g),
                Swivel::Pole(DVec3::splat(1e300)),
                Swivel::Previous,
            ] {
                for o in [
                    EndOrientation::Rigid,
                    EndOrientation::Full(DQuat::from_xyzw(0.0, 0.0, 0.0, 1e-5)),
                    EndOrientation::Aim {
                        axis: DVec3::Z,
                        target: g,
                    },
                    EndOrientation::Direction {
                        axis: DVec3::Y,
                        direction: g,
                    },
                ] {
                    for target in [
                        Target::End(g),
                        Target::Site(g),
                        Target::SiteAt {
                            rest: DVec3::splat(1e300),
                            goal: g,
                        },
                    ] {
                        let mut out = LimbSolution::default();
                        for transport in [false, true] {
                            let req = LimbGoal {
                                target,
                                orientation: o,
                                swivel: sw,
                                apply_limits: true,
                                transport_frame: transport,
                            };
                            if rig.solve(&req, &mut out).is_ok() {
                                assert!(all_finite(&out), "{g:?} {sw:?} {o:?} {out:?}");
                            }
                        }
                    }
                }
            }
        }
    }
}

fn euler_within(q: DQuat, l: &JointLimits) -> bool {
    let (y, x, z) = q.to_euler(EulerRot::YXZ);
    let inr = |a: f64, r: [f64; 2]| {
        let t = (a - r[0]).rem_euclid(TAU);
        t <= r[1] - r[0] || t >= TAU - 1e-12
    };
    (inr(x, l.x) && inr(y, l.y) && inr(z, l.z))
        || (inr(PI - x, l.x) && inr(y + PI, l.y) && inr(z + PI, l.z))
}

fn unit(v: (f64, f64, f64)) -> Option<DVec3> {
    let v = DVec3::new(v.0, v.1, v.2);
    (v.length() > 0.1).then(|| v.normalize())
}

fn range() -> impl Strategy<Value = [f64; 2]> {
    (-2.5f64..2.5, 0.2f64..2.5).prop_map(|(a, w)| [a, a + w])
}

fn limits() -> impl Strategy<Value = JointLimits> {
    (range(), range(), range()).prop_map(|(x, y, z)| JointLimits { x, y, z })
}

fn v3() -> impl Strategy<Value = (f64, f64, f64)> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
}

proptest! {
    #![proptest_config(common::proptest_config(400))]

    #[test]
    fn round_trip(dir in v3(), frac in 0.02f64..0.98, psi in -10.0f64..10.0,
                  rot in v3(), ang in -3.0f64..3.0, site in v3(), which in 0usize..2) {
        let Some(n) = unit(dir) else { return Ok(()) };
        let Some(ax) = unit(rot) else { return Ok(()) };
        let rig = if which == 0 { straight_leg() } else { hanim_leg() };
        let (l1, l2) = (rig.upper_length(), rig.lower_length());
        let (dmin, dmax) = ((l1 - l2).abs(), l1 + l2);
        let d = dmin + (dmax - dmin) * frac;
        let g = n * d;
        // Position goal: FK reproduces the goal, lengths kept, mid on its circle, ψ convention.
        let s = solve(&rig, &LimbGoal::position(g, psi));
        prop_assert!(s.reached);
        let (m, e, _) = rig.forward(s.root_rot, s.mid_rot, s.end_rot);
        prop_assert!((e - g).length() < 1e-9);
        prop_assert!((m - s.mid).length() < 1e-12 && (e - s.end).length() < 1e-12);
        prop_assert!((s.mid.length() - l1).abs() < 1e-12);
        prop_assert!(((g - s.mid).length() - l2).abs() < 1e-12);
        let ca = (l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d);
        let (u, v) = uv(DVec3::Z, n);
        let want = n * (l1 * ca) + (u * psi.cos() + v * psi.sin()) * (l1 * (1.0 - ca * ca).max(0.0).sqrt());
        prop_assert!((s.mid - want).length() < 1e-9, "{:?} vs {:?}", s.mid, want);
        prop_assert!(ang_diff(s.swivel, psi) < 1e-12);
        // Mid rotation is about the revolute axis only.
        let (k, _) = s.mid_rot.to_axis_angle();
        prop_assert!(qdist(s.mid_rot, DQuat::IDENTITY) < 1e-9 || k.cross(rig.revolute_axis()).length() < 1e-9);
        // ψ round trip: the pole at the solved mid gives ψ back.
        let p = solve(&rig, &goal(Target::End(g), EndOrientation::Rigid, Swivel::Pole(s.mid)));
        prop_assert!(ang_diff(p.swivel, psi) < 1e-12, "{} vs {}", p.swivel, psi);
        // Pose goal with a site: position and orientation.
        let q = DQuat::from_axis_angle(ax, ang);
        // Site a few cm from the end joint (model space); its goal follows from g and q.
        let offset = DVec3::new(site.0, site.1, site.2) * 0.05;
        let root_rest = if which == 0 { DVec3::ZERO } else { DVec3::new(0.0961, 0.9124, -0.0001) };
        let site_model = root_rest + rig.rest_upper() + rig.rest_lower() + offset;
        let site_goal = g + q * offset;
        let s = solve(&rig, &goal(Target::SiteAt { rest: site_model, goal: site_goal }, EndOrientation::Full(q), Swivel::Angle(psi)));
        prop_assert!(s.reached);
        let (_, e, w) = rig.forward(s.root_rot, s.mid_rot, s.end_rot);
        prop_assert!((e - g).length() < 1e-9);
        prop_assert!((s.site - site_goal).length() < 1e-9);
        prop_assert!(qdist(w, q) < 1e-9);
    }

    #[test]
    fn direction_goals_point_exactly_and_search_within_end_limits(
        dir in v3(), frac in 0.05f64..0.95, want in v3(), psi in -3.0f64..3.0,
        ew in (0.1f64..1.5, 0.1f64..1.5, 0.1f64..1.5), eo in (-0.5f64..0.5, -0.5f64..0.5),
    ) {
        // Goals below the hip (the hip's limits refuse most others) …
        let Some(n) = unit((dir.0, -dir.1.abs() - 1.0, dir.2)) else { return Ok(()) };
        // … and a direction mostly up, as a sole normal would be: random directions below the horizon are
        // out of any ankle's reach, and would test nothing.
        let Some(want) = unit((want.0, want.1.abs() + 1.0, want.2)) else { return Ok(()) };
        // A hip that allows most reachable goals, an ankle of random width and centre: the
        // sole direction is reachable on part of the swivel circle, not all of it.
        let rl = JointLimits { x: [-2.2, 1.0], y: [-1.0, 1.0], z: [-1.0, 1.0] };
        let el = JointLimits {
            x: [eo.0 - ew.0, eo.0 + ew.0],
            y: [-ew.1, ew.1],
            z: [eo.1 - ew.2, eo.1 + ew.2],
        };
        let lim = LimbLimits { root: Some(rl), mid: None, end: Some(el) };
        let rig = hanim_leg().with_limits(lim).unwrap();
        let orientation = EndOrientation::Direction { axis: DVec3::Y, direction: want };
        let g = goal(Target::End(n * (0.06 + 0.78 * frac)), orientation, Swivel::Angle(psi));
        let s = solve(&rig, &g);
        prop_assert!(s.reached);
        // The axis points along the direction whatever ψ the limits give.
        let (_, _, w) = rig.forward(s.root_rot, s.mid_rot, s.end_rot);
        prop_assert!(vdist(w * DVec3::Y, want) < 1e-9);
        if s.feasible.contains(psi) {
            prop_assert!(ang_diff(s.swivel, psi) < 1e-12, "{} vs {}", s.swivel, psi);
        }
        if !s.feasible.is_empty() {
            prop_assert!(s.limits_ok && s.feasible.contains(s.swivel), "{s:?}");
        }
        // Every swivel inside the set found keeps both joints within their limits.
        for (lo, hi) in s.feasible.iter() {
            for k in 1..8 {
                let p = lo + (hi - lo) * k as f64 / 8.0;
                let t = solve(&rig, &LimbGoal { swivel: Swivel::Angle(p), apply_limits: false, ..g });
                prop_assert!(
                    euler_within(t.root_rot, &rl) && euler_within(t.end_rot, &el),
                    "ψ = {} in {:?}", p, s.feasible
                );
            }
        }
    }

    #[test]
    fn intervals_match_brute_force(dir in v3(), frac in 0.05f64..0.95, rl in limits(), el in limits(),
                                   rot in v3(), ang in -2.0f64..2.0, use_end in proptest::bool::ANY) {
        let Some(n) = unit(dir) else { return Ok(()) };
        let Some(ax) = unit(rot) else { return Ok(()) };
        let lim = LimbLimits { root: Some(rl), mid: None, end: use_end.then_some(el) };
        let rig = hanim_leg().with_limits(lim).unwrap();
        let d = 0.06 + 0.78 * frac;
        let q = DQuat::from_axis_angle(ax, ang);
        let g0 = goal(Target::End(n * d), EndOrientation::Full(q), Swivel::Angle(0.0));
        let set = solve(&rig, &g0).feasible;
        let bounds: Vec<f64> = set.iter().flat_map(|(a, b)| [a, b]).collect();
        for i in 0..720 {
            let psi = i as f64 * 0.5f64.to_radians();
            if bounds.iter().any(|&b| ang_diff(b, psi) < 1e-6) { continue; }
            let s = solve(&rig, &LimbGoal { swivel: Swivel::Angle(psi), apply_limits: false, ..g0 });
            let ok = euler_within(s.root_rot, &rl) && (!use_end || euler_within(s.end_rot, &el));
            prop_assert_eq!(ok, set.contains(psi), "ψ = {} set {:?}", psi, set);
        }
    }
}

#[test]
fn a_straight_rest_limb_rounded_off_its_line_bends_by_the_hint_not_by_the_rounding() {
    // A leg straight but for 0.1 mm sideways at the knee (a figure file's four decimals):
    // the knee must bend forward (the hint, +Z), not sideways along the rounding.
    use strider::ik::{EndOrientation, LimbGoal, LimbRig, LimbSolution, Swivel, Target};
    let rig = LimbRig::new(
        glam::DVec3::ZERO,
        glam::DVec3::new(1e-4, -0.43, 0.0),
        glam::DVec3::new(0.0, -0.86, 0.0),
        glam::DVec3::Z,
    )
    .expect("rig");
    let goal = LimbGoal {
        target: Target::End(glam::DVec3::new(0.0, -0.7, 0.0)),
        orientation: EndOrientation::Rigid,
        swivel: Swivel::Angle(0.0),
        apply_limits: false,
        transport_frame: false,
    };
    let mut sol = LimbSolution::default();
    rig.solve(&goal, &mut sol).expect("solved");
    assert!(sol.mid.z > 0.2, "the knee goes forward: {}", sol.mid);
    // … by turning about the figure's left axis (a knee's flexion axis), not about the
    // forward one, which would twist the shank and the foot with it.
    let (axis, angle) = sol.mid_rot.to_axis_angle();
    assert!(angle > 0.5, "the knee flexes: {angle} rad");
    assert!(axis.x.abs() > 0.999, "about x: {axis}");
}
