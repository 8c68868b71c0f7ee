//! Hostile and malformed input: every document is refused (or, for a BOM and CRLF line
//! endings, accepted) with a message naming the problem, in bounded time, both through
//! the library (`scene::parse`, `figure::parse_bytes`) and through the `strider` binary
//! (non-zero exit, the message on stderr, no output directory made).
//!
//! Also runs the fuzz regression inputs in `tests/data/fuzz-regressions/<target>/` through
//! the fuzz targets' own bodies, `fuzz/src/lib.rs`, included here by path.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{strider, TempDir};
use strider::{figure, scene};

/// The fuzz targets' bodies (the fuzz crate's library), compiled into this test.
#[path = "../fuzz/src/lib.rs"]
mod fuzz_bodies;

/// Generous: each case takes milliseconds; a quadratic or exponential path takes minutes.
const TIME_LIMIT: Duration = Duration::from_secs(5);

/// A deterministic pseudo-random byte string (xorshift).
fn random_bytes(n: usize, mut seed: u64) -> Vec<u8> {
    (0..n)
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 24) as u8
        })
        .collect()
}

/// (name, document, text the error must contain; `None` = must be accepted).
fn cases() -> Vec<(&'static str, Vec<u8>, Option<&'static str>)> {
    let laughs = {
        let mut d =
            String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE scene [\n <!ENTITY lol \"lol\">\n");
        for i in 1..10 {
            let prev = if i == 1 {
                "lol".to_string()
            } else {
                format!("lol{}", i - 1)
            };
            d.push_str(&format!(
                " <!ENTITY lol{i} \"{}\">\n",
                format!("&{prev};").repeat(10)
            ));
        }
        d.push_str("]>\n<scene fps=\"&lol9;\"/>\n");
        d.into_bytes()
    };
    let deep = {
        let n = 100_000;
        let mut d = "<scene>".to_string();
        d.push_str(&"<figure>".repeat(n));
        d.push_str(&"</figure>".repeat(n));
        d.push_str("</scene>");
        d.into_bytes()
    };
    let big_attr = {
        let mut d = b"<scene><image background=\"".to_vec();
        d.extend(std::iter::repeat_n(b'a', 3 << 20));
        d.extend_from_slice(b"\"/></scene>");
        d
    };
    let big_file = {
        let mut d = b"<scene>".to_vec();
        d.extend(std::iter::repeat_n(b' ', 20 << 20));
        d.extend_from_slice(b"</scene>");
        d
    };
    // 150 000 elements on one line: position lookups must not be O(length) each.
    let long_line = {
        let mut d = "<scene>".to_string();
        for _ in 0..150_000 {
            d.push_str("<!-- c --><x/>");
        }
        d.push_str("</scene>");
        d.into_bytes()
    };
    let many_attrs = {
        let mut d = "<scene".to_string();
        for i in 0..100_000 {
            d.push_str(&format!(" a{i}=\"1\""));
        }
        d.push_str("/>");
        d.into_bytes()
    };
    let long_name = format!("<scene><{}/></scene>", "w".repeat(1 << 20)).into_bytes();
    let mut random = random_bytes(64 << 10, 0x5eed);
    random[0] = b'<';
    vec![
        ("billion-laughs", laughs, Some("DOCTYPE")),
        (
            "external-entity",
            b"<?xml version=\"1.0\"?>\n<!DOCTYPE scene [<!ENTITY x SYSTEM \"file:///etc/passwd\">]>\n<scene fps=\"&x;\"/>\n".to_vec(),
            Some("DOCTYPE"),
        ),
        (
            "external-dtd-reference",
            b"<!DOCTYPE scene SYSTEM \"file:///etc/passwd\">\n<scene fps=\"&x;\"/>\n".to_vec(),
            Some(":2:8: attribute `fps`"),
        ),
        ("deep-nesting", deep, Some("nested deeper than 256 levels")),
        ("megabyte-attribute", big_attr, Some("the limit is 1048576 bytes")),
        ("file-too-large", big_file, Some("the limit is 16777216 bytes")),
        ("long-line", long_line, Some("unknown element <x>")),
        ("many-attributes", many_attrs, Some("more than 64 attributes")),
        ("long-name", long_name, Some("element name longer than 256 bytes")),
        (
            "invalid-utf8",
            b"<scene>\n  <walk velocity=\"1\xff\"/>\n</scene>".to_vec(),
            Some(":2:20: invalid UTF-8"),
        ),
        ("random-bytes", random, Some("fuzz.xml:")),
        (
            "nan",
            b"<scene>\n  <walk velocity=\"NaN\"/>\n</scene>".to_vec(),
            Some(":2:9: `velocity` = `NaN` is not a finite number"),
        ),
        (
            "inf",
            b"<scene duration=\"inf\"/>".to_vec(),
            Some(":1:8: `duration` = `inf` is not a finite number"),
        ),
        (
            "1e308-coordinate",
            b"<scene>\n  <camera target=\"1e308 0 0\"/>\n</scene>".to_vec(),
            Some(":2:11: `target` = `1e308 0 0` is out of range; valid: each coordinate -100000 to 100000 m"),
        ),
        (
            "1e308-velocity",
            b"<scene><walk velocity=\"1e308\"/></scene>".to_vec(),
            Some("`velocity` = 1e308 is out of range; valid: 0.1 to 5 m/s"),
        ),
        (
            "1e9-frames",
            b"<scene fps=\"1000\" duration=\"3600\"/>".to_vec(),
            Some("duration × fps = 3600000 frames; valid: 1 to 1000000 frames"),
        ),
        ("empty", Vec::new(), Some("empty document")),
        ("whitespace-only", b"  \n\n ".to_vec(), Some("empty document")),
        ("two-roots", b"<scene/>\n<scene/>".to_vec(), Some(":2:1: a second root element")),
        ("unclosed", b"<scene>\n  <walk>".to_vec(), Some("never closed")),
        (
            "text-outside-root",
            b"<scene/> trailing".to_vec(),
            Some("text outside the root element"),
        ),
        (
            "bom-crlf-positions",
            b"\xEF\xBB\xBF<scene>\r\n  <walk velocty=\"1.3\"/>\r\n</scene>\r\n".to_vec(),
            Some("fuzz.xml:2:9: unknown attribute `velocty`"),
        ),
        (
            "bom-crlf-valid",
            b"\xEF\xBB\xBF<?xml version=\"1.0\" encoding=\"UTF-8\"?>\r\n<scene duration=\"0.1\">\r\n  <walk velocity=\"1.3\"/>\r\n</scene>\r\n"
                .to_vec(),
            None,
        ),
    ]
}

