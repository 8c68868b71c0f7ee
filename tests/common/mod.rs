//! Helpers shared by the integration tests (`mod common;` at the top of a `tests/*.rs` file):
//! repository paths, the `strider` binary, self-cleaning temporary directories, directory
//! listings, PNG decoding, the golden-image comparison and proptest's configuration.
//!
//! Every test file is a crate of its own that uses some of these, so unused ones are not
//! warned about here.
#![allow(dead_code)]

use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

use image::RgbaImage;

// ---------------------------------------------------------------------------------------
// Paths and the binary

/// The repository root (the crate's `CARGO_MANIFEST_DIR`).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `rel` inside the repository, e.g. `repo_path("golden")`.
pub fn repo_path(rel: impl AsRef<Path>) -> PathBuf {
    root().join(rel)
}

/// A shipped scene, `scenes/<name>` (name with its `.xml`).
pub fn scene_path(name: &str) -> PathBuf {
    repo_path("scenes").join(name)
}

/// A test data file, `tests/data/<rel>`.
pub fn data_path(rel: impl AsRef<Path>) -> PathBuf {
    repo_path("tests/data").join(rel)
}

/// A command running the `strider` binary Cargo built for these tests.
pub fn strider() -> Command {
    Command::new(env!("CARGO_BIN_EXE_strider"))
}

/// A finished command's stderr, as text (invalid UTF-8 replaced).
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Panics with the command's stderr unless it exited successfully.
pub fn assert_success(o: &Output) {
    assert!(
        o.status.success(),
        "strider failed ({}): {}",
        o.status,
        stderr(o)
    );
}

