//! Single PNG frames and PNG sequences.

use std::cell::RefCell;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use super::atomic::TempPath;
use super::error::EncodeError;
use super::frame::{BandSource, Frame, FrameOrder, FrameSink, SinkStats};
use super::util::{commit, create_temp, ensure_dir, io_err, remove_quietly, SinkCounters};

/// PNG row filter used by [`encode_png_with`].
///
/// Measured with `Compression::Fast` on figure-like frames (flat background, anti-aliased
/// strokes; `cargo bench --bench encode -- png_encode`, one thread):
///
/// | filter | 640×480 | 1280×720 | size 640×480 / 1280×720 |
/// |---|---|---|---|
/// | `Up` | 0.27–0.47 ms | 0.60–1.2 ms | 26 KB / 65 KB |
/// | `Adaptive` | 0.94–1.4 ms | 1.9–4.7 ms | 18 KB / 36 KB |
/// | `None` | 1.6–3.2 ms | 4.1–10.8 ms | 1.1 MB / 3.3 MB |
///
/// (two runs on a shared 2-core machine at load average 4–6; the ratios held in both.)
///
/// `Up` is the default for frames (3–4× faster for ~1.5× the size); `Adaptive` is used for
/// single-file outputs that are kept (APNG, contact sheet). `None` is slowest *and* largest:
/// the fast deflater only finds the long zero runs a filter produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PngFilter {
    /// No filter.
    None,
    /// "Up" for every row (the png crate's pick for its fastest mode). Default.
    #[default]
    Up,
    /// Per-row choice by the png crate (minimum sum of absolute differences).
    Adaptive,
}

impl PngFilter {
    fn to_png(self) -> ::png::Filter {
        match self {
            PngFilter::None => ::png::Filter::NoFilter,
            PngFilter::Up => ::png::Filter::Up,
            PngFilter::Adaptive => ::png::Filter::Adaptive,
        }
    }
}

/// Encodes an opaque RGBA frame as an RGBA8 PNG with the default filter (`Up`) and the
/// fast deflater, appending to `out` after clearing it (reuse `out` across frames to avoid
/// reallocation). The bytes are [`PngRows`]', so the same as a frame streamed in bands.
pub fn encode_png(frame: &Frame<'_>, out: &mut Vec<u8>) -> Result<(), EncodeError> {
    frame.validate()?;
    let mut rows = PngRows::begin(frame.width, frame.height, std::mem::take(out))?;
    let result = rows.push(frame.rgba);
    *out = rows.finish()?;
    result
}

/// A PNG being encoded a band of rows at a time: RGBA8, the `Up` filter and `fdeflate`'s
/// fast compressor, fed row by row exactly as the png crate's fastest mode feeds it, so the
/// image data is the crate's to the byte. Encoding rows as soon as they are painted lets
/// them go from the raster to the compressor while they are in cache.
///
/// The file is one `IHDR`, one `IDAT` (its length patched in at the end) and `IEND`,
/// written into one buffer that is reused from frame to frame; the compressed data is not
/// copied again after the compressor writes it.
pub struct PngRows {
    compressor: Option<fdeflate::Compressor<Vec<u8>>>,
    width: u32,
    height: u32,
    /// Rows pushed so far.
    rows: u32,
    /// The last row pushed (the `Up` filter's previous row), zeros before the first.
    prev: Vec<u8>,
    /// One filtered row with its filter-type byte in front.
    filtered: Vec<u8>,
    /// Offset of the `IDAT` chunk's length field in the buffer.
    idat: usize,
}

/// PNG filter type byte of `Up`.
const FILTER_UP: u8 = 2;

fn memory_err(e: std::io::Error) -> EncodeError {
    EncodeError::Png {
        path: PathBuf::from("<memory>"),
        source: ::png::EncodingError::IoError(e),
    }
}

