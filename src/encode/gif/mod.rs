//! Animated GIF with one palette for the whole clip ([`Palette`], built from sample
//! frames), written in index order with the in-order sink skeleton.

mod palette;

use std::borrow::Cow;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

pub use self::palette::{Palette, TRANSPARENT_BELOW};

use super::error::EncodeError;
use super::frame::{check_fps, Frame, FrameOrder, FrameSink, SinkStats};
use super::in_order::{delegate_to_core, Ctx, InOrder, InOrderFormat, Reorder};
use super::util::{io_err, prepare_file_output, TimedWriter};

/// GIF settings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GifOptions {
    /// Ordered 4×4 dithering before palette mapping. Off by default: it costs compression on
    /// flat backgrounds and can shimmer between frames.
    pub dither: bool,
    /// Palette size, 2..=256.
    pub max_colors: u16,
    /// Write only the rectangle that changed since the previous frame (smaller files).
    /// Ignored for a clip with transparency (see [`GifSink`]).
    pub delta: bool,
    /// How many times the clip plays: 0 (the default) loops forever, 1 plays once (no
    /// loop extension), N plays N times (the NETSCAPE loop count N − 1).
    pub plays: u16,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions {
            dither: false,
            max_colors: 256,
            delta: true,
            plays: 0,
        }
    }
}

type GifEncoder = ::gif::Encoder<TimedWriter<BufWriter<File>>>;

