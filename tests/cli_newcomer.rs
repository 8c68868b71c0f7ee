//! The newcomer's issue (#19) through the binary: `--stats`/`--stats-file` and outputs that
//! may not be inputs, exit codes, stills and `--frames` forms, `strider info`, stale frames
//! and `--clean`, MP4 for the web (faststart, BT.709, `--quality`), `--loop`, and seamless
//! `--cycles` loops (also through the library: the pose one past the last frame is frame
//! 0's moved forward by N strides).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use strider::motion::{Animator, FrameState};
use strider::pipeline::{FrameSource, Timing};

fn tmp_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli_newcomer")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn strider() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_strider"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(args: &[&str]) -> Output {
    strider().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().to_string())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn have(program: &str) -> bool {
    Command::new(program)
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The JSON line of `--stats` on stderr.
fn stats_line(o: &Output) -> String {
    stderr(o)
        .lines()
        .find(|l| l.starts_with("{\"frames\""))
        .unwrap_or_else(|| panic!("no stats line in {}", stderr(o)))
        .to_string()
}

fn json_u64(json: &str, key: &str) -> u64 {
    let at = json.find(&format!("\"{key}\":")).expect(key) + key.len() + 3;
    json[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect::<String>()
        .parse()
        .unwrap()
}

#[test]
fn stats_takes_no_value_and_never_swallows_the_scene() {
    let d = tmp_dir("stats");
    let scene = d.join("top.xml");
    std::fs::copy("scenes/top.xml", &scene).unwrap();
    let before = std::fs::read(&scene).unwrap();
    let out = d.join("out");
    let o = run(&[
        "render",
        "-o",
        s(&out),
        "--frames",
        "0..2",
        "--size",
        "64x48",
        "--stats",
        s(&scene),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&scene).unwrap(),
        before,
        "the scene was overwritten"
    );
    let line = stats_line(&o);
    assert_eq!(json_u64(&line, "frames"), 2);
    // The bytes are the files on disk.
    let on_disk: u64 = ["frame_0000.png", "frame_0001.png"]
        .iter()
        .map(|f| std::fs::metadata(out.join(f)).unwrap().len())
        .sum();
    assert_eq!(json_u64(&line, "bytes"), on_disk, "{line}");
    // --stats-file FILE writes the line there.
    let file = d.join("stats.json");
    let o = run(&[
        "render",
        "-o",
        s(&out),
        "--frames",
        "0..2",
        "--size",
        "64x48",
        "--stats-file",
        s(&file),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&file).unwrap();
    assert_eq!(text.lines().count(), 1);
    assert!(text.starts_with("{\"frames\":2"), "{text}");
}

#[test]
fn no_output_may_be_an_input_or_another_output() {
    let d = tmp_dir("inputs");
    std::fs::create_dir_all(d.join("figures")).unwrap();
    std::fs::copy("scenes/figures/BoxMan.x3d", d.join("figures/BoxMan.x3d")).unwrap();
    let scene = d.join("scene.xml");
    std::fs::write(
        &scene,
        "<scene fps=\"30\" duration=\"2\">\n  <figure src=\"figures/BoxMan.x3d\"/>\n  <walk/>\n</scene>\n",
    )
    .unwrap();
    let figure = d.join("figures/BoxMan.x3d");
    let keep = |p: &Path| std::fs::read(p).unwrap();
    let (scene0, figure0) = (keep(&scene), keep(&figure));
    let sub = d.join("figures/../scene.xml");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["-o", s(&scene), "--format", "gif"],
            "that is the scene file",
        ),
        (
            vec!["-o", s(&sub), "--format", "gif"],
            "that is the scene file",
        ),
        (
            vec!["-o", "x.gif", "--stats-file", s(&scene)],
            "--stats-file",
        ),
        (
            vec!["-o", "x.gif", "--stats-file", s(&figure)],
            "the figure file",
        ),
        (
            vec!["-o", s(&figure), "--format", "apng"],
            "the figure file",
        ),
    ];
    for (args, want) in cases {
        let mut all = vec!["render", s(&scene), "--frames", "0..2"];
        all.extend(args.iter().copied());
        let o = strider().current_dir(&d).args(&all).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(want),
            "{args:?}: {err}"
        );
        assert!(err.contains("input of the run"), "{err}");
    }
    let o = strider()
        .current_dir(&d)
        .args([
            "render",
            s(&scene),
            "--frames",
            "0..2",
            "-o",
            "same.gif",
            "--stats-file",
            "same.gif",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the same path as -o"), "{}", stderr(&o));
    assert_eq!(keep(&scene), scene0);
    assert_eq!(keep(&figure), figure0);
    assert!(!d.join("same.gif").exists() && !d.join("x.gif").exists());
    // Export too.
    let o = run(&["export", s(&scene), "-o", s(&scene)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(keep(&scene), scene0);
}

#[test]
fn usage_errors_exit_2_and_help_lists_the_codes() {
    let d = tmp_dir("usage");
    let out = d.join("out");
    for args in [
        &["--frames", "5..x"][..],
        &["--frames", "5..400"],
        &["--size", "10"],
        &["--format", "jpg"],
        &["--sheet-frames", "0", "--format", "sheet"],
        &["--quality", "99"],
        &["--loop", "-1"],
        &["--cycles", "0"],
        &["--no-such-flag"],
        &["--clean", "--format", "gif"],
    ] {
        let o = strider()
            .args(["render", "-o", s(&out)])
            .args(args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("error"), "{args:?}: {}", stderr(&o));
    }
    assert!(!out.exists());
    // --format lists its values.
    let o = run(&["render", "-o", s(&out), "--format", "jpg"]);
    assert!(
        stderr(&o).contains("png, apng, gif, mp4, sheet"),
        "{}",
        stderr(&o)
    );
    // A scene error is a failure (1), not a usage error.
    let bad = d.join("bad.xml");
    std::fs::write(&bad, "<scene fps=\"0\"/>").unwrap();
    let o = run(&["render", s(&bad), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    for help in [&["--help"][..], &["render", "--help"]] {
        let o = run(help);
        assert_eq!(o.status.code(), Some(0));
        let text = stdout(&o);
        for w in [
            "Exit codes:",
            "0    done",
            "1    the run failed",
            "2    usage error",
            "130  interrupted",
        ] {
            assert!(text.contains(w), "{help:?}: {w} missing in {text}");
        }
    }
}

#[test]
fn a_png_output_with_one_frame_is_a_still() {
    let d = tmp_dir("still");
    let still = d.join("frame.png");
    let o = run(&[
        "render",
        "-o",
        s(&still),
        "--frames",
        "100",
        "--size",
        "160x120",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let seq = d.join("seq");
    let o = run(&[
        "render",
        "-o",
        s(&seq),
        "--frames",
        "100..101",
        "--size",
        "160x120",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&still).unwrap(),
        std::fs::read(seq.join("frame_0100.png")).unwrap(),
        "the still is the sequence's frame 100"
    );
    assert_eq!(files_in(&d), ["frame.png", "seq"]);
    // More than one frame into a .png: a usage error naming the options.
    let many = d.join("many.png");
    let o = run(&["render", "-o", s(&many), "--frames", "10.."]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    for w in [
        "290 frames",
        "--frames N",
        "--format sheet",
        "--format apng",
    ] {
        assert!(err.contains(w), "{w} missing in {err}");
    }
    assert!(!many.exists());
    // `..B` and `A..` forms.
    let o = run(&[
        "render",
        "-o",
        s(&d.join("a")),
        "--frames",
        "298..",
        "--size",
        "32x24",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(files_in(&d.join("a")), ["frame_0298.png", "frame_0299.png"]);
    let o = run(&[
        "render",
        "-o",
        s(&d.join("b")),
        "--frames",
        "..2",
        "--size",
        "32x24",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(files_in(&d.join("b")), ["frame_0000.png", "frame_0001.png"]);
}

#[test]
fn info_reports_what_a_ci_matrix_needs() {
    let o = run(&["info"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for w in [
        "300 at 30 fps",
        "640×480",
        "20 joints",
        "1.300 m/s",
        "gait cycle",
        "steady",
    ] {
        assert!(text.contains(w), "{w} missing in {text}");
    }
    let o = run(&["info", "scenes/walk_start_stop.xml", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = stdout(&o);
    assert_eq!(json.lines().count(), 1);
    for w in [
        "\"frames\":420",
        "\"fps\":30",
        "\"duration_s\":14",
        "\"width\":480",
        "\"height\":270",
        "\"figure\":{\"source\":\"built-in\",\"joints\":20",
        "\"velocity_m_s\":1.3",
        "\"cycle_s\":1.136797",
        "\"start_at_s\":0.5",
        "\"stop_at_s\":10",
        "\"steady\":{\"from_s\":",
    ] {
        assert!(json.contains(w), "{w} missing in {json}");
    }
    let o = run(&["info", "no/such.xml"]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn stale_frames_are_reported_and_clean_removes_only_frame_files() {
    let d = tmp_dir("stale");
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // Files of a longer clip, another naming and someone's notes.
    for f in [
        "frame_0400.png",
        "frame_0301.png",
        "frame_00001.png",
        "frame_0002.png",
    ] {
        std::fs::write(out.join(f), b"old").unwrap();
    }
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("frame_0005.png.bak"), "mine").unwrap();
    let o = run(&[
        "render",
        "-o",
        s(&out),
        "--frames",
        "0..2",
        "--size",
        "32x24",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: ") && err.contains("holds 3 frame file(s)"),
        "{err}"
    );
    assert!(err.contains("frame_00001.png"), "first one named: {err}");
    // Frames of other shards of the same clip are not stale.
    let o = run(&[
        "render",
        "-o",
        s(&out),
        "--frames",
        "3..4",
        "--size",
        "32x24",
    ]);
    assert!(
        stderr(&o).contains("holds 3 frame file(s)"),
        "{}",
        stderr(&o)
    );
    // Another image size is.
    let o = run(&[
        "render",
        "-o",
        s(&out),
        "--frames",
        "3..4",
        "--size",
        "64x48",
    ]);
    assert!(
        stderr(&o).contains("holds 5 frame file(s)"),
        "{}",
        stderr(&o)
    );
    let o = run(&[
        "render",
        "-o",
        s(&out),
        "--frames",
        "1..3",
        "--size",
        "32x24",
        "--clean",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    assert_eq!(
        files_in(&out),
        [
            "frame_0001.png",
            "frame_0002.png",
            "frame_0005.png.bak",
            "notes.txt"
        ]
    );
    assert_ne!(std::fs::read(out.join("frame_0002.png")).unwrap(), b"old");
}

/// The top-level MP4 boxes: (type, offset).
fn boxes(mp4: &[u8]) -> Vec<(String, usize)> {
    let mut v = Vec::new();
    let mut at = 0usize;
    while at + 8 <= mp4.len() {
        let size32 = u32::from_be_bytes(mp4[at..at + 4].try_into().unwrap()) as usize;
        let kind = String::from_utf8_lossy(&mp4[at + 4..at + 8]).to_string();
        let size = match size32 {
            1 => u64::from_be_bytes(mp4[at + 8..at + 16].try_into().unwrap()) as usize,
            0 => mp4.len() - at,
            n => n,
        };
        v.push((kind, at));
        if size < 8 {
            break;
        }
        at += size;
    }
    v
}

#[test]
fn mp4_is_ready_for_the_web() {
    if !have("ffmpeg") {
        eprintln!("skipped: ffmpeg not installed (CI installs it)");
        return;
    }
    let d = tmp_dir("mp4");
    let clip = d.join("clip.mp4");
    let o = run(&[
        "render",
        "-o",
        s(&clip),
        "--frames",
        "0..12",
        "--size",
        "160x120",
        "--stats",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&clip).unwrap();
    let b = boxes(&bytes);
    let pos = |k: &str| b.iter().find(|(t, _)| t == k).map(|(_, p)| *p);
    let (moov, mdat) = (pos("moov").expect("moov"), pos("mdat").expect("mdat"));
    assert!(
        moov < mdat,
        "faststart: moov at {moov} must precede mdat at {mdat}: {b:?}"
    );
    // --stats bytes: the file on disk, not the raw frames piped to ffmpeg.
    assert_eq!(json_u64(&stats_line(&o), "bytes"), bytes.len() as u64);
    if have("ffprobe") {
        let p = Command::new("ffprobe")
            .args(["-v", "error", "-select_streams", "v:0", "-show_entries"])
            .arg("stream=color_space,color_transfer,color_primaries,pix_fmt")
            .args(["-of", "default=noprint_wrappers=1"])
            .arg(&clip)
            .output()
            .unwrap();
        let text = stdout(&p);
        for w in [
            "color_space=bt709",
            "color_transfer=bt709",
            "color_primaries=bt709",
            "pix_fmt=yuv420p",
        ] {
            assert!(text.contains(w), "{w} missing in {text}");
        }
    } else {
        eprintln!("skipped the colour check: ffprobe not installed");
    }
    // --quality: a lower CRF, a larger file.
    let best = d.join("best.mp4");
    let o = run(&[
        "render",
        "-o",
        s(&best),
        "--frames",
        "0..12",
        "--size",
        "160x120",
        "--quality",
        "0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(&best).unwrap().len() > bytes.len() as u64);
}

#[test]
fn loop_sets_the_gif_and_apng_play_count() {
    let d = tmp_dir("loop");
    let render = |name: &str, extra: &[&str]| -> Vec<u8> {
        let p = d.join(name);
        let o = strider()
            .args(["render", "-o", s(&p), "--frames", "0..3", "--size", "32x24"])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(&p).unwrap()
    };
    let netscape = |gif: &[u8]| -> Option<u16> {
        let at = gif.windows(11).position(|w| w == b"NETSCAPE2.0")?;
        Some(u16::from_le_bytes([gif[at + 13], gif[at + 14]]))
    };
    assert_eq!(netscape(&render("forever.gif", &[])), Some(0));
    assert_eq!(netscape(&render("forever0.gif", &["--loop", "0"])), Some(0));
    assert_eq!(netscape(&render("once.gif", &["--loop", "1"])), None);
    assert_eq!(netscape(&render("thrice.gif", &["--loop", "3"])), Some(2));
    let plays = |apng: &[u8]| -> u32 {
        let at = apng.windows(4).position(|w| w == b"acTL").unwrap();
        u32::from_be_bytes(apng[at + 8..at + 12].try_into().unwrap())
    };
    assert_eq!(plays(&render("forever.apng", &[])), 0);
    assert_eq!(plays(&render("twice.apng", &["--loop", "2"])), 2);
}

#[test]
fn cycles_make_a_seamless_loop() {
    for (scene, n) in [
        (strider::scene::builtin(), 1u32),
        (strider::scene::builtin(), 2),
        (
            strider::scene::load(Path::new("scenes/walk_start_stop.xml")).unwrap(),
            2,
        ),
    ] {
        let animator = Animator::new(&scene).unwrap();
        let timing = Timing::cycles(&scene, &animator, n).unwrap();
        let Timing::Cycles {
            t0, span, count, ..
        } = timing
        else {
            panic!("{timing:?}");
        };
        let plan = animator.plan().unwrap();
        let g = *plan.params();
        assert!((span - f64::from(n) * g.t_cycle).abs() < 1e-12);
        let (a, b) = plan.steady_span();
        assert!(t0 >= a && t0 + span <= b, "{t0} {span} {a} {b}");
        assert_eq!(count, (span * scene.fps).round() as usize);
        let source = FrameSource::from_parts(&scene, animator, 0..count, timing);
        assert_eq!(source.frame_count(), count);
        let sk = &scene.skeleton;
        let (mut first, mut past) = (FrameState::new(sk), FrameState::new(sk));
        source.sample(0, &mut first);
        source.sample(count, &mut past);
        assert!((first.t - t0).abs() < 1e-12 && (past.t - (t0 + span)).abs() < 1e-9);
        let shift = past.world.pos[0] - first.world.pos[0];
        let strides = f64::from(n) * g.velocity * g.t_cycle;
        assert!(
            (shift.length() - strides).abs() < 1e-9 && shift.y.abs() < 1e-9,
            "{shift} vs {strides}"
        );
        for (j, (p, q)) in first.world.pos.iter().zip(&past.world.pos).enumerate() {
            assert!(
                (*q - (*p + shift)).length() < 1e-9,
                "joint {j}: {p} + {shift} vs {q}"
            );
        }
        for (j, (p, q)) in first.world.rot.iter().zip(&past.world.rot).enumerate() {
            assert!(p.dot(*q).abs() > 1.0 - 1e-12, "joint {j}: {p} vs {q}");
        }
    }
    // A scene that does not walk, or too little steady walking: clear errors.
    let scene = strider::scene::load(Path::new("scenes/walk_start_stop.xml")).unwrap();
    let animator = Animator::new(&scene).unwrap();
    let e = Timing::cycles(&scene, &animator, 50)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--cycles 50 needs") && e.contains("steady stretch"),
        "{e}"
    );
}

#[test]
fn render_cycles_through_the_binary() {
    let d = tmp_dir("cycles");
    let gif = d.join("loop.gif");
    let o = run(&[
        "render",
        "-o",
        s(&gif),
        "--cycles",
        "1",
        "--size",
        "64x48",
        "--stats",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // One cycle of the default walk (1.1368 s at 30 fps): 34 frames.
    assert_eq!(json_u64(&stats_line(&o), "frames"), 34);
    // Two cycles: 68 frames, 0..68.
    let seq = d.join("seq");
    let o = run(&[
        "render",
        "-o",
        s(&seq),
        "--cycles",
        "2",
        "--frames",
        "66..",
        "--size",
        "32x24",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(files_in(&seq), ["frame_0066.png", "frame_0067.png"]);
    let o = run(&[
        "render",
        "-o",
        s(&seq),
        "--cycles",
        "2",
        "--frames",
        "68",
        "--size",
        "32x24",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = run(&[
        "render",
        "scenes/walk_start_stop.xml",
        "-o",
        s(&seq),
        "--cycles",
        "9",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("steady stretch"), "{}", stderr(&o));
}
