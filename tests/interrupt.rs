//! An interrupted render (the SIGINT/SIGTERM flag set) stops, removes its partial output and
//! reports the interruption. The flag travels in the job ([`Cancel`]).

mod common;

use strider::encode::OutputFormat;
use strider::pipeline::{self, Cancel, Job, PipelineError, Progress, Silent};

/// Raises the interrupt flag once `n` frames are done, as a SIGINT would mid-run.
struct StopAfter(usize, Cancel);

impl Progress for StopAfter {
    fn tick(&self, done: usize, _total: usize) {
        if done >= self.0 {
            self.1.cancel();
        }
    }
}

#[test]
fn an_interrupted_render_leaves_nothing() {
    let dir = common::TempDir::new("render-interrupt");
    let mut scene = strider::scene::builtin();
    scene.image.width = 64;
    scene.image.height = 48;
    let cancelled = Cancel::new();
    cancelled.cancel();
    for (name, format) in [
        ("seq", OutputFormat::PngSequence),
        ("a.apng", OutputFormat::Apng),
        ("a.gif", OutputFormat::Gif),
    ] {
        let out = dir.join(name);
        let job = Job {
            scene: &scene,
            range: 0..20,
            output: &out,
            format,
            sheet_frames: 12,
            cancel: cancelled.clone(),
        };
        let r = pipeline::run(&job, &Silent);
        assert!(
            matches!(r, Err(PipelineError::Interrupted)),
            "{name}: {r:?}"
        );
    }
    // Mid-run: some frames are written, then the flag rises.
    for (name, format) in [
        ("mid-seq", OutputFormat::PngSequence),
        ("mid.apng", OutputFormat::Apng),
        ("mid.gif", OutputFormat::Gif),
    ] {
        let out = dir.join(name);
        let job = Job {
            scene: &scene,
            range: 0..40,
            output: &out,
            format,
            sheet_frames: 12,
            cancel: Cancel::new(),
        };
        let r = pipeline::run(&job, &StopAfter(3, job.cancel.clone()));
        assert!(
            matches!(r, Err(PipelineError::Interrupted)),
            "{name}: {r:?}"
        );
    }
    // A PNG sequence keeps the frames it completed (each renamed into place whole) and
    // no temporaries; the single-file outputs leave nothing.
    let seq = dir.join("mid-seq");
    if seq.exists() {
        for e in std::fs::read_dir(&seq)
            .expect("seq dir")
            .filter_map(|e| e.ok())
        {
            let name = e.file_name().to_string_lossy().to_string();
            assert!(
                name.starts_with("frame_") && name.ends_with(".png"),
                "left in the sequence: {name}"
            );
            image::open(e.path())
                .unwrap_or_else(|err| panic!("{name} is not a complete PNG: {err}"));
        }
    }
    let left: Vec<_> = common::files_in(&dir)
        .into_iter()
        .filter(|n| n != "mid-seq")
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}
