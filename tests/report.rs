//! `strider report`: one self-contained `index.html`, byte-identical across runs, whose
//! frames are the scene's; bad input writes nothing; and, where a headless Chromium is
//! installed (`.ci/run` installs Debian's `chromium-headless-shell`), the page opened in it:
//! the scrubber script ran and a screenshot of the text-free part of the page matches
//! `golden/report/*.png` (`GOLDEN=update` rewrites them, outside CI).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{assert_success, decode_png, read_png, repo_path, scene_path, strider, TempDir};

/// A small report of the default scene: 30 frames at 320×240, a four-frame sheet.
fn make_report(out: &Path) -> String {
    let o = strider()
        .args(["report", "--size", "320x240", "--frames", "0..30"])
        .args(["--sheet-frames", "4", "-o"])
        .arg(out)
        .arg(scene_path("default.xml"))
        .output()
        .expect("run strider");
    assert_success(&o);
    std::fs::read_to_string(out.join("index.html")).expect("index.html")
}

/// Base64 (standard alphabet, padded) back to bytes.
fn unbase64(s: &str) -> Vec<u8> {
    let value = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => u32::from(c - b'A'),
            b'a'..=b'z' => u32::from(c - b'a') + 26,
            b'0'..=b'9' => u32::from(c - b'0') + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {:?}", char::from(c)),
        }
    };
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let n = chunk
            .iter()
            .map(|&c| if c == b'=' { 0 } else { value(c) })
            .fold(0u32, |a, v| (a << 6) | v);
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

/// Every `data:image/<kind>;base64,` payload of the page, in order, with its kind.
fn data_uris(html: &str) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(at) = rest.find("data:image/") {
        let tail = &rest[at + "data:image/".len()..];
        let semi = tail.find(";base64,").expect("a base64 data URI");
        let kind = tail[..semi].to_string();
        let body = &tail[semi + ";base64,".len()..];
        let end = body
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '+' || c == '/' || c == '='))
            .unwrap_or(body.len());
        out.push((kind, unbase64(&body[..end])));
        rest = &body[end..];
    }
    out
}

#[test]
fn two_runs_give_the_same_self_contained_page() {
    let dir = TempDir::new("report-same");
    let a = make_report(&dir.join("a"));
    let b = make_report(&dir.join("b"));
    assert!(a == b, "two runs of the same report differ");
    assert_eq!(common::files_in(&dir.join("a")), vec!["index.html"]);
    // Offline: nothing is fetched, every image is embedded.
    for needle in [
        "http://",
        "https://",
        "<link",
        "src=\"http",
        "<script src",
        "url(",
    ] {
        assert!(!a.contains(needle), "the page contains {needle:?}");
    }
    for (k, _) in a.match_indices(" src=\"") {
        assert!(
            a[k + 6..].starts_with("data:image/"),
            "an image that is not embedded: {}",
            &a[k..(k + 60).min(a.len())]
        );
    }
    // The parts the issue asks for.
    for id in [
        "id=\"scrub\"",
        "id=\"clip\"",
        "id=\"sheet\"",
        "id=\"analysis\"",
        "id=\"fig-ankle_velocity\"",
        "id=\"fig-ankle_distance\"",
        "id=\"fig-knee\"",
        "id=\"fig-hip\"",
        "id=\"fig-trunk\"",
        "id=\"fig-shoulder\"",
        "id=\"fig-elbow\"",
        "id=\"fig-ankle\"",
        "id=\"fig-foot_pitch\"",
        "id=\"fig-pelvis_obliquity\"",
        "id=\"fig-pelvis_rotation\"",
    ] {
        assert!(a.contains(id), "no {id} in the page");
    }
    assert!(a.contains("<td>cadence</td>"), "no analyze table");
    assert!(
        a.contains("max=\"29\""),
        "the scrubber should span 30 frames"
    );
}

#[test]
fn the_pages_frames_are_the_scenes_frames() {
    let dir = TempDir::new("report-frames");
    let html = make_report(&dir.join("r"));
    let uris = data_uris(&html);
    // The first image shown, the clip, the figures, the sheet, then the scrubber's 30
    // frames.
    let figures = strider::plot::FILES.len();
    assert_eq!(uris.len(), 1 + 1 + figures + 1 + 30, "embedded images");
    assert_eq!(uris[1].0, "apng");
    let frames: Vec<&Vec<u8>> = uris[3 + figures..].iter().map(|(_, b)| b).collect();
    for k in [0usize, 17] {
        let still = dir.join(format!("still{k}.png"));
        let o = strider()
            .args([
                "render",
                "--size",
                "320x240",
                "--frames",
                &k.to_string(),
                "-o",
            ])
            .arg(&still)
            .arg(scene_path("default.xml"))
            .output()
            .expect("run strider");
        assert_success(&o);
        let expected = read_png(&still);
        let actual = decode_png(frames[k]);
        assert!(
            expected.as_raw() == actual.as_raw(),
            "frame {k} of the report is not frame {k} of the scene"
        );
    }
    // The clip decodes (its default image is the first frame) and so does the sheet:
    // four 320×240 cells, 2 × 2, 2-pixel gutters.
    assert_eq!(
        decode_png(&uris[1].1).as_raw(),
        decode_png(frames[0]).as_raw()
    );
    let sheet = decode_png(&uris[2 + figures].1);
    assert_eq!(sheet.dimensions(), (2 * 320 + 3 * 2, 2 * 240 + 3 * 2));
    let figure = decode_png(&uris[2].1);
    assert_eq!(figure.dimensions(), (800, 500));
}

