//! The end-to-end render of the default walk against its encoding floor, in one run so the
//! ratios compare (`cargo bench --bench pipeline`). Every case handles the same 240 frames
//! (`--frames 0..240`) on the same rayon pool (all cores), so the ratios are per unit of
//! machine:
//!
//! * `png_encode_floor`: the frames, rendered beforehand and held in memory, PNG-encoded
//!   (the encoder and settings of the PNG sequence) into per-thread buffers — what PNG
//!   encoding alone needs;
//! * `png_encode_write_floor`: the same, written through the PNG-sequence sink to a
//!   directory (temporary file, write, rename) — encoding plus the disk;
//! * `end_to_end`: `pipeline::run`, what `strider render -o DIR --frames 0..240` does after
//!   parsing its arguments: pose, raster, encode and write.
//!
//! Each write case starts from an empty, not yet created directory (its removal is not
//! timed).
//!
//! Sizes: 640×480 (the default scene) and 1280×720. The output directories are under
//! `target/bench-pipeline/` and are removed at the end.

use std::cell::RefCell;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use rayon::prelude::*;

use strider::encode::{encode_png, Frame, FrameSink, OutputFormat, PngSequenceSink};
use strider::pipeline::{FrameSource, Job, Silent};

const FRAMES: usize = 240;

thread_local! {
    static BUF: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// Each write case starts from an empty directory, as a render into a new `-o DIR` does
/// (replacing 240 existing files costs more: the old files' blocks are freed too). Not timed.
fn fresh(dir: &std::path::Path) {
    let _ = std::fs::remove_dir_all(dir);
}

fn bench(c: &mut Criterion) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench-pipeline");
    let mut g = c.benchmark_group("pipeline");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4))
        .throughput(Throughput::Elements(FRAMES as u64));
    for (w, h) in [(640u32, 480u32), (1280, 720)] {
        let mut scene = strider::scene::builtin();
        scene.image.width = w;
        scene.image.height = h;
        let size = format!("{w}x{h}");
        // The frames, rendered once (FRAMES × w × h × 4 bytes: 295 MB at 640×480, 885 MB
        // at 1280×720).
        let frames: Vec<Vec<u8>> = {
            let src = FrameSource::for_range(&scene, 0..FRAMES).expect("default scene");
            let mut scratch = src.scratch().expect("scratch");
            (0..FRAMES)
                .map(|i| src.render(i, &mut scratch).expect("frame").data().to_vec())
                .collect()
        };
        let frame = |i: usize| Frame::new(w, h, &frames[i]).expect("frame");

        g.bench_function(BenchmarkId::new("png_encode_floor", &size), |b| {
            b.iter(|| {
                (0..FRAMES).into_par_iter().for_each(|i| {
                    BUF.with(|buf| {
                        let mut buf = buf.borrow_mut();
                        encode_png(&frame(i), &mut buf).expect("encode");
                        black_box(buf.len());
                    })
                })
            })
        });

        let out = dir.join(format!("floor-{size}"));
        g.bench_function(BenchmarkId::new("png_encode_write_floor", &size), |b| {
            b.iter_batched(
                || fresh(&out),
                |()| {
                    let sink = PngSequenceSink::new(&out).expect("output directory");
                    (0..FRAMES).into_par_iter().for_each(|i| {
                        sink.write(i as u32, &frame(i)).expect("write");
                    });
                    black_box(sink.finish().expect("finish"))
                },
                BatchSize::PerIteration,
            )
        });
        drop(frames);

        let out = dir.join(format!("e2e-{size}"));
        g.bench_function(BenchmarkId::new("end_to_end", &size), |b| {
            b.iter_batched(
                || fresh(&out),
                |()| {
                    let job = Job {
                        scene: &scene,
                        range: 0..FRAMES,
                        output: &out,
                        format: OutputFormat::PngSequence,
                        sheet_frames: 12,
                        cancel: Default::default(),
                    };
                    black_box(strider::pipeline::run(&job, &Silent).expect("render"))
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
