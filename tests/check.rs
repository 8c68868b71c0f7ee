//! `strider check`: scenes rendered and compared frame by frame with references made by
//! `strider render`; exit 0 on a match, 1 on a differing or missing frame, 2 on an error;
//! diff images, candidates, JSON and JUnit reports; update modes and their refusal in CI.
//! Small renders (160×120, three frames) keep it fast.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{decode_png, files_in, stderr, strider, TempDir};

const SIZE: &str = "160x120";
const FRAMES: &str = "0..3";

/// The shipped default scene, with its background colour replaced by `background`
/// (`#rrggbb`), written to `dir/<name>.xml`.
fn scene(dir: &Path, name: &str, background: &str) -> PathBuf {
    let text = std::fs::read_to_string(common::scene_path("default.xml")).expect("default.xml");
    assert!(
        text.contains("#f4f1ea"),
        "the default scene's background changed"
    );
    let path = dir.join(format!("{name}.xml"));
    std::fs::write(&path, text.replace("#f4f1ea", background)).expect("write scene");
    path
}

/// `strider render SCENE -o OUT` at the test size and frames.
fn render(scene: &Path, out: &Path) {
    let o = strider()
        .arg("render")
        .arg(scene)
        .arg("-o")
        .arg(out)
        .args(["--size", SIZE, "--frames", FRAMES])
        .output()
        .expect("run strider");
    common::assert_success(&o);
}

/// `strider check SCENE --golden GOLDEN` at the test size and frames, plus `extra`, with
/// `CI` removed from the environment.
fn check(scene: &Path, golden: &Path, extra: &[&str]) -> Output {
    strider()
        .arg("check")
        .arg(scene)
        .arg("--golden")
        .arg(golden)
        .args(["--size", SIZE, "--frames", FRAMES])
        .args(extra)
        .env_remove("CI")
        .output()
        .expect("run strider")
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 test path")
}

#[test]
fn a_scene_matching_its_references_passes() {
    let dir = TempDir::new("check-match");
    let sc = scene(&dir, "walk", "#f4f1ea");
    let golden = dir.join("golden");
    render(&sc, &golden.join("walk"));
    let json = dir.join("r.json");
    let o = check(&sc, &golden, &["--json", s(&json)]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("walk: ok 3 of 3"), "{}", stderr(&o));
    let j = std::fs::read_to_string(&json).unwrap();
    assert!(j.starts_with("{\"passed\":true,"), "{j}");
    assert!(j.contains("\"first_failing_frame\":null"), "{j}");
    // Every comparison mode agrees.
    for mode in [
        &["--mode", "tolerance", "--threshold", "3"][..],
        &["--mode", "perceptual"],
    ] {
        assert_eq!(code(&check(&sc, &golden, mode)), 0, "{mode:?}");
    }
    assert_eq!(common::temporaries(&dir), Vec::<String>::new());
}