impl PngRows {
    /// Starts a `width` × `height` PNG in `out` (cleared; its allocation is kept). Errors
    /// on dimensions outside `1..=MAX_DIMENSION`.
    pub fn begin(width: u32, height: u32, mut out: Vec<u8>) -> Result<PngRows, EncodeError> {
        Frame {
            width,
            height,
            rgba: &[],
        }
        .validate()
        .or_else(|e| match e {
            // Only the dimensions matter here; there is no buffer yet.
            EncodeError::BadFrameBuffer { .. } => Ok(()),
            e => Err(e),
        })?;
        out.clear();
        out.extend_from_slice(b"\x89PNG\r\n\x1a\n");
        let mut ihdr = [0u8; 13];
        ihdr[..4].copy_from_slice(&width.to_be_bytes());
        ihdr[4..8].copy_from_slice(&height.to_be_bytes());
        // Bit depth 8, colour type 6 (RGBA), deflate, adaptive filtering, no interlace.
        ihdr[8..].copy_from_slice(&[8, 6, 0, 0, 0]);
        chunk(&mut out, b"IHDR", &ihdr);
        let idat = out.len();
        out.extend_from_slice(&[0, 0, 0, 0]);
        out.extend_from_slice(b"IDAT");
        let compressor = fdeflate::Compressor::new(out).map_err(memory_err)?;
        let stride = width as usize * 4;
        Ok(PngRows {
            compressor: Some(compressor),
            width,
            height,
            rows: 0,
            prev: vec![0; stride],
            filtered: vec![0; stride + 1],
            idat,
        })
    }

    /// Encodes whole rows (RGBA8, `4 · width` bytes each), the next ones from the top.
    /// Errors if `rows` is not whole rows or runs past the image's height.
    pub fn push(&mut self, rows: &[u8]) -> Result<(), EncodeError> {
        let stride = self.width as usize * 4;
        let n = rows.len() / stride;
        if rows.len() % stride != 0 || self.rows as usize + n > self.height as usize {
            return Err(EncodeError::BadFrameBuffer {
                width: self.width,
                height: self.height,
                expected: (self.height - self.rows) as usize * stride,
                actual: rows.len(),
            });
        }
        let Some(compressor) = self.compressor.as_mut() else {
            return Ok(());
        };
        let mut prev: &[u8] = &self.prev;
        for row in rows.chunks_exact(stride) {
            self.filtered[0] = FILTER_UP;
            for ((f, &x), &p) in self.filtered[1..].iter_mut().zip(row).zip(prev) {
                *f = x.wrapping_sub(p);
            }
            compressor.write_data(&self.filtered).map_err(memory_err)?;
            prev = row;
        }
        if n > 0 {
            self.prev.copy_from_slice(&rows[(n - 1) * stride..]);
        }
        self.rows += n as u32;
        Ok(())
    }

    /// Ends the stream and returns the PNG. Errors if fewer rows than the height were
    /// pushed.
    pub fn finish(mut self) -> Result<Vec<u8>, EncodeError> {
        let compressor = self.compressor.take();
        let Some(compressor) = compressor else {
            return Ok(Vec::new());
        };
        let mut out = compressor.finish().map_err(memory_err)?;
        if self.rows != self.height {
            let stride = self.width as usize * 4;
            out.clear();
            return Err(EncodeError::BadFrameBuffer {
                width: self.width,
                height: self.height,
                expected: self.height as usize * stride,
                actual: self.rows as usize * stride,
            });
        }
        let len = out.len() - self.idat - 8;
        // A chunk holds at most 2³¹ − 1 bytes.
        let Some(len32) = u32::try_from(len).ok().filter(|&l| l <= i32::MAX as u32) else {
            return Err(memory_err(std::io::Error::other(
                "the compressed image is over 2 GB",
            )));
        };
        out[self.idat..self.idat + 4].copy_from_slice(&len32.to_be_bytes());
        let crc = crc32fast::hash(&out[self.idat + 4..]);
        out.extend_from_slice(&crc.to_be_bytes());
        chunk(&mut out, b"IEND", &[]);
        Ok(out)
    }
}

/// Appends a PNG chunk: length, type, data, CRC of type and data.
fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    // Writing into a Vec cannot fail; a length past u32 (never built here) saturates.
    let _ = write_chunk(out, kind, &[data]);
}

