//! Shared helpers: directory checks, error mapping, frame sizes, time counters.

use std::fs;
use std::io::{self, Write};
use std::path::Path;

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

pub(crate) use super::atomic::parent_dir;
use super::atomic::TempPath;
use super::error::EncodeError;
use super::frame::{Frame, SinkStats};

/// Checks that `path` can become an output file: not a directory, and its parent exists (it is
/// created if missing) and is a directory.
pub(crate) fn prepare_file_output(path: &Path) -> Result<(), EncodeError> {
    if path.is_dir() {
        return Err(EncodeError::IsADirectory {
            path: path.to_path_buf(),
        });
    }
    ensure_dir(&parent_dir(path)).map(|_| ())
}

/// Creates `dir` (and its parents) if missing. Returns whether it was created.
pub(crate) fn ensure_dir(dir: &Path) -> Result<bool, EncodeError> {
    match fs::metadata(dir) {
        Ok(m) if m.is_dir() => return Ok(false),
        Ok(_) => {
            return Err(EncodeError::NotADirectory {
                path: dir.to_path_buf(),
            })
        }
        Err(_) => {}
    }
    // A file somewhere up the chain gives a confusing "Not a directory" from the OS: name it.
    for ancestor in dir.ancestors().skip(1) {
        if ancestor.as_os_str().is_empty() {
            break;
        }
        if let Ok(m) = fs::metadata(ancestor) {
            if !m.is_dir() {
                return Err(EncodeError::NotADirectory {
                    path: ancestor.to_path_buf(),
                });
            }
            break;
        }
    }
    fs::create_dir_all(dir).map_err(|source| EncodeError::UnwritableDirectory {
        path: dir.to_path_buf(),
        source,
    })?;
    Ok(true)
}

