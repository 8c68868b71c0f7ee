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

/// A stand-in for ffmpeg (a shell script): `-version` succeeds; otherwise it copies its
/// stdin to its last argument (the sink's temporary) or, with `fail`, reads a little and
/// exits 1 with a message on stderr. Returns its path, after one run (see below).
#[cfg(unix)]
fn fake_ffmpeg(dir: &Path, fail: bool) -> String {
    use std::os::unix::fs::PermissionsExt;
    let path = dir.join(if fail {
        "ffmpeg-fails"
    } else {
        "ffmpeg-copies"
    });
    let body = if fail {
        "head -c 100 >/dev/null; echo 'fake ffmpeg: encoder exploded' >&2; exit 1"
    } else {
        "cat > \"$last\""
    };
    let script = format!(
        "#!/bin/sh\nfor last; do :; done\nif [ \"$1\" = \"-version\" ]; then exit 0; fi\n{body}\n"
    );
    std::fs::write(&path, script).expect("write script");
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    // A child forked by another test thread while the script was open for writing holds it
    // open until it execs ("text file busy"): wait for one clean run.
    for _ in 0..100 {
        match Command::new(&path).arg("-version").status() {
            Ok(s) if s.success() => break,
            Ok(s) => panic!("fake ffmpeg -version: {s}"),
            Err(e) if e.raw_os_error() == Some(26) => {
                std::thread::sleep(std::time::Duration::from_millis(20))
            }
            Err(e) => panic!("fake ffmpeg: {e}"),
        }
    }
    path.display().to_string()
}