#[test]
fn hostile_documents_are_refused_by_the_library_in_bounded_time() {
    for (name, doc, want) in cases() {
        let t0 = Instant::now();
        let result = scene::parse(&doc, Path::new("fuzz.xml"), Path::new("."));
        let took = t0.elapsed();
        assert!(took < TIME_LIMIT, "{name}: took {took:?}");
        match (result, want) {
            (Ok(_), None) => {}
            (Ok(_), Some(w)) => panic!("{name}: accepted; expected an error containing {w:?}"),
            (Err(e), None) => panic!("{name}: refused: {e}"),
            (Err(e), Some(w)) => {
                let msg = e.to_string();
                assert!(msg.contains(w), "{name}: {msg:.300}");
                assert!(
                    msg.starts_with("fuzz.xml:"),
                    "{name}: no position: {msg:.300}"
                );
                assert!(msg.len() < 2000, "{name}: message of {} bytes", msg.len());
            }
        }
        // The figure loader shares the XML layer: refused too, as fast, never a panic.
        let t0 = Instant::now();
        let fig = figure::parse_bytes(&doc, Path::new("fuzz.xml"));
        assert!(
            t0.elapsed() < TIME_LIMIT,
            "{name}: figure took {:?}",
            t0.elapsed()
        );
        assert!(fig.is_err(), "{name}: a scene is not a figure");
    }
}

