//! Golden-image and joint-snapshot tests: every `scenes/*.xml` is rendered at its key
//! frames and compared with `golden/<scene>_<frame>.png` (decoded pixels, per channel,
//! threshold 1, zero differing pixels allowed) and with `tests/snapshots/<scene>.txt`
//! (joint positions at the key frames, rounded to 0.1 mm); the contact sheet of
//! `scenes/overlays.xml` with `golden/overlays_sheet.png`.
//!
//! `GOLDEN` chooses what happens to the references (one flow for images and snapshots):
//!
//! * unset: compare only;
//! * `GOLDEN=update cargo test --test golden`: rewrite the references that differ or are
//!   missing, and still fail, so someone looks at them (and at `target/golden-diffs/`)
//!   and reruns without `GOLDEN`;
//! * `GOLDEN=new`: write only the missing references (a new scene), and fail likewise;
//!   references that differ are reported, not touched;
//! * any other value fails the tests, naming these.
//!
//! References are never written when `CI` is set; `GOLDEN` set there is an error. On an
//! image mismatch, `target/golden-diffs/<name>.png` shows expected | difference | actual
//! side by side.

mod common;

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use common::{compare_png, decode_png, repo_path, GOLDEN_THRESHOLD};
use strider::pipeline::FrameSource;
use strider::scene;

/// What a golden test may do to the reference files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Compare; write nothing.
    Compare,
    /// Rewrite references that differ or are missing.
    Update,
    /// Write only the missing references.
    New,
}

/// The mode for `GOLDEN` = `golden` (`None`: unset) with `CI` set or not; an error message
/// for anything else.
fn parse_mode(golden: Option<&str>, ci: bool) -> Result<Mode, String> {
    const ALLOWED: &str = "allowed: unset (compare only), `update` (rewrite the references \
                           that differ or are missing), `new` (write only the missing ones)";
    match (golden, ci) {
        (None, _) => Ok(Mode::Compare),
        (Some(v), true) => Err(format!(
            "GOLDEN={v:?} is set, but so is CI: references are never written in CI; unset GOLDEN"
        )),
        (Some("update"), false) => Ok(Mode::Update),
        (Some("new"), false) => Ok(Mode::New),
        (Some(v), false) => Err(format!("GOLDEN={v:?} is not a golden mode; {ALLOWED}")),
    }
}

/// The mode from the environment; panics (failing the test) with [`parse_mode`]'s message.
fn mode() -> Mode {
    let golden = std::env::var_os("GOLDEN").map(|v| v.to_string_lossy().into_owned());
    let ci = std::env::var_os("CI").is_some();
    parse_mode(golden.as_deref(), ci).unwrap_or_else(|e| panic!("{e}"))
}

/// Checks produced outputs against their reference files under one [`Mode`], collecting
/// failures and the files written, for one verdict at the end ([`Golden::finish`]).
struct Golden {
    mode: Mode,
    failures: Vec<String>,
    wrote: Vec<String>,
}

impl Golden {
    fn new() -> Golden {
        Golden {
            mode: mode(),
            failures: Vec::new(),
            wrote: Vec::new(),
        }
    }

    /// Records a failure that is not about a reference (a scene that does not load).
    fn fail(&mut self, why: String) {
        self.failures.push(why);
    }

    /// The one compare/update flow: `actual` is what the reference file `path` should hold;
    /// `compare` gets the reference's bytes and says how they differ, if they do.
    fn check(
        &mut self,
        path: &Path,
        actual: &[u8],
        compare: impl FnOnce(&[u8]) -> Result<(), String>,
    ) {
        let shown = path
            .strip_prefix(common::root())
            .unwrap_or(path)
            .display()
            .to_string();
        let why = match std::fs::read(path) {
            Ok(expected) => match compare(&expected) {
                Ok(()) => return,
                Err(why) => why,
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                if self.mode != Mode::Compare {
                    return self.write(path, actual, format!("{shown}: was missing"));
                }
                self.failures.push(format!(
                    "{shown}: missing; run `GOLDEN=new cargo test --test golden` and look at it"
                ));
                return;
            }
            Err(e) => format!("cannot read it: {e}"),
        };
        if self.mode == Mode::Update {
            self.write(path, actual, format!("{shown}: {why}"));
        } else {
            self.failures.push(format!("{shown}: {why}"));
        }
    }

