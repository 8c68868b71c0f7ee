//! The `strider` binary under bad input, faults and signals: exit codes, messages that
//! say where and what (file:line:col), no frames or temporaries left behind, existing
//! output kept, SIGINT/SIGTERM for real, and byte-identical frames across thread counts.

mod common;

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{files_in, stderr, strider, TempDir};

/// Runs `strider render SCENE -o OUT ARGS…` where SCENE holds `xml` (None: built-in).
/// Returns the output, the scene's path, the output directory and the directory holding
/// both (removed when dropped).
fn render(name: &str, xml: Option<&str>, args: &[&str]) -> (Output, String, PathBuf, TempDir) {
    let dir = TempDir::new(&format!("cli-{name}"));
    let out = dir.join("out");
    let mut cmd = strider();
    cmd.arg("render");
    let mut shown = String::new();
    if let Some(x) = xml {
        let f = dir.join("scene.xml");
        std::fs::write(&f, x).unwrap();
        shown = f.display().to_string();
        cmd.arg(&f);
    }
    let o = cmd.arg("-o").arg(&out).args(args).output().unwrap();
    (o, shown, out, dir)
}

/// Asserts a refused render: exit code 1, `error: ` + every `want` (with `SCENE`
/// replaced by the scene path) on stderr, and no output directory.
fn assert_refused(name: &str, xml: Option<&str>, args: &[&str], want: &[&str]) {
    assert_refused_with(1, name, xml, args, want)
}

/// As [`assert_refused`], with exit code `code` (2 for usage errors).
fn assert_refused_with(code: i32, name: &str, xml: Option<&str>, args: &[&str], want: &[&str]) {
    let (o, file, out, _dir) = render(name, xml, args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{name}: {err}");
    assert!(err.starts_with("error: "), "{name}: {err}");
    for w in want {
        let w = w.replace("SCENE", &file);
        assert!(err.contains(&w), "{name}: want {w:?} in {err}");
    }
    // One line, no repeated causes.
    assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
    assert!(
        !out.exists(),
        "{name}: output directory made: {:?}",
        files_in(&out)
    );
}

#[test]
fn scene_errors_say_where_and_what() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "syntax",
            "<scene>\n  <walk velocity=\"1.3\"\n</scene>\n",
            &["SCENE:3:8: XML syntax error in <walk>: an attribute name must be followed by `=`"],
        ),
        (
            "unknown-element",
            "<scene>\n  <wlak velocity=\"1.3\"/>\n</scene>\n",
            &["SCENE:2:3: unknown element <wlak>", "did you mean `walk`?"],
        ),
        (
            "unknown-attribute",
            "<scene>\n  <walk velocty=\"1.3\"/>\n</scene>\n",
            &["SCENE:2:9: unknown attribute `velocty`", "did you mean `velocity`?"],
        ),
        (
            "unit-in-number",
            "<scene>\n  <walk velocity=\"1.3m/s\"/>\n</scene>\n",
            &["SCENE:2:9: `velocity` = `1.3m/s` is not a number", "m/s"],
        ),
        (
            "out-of-range",
            "<scene>\n  <walk velocity=\"9\"/>\n</scene>\n",
            &["SCENE:2:9: `velocity` = 9 is out of range; valid: 0.1 to 5 m/s"],
        ),
        (
            "out-of-range-fps",
            "<scene fps=\"0\"/>\n",
            &["SCENE:1:8: `fps` = 0 is out of range; valid: 1 to 1000 frames/s"],
        ),
        (
            "contradictory-walk",
            "<scene>\n\n  <walk velocity=\"1.3\" step-length=\"0.5\" step-frequency=\"100\"/>\n</scene>\n",
            &["SCENE:3:3: <walk>: walk parameters contradict each other", "velocity = 1.3 m/s"],
        ),
        (
            "too-fast-steps",
            "<scene>\n  <walk step-frequency=\"250\"/>\n</scene>\n",
            &["SCENE:2:3: <walk>:", "182"],
        ),
        (
            "bad-colour",
            "<scene>\n  <image background=\"red\"/>\n</scene>\n",
            &["SCENE:2:10: `background` = `red` is not a colour; valid: #rrggbb"],
        ),
        (
            "frames-1e9",
            "<scene fps=\"1000\" duration=\"3600\"/>\n",
            &["SCENE:1:1: duration × fps = 3600000 frames; valid: 1 to 1000000 frames"],
        ),
        (
            "image-too-big",
            "<scene>\n  <image width=\"1000000\" height=\"1000000\"/>\n</scene>\n",
            &["SCENE:2:10: `width` = 1000000 is out of range; valid: 1 to 8192 pixels"],
        ),
        ("empty-file", "", &["SCENE:1:1: empty document"]),
        (
            "start-at-without-standing",
            "<scene>\n  <walk start-at=\"1\"/>\n</scene>\n",
            &["SCENE:2:9: `start-at` needs start=\"standing\""],
        ),
        (
            "unknown-start",
            "<scene>\n  <walk start=\"running\"/>\n</scene>\n",
            &["SCENE:2:9: `start` = `running`", "steady", "standing"],
        ),
        (
            "stop-before-start-is-done",
            "<scene>\n  <walk start=\"standing\" start-at=\"1\" stop-at=\"1.5\"/>\n</scene>\n",
            &[
                "SCENE:2:3: <walk>: stop-at = 1.5 s is too early",
                "start-at = 1 s",
                "valid: stop-at > 2.",
            ],
        ),
        (
            "stop-out-of-range",
            "<scene>\n  <walk stop-at=\"-2\"/>\n</scene>\n",
            &["SCENE:2:9: `stop-at` = -2 is out of range; valid: 0 to 3600 s"],
        ),
    ];
    for (name, xml, want) in cases {
        assert_refused(name, Some(xml), &["--frames", "0..1"], want);
    }
}

