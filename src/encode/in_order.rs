//! The skeleton the in-order sinks (APNG, GIF, MP4) share: frames arrive in any order
//! from any thread and are written in index order, through one temporary file.
//!
//! [`InOrder`] holds what every such sink does the same way: the reorder buffer (frames
//! that arrived early wait, by index, for the ones before them), the clip's frame range
//! and size, the count of frames written, the check at `finish` that every frame arrived
//! and was written ([`EncodeError::MissingFrames`], counted the same way for every
//! format), the temporary ([`TempPath`]: created for the first frame, renamed at `finish`,
//! removed by `abort`/`cleanup`) and the closed state. A format plugs in its own steps as
//! an [`InOrderFormat`]: open the output, take frame `k`'s turn, end the output, drop what
//! it holds.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};
use std::time::Instant;

use super::atomic::TempPath;
use super::error::EncodeError;
use super::frame::{Frame, SinkStats};
use super::util::{check_size, commit, create_temp, SinkCounters};

/// Holds items that arrived before their turn, by index, so an in-order writer can take
/// them in any order and still produce the same bytes.
#[derive(Debug)]
pub(crate) struct Reorder<T> {
    /// The next index to be taken.
    next: u32,
    /// Items waiting for their turn, by index (all after `next`).
    pending: BTreeMap<u32, T>,
}

impl<T> Reorder<T> {
    /// An empty buffer whose first turn is `first`.
    pub fn new(first: u32) -> Self {
        Reorder {
            next: first,
            pending: BTreeMap::new(),
        }
    }

    /// The next index to be taken.
    pub fn next(&self) -> u32 {
        self.next
    }

    /// Takes the turn of `index` if it is next (returns true and moves on); otherwise
    /// returns false and leaves the turn where it is.
    pub fn take_if_next(&mut self, index: u32) -> bool {
        let next = index == self.next;
        if next {
            self.next = self.next.saturating_add(1);
        }
        next
    }

    /// Queues `item` for `index`; errors on an index already taken or queued.
    pub fn push(&mut self, path: &Path, index: u32, item: T) -> Result<(), EncodeError> {
        if index < self.next || self.pending.contains_key(&index) {
            return Err(EncodeError::BadFrameIndex {
                path: path.to_path_buf(),
                index,
                reason: format!("already written or before the first frame {}", self.next),
            });
        }
        self.pending.insert(index, item);
        Ok(())
    }

    /// Takes the next item if it has arrived, moving the turn on.
    pub fn pop_ready(&mut self) -> Option<T> {
        let item = self.pending.remove(&self.next)?;
        self.next = self.next.saturating_add(1);
        Some(item)
    }

    /// How many items are waiting.
    pub fn pending_len(&self) -> usize {
        self.pending.len()
    }

    /// The highest index waiting, if any.
    pub fn last_pending(&self) -> Option<u32> {
        self.pending.keys().next_back().copied()
    }

    /// Drops every waiting item.
    pub fn clear(&mut self) {
        self.pending.clear();
    }
}

/// What a format's steps are given: the sink's paths, counters and the clip.
#[derive(Debug)]
pub(crate) struct Ctx<'a> {
    /// The final output path (for errors that concern the output).
    pub path: &'a Path,
    /// The temporary being written (the final path while there is none yet).
    pub tmp: &'a Path,
    /// The sink's time and byte counters.
    pub counters: &'a SinkCounters,
    /// The clip's frame size, pixels (that of its first frame; `(0, 0)` before any).
    pub size: (u32, u32),
    /// Index of the clip's first frame.
    pub first: u32,
    /// Frames whose turn has come so far.
    pub frames: u32,
}