    fn write(&mut self, path: &Path, bytes: &[u8], shown: String) {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
        }
        std::fs::write(path, bytes)
            .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        self.wrote.push(shown);
    }

    /// The report of everything that differed, was missing or was written; `Ok` if none.
    fn verdict(self) -> Result<(), String> {
        let mut report = self.failures;
        if !self.wrote.is_empty() {
            report.push(format!(
                "GOLDEN wrote {} reference(s); look at them, then rerun without GOLDEN:\n  {}",
                self.wrote.len(),
                self.wrote.join("\n  ")
            ));
        }
        if report.is_empty() {
            Ok(())
        } else {
            Err(report.join("\n"))
        }
    }

    /// Fails the test if anything differed, was missing or was written.
    fn finish(self) {
        if let Err(report) = self.verdict() {
            panic!("{report}");
        }
    }
}

/// The golden check of a rendered PNG against the reference image `golden/<name>`.
fn check_image(golden: &mut Golden, name: &str, actual_png: &[u8]) {
    let actual = decode_png(actual_png);
    golden.check(&repo_path("golden").join(name), actual_png, |expected| {
        compare_png(name, expected, &actual, GOLDEN_THRESHOLD)
    });
}

/// The golden check of a joint snapshot against `tests/snapshots/<scene>.txt`.
fn check_snapshot(golden: &mut Golden, scene: &str, actual: &str) {
    let path = repo_path("tests/snapshots").join(format!("{scene}.txt"));
    golden.check(&path, actual.as_bytes(), |expected| {
        let expected = String::from_utf8_lossy(expected);
        if expected == actual {
            Ok(())
        } else {
            Err(format!(
                "joint snapshot differs: {}",
                first_difference(&expected, actual)
            ))
        }
    });
}

fn scene_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo_path("scenes"))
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
    let mut golden = Golden::new();
    for path in &scenes {
        let name = stem(path);
        let sc = match scene::load(path) {
            Ok(s) => s,
            Err(e) => {
                golden.fail(format!("{name}: does not load: {e}"));
                continue;
            }
        };
        let src = match FrameSource::new(&sc) {
            Ok(s) => s,
            Err(e) => {
                golden.fail(format!("{name}: no motion: {e}"));
                continue;
            }
        };
        let frames = key_frames(sc.frame_count);
        // Joint snapshot first: it names the joint that moved, before any pixel.
        check_snapshot(&mut golden, &name, &snapshot(&src, &frames));
        for f in frames {
            check_image(
                &mut golden,
                &golden_name(&name, f),
                &render_frame_png(&src, f),
            );
        }
    }
    golden.finish();
}

/// The contact sheet: six frames of `scenes/overlays.xml` spread over the clip, through the
/// same pipeline and sink as `strider render --format sheet`, compared with
/// `golden/overlays_sheet.png`.
#[test]
fn the_contact_sheet_matches_its_golden() {
    use strider::encode::OutputFormat;
    use strider::pipeline::{self, Job, Silent};
    let mut golden = Golden::new();
    let sc = scene::load(&common::scene_path("overlays.xml")).expect("overlays scene");
    let dir = common::TempDir::new("golden-sheet");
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
    check_image(&mut golden, "overlays_sheet.png", &actual_png);
    golden.finish();
}