/// Writes a PNG chunk whose data is `parts` joined (APNG's `fdAT` is a sequence number
/// and then the image data): length, type, the parts, CRC of type and data — straight to
/// `out`, without joining the parts first. A chunk over 2³¹ − 1 bytes is an error.
pub(crate) fn write_chunk(
    out: &mut impl Write,
    kind: &[u8; 4],
    parts: &[&[u8]],
) -> std::io::Result<()> {
    let len = parts.iter().map(|p| p.len()).sum::<usize>();
    let len = u32::try_from(len)
        .ok()
        .filter(|&l| l <= i32::MAX as u32)
        .ok_or_else(|| std::io::Error::other("a PNG chunk is over 2 GB"))?;
    out.write_all(&len.to_be_bytes())?;
    out.write_all(kind)?;
    let mut crc = crc32fast::Hasher::new();
    crc.update(kind);
    for p in parts {
        out.write_all(p)?;
        crc.update(p);
    }
    out.write_all(&crc.finalize().to_be_bytes())
}

/// The image data of the PNG file `png`: its `IDAT` chunks' contents, joined (one zlib
/// stream). Stops at the first malformed chunk (this reads PNGs this module wrote).
pub(crate) fn idat_data(png: &[u8]) -> Vec<u8> {
    let mut data = Vec::new();
    let mut rest = png.get(8..).unwrap_or_default();
    while let (Some(len), Some(kind)) = (rest.get(..4), rest.get(4..8)) {
        let len = u32::from_be_bytes([len[0], len[1], len[2], len[3]]) as usize;
        let Some(body) = rest.get(8..8 + len) else {
            break;
        };
        if kind == b"IDAT" {
            data.extend_from_slice(body);
        }
        rest = rest.get(12 + len..).unwrap_or_default();
    }
    data
}

/// [`encode_png`] with an explicit row filter.
pub fn encode_png_with(
    frame: &Frame<'_>,
    filter: PngFilter,
    out: &mut Vec<u8>,
) -> Result<(), EncodeError> {
    frame.validate()?;
    out.clear();
    let map = |source| EncodeError::Png {
        path: PathBuf::from("<memory>"),
        source,
    };
    let mut encoder = ::png::Encoder::new(&mut *out, frame.width, frame.height);
    encoder.set_color(::png::ColorType::Rgba);
    encoder.set_depth(::png::BitDepth::Eight);
    encoder.set_compression(::png::Compression::Fast);
    encoder.set_filter(filter.to_png());
    let mut writer = encoder.write_header().map_err(map)?;
    writer.write_image_data(frame.rgba).map_err(map)?;
    writer.finish().map_err(map)?;
    Ok(())
}

