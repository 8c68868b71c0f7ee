//! Legal camera and ground settings cannot make a frame's work unbounded: the ground grid
//! is bounded by the image, not by the world (issue: a scene from an untrusted pull
//! request cannot hang or exhaust a CI runner). Each scene here used to allocate until it
//! aborted, or take seconds to minutes a frame; now each renders its frames well inside
//! the harness's limits, with a warning that names the reduction.

mod common;

use std::io::Read;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Wall-clock limit of one run, generous for a loaded 2-core machine: a hang guard, not a
/// speed measurement.
const HANG_GUARD: Duration = Duration::from_secs(60);
/// Peak memory one run may reach, bytes.
const MEMORY_LIMIT: u64 = 200 << 20;

fn run_bounded(name: &str, xml: &str) -> (String, u64) {
    run_frames(name, xml, "0..3")
}

/// Renders `frames` of the scene `xml` in a child process under the hang guard; returns
/// its stderr and peak memory (from `--stats-file`).
fn run_frames(name: &str, xml: &str, frames: &str) -> (String, u64) {
    let dir = common::TempDir::new(name);
    let scene = dir.join("scene.xml");
    std::fs::write(&scene, xml).expect("scene");
    let stats = dir.join("stats.json");
    let mut child = common::strider()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(dir.join("out"))
        .args(["--frames", frames])
        .arg("--stats-file")
        .arg(&stats)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("strider runs");
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if started.elapsed() > HANG_GUARD {
            let _ = child.kill();
            panic!("{name}: still rendering {frames} after {HANG_GUARD:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    assert!(status.success(), "{name}: {status}: {err}");
    let json = std::fs::read_to_string(&stats).expect("stats written");
    let peak = json
        .split("\"peak_memory_bytes\":")
        .nth(1)
        .and_then(|s| s.split([',', '}']).next())
        .and_then(|v| v.trim().parse::<u64>().ok())
        .expect("peak memory in the stats");
    (err, peak)
}

#[test]
fn ground_work_is_bounded_by_the_image_not_the_world() {
    let cases = [
        (
            "tiny-scale",
            r#"<scene duration="1"><walk/><camera scale="0.0001"/><look grid="0.05"/></scene>"#,
            Some("every 50000 m"),
        ),
        (
            "top-checker",
            r#"<scene duration="1"><walk/><camera view="top" scale="1"/><look ground="checker" grid="0.05"/></scene>"#,
            Some("every 5 m"),
        ),
        (
            "far-target",
            r#"<scene duration="1"><walk/><camera view="three-quarter" target="0 100000 0"/><look grid="0.05"/></scene>"#,
            Some("drawn every"),
        ),
        (
            "top-fine-grid",
            r#"<scene duration="1"><walk/><camera view="top"/><look grid="0.05"/></scene>"#,
            None,
        ),
    ];
    for (name, xml, warning) in cases {
        let (err, peak) = run_bounded(name, xml);
        assert!(peak <= MEMORY_LIMIT, "{name}: peak memory {peak} bytes");
        match warning {
            Some(w) => assert!(err.contains("warning:") && err.contains(w), "{name}: {err}"),
            None => assert!(!err.contains("warning:"), "{name}: {err}"),
        }
    }
}

/// One frame of a legal one-hour scene with a `<goal>` (a CI shard of one frame) costs
/// that frame: the goal's reach is checked at the frames rendered, not at every frame
/// before them (it was: 3 to 38 s for the one frame). The warning shows it: the miss is
/// found from the frame rendered on, not from the goal's start.
#[test]
fn one_frame_of_a_long_scene_with_a_goal_checks_reach_at_that_frame_only() {
    let xml = r#"<scene fps="277" duration="3600">
  <walk velocity="1.3"/>
  <goal joint="l_wrist" start="1" t="2" x="0.5" y="1.2" z="0.5"/>
  <image width="64" height="48"/>
</scene>"#;
    let (err, peak) = run_frames("long-goal", xml, "997000..997001");
    assert!(peak <= MEMORY_LIMIT, "peak memory {peak} bytes");
    let t = 997000.0 / 277.0;
    assert!(
        err.contains(&format!("out of reach from t = {t:.3} s")),
        "the reach check sampled other frames than the one rendered: {err}"
    );
}

/// Peak memory of one 640×480 frame whose overlays reach back over the whole scene: its
/// own buffers (about 12 MB), not the scene's length. Sampling the whole walk's path on
/// the 277 Hz grid, with HUD values at every sample, took over 100 MB (and 6 to 13 s).
const OVERLAY_MEMORY_LIMIT: u64 = 48 << 20;

/// One frame of a million-frame scene with a trail of the whole walk and a HUD costs what
/// the frame can show: the trail is thinned with age (a fixed number of points per octave
/// of age), and the HUD's values are computed over its window only.
#[test]
fn one_frame_with_a_trail_of_an_hours_walk_and_a_hud_is_bounded() {
    for hud in ["knee", "ankle-speed"] {
        let xml = format!(
            r#"<scene fps="277" duration="3600">
  <walk velocity="1.3"/>
  <overlay trail="all" hud="{hud}"/>
  <image width="640" height="480"/>
</scene>"#
        );
        let (err, peak) = run_frames(&format!("trail-all-{hud}"), &xml, "997000..997001");
        assert!(
            peak <= OVERLAY_MEMORY_LIMIT,
            "{hud}: peak memory {peak} bytes"
        );
        assert!(!err.contains("warning:"), "{hud}: {err}");
    }
}

/// Peak memory of `strider analyze` of a long scene: the analysis streams the samples
/// (two passes, nothing kept per sample), so it does not grow with the scene. It kept
/// every sample's joints, foot points and angles: 157 MB for these 120 000 samples, 0.9 GB
/// at a million.
const ANALYZE_MEMORY_LIMIT: u64 = 64 << 20;

/// The child's peak resident memory so far (`VmHWM`), bytes; `None` off Linux.
fn peak_rss(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn analyze_of_a_long_scene_streams_its_samples() {
    let dir = common::TempDir::new("analyze-long");
    let scene = dir.join("scene.xml");
    std::fs::write(
        &scene,
        r#"<scene fps="100" duration="1200"><walk velocity="1.3"/></scene>"#,
    )
    .expect("scene");
    let mut child = common::strider()
        .arg("analyze")
        .arg(&scene)
        .arg("--json")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("strider runs");
    // Read the output on a thread so a full pipe never blocks the child.
    let mut stdout = child.stdout.take().expect("stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let started = Instant::now();
    let mut peak = 0;
    let status = loop {
        if let Some(p) = peak_rss(child.id()) {
            peak = peak.max(p);
        }
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if started.elapsed() > HANG_GUARD {
            let _ = child.kill();
            panic!("analyze still running after {HANG_GUARD:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let json = reader.join().expect("reader");
    assert!(status.success(), "{status}");
    assert!(json.contains("\"frames\":120000"), "{json}");
    assert!(json.contains("\"cycles\":"), "{json}");
    if std::path::Path::new("/proc/self/status").exists() {
        assert!(peak > 0, "no memory reading");
        assert!(
            peak <= ANALYZE_MEMORY_LIMIT,
            "peak memory {peak} bytes (at least)"
        );
    }
}