#[test]
fn bad_input_writes_nothing() {
    let dir = TempDir::new("report-bad");
    // A file where the directory should be: a usage error, the file untouched.
    let file = dir.join("taken");
    std::fs::write(&file, b"keep").expect("write");
    let o = strider()
        .args(["report", "-o"])
        .arg(&file)
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2), "{}", common::stderr(&o));
    assert_eq!(std::fs::read(&file).expect("read"), b"keep");
    // A range outside the scene, zero frames: usage errors, no directory made.
    for args in [
        &["--frames", "5000..5010"][..],
        &["--max-frames", "0"],
        &["--sheet-frames", "0"],
        &["--size", "0x10"],
    ] {
        let out = dir.join("never");
        let o = strider()
            .arg("report")
            .args(args)
            .arg("-o")
            .arg(&out)
            .output()
            .expect("run");
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", common::stderr(&o));
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
    // A scene without a walk: nothing to analyse, exit 1, no directory made.
    let out = dir.join("curves");
    let o = strider()
        .args(["report", "-o"])
        .arg(&out)
        .arg(scene_path("curves.xml"))
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(1), "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("no <walk>"),
        "{}",
        common::stderr(&o)
    );
    assert!(!out.exists(), "a failed report left {}", out.display());
}

// ---------------------------------------------------------------------------------------
// In a real browser

/// The headless Chromium to open the page with, if one is installed.
fn browser() -> Option<&'static str> {
    ["chromium-headless-shell", "chromium"]
        .into_iter()
        .find(|p| common::have_program(p))
}

/// Window of the screenshot, pixels.
const WINDOW: (u32, u32) = (1280, 1000);

/// Runs the browser on `url` with `what` (`--screenshot=…` or `--dump-dom`); its stdout.
fn chromium(program: &str, profile: &Path, what: &str, url: &str) -> String {
    let o = Command::new(program)
        .args([
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--mute-audio",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--window-size={},{}", WINDOW.0, WINDOW.1))
        .arg(what)
        .arg(url)
        .output()
        .expect("run the browser");
    assert!(
        o.status.success(),
        "{program} failed: {}",
        common::stderr(&o)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The part of `img` at `(x, y)`, `w × h`.
fn crop(img: &image::RgbaImage, x: u32, y: u32, w: u32, h: u32) -> image::RgbaImage {
    image::imageops::crop_imm(img, x, y, w, h).to_image()
}

/// The text-free regions of the page's screenshot (fixed layout, see `src/report/html.rs`):
/// the scrubber's frame and the first row of figures, with their markers.
fn regions(shot: &image::RgbaImage) -> [(&'static str, image::RgbaImage); 2] {
    // 16 px of padding; a 48 px title bar; the viewer (frame + 56 px); 16 px; the figures,
    // 400 × 250, 12 px apart: three to a row in a 1280 px window.
    [
        ("frame.png", crop(shot, 16, 48, 320, 240)),
        (
            "figures.png",
            crop(shot, 16, 48 + 240 + 56 + 16, 3 * 400 + 2 * 12, 250),
        ),
    ]
}

#[test]
fn the_page_works_in_a_headless_browser() {
    let Some(program) = browser() else {
        eprintln!(
            "SKIPPED: no chromium-headless-shell or chromium installed (`.ci/run` installs \
             Debian's chromium-headless-shell); the report was not opened in a browser"
        );
        return;
    };
    let dir = TempDir::new("report-browser");
    make_report(&dir.join("r"));
    let page = dir.join("r").join("index.html");
    let page: PathBuf = std::fs::canonicalize(&page).expect("canonical path");
    // Frame 20 of 30: the script must have moved the frame and the markers there.
    let url = format!("file://{}#frame=20", page.display());
    let dom = chromium(program, &dir.join("profile-dom"), "--dump-dom", &url);
    assert!(
        dom.contains("data-scrubber=\"ready\""),
        "the scrubber script did not run: {}",
        &dom[..dom.len().min(400)]
    );
    assert!(dom.contains("data-frame=\"20\""), "not at frame 20");
    assert!(
        dom.contains("frame 20 · 0.667 s"),
        "the frame label was not updated"
    );
    let shot_path = dir.join("shot.png");
    chromium(
        program,
        &dir.join("profile-shot"),
        &format!("--screenshot={}", shot_path.display()),
        &url,
    );
    let shot = read_png(&shot_path);
    assert_eq!(shot.dimensions(), WINDOW, "screenshot size");
    let update = std::env::var_os("GOLDEN").is_some_and(|v| v == "update")
        && std::env::var_os("CI").is_none();
    // Browsers may scale the half-size figures a little differently: a channel may differ
    // by up to 48, and 0.1 % of the pixels by more. A marker at another frame differs in
    // about 0.7 % of the figures' pixels (frame 0 instead of 20: 2096 of 306 000) and in
    // 7 % of the frame's.
    let comparison = strider::check::Comparison::Tolerance {
        threshold: 48,
        budget: strider::check::Budget::Ratio(0.001),
    };
    let mut failures = Vec::new();
    for (name, actual) in regions(&shot) {
        let golden = repo_path("golden/report").join(name);
        if update {
            actual.save(&golden).expect("write the golden");
            eprintln!("wrote {}", golden.display());
            continue;
        }
        let expected = read_png(&golden);
        let diff = strider::check::compare_images(
            common::view(&expected),
            common::view(&actual),
            &comparison,
        )
        .expect("compare");
        if !diff.passed {
            let shown = common::write_diff(&format!("report_{name}"), &expected, &actual, 48);
            failures.push(format!(
                "{name}: {} pixels differ (largest channel difference {}); see {}",
                diff.differing,
                diff.max_channel_delta,
                shown.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