thread_local! {
    /// One PNG buffer per worker thread, reused across frames.
    static PNG_BUF: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// Book-keeping shared by workers, under one lock so `cleanup` cannot miss a temporary.
#[derive(Debug, Default)]
struct SeqState {
    closed: bool,
    /// Temporaries being written right now, by frame index.
    temps: HashMap<u32, PathBuf>,
    /// Final files this sink has written (removed by `abort`).
    written: Vec<PathBuf>,
}

/// A directory of `frame_0000.png`, `frame_0001.png` … (at least four digits, more when the
/// index needs them; ffmpeg reads them with `-i DIR/frame_%04d.png` as long as the clip has
/// fewer than 10 000 frames).
///
/// Frames are independent files: `write` may be called from many threads at once, in any
/// order. Each file is written to a temporary of its own (`DIR/.frame_NNNN.png.<pid>.<n>.tmp`,
/// see `encode::atomic`) and renamed. The directory is created if missing. Files from an earlier run with higher numbers are left alone.
#[derive(Debug)]
pub struct PngSequenceSink {
    dir: PathBuf,
    created_dir: bool,
    state: Mutex<SeqState>,
    counters: SinkCounters,
}

impl PngSequenceSink {
    /// Opens (creating if needed) the output directory. A file at `dir` is
    /// [`EncodeError::NotADirectory`]; a directory that cannot be created or written is
    /// [`EncodeError::UnwritableDirectory`].
    pub fn new(dir: impl AsRef<Path>) -> Result<Self, EncodeError> {
        let dir = dir.as_ref().to_path_buf();
        let created_dir = ensure_dir(&dir)?;
        // Probe writability now, not after the first rendered frame, with a temporary made
        // like every other (it is removed when dropped).
        if let Err(e) = TempPath::create(&dir.join("strider-write-probe")) {
            return Err(EncodeError::UnwritableDirectory {
                path: dir,
                source: e.source,
            });
        }
        Ok(PngSequenceSink {
            dir,
            created_dir,
            state: Mutex::new(SeqState::default()),
            counters: SinkCounters::default(),
        })
    }

    /// The file name of frame `index`: `frame_0042.png`.
    pub fn file_name(index: u32) -> String {
        format!("frame_{index:04}.png")
    }

    /// Full path of frame `index`.
    pub fn frame_path(&self, index: u32) -> PathBuf {
        self.dir.join(Self::file_name(index))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, SeqState> {
        // A worker that panicked while holding the lock left consistent data (only inserts and
        // removes), so poisoning is not a reason to stop cleaning up.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl PngSequenceSink {
    /// Writes the encoded `data` of frame `index` to its temporary and renames it into
    /// place, adding to the stats.
    fn store(&self, index: u32, data: &[u8]) -> Result<(), EncodeError> {
        let t1 = Instant::now();
        let final_path = self.frame_path(index);
        let (tmp, mut file) = {
            let mut st = self.lock();
            if st.closed {
                return Err(EncodeError::Closed {
                    path: self.dir.clone(),
                });
            }
            if st.temps.contains_key(&index) {
                return Err(EncodeError::BadFrameIndex {
                    path: self.dir.clone(),
                    index,
                    reason: "written twice at the same time".into(),
                });
            }
            // Created under the lock, so `cleanup` sees every temporary that exists.
            let (tmp, file) = create_temp(&final_path)?;
            st.temps.insert(index, tmp.path().to_path_buf());
            (tmp, file)
        };
        let written = file.write_all(data).map_err(|e| io_err(tmp.path(), e));
        drop(file);
        // Rename under the lock so `cleanup` either sees the temporary or the final file.
        let mut st = self.lock();
        st.temps.remove(&index);
        let outcome = match written {
            Err(e) => Err(e),
            Ok(()) if st.closed => Err(EncodeError::Closed {
                path: self.dir.clone(),
            }),
            Ok(()) => commit(tmp),
        };
        // On an error the temporary has been dropped, which removes it.
        outcome?;
        st.written.push(final_path);
        drop(st);
        self.counters.add_bytes(data.len());
        self.counters.frame_written();
        self.counters.add_write(t1.elapsed());
        Ok(())
    }
}

impl FrameSink for PngSequenceSink {
    fn write(&self, index: u32, frame: &Frame<'_>) -> Result<(), EncodeError> {
        PNG_BUF.with(|buf| {
            let mut buf = buf.borrow_mut();
            let t0 = Instant::now();
            encode_png(frame, &mut buf)?;
            self.counters.add_encode(t0.elapsed());
            self.store(index, &buf)
        })
    }

    fn takes_bands(&self) -> bool {
        true
    }

    fn write_bands(&self, index: u32, source: &mut dyn BandSource) -> Result<(), EncodeError> {
        PNG_BUF.with(|buf| {
            let mut buf = buf.borrow_mut();
            let (w, h) = source.size();
            // Only the encoder's own work counts as encoding; the painting between bands
            // is the raster's (the pipeline times it).
            let t0 = Instant::now();
            let mut rows = PngRows::begin(w, h, std::mem::take(&mut *buf))?;
            let mut encoding = t0.elapsed();
            source.paint(&mut |band| {
                let t = Instant::now();
                let pushed = rows.push(band);
                encoding += t.elapsed();
                pushed
            })?;
            let t = Instant::now();
            *buf = rows.finish()?;
            self.counters.add_encode(encoding + t.elapsed());
            self.store(index, &buf)
        })
    }

    fn finish(&self) -> Result<SinkStats, EncodeError> {
        let mut st = self.lock();
        st.closed = true;
        st.written.clear();
        drop(st);
        Ok(self.stats())
    }

    fn abort(&self) {
        self.cleanup();
        let mut st = self.lock();
        for path in st.written.drain(..) {
            remove_quietly(&path);
        }
        drop(st);
        if self.created_dir {
            // Only succeeds if empty: never removes anything we did not write.
            let _ = std::fs::remove_dir(&self.dir);
        }
    }

    fn cleanup(&self) {
        let mut st = self.lock();
        st.closed = true;
        for tmp in st.temps.values() {
            remove_quietly(tmp);
        }
        // Workers that still hold one of these names will see `closed` and remove it again
        // after their write; they do not rename.
    }

    fn stats(&self) -> SinkStats {
        self.counters.stats()
    }

    fn order(&self) -> FrameOrder {
        FrameOrder::Any
    }

    fn path(&self) -> &Path {
        &self.dir
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_zero_padded_and_widen() {
        assert_eq!(PngSequenceSink::file_name(0), "frame_0000.png");
        assert_eq!(PngSequenceSink::file_name(42), "frame_0042.png");
        assert_eq!(PngSequenceSink::file_name(12345), "frame_12345.png");
    }

    /// A figure-like test image: flat background, gradients, noise-free edges.
    fn picture(w: u32, h: u32) -> Vec<u8> {
        let mut v = Vec::with_capacity((w * h * 4) as usize);
        for y in 0..h {
            for x in 0..w {
                let inside = (x as i32 - 20).pow(2) + (y as i32 - 15).pow(2) < 150;
                let px = if inside {
                    [40, (x * 3) as u8, (y * 5) as u8, 255]
                } else {
                    [244, 241, 234, 255]
                };
                v.extend_from_slice(&px);
            }
        }
        v
    }

    #[test]
    fn rows_are_the_png_crates_fast_up_encoding_to_the_byte() {
        for (w, h) in [(64, 32), (1, 1), (37, 70)] {
            let rgba = picture(w, h);
            let frame = Frame::new(w, h, &rgba).expect("frame");
            let mut ours = Vec::new();
            encode_png(&frame, &mut ours).expect("encode");
            let decoded = image::load_from_memory_with_format(&ours, image::ImageFormat::Png)
                .expect("decodes")
                .to_rgba8();
            assert_eq!(decoded.as_raw(), &rgba, "{w}x{h} round trip");
            if w * h > 16 {
                // (The png crate stores a tiny image uncompressed when that is shorter;
                // these rows never do.)
                let mut theirs = Vec::new();
                encode_png_with(&frame, PngFilter::Up, &mut theirs).expect("png crate");
                assert_eq!(ours, theirs, "{w}x{h}");
            }
            // Pushed in uneven bands: the same bytes.
            let mut rows = PngRows::begin(w, h, Vec::new()).expect("begin");
            let stride = w as usize * 4;
            let mut rest = rgba.as_slice();
            let mut k = 1;
            while !rest.is_empty() {
                let take = (k * stride).min(rest.len());
                rows.push(&rest[..take]).expect("push");
                rest = &rest[take..];
                k += 2;
            }
            assert_eq!(rows.finish().expect("finish"), ours, "{w}x{h} in bands");
        }
    }

    #[test]
    fn rows_check_their_count() {
        let rgba = picture(8, 4);
        let mut rows = PngRows::begin(8, 4, Vec::new()).expect("begin");
        rows.push(&rgba[..8 * 4 * 3]).expect("three rows");
        assert!(rows.push(&rgba[..8 * 4 * 2]).is_err(), "past the height");
        assert!(rows.push(&rgba[..5]).is_err(), "not whole rows");
        assert!(rows.finish().is_err(), "a row short");
        assert!(PngRows::begin(0, 4, Vec::new()).is_err());
    }

    #[test]
    fn encode_png_is_deterministic_and_reuses_buffer() {
        let rgba: Vec<u8> = (0..64 * 32 * 4).map(|i| (i % 251) as u8).collect();
        let frame = Frame::new(64, 32, &rgba).expect("frame");
        let mut a = Vec::new();
        let mut b = Vec::with_capacity(1);
        encode_png(&frame, &mut a).expect("encode");
        encode_png(&frame, &mut b).expect("encode");
        encode_png(&frame, &mut b).expect("encode again into a used buffer");
        assert_eq!(a, b);
        assert_eq!(&a[..8], b"\x89PNG\r\n\x1a\n");
    }
}
