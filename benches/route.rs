//! Per-frame cost of a walk along a route against the straight walk, the plan built once
//! (`cargo bench --bench route`): `Animator::sample` (walk plan, both legs' IK, upper body,
//! forward kinematics, the camera's follow point) over the same 300 instants of
//! * `straight`: the built-in walk at 1.3 m/s;
//! * `route_short`: the same walk on a 12 m S-bend;
//! * `route_long`: on a 600 m route of 200 S-bends — its per-frame cost must be the short
//!   route's (the route is tabulated by arc length at load: one index per lookup).

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use strider::motion::{Animator, FrameState};

const FRAMES: usize = 300;

fn s_bends(n: usize) -> String {
    let mut pts = String::from("<point x=\"0\" z=\"0\"/>");
    for i in 0..n {
        let z = 3.0 * i as f64;
        let x = if i % 2 == 0 { 1.2 } else { 0.0 };
        pts.push_str(&format!("<point x=\"{x}\" z=\"{}\"/>", z + 3.0));
    }
    pts
}

fn scene(route: Option<String>) -> strider::Scene {
    let walk = match route {
        None => "<walk velocity=\"1.3\"/>".to_string(),
        Some(pts) => format!("<walk velocity=\"1.3\"><route>{pts}</route></walk>"),
    };
    let xml = format!("<scene fps=\"30\" duration=\"10\">{walk}</scene>");
    strider::scene::parse(xml.as_bytes(), Path::new("bench.xml"), Path::new(".")).expect("scene")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("route");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements(FRAMES as u64));
    for (name, sc) in [
        ("straight", scene(None)),
        ("route_short", scene(Some(s_bends(4)))),
        ("route_long", scene(Some(s_bends(200)))),
    ] {
        let animator = Animator::new(&sc).expect("motion");
        let mut st = FrameState::new(&sc.skeleton);
        g.bench_function(name, |b| {
            b.iter(|| {
                for i in 0..FRAMES {
                    animator.sample(&sc.skeleton, i as f64 / sc.fps, &mut st);
                }
                black_box(&st.world);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
