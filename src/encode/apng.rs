//! Animated PNG through the png crate's native APNG support.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use super::util::{
    check_size, commit_temp, create_file, prepare_file_output, remove_quietly, temp_path_for,
    OwnedFrame, Reorder, SinkCounters, TimedWriter,
};
use super::{check_fps, EncodeError, Frame, FrameOrder, FrameSink, SinkStats};

type PngWriter = ::png::Writer<TimedWriter<BufWriter<File>>>;

struct ApngState {
    closed: bool,
    writer: Option<PngWriter>,
    reorder: Reorder<OwnedFrame>,
    clip: Option<(u32, u32)>,
    written: u32,
}

/// One animated PNG (`.apng`, or `.png` with `--format apng`).
///
/// Streams frames **in index order** (`first_index ..first_index + frame_count`); frames that
/// arrive early are copied and held until their turn. The frame count goes into the file header,
/// so it is needed up front. The delay of every frame is `1 / fps` seconds (exactly `1/fps` for
/// integer rates, else in units of 1/10 000 s). Written to `.NAME.tmp`, renamed on `finish`.
pub struct ApngSink {
    path: PathBuf,
    tmp: PathBuf,
    delay: (u16, u16),
    frame_count: u32,
    first_index: u32,
    state: Mutex<ApngState>,
    counters: SinkCounters,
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
                writer: None,
                reorder: Reorder::new(first_index),
                clip: None,
                written: 0,
            }),
            counters: SinkCounters::default(),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, ApngState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn png_err(&self, source: ::png::EncodingError) -> EncodeError {
        match source {
            ::png::EncodingError::IoError(e) => super::util::io_err(&self.tmp, e),
            source => EncodeError::Png {
                path: self.path.clone(),
                source,
            },
        }
    }

    fn start(&self, width: u32, height: u32) -> Result<PngWriter, EncodeError> {
        let file = create_file(&self.tmp)?;
        let out = self.counters.timed(BufWriter::with_capacity(1 << 16, file));
        let mut enc = ::png::Encoder::new(out, width, height);
        enc.set_color(::png::ColorType::Rgba);
        enc.set_depth(::png::BitDepth::Eight);
        enc.set_compression(::png::Compression::Fast);
        enc.set_filter(::png::Filter::Adaptive);
        enc.set_animated(self.frame_count, 0)
            .map_err(|e| self.png_err(e))?;
        enc.set_frame_delay(self.delay.0, self.delay.1)
            .map_err(|e| self.png_err(e))?;
        enc.write_header().map_err(|e| self.png_err(e))
    }

    fn consume(&self, st: &mut ApngState, frame: &Frame<'_>) -> Result<(), EncodeError> {
        if st.writer.is_none() {
            st.writer = Some(self.start(frame.width, frame.height)?);
        }
        let Some(writer) = st.writer.as_mut() else {
            return Err(EncodeError::Closed {
                path: self.path.clone(),
            });
        };
        writer
            .write_image_data(frame.rgba)
            .map_err(|e| self.png_err(e))?;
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
        let mut st = self.lock();
        if st.closed {
            return Err(EncodeError::Closed {
                path: self.path.clone(),
            });
        }
        check_size(&mut st.clip, &self.path, index, frame)?;
        // Timed from here (waiting for the lock is not encoding); the png crate writes as it
        // compresses, and the file's share goes to writing.
        let result = self.counters.encoding(|| {
            super::util::feed_in_order(
                &mut *st,
                |s: &mut ApngState| &mut s.reorder,
                &self.path,
                index,
                frame,
                |s, f| self.consume(s, f),
            )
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
        let result = match st.writer.take() {
            Some(w) => self
                .counters
                .encoding(|| w.finish().map_err(|e| self.png_err(e))),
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
        // Drop the writer (closing the file) before removing it.
        st.writer = None;
        st.reorder.clear();
        drop(st);
        remove_quietly(&self.tmp);
    }

    fn stats(&self) -> SinkStats {
        self.counters.stats()
    }

    fn order(&self) -> FrameOrder {
        FrameOrder::InOrder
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
