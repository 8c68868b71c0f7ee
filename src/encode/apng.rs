//! Animated PNG, written chunk by chunk: each frame is compressed by the thread that
//! rendered it (the png crate's adaptive filter and fast deflater, as a standalone PNG), and
//! the sink only puts the compressed frames in order into one file.
//!
//! Why frames are stored whole (measured 2026-12-21 on the default 10 s clip, 300 frames
//! at 640×480, 44.7 KB a frame): about 19 300 pixels change from one frame to the next
//! (6.3 %), and they are the shaded figure, whose filtered bytes carry ~4 bits each
//! (order-0 entropy of the Paeth residuals of the changed pixels: ~1.5 bytes a pixel,
//! ~29 KB a frame); the still background already costs almost nothing. So
//! * changed rectangles (fcTL offsets, blend `SOURCE`): −1.3 %, slower (the copy and
//!   comparison of frames);
//! * blend `OVER` with unchanged pixels transparent (zeroed, or their colour carried
//!   from the pixel above or to the left so the filters predict them exactly): −3 % to
//!   +4 %, whichever filter and deflater;
//! * zlib instead of the fast deflater, whole frames (miniz / zlib-rs): level 2 −19 %
//!   (−17 %) at 7× (2–3×) the encoding time, level 6 −28 % at 11× (4–6×);
//! * a palette: not lossless (68 000 colours in the clip, 4 300 in a frame, and an APNG
//!   has one colour type and one `PLTE` for all frames).
//!
//! A lossless APNG of this clip 3× smaller is out of reach; another codec would be needed.

use std::cell::RefCell;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

use super::error::EncodeError;
use super::frame::{check_fps, Frame, FrameOrder, FrameSink, SinkStats};
use super::in_order::{delegate_to_core, Ctx, InOrder, InOrderFormat};
use super::png::{encode_png_with, idat_data, write_chunk, PngFilter};
use super::util::{check_size, io_err, prepare_file_output, TimedWriter};

/// The APNG file's steps: header, one frame after another, trailer.
struct ApngWriter {
    delay: (u16, u16),
    frame_count: u32,
    /// Plays (the acTL `num_plays`): 0 loops forever.
    plays: u32,
    /// The file, once started.
    file: Option<TimedWriter<BufWriter<File>>>,
    /// The next APNG sequence number (fcTL and fdAT chunks share one count).
    sequence: u32,
}

/// One animated PNG (`.apng`, or `.png` with `--format apng`).
///
/// Each frame is compressed in the calling thread (in parallel when called from many
/// workers) with the png crate's adaptive filter and fast deflater; the compressed frames
/// are written **in index order** (`first_index ..first_index + frame_count`), and those
/// that arrive early wait, compressed, for their turn. The frame count goes into the file
/// header, so it is needed up front. The delay of every frame is `1 / fps` seconds (exactly
/// `1/fps` for integer rates, else in units of 1/10 000 s). Every frame covers the whole
/// image (no dispose or blend). Written to a temporary beside the output
/// (`.NAME.<pid>.<n>.tmp`), renamed on `finish`.
pub struct ApngSink {
    core: InOrder<ApngWriter>,
}

