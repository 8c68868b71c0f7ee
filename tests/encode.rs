//! Integration tests for the output encoders.

use std::path::{Path, PathBuf};
use std::process::Command;

use rayon::prelude::*;
use strider::encode::{
    encode_png, open_sink, ApngSink, EncodeError, Frame, FrameSink, GifSink, Mp4Sink, OutputFormat,
    PngSequenceSink, SheetOptions, SheetSink, SinkOptions,
};
use tiny_skia::{Color, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// A fresh, empty directory for one test under Cargo's per-target temporary directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("encode-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    };
    names.sort();
    names
}

/// A stick figure over a flat background: anti-aliased round-capped strokes whose pose
/// depends on `t`, like the renderer's output.
fn figure(width: u32, height: u32, t: f32, anti_alias: bool) -> Pixmap {
    let mut p = Pixmap::new(width, height).expect("pixmap");
    p.fill(Color::from_rgba8(245, 244, 238, 255));
    let s = height as f32 / 480.0;
    let cx = width as f32 * (0.3 + 0.4 * t);
    let swing = (t * std::f32::consts::TAU).sin() * 60.0 * s;
    let hip = (cx, 260.0 * s);
    let neck = (cx, 120.0 * s);
    let limbs: [&[(f32, f32)]; 5] = [
        &[hip, neck],
        &[hip, (cx + swing * 0.5, 360.0 * s), (cx + swing, 450.0 * s)],
        &[hip, (cx - swing * 0.5, 360.0 * s), (cx - swing, 450.0 * s)],
        &[
            neck,
            (cx - swing * 0.6, 190.0 * s),
            (cx - swing * 0.8, 250.0 * s),
        ],
        &[
            neck,
            (cx + swing * 0.6, 190.0 * s),
            (cx + swing * 0.8, 250.0 * s),
        ],
    ];
    let colours = [
        [40, 60, 90],
        [200, 80, 60],
        [60, 140, 200],
        [200, 80, 60],
        [60, 140, 200],
    ];
    for (limb, c) in limbs.iter().zip(colours) {
        let mut pb = PathBuilder::new();
        pb.move_to(limb[0].0, limb[0].1);
        for pt in &limb[1..] {
            pb.line_to(pt.0, pt.1);
        }
        let path = pb.finish().expect("path");
        let mut paint = Paint::default();
        paint.set_color_rgba8(c[0], c[1], c[2], 255);
        paint.anti_alias = anti_alias;
        let stroke = Stroke {
            width: 9.0 * s,
            line_cap: LineCap::Round,
            ..Stroke::default()
        };
        p.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
    let head = PathBuilder::from_circle(neck.0, neck.1 - 35.0 * s, 28.0 * s).expect("circle");
    let mut paint = Paint::default();
    paint.set_color_rgba8(40, 60, 90, 255);
    paint.anti_alias = anti_alias;
    p.fill_path(
        &head,
        &paint,
        tiny_skia::FillRule::Winding,
        Transform::identity(),
        None,
    );
    p
}

/// A smooth two-axis gradient with a figure on it (far more than 256 colours).
fn gradient(width: u32, height: u32, t: f32) -> Pixmap {
    let mut p = figure(width, height, t, true);
    let data = p.data_mut();
    for y in 0..height {
        for x in 0..width {
            let i = ((y * width + x) * 4) as usize;
            if data[i] == 245 && data[i + 1] == 244 {
                data[i] = (x * 255 / width) as u8;
                data[i + 1] = (y * 255 / height) as u8;
                data[i + 2] = (((x + y) * 127) / (width + height) + 64) as u8;
            }
        }
    }
    p
}

fn clip(n: u32, w: u32, h: u32) -> Vec<Pixmap> {
    (0..n)
        .map(|i| figure(w, h, i as f32 / n as f32, true))
        .collect()
}

fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!(info.color_type, png::ColorType::Rgba);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Decodes every GIF frame composited onto the canvas (disposal "keep"), as RGBA.
fn decode_gif(path: &Path) -> (Vec<Vec<u8>>, Vec<u16>, Vec<u8>) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let file = std::fs::File::open(path).expect("open gif");
    let mut dec = opts.read_info(file).expect("gif header");
    let (w, h) = (usize::from(dec.width()), usize::from(dec.height()));
    let palette = dec.global_palette().map(|p| p.to_vec()).unwrap_or_default();
    let mut canvas = vec![0u8; w * h * 4];
    let mut frames = Vec::new();
    let mut delays = Vec::new();
    while let Some(f) = dec.read_next_frame().expect("gif frame") {
        let (fl, ft, fw) = (
            usize::from(f.left),
            usize::from(f.top),
            usize::from(f.width),
        );
        for (row, src) in f.buffer.chunks_exact(fw * 4).enumerate() {
            let dst = ((ft + row) * w + fl) * 4;
            canvas[dst..dst + fw * 4].copy_from_slice(src);
        }
        frames.push(canvas.clone());
        delays.push(f.delay);
    }
    (frames, delays, palette)
}

