//! Golden-image and joint-snapshot tests: every `scenes/*.xml` is rendered at its key
//! frames and compared with `golden/<scene>_<frame>.png` (decoded pixels, per channel,
//! threshold 1, zero differing pixels allowed) and with `tests/snapshots/<scene>.txt`
//! (joint positions at the key frames, rounded to 0.1 mm).
//!
//! Regenerate with `GOLDEN=update cargo test --test golden`: it writes the references and
//! still fails, so someone looks at the images and reruns. Nothing is written when `CI` is
//! set. On a mismatch, `target/golden-diffs/<name>.png` shows expected | difference |
//! actual side by side.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use strider::pipeline::FrameSource;
use strider::scene;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn update_mode() -> bool {
    std::env::var("GOLDEN").is_ok_and(|v| v == "update") && std::env::var_os("CI").is_none()
}

fn scene_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .expect("scenes/ exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    v.sort();
    v
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default()
}

/// Key frames of a scene: the first, the middle and the last.
fn key_frames(count: usize) -> Vec<usize> {
    let mut v = vec![0, count / 2, count.saturating_sub(1)];
    v.dedup();
    v
}

fn golden_name(scene: &str, frame: usize) -> String {
    format!("{scene}_{frame:04}.png")
}

fn decode(bytes: &[u8]) -> image::RgbaImage {
    image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .expect("a PNG")
        .to_rgba8()
}

/// Compares two images; returns the number of pixels differing by more than 1 in any
/// channel (a size mismatch counts every pixel).
fn diff_count(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    if a.dimensions() != b.dimensions() {
        return (a.width() * a.height()).max(b.width() * b.height()) as usize;
    }
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0.iter()).any(|(x, y)| x.abs_diff(*y) > 1))
        .count()
}

fn write_diff(name: &str, expected: &image::RgbaImage, actual: &image::RgbaImage) -> PathBuf {
    let w = expected.width().max(actual.width());
    let h = expected.height().max(actual.height());
    let mut out = image::RgbaImage::from_pixel(w * 3, h, image::Rgba([255, 255, 255, 255]));
    for (x, y, p) in expected.enumerate_pixels() {
        out.put_pixel(x, y, *p);
    }
    for (x, y, p) in actual.enumerate_pixels() {
        out.put_pixel(2 * w + x, y, *p);
        let e = expected.get_pixel_checked(x, y).copied();
        let differs = e.is_none_or(|e| e.0.iter().zip(p.0.iter()).any(|(a, b)| a.abs_diff(*b) > 1));
        let d = if differs {
            image::Rgba([255, 0, 0, 255])
        } else {
            let g = p.0[0] / 4 + 190;
            image::Rgba([g, g, g, 255])
        };
        out.put_pixel(w + x, y, d);
    }
    let dir = root().join("target/golden-diffs");
    std::fs::create_dir_all(&dir).expect("create target/golden-diffs");
    let path = dir.join(name);
    out.save(&path).expect("write diff image");
    path
}

fn render_frame_png(src: &FrameSource, index: usize) -> Vec<u8> {
    let mut scratch = src.scratch().expect("scratch");
    let pixmap = src.render(index, &mut scratch).expect("frame");
    let mut buf = Vec::new();
    strider::pipeline::encode_png(pixmap, &mut buf).expect("encode");
    buf
}

fn snapshot(src: &FrameSource, frames: &[usize]) -> String {
    let sc = src.scene();
    let sk = &sc.skeleton;
    let mut pose = sk.rest_pose();
    let mut world = strider::skeleton::WorldPose::default();
    let mut out = String::new();
    for &f in frames {
        let t = f as f64 / sc.fps;
        src.animator().pose_at(sk, t, &mut pose);
        sk.forward(&pose, &mut world);
        let _ = writeln!(out, "frame {f} t={t:.4}");
        let r = |v: f64| {
            let x = (v * 1e4).round() / 1e4;
            if x == 0.0 {
                0.0
            } else {
                x
            }
        };
        for (i, name) in sk.names().iter().enumerate() {
            let p = world.pos[i];
            let _ = writeln!(
                out,
                "  {:<14} {:>9.4} {:>9.4} {:>9.4}",
                name.as_str(),
                r(p.x),
                r(p.y),
                r(p.z)
            );
        }
        for (i, site) in sk.sites().iter().enumerate() {
            let p = sk.site_world(i, &world);
            let _ = writeln!(
                out,
                "  {:<14} {:>9.4} {:>9.4} {:>9.4}",
                site.name,
                r(p.x),
                r(p.y),
                r(p.z)
            );
        }
    }
    out
}

/// The first line that differs, naming the joint.
fn first_difference(expected: &str, actual: &str) -> String {
    for (i, (e, a)) in expected.lines().zip(actual.lines()).enumerate() {
        if e != a {
            return format!("line {}:\n  expected: {e}\n  actual:   {a}", i + 1);
        }
    }
    format!(
        "line counts differ: expected {}, actual {}",
        expected.lines().count(),
        actual.lines().count()
    )
}

