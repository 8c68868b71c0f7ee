//! IK solve benchmarks: position goal, pose goal, pose goal with joint-limit intervals, and a
//! partial-orientation goal under limits (the swivel search).
//!
//! Run: `cargo bench --bench ik -- --warm-up-time 1 --measurement-time 2`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use glam::{DQuat, DVec3};
use strider::ik::*;

fn leg() -> LimbRig {
    LimbRig::new(
        DVec3::new(0.0961, 0.9124, -0.0001),
        DVec3::new(0.1040, 0.4867, 0.0308),
        DVec3::new(0.1101, 0.0656, -0.0736),
        DVec3::Z,
    )
    .expect("valid rig")
}

fn goals() -> Vec<DVec3> {
    (0..64)
        .map(|i| {
            let t = i as f64 * 0.1;
            DVec3::new(
                0.1 * t.sin(),
                -0.75 + 0.05 * t.cos(),
                0.25 * (1.3 * t).sin(),
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let rig = leg();
    let gs = goals();
    let heel = DVec3::new(0.1086, 0.0001, -0.0368);
    let lim = LimbLimits {
        root: Some(JointLimits {
            x: [-2.0, 0.5],
            y: [-0.6, 0.6],
            z: [-0.5, 0.8],
        }),
        mid: Some(JointLimits {
            x: [-0.4, 2.6],
            y: [-0.05, 0.05],
            z: [-0.05, 0.05],
        }),
        end: Some(JointLimits {
            x: [-0.8, 0.6],
            y: [-0.5, 0.5],
            z: [-0.4, 0.4],
        }),
    };
    let limited = leg().with_limits(lim).expect("valid limits");
    let mut out = LimbSolution::default();
    let mut i = 0usize;

    c.bench_function("ik/position", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let g = LimbGoal::position(black_box(gs[i]), 0.1);
            rig.solve(&g, &mut out).expect("finite");
            black_box(out.end)
        })
    });
    let pose = |g: DVec3| LimbGoal {
        target: Target::SiteAt {
            rest: heel,
            goal: g,
        },
        orientation: EndOrientation::Full(DQuat::from_rotation_x(0.2)),
        swivel: Swivel::Pole(DVec3::new(0.0, 0.0, 1.0)),
        apply_limits: true,
        transport_frame: false,
    };
    c.bench_function("ik/pose", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            rig.solve(&pose(black_box(gs[i])), &mut out)
                .expect("finite");
            black_box(out.end_rot)
        })
    });
    c.bench_function("ik/pose_limits", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            limited
                .solve(&pose(black_box(gs[i])), &mut out)
                .expect("finite");
            black_box(out.end_rot)
        })
    });
    // A partial orientation (only the sole normal) under all three limits: the end joint's
    // rotation has no closed form in ψ, so ψ is searched (sampled every 0.5°, refined).
    let sole_up = |g: DVec3| LimbGoal {
        target: Target::End(g),
        orientation: EndOrientation::Direction {
            axis: DVec3::Y,
            direction: DVec3::new(0.1, 1.0, 0.05),
        },
        swivel: Swivel::Pole(DVec3::new(0.0, 0.0, 1.0)),
        apply_limits: true,
        transport_frame: false,
    };
    c.bench_function("ik/direction_limits", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            limited
                .solve(&sole_up(black_box(gs[i])), &mut out)
                .expect("finite");
            black_box(out.end_rot)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
