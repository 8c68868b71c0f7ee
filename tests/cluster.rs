//! Rendering on a cluster: the shard split (a property test), `render --shard`, `strider
//! join` (the same bytes as one render for APNG and GIF, the same frames for MP4) and the
//! job files of `strider plan`, checked for structure and run by emulating the variables
//! each scheduler sets (the real Slurm run is scripts/slurm_test.sh).

mod common;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{
    assert_success, files_in, have_program, proptest_config, scene_path, stderr, strider, TempDir,
};
use proptest::prelude::*;
use strider::pipeline::{shard_range, shard_ranges, ShardError};

// ---------------------------------------------------------------------------------------
// The split

proptest! {
    #![proptest_config(proptest_config(512))]

    #[test]
    fn shards_are_contiguous_covering_and_even(
        start in 0usize..5000,
        len in 1usize..3000,
        count_seed in 0usize..10_000,
    ) {
        let count = 1 + count_seed % len.min(80);
        let frames = start..start + len;
        let ranges = shard_ranges(frames.clone(), count).expect("a valid split");
        prop_assert_eq!(ranges.len(), count);
        prop_assert_eq!(ranges[0].start, frames.start);
        prop_assert_eq!(ranges[count - 1].end, frames.end);
        for w in ranges.windows(2) {
            prop_assert_eq!(w[0].end, w[1].start, "contiguous, no overlap");
        }
        let sizes: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
        let (lo, hi) = (sizes.iter().min().copied(), sizes.iter().max().copied());
        prop_assert!(lo.is_some_and(|l| l >= 1), "no empty shard: {:?}", sizes);
        prop_assert!(hi.zip(lo).is_some_and(|(h, l)| h - l <= 1), "sizes {:?}", sizes);
        prop_assert_eq!(sizes.iter().sum::<usize>(), len);
        for (i, r) in ranges.iter().enumerate() {
            prop_assert_eq!(&shard_range(frames.clone(), i, count).expect("shard"), r);
        }
        prop_assert!(
            matches!(shard_range(frames.clone(), count, count), Err(ShardError::IndexOutOfRange { .. })),
            "the index must be below the count"
        );
        prop_assert!(
            matches!(shard_range(frames.clone(), 0, len + 1), Err(ShardError::TooManyShards { .. })),
            "more shards than frames"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Helpers

const SIZE: &str = "160x120";

/// A strider command without any shard variable of the environment the tests run in.
fn cmd() -> Command {
    let mut c = strider();
    for v in [
        "STRIDER_SHARD_INDEX",
        "STRIDER_SHARD_COUNT",
        "JOB_COMPLETION_INDEX",
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_STEP",
    ] {
        c.env_remove(v);
    }
    c
}

fn run(args: &[&str]) -> Output {
    cmd().args(args).output().expect("strider runs")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

fn scene() -> PathBuf {
    scene_path("default.xml")
}

/// A one-process render of `frames` to `out` with `extra` flags.
fn render_whole(out: &Path, frames: &str, extra: &[&str]) {
    let sc = scene();
    let mut a = vec![
        "render",
        s(&sc),
        "-o",
        s(out),
        "--size",
        SIZE,
        "--frames",
        frames,
    ];
    a.extend_from_slice(extra);
    assert_success(&run(&a));
}

/// Renders `frames` as `n` shards (`--shard i/n`), shard i into `dirs[i % dirs.len()]`.
fn render_shards(dirs: &[PathBuf], frames: &str, n: usize, extra: &[&str]) {
    let sc = scene();
    for i in 0..n {
        let shard = format!("{i}/{n}");
        let dir = &dirs[i % dirs.len()];
        let mut a = vec![
            "render",
            s(&sc),
            "-o",
            s(dir),
            "--size",
            SIZE,
            "--frames",
            frames,
        ];
        a.extend_from_slice(&["--shard", &shard]);
        a.extend_from_slice(extra);
        assert_success(&run(&a));
    }
}

fn join(dirs: &[PathBuf], out: &Path, frames: &str, extra: &[&str]) -> Output {
    let sc = scene();
    let mut a = vec!["join", s(&sc)];
    for d in dirs {
        a.extend_from_slice(&["--from", s(d)]);
    }
    a.extend_from_slice(&["-o", s(out), "--size", SIZE, "--frames", frames]);
    a.extend_from_slice(extra);
    run(&a)
}

fn same_bytes(a: &Path, b: &Path) {
    let (x, y) = (std::fs::read(a).expect("a"), std::fs::read(b).expect("b"));
    assert!(
        x == y,
        "{} ({} bytes) and {} ({} bytes) differ",
        a.display(),
        x.len(),
        b.display(),
        y.len()
    );
}

fn png_frames(dir: &Path) -> Vec<String> {
    files_in(dir)
        .into_iter()
        .filter(|n| n.starts_with("frame_") && n.ends_with(".png"))
        .collect()
}

// ---------------------------------------------------------------------------------------
// render --shard and join

#[test]
fn shards_render_their_piece_with_absolute_frame_numbers() {
    let t = TempDir::new("cluster-piece");
    let d = t.join("frames");
    render_shards(std::slice::from_ref(&d), "3..14", 3, &[]);
    let names = png_frames(&d);
    let want: Vec<String> = (3..14).map(|i| format!("frame_{i:04}.png")).collect();
    assert_eq!(names, want);
    // Shard 1 of 3 of 3..14 alone: frames 7..11.
    let one = t.join("one");
    let sc = scene();
    let o = run(&[
        "render",
        s(&sc),
        "-o",
        s(&one),
        "--size",
        SIZE,
        "--frames",
        "3..14",
        "--shard",
        "1/3",
    ]);
    assert_success(&o);
    let want: Vec<String> = (7..11).map(|i| format!("frame_{i:04}.png")).collect();
    assert_eq!(png_frames(&one), want);
}

#[test]
fn three_shards_join_to_the_bytes_of_one_render() {
    let t = TempDir::new("cluster-join");
    let dirs: Vec<PathBuf> = (0..3).map(|i| t.join(format!("shard{i}"))).collect();
    render_shards(&dirs, "3..14", 3, &[]);
    for (ext, extra) in [("gif", &[][..]), ("apng", &["--loop", "2"][..])] {
        let whole = t.join(format!("whole.{ext}"));
        let joined = t.join(format!("joined.{ext}"));
        render_whole(&whole, "3..14", extra);
        let o = join(&dirs, &joined, "3..14", extra);
        assert_success(&o);
        same_bytes(&whole, &joined);
    }
}

#[test]
fn a_seamless_loop_joins_to_the_bytes_of_one_render() {
    // --cycles retimes the clip: the join takes the loop's frame count and rate.
    let t = TempDir::new("cluster-cycles");
    let d = t.join("frames");
    let sc = scene();
    for i in 0..4 {
        let shard = format!("{i}/4");
        assert_success(&run(&[
            "render",
            s(&sc),
            "-o",
            s(&d),
            "--size",
            SIZE,
            "--cycles",
            "1",
            "--shard",
            &shard,
        ]));
    }
    let whole = t.join("whole.gif");
    let joined = t.join("joined.gif");
    assert_success(&run(&[
        "render",
        s(&sc),
        "-o",
        s(&whole),
        "--size",
        SIZE,
        "--cycles",
        "1",
        "--loop",
        "3",
    ]));
    assert_success(&run(&[
        "join",
        s(&sc),
        "--from",
        s(&d),
        "-o",
        s(&joined),
        "--size",
        SIZE,
        "--cycles",
        "1",
        "--loop",
        "3",
    ]));
    same_bytes(&whole, &joined);
}

/// The decoded RGB frames of an MP4.
fn mp4_frames(path: &Path) -> Vec<u8> {
    let o = Command::new("ffmpeg")
        .args([
            "-v",
            "error",
            "-i",
            s(path),
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-",
        ])
        .output()
        .expect("ffmpeg runs");
    assert!(o.status.success(), "ffmpeg: {}", stderr(&o));
    o.stdout
}

#[test]
fn an_mp4_join_has_the_frames_of_one_render() {
    if !have_program("ffmpeg") {
        eprintln!("skipped: ffmpeg not installed");
        return;
    }
    let t = TempDir::new("cluster-mp4");
    let dirs: Vec<PathBuf> = (0..2).map(|i| t.join(format!("shard{i}"))).collect();
    render_shards(&dirs, "0..9", 3, &[]);
    let whole = t.join("whole.mp4");
    let joined = t.join("joined.mp4");
    render_whole(&whole, "0..9", &[]);
    assert_success(&join(&dirs, &joined, "0..9", &[]));
    let (a, b) = (mp4_frames(&whole), mp4_frames(&joined));
    assert_eq!(a.len(), 9 * 160 * 120 * 3, "nine frames");
    for (k, (x, y)) in a
        .chunks(160 * 120 * 3)
        .zip(b.chunks(160 * 120 * 3))
        .enumerate()
    {
        assert!(x == y, "decoded frame {k} differs");
    }
    assert_eq!(a.len(), b.len());
}

// ---------------------------------------------------------------------------------------
// Bad input

fn fails_with(o: &Output, code: i32, needle: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(code), "exit code; stderr: {e}");
    assert!(e.contains(needle), "expected `{needle}` in: {e}");
}

#[test]
fn bad_shards_are_usage_errors_that_write_nothing() {
    let t = TempDir::new("cluster-bad-shard");
    let out = t.join("frames");
    let sc = scene();
    let r = |shard: &str, frames: &str| {
        run(&[
            "render",
            s(&sc),
            "-o",
            s(&out),
            "--size",
            SIZE,
            "--frames",
            frames,
            "--shard",
            shard,
        ])
    };
    fails_with(
        &r("3/3", "0..10"),
        2,
        "--shard 3/3: the shard index must be in 0..3",
    );
    fails_with(&r("0/0", "0..10"), 2, "the shard count must be at least 1");
    fails_with(&r("1-3", "0..10"), 2, "expected I/N");
    fails_with(&r("0/4", "0..3"), 2, "4 shards for 3 frame(s) (0..3)");
    fails_with(&r("auto", "0..10"), 2, "no shard index in the environment");
    let o = cmd()
        .args([
            "render",
            s(&sc),
            "-o",
            s(&out),
            "--frames",
            "0..10",
            "--shard",
            "auto",
        ])
        .env("JOB_COMPLETION_INDEX", "1")
        .output()
        .expect("runs");
    fails_with(
        &o,
        2,
        "JOB_COMPLETION_INDEX gives the shard index but nothing gives the count",
    );
    let o = cmd()
        .args([
            "render",
            s(&sc),
            "-o",
            s(&out),
            "--frames",
            "0..10",
            "--shard",
            "auto",
        ])
        .env("STRIDER_SHARD_INDEX", "5")
        .env("STRIDER_SHARD_COUNT", "5")
        .output()
        .expect("runs");
    fails_with(&o, 2, "--shard 5/5: the shard index must be in 0..5");
    let gif = t.join("x.gif");
    fails_with(
        &run(&[
            "render",
            s(&sc),
            "-o",
            s(&gif),
            "--frames",
            "0..10",
            "--shard",
            "0/2",
        ]),
        2,
        "a shard writes PNG frames into a directory",
    );
    fails_with(
        &run(&[
            "render",
            s(&sc),
            "-o",
            s(&out),
            "--frames",
            "0..10",
            "--shard",
            "0/2",
            "--clean",
        ]),
        2,
        "--clean with --shard",
    );
    assert!(
        files_in(&t).is_empty(),
        "nothing written: {:?}",
        files_in(&t)
    );
}

#[test]
fn join_refuses_missing_frames_foreign_sizes_and_broken_files_and_writes_nothing() {
    let t = TempDir::new("cluster-bad-join");
    let d = t.join("frames");
    render_shards(std::slice::from_ref(&d), "0..8", 2, &[]);
    let out = t.join("clip.gif");
    let no_output = || {
        assert!(!out.exists(), "no clip");
        assert!(
            files_in(&t).iter().all(|n| n == "frames" || n == "other"),
            "no temporaries: {:?}",
            files_in(&t)
        );
    };
    // Missing: the whole clip is 0..10, the shards rendered 0..8.
    fails_with(
        &join(std::slice::from_ref(&d), &out, "0..10", &[]),
        1,
        "2 of the 10 frames of 0..10 are missing from",
    );
    let o = join(std::slice::from_ref(&d), &out, "0..10", &[]);
    assert!(stderr(&o).contains("frame(s) 8..10"), "{}", stderr(&o));
    no_output();
    // A frame of another size.
    let other = t.join("other");
    let sc = scene();
    assert_success(&run(&[
        "render",
        s(&sc),
        "-o",
        s(&other),
        "--size",
        "96x72",
        "--frames",
        "3",
    ]));
    std::fs::copy(other.join("frame_0003.png"), d.join("frame_0003.png")).expect("copy");
    let o = join(std::slice::from_ref(&d), &out, "0..8", &[]);
    fails_with(
        &o,
        1,
        "frame_0003.png: the frame is 96×72 but the clip is 160×120",
    );
    no_output();
    // Not a PNG.
    std::fs::write(d.join("frame_0003.png"), b"not a png").expect("write");
    fails_with(
        &join(std::slice::from_ref(&d), &out, "0..8", &[]),
        1,
        "frame_0003.png: not a readable PNG",
    );
    no_output();
    // Not a clip, not a directory.
    fails_with(
        &join(std::slice::from_ref(&d), &t.join("dir"), "0..8", &[]),
        2,
        "join writes one clip file",
    );
    fails_with(
        &join(&[t.join("nowhere")], &out, "0..8", &[]),
        1,
        "nowhere: not a directory",
    );
    no_output();
}

// ---------------------------------------------------------------------------------------
// plan: the job files

/// A minimal JSON reader (objects, arrays, strings, integers, booleans, null), strict
/// enough to reject what a JSON parser would.
#[derive(Debug, Clone, PartialEq)]
enum Json {
    Obj(Vec<(String, Json)>),
    Arr(Vec<Json>),
    Str(String),
    Num(i64),
    Bool(bool),
    Null,
}

impl Json {
    fn parse(text: &str) -> Result<Json, String> {
        let b = text.as_bytes();
        let mut i = 0;
        let v = value(b, &mut i)?;
        ws(b, &mut i);
        if i != b.len() {
            return Err(format!("trailing text at byte {i}"));
        }
        Ok(v)
    }
    fn get(&self, key: &str) -> Option<&Json> {
        match self {
            Json::Obj(kv) => kv.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
    fn str(&self) -> Option<&str> {
        match self {
            Json::Str(s) => Some(s),
            _ => None,
        }
    }
    fn num(&self) -> Option<i64> {
        match self {
            Json::Num(n) => Some(*n),
            _ => None,
        }
    }
}

fn ws(b: &[u8], i: &mut usize) {
    while *i < b.len() && b" \t\r\n".contains(&b[*i]) {
        *i += 1;
    }
}

fn value(b: &[u8], i: &mut usize) -> Result<Json, String> {
    ws(b, i);
    let lit = |i: &mut usize, word: &str, v: Json| {
        if b[*i..].starts_with(word.as_bytes()) {
            *i += word.len();
            Ok(v)
        } else {
            Err(format!("bad literal at byte {i}"))
        }
    };
    match b.get(*i) {
        Some(b'{') => {
            *i += 1;
            let mut kv = Vec::new();
            ws(b, i);
            if b.get(*i) == Some(&b'}') {
                *i += 1;
                return Ok(Json::Obj(kv));
            }
            loop {
                ws(b, i);
                let Json::Str(k) = value(b, i)? else {
                    return Err(format!("object key is not a string at byte {i}"));
                };
                ws(b, i);
                if b.get(*i) != Some(&b':') {
                    return Err(format!("expected `:` at byte {i}"));
                }
                *i += 1;
                kv.push((k, value(b, i)?));
                ws(b, i);
                match b.get(*i) {
                    Some(b',') => *i += 1,
                    Some(b'}') => {
                        *i += 1;
                        return Ok(Json::Obj(kv));
                    }
                    _ => return Err(format!("expected `,` or `}}` at byte {i}")),
                }
            }
        }
        Some(b'[') => {
            *i += 1;
            let mut v = Vec::new();
            ws(b, i);
            if b.get(*i) == Some(&b']') {
                *i += 1;
                return Ok(Json::Arr(v));
            }
            loop {
                v.push(value(b, i)?);
                ws(b, i);
                match b.get(*i) {
                    Some(b',') => *i += 1,
                    Some(b']') => {
                        *i += 1;
                        return Ok(Json::Arr(v));
                    }
                    _ => return Err(format!("expected `,` or `]` at byte {i}")),
                }
            }
        }
        Some(b'"') => {
            *i += 1;
            let mut out = String::new();
            loop {
                match b.get(*i) {
                    None => return Err("unterminated string".into()),
                    Some(b'"') => {
                        *i += 1;
                        return Ok(Json::Str(out));
                    }
                    Some(b'\\') => {
                        let c = match b.get(*i + 1) {
                            Some(b'"') => '"',
                            Some(b'\\') => '\\',
                            Some(b'/') => '/',
                            Some(b'n') => '\n',
                            Some(b't') => '\t',
                            Some(b'r') => '\r',
                            _ => return Err(format!("unsupported escape at byte {i}")),
                        };
                        out.push(c);
                        *i += 2;
                    }
                    Some(&c) if c < 0x20 => return Err("control character in string".into()),
                    Some(_) => {
                        let rest = std::str::from_utf8(&b[*i..]).map_err(|e| e.to_string())?;
                        let ch = rest.chars().next().ok_or("empty")?;
                        out.push(ch);
                        *i += ch.len_utf8();
                    }
                }
            }
        }
        Some(b't') => lit(i, "true", Json::Bool(true)),
        Some(b'f') => lit(i, "false", Json::Bool(false)),
        Some(b'n') => lit(i, "null", Json::Null),
        Some(c) if c.is_ascii_digit() || *c == b'-' => {
            let start = *i;
            *i += 1;
            while *i < b.len() && b[*i].is_ascii_digit() {
                *i += 1;
            }
            std::str::from_utf8(&b[start..*i])
                .ok()
                .and_then(|t| t.parse().ok())
                .map(Json::Num)
                .ok_or_else(|| format!("bad number at byte {start}"))
        }
        _ => Err(format!("unexpected input at byte {i}")),
    }
}

#[test]
fn the_json_reader_is_strict() {
    assert!(Json::parse(r#"{"a": [1, "x\"y", true, null]}"#).is_ok());
    for bad in [r#"{"a": 1,}"#, "[1 2]", r#"{"a" 1}"#, "[1]x", r#""abc"#] {
        assert!(Json::parse(bad).is_err(), "{bad}");
    }
}

fn plan(dir: &Path, target: &str, shards: &str, extra: &[&str]) -> (Output, PathBuf) {
    let file = dir.join(format!("job.{target}"));
    let sc = scene();
    let bin = env!("CARGO_BIN_EXE_strider");
    let mut a = vec![
        "plan",
        s(&sc),
        "--shards",
        shards,
        "--for",
        target,
        "-o",
        s(&file),
        "--bin",
        bin,
        "--size",
        SIZE,
        "--frames",
        "2..13",
    ];
    a.extend_from_slice(extra);
    let o = cmd().current_dir(dir).args(&a).output().expect("plan runs");
    (o, file)
}

/// The join of `dir/frames` into `dir/<clip>`, compared with one render of 2..13.
fn check_clip(dir: &Path, clip: &str) {
    let whole = dir.join(format!("whole-{clip}"));
    render_whole(&whole, "2..13", &[]);
    same_bytes(&whole, &dir.join(clip));
}

fn parse_range(r: &str) -> Range<usize> {
    let (a, b) = r.split_once("..").expect("A..B");
    a.parse().expect("A")..b.parse().expect("B")
}

#[test]
fn plan_prints_the_ranges() {
    let t = TempDir::new("cluster-plan-print");
    let (o, file) = plan(&t, "github", "3", &[]);
    assert_success(&o);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    for line in [
        "shard 0/3: frames 2..6 (4 frames)",
        "shard 1/3: frames 6..10 (4 frames)",
        "shard 2/3: frames 10..13 (3 frames)",
    ] {
        assert!(out.contains(line), "`{line}` in:\n{out}");
    }
    assert!(file.is_file());
    // More shards than frames: a usage error, no job file.
    let (o, file) = plan(&t, "slurm", "12", &[]);
    fails_with(
        &o,
        2,
        "--shards 12: more shards than the 11 frame(s) of 2..13",
    );
    assert!(!file.exists());
    let (o, _) = plan(&t, "slurm", "0", &[]);
    fails_with(&o, 2, "--shards 0");
}

#[test]
fn the_github_matrix_is_json_whose_shards_join_to_one_render() {
    let t = TempDir::new("cluster-plan-github");
    let (o, file) = plan(&t, "github", "4", &["--clip", "clip.apng"]);
    assert_success(&o);
    let text = std::fs::read_to_string(&file).expect("matrix");
    let json = Json::parse(&text).unwrap_or_else(|e| panic!("{e}:\n{text}"));
    let Some(Json::Arr(rows)) = json.get("include") else {
        panic!("no include list:\n{text}");
    };
    assert_eq!(rows.len(), 4);
    let mut next = 2;
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.get("index").and_then(Json::num), Some(i as i64));
        assert_eq!(row.get("count").and_then(Json::num), Some(4));
        assert_eq!(
            row.get("shard").and_then(Json::str),
            Some(format!("{i}/4").as_str())
        );
        let r = parse_range(row.get("frames").and_then(Json::str).expect("frames"));
        assert_eq!(r.start, next, "contiguous");
        next = r.end;
        // A matrix job: its values in the environment, `--shard auto`.
        let sc = scene();
        let o = cmd()
            .current_dir(&t)
            .args([
                "render",
                s(&sc),
                "-o",
                "frames",
                "--size",
                SIZE,
                "--frames",
                "2..13",
            ])
            .args(["--shard", "auto"])
            .env("STRIDER_SHARD_INDEX", i.to_string())
            .env("STRIDER_SHARD_COUNT", "4")
            .output()
            .expect("runs");
        assert_success(&o);
        assert!(
            stderr(&o).contains(&format!("rendered {} frames", r.len())),
            "{}",
            stderr(&o)
        );
    }
    assert_eq!(next, 13, "covering");
    let frames = t.join("frames");
    assert_success(&join(&[frames], &t.join("clip.apng"), "2..13", &[]));
    check_clip(&t, "clip.apng");
}

#[test]
fn the_kubernetes_manifest_is_an_indexed_job_whose_pods_join_to_one_render() {
    let t = TempDir::new("cluster-plan-k8s");
    let (o, file) = plan(&t, "kubernetes", "3", &[]);
    assert_success(&o);
    let text = std::fs::read_to_string(&file).expect("manifest");
    let lines: Vec<&str> = text.lines().collect();
    for l in &lines {
        assert!(!l.contains('\t'), "no tabs in YAML: {l:?}");
        let indent = l.len() - l.trim_start().len();
        assert!(indent % 2 == 0, "two-space indents: {l:?}");
    }
    let value = |key: &str| -> String {
        let k = format!("{key}:");
        lines
            .iter()
            .find_map(|l| {
                let t = l.trim_start().trim_start_matches("- ");
                t.strip_prefix(&k).map(|v| v.trim().to_string())
            })
            .unwrap_or_else(|| panic!("no `{key}:` in:\n{text}"))
    };
    assert_eq!(value("apiVersion"), "batch/v1");
    assert_eq!(value("kind"), "Job");
    assert_eq!(value("completionMode"), "Indexed");
    assert_eq!(value("completions"), "3");
    assert_eq!(value("parallelism"), "3");
    assert_eq!(value("restartPolicy"), "Never");
    assert_eq!(value("name"), "strider");
    // The key order of the nesting: spec → template → spec → containers.
    let pos = |needle: &str| text.find(needle).unwrap_or_else(|| panic!("{needle}"));
    assert!(pos("\nspec:\n") < pos("\n  template:\n"));
    assert!(pos("\n  template:\n") < pos("\n    spec:\n"));
    assert!(pos("\n    spec:\n") < pos("\n      containers:\n"));
    let Json::Arr(command) = Json::parse(&value("command")).expect("a JSON flow list") else {
        panic!("command is not a list");
    };
    let command: Vec<String> = command
        .iter()
        .map(|c| c.str().expect("strings").to_string())
        .collect();
    assert_eq!(
        &command[1..3],
        ["render".to_string(), s(&scene()).to_string()]
    );
    assert_eq!(&command[command.len() - 2..], ["--shard", "auto"]);
    // The env entry STRIDER_SHARD_COUNT: "3".
    let env_at = lines
        .iter()
        .position(|l| l.trim() == "- name: STRIDER_SHARD_COUNT")
        .expect("STRIDER_SHARD_COUNT env");
    assert_eq!(lines[env_at + 1].trim(), "value: \"3\"");
    // Emulate the pods: each with its JOB_COMPLETION_INDEX, in the working directory.
    for i in 0..3 {
        let mut c = cmd();
        c.current_dir(&t).args(&command[1..]);
        c.env("JOB_COMPLETION_INDEX", i.to_string())
            .env("STRIDER_SHARD_COUNT", "3");
        assert_success(&c.output().expect("pod runs"));
    }
    assert_eq!(png_frames(&t.join("frames")).len(), 11);
    let frames = t.join("frames");
    assert_success(&join(&[frames], &t.join("clip.gif"), "2..13", &[]));
    check_clip(&t, "clip.gif");
}

#[test]
fn the_slurm_script_submits_an_array_and_a_dependent_join_that_make_one_render() {
    let t = TempDir::new("cluster-plan-slurm");
    let (o, file) = plan(&t, "slurm", "3", &[]);
    assert_success(&o);
    let text = std::fs::read_to_string(&file).expect("script");
    assert!(text.starts_with("#!/bin/sh\n"));
    assert!(text.contains("\n#SBATCH --array=0-2\n"), "{text}");
    assert!(
        text.contains("sbatch --parsable --dependency=afterok:\"$array_id\""),
        "{text}"
    );
    if have_program("sh") || Path::new("/bin/sh").exists() {
        let o = Command::new("sh")
            .arg("-n")
            .arg(&file)
            .output()
            .expect("sh -n");
        assert!(o.status.success(), "sh -n: {}", stderr(&o));
    }
    // The two batch scripts' commands: `exec strider render …` and `exec strider join …`.
    let execs: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("exec "))
        .collect();
    assert_eq!(execs.len(), 2, "{text}");
    assert!(execs[0].contains(" render ") && execs[0].ends_with("--shard auto"));
    assert!(execs[1].contains(" join "));
    // Emulate the array's tasks, then the join job, through the shell as Slurm would.
    let shell = |line: &str, env: &[(&str, String)]| {
        let mut c = Command::new("sh");
        c.current_dir(&t).arg("-c").arg(line);
        for v in [
            "STRIDER_SHARD_INDEX",
            "STRIDER_SHARD_COUNT",
            "JOB_COMPLETION_INDEX",
        ] {
            c.env_remove(v);
        }
        for (k, v) in env {
            c.env(k, v);
        }
        let o = c.output().expect("sh runs");
        assert!(o.status.success(), "{line}: {}", stderr(&o));
    };
    for i in 0..3 {
        shell(
            execs[0],
            &[
                ("SLURM_ARRAY_TASK_ID", i.to_string()),
                ("SLURM_ARRAY_TASK_COUNT", "3".to_string()),
                ("SLURM_ARRAY_TASK_MIN", "0".to_string()),
                ("SLURM_ARRAY_TASK_STEP", "1".to_string()),
            ],
        );
    }
    shell(execs[1], &[]);
    check_clip(&t, "clip.gif");
}