#[test]
fn scenes_match_their_golden_images_and_snapshots() {
    let scenes = scene_files();
    assert!(!scenes.is_empty(), "no scenes matched scenes/*.xml");
    let mut failures = Vec::new();
    let mut wrote = Vec::new();
    for path in &scenes {
        let name = stem(path);
        let sc = match scene::load(path) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{name}: does not load: {e}"));
                continue;
            }
        };
        let src = match FrameSource::new(&sc) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{name}: no motion: {e}"));
                continue;
            }
        };
        let frames = key_frames(sc.frame_count);
        // Joint snapshot first: it names the joint that moved, before any pixel.
        let snap = snapshot(&src, &frames);
        let snap_path = root().join("tests/snapshots").join(format!("{name}.txt"));
        match std::fs::read_to_string(&snap_path) {
            Ok(expected) if expected == snap => {}
            other => {
                if update_mode() {
                    std::fs::create_dir_all(snap_path.parent().expect("parent")).ok();
                    std::fs::write(&snap_path, &snap).expect("write snapshot");
                    wrote.push(snap_path.display().to_string());
                } else {
                    let why = match other {
                        Ok(expected) => first_difference(&expected, &snap),
                        Err(_) => "no snapshot file".to_string(),
                    };
                    failures.push(format!("{name}: joint snapshot differs: {why}"));
                }
            }
        }
        for f in frames {
            let gname = golden_name(&name, f);
            let gpath = root().join("golden").join(&gname);
            let actual_png = render_frame_png(&src, f);
            let actual = decode(&actual_png);
            match std::fs::read(&gpath) {
                Ok(bytes) => {
                    let expected = decode(&bytes);
                    let n = diff_count(&expected, &actual);
                    if n > 0 {
                        if update_mode() {
                            std::fs::write(&gpath, &actual_png).expect("write golden");
                            wrote.push(gpath.display().to_string());
                        } else {
                            let d = write_diff(&gname, &expected, &actual);
                            failures.push(format!(
                                "{gname}: {n} pixels differ by more than 1; see {}",
                                d.display()
                            ));
                        }
                    }
                }
                Err(_) if update_mode() => {
                    std::fs::write(&gpath, &actual_png).expect("write golden");
                    wrote.push(gpath.display().to_string());
                }
                Err(_) => failures.push(format!(
                    "{gname}: missing; run `GOLDEN=update cargo test --test golden` and look at it"
                )),
            }
        }
    }
    if !wrote.is_empty() {
        panic!(
            "GOLDEN=update wrote {} references; look at them, then rerun without GOLDEN:\n{}",
            wrote.len(),
            wrote.join("\n")
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_scene_has_goldens_and_every_golden_has_a_scene() {
    let scenes: BTreeSet<String> = scene_files().iter().map(|p| stem(p)).collect();
    assert!(!scenes.is_empty(), "no scenes matched scenes/*.xml");
    let mut problems = Vec::new();
    let goldens: Vec<String> = std::fs::read_dir(root().join("golden"))
        .expect("golden/ exists")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".png"))
        .collect();
    for g in &goldens {
        let scene = g
            .rsplit_once('_')
            .map(|(s, _)| s.to_string())
            .unwrap_or_default();
        if !scenes.contains(&scene) {
            problems.push(format!("golden/{g} has no scene scenes/{scene}.xml"));
        }
    }
    for s in &scenes {
        if !goldens
            .iter()
            .any(|g| g.rsplit_once('_').is_some_and(|(n, _)| n == s))
        {
            problems.push(format!("scenes/{s}.xml has no golden images"));
        }
        if !root()
            .join("tests/snapshots")
            .join(format!("{s}.txt"))
            .exists()
        {
            problems.push(format!("scenes/{s}.xml has no joint snapshot"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_default_scene_file_is_the_built_in_scene() {
    let file =
        std::fs::read_to_string(root().join("scenes/default.xml")).expect("scenes/default.xml");
    assert_eq!(
        file,
        scene::DEFAULT_SCENE,
        "scenes/default.xml must stay identical to the built-in scene"
    );
}

#[test]
fn the_comparison_catches_a_one_pixel_change() {
    let a = image::RgbaImage::from_pixel(4, 4, image::Rgba([10, 10, 10, 255]));
    let mut b = a.clone();
    assert_eq!(diff_count(&a, &b), 0);
    b.put_pixel(1, 1, image::Rgba([11, 10, 10, 255]));
    assert_eq!(diff_count(&a, &b), 0, "threshold 1 tolerates ±1");
    b.put_pixel(2, 2, image::Rgba([10, 12, 10, 255]));
    assert_eq!(diff_count(&a, &b), 1);
}

/// The contact sheet: six frames of `scenes/overlays.xml` spread over the clip, through the
/// same pipeline and sink as `strider render --format sheet`, compared with
/// `golden/overlays_sheet.png`.
#[test]
fn the_contact_sheet_matches_its_golden() {
    use strider::encode::OutputFormat;
    use strider::pipeline::{self, Job, Silent};
    let sc = scene::load(&root().join("scenes/overlays.xml")).expect("overlays scene");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("golden-sheet");
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let out = dir.join("sheet.png");
    let job = Job {
        scene: &sc,
        range: 0..sc.frame_count,
        output: &out,
        format: OutputFormat::Sheet,
        sheet_frames: 6,
        cancel: Default::default(),
    };
    pipeline::run(&job, &Silent).expect("sheet renders");
    let actual_png = std::fs::read(&out).expect("sheet written");
    let actual = decode(&actual_png);
    let gname = "overlays_sheet.png";
    let gpath = root().join("golden").join(gname);
    let expected = std::fs::read(&gpath).ok().map(|b| decode(&b));
    let n = expected.as_ref().map(|e| diff_count(e, &actual));
    if n != Some(0) {
        if update_mode() {
            std::fs::write(&gpath, &actual_png).expect("write golden");
            panic!(
                "GOLDEN=update wrote {}; look at it, then rerun",
                gpath.display()
            );
        }
        match expected {
            Some(e) => {
                let d = write_diff(gname, &e, &actual);
                panic!(
                    "{gname}: {} pixels differ; see {}",
                    n.unwrap_or(0),
                    d.display()
                );
            }
            None => panic!("{gname}: missing; run `GOLDEN=update cargo test --test golden`"),
        }
    }
}