#[test]
fn hostile_documents_are_refused_by_the_binary() {
    let dir = TempDir::new("hostile-binary");
    for (name, doc, want) in cases() {
        let file = dir.join(format!("{name}.xml"));
        std::fs::write(&file, &doc).unwrap();
        let out = dir.join(format!("{name}-out"));
        let t0 = Instant::now();
        let o = strider()
            .arg("render")
            .arg(&file)
            .arg("-o")
            .arg(&out)
            .args(["--frames", "0..1", "--size", "64x48"])
            .output()
            .unwrap();
        assert!(t0.elapsed() < TIME_LIMIT, "{name}: took {:?}", t0.elapsed());
        let stderr = String::from_utf8_lossy(&o.stderr);
        match want {
            None => {
                assert!(o.status.success(), "{name}: {stderr}");
                assert!(out.join("frame_0000.png").is_file(), "{name}");
            }
            Some(w) => {
                assert_eq!(o.status.code(), Some(1), "{name}: {stderr:.300}");
                let w = w.replace("fuzz.xml", &file.display().to_string());
                assert!(stderr.contains("error: "), "{name}: {stderr:.300}");
                assert!(
                    stderr.contains(&w) || stderr.contains(w.trim_start_matches(':')),
                    "{name}: {stderr:.300}"
                );
                assert!(
                    stderr.contains(&format!("{}:", file.display())),
                    "{name}: no position: {stderr:.300}"
                );
                assert!(!out.exists(), "{name}: output made");
            }
        }
    }
}

#[test]
fn hostile_figures_are_refused_with_positions() {
    let cases: [(&str, &[u8], &str); 6] = [
        (
            "huge-centre",
            b"<figure>\n<joint name=\"HumanoidRoot\" center=\"0 1e308 0\"/>\n</figure>",
            "f.xml:2:28: joint `HumanoidRoot` centre `0 1e308 0` is out of range",
        ),
        (
            "site-on-missing-joint",
            b"<figure>\n<joint name=\"HumanoidRoot\" center=\"0 1 0\"/>\n<site name=\"l_heel\" joint=\"l_ankle\" position=\"0 0 0\"/>\n</figure>",
            "f.xml:3:21: site `l_heel` is attached to joint `l_ankle`, which the figure does not declare",
        ),
        (
            "duplicate-site",
            b"<figure>\n<joint name=\"HumanoidRoot\" center=\"0 1 0\"/>\n<site name=\"a\" joint=\"HumanoidRoot\" position=\"0 0 0\"/>\n<site name=\"a\" joint=\"HumanoidRoot\" position=\"0 0 0\"/>\n</figure>",
            "f.xml:4:7: site `a` is declared twice",
        ),
        (
            "duplicate-joint",
            b"<figure>\n<joint name=\"HumanoidRoot\" center=\"0 1 0\">\n  <joint name=\"l_hip\" center=\"0.1 0.9 0\"/>\n  <joint name=\"l_hip\" center=\"0.1 0.8 0\"/>\n</joint>\n</figure>",
            "f.xml:4:3: joint `l_hip` appears twice in the figure (first declared at f.xml:3:3)",
        ),
        (
            "unknown-joint",
            b"<figure>\n<joint name=\"l_knee_joint\" center=\"0 1 0\"/>\n</figure>",
            "f.xml:2:8: unknown joint name `l_knee_joint`",
        ),
        (
            "not-a-figure",
            b"<scene/>",
            "f.xml:1:1: the root element is <scene>",
        ),
    ];
    for (name, doc, want) in cases {
        let e = figure::parse_bytes(doc, Path::new("f.xml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{name}: {e}");
    }
}

#[test]
fn fuzz_regressions_stay_fixed() {
    let root = common::data_path("fuzz-regressions");
    type Body = fn(&[u8]);
    let targets: [(&str, Body); 5] = [
        ("scene", fuzz_bodies::scene),
        ("figure", fuzz_bodies::figure),
        ("x3d", fuzz_bodies::x3d),
        ("shard", fuzz_bodies::shard),
        ("png", fuzz_bodies::png),
    ];
    let mut ran = 0;
    for (target, body) in targets {
        let Ok(entries) = std::fs::read_dir(root.join(target)) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for f in files {
            let data = std::fs::read(&f).unwrap();
            let t0 = Instant::now();
            body(&data);
            assert!(
                t0.elapsed() < TIME_LIMIT,
                "{}: took {:?}",
                f.display(),
                t0.elapsed()
            );
            ran += 1;
        }
    }
    assert!(
        ran > 0,
        "no fuzz regression inputs found under {}",
        root.display()
    );
}

/// A scene's `<figure src>` cannot reach outside the scene's directory tree, by `..`, by
/// an absolute path or through a symbolic link; nothing of such a file is read or quoted.
#[test]
fn a_figure_outside_the_scene_directory_is_refused_unread() {
    let dir = common::TempDir::new("figure-confined");
    let scenes = dir.join("scenes");
    let private = dir.join("private");
    std::fs::create_dir_all(scenes.join("figs")).expect("dirs");
    std::fs::create_dir_all(&private).expect("dirs");
    let secret = private.join("x.xml");
    std::fs::write(
        &secret,
        "<figure><joint name=\"TOKEN-abc123\" center=\"0 1 0\"/></figure>",
    )
    .expect("secret");
    let inside = scenes.join("figs/boxman.x3d");
    std::fs::copy(common::repo_path("scenes/figures/BoxMan.x3d"), &inside).expect("copy");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&secret, scenes.join("figs/link.xml")).expect("symlink");
    let scene = |src: &str| format!("<scene duration=\"1\"><figure src=\"{src}\"/><walk/></scene>");
    let abs = secret.display().to_string();
    let mut refused = vec!["../private/x.xml", abs.as_str()];
    if cfg!(unix) {
        refused.push("figs/link.xml");
    }
    for src in refused {
        let path = scenes.join("s.xml");
        std::fs::write(&path, scene(src)).expect("scene");
        let e = strider::scene::load(&path).expect_err(src).to_string();
        assert!(e.contains("outside the scene's directory"), "{src}: {e}");
        assert!(!e.contains("TOKEN"), "{src}: the file was read: {e}");
        // Allowed explicitly, it loads (as far as the figure's own checks go).
        let e2 = strider::scene::load_with(&path, std::slice::from_ref(&private)).map(|_| ());
        assert!(
            !matches!(&e2, Err(e) if e.to_string().contains("outside the scene's directory")),
            "{src}: {e2:?}"
        );
    }
    let path = scenes.join("ok.xml");
    std::fs::write(&path, scene("figs/boxman.x3d")).expect("scene");
    strider::scene::load(&path).expect("a figure inside the scene's tree loads");
}