/// Maps an I/O error on `path` to the most helpful variant.
pub(crate) fn io_err(path: &Path, source: io::Error) -> EncodeError {
    if source.kind() == io::ErrorKind::PermissionDenied {
        EncodeError::UnwritableDirectory {
            path: parent_dir(path),
            source,
        }
    } else {
        EncodeError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// A new temporary for the output file `target` (unique name, created exclusively: see
/// `encode::atomic`), with its errors as [`EncodeError`]s about `target`.
pub(crate) fn create_temp(target: &Path) -> Result<(TempPath, fs::File), EncodeError> {
    TempPath::create(target).map_err(|e| io_err(target, e.source))
}

/// Renames a finished temporary over its target ([`TempPath::commit`]; on failure the
/// temporary is removed).
pub(crate) fn commit(tmp: TempPath) -> Result<(), EncodeError> {
    let target = tmp.target().to_path_buf();
    tmp.commit().map_err(|e| io_err(&target, e.source))
}

/// Removes a file, ignoring "not found" and every other error (used on error paths).
pub(crate) fn remove_quietly(path: &Path) {
    let _ = fs::remove_file(path);
}

/// Owned copy of a frame for the reorder buffer.
#[derive(Debug, Clone)]
pub(crate) struct OwnedFrame {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

impl OwnedFrame {
    pub fn from_frame(frame: &Frame<'_>) -> Self {
        OwnedFrame {
            width: frame.width,
            height: frame.height,
            rgba: frame.rgba.to_vec(),
        }
    }

    pub fn as_frame(&self) -> Frame<'_> {
        Frame {
            width: self.width,
            height: self.height,
            rgba: &self.rgba,
        }
    }
}

/// Checks that a frame matches the clip's size, recording the size on the first frame.
pub(crate) fn check_size(
    clip: &mut Option<(u32, u32)>,
    path: &Path,
    index: u32,
    frame: &Frame<'_>,
) -> Result<(), EncodeError> {
    match *clip {
        None => {
            *clip = Some((frame.width, frame.height));
            Ok(())
        }
        Some((w, h)) if (w, h) == (frame.width, frame.height) => Ok(()),
        Some((w, h)) => Err(EncodeError::FrameSizeMismatch {
            path: path.to_path_buf(),
            index,
            width: frame.width,
            height: frame.height,
            clip_width: w,
            clip_height: h,
        }),
    }
}

/// What every sink counts for its [`SinkStats`]: frames written, time spent encoding and
/// writing, bytes written. Shared by the worker threads (relaxed atomics: each counter is
/// only ever added to, and read once the clip is done).
#[derive(Debug, Default)]
pub(crate) struct SinkCounters {
    frames: AtomicU64,
    encode_nanos: AtomicU64,
    /// Shared with the [`TimedWriter`]s of sinks whose encoder writes as it goes.
    write_nanos: Arc<AtomicU64>,
    bytes: Arc<AtomicU64>,
}

impl SinkCounters {
    /// One more frame written.
    pub fn frame_written(&self) {
        self.frames.fetch_add(1, Ordering::Relaxed);
    }

    /// `d` more spent encoding.
    pub fn add_encode(&self, d: Duration) {
        add_nanos(&self.encode_nanos, d);
    }

    /// `d` more spent writing.
    pub fn add_write(&self, d: Duration) {
        add_nanos(&self.write_nanos, d);
    }

    /// `n` more bytes written.
    pub fn add_bytes(&self, n: usize) {
        self.bytes.fetch_add(n as u64, Ordering::Relaxed);
    }

    /// Runs `f`, an encoder that writes as it goes through a [`TimedWriter`] of these
    /// counters: its time less the writer's goes to encoding. (Under a sink's lock, so no
    /// other thread writes meanwhile.)
    pub fn encoding<R>(&self, f: impl FnOnce() -> R) -> R {
        let t = Instant::now();
        let write_before = self.write_nanos.load(Ordering::Relaxed);
        let r = f();
        let wrote = self
            .write_nanos
            .load(Ordering::Relaxed)
            .saturating_sub(write_before);
        let spent = u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.encode_nanos
            .fetch_add(spent.saturating_sub(wrote), Ordering::Relaxed);
        r
    }

    /// `inner`, with the time and bytes of every write added to these counters.
    pub fn timed<W>(&self, inner: W) -> TimedWriter<W> {
        TimedWriter {
            inner,
            nanos: Arc::clone(&self.write_nanos),
            bytes: Arc::clone(&self.bytes),
        }
    }

    /// The counts so far.
    pub fn stats(&self) -> SinkStats {
        SinkStats {
            frames: self.frames.load(Ordering::Relaxed),
            encode_seconds: self.encode_nanos.load(Ordering::Relaxed) as f64 * 1e-9,
            write_seconds: self.write_nanos.load(Ordering::Relaxed) as f64 * 1e-9,
            bytes_written: self.bytes.load(Ordering::Relaxed),
        }
    }
}

/// A `Write` that adds the time spent in the inner writer, and the bytes it took, to a
/// sink's [`SinkCounters`], so a sink whose encoder interleaves compression and file writing
/// (APNG, GIF) still reports them apart.
pub(crate) struct TimedWriter<W> {
    inner: W,
    nanos: Arc<AtomicU64>,
    bytes: Arc<AtomicU64>,
}

impl<W: Write> Write for TimedWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let t = Instant::now();
        let n = self.inner.write(buf)?;
        add_nanos(&self.nanos, t.elapsed());
        self.bytes.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        let t = Instant::now();
        let r = self.inner.flush();
        add_nanos(&self.nanos, t.elapsed());
        r
    }
}

/// Adds a duration to an atomic nanosecond counter (saturating at about 584 years).
fn add_nanos(counter: &AtomicU64, d: Duration) {
    let nanos = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
    counter.fetch_add(nanos, Ordering::Relaxed);
}

/// A fresh directory under the system's temporary directory for one unit test (unique to
/// the process and `name`), removed when dropped.
#[cfg(test)]
pub(crate) struct ScratchDir(std::path::PathBuf);

#[cfg(test)]
impl ScratchDir {
    pub(crate) fn new(name: &str) -> ScratchDir {
        let dir = std::env::temp_dir().join(format!("strider-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch dir");
        ScratchDir(dir)
    }
}

#[cfg(test)]
impl std::ops::Deref for ScratchDir {
    type Target = std::path::PathBuf;
    fn deref(&self) -> &std::path::PathBuf {
        &self.0
    }
}

#[cfg(test)]
impl AsRef<std::path::Path> for ScratchDir {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

#[cfg(test)]
impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