thread_local! {
    /// One standalone-PNG buffer per worker thread, reused across frames.
    static PNG_BUF: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// The APNG delay fraction for `fps`.
pub(crate) fn apng_delay(fps: f64) -> (u16, u16) {
    if fps.fract() == 0.0 && fps >= 1.0 && fps <= f64::from(u16::MAX) {
        (1, fps as u16)
    } else {
        let num = (10_000.0 / fps).round().clamp(1.0, f64::from(u16::MAX));
        (num as u16, 10_000)
    }
}

impl ApngSink {
    /// Prepares `path` (its directory is created if missing). Nothing is written until the
    /// first frame arrives.
    pub fn new(
        path: impl AsRef<Path>,
        fps: f64,
        first_index: u32,
        frame_count: u32,
    ) -> Result<Self, EncodeError> {
        Self::with_plays(path, fps, first_index, frame_count, 0)
    }

    /// As [`new`](Self::new), playing the clip `plays` times (the acTL chunk's
    /// `num_plays`; 0 loops forever, as [`new`](Self::new) does).
    pub fn with_plays(
        path: impl AsRef<Path>,
        fps: f64,
        first_index: u32,
        frame_count: u32,
        plays: u32,
    ) -> Result<Self, EncodeError> {
        let path = path.as_ref().to_path_buf();
        check_fps(fps)?;
        if frame_count == 0 {
            return Err(EncodeError::NoFrames { path });
        }
        prepare_file_output(&path)?;
        let writer = ApngWriter {
            delay: apng_delay(fps),
            frame_count,
            plays,
            file: None,
            sequence: 0,
        };
        Ok(ApngSink {
            core: InOrder::new(path, first_index, Some(frame_count), writer),
        })
    }
}

impl InOrderFormat for ApngWriter {
    type Pending = Vec<u8>;
    type Out = ();

    /// The signature, the header and the animation control.
    fn start(&mut self, ctx: &Ctx<'_>, file: File) -> Result<(), EncodeError> {
        let io = |e| io_err(ctx.tmp, e);
        let file = self
            .file
            .insert(ctx.counters.timed(BufWriter::with_capacity(1 << 16, file)));
        write_head(file, ctx.size, self.frame_count, self.plays).map_err(io)
    }

    /// Frame `k`, `data` its zlib stream: its frame control and its image data (`IDAT` for
    /// the first frame, which is also the default image; `fdAT` after).
    fn take_turn(&mut self, ctx: &Ctx<'_>, k: u32, data: Vec<u8>) -> Result<(), EncodeError> {
        let io = |e| io_err(ctx.tmp, e);
        let Some(file) = self.file.as_mut() else {
            return Err(EncodeError::Closed {
                path: ctx.path.to_path_buf(),
            });
        };
        write_frame(file, ctx.size, self.delay, &mut self.sequence, k, &data).map_err(io)
    }

    /// The trailer.
    fn end(&mut self, ctx: &Ctx<'_>) -> Result<(), EncodeError> {
        match self.file.take() {
            Some(mut file) => write_chunk(&mut file, b"IEND", &[])
                .and_then(|()| file.flush())
                .map_err(|e| io_err(ctx.tmp, e)),
            None => Err(EncodeError::NoFrames {
                path: ctx.path.to_path_buf(),
            }),
        }
    }

    fn discard(&mut self) {
        self.file = None;
    }
}

/// The signature, the header and the animation control of an APNG of `frame_count`
/// frames of `size`, playing `plays` times (0 loops forever).
fn write_head(
    out: &mut impl Write,
    (width, height): (u32, u32),
    frame_count: u32,
    plays: u32,
) -> std::io::Result<()> {
    out.write_all(b"\x89PNG\r\n\x1a\n")?;
    let mut ihdr = [0u8; 13];
    ihdr[..4].copy_from_slice(&width.to_be_bytes());
    ihdr[4..8].copy_from_slice(&height.to_be_bytes());
    // 8 bits, RGBA; deflate, adaptive filtering, no interlace.
    ihdr[8..].copy_from_slice(&[8, 6, 0, 0, 0]);
    write_chunk(out, b"IHDR", &[&ihdr])?;
    let mut actl = [0u8; 8];
    actl[..4].copy_from_slice(&frame_count.to_be_bytes());
    // Plays: 0 loops forever.
    actl[4..].copy_from_slice(&plays.to_be_bytes());
    write_chunk(out, b"acTL", &[&actl])
}

/// Frame `k` of an APNG, `data` its zlib stream: its frame control and its image data
/// (`IDAT` for the first frame, which is also the default image; `fdAT` after).
/// `sequence` is the APNG sequence number, advanced past the chunks written.
fn write_frame(
    out: &mut impl Write,
    (width, height): (u32, u32),
    delay: (u16, u16),
    sequence: &mut u32,
    k: u32,
    data: &[u8],
) -> std::io::Result<()> {
    let mut fctl = [0u8; 26];
    fctl[..4].copy_from_slice(&sequence.to_be_bytes());
    fctl[4..8].copy_from_slice(&width.to_be_bytes());
    fctl[8..12].copy_from_slice(&height.to_be_bytes());
    // Offsets 0, 0.
    fctl[20..22].copy_from_slice(&delay.0.to_be_bytes());
    fctl[22..24].copy_from_slice(&delay.1.to_be_bytes());
    // Dispose: none; blend: source.
    write_chunk(out, b"fcTL", &[&fctl])?;
    *sequence += 1;
    if k == 0 {
        write_chunk(out, b"IDAT", &[data])?;
    } else {
        write_chunk(out, b"fdAT", &[&sequence.to_be_bytes(), data])?;
        *sequence += 1;
    }
    Ok(())
}

/// An animated PNG of `frames` (all of one size) in memory, the bytes [`ApngSink`] would
/// write for them: each frame `1 / fps` seconds, playing `plays` times (0 loops forever).
/// For a page that embeds its clip (`strider report`).
pub fn encode_apng(frames: &[Frame<'_>], fps: f64, plays: u32) -> Result<Vec<u8>, EncodeError> {
    let path = std::path::PathBuf::from("<memory>");
    let mut clip = None;
    let mut pngs = Vec::with_capacity(frames.len());
    for (k, frame) in (0u32..).zip(frames) {
        frame.validate()?;
        check_size(&mut clip, &path, k, frame)?;
        let mut png = Vec::new();
        encode_png_with(frame, PngFilter::Adaptive, &mut png)?;
        pngs.push(png);
    }
    let Some(size) = clip else {
        return Err(EncodeError::NoFrames { path });
    };
    apng_from_pngs(&pngs, size, fps, plays)
}

/// The animated PNG of frames already encoded as standalone PNGs of `size` by
/// [`encode_png_with`] (RGBA, 8 bits; any filter), in order: [`encode_apng`] without
/// encoding the frames again.
pub(crate) fn apng_from_pngs(
    pngs: &[Vec<u8>],
    size: (u32, u32),
    fps: f64,
    plays: u32,
) -> Result<Vec<u8>, EncodeError> {
    let path = std::path::PathBuf::from("<memory>");
    check_fps(fps)?;
    if pngs.is_empty() {
        return Err(EncodeError::NoFrames { path });
    }
    let count = u32::try_from(pngs.len()).unwrap_or(u32::MAX);
    let io = |e| io_err(&path, e);
    let mut out = Vec::new();
    write_head(&mut out, size, count, plays).map_err(io)?;
    let delay = apng_delay(fps);
    let mut sequence = 0;
    for (k, png) in (0u32..).zip(pngs) {
        write_frame(&mut out, size, delay, &mut sequence, k, &idat_data(png)).map_err(io)?;
    }
    write_chunk(&mut out, b"IEND", &[]).map_err(io)?;
    Ok(out)
}

impl std::fmt::Debug for ApngSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ApngSink")
            .field("path", &self.core.path())
            .finish_non_exhaustive()
    }
}

impl FrameSink for ApngSink {
    fn write(&self, index: u32, frame: &Frame<'_>) -> Result<(), EncodeError> {
        frame.validate()?;
        self.core.check_index(index)?;
        // Compressed here, by every worker at once: the filter and deflater are nearly all of
        // an APNG's time.
        let t = Instant::now();
        let data = PNG_BUF.with(|buf| -> Result<Vec<u8>, EncodeError> {
            let mut png = buf.borrow_mut();
            encode_png_with(frame, PngFilter::Adaptive, &mut png)?;
            Ok(idat_data(&png))
        })?;
        self.core.counters().add_encode(t.elapsed());
        self.core.feed(index, frame, data).map(drop)
    }

    delegate_to_core!();

    fn order(&self) -> FrameOrder {
        FrameOrder::InOrderConcurrent
    }
}

#[cfg(test)]
mod tests {
    use super::apng_delay;

    #[test]
    fn delays() {
        assert_eq!(apng_delay(30.0), (1, 30));
        assert_eq!(apng_delay(29.97), (334, 10_000));
        assert_eq!(apng_delay(0.5), (20_000, 10_000));
    }
}