/// An X3D file with 100 000 unknown joint names gets one short message (the first ten names
/// with suggestions, then a count), not a 2.9 MB line after a minute of edit distances.
#[test]
fn a_flood_of_unknown_joint_names_gives_a_short_message() {
    let dir = common::TempDir::new("x3d-unknown-flood");
    let n = 100_000;
    let joints: String = (0..n)
        .map(|i| {
            format!(
                "<HAnimJoint name=\"bogus_{i}\" center=\"0 {} 0\"/>",
                1.0 + i as f64 * 1e-6
            )
        })
        .collect();
    let doc = format!(
        "<X3D><Scene><HAnimHumanoid name=\"h\"><HAnimJoint containerField=\"skeleton\" name=\"humanoid_root\" center=\"0 1 0\">{joints}</HAnimJoint></HAnimHumanoid></Scene></X3D>"
    );
    std::fs::write(dir.join("big.x3d"), doc).expect("x3d");
    std::fs::write(
        dir.join("s.xml"),
        "<scene duration=\"1\"><figure src=\"big.x3d\"/></scene>",
    )
    .expect("scene");
    let e = strider::scene::load(&dir.join("s.xml"))
        .expect_err("unknown joints")
        .to_string();
    assert!(
        e.contains("100000 joint names") && e.contains("and 99990 more"),
        "{e:.300}"
    );
    assert!(e.len() < 2000, "{} bytes", e.len());
}

/// A contact sheet too large to write is refused before any frame is rendered.
#[test]
fn a_sheet_too_large_is_refused_before_rendering() {
    let dir = common::TempDir::new("sheet-too-large");
    let xml = "<scene fps=\"30\" duration=\"100\"><walk/></scene>";
    let scene =
        strider::scene::parse(xml.as_bytes(), std::path::Path::new("s.xml"), &dir).expect("scene");
    let out = dir.join("sheet.png");
    struct Counting(std::sync::atomic::AtomicUsize);
    impl strider::pipeline::Progress for Counting {
        fn tick(&self, _: usize, _: usize) {
            self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    }
    let progress = Counting(Default::default());
    let job = strider::Job {
        scene: &scene,
        range: 0..scene.frame_count,
        output: &out,
        format: strider::OutputFormat::Sheet,
        sheet_frames: 3000,
        cancel: Default::default(),
    };
    let e = strider::run(&job, &progress).expect_err("too large");
    assert!(e.to_string().contains("sheet"), "{e}");
    assert_eq!(progress.0.into_inner(), 0, "frames were rendered first");
    assert!(!out.exists());
}
