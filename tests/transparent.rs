//! Translucent backgrounds (`<image background="#rrggbbaa">`): PNG frames, sequences, APNG
//! and contact sheets keep straight alpha, a GIF gets a transparent index, and an MP4 is
//! refused before any frame is rendered.

mod common;

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use common::{assert_success, files_in, read_png, stderr, strider, TempDir};

/// A small side-view walk on `background`, with no ground (so the background shows
/// everywhere but the figure and its overlays).
fn scene(dir: &Path, background: &str) -> PathBuf {
    let path = dir.join("scene.xml");
    std::fs::write(
        &path,
        format!(
            "<scene fps=\"10\" duration=\"1\">\n  <walk velocity=\"1.3\"/>\n  \
             <image width=\"160\" height=\"120\" background=\"{background}\"/>\n  \
             <look ground=\"none\" shadow=\"false\" footprints=\"false\"/>\n</scene>\n"
        ),
    )
    .expect("write scene");
    path
}

fn render(args: &[&std::ffi::OsStr]) -> std::process::Output {
    strider()
        .arg("render")
        .args(args)
        .output()
        .expect("run strider")
}

/// Counts of (fully transparent, opaque) pixels of straight RGBA bytes.
fn alpha_counts(rgba: &[u8]) -> (usize, usize) {
    let px = rgba.chunks_exact(4);
    let clear = px.clone().filter(|p| p[3] == 0).count();
    let opaque = px.filter(|p| p[3] == 255).count();
    (clear, opaque)
}

/// Asserts the frame looks like a figure on a transparent background: the corners
/// transparent, most pixels transparent, a figure's worth of opaque pixels.
fn assert_figure_on_clear(rgba: &[u8], width: usize, what: &str) {
    let (clear, opaque) = alpha_counts(rgba);
    let n = rgba.len() / 4;
    assert!(
        clear > n / 2,
        "{what}: only {clear} of {n} pixels transparent"
    );
    assert!(
        opaque > 100,
        "{what}: only {opaque} opaque pixels (the figure)"
    );
    for i in [0, width - 1, n - width, n - 1] {
        assert_eq!(
            &rgba[i * 4..i * 4 + 4],
            &[0, 0, 0, 0],
            "{what}: corner pixel {i}"
        );
    }
}

#[test]
fn png_still_and_sequence_keep_the_alpha() {
    let dir = TempDir::new("transparent-png");
    let s = scene(&dir, "#ffffff00");
    let still = dir.join("still.png");
    let o = render(&[
        s.as_ref(),
        "-o".as_ref(),
        still.as_ref(),
        "--frames".as_ref(),
        "3".as_ref(),
    ]);
    assert_success(&o);
    let img = read_png(&still);
    assert_figure_on_clear(img.as_raw(), 160, "still");
    // The figure's opaque pixels are its colours, not darkened by premultiplication: no
    // opaque pixel is black.
    assert!(img
        .pixels()
        .filter(|p| p[3] == 255)
        .all(|p| p[0] as u32 + p[1] as u32 + p[2] as u32 > 0));
    // A sequence (streamed band by band) has the same pixels.
    let seq = dir.join("seq");
    let o = render(&[
        s.as_ref(),
        "-o".as_ref(),
        seq.as_ref(),
        "--frames".as_ref(),
        "2..4".as_ref(),
    ]);
    assert_success(&o);
    assert_eq!(files_in(&seq), ["frame_0002.png", "frame_0003.png"]);
    assert_eq!(read_png(&seq.join("frame_0003.png")).as_raw(), img.as_raw());
}

#[test]
fn a_half_transparent_background_is_stored_straight() {
    let dir = TempDir::new("transparent-half");
    let s = scene(&dir, "#ff000080");
    let still = dir.join("still.png");
    let o = render(&[
        s.as_ref(),
        "-o".as_ref(),
        still.as_ref(),
        "--frames".as_ref(),
        "0".as_ref(),
    ]);
    assert_success(&o);
    let img = read_png(&still);
    assert_eq!(
        img.get_pixel(0, 0).0,
        [255, 0, 0, 128],
        "straight, not 128, 0, 0, 128"
    );
    assert!(img.pixels().any(|p| p[3] == 255), "the figure is opaque");
}

#[test]
fn opaque_backgrounds_stay_opaque() {
    let dir = TempDir::new("transparent-opaque");
    let s = scene(&dir, "#336699ff");
    let still = dir.join("still.png");
    let o = render(&[
        s.as_ref(),
        "-o".as_ref(),
        still.as_ref(),
        "--frames".as_ref(),
        "0".as_ref(),
    ]);
    assert_success(&o);
    let img = read_png(&still);
    assert!(img.pixels().all(|p| p[3] == 255));
    assert_eq!(img.get_pixel(0, 0).0, [0x33, 0x66, 0x99, 255]);
}