fn max_and_mean_error(a: &[u8], b: &[u8]) -> (u8, f64) {
    let mut max = 0u8;
    let mut sum = 0u64;
    let mut n = 0u64;
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for c in 0..3 {
            let d = pa[c].abs_diff(pb[c]);
            max = max.max(d);
            sum += u64::from(d);
            n += 1;
        }
    }
    (max, sum as f64 / n as f64)
}

fn have(program: &str) -> bool {
    Command::new(program)
        .arg("-version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

#[test]
fn png_round_trip_is_lossless() {
    for (w, h) in [(640, 480), (33, 17)] {
        let p = figure(w, h, 0.3, true);
        let mut out = Vec::new();
        encode_png(&Frame::from_pixmap(&p), &mut out).expect("encode");
        let (dw, dh, pixels) = decode_png(&out);
        assert_eq!((dw, dh), (w, h));
        assert_eq!(pixels, p.data());
    }
}

#[test]
fn sequence_names_frames_and_leaves_no_temporaries() {
    let dir = scratch("sequence").join("out");
    let frames = clip(12, 64, 48);
    let sink = PngSequenceSink::new(&dir).expect("sink");
    // Many workers, any order.
    (0..12u32)
        .into_par_iter()
        .rev()
        .try_for_each(|i| sink.write(i, &Frame::from_pixmap(&frames[i as usize])))
        .expect("write");
    sink.write(12345, &Frame::from_pixmap(&frames[0]))
        .expect("wide index");
    let stats = sink.finish().expect("finish");
    assert_eq!(stats.frames, 13);
    assert!(stats.encode_seconds > 0.0 && stats.write_seconds > 0.0);
    let mut expected: Vec<String> = (0..12).map(|i| format!("frame_{i:04}.png")).collect();
    expected.push("frame_12345.png".into());
    expected.sort();
    assert_eq!(listing(&dir), expected);
    let bytes = std::fs::read(dir.join("frame_0007.png")).expect("read");
    assert_eq!(decode_png(&bytes).2, frames[7].data());
}

#[test]
fn sequence_is_identical_for_any_thread_count() {
    let base = scratch("sequence-threads");
    let frames = clip(8, 96, 64);
    let mut outputs = Vec::new();
    for threads in [1, 2] {
        let dir = base.join(format!("t{threads}"));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let sink = PngSequenceSink::new(&dir).expect("sink");
        pool.install(|| {
            (0..8u32)
                .into_par_iter()
                .try_for_each(|i| sink.write(i, &Frame::from_pixmap(&frames[i as usize])))
        })
        .expect("write");
        sink.finish().expect("finish");
        let files: Vec<Vec<u8>> = listing(&dir)
            .iter()
            .map(|n| std::fs::read(dir.join(n)).expect("read"))
            .collect();
        outputs.push(files);
    }
    assert_eq!(outputs[0], outputs[1]);
}

#[test]
fn aborted_sequence_leaves_nothing() {
    let base = scratch("sequence-abort");
    let dir = base.join("out");
    let frames = clip(3, 32, 32);
    let sink = PngSequenceSink::new(&dir).expect("sink");
    sink.write(0, &Frame::from_pixmap(&frames[0]))
        .expect("write");
    sink.write(1, &Frame::from_pixmap(&frames[1]))
        .expect("write");
    sink.abort();
    assert!(!dir.exists(), "the directory the sink created is removed");
    assert!(matches!(
        sink.write(2, &Frame::from_pixmap(&frames[2])),
        Err(EncodeError::Closed { .. })
    ));
    assert!(listing(&base).is_empty());

    // cleanup() only removes temporaries, and closes the sink.
    let sink = PngSequenceSink::new(&dir).expect("sink");
    sink.write(0, &Frame::from_pixmap(&frames[0]))
        .expect("write");
    sink.cleanup();
    assert_eq!(listing(&dir), ["frame_0000.png"]);
}

#[test]
fn aborted_file_sinks_leave_nothing() {
    let dir = scratch("file-abort");
    let frames = clip(4, 64, 48);
    let f = |i: usize| Frame::from_pixmap(&frames[i]);
    let mut sinks: Vec<Box<dyn FrameSink>> = vec![
        Box::new(ApngSink::new(dir.join("a.apng"), 24.0, 0, 4).expect("apng")),
        Box::new(GifSink::new(dir.join("a.gif"), 24.0, &[f(0), f(3)]).expect("gif")),
        Box::new(SheetSink::new(dir.join("a.png"), SheetOptions::default()).expect("sheet")),
    ];
    if have("ffmpeg") {
        sinks.push(Box::new(
            Mp4Sink::new(dir.join("a.mp4"), 24.0).expect("mp4"),
        ));
    } else {
        eprintln!("mp4 part skipped: ffmpeg not installed");
    }
    for sink in &sinks {
        sink.write(0, &f(0)).expect("write");
        sink.write(1, &f(1)).expect("write");
        sink.write(3, &f(3)).expect("write out of order");
    }
    assert!(!listing(&dir).is_empty(), "temporaries exist while writing");
    for sink in &sinks {
        sink.abort();
        sink.abort();
    }
    assert!(listing(&dir).is_empty(), "left: {:?}", listing(&dir));
}

#[test]
fn blocked_paths_give_clear_errors() {
    let dir = scratch("blocked");
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").expect("write");
    let frame_px = figure(16, 16, 0.0, true);
    let frame = Frame::from_pixmap(&frame_px);

    let err = PngSequenceSink::new(&file).expect_err("file as directory");
    assert!(matches!(err, EncodeError::NotADirectory { .. }), "{err}");
    assert!(err.to_string().contains("a-file"), "{err}");

    let err = PngSequenceSink::new(file.join("sub")).expect_err("below a file");
    assert!(matches!(err, EncodeError::NotADirectory { .. }), "{err}");

    let err = GifSink::new(file.join("x.gif"), 10.0, &[frame]).expect_err("parent is a file");
    assert!(matches!(err, EncodeError::NotADirectory { .. }), "{err}");

    let err = ApngSink::new(&dir, 10.0, 0, 1).expect_err("directory as file");
    assert!(matches!(err, EncodeError::IsADirectory { .. }), "{err}");

    if cfg!(target_os = "linux") {
        // Root ignores permission bits, but nobody can create directories in /proc.
        let err = PngSequenceSink::new("/proc/strider-no-such/out").expect_err("unwritable");
        assert!(
            matches!(err, EncodeError::UnwritableDirectory { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("/proc/strider-no-such"), "{err}");
    }

    let err = Mp4Sink::with_options(
        dir.join("x.mp4"),
        10.0,
        0,
        &strider::encode::Mp4Options {
            ffmpeg: "strider-no-such-ffmpeg".into(),
            ..Default::default()
        },
    )
    .expect_err("missing ffmpeg");
    assert!(matches!(err, EncodeError::FfmpegMissing { .. }), "{err}");
    assert!(err.to_string().contains("install"), "{err}");
}

#[test]
fn apng_has_frame_count_delays_and_pixels() {
    let dir = scratch("apng");
    let path = dir.join("walk.apng");
    let frames = clip(5, 80, 60);
    let sink = ApngSink::new(&path, 25.0, 10, 5).expect("sink");
    // Out of order: 12 waits for 10 and 11.
    for i in [12u32, 10, 11, 14, 13] {
        sink.write(i, &Frame::from_pixmap(&frames[(i - 10) as usize]))
            .expect("write");
    }
    let stats = sink.finish().expect("finish");
    assert!(stats.bytes_written > 0);
    assert_eq!(listing(&dir), ["walk.apng"]);

    let file = std::fs::File::open(&path).expect("open");
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("header");
    let actl = reader.info().animation_control.expect("animated");
    assert_eq!(actl.num_frames, 5);
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    for expected in &frames {
        reader.next_frame(&mut buf).expect("frame");
        let fc = reader.info().frame_control.expect("fcTL");
        assert_eq!((fc.delay_num, fc.delay_den), (1, 25));
        assert_eq!(&buf[..], expected.data());
    }
    assert!(reader.next_frame(&mut buf).is_err(), "exactly 5 frames");
}

/// Feeds `frames` (numbered from 0) to `sink` from a pool of `threads`, in index order
/// or reversed (rayon splits the range, so threads interleave), and finishes it.
fn feed_concurrently(sink: &dyn FrameSink, frames: &[Pixmap], threads: usize, reverse: bool) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let n = frames.len() as u32;
    let write = |i: u32| sink.write(i, &Frame::from_pixmap(&frames[i as usize]));
    pool.install(|| {
        if reverse {
            (0..n).into_par_iter().rev().try_for_each(write)
        } else {
            (0..n).into_par_iter().try_for_each(write)
        }
    })
    .expect("write");
    sink.finish().expect("finish");
}

/// The png crate's own APNG writer, with the sink's settings: the reference for its bytes.
fn png_crate_apng(frames: &[Pixmap], fps: u16) -> Vec<u8> {
    let (w, h) = (frames[0].width(), frames[0].height());
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    enc.set_filter(png::Filter::Adaptive);
    enc.set_animated(frames.len() as u32, 0).expect("animated");
    enc.set_frame_delay(1, fps).expect("delay");
    let mut writer = enc.write_header().expect("header");
    for f in frames {
        writer.write_image_data(f.data()).expect("frame");
    }
    writer.finish().expect("finish");
    out
}

#[test]
fn apng_is_the_png_crates_apng_for_any_thread_count_and_order() {
    let dir = scratch("apng-order");
    let frames: Vec<Pixmap> = (0..7)
        .map(|i| figure(96, 72, i as f32 / 7.0, true))
        .collect();
    let reference = png_crate_apng(&frames, 30);
    // Frames are compressed by whichever thread delivers them and written in turn.
    for (threads, reverse) in [(1, false), (1, true), (2, true), (4, false)] {
        let path = dir.join(format!("t{threads}-{reverse}.apng"));
        let sink = ApngSink::new(&path, 30.0, 0, 7).expect("sink");
        feed_concurrently(&sink, &frames, threads, reverse);
        assert!(
            std::fs::read(&path).expect("apng") == reference,
            "{threads} threads, reverse {reverse}: not the png crate's bytes"
        );
    }
}

#[test]
fn apng_with_missing_frames_fails_and_cleans_up() {
    let dir = scratch("apng-missing");
    let frames = clip(2, 16, 16);
    let sink = ApngSink::new(dir.join("x.apng"), 10.0, 0, 3).expect("sink");
    sink.write(0, &Frame::from_pixmap(&frames[0]))
        .expect("write");
    sink.write(1, &Frame::from_pixmap(&frames[1]))
        .expect("write");
    let err = sink.finish().expect_err("one frame short");
    assert!(
        matches!(
            err,
            EncodeError::MissingFrames {
                missing: 1,
                first: 2,
                ..
            }
        ),
        "{err}"
    );
    assert!(listing(&dir).is_empty());
}

#[test]
fn gif_with_few_colours_is_exact() {
    let dir = scratch("gif-exact");
    let path = dir.join("flat.gif");
    let frames: Vec<Pixmap> = (0..6)
        .map(|i| figure(120, 90, i as f32 / 6.0, false))
        .collect();
    // Frames 0 and 3 have swing 0 (legs cover arms): sample frames that show every colour.
    let samples = [
        Frame::from_pixmap(&frames[1]),
        Frame::from_pixmap(&frames[4]),
    ];
    let sink = GifSink::new(&path, 20.0, &samples).expect("sink");
    assert!(sink.palette().colors().len() <= 8);
    let sink_palette = sink.palette().colors().to_vec();
    for (i, f) in frames.iter().enumerate() {
        sink.write(i as u32, &Frame::from_pixmap(f)).expect("write");
    }
    sink.finish().expect("finish");
    let (decoded, delays, _) = decode_gif(&path);
    assert_eq!(decoded.len(), 6);
    assert_eq!(delays, [5; 6], "20 fps = 5/100 s");
    for (d, f) in decoded.iter().zip(&frames) {
        let (max, mean) = max_and_mean_error(d, f.data());
        let first_bad = d
            .chunks_exact(4)
            .zip(f.data().chunks_exact(4))
            .position(|(a, b)| a[..3] != b[..3]);
        assert_eq!(
            max, 0,
            "mean {mean}, first bad pixel {first_bad:?}, palette {:?}",
            sink_palette
        );
    }
}

#[test]
fn gif_with_gradients_has_bounded_error_and_stable_palette() {
    let dir = scratch("gif-gradient");
    let frames: Vec<Pixmap> = (0..5).map(|i| gradient(160, 120, i as f32 / 5.0)).collect();
    let samples: Vec<Frame> = [0, 2, 4]
        .iter()
        .map(|&i| Frame::from_pixmap(&frames[i]))
        .collect();
    // Frames are cut in turn but compressed by whichever thread delivered them, and written
    // in turn again: every arrival order and thread count must give the same file.
    let write = |name: &str, threads: usize, reverse: bool| -> (PathBuf, Vec<[u8; 3]>) {
        let path = dir.join(name);
        let sink = GifSink::new(&path, 30.0, &samples).expect("sink");
        feed_concurrently(&sink, &frames, threads, reverse);
        (path, sink.palette().colors().to_vec())
    };
    let (a, pal_a) = write("a.gif", 1, false);
    assert_eq!(pal_a.len(), 256);
    for (name, threads, reverse) in [("b.gif", 1, true), ("c.gif", 2, true), ("d.gif", 4, false)] {
        let (b, pal_b) = write(name, threads, reverse);
        assert_eq!(pal_a, pal_b, "same samples, same palette");
        assert_eq!(
            std::fs::read(&a).expect("a"),
            std::fs::read(&b).expect("b"),
            "{name}: byte-identical whatever the thread count and arrival order"
        );
    }
    let (decoded, delays, _) = decode_gif(&a);
    assert_eq!(decoded.len(), 5);
    // 30 fps in 1/100 s: 3, 4, 3, 3, 4 … (frame k starts at round(k * 10 / 3)).
    assert_eq!(delays, [3, 4, 3, 3, 4]);
    for (i, (d, f)) in decoded.iter().zip(&frames).enumerate() {
        let (max, mean) = max_and_mean_error(d, f.data());
        eprintln!("gradient frame {i}: max error {max}, mean {mean:.2}");
        assert!(
            max <= 48 && mean <= 4.0,
            "frame {i}: max {max}, mean {mean}"
        );
    }
}

#[test]
fn gif_gap_is_reported() {
    let dir = scratch("gif-gap");
    let frames = clip(3, 16, 16);
    let sink =
        GifSink::new(dir.join("x.gif"), 10.0, &[Frame::from_pixmap(&frames[0])]).expect("sink");
    sink.write(0, &Frame::from_pixmap(&frames[0]))
        .expect("write");
    sink.write(2, &Frame::from_pixmap(&frames[2]))
        .expect("write");
    let err = sink.finish().expect_err("frame 1 missing");
    assert!(
        matches!(err, EncodeError::MissingFrames { first: 1, .. }),
        "{err}"
    );
    assert!(listing(&dir).is_empty());
}

#[test]
fn mp4_has_the_right_frame_count() {
    if !have("ffmpeg") || !have("ffprobe") {
        eprintln!("skipped: ffmpeg not installed");
        return;
    }
    let dir = scratch("mp4");
    for (w, h) in [(160, 120), (161, 121)] {
        let path = dir.join(format!("walk-{w}.mp4"));
        let frames = clip(10, w, h);
        let sink = Mp4Sink::new(&path, 25.0).expect("sink");
        for (i, f) in frames.iter().enumerate() {
            sink.write(i as u32, &Frame::from_pixmap(f)).expect("write");
        }
        sink.finish().expect("finish");
        let out = Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args([
                "-show_entries",
                "stream=nb_read_frames,width,height,pix_fmt",
            ])
            .args(["-of", "csv=p=0"])
            .arg(&path)
            .output()
            .expect("ffprobe");
        let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
        let (ew, eh) = (w + w % 2, h + h % 2);
        assert_eq!(
            text,
            format!("{ew},{eh},yuv420p,10"),
            "ffprobe said {text:?}"
        );
    }
    let mut names = listing(&dir);
    names.sort();
    assert_eq!(names, ["walk-160.mp4", "walk-161.mp4"]);
}

#[test]
fn mp4_failure_reports_ffmpeg_stderr() {
    if !have("ffmpeg") {
        eprintln!("skipped: ffmpeg not installed");
        return;
    }
    let dir = scratch("mp4-fail");
    let opts = strider::encode::Mp4Options {
        preset: "no-such-preset".into(),
        ..Default::default()
    };
    let sink = Mp4Sink::with_options(dir.join("x.mp4"), 25.0, 0, &opts).expect("sink");
    let frames = clip(3, 64, 64);
    let mut result = Ok(());
    for (i, f) in frames.iter().enumerate() {
        result = sink.write(i as u32, &Frame::from_pixmap(f));
        if result.is_err() {
            break;
        }
    }
    let err = match result {
        Err(e) => e,
        Ok(()) => sink.finish().expect_err("bad preset"),
    };
    assert!(matches!(err, EncodeError::FfmpegFailed { .. }), "{err}");
    assert!(err.to_string().to_lowercase().contains("preset"), "{err}");
    sink.abort();
    assert!(listing(&dir).is_empty());
}

#[test]
fn sheet_dimensions_and_layout() {
    let dir = scratch("sheet");
    let path = dir.join("sheet.png");
    let frames = clip(7, 640, 480);
    let sink = SheetSink::new(&path, SheetOptions::default()).expect("sink");
    frames
        .par_iter()
        .enumerate()
        .try_for_each(|(i, f)| sink.write(i as u32 * 10, &Frame::from_pixmap(f)))
        .expect("write");
    sink.finish().expect("finish");
    let (w, h, px) = decode_png(&std::fs::read(&path).expect("read"));
    // 640×480 → factor 2 → 320×240 cells; 7 frames → 3 columns × 3 rows; 2 px gutters.
    assert_eq!((w, h), (3 * 320 + 4 * 2, 3 * 240 + 4 * 2));
    assert_eq!(&px[..4], &[160, 160, 160, 255], "gutter");
    let cell = ((2 * w + 2) * 4) as usize;
    assert_eq!(
        &px[cell..cell + 4],
        &[245, 244, 238, 255],
        "background of the first cell"
    );
    let last_cell_slot = ((2 + 2 * 242) * w + 2 + 320 + 2) as usize * 4;
    assert_eq!(
        &px[last_cell_slot..last_cell_slot + 4],
        &[160, 160, 160, 255],
        "empty slot"
    );

    let sink = SheetSink::new(
        dir.join("wide.png"),
        SheetOptions {
            columns: Some(7),
            max_cell_width: 100,
            gutter: 1,
            ..Default::default()
        },
    )
    .expect("sink");
    for (i, f) in frames.iter().enumerate() {
        sink.write(i as u32, &Frame::from_pixmap(f)).expect("write");
    }
    sink.finish().expect("finish");
    let (w, h, _) = decode_png(&std::fs::read(dir.join("wide.png")).expect("read"));
    // factor ceil(640/100) = 7 → 92×69 cells.
    assert_eq!((w, h), (7 * 92 + 8, 69 + 2));
}

#[test]
fn open_sink_dispatches_by_format() {
    let dir = scratch("open-sink");
    let frames = clip(3, 48, 32);
    let samples = [Frame::from_pixmap(&frames[0])];
    let opts = SinkOptions {
        fps: 12.0,
        frame_count: 3,
        ..Default::default()
    };
    for name in ["seq", "a.apng", "a.gif"] {
        let path = dir.join(name);
        let format = OutputFormat::from_path_and_flag(&path, None).expect("format");
        let sink = open_sink(format, &path, &opts, &samples).expect("open");
        // The format knows the order its sink asks for before the sink exists.
        assert_eq!(format.order(), sink.order(), "{format:?}");
        for (i, f) in frames.iter().enumerate() {
            sink.write(i as u32, &Frame::from_pixmap(f)).expect("write");
        }
        sink.finish().expect("finish");
        assert!(path.exists());
    }
    let format =
        OutputFormat::from_path_and_flag(&dir.join("s.png"), Some("sheet")).expect("sheet");
    assert_eq!(format, OutputFormat::Sheet);
}
