//! Single PNG frames and PNG sequences.

use std::cell::RefCell;
use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use super::util::{create_file, ensure_dir, io_err, remove_quietly, rename};
use super::{add_nanos, EncodeError, Frame, FrameOrder, FrameSink, SinkStats};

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

/// Encodes an opaque RGBA frame as an RGBA8 PNG with `png::Compression::Fast` and the default
/// filter, appending to `out` after clearing it (reuse `out` across frames to avoid
/// reallocation).
pub fn encode_png(frame: &Frame<'_>, out: &mut Vec<u8>) -> Result<(), EncodeError> {
    encode_png_with(frame, PngFilter::default(), out)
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
    /// Temporaries being written right now.
    temps: HashSet<PathBuf>,
    /// Final files this sink has written (removed by `abort`).
    written: Vec<PathBuf>,
}

/// A directory of `frame_0000.png`, `frame_0001.png` … (at least four digits, more when the
/// index needs them; ffmpeg reads them with `-i DIR/frame_%04d.png` as long as the clip has
/// fewer than 10 000 frames).
///
/// Frames are independent files: `write` may be called from many threads at once, in any
/// order. Each file is written to `DIR/.frame_NNNN.png.tmp` and renamed. The directory is
/// created if missing. Files from an earlier run with higher numbers are left alone.
#[derive(Debug)]
pub struct PngSequenceSink {
    dir: PathBuf,
    created_dir: bool,
    state: Mutex<SeqState>,
    frames: AtomicU64,
    bytes: AtomicU64,
    encode_nanos: AtomicU64,
    write_nanos: AtomicU64,
}

impl PngSequenceSink {
    /// Opens (creating if needed) the output directory. A file at `dir` is
    /// [`EncodeError::NotADirectory`]; a directory that cannot be created or written is
    /// [`EncodeError::UnwritableDirectory`].
    pub fn new(dir: impl AsRef<Path>) -> Result<Self, EncodeError> {
        let dir = dir.as_ref().to_path_buf();
        let created_dir = ensure_dir(&dir)?;
        // Probe writability now, not after the first rendered frame.
        let probe = dir.join(".strider-write-probe.tmp");
        match std::fs::File::create(&probe) {
            Ok(_) => remove_quietly(&probe),
            Err(source) => return Err(EncodeError::UnwritableDirectory { path: dir, source }),
        }
        Ok(PngSequenceSink {
            dir,
            created_dir,
            state: Mutex::new(SeqState::default()),
            frames: AtomicU64::new(0),
            bytes: AtomicU64::new(0),
            encode_nanos: AtomicU64::new(0),
            write_nanos: AtomicU64::new(0),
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

    fn write_file(&self, tmp: &Path, data: &[u8]) -> Result<(), EncodeError> {
        let mut file = create_file(tmp)?;
        file.write_all(data).map_err(|e| io_err(tmp, e))?;
        Ok(())
    }
}

impl FrameSink for PngSequenceSink {
    fn write(&self, index: u32, frame: &Frame<'_>) -> Result<(), EncodeError> {
        let t0 = Instant::now();
        let result = PNG_BUF.with(|buf| {
            let mut buf = buf.borrow_mut();
            encode_png(frame, &mut buf)?;
            let t1 = Instant::now();
            add_nanos(&self.encode_nanos, t1 - t0);

            let name = Self::file_name(index);
            let final_path = self.dir.join(&name);
            let tmp = self.dir.join(format!(".{name}.tmp"));
            {
                let mut st = self.lock();
                if st.closed {
                    return Err(EncodeError::Closed {
                        path: self.dir.clone(),
                    });
                }
                if !st.temps.insert(tmp.clone()) {
                    return Err(EncodeError::BadFrameIndex {
                        path: self.dir.clone(),
                        index,
                        reason: "written twice at the same time".into(),
                    });
                }
            }
            let written = self.write_file(&tmp, &buf);
            // Rename under the lock so `cleanup` either sees the temporary or the final file.
            let mut st = self.lock();
            st.temps.remove(&tmp);
            let outcome = match written {
                Err(e) => Err(e),
                Ok(()) if st.closed => Err(EncodeError::Closed {
                    path: self.dir.clone(),
                }),
                Ok(()) => rename(&tmp, &final_path),
            };
            match outcome {
                Ok(()) => {
                    st.written.push(final_path);
                    drop(st);
                    self.bytes.fetch_add(buf.len() as u64, Ordering::Relaxed);
                    self.frames.fetch_add(1, Ordering::Relaxed);
                    add_nanos(&self.write_nanos, t1.elapsed());
                    Ok(())
                }
                Err(e) => {
                    remove_quietly(&tmp);
                    Err(e)
                }
            }
        });
        result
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
        for tmp in st.temps.iter() {
            remove_quietly(tmp);
        }
        // Workers that still hold one of these names will see `closed` and remove it again
        // after their write; they do not rename.
    }

    fn stats(&self) -> SinkStats {
        super::util::read_stats(
            &self.frames,
            &self.encode_nanos,
            &self.write_nanos,
            &self.bytes,
        )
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