#[test]
fn apng_frames_keep_the_alpha() {
    let dir = TempDir::new("transparent-apng");
    let s = scene(&dir, "#ffffff00");
    let out = dir.join("clip.apng");
    let o = render(&[
        s.as_ref(),
        "-o".as_ref(),
        out.as_ref(),
        "--frames".as_ref(),
        "0..4".as_ref(),
    ]);
    assert_success(&o);
    let mut reader = png::Decoder::new(BufReader::new(File::open(&out).expect("open")))
        .read_info()
        .expect("APNG header");
    assert_eq!(reader.info().color_type, png::ColorType::Rgba);
    assert_eq!(
        reader.info().animation_control().map(|a| a.num_frames),
        Some(4)
    );
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    for k in 0..4 {
        let info = reader.next_frame(&mut buf).expect("frame");
        let control = reader.info().frame_control().copied().expect("fcTL");
        // Whole frames that replace what was there (source blend), so transparent pixels
        // clear the frame before.
        assert_eq!((control.width, control.height), (160, 120), "frame {k}");
        assert_eq!(control.blend_op, png::BlendOp::Source, "frame {k}");
        assert_figure_on_clear(&buf[..info.buffer_size()], 160, &format!("APNG frame {k}"));
    }
}

#[test]
fn gif_frames_have_a_transparent_index() {
    let dir = TempDir::new("transparent-gif");
    let s = scene(&dir, "#ffffff00");
    let out = dir.join("clip.gif");
    let o = render(&[s.as_ref(), "-o".as_ref(), out.as_ref()]);
    assert_success(&o);
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options
        .read_info(BufReader::new(File::open(&out).expect("open")))
        .expect("GIF header");
    let mut frames = 0;
    while let Some(frame) = decoder.read_next_frame().expect("frame") {
        let t = frame.transparent.expect("a transparent index");
        // Each frame whole and cleared after it, so a pixel the figure left is transparent
        // again rather than kept from the frame before.
        assert_eq!(
            (frame.left, frame.top, frame.width, frame.height),
            (0, 0, 160, 120)
        );
        assert_eq!(frame.dispose, gif::DisposalMethod::Background);
        let clear = frame.buffer.iter().filter(|&&i| i == t).count();
        assert!(
            clear > 160 * 120 / 2,
            "frame {frames}: {clear} transparent pixels"
        );
        assert!(clear < 160 * 120 - 100, "frame {frames}: no figure");
        for i in [0, 159, 160 * 119, 160 * 120 - 1] {
            assert_eq!(frame.buffer[i], t, "frame {frames}: corner {i}");
        }
        frames += 1;
    }
    assert_eq!(frames, 10);
    // The same clip decoded to RGBA: transparent corners, opaque figure.
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(BufReader::new(File::open(&out).expect("open")))
        .expect("GIF header");
    let frame = decoder.read_next_frame().expect("frame").expect("a frame");
    assert_figure_on_clear(&frame.buffer, 160, "GIF frame 0");
}

#[test]
fn sheet_cells_keep_the_alpha_and_the_gutter_is_opaque() {
    let dir = TempDir::new("transparent-sheet");
    let s = scene(&dir, "#ffffff00");
    let out = dir.join("sheet.png");
    let o = render(&[
        s.as_ref(),
        "-o".as_ref(),
        out.as_ref(),
        "--format".as_ref(),
        "sheet".as_ref(),
        "--sheet-frames".as_ref(),
        "4".as_ref(),
    ]);
    assert_success(&o);
    let img = read_png(&out);
    // The gutter (2 px grey) at the corner; the first cell's corner just inside it.
    assert_eq!(img.get_pixel(0, 0).0[3], 255);
    assert_eq!(img.get_pixel(2, 2).0, [0, 0, 0, 0]);
    assert!(img
        .pixels()
        .any(|p| p[3] == 255 && p.0 != [160, 160, 160, 255]));
}

#[test]
fn mp4_with_a_transparent_background_is_refused_before_rendering() {
    let dir = TempDir::new("transparent-mp4");
    let s = scene(&dir, "#ffffff00");
    let out = dir.join("clip.mp4");
    let o = render(&[s.as_ref(), "-o".as_ref(), out.as_ref()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("MP4 has no alpha") && e.contains("use an opaque background or PNG/APNG/GIF"),
        "{e}"
    );
    assert!(!e.contains("rendered"), "no frame is rendered: {e}");
    assert_eq!(files_in(&dir), ["scene.xml"], "no output, no temporary");
}

#[test]
fn the_mp4_sink_refuses_a_frame_with_alpha() {
    use strider::encode::{EncodeError, Frame, FrameSink, Mp4Options, Mp4Sink};
    if !common::have_program("ffmpeg") {
        eprintln!("skipped: ffmpeg not installed");
        return;
    }
    let dir = TempDir::new("transparent-mp4-sink");
    let out = dir.join("clip.mp4");
    let sink = Mp4Sink::with_options(&out, 10.0, 0, &Mp4Options::default()).expect("sink");
    let rgba = [[10u8, 20, 30, 0]; 16].concat();
    let e = sink
        .write(0, &Frame::new(4, 4, &rgba).expect("frame"))
        .unwrap_err();
    assert!(matches!(e, EncodeError::Mp4Alpha { .. }), "{e}");
    sink.abort();
}