#[test]
fn figure_errors_say_where_and_what() {
    let dir = TempDir::new("cli-figures");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let legless = write(
        "legless.xml",
        "<figure>\n <joint name=\"HumanoidRoot\" center=\"0 1 0\">\n  <joint name=\"l_hip\" center=\"0.1 0.9 0\"/>\n </joint>\n</figure>\n",
    );
    let dup = write(
        "dup.xml",
        "<figure>\n <joint name=\"HumanoidRoot\" center=\"0 1 0\">\n  <joint name=\"l_hip\" center=\"0.1 0.9 0\"/>\n  <joint name=\"l_hip\" center=\"0.1 0.8 0\"/>\n </joint>\n</figure>\n",
    );
    let unknown = write(
        "unknown.xml",
        "<figure>\n <joint name=\"HumanoidRoot\" center=\"0 1 0\">\n  <joint name=\"l_hipp\" center=\"0.1 0.9 0\"/>\n </joint>\n</figure>\n",
    );
    let scene = |src: &str, walk: bool| {
        format!(
            "<scene>\n  <figure src=\"{src}\"/>\n{}</scene>\n",
            if walk { "  <walk/>\n" } else { "" }
        )
    };
    let missing = dir.join("missing.xml").display().to_string();
    let cases: Vec<(&str, String, Vec<String>)> = vec![
        (
            "figure-lacks-chains",
            scene(&legless, true),
            vec![
                "SCENE:3:3: <walk>: the figure cannot walk: it lacks l_knee, l_ankle, r_hip".into(),
                "site l_heel".into(),
            ],
        ),
        (
            "duplicate-joint",
            scene(&dup, false),
            vec![format!(
                "SCENE:2:3: figure: {dup}:4:3: joint `l_hip` appears twice in the figure (first declared at {dup}:3:3)"
            )],
        ),
        (
            "unknown-joint",
            scene(&unknown, false),
            vec![
                format!("{unknown}:3:10: unknown joint name `l_hipp`"),
                "did you mean `l_hip`?".into(),
            ],
        ),
        (
            "missing-figure-file",
            scene(&missing, false),
            vec![format!("SCENE:2:3: figure: {missing}: cannot read: No such file")],
        ),
        (
            "figure-is-a-directory",
            scene(&dir.display().to_string(), false),
            vec![format!("figure: {}: is a directory, expected a file", dir.display())],
        ),
        (
            "figure-is-a-device",
            scene("/dev/zero", false),
            vec!["figure: /dev/zero: is not a regular file".into()],
        ),
    ];
    // The figures live in their own directory: allowed explicitly (a scene's figure must
    // otherwise be inside the scene's directory tree).
    let fig_dir = dir.display().to_string();
    for (name, xml, want) in &cases {
        let want: Vec<&str> = want.iter().map(String::as_str).collect();
        let args = [
            "--frames",
            "0..1",
            "--figure-dir",
            fig_dir.as_str(),
            "--figure-dir",
            "/dev",
        ];
        assert_refused(name, Some(xml), &args, &want);
    }
}