#[test]
fn a_changed_scene_fails_with_diff_images_candidates_and_reports() {
    let dir = TempDir::new("check-differ");
    let golden = dir.join("golden");
    render(&scene(&dir, "walk", "#f4f1ea"), &golden.join("walk"));
    // Frame 0's reference is of the changed scene: frames 1 and 2 differ.
    let changed = scene(&dir, "walk", "#d0f1ea");
    let fresh = dir.join("fresh");
    render(&changed, &fresh);
    std::fs::copy(
        fresh.join("frame_0000.png"),
        golden.join("walk/frame_0000.png"),
    )
    .unwrap();
    let (out, json, junit) = (dir.join("out"), dir.join("r.json"), dir.join("r.xml"));
    let o = check(
        &changed,
        &golden,
        &["--out", s(&out), "--json", s(&json), "--junit", s(&junit)],
    );
    let err = stderr(&o);
    assert_eq!(code(&o), 1, "{err}");
    assert!(
        err.contains("walk: FAILED 2 differing, 0 missing of 3"),
        "{err}"
    );
    assert!(err.contains("first failing frame 1"), "{err}");
    assert!(err.contains("largest channel difference 36"), "{err}");
    // Diff images of the failing frames, expected | difference | actual.
    assert_eq!(
        files_in(&out.join("diffs/walk")),
        ["frame_0001.png", "frame_0002.png"]
    );
    let diff = decode_png(&std::fs::read(out.join("diffs/walk/frame_0001.png")).unwrap());
    assert_eq!(diff.dimensions(), (480, 120));
    assert_eq!(diff.get_pixel(160 + 2, 2).0, strider::check::DIFF_RED);
    // Candidates: the bytes `strider render` writes for the changed scene.
    assert_eq!(
        files_in(&out.join("candidates/walk")),
        ["frame_0001.png", "frame_0002.png"]
    );
    for f in ["frame_0001.png", "frame_0002.png"] {
        assert_eq!(
            std::fs::read(out.join("candidates/walk").join(f)).unwrap(),
            std::fs::read(fresh.join(f)).unwrap(),
            "{f}"
        );
    }
    let j = std::fs::read_to_string(&json).unwrap();
    assert!(j.starts_with("{\"passed\":false,"), "{j}");
    assert!(j.contains("\"first_failing_frame\":1"), "{j}");
    assert!(j.contains("\"status\":\"differ\""), "{j}");
    assert!(j.contains("\"max_channel_delta\":36"), "{j}");
    assert!(j.contains("\"bbox\":{\"x\":0,\"y\":0,"), "{j}");
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(x.contains("tests=\"3\" failures=\"2\""), "{x}");
    assert!(
        x.contains("name=\"frame_0001\">\n      <failure type=\"differ\""),
        "{x}"
    );
    // Accepting the candidates makes the check pass.
    for f in files_in(&out.join("candidates/walk")) {
        std::fs::copy(
            out.join("candidates/walk").join(&f),
            golden.join("walk").join(&f),
        )
        .unwrap();
    }
    assert_eq!(code(&check(&changed, &golden, &[])), 0);
}

#[test]
fn tolerance_needs_the_threshold_and_the_budget() {
    let dir = TempDir::new("check-tolerance");
    let golden = dir.join("golden");
    render(&scene(&dir, "walk", "#f4f1ea"), &golden.join("walk"));
    let changed = scene(&dir, "walk", "#f4f1eb");
    assert_eq!(code(&check(&changed, &golden, &[])), 1, "exact");
    let t = |extra: &[&str]| {
        let mut a = vec!["--mode", "tolerance"];
        a.extend_from_slice(extra);
        code(&check(&changed, &golden, &a))
    };
    assert_eq!(t(&["--threshold", "1"]), 0);
    assert_eq!(t(&["--threshold", "0"]), 1);
    assert_eq!(t(&["--max-diff-ratio", "0.99"]), 0);
    assert_eq!(t(&["--max-diff-ratio", "0.1"]), 1);
    assert_eq!(t(&["--max-diff-pixels", "19200"]), 0);
    assert_eq!(t(&["--max-diff-pixels", "100"]), 1);
    assert_eq!(
        code(&check(&changed, &golden, &["--mode", "perceptual"])),
        0
    );
}