/// Whether `program -version` runs and succeeds (e.g. `ffmpeg`), for tests that skip a part
/// without it.
pub fn have_program(program: &str) -> bool {
    Command::new(program)
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

// ---------------------------------------------------------------------------------------
// Temporary directories and listings

/// A fresh, empty directory under Cargo's temporary directory for integration tests
/// (`CARGO_TARGET_TMPDIR`, inside the target directory), removed with everything in it when
/// dropped. If the thread is panicking (a failed assertion) it is kept for a look, and its
/// path printed to stderr.
///
/// Derefs to its [`Path`] (`dir.join("out")`, `files_in(&dir)`) and passes as an argument
/// (`strider().arg(&dir)`).
#[derive(Debug)]
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    /// Makes `CARGO_TARGET_TMPDIR/<name>-<process id>-<n>`, unique among all calls of all
    /// test processes (so tests may run in parallel); `name` says which test it is for.
    pub fn new(name: &str) -> TempDir {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let leaf = format!("{name}-{}-{n}", std::process::id());
        let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(leaf);
        // A leftover from a run whose process id came round again.
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        TempDir { path }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Deref for TempDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<std::ffi::OsStr> for TempDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.path.as_os_str()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} for a look", self.path.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// The names of the entries in `dir` (hidden ones too), sorted; empty if it does not exist.
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The entries of `dir` whose names mark a temporary (`*.tmp`, or hidden), sorted.
pub fn temporaries(dir: &Path) -> Vec<String> {
    files_in(dir)
        .into_iter()
        .filter(|n| n.ends_with(".tmp") || n.starts_with('.'))
        .collect()
}

// ---------------------------------------------------------------------------------------
// PNG decoding and the golden-image comparison

/// Decodes a PNG (any colour type) to 8-bit RGBA, or says why not.
pub fn try_decode_png(bytes: &[u8]) -> Result<RgbaImage, String> {
    image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .map(|i| i.to_rgba8())
        .map_err(|e| e.to_string())
}

/// Decodes a PNG to 8-bit RGBA; panics if it is not one.
pub fn decode_png(bytes: &[u8]) -> RgbaImage {
    try_decode_png(bytes).unwrap_or_else(|e| panic!("not a PNG: {e}"))
}

/// Reads and decodes a PNG file to 8-bit RGBA; panics naming the file if it cannot.
pub fn read_png(path: &Path) -> RgbaImage {
    let bytes =
        std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    try_decode_png(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The per-channel difference the golden images tolerate (0–255 scale): encoders and
/// platforms may round a channel by one.
pub const GOLDEN_THRESHOLD: u8 = 1;

/// Where [`write_diff`] puts its images: `target/golden-diffs/` in the repository.
pub fn diff_dir() -> PathBuf {
    repo_path("target/golden-diffs")
}

/// `img` as the library's image view.
pub fn view(img: &RgbaImage) -> strider::check::ImageRef<'_> {
    strider::check::ImageRef {
        width: img.width(),
        height: img.height(),
        rgba: img.as_raw(),
    }
}

/// The golden tests' comparison: a pixel differs when a channel differs by more than
/// `threshold`; no differing pixel is allowed (`strider::check`, the one implementation
/// `strider check` uses too).
pub fn golden_comparison(threshold: u8) -> strider::check::Comparison {
    strider::check::Comparison::Tolerance {
        threshold,
        budget: strider::check::Budget::Count(0),
    }
}

/// The number of pixels that differ by more than `threshold` in any channel; images of
/// different sizes differ in every pixel of the larger.
pub fn differing_pixels(expected: &RgbaImage, actual: &RgbaImage, threshold: u8) -> usize {
    match strider::check::compare_images(
        view(expected),
        view(actual),
        &golden_comparison(threshold),
    ) {
        Ok(d) => d.differing as usize,
        Err(_) => {
            let (a, b) = (
                expected.width() * expected.height(),
                actual.width() * actual.height(),
            );
            a.max(b) as usize
        }
    }
}

/// Writes `target/golden-diffs/<name>`: expected | difference | actual side by side
/// ([`strider::check::diff_image`]: each panel as wide as the wider image, white where an
/// image has no pixel; the difference panel red where a pixel differs by more than
/// `threshold`, a light grey of the actual image elsewhere). Returns the file's path.
pub fn write_diff(name: &str, expected: &RgbaImage, actual: &RgbaImage, threshold: u8) -> PathBuf {
    let img =
        strider::check::diff_image(view(expected), view(actual), &golden_comparison(threshold));
    let out = RgbaImage::from_raw(img.width, img.height, img.rgba)
        .unwrap_or_else(|| panic!("a diff image of the wrong length"));
    let dir = diff_dir();
    std::fs::create_dir_all(&dir)
        .unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    let path = dir.join(name);
    out.save(&path)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    path
}

/// The golden check of one image: `Ok` if `actual` matches `expected` (a reference PNG's
/// bytes) within `threshold` per channel in every pixel; otherwise the reason, with the
/// number of differing pixels and the diff image written by [`write_diff`] under `name`.
pub fn compare_png(
    name: &str,
    expected: &[u8],
    actual: &RgbaImage,
    threshold: u8,
) -> Result<(), String> {
    let expected = try_decode_png(expected).map_err(|e| format!("the reference: {e}"))?;
    match differing_pixels(&expected, actual, threshold) {
        0 => Ok(()),
        n => {
            let diff = write_diff(name, &expected, actual, threshold);
            let sizes = if expected.dimensions() == actual.dimensions() {
                String::new()
            } else {
                format!(
                    " (size {}x{}, expected {}x{})",
                    actual.width(),
                    actual.height(),
                    expected.width(),
                    expected.height()
                )
            };
            Err(format!(
                "{n} pixels differ by more than {threshold}{sizes}; see {}",
                diff.display()
            ))
        }
    }
}

// ---------------------------------------------------------------------------------------
// Property tests

/// The seed property tests use unless `PROPTEST_RNG_SEED` is set: the same cases on every
/// run and machine, so a failure is never a matter of chance.
pub const PROPTEST_SEED: u64 = 0x5354_5249_4445_5231;

/// proptest's configuration for `proptest! { #![proptest_config(..)] .. }`: `cases` cases
/// from the fixed [`PROPTEST_SEED`], unless the environment says otherwise —
/// `PROPTEST_CASES=20000` for a longer search, `PROPTEST_RNG_SEED=<u64>` for other cases
/// (proptest's own variables; the others it reads apply too). Failures are still saved to
/// and replayed from `tests/<file>.proptest-regressions`.
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    use proptest::test_runner::{Config, RngSeed};
    let mut config = Config::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        config.cases = cases;
    }
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = RngSeed::Fixed(PROPTEST_SEED);
    }
    config
}