/// Sink options for a clip `first .. first + count`, MP4 through `ffmpeg`.
fn clip_options(first: u32, count: u32, ffmpeg: &str) -> SinkOptions {
    SinkOptions {
        fps: 10.0,
        frame_count: count,
        first_index: first,
        mp4: strider::encode::Mp4Options {
            ffmpeg: ffmpeg.to_string(),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The in-order formats with a way to run them here: MP4 through real ffmpeg if it is
/// installed, else through the stand-in (Unix), else not at all.
fn in_order_formats(dir: &Path) -> Vec<(&'static str, String)> {
    let mut v = vec![("x.apng", String::new()), ("x.gif", String::new())];
    if have("ffmpeg") {
        v.push(("x.mp4", "ffmpeg".into()));
    } else {
        #[cfg(unix)]
        v.push(("x.mp4", fake_ffmpeg(dir, false)));
    }
    let _ = dir;
    v
}

#[test]
fn in_order_sinks_report_the_same_missing_frames() {
    let base = scratch("in-order-missing");
    let tools = base.join("tools");
    std::fs::create_dir_all(&tools).expect("tools");
    let frames = clip(6, 16, 16);
    let samples = [Frame::from_pixmap(&frames[0])];
    for (name, ffmpeg) in in_order_formats(&tools) {
        let dir = base.join(format!("{name}-open"));
        let path = dir.join(name);
        let format = OutputFormat::from_path_and_flag(&path, None).expect("format");
        // Frames 10..16, and 12, 14 and 15 never come: three missing, the first is 12.
        let sink = open_sink(format, &path, &clip_options(10, 6, &ffmpeg), &samples).expect("open");
        for i in [10u32, 11, 13] {
            sink.write(i, &Frame::from_pixmap(&frames[(i - 10) as usize]))
                .expect("write");
        }
        let err = sink.finish().expect_err("frames missing");
        assert!(
            matches!(
                err,
                EncodeError::MissingFrames {
                    missing: 3,
                    first: 12,
                    ..
                }
            ),
            "{name}: {err}"
        );
        assert!(listing(&dir).is_empty(), "{name}: {:?}", listing(&dir));
        // Outside the clip: refused at once, the same way.
        let sink = open_sink(format, &path, &clip_options(10, 6, &ffmpeg), &samples).expect("open");
        let err = sink
            .write(16, &Frame::from_pixmap(&frames[0]))
            .expect_err("past the clip");
        assert!(
            matches!(err, EncodeError::BadFrameIndex { index: 16, .. }),
            "{name}: {err}"
        );
        sink.abort();
    }

    // The constructors: a gap of one frame is one missing frame for every format (the
    // APNG used to count the frame waiting behind the gap as missing too).
    let dir = base.join("constructors");
    let f = |i: usize| Frame::from_pixmap(&frames[i]);
    let mut sinks: Vec<(&str, Box<dyn FrameSink>)> = vec![
        (
            "apng",
            Box::new(ApngSink::new(dir.join("x.apng"), 10.0, 0, 4).expect("apng")),
        ),
        (
            "gif",
            Box::new(GifSink::new(dir.join("x.gif"), 10.0, &[f(0)]).expect("gif")),
        ),
        (
            "gif with count",
            Box::new(
                GifSink::new(dir.join("y.gif"), 10.0, &[f(0)])
                    .expect("gif")
                    .with_frame_count(4),
            ),
        ),
    ];
    for (name, ffmpeg) in in_order_formats(&tools) {
        if name == "x.mp4" {
            let opts = strider::encode::Mp4Options {
                ffmpeg,
                ..Default::default()
            };
            sinks.push((
                "mp4",
                Box::new(Mp4Sink::with_options(dir.join("x.mp4"), 10.0, 0, &opts).expect("mp4")),
            ));
        }
    }
    for (name, sink) in &sinks {
        for i in [0, 1, 3] {
            sink.write(i as u32, &f(i)).expect("write");
        }
        let err = sink.finish().expect_err("frame 2 missing");
        assert!(
            matches!(
                err,
                EncodeError::MissingFrames {
                    missing: 1,
                    first: 2,
                    ..
                }
            ),
            "{name}: {err}"
        );
    }
    assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
}

#[cfg(unix)]
#[test]
fn mp4_through_a_stand_in_ffmpeg_is_renamed_into_place_and_cleaned_up_on_failure() {
    let dir = scratch("mp4-stand-in");
    let tools = dir.join("tools");
    std::fs::create_dir_all(&tools).expect("tools");
    let out = dir.join("out");
    let frames = clip(3, 15, 9);
    // Frames in any order: the stand-in receives them in index order, padded to 16×10.
    let copies = fake_ffmpeg(&tools, false);
    let opts = strider::encode::Mp4Options {
        ffmpeg: copies,
        ..Default::default()
    };
    let sink = Mp4Sink::with_options(out.join("walk.mp4"), 10.0, 0, &opts)
        .expect("sink")
        .with_frame_count(3);
    for i in [2usize, 0, 1] {
        sink.write(i as u32, &Frame::from_pixmap(&frames[i]))
            .expect("write");
    }
    let stats = sink.finish().expect("finish");
    assert_eq!(stats.frames, 3);
    let raw = std::fs::read(out.join("walk.mp4")).expect("output");
    assert_eq!(raw.len(), 3 * 16 * 10 * 4);
    for (i, f) in frames.iter().enumerate() {
        let first_row = &raw[i * 640..i * 640 + 15 * 4];
        assert_eq!(first_row, &f.data()[..15 * 4], "frame {i} in order");
    }
    assert_eq!(listing(&out), ["walk.mp4"]);

    // ffmpeg fails: its message is the error, the previous file stays, no temporary.
    let fails = fake_ffmpeg(&tools, true);
    let opts = strider::encode::Mp4Options {
        ffmpeg: fails,
        ..Default::default()
    };
    let sink = Mp4Sink::with_options(out.join("walk.mp4"), 10.0, 0, &opts).expect("sink");
    let mut result = Ok(());
    for (i, f) in frames.iter().enumerate() {
        result = sink.write(i as u32, &Frame::from_pixmap(f));
        if result.is_err() {
            break;
        }
    }
    let err = match result {
        Err(e) => e,
        Ok(()) => sink.finish().expect_err("ffmpeg fails"),
    };
    sink.abort();
    assert!(err.to_string().contains("encoder exploded"), "{err}");
    assert_eq!(std::fs::read(out.join("walk.mp4")).expect("kept"), raw);
    assert_eq!(listing(&out), ["walk.mp4"]);
}

/// Writes `frames` to a new sink of `format` at `path` (GIF palette from the first frame).
fn write_clip(format: OutputFormat, path: &Path, frames: &[Pixmap]) -> Result<(), EncodeError> {
    let samples = [Frame::from_pixmap(&frames[0])];
    let opts = SinkOptions {
        fps: 12.0,
        frame_count: frames.len() as u32,
        ..Default::default()
    };
    let sink = open_sink(format, path, &opts, &samples)?;
    for (i, f) in frames.iter().enumerate() {
        sink.write(i as u32, &Frame::from_pixmap(f))?;
    }
    sink.finish().map(drop)
}

#[cfg(unix)]
#[test]
fn planted_temporaries_are_never_followed_or_touched() {
    use std::os::unix::fs::symlink;
    let dir = scratch("planted");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).expect("out");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").expect("victim");
    let frames = clip(3, 40, 30);
    let outputs = [
        ("a.apng", OutputFormat::Apng, ".a.apng.tmp"),
        ("a.gif", OutputFormat::Gif, ".a.gif.tmp"),
        ("sheet.png", OutputFormat::Sheet, ".sheet.png.tmp"),
        ("seq", OutputFormat::PngSequence, ".frame_0001.png.tmp"),
    ];
    // At each output's old fixed temporary name: a link to the victim (or, for the
    // sequence, also a plain file of someone else's, and a link at the old probe name).
    for (name, _, old) in &outputs {
        let at = if *name == "seq" {
            out.join(name)
        } else {
            out.clone()
        };
        std::fs::create_dir_all(&at).expect("dir");
        symlink(&victim, at.join(old)).expect("link");
    }
    std::fs::write(out.join("seq/.frame_0002.png.tmp"), "theirs").expect("file");
    symlink(&victim, out.join("seq/.strider-write-probe.tmp")).expect("link");
    for (name, format, _) in &outputs {
        write_clip(*format, &out.join(name), &frames).expect(name);
    }
    assert_eq!(
        std::fs::read_to_string(&victim).expect("victim"),
        "precious"
    );
    // The outputs are complete and correct.
    let apng = std::fs::read(out.join("a.apng")).expect("apng");
    assert_eq!(decode_png(&apng).2, frames[0].data(), "APNG default image");
    assert_eq!(decode_gif(&out.join("a.gif")).0.len(), 3);
    assert!(decode_png(&std::fs::read(out.join("sheet.png")).expect("sheet")).0 > 40);
    for (i, f) in frames.iter().enumerate() {
        let png = std::fs::read(out.join(format!("seq/frame_{i:04}.png"))).expect("frame");
        assert_eq!(decode_png(&png).2, f.data(), "frame {i}");
    }
    // Every planted entry is still there, as it was.
    for (name, _, old) in &outputs {
        let at = if *name == "seq" {
            out.join(name)
        } else {
            out.clone()
        };
        let meta = std::fs::symlink_metadata(at.join(old)).expect("planted link");
        assert!(meta.file_type().is_symlink(), "{old}");
    }
    assert_eq!(
        std::fs::read_to_string(out.join("seq/.frame_0002.png.tmp")).expect("theirs"),
        "theirs"
    );
    assert_eq!(
        listing(&out),
        [
            ".a.apng.tmp",
            ".a.gif.tmp",
            ".sheet.png.tmp",
            "a.apng",
            "a.gif",
            "seq",
            "sheet.png"
        ]
    );
}

#[test]
fn parallel_sinks_writing_one_output_each_leave_a_complete_file() {
    let dir = scratch("parallel-sinks");
    let refs = dir.join("refs");
    let out = dir.join("out");
    std::fs::create_dir_all(&refs).expect("refs");
    std::fs::create_dir_all(&out).expect("out");
    let a: Vec<Pixmap> = (0..6)
        .map(|i| figure(120, 90, i as f32 / 6.0, true))
        .collect();
    let b: Vec<Pixmap> = (0..6).map(|i| gradient(120, 90, i as f32 / 6.0)).collect();
    for (name, format) in [
        ("x.apng", OutputFormat::Apng),
        ("x.gif", OutputFormat::Gif),
        ("x.png", OutputFormat::Sheet),
    ] {
        write_clip(format, &refs.join(format!("a-{name}")), &a).expect("reference a");
        write_clip(format, &refs.join(format!("b-{name}")), &b).expect("reference b");
        let ref_a = std::fs::read(refs.join(format!("a-{name}"))).expect("a");
        let ref_b = std::fs::read(refs.join(format!("b-{name}"))).expect("b");
        assert_ne!(ref_a, ref_b);
        let target = out.join(name);
        for round in 0..4 {
            // Two clips into one output at once, frame by frame in lockstep.
            std::thread::scope(|s| {
                for frames in [&a, &b] {
                    let target = &target;
                    s.spawn(move || write_clip(format, target, frames).expect("write"));
                }
            });
            let got = std::fs::read(&target).expect("output");
            assert!(
                got == ref_a || got == ref_b,
                "{name} round {round}: neither clip ({} bytes)",
                got.len()
            );
            assert_eq!(listing(&out), [name], "{name} round {round}");
        }
        std::fs::remove_file(&target).expect("remove");
    }
}

#[test]
fn a_failed_output_keeps_the_previous_file_and_leaves_no_temporary() {
    let dir = scratch("failed-keeps");
    let frames = clip(4, 24, 16);
    let f = |i: usize| Frame::from_pixmap(&frames[i]);
    for name in ["x.apng", "x.gif"] {
        let path = dir.join(name);
        std::fs::write(&path, "previous").expect("previous");
        let sink: Box<dyn FrameSink> = if name == "x.apng" {
            Box::new(ApngSink::new(&path, 10.0, 0, 4).expect("apng"))
        } else {
            Box::new(GifSink::new(&path, 10.0, &[f(0)]).expect("gif"))
        };
        // Written up to a gap (the temporary exists meanwhile), then finished: refused.
        for i in [0, 1, 3] {
            sink.write(i as u32, &f(i)).expect("write");
        }
        assert!(
            listing(&dir).len() > 1,
            "{name}: the temporary is being written"
        );
        assert!(sink.finish().is_err(), "{name}");
        assert_eq!(std::fs::read_to_string(&path).expect("kept"), "previous");
        assert_eq!(listing(&dir), [name], "{name}");
        std::fs::remove_file(&path).expect("remove");
    }
}
