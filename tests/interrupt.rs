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

// ---------------------------------------------------------------------------------------
// The binary under SIGTERM, in a child process: every command stops, exits 130 and leaves
// no temporary, whatever stage it is in.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Hang guard of one wait, generous for a loaded 2-core machine (the command stops within
/// a second; the guard only keeps a broken build from hanging the suite).
const HANG_GUARD: Duration = Duration::from_secs(30);

/// A legal one-hour scene whose motion takes seconds to check (a `<goal>` at 1 M frames).
const LONG_GOAL: &str = r#"<scene fps="277" duration="3600">
  <walk velocity="1.3"/>
  <goal joint="l_wrist" start="1" t="2" x="0.5" y="1.2" z="0.5"/>
  <image width="64" height="48"/>
</scene>"#;

fn spawn(args: &[&std::ffi::OsStr]) -> Child {
    common::strider()
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("strider runs")
}

/// Waits until `ready()` or the guard runs out (then kills the child and panics).
fn wait_until(child: &mut Child, what: &str, ready: impl Fn() -> bool) {
    let t0 = Instant::now();
    while !ready() {
        if let Ok(Some(s)) = child.try_wait() {
            panic!("{what}: strider exited ({s}) before it was interrupted");
        }
        if t0.elapsed() > HANG_GUARD {
            let _ = child.kill();
            panic!("{what}: not reached within {HANG_GUARD:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Panics if the child has already exited (the interruption would test nothing).
fn still_running(child: &mut Child, what: &str) {
    if let Ok(Some(s)) = child.try_wait() {
        panic!("{what}: strider exited ({s}) before it was interrupted");
    }
}

fn signal(pid: u32, sig: &str) {
    let sent = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(pid.to_string())
        .status()
        .expect("kill runs");
    assert!(sent.success(), "kill -{sig} {pid}");
}

/// Sends SIGTERM and returns the exit code and stderr; panics if the child outlives the
/// guard.
fn terminate(mut child: Child, what: &str) -> (Option<i32>, String) {
    signal(child.id(), "TERM");
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if t0.elapsed() > HANG_GUARD {
            let _ = child.kill();
            panic!("{what}: still running {HANG_GUARD:?} after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    (status.code(), err)
}

/// The processes whose parent is `pid` (by `pgrep -P`), empty when there are none.
fn children_of(pid: u32) -> Vec<u32> {
    Command::new("pgrep")
        .arg("-P")
        .arg(pid.to_string())
        .output()
        .map(|o| {
            String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .filter_map(|s| s.parse().ok())
                .collect()
        })
        .unwrap_or_default()
}

fn alive(pid: u32) -> bool {
    // A zombie (exited, not yet reaped) does not count: it does nothing and holds no file.
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| s.rsplit(')').next().map(|r| r.trim_start().to_string()))
        .is_some_and(|r| !r.starts_with('Z'))
}

#[test]
fn sigterm_during_the_motion_build_ends_render_and_export() {
    let dir = common::TempDir::new("interrupt-motion");
    let scene = dir.join("long.xml");
    std::fs::write(&scene, LONG_GOAL).expect("scene");
    for (what, out) in [("render", dir.join("out")), ("export", dir.join("a.csv"))] {
        let mut child = spawn(&[
            what.as_ref(),
            scene.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        // The reach check of a million frames takes seconds: well inside it.
        std::thread::sleep(Duration::from_millis(500));
        still_running(&mut child, what);
        let (code, err) = terminate(child, what);
        assert_eq!(code, Some(130), "{what}: {err}");
        assert!(err.contains("interrupted"), "{what}: {err}");
        assert!(
            common::temporaries(&dir).is_empty(),
            "{what}: {:?}",
            common::files_in(&dir)
        );
    }
}

#[test]
fn an_interrupted_export_removes_its_temporary() {
    let dir = common::TempDir::new("interrupt-export");
    let scene = dir.join("long.xml");
    // No goal: the export starts writing at once.
    std::fs::write(
        &scene,
        r#"<scene fps="277" duration="3600"><walk velocity="1.3"/></scene>"#,
    )
    .expect("scene");
    for format in ["csv", "bvh"] {
        let out = dir.join(format!("a.{format}"));
        let mut child = spawn(&[
            "export".as_ref(),
            scene.as_os_str(),
            "--format".as_ref(),
            format.as_ref(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        // Mid-write (both stream one frame at a time): the temporary is there.
        wait_until(&mut child, format, || !common::temporaries(&dir).is_empty());
        let (code, err) = terminate(child, format);
        assert_eq!(code, Some(130), "{format}: {err}");
        // Stopped by the writer's own check of the flag (per frame), not by the grace
        // period's forced exit 0.6 s after the signal.
        assert!(
            err.contains("interrupted") && !err.contains("exiting now"),
            "{format}: {err}"
        );
        assert!(
            common::temporaries(&dir).is_empty(),
            "{format}: {:?}",
            common::files_in(&dir)
        );
        assert!(!out.exists(), "{format}: a partial export is in place");
    }
}

#[test]
fn analyze_ends_on_sigterm() {
    let dir = common::TempDir::new("interrupt-analyze");
    let scene = dir.join("long.xml");
    std::fs::write(
        &scene,
        r#"<scene fps="1000" duration="1000"><walk velocity="1.3"/></scene>"#,
    )
    .expect("scene");
    for wait in [300, 1500] {
        let mut child = spawn(&["analyze".as_ref(), scene.as_os_str()]);
        // Early (the motion build, or the first pass), then well inside the sampling
        // (the million samples take seconds a pass).
        std::thread::sleep(Duration::from_millis(wait));
        still_running(&mut child, "analyze");
        let (code, err) = terminate(child, "analyze");
        assert_eq!(code, Some(130), "{err}");
        // Stopped by its own check of the flag, not by the grace period's forced exit.
        assert!(
            err.contains("error: interrupted") && !err.contains("exiting now"),
            "after {wait} ms: {err}"
        );
    }
}

#[test]
fn an_analysis_stops_when_cancelled() {
    let scene = strider::scene::builtin();
    let animator = strider::motion::Animator::build(&scene, &Cancel::new()).expect("motion");
    let cancel = Cancel::new();
    cancel.cancel();
    let r = strider::analyze::analyze_cancellable(&scene, &animator, 1, &cancel);
    assert!(
        matches!(r, Err(strider::analyze::AnalyzeError::Interrupted)),
        "{r:?}"
    );
    let r = strider::analyze::analyze_cancellable(&scene, &animator, 1, &Cancel::new());
    assert!(r.is_ok(), "{r:?}");
}

/// ffmpeg stopped (it reads nothing; strider blocks writing to it): SIGTERM still ends
/// strider, kills ffmpeg and removes the MP4's temporary.
#[test]
fn sigterm_while_ffmpeg_is_stuck_kills_it_and_leaves_nothing() {
    let pgrep = Command::new("pgrep")
        .arg("-V")
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !common::have_program("ffmpeg") || !pgrep {
        eprintln!("skipped: needs ffmpeg and pgrep");
        return;
    }
    let dir = common::TempDir::new("interrupt-mp4");
    let scene = dir.join("long.xml");
    std::fs::write(
        &scene,
        r#"<scene fps="30" duration="600"><walk velocity="1.3"/><image width="320" height="240"/></scene>"#,
    )
    .expect("scene");
    let out = dir.join("a.mp4");
    let mut child = spawn(&[
        "render".as_ref(),
        scene.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    let pid = child.id();
    wait_until(&mut child, "ffmpeg started", || {
        !children_of(pid).is_empty() && !common::temporaries(&dir).is_empty()
    });
    let ffmpeg = children_of(pid);
    for f in &ffmpeg {
        signal(*f, "STOP");
    }
    // Long enough for the pipe to fill and strider to block writing.
    std::thread::sleep(Duration::from_millis(500));
    let (code, err) = terminate(child, "mp4");
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(
        common::temporaries(&dir).is_empty(),
        "{:?}",
        common::files_in(&dir)
    );
    assert!(!out.exists());
    for f in ffmpeg {
        assert!(!alive(f), "ffmpeg {f} outlived strider");
    }
}

/// A legal X3D figure near the importer's limits (BoxMan with 900 000 extra nodes and a
/// 30 MB coordinate list, ~50 MB): reading it takes a second or more.
fn huge_x3d(dir: &common::TempDir) -> std::path::PathBuf {
    let boxman = std::fs::read_to_string(common::repo_path("scenes/figures/BoxMan.x3d"))
        .expect("BoxMan.x3d");
    let mut extra = String::from("<Transform>");
    for _ in 0..900_000 {
        extra.push_str("<WorldInfo info='\"x\"'/>");
    }
    extra.push_str("</Transform><Shape><IndexedFaceSet coordIndex='0 1 2 -1'><Coordinate point='");
    for i in 0..1_500_000u32 {
        extra.push_str(&format!(
            "0.{:04} 1.{:04} 0.{:04} ",
            i % 9999,
            (i * 7) % 9999,
            (i * 3) % 9999
        ));
    }
    extra.push_str("'/></IndexedFaceSet></Shape></Scene>");
    let doc = boxman.replacen("</Scene>", &extra, 1);
    assert!(
        doc.len() > 40 << 20 && doc.len() < 64 << 20,
        "{}",
        doc.len()
    );
    std::fs::write(dir.join("huge.x3d"), doc).expect("x3d");
    let scene = dir.join("huge.xml");
    std::fs::write(
        &scene,
        r#"<scene duration="1"><figure src="huge.x3d"/><image width="64" height="48"/></scene>"#,
    )
    .expect("scene");
    scene
}

/// SIGTERM while a huge (legal) X3D figure is being read: every command that loads a scene
/// stops at the importer's own check of the flag (its message, not the grace period's
/// forced exit, which would say "exiting now" 0.6 s after the signal), exits 130 and
/// leaves no file behind.
#[test]
fn sigterm_during_the_x3d_import_ends_every_command() {
    let dir = common::TempDir::new("interrupt-x3d");
    let scene = huge_x3d(&dir);
    let before = common::files_in(&dir);
    let out_dir = dir.join("out");
    let csv = dir.join("a.csv");
    let plots = dir.join("plots");
    let commands: Vec<(&str, Vec<&std::ffi::OsStr>)> = vec![
        (
            "render",
            vec![
                "render".as_ref(),
                scene.as_os_str(),
                "-o".as_ref(),
                out_dir.as_os_str(),
            ],
        ),
        (
            "export",
            vec![
                "export".as_ref(),
                scene.as_os_str(),
                "-o".as_ref(),
                csv.as_os_str(),
            ],
        ),
        ("validate", vec!["validate".as_ref(), scene.as_os_str()]),
        ("info", vec!["info".as_ref(), scene.as_os_str()]),
        (
            "plot",
            vec![
                "plot".as_ref(),
                scene.as_os_str(),
                "-o".as_ref(),
                plots.as_os_str(),
            ],
        ),
    ];
    for (what, args) in commands {
        let mut child = spawn(&args);
        // Well inside the read (a second or more of parsing and node building).
        std::thread::sleep(Duration::from_millis(250));
        still_running(&mut child, what);
        let (code, err) = terminate(child, what);
        assert_eq!(code, Some(130), "{what}: {err}");
        assert!(
            err.contains("interrupted while reading the file") && !err.contains("exiting now"),
            "{what}: {err}"
        );
        assert_eq!(common::files_in(&dir), before, "{what}: files left behind");
    }
}