/// The meta-test: the globs match something, and references and scenes correspond.
#[test]
fn every_scene_has_goldens_and_every_golden_has_a_scene() {
    let scenes: BTreeSet<String> = scene_files().iter().map(|p| stem(p)).collect();
    assert!(!scenes.is_empty(), "no scenes matched scenes/*.xml");
    let mut problems = Vec::new();
    let names = |dir: &str, ext: &str| -> Vec<String> {
        common::files_in(&repo_path(dir))
            .into_iter()
            .filter(|n| n.ends_with(ext))
            .collect()
    };
    let goldens = names("golden", ".png");
    assert!(!goldens.is_empty(), "no references matched golden/*.png");
    let scene_of = |g: &str| g.rsplit_once('_').map(|(s, _)| s.to_string());
    for g in &goldens {
        let scene = scene_of(g).unwrap_or_default();
        if !scenes.contains(&scene) {
            problems.push(format!("golden/{g} has no scene scenes/{scene}.xml"));
        }
    }
    for snap in names("tests/snapshots", ".txt") {
        let scene = snap.trim_end_matches(".txt");
        if !scenes.contains(scene) {
            problems.push(format!(
                "tests/snapshots/{snap} has no scene scenes/{scene}.xml"
            ));
        }
    }
    for s in &scenes {
        if !goldens.iter().any(|g| scene_of(g).as_deref() == Some(s)) {
            problems.push(format!("scenes/{s}.xml has no golden images"));
        }
        if !repo_path("tests/snapshots")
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
        std::fs::read_to_string(repo_path("scenes/default.xml")).expect("scenes/default.xml");
    assert_eq!(
        file,
        scene::DEFAULT_SCENE,
        "scenes/default.xml must stay identical to the built-in scene"
    );
}

#[test]
fn the_comparison_catches_a_one_pixel_change() {
    use common::differing_pixels;
    let a = image::RgbaImage::from_pixel(4, 4, image::Rgba([10, 10, 10, 255]));
    let mut b = a.clone();
    assert_eq!(differing_pixels(&a, &b, GOLDEN_THRESHOLD), 0);
    b.put_pixel(1, 1, image::Rgba([11, 10, 10, 255]));
    assert_eq!(
        differing_pixels(&a, &b, GOLDEN_THRESHOLD),
        0,
        "threshold 1 tolerates ±1"
    );
    b.put_pixel(2, 2, image::Rgba([10, 12, 10, 255]));
    assert_eq!(differing_pixels(&a, &b, GOLDEN_THRESHOLD), 1);
    let small = image::RgbaImage::from_pixel(2, 4, image::Rgba([10, 10, 10, 255]));
    assert_eq!(
        differing_pixels(&a, &small, GOLDEN_THRESHOLD),
        16,
        "a size change"
    );
}

#[test]
fn golden_modes_are_strict() {
    assert_eq!(parse_mode(None, false), Ok(Mode::Compare));
    assert_eq!(parse_mode(None, true), Ok(Mode::Compare));
    assert_eq!(parse_mode(Some("update"), false), Ok(Mode::Update));
    assert_eq!(parse_mode(Some("new"), false), Ok(Mode::New));
    for bad in ["", "1", "yes", "Update", "update ", "all"] {
        let e = parse_mode(Some(bad), false).unwrap_err();
        assert!(
            e.contains("not a golden mode") && e.contains("`update`") && e.contains("`new`"),
            "{bad:?}: {e}"
        );
    }
    for any in ["update", "new", "nonsense"] {
        let e = parse_mode(Some(any), true).unwrap_err();
        assert!(
            e.contains("CI") && e.contains("never written"),
            "{any:?}: {e}"
        );
    }
}

/// The flow on a scratch reference: compare never writes, `new` writes only what is
/// missing, `update` rewrites what differs, and every write fails the check.
#[test]
fn the_flow_writes_only_what_its_mode_allows() {
    let dir = common::TempDir::new("golden-flow");
    let file = dir.join("ref.txt");
    let same = |want: &'static str| {
        move |got: &[u8]| {
            if got == want.as_bytes() {
                Ok(())
            } else {
                Err("differs".to_string())
            }
        }
    };
    let run = |mode: Mode, actual: &'static str| {
        let mut g = Golden {
            mode,
            failures: Vec::new(),
            wrote: Vec::new(),
        };
        g.check(&file, actual.as_bytes(), same(actual));
        (g.failures.len(), g.wrote.len())
    };
    assert_eq!(run(Mode::Compare, "a"), (1, 0), "missing: reported");
    assert!(!file.exists());
    assert_eq!(run(Mode::New, "a"), (0, 1), "missing: written");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "a");
    assert_eq!(run(Mode::Compare, "a"), (0, 0), "matches");
    assert_eq!(
        run(Mode::New, "b"),
        (1, 0),
        "differs: new does not touch it"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "a");
    assert_eq!(run(Mode::Compare, "b"), (1, 0));
    assert_eq!(run(Mode::Update, "b"), (0, 1), "differs: rewritten");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "b");
    assert_eq!(run(Mode::Update, "b"), (0, 0), "nothing to do");
    let wrote = Golden {
        mode: Mode::Update,
        failures: Vec::new(),
        wrote: vec!["ref.txt".into()],
    };
    let report = wrote.verdict().unwrap_err();
    assert!(
        report.contains("rerun without GOLDEN"),
        "a write fails the test: {report}"
    );
}
