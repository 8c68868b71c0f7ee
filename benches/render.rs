//! Render pipeline costs per frame, in one run so they compare: PNG encoding alone of a
//! default-scene frame, the raster alone (pose + draw, full look), and both together —
//! one thread, no disk. `cargo bench --bench render`.
//!
//! Sizes: 640×480 (the default scene) and 1280×720.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;

use strider::pipeline::{encode_png, FrameSource};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("frame");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements(1));
    for (w, h) in [(640u32, 480u32), (1280, 720)] {
        let mut scene = strider::scene::builtin();
        scene.image.width = w;
        scene.image.height = h;
        let src = FrameSource::new(&scene).expect("default scene");
        let mut scratch = src.scratch().expect("scratch");
        let frame = src.render(120, &mut scratch).expect("frame").clone();
        let mut buf = Vec::new();
        let size = format!("{w}x{h}");
        g.bench_function(BenchmarkId::new("png_encode_only", &size), |b| {
            b.iter(|| {
                encode_png(black_box(&frame), &mut buf).expect("encode");
                black_box(buf.len())
            })
        });
        let mut i = 0usize;
        g.bench_function(BenchmarkId::new("raster_only", &size), |b| {
            b.iter(|| {
                i = (i + 1) % scene.frame_count;
                black_box(src.render(i, &mut scratch).expect("frame").data()[0])
            })
        });
        g.bench_function(BenchmarkId::new("render_and_encode", &size), |b| {
            b.iter(|| {
                i = (i + 1) % scene.frame_count;
                let p = src.render(i, &mut scratch).expect("frame");
                encode_png(p, &mut buf).expect("encode");
                black_box(buf.len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
