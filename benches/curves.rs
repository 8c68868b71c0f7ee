//! Double-interpolant lookups: `position(t)` per second on a 9-point ankle-like path with an
//! ease-in/ease-out velocity curve. Run: `cargo bench --bench curves`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use glam::DVec3;
use strider::curves::{ArcLengthTable, CardinalSpline, DoubleInterpolant, TimeSpan, VelocityCurve};

fn bench_position(c: &mut Criterion) {
    let pts: Vec<DVec3> = (0..9)
        .map(|i| {
            let z = 0.18 * i as f64;
            DVec3::new(
                0.1 * (i as f64).sin(),
                0.08 * (i as f64 * 0.7).sin().abs(),
                z,
            )
        })
        .collect();
    let path = CardinalSpline::catmull_rom(&pts).unwrap();
    let len = ArcLengthTable::new(path.clone(), 1e-9).unwrap().length();
    let span = TimeSpan::new(0.0, 0.43).unwrap();
    let v = VelocityCurve::ease_in_out(len, span, 0.1, 0.1).unwrap();
    let di = DoubleInterpolant::new(path, v, span).unwrap();
    const N: usize = 1000;
    let times: Vec<f64> = (0..N).map(|i| 0.43 * i as f64 / N as f64).collect();
    let mut group = c.benchmark_group("double_interpolant");
    group.throughput(Throughput::Elements(N as u64));
    group.sample_size(20);
    group.measurement_time(std::time::Duration::from_secs(2));
    group.warm_up_time(std::time::Duration::from_millis(500));
    group.bench_function("position_1000", |b| {
        b.iter(|| {
            let mut acc = DVec3::ZERO;
            for &t in &times {
                acc += di.position(black_box(t));
            }
            acc
        })
    });
    group.finish();
}

criterion_group!(benches, bench_position);
criterion_main!(benches);