#[test]
fn file_errors_name_the_path() {
    let dir = TempDir::new("cli-files");
    let missing = dir.join("nope.xml");
    let o = strider()
        .args(["render"])
        .arg(&missing)
        .arg("-o")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains(&format!("{}: cannot read: No such file", missing.display())),
        "{e}"
    );
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
    let o = strider()
        .args(["render"])
        .arg(&dir)
        .arg("-o")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("is a directory, expected a file"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("out").exists());
}

#[test]
fn unwritable_output_is_an_error_naming_it() {
    let dir = TempDir::new("cli-unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "keep me").unwrap();
    // The output is an existing file.
    let o = strider()
        .args(["render", "--frames", "0..1", "-o"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(&format!(
            "{} is a file, but a directory is expected",
            file.display()
        )),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
    // The output lies under a file: it cannot be created (as root too).
    let under = file.join("out");
    let o = strider()
        .args(["render", "--frames", "0..1", "-o"])
        .arg(&under)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(&format!(
            "{} is a file, but a directory is expected",
            file.display()
        )),
        "{}",
        stderr(&o)
    );
}

#[test]
fn frames_and_size_are_validated_before_work() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["--frames", "0..1000000000"],
            "the range ends past the last frame; the scene has frames 0..300",
        ),
        (
            &["--frames", "299..301"],
            "the range ends past the last frame; the scene has frames 0..300",
        ),
        (&["--frames", "5..5"], "the range is empty or reversed"),
        (&["--frames", "9..3"], "the range is empty or reversed"),
        (&["--frames", "300.."], "frame 300 is past the last frame"),
        (&["--frames", ".."], "give at least one end"),
        (&["--frames", "-3..4"], "start `-3` is not a whole number"),
        (&["--frames", "1-4"], "expected N (one frame), A..B"),
        (
            &["--frames", "99999999999999999999999..1"],
            "is not a whole number",
        ),
        (&["--size", "1000000x1000000"], "from 1 to 8192"),
        (
            &["--size", "8192x8192"],
            "exceeds the limit of 37748736 pixels per frame",
        ),
        (&["--size", "640x"], "`` is not a whole number of pixels"),
        (
            &["--size", "0x480"],
            "`0` is not a whole number of pixels from 1 to 8192",
        ),
        (&["--size", "640"], "expected WxH"),
        (
            &["--size=-640x480"],
            "`-640` is not a whole number of pixels",
        ),
    ];
    for (args, want) in cases {
        let t0 = Instant::now();
        // Usage errors exit 2.
        assert_refused_with(2, &format!("args{}", args.join("_")), None, args, &[want]);
        assert!(t0.elapsed() < Duration::from_secs(5), "{args:?}: slow");
    }
}

