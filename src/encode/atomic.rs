//! Atomic file output, the one routine every writer of a file uses (the encoders, the PNG
//! sequence's frames and its write probe, `strider export`, `strider plot`).
//!
//! A file is written to a temporary beside its target and renamed over the target when
//! complete, so the target is always either its previous content or the complete new one.
//!
//! * The temporary is `DIR/.NAME.<pid>.<n>.tmp` for the target `DIR/NAME`: hidden, in the
//!   target's directory (a rename within one file system is atomic), with an extension no
//!   encoder or ffmpeg pattern picks up, and a name no other writer uses: `<pid>` is this
//!   process and `<n>` a counter of this process's temporaries, so two runs (or two sinks)
//!   writing the same target never share a temporary.
//! * It is created with `O_CREAT | O_EXCL` ([`OpenOptions::create_new`]): an existing file
//!   or a symlink planted at that name is never opened, followed or truncated; the next
//!   name is tried instead.
//! * `TempPath` removes the temporary when it is dropped without `TempPath::commit`:
//!   on every error path, on an early return and when unwinding from a panic.
//!
//! * While it exists, the temporary is on this process's list of live outputs, with the
//!   writer processes it started (ffmpeg): [`abandon_outputs`] kills those and removes
//!   those temporaries, for a process that must exit now (a second SIGTERM, or a stage
//!   that did not stop in time) without running the writers' own clean-up.
//!
//! It lives under `encode` because the encoders are most of its users; `cli` and `plot`
//! reach it as `crate::encode::atomic`.

use std::ffi::OsString;
use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

/// Temporaries created by this process so far: the `<n>` of the next name.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Names tried before giving up when every one is taken (planted or left by a crashed run
/// of a process with the same id).
const ATTEMPTS: u32 = 64;

/// Longest part of the target's name kept in the temporary's name, bytes (file names are
/// at most 255 bytes; the rest of the name takes up to 32).
const NAME_KEPT: usize = 200;

/// The outputs in progress: live temporaries and the writer processes started for them.
#[derive(Default)]
struct Live {
    /// Set by [`abandon_outputs`]: no new temporary or writer may start.
    closed: bool,
    temporaries: Vec<PathBuf>,
    /// Children by the id of their [`LiveChild`] handle.
    children: Vec<(u64, Child)>,
    next_child: u64,
}

static LIVE: Mutex<Live> = Mutex::new(Live {
    closed: false,
    temporaries: Vec::new(),
    children: Vec::new(),
    next_child: 0,
});

/// The list, also after a panic of a thread that held it (the list stays consistent: every
/// change is one push or one removal).
fn live() -> MutexGuard<'static, Live> {
    LIVE.lock().unwrap_or_else(|p| p.into_inner())
}

fn abandoned() -> io::Error {
    io::Error::new(
        io::ErrorKind::Interrupted,
        "interrupted: the process is exiting",
    )
}