/// A frame of the clip, cut (its changed rectangle, its delay) and handed back by its turn
/// to be compressed outside the lock: its position in the clip, the frame, and the previous
/// frame's index buffer (for reuse).
type Cut = (u32, ::gif::Frame<'static>, Vec<u8>);

/// The GIF file's steps: the header with the palette; each frame's changed rectangle, cut
/// in turn; the compressed frames, written in turn; the trailer.
struct GifWriter {
    fps: f64,
    delta: bool,
    /// The palette's transparent index: every frame is then whole, disposed to transparency.
    transparent: Option<u8>,
    plays: u16,
    palette_bytes: Vec<u8>,
    encoder: Option<GifEncoder>,
    /// The previous frame's palette indices, for the changed rectangle.
    prev: Vec<u8>,
    /// Cut and compressed frames waiting for the ones before them, by position in the clip.
    compressed: Reorder<::gif::Frame<'static>>,
}

/// One animated GIF, with one palette for the clip built from sample frames given up front.
///
/// Palette mapping and the LZW compression run in the calling thread (in parallel when
/// called from many workers). Only what depends on the frame before is done **in index
/// order** under a lock: the changed rectangle is cut, and compressed frames are written in
/// turn. Frames that arrive early wait as palette indices (one byte per pixel), compressed
/// ones as their LZW data. With
/// [`GifOptions::delta`] each frame after the first only stores the rectangle that changed.
///
/// Delays are in GIF's 1/100 s units, scheduled so frame `k` starts at `round(k·100/fps)`
/// (no drift); GIF cannot express more than 100 frames/s and browsers slow delays under
/// 2/100 s, so keep GIFs at ≤ 50 frames/s. Written to a temporary beside the output
/// (`.NAME.<pid>.<n>.tmp`), renamed on `finish`.
///
/// Frames with alpha (a translucent background): if the sample frames have pixels with
/// alpha under [`TRANSPARENT_BELOW`], the palette keeps one index for them (see
/// [`Palette::from_frames`]); the other pixels are drawn opaque. Each frame is then written
/// whole and disposed to transparency ("restore to background") before the next, since a
/// changed rectangle drawn over the frame before could not make a pixel transparent again.
pub struct GifSink {
    dither: bool,
    palette: Palette,
    core: InOrder<GifWriter>,
}

thread_local! {
    static INDEX_BUF: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl GifSink {
    /// A GIF at `path` with default [`GifOptions`], frames numbered from 0, and a palette
    /// from `sample_frames` (for example the first, middle and last frames of the clip).
    pub fn new(
        path: impl AsRef<Path>,
        fps: f64,
        sample_frames: &[Frame<'_>],
    ) -> Result<Self, EncodeError> {
        Self::with_options(path, fps, 0, sample_frames, &GifOptions::default())
    }

    /// A GIF whose first frame has index `first_index`.
    pub fn with_options(
        path: impl AsRef<Path>,
        fps: f64,
        first_index: u32,
        sample_frames: &[Frame<'_>],
        options: &GifOptions,
    ) -> Result<Self, EncodeError> {
        let path = path.as_ref().to_path_buf();
        check_fps(fps)?;
        for f in sample_frames {
            f.validate()?;
        }
        let t = Instant::now();
        let palette = Palette::from_frames(sample_frames, usize::from(options.max_colors.max(2)))
            .ok_or_else(|| EncodeError::NoSampleFrames { path: path.clone() })?;
        let palette_time = t.elapsed();
        prepare_file_output(&path)?;
        let writer = GifWriter {
            fps,
            delta: options.delta,
            transparent: palette.transparent(),
            plays: options.plays,
            palette_bytes: palette.to_rgb_bytes(),
            encoder: None,
            prev: Vec::new(),
            compressed: Reorder::new(0),
        };
        let core = InOrder::new(path, first_index, None, writer);
        core.counters().add_encode(palette_time);
        Ok(GifSink {
            dither: options.dither,
            palette,
            core,
        })
    }

    /// Declares the clip's length, `frame_count` frames from the first index: other
    /// indices are refused, and `finish` reports frames missing at the end too (without
    /// it, only gaps before the last frame written can be seen).
    pub fn with_frame_count(mut self, frame_count: u32) -> Self {
        self.core.set_frame_count(frame_count);
        self
    }

    /// The clip's palette.
    pub fn palette(&self) -> &Palette {
        &self.palette
    }
}

/// A gif crate error while writing the temporary.
fn gif_err(ctx: &Ctx<'_>, source: ::gif::EncodingError) -> EncodeError {
    match source {
        ::gif::EncodingError::Io(e) => io_err(ctx.tmp, e),
        source => EncodeError::Gif {
            path: ctx.path.to_path_buf(),
            source,
        },
    }
}

impl GifWriter {
    /// Delay of the `k`-th frame, in 1/100 s, so that frame k starts at round(k·100/fps).
    fn delay(&self, k: u64) -> u16 {
        let at = |k: u64| (k as f64 * 100.0 / self.fps).round();
        (at(k + 1) - at(k)).clamp(1.0, f64::from(u16::MAX)) as u16
    }

    /// Writes the compressed frames that are next in the clip.
    fn write_ready(&mut self, ctx: &Ctx<'_>) -> Result<(), EncodeError> {
        while let Some(frame) = self.compressed.pop_ready() {
            let Some(enc) = self.encoder.as_mut() else {
                return Err(EncodeError::Closed {
                    path: ctx.path.to_path_buf(),
                });
            };
            enc.write_lzw_pre_encoded_frame(&frame)
                .map_err(|e| gif_err(ctx, e))?;
        }
        Ok(())
    }
}

impl InOrderFormat for GifWriter {
    type Pending = Vec<u8>;
    type Out = Cut;

    /// The header, the palette and the loop count.
    fn start(&mut self, ctx: &Ctx<'_>, file: File) -> Result<(), EncodeError> {
        let (width, height) = ctx.size;
        let out = ctx.counters.timed(BufWriter::with_capacity(1 << 16, file));
        let mut enc = ::gif::Encoder::new(out, width as u16, height as u16, &self.palette_bytes)
            .map_err(|e| gif_err(ctx, e))?;
        // The NETSCAPE count is the number of repeats after the first play; `Finite(0)`
        // writes no loop extension (one play).
        let repeat = match self.plays {
            0 => ::gif::Repeat::Infinite,
            n => ::gif::Repeat::Finite(n - 1),
        };
        enc.set_repeat(repeat).map_err(|e| gif_err(ctx, e))?;
        self.encoder = Some(enc);
        Ok(())
    }

    /// Cuts frame `k` (its palette indices): the rectangle that changed since the frame
    /// before, as an uncompressed GIF frame with its delay.
    fn take_turn(&mut self, ctx: &Ctx<'_>, k: u32, indices: Vec<u8>) -> Result<Cut, EncodeError> {
        let (width, height) = ctx.size;
        let (w, h) = (width as usize, height as usize);
        // Changed rectangle relative to the previous frame.
        let rect = if self.delta && self.transparent.is_none() && self.prev.len() == indices.len() {
            let mut x0 = w;
            let mut x1 = 0;
            let mut y0 = h;
            let mut y1 = 0;
            for y in 0..h {
                let a = &indices[y * w..(y + 1) * w];
                let b = &self.prev[y * w..(y + 1) * w];
                if a == b {
                    continue;
                }
                let first = a.iter().zip(b).position(|(p, q)| p != q).unwrap_or(0);
                let last = a.iter().zip(b).rposition(|(p, q)| p != q).unwrap_or(w - 1);
                x0 = x0.min(first);
                x1 = x1.max(last + 1);
                y0 = y0.min(y);
                y1 = y + 1;
            }
            if y1 == 0 {
                // Nothing changed: a 1×1 frame repeating the top-left pixel.
                (0, 0, 1, 1)
            } else {
                (x0, y0, x1 - x0, y1 - y0)
            }
        } else {
            (0, 0, w, h)
        };
        let (rx, ry, rw, rh) = rect;
        let buffer = if rect == (0, 0, w, h) {
            indices.clone()
        } else {
            let mut b = Vec::with_capacity(rw * rh);
            for y in ry..ry + rh {
                b.extend_from_slice(&indices[y * w + rx..y * w + rx + rw]);
            }
            b
        };
        let frame = ::gif::Frame {
            delay: self.delay(u64::from(k)),
            dispose: match self.transparent {
                None => ::gif::DisposalMethod::Keep,
                Some(_) => ::gif::DisposalMethod::Background,
            },
            transparent: self.transparent,
            left: rx as u16,
            top: ry as u16,
            width: rw as u16,
            height: rh as u16,
            buffer: Cow::Owned(buffer),
            ..::gif::Frame::default()
        };
        Ok((k, frame, std::mem::replace(&mut self.prev, indices)))
    }

    /// The trailer, once every frame that was cut has been written.
    fn end(&mut self, ctx: &Ctx<'_>) -> Result<(), EncodeError> {
        let written = self.compressed.next();
        if written != ctx.frames {
            // A frame was cut but its write failed (the error went to its caller).
            return Err(EncodeError::MissingFrames {
                path: ctx.path.to_path_buf(),
                missing: ctx.frames.saturating_sub(written),
                first: ctx.first.saturating_add(written),
            });
        }
        let Some(enc) = self.encoder.take() else {
            return Err(EncodeError::NoFrames {
                path: ctx.path.to_path_buf(),
            });
        };
        // The trailer and the flush go through the timed writer, which counts them.
        let mut w = enc.into_inner().map_err(|e| gif_err(ctx, e))?;
        w.flush().map_err(|e| io_err(ctx.tmp, e))
    }

    fn discard(&mut self) {
        self.encoder = None;
        self.compressed.clear();
    }
}

impl std::fmt::Debug for GifSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifSink")
            .field("path", &self.core.path())
            .finish_non_exhaustive()
    }
}

impl FrameSink for GifSink {
    fn write(&self, index: u32, frame: &Frame<'_>) -> Result<(), EncodeError> {
        frame.validate()?;
        self.core.check_index(index)?;
        let t0 = Instant::now();
        let mut indices = INDEX_BUF.with(|b| std::mem::take(&mut *b.borrow_mut()));
        self.palette.map_frame(frame, self.dither, &mut indices);
        self.core.counters().add_encode(t0.elapsed());
        // The frames this call cuts: this one, if it is next, and those waiting behind it.
        let mut cut = self.core.feed(index, frame, indices)?;
        // Hand the last previous-frame buffer back to this thread.
        let spare = cut.last_mut().map(|(_, _, old)| std::mem::take(old));
        let mut written = Ok(());
        if !cut.is_empty() {
            // Compressed outside the lock, by every worker at once: LZW is most of a GIF's
            // time. The same bytes as compressing in turn.
            let t = Instant::now();
            for (_, frame, _) in &mut cut {
                frame.make_lzw_pre_encoded();
            }
            self.core.counters().add_encode(t.elapsed());
            written = self.core.with_format(|w, ctx| {
                for (k, frame, _) in cut {
                    w.compressed.push(ctx.path, k, frame)?;
                }
                w.write_ready(ctx)
            });
        }
        if let Some(spare) = spare {
            INDEX_BUF.with(|b| *b.borrow_mut() = spare);
        }
        written
    }

    delegate_to_core!();

    fn order(&self) -> FrameOrder {
        FrameOrder::InOrderConcurrent
    }
}