/// The format-specific steps of an in-order sink.
///
/// Every step runs under the sink's lock, in clip order, and inside
/// [`SinkCounters::encoding`] (time less the writes a format makes through
/// [`SinkCounters::timed`] or reports with [`SinkCounters::add_write`] counts as encoding).
pub(crate) trait InOrderFormat: Send {
    /// A frame waiting for its turn: what the sink prepared outside the lock (APNG: the
    /// compressed image; GIF: palette indices; MP4: a copy of the frame).
    type Pending: Send;
    /// What a turn hands back to the thread that delivered the frame (GIF: the cut frame,
    /// to compress outside the lock); `()` for most formats.
    type Out;
    /// Opens the output before the first frame's turn; `file` is the new, empty temporary
    /// at `ctx.tmp` (a format that has another program write it may close it).
    fn start(&mut self, ctx: &Ctx<'_>, file: File) -> Result<(), EncodeError>;
    /// Frame `k` of the clip (`k = index − first`): writes it, or does the part of its
    /// work that depends on the frames before it.
    fn take_turn(
        &mut self,
        ctx: &Ctx<'_>,
        k: u32,
        item: Self::Pending,
    ) -> Result<Self::Out, EncodeError>;
    /// Ends the output after the last frame (trailer, flush, waiting for ffmpeg), before
    /// the temporary is renamed into place.
    fn end(&mut self, ctx: &Ctx<'_>) -> Result<(), EncodeError>;
    /// Drops open files and processes (abort, cleanup): nothing more will be written.
    fn discard(&mut self);
}

struct State<F: InOrderFormat> {
    closed: bool,
    reorder: Reorder<F::Pending>,
    /// The clip's frame size, set by the first frame.
    size: Option<(u32, u32)>,
    /// The temporary, once the output is started.
    tmp: Option<TempPath>,
    /// Frames whose turn failed (they are not in the output).
    lost: u32,
    /// The first of them.
    first_lost: Option<u32>,
    format: F,
}

/// An in-order sink's shared part: see the module documentation.
pub(crate) struct InOrder<F: InOrderFormat> {
    path: PathBuf,
    first: u32,
    /// One past the last frame, when the clip's length is known.
    end: Option<u32>,
    state: Mutex<State<F>>,
    counters: SinkCounters,
}

impl<F: InOrderFormat> InOrder<F> {
    /// A sink for `path` whose frames are `first ..`, `frame_count` of them if known.
    /// Nothing is created until the first frame's turn.
    pub fn new(path: PathBuf, first: u32, frame_count: Option<u32>, format: F) -> Self {
        InOrder {
            path,
            first,
            end: frame_count.map(|n| first.saturating_add(n)),
            state: Mutex::new(State {
                closed: false,
                reorder: Reorder::new(first),
                size: None,
                tmp: None,
                lost: 0,
                first_lost: None,
                format,
            }),
            counters: SinkCounters::default(),
        }
    }

    /// Declares the clip's length: frames outside `first .. first + frame_count` are
    /// refused and `finish` reports the ones that never came.
    pub fn set_frame_count(&mut self, frame_count: u32) {
        self.end = Some(self.first.saturating_add(frame_count));
    }

    /// The final output path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The sink's counters.
    pub fn counters(&self) -> &SinkCounters {
        &self.counters
    }

    /// The counts so far.
    pub fn stats(&self) -> SinkStats {
        self.counters.stats()
    }

    fn lock(&self) -> MutexGuard<'_, State<F>> {
        // A worker that panicked under the lock leaves state that cleanup can still use.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn closed(&self) -> EncodeError {
        EncodeError::Closed {
            path: self.path.clone(),
        }
    }

    /// Refuses an index outside the clip's range (cheap, before a frame's work is done).
    pub fn check_index(&self, index: u32) -> Result<(), EncodeError> {
        match self.end {
            Some(end) if index < self.first || index >= end => Err(EncodeError::BadFrameIndex {
                path: self.path.clone(),
                index,
                reason: format!("the clip is frames {}..{end}", self.first),
            }),
            _ => Ok(()),
        }
    }

    /// Hands frame `index` (prepared as `item`) to the format: takes its turn now if it is
    /// next, and then the turns of the frames that were waiting behind it; otherwise queues
    /// it. Returns what the turns taken by this call handed back, in clip order.
    pub fn feed(
        &self,
        index: u32,
        frame: &Frame<'_>,
        item: F::Pending,
    ) -> Result<Vec<F::Out>, EncodeError> {
        self.feed_with(index, frame, item, |item| item, F::take_turn)
    }

    /// [`feed`](Self::feed) for an `item` that is only turned into a
    /// [`Pending`](InOrderFormat::Pending) (by `queue`) if it has to wait: a frame whose
    /// turn it is goes to `now` as it is (MP4 copies only the frames that wait).
    pub fn feed_with<T>(
        &self,
        index: u32,
        frame: &Frame<'_>,
        item: T,
        queue: impl FnOnce(T) -> F::Pending,
        now: impl FnOnce(&mut F, &Ctx<'_>, u32, T) -> Result<F::Out, EncodeError>,
    ) -> Result<Vec<F::Out>, EncodeError> {
        let mut guard = self.lock();
        let st = &mut *guard;
        if st.closed {
            return Err(self.closed());
        }
        check_size(&mut st.size, &self.path, index, frame)?;
        let outs = self.counters.encoding(|| {
            if !st.reorder.take_if_next(index) {
                st.reorder.push(&self.path, index, queue(item))?;
                return Ok(Vec::new());
            }
            let mut outs = Vec::new();
            outs.push(self.turn(st, index, |format, ctx, k| now(format, ctx, k, item))?);
            while let Some(next) = st.reorder.pop_ready() {
                let index = st.reorder.next() - 1;
                outs.push(self.turn(st, index, |format, ctx, k| format.take_turn(ctx, k, next))?);
            }
            Ok(outs)
        })?;
        drop(guard);
        self.counters.frame_written();
        Ok(outs)
    }

    /// Takes frame `index`'s turn (already counted as taken): starts the output first if
    /// needed; a failed turn is remembered as a lost frame.
    fn turn(
        &self,
        st: &mut State<F>,
        index: u32,
        step: impl FnOnce(&mut F, &Ctx<'_>, u32) -> Result<F::Out, EncodeError>,
    ) -> Result<F::Out, EncodeError> {
        let size = st.size.unwrap_or((0, 0));
        let frames = st.reorder.next() - self.first;
        if st.tmp.is_none() {
            let started = create_temp(&self.path).and_then(|(tmp, file)| {
                let ctx = self.ctx(Some(&tmp), size, frames);
                st.format.start(&ctx, file)?;
                Ok(tmp)
            });
            match started {
                Ok(tmp) => st.tmp = Some(tmp),
                Err(e) => {
                    self.lose(st, index);
                    return Err(e);
                }
            }
        }
        let ctx = self.ctx(st.tmp.as_ref(), size, frames);
        let result = step(&mut st.format, &ctx, index - self.first);
        if result.is_err() {
            self.lose(st, index);
        }
        result
    }

    fn lose(&self, st: &mut State<F>, index: u32) {
        st.lost = st.lost.saturating_add(1);
        st.first_lost.get_or_insert(index);
    }

    fn ctx<'a>(&'a self, tmp: Option<&'a TempPath>, size: (u32, u32), frames: u32) -> Ctx<'a> {
        Ctx {
            path: &self.path,
            tmp: tmp.map_or(&self.path, TempPath::path),
            counters: &self.counters,
            size,
            first: self.first,
            frames,
        }
    }

    /// Runs `f` on the format under the lock (and [`SinkCounters::encoding`]), for work
    /// after a turn (GIF: writing frames compressed outside the lock). Errors with
    /// [`EncodeError::Closed`] once the sink is finished or aborted.
    pub fn with_format<R>(
        &self,
        f: impl FnOnce(&mut F, &Ctx<'_>) -> Result<R, EncodeError>,
    ) -> Result<R, EncodeError> {
        let mut guard = self.lock();
        let st = &mut *guard;
        if st.closed {
            return Err(self.closed());
        }
        let ctx = self.ctx(
            st.tmp.as_ref(),
            st.size.unwrap_or((0, 0)),
            st.reorder.next() - self.first,
        );
        self.counters.encoding(|| f(&mut st.format, &ctx))
    }

    /// The frames missing from the output: `(how many, the first)`. Those that never
    /// arrived: every index from the next turn to the end of the clip (or, when its length
    /// is unknown, to the last frame that arrived) that is not waiting; and those whose
    /// turn failed.
    fn missing(&self, st: &State<F>) -> Option<(u32, u32)> {
        let next = st.reorder.next();
        let end = self
            .end
            .or_else(|| st.reorder.last_pending().map(|last| last.saturating_add(1)))
            .unwrap_or(next)
            .max(next);
        let waiting = u32::try_from(st.reorder.pending_len()).unwrap_or(u32::MAX);
        let absent = (end - next).saturating_sub(waiting);
        let missing = absent.saturating_add(st.lost);
        (missing > 0).then(|| (missing, st.first_lost.unwrap_or(next)))
    }

    /// Completes the output: checks that every frame arrived and was written, ends the
    /// format's output and renames the temporary into place. On any error the output is
    /// aborted (the temporary removed).
    pub fn finish(&self) -> Result<SinkStats, EncodeError> {
        let mut guard = self.lock();
        let st = &mut *guard;
        if st.closed {
            return Err(self.closed());
        }
        st.closed = true;
        if let Some((missing, first)) = self.missing(st) {
            drop(guard);
            self.cleanup();
            return Err(EncodeError::MissingFrames {
                path: self.path.clone(),
                missing,
                first,
            });
        }
        let Some(tmp) = st.tmp.take() else {
            drop(guard);
            self.cleanup();
            return Err(EncodeError::NoFrames {
                path: self.path.clone(),
            });
        };
        let ctx = self.ctx(
            Some(&tmp),
            st.size.unwrap_or((0, 0)),
            st.reorder.next() - self.first,
        );
        let ended = st.format.end(&ctx);
        drop(guard);
        let t = Instant::now();
        let result = ended.and_then(|()| commit(tmp));
        self.counters.add_write(t.elapsed());
        if result.is_err() {
            self.cleanup();
        }
        result.map(|()| self.stats())
    }

    /// Closes the sink and removes its temporary: the format's files and processes are
    /// dropped first. Idempotent.
    pub fn cleanup(&self) {
        let mut st = self.lock();
        st.closed = true;
        st.reorder.clear();
        st.format.discard();
        let tmp = st.tmp.take();
        drop(st);
        drop(tmp);
    }
}

impl<F: InOrderFormat> std::fmt::Debug for InOrder<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InOrder")
            .field("path", &self.path)
            .field("first", &self.first)
            .field("end", &self.end)
            .finish_non_exhaustive()
    }
}

/// The [`FrameSink`](super::FrameSink) methods an in-order sink hands straight to its
/// [`InOrder`] core in `self.core` (finish, abort, cleanup, stats, path); each format writes
/// only `write` and `order`.
macro_rules! delegate_to_core {
    () => {
        fn finish(&self) -> Result<SinkStats, EncodeError> {
            self.core.finish()
        }

        fn abort(&self) {
            self.core.cleanup();
        }

        fn cleanup(&self) {
            self.core.cleanup();
        }

        fn stats(&self) -> SinkStats {
            self.core.stats()
        }

        fn path(&self) -> &Path {
            self.core.path()
        }
    };
}
pub(super) use delegate_to_core;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encode::util::{io_err, ScratchDir};
    use std::io::Write;

    /// A format that writes each frame's first byte, in turn.
    #[derive(Default)]
    struct Bytes {
        file: Option<File>,
        fail_at: Option<u32>,
    }

    impl InOrderFormat for Bytes {
        type Pending = u8;
        type Out = u32;
        fn start(&mut self, _: &Ctx<'_>, file: File) -> Result<(), EncodeError> {
            self.file = Some(file);
            Ok(())
        }
        fn take_turn(&mut self, ctx: &Ctx<'_>, k: u32, item: u8) -> Result<u32, EncodeError> {
            if self.fail_at == Some(k) {
                return Err(EncodeError::NoFrames {
                    path: ctx.path.to_path_buf(),
                });
            }
            let file = self.file.as_mut().ok_or(EncodeError::NoFrames {
                path: ctx.path.to_path_buf(),
            })?;
            file.write_all(&[item]).map_err(|e| io_err(ctx.tmp, e))?;
            Ok(k)
        }
        fn end(&mut self, _: &Ctx<'_>) -> Result<(), EncodeError> {
            self.file = None;
            Ok(())
        }
        fn discard(&mut self) {
            self.file = None;
        }
    }

    fn scratch(name: &str) -> ScratchDir {
        ScratchDir::new(&format!("in-order-{name}"))
    }

    const PX: [u8; 4] = [0, 0, 0, 255];

    fn feed(sink: &InOrder<Bytes>, index: u32) -> Result<Vec<u32>, EncodeError> {
        let frame = Frame::new(1, 1, &PX).expect("frame");
        sink.feed(index, &frame, index as u8)
    }

    #[test]
    fn frames_are_written_in_order_and_turns_come_back_to_the_caller() {
        let dir = scratch("order");
        let path = dir.join("out.bin");
        let sink = InOrder::new(path.clone(), 5, Some(4), Bytes::default());
        assert_eq!(feed(&sink, 7).expect("7"), Vec::<u32>::new());
        assert_eq!(feed(&sink, 6).expect("6"), Vec::<u32>::new());
        assert_eq!(feed(&sink, 5).expect("5"), [0, 1, 2]);
        assert!(matches!(
            feed(&sink, 6),
            Err(EncodeError::BadFrameIndex { index: 6, .. })
        ));
        assert!(matches!(
            sink.check_index(9),
            Err(EncodeError::BadFrameIndex { index: 9, .. })
        ));
        assert_eq!(feed(&sink, 8).expect("8"), [3]);
        sink.finish().expect("finish");
        assert_eq!(std::fs::read(&path).expect("read"), [5, 6, 7, 8]);
        assert!(matches!(sink.finish(), Err(EncodeError::Closed { .. })));
    }

    #[test]
    fn missing_frames_are_counted_the_same_with_or_without_a_known_length() {
        let dir = scratch("missing");
        // Frames 0, 1, 4 of 0..6: 2, 3 never came (and 5, when the length is known).
        for (count, missing) in [(Some(6), 3), (None, 2)] {
            let sink = InOrder::new(dir.join("out.bin"), 0, count, Bytes::default());
            for i in [0, 1, 4] {
                feed(&sink, i).expect("feed");
            }
            let err = sink.finish().expect_err("missing");
            assert!(
                matches!(err, EncodeError::MissingFrames { missing: m, first: 2, .. } if m == missing),
                "{count:?}: {err}"
            );
            assert!(std::fs::read_dir(&dir).expect("dir").next().is_none());
        }
        // Only the end is missing.
        let sink = InOrder::new(dir.join("out.bin"), 0, Some(3), Bytes::default());
        feed(&sink, 0).expect("feed");
        assert!(matches!(
            sink.finish(),
            Err(EncodeError::MissingFrames {
                missing: 2,
                first: 1,
                ..
            })
        ));
        // Nothing at all: every frame of a known length, or no frames.
        let sink = InOrder::new(dir.join("out.bin"), 3, Some(2), Bytes::default());
        assert!(matches!(
            sink.finish(),
            Err(EncodeError::MissingFrames {
                missing: 2,
                first: 3,
                ..
            })
        ));
        let sink = InOrder::new(dir.join("out.bin"), 3, None, Bytes::default());
        assert!(matches!(sink.finish(), Err(EncodeError::NoFrames { .. })));
    }

    #[test]
    fn a_failed_turn_is_a_missing_frame_and_leaves_nothing() {
        let dir = scratch("failed");
        let format = Bytes {
            fail_at: Some(1),
            ..Bytes::default()
        };
        let sink = InOrder::new(dir.join("out.bin"), 0, Some(3), format);
        feed(&sink, 0).expect("0");
        feed(&sink, 2).expect("2 waits");
        assert!(feed(&sink, 1).is_err(), "1 fails");
        let err = sink.finish().expect_err("1 is not in the file");
        assert!(
            matches!(
                err,
                EncodeError::MissingFrames {
                    missing: 1,
                    first: 1,
                    ..
                }
            ),
            "{err}"
        );
        assert!(std::fs::read_dir(&dir).expect("dir").next().is_none());
    }

    #[test]
    fn cleanup_closes_and_removes_the_temporary() {
        let dir = scratch("cleanup");
        let sink = InOrder::new(dir.join("out.bin"), 0, None, Bytes::default());
        feed(&sink, 0).expect("0");
        assert_eq!(std::fs::read_dir(&dir).expect("dir").count(), 1);
        sink.cleanup();
        sink.cleanup();
        assert!(std::fs::read_dir(&dir).expect("dir").next().is_none());
        assert!(matches!(feed(&sink, 1), Err(EncodeError::Closed { .. })));
        assert!(matches!(
            sink.with_format(|_, _| Ok(())),
            Err(EncodeError::Closed { .. })
        ));
    }
}
