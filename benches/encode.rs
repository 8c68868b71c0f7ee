//! The PNG encoding floor: how fast one thread encodes a figure-like frame.
//!
//! `cargo bench --bench encode` (add `-- png_encode` for the PNG part only). Frames/s =
//! 1 / (time per iteration).

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use strider::encode::{encode_png_with, Frame, Palette, PngFilter};
use tiny_skia::{Color, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// Flat background, a ground line and a 15-segment anti-aliased stick figure plus a head.
fn figure(width: u32, height: u32) -> Pixmap {
    let mut p = Pixmap::new(width, height).expect("pixmap");
    p.fill(Color::from_rgba8(245, 244, 238, 255));
    let s = height as f32 / 480.0;
    let cx = width as f32 * 0.45;
    let pts = |v: &[(f32, f32)]| -> Vec<(f32, f32)> {
        v.iter().map(|&(x, y)| (cx + x * s, y * s)).collect()
    };
    let chains = [
        pts(&[(0.0, 250.0), (5.0, 190.0), (8.0, 150.0), (10.0, 120.0)]),
        pts(&[(0.0, 250.0), (30.0, 345.0), (10.0, 440.0), (40.0, 448.0)]),
        pts(&[(0.0, 250.0), (-25.0, 350.0), (-55.0, 430.0), (-30.0, 446.0)]),
        pts(&[(8.0, 140.0), (-20.0, 200.0), (-30.0, 255.0)]),
        pts(&[(8.0, 140.0), (35.0, 195.0), (50.0, 250.0)]),
    ];
    let colours = [
        [40, 60, 90],
        [200, 80, 60],
        [60, 140, 200],
        [200, 80, 60],
        [60, 140, 200],
    ];
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    let stroke = Stroke {
        width: 9.0 * s,
        line_cap: LineCap::Round,
        ..Stroke::default()
    };
    let mut ground = PathBuilder::new();
    ground.move_to(0.0, 452.0 * s);
    ground.line_to(width as f32, 452.0 * s);
    paint.set_color_rgba8(120, 120, 110, 255);
    let thin = Stroke {
        width: 2.0 * s,
        ..Stroke::default()
    };
    p.stroke_path(
        &ground.finish().expect("ground"),
        &paint,
        &thin,
        Transform::identity(),
        None,
    );
    for (chain, c) in chains.iter().zip(colours) {
        let mut pb = PathBuilder::new();
        pb.move_to(chain[0].0, chain[0].1);
        for pt in &chain[1..] {
            pb.line_to(pt.0, pt.1);
        }
        paint.set_color_rgba8(c[0], c[1], c[2], 255);
        p.stroke_path(
            &pb.finish().expect("path"),
            &paint,
            &stroke,
            Transform::identity(),
            None,
        );
    }
    let head = PathBuilder::from_circle(cx + 12.0 * s, 95.0 * s, 26.0 * s).expect("head");
    paint.set_color_rgba8(40, 60, 90, 255);
    p.fill_path(
        &head,
        &paint,
        tiny_skia::FillRule::Winding,
        Transform::identity(),
        None,
    );
    p
}

fn png_encode(c: &mut Criterion) {
    let mut group = c.benchmark_group("png_encode");
    group
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(20)
        .throughput(Throughput::Elements(1));
    for (w, h) in [(640u32, 480u32), (1280, 720)] {
        let pixmap = figure(w, h);
        let frame = Frame::from_pixmap(&pixmap);
        for filter in [PngFilter::Adaptive, PngFilter::Up, PngFilter::None] {
            let mut out = Vec::new();
            let id = BenchmarkId::new(format!("{filter:?}"), format!("{w}x{h}"));
            group.bench_with_input(id, &frame, |b, frame| {
                b.iter(|| {
                    encode_png_with(frame, filter, &mut out).expect("encode");
                    out.len()
                })
            });
            encode_png_with(&frame, filter, &mut out).expect("encode");
            eprintln!("{filter:?} {w}x{h}: {} bytes", out.len());
        }
    }
    group.finish();
}

fn gif_map(c: &mut Criterion) {
    let mut group = c.benchmark_group("gif_map");
    group
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(20)
        .throughput(Throughput::Elements(1));
    let pixmap = figure(640, 480);
    let frame = Frame::from_pixmap(&pixmap);
    let palette = Palette::from_frames(&[frame], 256).expect("palette");
    let mut out = Vec::new();
    group.bench_function("palette_map_640x480", |b| {
        b.iter(|| {
            palette.map_frame(&frame, false, &mut out);
            out.len()
        })
    });
    group.bench_function("palette_build_640x480", |b| {
        b.iter(|| Palette::from_frames(&[frame], 256).map(|p| p.colors().len()))
    });
    group.finish();
}

criterion_group!(benches, png_encode, gif_map);
criterion_main!(benches);