#[test]
fn existing_output_is_kept() {
    let dir = TempDir::new("cli-keep");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = strider()
        .args(["render", "--frames", "0..2", "--size", "64x48", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_in(&out),
        ["frame_0000.png", "frame_0001.png", "notes.txt"]
    );
    // A refused run leaves the directory as it was.
    let o = strider()
        .args(["render", "--frames", "0..400", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        files_in(&out),
        ["frame_0000.png", "frame_0001.png", "notes.txt"]
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
}

/// Starts a long render, waits for its first frame, sends `signal` ~300 ms later and
/// checks: non-zero exit, no temporaries, every PNG complete, existing files kept.
fn interrupt(signal: &str) {
    let dir = TempDir::new(&format!("cli-signal-{signal}"));
    let scene = dir.join("long.xml");
    std::fs::write(
        &scene,
        "<scene fps=\"30\" duration=\"600\">\n  <walk velocity=\"1.3\"/>\n  <image width=\"1280\" height=\"720\"/>\n</scene>\n",
    )
    .unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let mut child = strider()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !files_in(&out).iter().any(|f| f.ends_with(".png")) {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no frame after 60 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    let sent = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(sent.success());
    let t1 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t1.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("strider did not stop within 20 s of SIG{signal}");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(!status.success(), "exit {status:?}: {err}");
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let files = files_in(&out);
    assert!(
        !files
            .iter()
            .any(|f| f.ends_with(".tmp") || f.starts_with('.')),
        "temporaries left: {files:?}"
    );
    assert!(files.contains(&"notes.txt".to_string()), "{files:?}");
    let pngs: Vec<&String> = files.iter().filter(|f| f.ends_with(".png")).collect();
    assert!(
        !pngs.is_empty() && pngs.len() < 18_000,
        "{} frames",
        pngs.len()
    );
    for f in pngs {
        let img = image::open(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!((img.width(), img.height()), (1280, 720), "{f}");
    }
}

#[test]
fn sigterm_stops_cleanly() {
    interrupt("TERM");
}

#[test]
fn sigint_stops_cleanly() {
    interrupt("INT");
}

#[test]
fn frames_are_identical_across_runs_and_thread_counts() {
    let dir = TempDir::new("cli-determinism");
    let run = |name: &str, threads: &str| -> Vec<Vec<u8>> {
        let out = dir.join(name);
        let o = strider()
            .env("RAYON_NUM_THREADS", threads)
            .args(["render", "--frames", "120..126", "-o"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let files = files_in(&out);
        assert_eq!(files.len(), 6, "{files:?}");
        files
            .iter()
            .map(|f| std::fs::read(out.join(f)).unwrap())
            .collect()
    };
    let one = run("one", "1");
    let two = run("two", "2");
    let again = run("two-again", "2");
    assert!(one == two, "frames differ between 1 and 2 threads");
    assert!(two == again, "frames differ between two runs");
}

/// The same clip encodes to the same bytes on every run and any thread count, in every
/// format strider writes (MP4 where ffmpeg is installed: `.ci/run` installs it, so CI
/// checks it).
#[test]
fn clips_are_byte_identical_across_runs_and_thread_counts() {
    let dir = TempDir::new("cli-clip-determinism");
    let have_ffmpeg = common::have_program("ffmpeg");
    let mut formats = vec!["apng", "gif"];
    if have_ffmpeg {
        formats.push("mp4");
    } else {
        eprintln!("mp4 part skipped: ffmpeg not installed");
    }
    for ext in formats {
        let run = |name: &str, threads: &str| -> Vec<u8> {
            let out = dir.join(format!("{name}.{ext}"));
            let o = strider()
                .env("RAYON_NUM_THREADS", threads)
                .args(["render", "--frames", "30..54", "--size", "160x120", "-o"])
                .arg(&out)
                .output()
                .unwrap();
            assert!(o.status.success(), "{ext}: {}", stderr(&o));
            std::fs::read(&out).unwrap()
        };
        let one = run("one", "1");
        let two = run("two", "2");
        let again = run("two-again", "2");
        assert!(!one.is_empty());
        assert!(one == two, "{ext} differs between 1 and 2 threads");
        assert!(two == again, "{ext} differs between two runs");
    }
}
