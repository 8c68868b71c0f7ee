//! Animated PNG, written chunk by chunk: each frame is compressed by the thread that
//! rendered it (the png crate's adaptive filter and fast deflater, as a standalone PNG), and
//! the sink only puts the compressed frames in order into one file.

use std::cell::RefCell;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use super::png::{encode_png_with, idat_data, write_chunk, PngFilter};
use super::util::{
    check_size, commit_temp, create_file, io_err, prepare_file_output, remove_quietly,
    temp_path_for, Reorder, SinkCounters, TimedWriter,
};
use super::{check_fps, EncodeError, Frame, FrameOrder, FrameSink, SinkStats};

struct ApngState {
    closed: bool,
    /// The file, once the first frame has been written.
    file: Option<TimedWriter<BufWriter<File>>>,
    /// Compressed frames waiting for the ones before them.
    reorder: Reorder<Vec<u8>>,
    clip: Option<(u32, u32)>,
    /// Frames written so far.
    written: u32,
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
/// image (no dispose or blend). Written to `.NAME.tmp`, renamed on `finish`.
pub struct ApngSink {
    path: PathBuf,
    tmp: PathBuf,
    delay: (u16, u16),
    frame_count: u32,
    first_index: u32,
    state: Mutex<ApngState>,
    counters: SinkCounters,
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
        let path = path.as_ref().to_path_buf();
        check_fps(fps)?;
        if frame_count == 0 {
            return Err(EncodeError::NoFrames { path });
        }
        prepare_file_output(&path)?;
        Ok(ApngSink {
            tmp: temp_path_for(&path),
            path,
            delay: apng_delay(fps),
            frame_count,
            first_index,
            state: Mutex::new(ApngState {
                closed: false,
                file: None,
                reorder: Reorder::new(first_index),
                clip: None,
                written: 0,
                sequence: 0,
            }),
            counters: SinkCounters::default(),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, ApngState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Writes the next frame of the clip, `data` its zlib stream: its frame control and its
    /// image data (`IDAT` for the first frame, which is also the default image; `fdAT`
    /// after). Starts the file (signature, header, animation control) on the first frame.
    fn consume(&self, st: &mut ApngState, data: &[u8]) -> Result<(), EncodeError> {
        let Some((width, height)) = st.clip else {
            return Err(EncodeError::NoFrames {
                path: self.path.clone(),
            });
        };
        let io = |e| io_err(&self.tmp, e);
        let file = match &mut st.file {
            Some(file) => file,
            None => {
                let file = create_file(&self.tmp)?;
                let file = st
                    .file
                    .insert(self.counters.timed(BufWriter::with_capacity(1 << 16, file)));
                file.write_all(b"\x89PNG\r\n\x1a\n").map_err(io)?;
                let mut ihdr = [0u8; 13];
                ihdr[..4].copy_from_slice(&width.to_be_bytes());
                ihdr[4..8].copy_from_slice(&height.to_be_bytes());
                // 8 bits, RGBA; deflate, adaptive filtering, no interlace.
                ihdr[8..].copy_from_slice(&[8, 6, 0, 0, 0]);
                write_chunk(file, b"IHDR", &[&ihdr]).map_err(io)?;
                let mut actl = [0u8; 8];
                actl[..4].copy_from_slice(&self.frame_count.to_be_bytes());
                // Plays: 0, loop forever.
                write_chunk(file, b"acTL", &[&actl]).map_err(io)?;
                file
            }
        };
        let mut fctl = [0u8; 26];
        fctl[..4].copy_from_slice(&st.sequence.to_be_bytes());
        fctl[4..8].copy_from_slice(&width.to_be_bytes());
        fctl[8..12].copy_from_slice(&height.to_be_bytes());
        // Offsets 0, 0.
        fctl[20..22].copy_from_slice(&self.delay.0.to_be_bytes());
        fctl[22..24].copy_from_slice(&self.delay.1.to_be_bytes());
        // Dispose: none; blend: source.
        write_chunk(file, b"fcTL", &[&fctl]).map_err(io)?;
        st.sequence += 1;
        if st.written == 0 {
            write_chunk(file, b"IDAT", &[data]).map_err(io)?;
        } else {
            write_chunk(file, b"fdAT", &[&st.sequence.to_be_bytes(), data]).map_err(io)?;
            st.sequence += 1;
        }
        st.written += 1;
        Ok(())
    }
}

impl std::fmt::Debug for ApngSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ApngSink")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl FrameSink for ApngSink {
    fn write(&self, index: u32, frame: &Frame<'_>) -> Result<(), EncodeError> {
        frame.validate()?;
        let end = self.first_index.saturating_add(self.frame_count);
        if index < self.first_index || index >= end {
            return Err(EncodeError::BadFrameIndex {
                path: self.path.clone(),
                index,
                reason: format!("the clip is frames {}..{end}", self.first_index),
            });
        }
        // Compressed here, by every worker at once: the filter and deflater are nearly all of
        // an APNG's time.
        let t = Instant::now();
        let data = PNG_BUF.with(|buf| -> Result<Vec<u8>, EncodeError> {
            let mut png = buf.borrow_mut();
            encode_png_with(frame, PngFilter::Adaptive, &mut png)?;
            Ok(idat_data(&png))
        })?;
        self.counters.add_encode(t.elapsed());
        let mut st = self.lock();
        if st.closed {
            return Err(EncodeError::Closed {
                path: self.path.clone(),
            });
        }
        check_size(&mut st.clip, &self.path, index, frame)?;
        let result = self.counters.encoding(|| {
            let mut result = st.reorder.push(&self.path, index, data);
            while result.is_ok() {
                let Some(next) = st.reorder.pop_ready() else {
                    break;
                };
                result = self.consume(&mut st, &next);
            }
            result
        });
        drop(st);
        if result.is_ok() {
            self.counters.frame_written();
        }
        result
    }

    fn finish(&self) -> Result<SinkStats, EncodeError> {
        let mut st = self.lock();
        if st.closed {
            return Err(EncodeError::Closed {
                path: self.path.clone(),
            });
        }
        st.closed = true;
        if st.written != self.frame_count {
            let first = st.reorder.next;
            let missing = self.frame_count - st.written;
            drop(st);
            self.abort();
            return Err(EncodeError::MissingFrames {
                path: self.path.clone(),
                missing,
                first,
            });
        }
        let result = match st.file.take() {
            Some(mut file) => write_chunk(&mut file, b"IEND", &[])
                .and_then(|()| file.flush())
                .map_err(|e| io_err(&self.tmp, e)),
            None => Err(EncodeError::NoFrames {
                path: self.path.clone(),
            }),
        };
        drop(st);
        let t = Instant::now();
        let result = commit_temp(&self.tmp, &self.path, result);
        self.counters.add_write(t.elapsed());
        result.map(|()| self.stats())
    }

    fn abort(&self) {
        self.cleanup();
    }

    fn cleanup(&self) {
        let mut st = self.lock();
        st.closed = true;
        // Drop the file (closing it) before removing it.
        st.file = None;
        st.reorder.clear();
        drop(st);
        remove_quietly(&self.tmp);
    }

    fn stats(&self) -> SinkStats {
        self.counters.stats()
    }

    fn order(&self) -> FrameOrder {
        FrameOrder::InOrderConcurrent
    }

    fn path(&self) -> &Path {
        &self.path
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