#[test]
fn a_missing_reference_fails_and_update_missing_writes_it() {
    let dir = TempDir::new("check-missing");
    let sc = scene(&dir, "walk", "#f4f1ea");
    let golden = dir.join("golden");
    std::fs::create_dir(&golden).unwrap();
    let json = dir.join("r.json");
    let o = check(&sc, &golden, &["--json", s(&json)]);
    assert_eq!(
        code(&o),
        1,
        "a missing reference is a failure: {}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("0 differing, 3 missing"),
        "{}",
        stderr(&o)
    );
    assert!(std::fs::read_to_string(&json)
        .unwrap()
        .contains("\"status\":\"missing\""));
    assert!(
        !golden.join("walk").exists(),
        "nothing written without --update"
    );
    let o = check(&sc, &golden, &["--update", "missing"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("wrote 3 reference(s)"),
        "{}",
        stderr(&o)
    );
    let made = dir.join("made");
    render(&sc, &made);
    for f in files_in(&made) {
        assert_eq!(
            std::fs::read(golden.join("walk").join(&f)).unwrap(),
            std::fs::read(made.join(&f)).unwrap(),
            "{f}: the bytes `strider render` writes"
        );
    }
    assert_eq!(code(&check(&sc, &golden, &[])), 0);
    assert_eq!(
        common::temporaries(&golden.join("walk")),
        Vec::<String>::new()
    );
}

#[test]
fn update_modes_write_only_what_they_say() {
    let dir = TempDir::new("check-update");
    let golden = dir.join("golden");
    let refs = golden.join("walk");
    render(&scene(&dir, "walk", "#f4f1ea"), &refs);
    let before = std::fs::read(refs.join("frame_0001.png")).unwrap();
    let changed = scene(&dir, "walk", "#f4f1eb");
    // missing: a differing reference is left alone and still fails.
    assert_eq!(code(&check(&changed, &golden, &["--update", "missing"])), 1);
    assert_eq!(std::fs::read(refs.join("frame_0001.png")).unwrap(), before);
    // all under a tolerance: matching references are rewritten too.
    let o = check(
        &changed,
        &golden,
        &["--mode", "tolerance", "--threshold", "1", "--update", "all"],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("wrote 3 reference(s)"),
        "{}",
        stderr(&o)
    );
    assert_ne!(std::fs::read(refs.join("frame_0001.png")).unwrap(), before);
    assert_eq!(code(&check(&changed, &golden, &[])), 0);
    // changed: a differing reference is rewritten; a matching one within tolerance is not.
    let back = scene(&dir, "walk", "#f4f1ea");
    let o = check(
        &back,
        &golden,
        &[
            "--mode",
            "tolerance",
            "--threshold",
            "1",
            "--update",
            "changed",
        ],
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(!stderr(&o).contains("wrote"), "{}", stderr(&o));
    assert_eq!(code(&check(&back, &golden, &["--update", "changed"])), 0);
    assert_eq!(std::fs::read(refs.join("frame_0001.png")).unwrap(), before);
    assert_eq!(code(&check(&back, &golden, &[])), 0);
}

#[test]
fn updates_are_refused_in_ci_unless_forced() {
    let dir = TempDir::new("check-ci");
    let sc = scene(&dir, "walk", "#f4f1ea");
    let golden = dir.join("golden");
    for mode in ["missing", "changed", "all"] {
        let o = strider()
            .arg("check")
            .arg(&sc)
            .arg("--golden")
            .arg(&golden)
            .args(["--size", SIZE, "--frames", FRAMES, "--update", mode])
            .env("CI", "true")
            .output()
            .unwrap();
        assert_eq!(code(&o), 2, "{mode}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("CI is set") && err.contains("--force"),
            "{err}"
        );
        assert!(!golden.exists(), "{mode}: nothing written");
    }
    let o = strider()
        .arg("check")
        .arg(&sc)
        .arg("--golden")
        .arg(&golden)
        .args([
            "--size", SIZE, "--frames", FRAMES, "--update", "missing", "--force",
        ])
        .env("CI", "true")
        .output()
        .unwrap();
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(files_in(&golden.join("walk")).len(), 3);
}

#[test]
fn a_bad_golden_directory_is_an_error_and_writes_nothing() {
    let dir = TempDir::new("check-bad");
    let sc = scene(&dir, "walk", "#f4f1ea");
    let (out, json) = (dir.join("out"), dir.join("r.json"));
    let extra = ["--out", s(&out), "--json", s(&json)];
    let nothing_written = |what: &str| {
        assert!(!out.exists() && !json.exists(), "{what}: wrote output");
    };
    // Missing.
    let o = check(&sc, &dir.join("nope"), &extra);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the golden directory is missing"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("strider render"), "{}", stderr(&o));
    nothing_written("missing");
    // A file.
    let file = dir.join("file");
    std::fs::write(&file, "x").unwrap();
    let o = check(&sc, &file, &extra);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("not a directory"), "{}", stderr(&o));
    nothing_written("file");
    // References of another size.
    let golden = dir.join("golden");
    let o = strider()
        .arg("render")
        .arg(&sc)
        .arg("-o")
        .arg(golden.join("walk"))
        .args(["--size", "80x60", "--frames", FRAMES])
        .output()
        .unwrap();
    common::assert_success(&o);
    let o = check(&sc, &golden, &extra);
    let err = stderr(&o);
    assert_eq!(code(&o), 2, "{err}");
    assert!(
        err.contains("frame_0000.png: the reference is 80×60, but the scene renders 160×120"),
        "{err}"
    );
    nothing_written("size");
    // Not a PNG.
    std::fs::write(golden.join("walk/frame_0000.png"), "not a png").unwrap();
    let o = check(&sc, &golden, &extra);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("frame_0000.png: not a PNG"),
        "{}",
        stderr(&o)
    );
    nothing_written("not a PNG");
    // --update changed replaces them.
    let o = check(&sc, &golden, &["--update", "changed"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(code(&check(&sc, &golden, &[])), 0);
}

#[test]
fn bad_options_are_usage_errors() {
    let dir = TempDir::new("check-usage");
    let sc = scene(&dir, "walk", "#f4f1ea");
    let golden = dir.join("golden");
    std::fs::create_dir(&golden).unwrap();
    for (extra, says) in [
        (
            &["--threshold", "3"][..],
            "--threshold applies to --mode tolerance",
        ),
        (&["--mode", "tolerance", "--threshold", "300"], "300"),
        (
            &["--mode", "tolerance", "--max-diff-ratio", "1.5"],
            "from 0 to 1",
        ),
        (
            &["--mode", "perceptual", "--perceptual-threshold", "2"],
            "from 0 to 1",
        ),
        (
            &["--mode", "tolerance", "--include-aa"],
            "--include-aa applies to --mode perceptual",
        ),
        (
            &["--max-diff-pixels", "4"],
            "applies to --mode tolerance or perceptual",
        ),
        (&["--update", "sometimes"], "sometimes"),
    ] {
        let o = check(&sc, &golden, extra);
        assert_eq!(code(&o), 2, "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{extra:?}: {}", stderr(&o));
    }
    let o = strider()
        .arg("check")
        .arg(&sc)
        .arg("--golden")
        .arg(&golden)
        .args(["--frames", "0..9999"])
        .output()
        .unwrap();
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("past the last frame"), "{}", stderr(&o));
    let o = check(&dir.join("none.xml"), &golden, &[]);
    assert_eq!(code(&o), 2, "a scene that does not exist: {}", stderr(&o));
    assert!(stderr(&o).contains("none.xml"), "{}", stderr(&o));
}

#[test]
fn a_directory_of_scenes_is_checked_scene_by_scene() {
    let dir = TempDir::new("check-dir");
    let scenes = dir.join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    let (a, b) = (
        scene(&scenes, "a", "#f4f1ea"),
        scene(&scenes, "b", "#f4f1ea"),
    );
    let golden = dir.join("golden");
    render(&a, &golden.join("a"));
    render(&b, &golden.join("b"));
    let json = dir.join("r.json");
    assert_eq!(code(&check(&scenes, &golden, &["--json", s(&json)])), 0);
    scene(&scenes, "b", "#000000");
    let o = check(&scenes, &golden, &["--json", s(&json)]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("a: ok 3 of 3"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("b: FAILED 3 differing"),
        "{}",
        stderr(&o)
    );
    let j = std::fs::read_to_string(&json).unwrap();
    assert!(
        j.contains("\"name\":\"a\"") && j.contains("\"name\":\"b\""),
        "{j}"
    );
    // A new scene without references fails.
    scene(&scenes, "c", "#f4f1ea");
    let o = check(&scenes, &golden, &[]);
    assert_eq!(code(&o), 1);
    assert!(
        stderr(&o).contains("c: FAILED 0 differing, 3 missing"),
        "{}",
        stderr(&o)
    );
}

/// The library call a user's own `#[test]` makes: the same check, no binary.
#[test]
fn the_library_checks_a_clip() {
    use strider::check::{check_clip, CheckOptions, FrameStatus, UpdateMode};
    let dir = TempDir::new("check-lib");
    let mut sc = strider::builtin_scene();
    sc.image.width = 160;
    sc.image.height = 120;
    let source = strider::FrameSource::new(&sc).unwrap();
    let refs = dir.join("refs");
    let run = |update| {
        let options = CheckOptions {
            update,
            ..CheckOptions::default()
        };
        check_clip(&source, 0..3, &refs, "default", &options).unwrap()
    };
    let report = run(UpdateMode::None);
    assert!(!report.passed());
    assert_eq!(report.first_failure().map(|f| f.index), Some(0));
    assert_eq!(report.count(FrameStatus::Missing), 3);
    assert!(run(UpdateMode::Missing).passed());
    let report = run(UpdateMode::None);
    assert!(
        report.passed(),
        "{}",
        strider::check::report::to_text(&report)
    );
    assert_eq!(report.count(FrameStatus::Match), 3);
}