/// Kills every writer process this process started that is still running (ffmpeg) and
/// removes every temporary file it has not yet committed or removed; from then on no new
/// temporary or writer can be made (creating one fails). For a process that is about to
/// exit without unwinding (`std::process::exit` after a second interrupt): its files are
/// then either their previous content or complete, and no writer outlives it. Safe to call
/// from any thread while other threads write (a writer committing its temporary finishes
/// the rename first, or fails); returns how many temporaries it removed.
pub fn abandon_outputs() -> usize {
    let mut live = live();
    live.closed = true;
    for (_, child) in live.children.iter_mut() {
        let _ = child.kill();
        let _ = child.wait();
    }
    live.children.clear();
    let mut removed = 0;
    for path in live.temporaries.drain(..) {
        if fs::remove_file(&path).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// A child process on the list of live outputs: [`abandon_outputs`] kills it. It is
/// reaped only while the list is locked, so its process id is never reused while listed.
#[derive(Debug)]
pub(crate) struct LiveChild(u64);

impl LiveChild {
    /// Puts `child` on the list; refused (and the child killed) once outputs were
    /// abandoned.
    pub fn adopt(mut child: Child) -> io::Result<LiveChild> {
        let mut live = live();
        if live.closed {
            let _ = child.kill();
            let _ = child.wait();
            return Err(abandoned());
        }
        let id = live.next_child;
        live.next_child += 1;
        live.children.push((id, child));
        Ok(LiveChild(id))
    }

    /// Kills the child (if it still runs).
    pub fn kill(&self) {
        let mut live = live();
        if let Some((_, c)) = live.children.iter_mut().find(|(i, _)| *i == self.0) {
            let _ = c.kill();
        }
    }

    /// Waits for the child to exit and takes it off the list. The list is locked only to
    /// look, a few milliseconds apart, so [`abandon_outputs`] is never kept waiting. A
    /// child already killed by [`abandon_outputs`] reports an interruption.
    pub fn wait(self) -> io::Result<ExitStatus> {
        loop {
            {
                let mut live = live();
                let Some(k) = live.children.iter().position(|(i, _)| *i == self.0) else {
                    return Err(abandoned());
                };
                match live.children[k].1.try_wait() {
                    Ok(Some(status)) => {
                        live.children.swap_remove(k);
                        return Ok(status);
                    }
                    Ok(None) => {}
                    Err(e) => {
                        live.children.swap_remove(k);
                        return Err(e);
                    }
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

impl Drop for LiveChild {
    /// A child whose handle is dropped without [`LiveChild::wait`] is killed and reaped.
    fn drop(&mut self) {
        let mut live = live();
        if let Some(k) = live.children.iter().position(|(i, _)| *i == self.0) {
            let (_, mut c) = live.children.swap_remove(k);
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// A writing step of an atomic output that failed, with the file it concerns.
#[derive(Debug)]
pub struct AtomicError {
    /// What was being done: `creating`, `writing` or `renaming`.
    pub action: &'static str,
    /// The temporary (for `creating`: the target, the temporary has no name yet).
    pub path: PathBuf,
    /// The target, for `renaming`.
    pub target: Option<PathBuf>,
    /// The operating system's reason.
    pub source: io::Error,
}

impl fmt::Display for AtomicError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.action, &self.target) {
            ("creating", _) => write!(
                f,
                "creating a temporary file for {}: {}",
                self.path.display(),
                self.source
            ),
            (action, Some(target)) => write!(
                f,
                "{action} {} to {}: {}",
                self.path.display(),
                target.display(),
                self.source
            ),
            (action, None) => write!(f, "{action} {}: {}", self.path.display(), self.source),
        }
    }
}

impl std::error::Error for AtomicError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// The operating system's error, for callers that report the target's path themselves.
impl From<AtomicError> for io::Error {
    fn from(e: AtomicError) -> io::Error {
        e.source
    }
}

/// The directory a file output lives in (`.` for a bare file name).
pub(crate) fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A temporary file beside its target, removed when dropped unless committed.
///
/// Created by [`TempPath::create`], which also returns the open file; the file can be moved
/// anywhere (a buffered writer, an encoder) while this guard stays where cleanup can find
/// it.
#[derive(Debug)]
pub(crate) struct TempPath {
    path: PathBuf,
    target: PathBuf,
    /// False once committed or removed.
    armed: bool,
}

impl TempPath {
    /// Creates a new, empty temporary for `target` (see the module documentation for its
    /// name and the creation rule) and opens it for writing.
    pub fn create(target: &Path) -> Result<(TempPath, File), AtomicError> {
        let fail = |source| AtomicError {
            action: "creating",
            path: target.to_path_buf(),
            target: None,
            source,
        };
        let Some(name) = target.file_name() else {
            return Err(fail(io::Error::new(
                io::ErrorKind::InvalidInput,
                "not a file name",
            )));
        };
        let mut stem = name.to_string_lossy().into_owned();
        if stem.len() > NAME_KEPT {
            let mut cut = NAME_KEPT;
            while !stem.is_char_boundary(cut) {
                cut -= 1;
            }
            stem.truncate(cut);
        }
        let dir = parent_dir(target);
        let pid = std::process::id();
        let mut last = None;
        for _ in 0..ATTEMPTS {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let mut file_name = OsString::from(".");
            file_name.push(&stem);
            file_name.push(format!(".{pid}.{n}.tmp"));
            let path = dir.join(file_name);
            // Opened and listed in one step, so an abandon sees every temporary on disk.
            let mut live = live();
            if live.closed {
                return Err(fail(abandoned()));
            }
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => {
                    live.temporaries.push(path.clone());
                    return Ok((
                        TempPath {
                            path,
                            target: target.to_path_buf(),
                            armed: true,
                        },
                        file,
                    ));
                }
                // Someone else's file (or link) under that name: leave it, try the next.
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => return Err(fail(e)),
            }
        }
        Err(fail(last.unwrap_or_else(|| {
            io::Error::from(io::ErrorKind::AlreadyExists)
        })))
    }

    /// The temporary's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Renames the (complete, closed or flushed) temporary over its target. On failure the
    /// temporary is removed and the target is left as it was.
    pub fn commit(mut self) -> Result<(), AtomicError> {
        // Renamed and delisted in one step: an abandon finds it either listed and on disk,
        // or in place.
        let mut live = live();
        if live.closed {
            return Err(AtomicError {
                action: "renaming",
                path: self.path.clone(),
                target: Some(self.target.clone()),
                source: abandoned(),
            });
        }
        match fs::rename(&self.path, &self.target) {
            Ok(()) => {
                self.armed = false;
                unlist(&mut live, &self.path);
                Ok(())
            }
            Err(source) => Err(AtomicError {
                action: "renaming",
                path: self.path.clone(),
                target: Some(self.target.clone()),
                source,
            }),
        }
    }
}

/// Takes `path` off the list of live temporaries.
fn unlist(live: &mut Live, path: &Path) {
    if let Some(k) = live.temporaries.iter().rposition(|p| p == path) {
        live.temporaries.swap_remove(k);
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        if self.armed {
            let mut live = live();
            // Not found (already removed by a cleanup) and every other error are ignored:
            // this runs on error paths, where there is nothing better to do.
            let _ = fs::remove_file(&self.path);
            unlist(&mut live, &self.path);
        }
    }
}

/// Writes `target` atomically: `write` streams the content into a buffered writer over a
/// new temporary (see the module documentation), which is flushed, synced to disk and
/// renamed over `target`. On any error — `write`'s own, or creating, writing, syncing or
/// renaming — the temporary is removed and `target` keeps its previous content.
pub fn write_atomically<E: From<AtomicError>>(
    target: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>,
) -> Result<(), E> {
    let (tmp, file) = TempPath::create(target)?;
    let mut out = BufWriter::new(file);
    write(&mut out)?;
    let writing = |source| AtomicError {
        action: "writing",
        path: tmp.path().to_path_buf(),
        target: None,
        source,
    };
    let file = out.into_inner().map_err(|e| writing(e.into_error()))?;
    file.sync_all().map_err(writing)?;
    drop(file);
    tmp.commit()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encode::util::ScratchDir;
    use std::io::Write;

    fn scratch(name: &str) -> ScratchDir {
        ScratchDir::new(&format!("atomic-{name}"))
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .expect("read dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn write_str(target: &Path, s: &str) -> io::Result<()> {
        write_atomically(target, |out| out.write_all(s.as_bytes()))
    }

    #[test]
    fn temporaries_have_unique_hidden_names_beside_the_target() {
        let dir = scratch("names");
        let target = dir.join("out.gif");
        let (a, _fa) = TempPath::create(&target).expect("a");
        let (b, _fb) = TempPath::create(&target).expect("b");
        assert_ne!(a.path(), b.path());
        for t in [&a, &b] {
            let name = t.path().file_name().expect("name").to_string_lossy();
            assert!(name.starts_with(".out.gif."), "{name}");
            assert!(name.ends_with(".tmp"), "{name}");
            assert!(
                name.contains(&format!(".{}.", std::process::id())),
                "{name}"
            );
            assert_eq!(t.path().parent(), Some(dir.as_path()));
            assert_eq!(t.target(), target);
        }
        drop((a, b));
        assert!(listing(&dir).is_empty(), "dropped temporaries are removed");
    }

    #[test]
    fn a_long_name_is_shortened_in_the_temporary() {
        let dir = scratch("long");
        let target = dir.join("é".repeat(120));
        write_str(&target, "x").expect("write");
        assert_eq!(fs::read_to_string(&target).expect("read"), "x");
    }

    #[cfg(unix)]
    #[test]
    fn planted_files_and_links_are_never_followed_or_truncated() {
        let dir = scratch("planted");
        let victim = dir.join("victim.txt");
        fs::write(&victim, "precious").expect("victim");
        let target = dir.join("out.csv");
        // The old fixed temporary name, and the next names this process would pick.
        std::os::unix::fs::symlink(&victim, dir.join(".out.csv.tmp")).expect("link");
        let pid = std::process::id();
        let next = COUNTER.load(Ordering::Relaxed);
        for n in next..next + 4 {
            std::os::unix::fs::symlink(&victim, dir.join(format!(".out.csv.{pid}.{n}.tmp")))
                .expect("link");
        }
        fs::write(
            dir.join(format!(".out.csv.{pid}.{}.tmp", next + 4)),
            "theirs",
        )
        .expect("file");
        write_str(&target, "new content").expect("write");
        assert_eq!(fs::read_to_string(&target).expect("read"), "new content");
        assert_eq!(fs::read_to_string(&victim).expect("victim"), "precious");
        assert_eq!(
            fs::read_to_string(dir.join(format!(".out.csv.{pid}.{}.tmp", next + 4)))
                .expect("theirs"),
            "theirs"
        );
        for n in next..next + 4 {
            let link = dir.join(format!(".out.csv.{pid}.{n}.tmp"));
            assert!(fs::symlink_metadata(&link)
                .expect("still there")
                .file_type()
                .is_symlink());
        }
        assert!(fs::symlink_metadata(dir.join(".out.csv.tmp"))
            .expect("old name")
            .file_type()
            .is_symlink());
    }

    #[test]
    fn parallel_writers_each_leave_a_complete_file() {
        let dir = scratch("parallel");
        let target = dir.join("out.bin");
        let size = 1 << 20;
        for round in 0..8 {
            std::thread::scope(|s| {
                for byte in [b'a', b'b', b'c'] {
                    let target = &target;
                    s.spawn(move || {
                        write_atomically(target, |out| -> io::Result<()> {
                            // Small writes with yields, so the writers interleave.
                            let chunk = vec![byte; 4096];
                            for _ in 0..size / chunk.len() {
                                out.write_all(&chunk)?;
                                std::thread::yield_now();
                            }
                            Ok(())
                        })
                        .expect("write");
                    });
                }
            });
            let got = fs::read(&target).expect("read");
            assert_eq!(got.len(), size, "round {round}");
            assert!(
                got.iter().all(|&b| b == got[0]),
                "round {round}: a mix of writers"
            );
            assert_eq!(listing(&dir), ["out.bin"], "round {round}");
        }
    }

    #[test]
    fn an_error_mid_write_keeps_the_old_content_and_no_temporary() {
        let dir = scratch("error");
        let target = dir.join("out.txt");
        fs::write(&target, "old").expect("old");
        let err = write_atomically(&target, |out| -> io::Result<()> {
            out.write_all(&[b'x'; 100_000])?;
            Err(io::Error::other("the exporter failed"))
        })
        .expect_err("fails");
        assert_eq!(err.to_string(), "the exporter failed");
        assert_eq!(fs::read_to_string(&target).expect("read"), "old");
        assert_eq!(listing(&dir), ["out.txt"]);
        // A panic in the writer too.
        let caught = std::panic::catch_unwind(|| {
            let _ = write_atomically(&target, |out| -> io::Result<()> {
                out.write_all(b"partial")?;
                panic!("writer bug");
            });
        });
        assert!(caught.is_err());
        assert_eq!(fs::read_to_string(&target).expect("read"), "old");
        assert_eq!(listing(&dir), ["out.txt"]);
    }

    #[test]
    fn a_failed_rename_removes_the_temporary() {
        let dir = scratch("rename");
        let target = dir.join("sub");
        fs::create_dir(&target).expect("dir");
        fs::write(target.join("keep"), "k").expect("file");
        let err = write_str(&target, "x").expect_err("a directory is in the way");
        assert!(!err.to_string().is_empty());
        assert_eq!(listing(&dir), ["sub"]);
        assert_eq!(listing(&target), ["keep"]);
    }

    #[test]
    fn a_missing_directory_is_an_error_naming_the_target() {
        let dir = scratch("missing");
        let target = dir.join("no-such-dir").join("out.txt");
        let err = TempPath::create(&target).expect_err("no directory");
        assert_eq!(err.source.kind(), io::ErrorKind::NotFound);
        assert!(err.to_string().contains("out.txt"), "{err}");
        assert!(TempPath::create(Path::new("/")).is_err(), "not a file name");
    }
}
