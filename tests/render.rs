//! `strider render` end to end through the binary: every output format, `--stats`,
//! determinism across thread counts, and no temporary files left behind.

mod common;

use std::path::{Path, PathBuf};

use common::{assert_success, strider, temporaries, TempDir};

fn render(args: &[&str], threads: Option<&str>) -> std::process::Output {
    let mut c = strider();
    c.arg("render").args(args);
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t);
    }
    c.output().expect("run strider")
}

fn ffmpeg_available() -> bool {
    common::have_program("ffmpeg")
}

#[test]
fn every_format_renders_a_few_frames() {
    let d = TempDir::new("render-formats");
    let common = ["--frames", "10..14", "--size", "96x72"];
    let seq = d.join("seq");
    let mut cases: Vec<(PathBuf, Vec<&str>)> = vec![
        (seq.clone(), vec![]),
        (d.join("a.apng"), vec![]),
        (d.join("a.gif"), vec![]),
        (d.join("sheet.png"), vec!["--format", "sheet"]),
    ];
    if ffmpeg_available() {
        cases.push((d.join("a.mp4"), vec![]));
    } else {
        eprintln!("ffmpeg not installed: skipping the MP4 case");
    }
    for (out, extra) in &cases {
        let mut args = vec!["-o", out.to_str().expect("utf-8 path")];
        args.extend(common);
        args.extend(extra.iter().copied());
        assert_success(&render(&args, None));
    }
    let files: Vec<_> = (10..14)
        .map(|i| seq.join(format!("frame_{i:04}.png")))
        .collect();
    for f in &files {
        let bytes = std::fs::read(f).expect("frame written");
        assert_eq!(&bytes[1..4], b"PNG");
    }
    assert!(!seq.join("frame_0009.png").exists() && !seq.join("frame_0014.png").exists());
    let apng = std::fs::read(d.join("a.apng")).expect("apng");
    assert!(
        apng.windows(4).any(|w| w == b"acTL"),
        "APNG has an animation chunk"
    );
    let gif = std::fs::read(d.join("a.gif")).expect("gif");
    assert_eq!(&gif[..6], b"GIF89a");
    let sheet = image::open(d.join("sheet.png")).expect("sheet decodes");
    assert!(sheet.width() > 96 && sheet.height() > 72, "a grid of cells");
    if ffmpeg_available() {
        let mp4 = std::fs::read(d.join("a.mp4")).expect("mp4");
        assert_eq!(&mp4[4..8], b"ftyp");
    }
    assert!(temporaries(&d).is_empty(), "{:?}", temporaries(&d));
    assert!(temporaries(&seq).is_empty(), "{:?}", temporaries(&seq));
}

#[test]
fn stats_are_one_line_of_json_with_every_stage() {
    let d = TempDir::new("render-stats");
    let stats = d.join("stats.json");
    let out = render(
        &[
            "-o",
            d.join("seq").to_str().expect("utf-8"),
            "--frames",
            "0..3",
            "--size",
            "64x48",
            "--stats-file",
            stats.to_str().expect("utf-8"),
        ],
        None,
    );
    assert_success(&out);
    let text = std::fs::read_to_string(&stats).expect("stats file");
    assert_eq!(text.lines().count(), 1, "{text}");
    for key in [
        "\"frames\":3",
        "\"wall_s\":",
        "\"frames_per_s\":",
        "\"pose_s\":",
        "\"raster_s\":",
        "\"encode_s\":",
        "\"write_s\":",
        "\"peak_memory_bytes\":",
    ] {
        assert!(text.contains(key), "{key} missing in {text}");
    }
    // Without FILE the line goes to stderr.
    let out = render(
        &[
            "-o",
            d.join("seq2").to_str().expect("utf-8"),
            "--frames",
            "0..2",
            "--size",
            "64x48",
            "--stats",
        ],
        None,
    );
    assert_success(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with('{') && l.contains("\"raster_s\":")),
        "{err}"
    );
}

#[test]
fn output_is_identical_on_one_and_two_threads() {
    let d = TempDir::new("render-determinism");
    for (name, threads) in [("one", "1"), ("two", "2")] {
        let seq = d.join(format!("{name}-seq"));
        let apng = d.join(format!("{name}.apng"));
        for out in [&seq, &apng] {
            assert_success(&render(
                &[
                    "-o",
                    out.to_str().expect("utf-8"),
                    "--frames",
                    "40..52",
                    "--size",
                    "120x90",
                ],
                Some(threads),
            ));
        }
    }
    for i in 40..52 {
        let name = format!("frame_{i:04}.png");
        let a = std::fs::read(d.join("one-seq").join(&name)).expect("frame");
        let b = std::fs::read(d.join("two-seq").join(&name)).expect("frame");
        assert!(a == b, "{name} differs between 1 and 2 threads");
    }
    let a = std::fs::read(d.join("one.apng")).expect("apng");
    let b = std::fs::read(d.join("two.apng")).expect("apng");
    assert!(a == b, "the APNG differs between 1 and 2 threads");
}

#[test]
fn bad_format_requests_fail_readably_and_write_nothing() {
    let d = TempDir::new("render-bad");
    let out = render(
        &[
            "-o",
            d.join("x.png").to_str().expect("utf-8"),
            "--frames",
            "0..2",
        ],
        None,
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--format sheet"), "{err}");
    let out = render(
        &[
            "-o",
            d.join("x.gif").to_str().expect("utf-8"),
            "--format",
            "mp4",
            "--frames",
            "0..2",
        ],
        None,
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not match"));
    assert!(
        std::fs::read_dir(&d).expect("dir").next().is_none(),
        "nothing written"
    );
}

/// A PNG sequence is painted and encoded band by band; every file must be the bytes of the
/// whole frame rendered at once and encoded — for image heights that are not a whole
/// number of bands, and for scenes with tiny-skia paths (which draw into band margins).
#[test]
fn streamed_png_frames_are_the_whole_frames_to_the_byte() {
    use strider::encode::OutputFormat;
    use strider::pipeline::{encode_png, FrameSource, Job, Silent};
    let three_quarter = common::scene_path("three-quarter.xml");
    let mesh = common::scene_path("x3d_boxman_mesh.xml");
    let cases: [(&str, Option<&Path>, u32, u32); 4] = [
        ("default", None, 333, 250),
        ("default-tall", None, 64, 129),
        ("three-quarter", Some(three_quarter.as_path()), 320, 200),
        ("mesh", Some(mesh.as_path()), 300, 190),
    ];
    for (name, file, w, h) in cases {
        let mut scene = match file {
            Some(f) => strider::scene::load(f).expect("scene loads"),
            None => strider::scene::builtin(),
        };
        scene.image.width = w;
        scene.image.height = h;
        let dir = TempDir::new(&format!("render-streamed-{name}"));
        let job = Job {
            scene: &scene,
            range: 0..6,
            output: &dir,
            format: OutputFormat::PngSequence,
            sheet_frames: 12,
            cancel: Default::default(),
        };
        strider::pipeline::run(&job, &Silent).expect("render");
        let src = FrameSource::for_range(&scene, 0..6).expect("source");
        let mut scratch = src.scratch().expect("scratch");
        let mut whole = Vec::new();
        for i in 0..6 {
            encode_png(src.render(i, &mut scratch).expect("frame"), &mut whole).expect("encode");
            let file = std::fs::read(dir.join(format!("frame_{i:04}.png"))).expect("frame");
            assert!(
                file == whole,
                "{name}: frame {i} differs from the whole frame"
            );
        }
    }
}
