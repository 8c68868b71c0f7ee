//! H.264 MP4 by piping raw RGBA frames into ffmpeg.

use std::fs::File;
use std::io::{self, Read, Write};
use std::path::Path;
use std::process::{ChildStdin, Command, Stdio};
use std::thread::JoinHandle;
use std::time::Instant;

use super::atomic::LiveChild;
use super::error::EncodeError;
use super::frame::{check_fps, Frame, FrameOrder, FrameSink, SinkStats};
use super::in_order::{delegate_to_core, Ctx, InOrder, InOrderFormat};
use super::util::{prepare_file_output, OwnedFrame};

/// How much of ffmpeg's stderr is kept for error messages, in bytes.
const STDERR_TAIL: usize = 4096;

/// MP4 settings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mp4Options {
    /// The ffmpeg program (a name looked up on `PATH`, or a path).
    pub ffmpeg: String,
    /// x264 constant rate factor, 0..=51 (lower is better quality). Default 20: line art
    /// over flat backgrounds shows blocking at the usual 23.
    pub crf: u8,
    /// x264 preset (`ultrafast` … `veryslow`). Default `medium`.
    pub preset: String,
    /// x264 threads. Fixed (default 2) rather than "all cores", because x264's output depends
    /// on its thread count and files must not depend on the machine.
    pub threads: u32,
}

impl Default for Mp4Options {
    fn default() -> Self {
        Mp4Options {
            ffmpeg: "ffmpeg".into(),
            crf: 20,
            preset: "medium".into(),
            threads: 2,
        }
    }
}

struct Running {
    /// ffmpeg, on the list of live outputs (killed if the process abandons them).
    child: LiveChild,
    stdin: Option<ChildStdin>,
    stderr: Option<JoinHandle<Vec<u8>>>,
}

/// The MP4's steps: start ffmpeg on the temporary, pipe each frame into it, wait for it.
struct Mp4Writer {
    fps: f64,
    options: Mp4Options,
    running: Option<Running>,
    /// Scratch for odd-sized frames padded to even size.
    padded: Vec<u8>,
}

/// An H.264 MP4 (yuv420p, so players and browsers take it) written by ffmpeg from raw RGBA on
/// its stdin:
/// `ffmpeg -f rawvideo -pix_fmt rgba -s WxH -r FPS -i - -c:v libx264
/// -vf scale=out_color_matrix=bt709:out_range=tv -pix_fmt yuv420p` with BT.709 colour tags
/// and `-movflags +faststart` (the `moov` index before `mdat`, for the web) `-f mp4 -y TMP`,
/// where `TMP` is a new temporary beside the output (`.NAME.<pid>.<n>.tmp`, created by this
/// sink with the exclusive-creation rule of every output before ffmpeg opens it), renamed on
/// `finish`.
///
/// yuv420p needs even dimensions: an odd width or height is padded by one column/row that
/// repeats the last one, so the video is up to one pixel wider/taller than the frames.
/// Streams **in index order** (early frames are copied and held). ffmpeg's presence is checked
/// when the sink is created ([`EncodeError::FfmpegMissing`]); ffmpeg itself starts on the first
/// frame. `write_seconds` includes the time ffmpeg takes to accept the data and to finish; the
/// H.264 encoding itself runs in ffmpeg's process and is not in `encode_seconds`.
pub struct Mp4Sink {
    core: InOrder<Mp4Writer>,
}

/// Checks that `program` can be started (`program -version`).
pub(crate) fn ffmpeg_available(program: &str, path: &Path) -> Result<(), EncodeError> {
    let status = Command::new(program)
        .arg("-version")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
    match status {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(EncodeError::FfmpegFailed {
            path: path.to_path_buf(),
            status: format!("`{program} -version` exited with {s}"),
            stderr: String::new(),
        }),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Err(EncodeError::FfmpegMissing {
            program: program.to_string(),
            path: path.to_path_buf(),
        }),
        Err(e) => Err(EncodeError::FfmpegFailed {
            path: path.to_path_buf(),
            status: format!("cannot start `{program}`: {e}"),
            stderr: String::new(),
        }),
    }
}

fn tail(bytes: &[u8]) -> String {
    let start = bytes.len().saturating_sub(STDERR_TAIL);
    String::from_utf8_lossy(&bytes[start..])
        .trim_end()
        .to_string()
}

impl Mp4Sink {
    /// An MP4 at `path` with default [`Mp4Options`], frames numbered from 0.
    pub fn new(path: impl AsRef<Path>, fps: f64) -> Result<Self, EncodeError> {
        Self::with_options(path, fps, 0, &Mp4Options::default())
    }

    /// An MP4 whose first frame has index `first_index`.
    pub fn with_options(
        path: impl AsRef<Path>,
        fps: f64,
        first_index: u32,
        options: &Mp4Options,
    ) -> Result<Self, EncodeError> {
        let path = path.as_ref().to_path_buf();
        check_fps(fps)?;
        prepare_file_output(&path)?;
        ffmpeg_available(&options.ffmpeg, &path)?;
        let writer = Mp4Writer {
            fps,
            options: options.clone(),
            running: None,
            padded: Vec::new(),
        };
        Ok(Mp4Sink {
            core: InOrder::new(path, first_index, None, writer),
        })
    }

    /// Declares the clip's length, `frame_count` frames from the first index: other
    /// indices are refused, and `finish` reports frames missing at the end too (without
    /// it, only gaps before the last frame written can be seen).
    pub fn with_frame_count(mut self, frame_count: u32) -> Self {
        self.core.set_frame_count(frame_count);
        self
    }
}

impl Mp4Writer {
    fn spawn(&self, ctx: &Ctx<'_>, width: u32, height: u32) -> Result<Running, EncodeError> {
        let mut cmd = Command::new(&self.options.ffmpeg);
        cmd.args(["-hide_banner", "-loglevel", "error", "-nostats"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgba"])
            .arg("-s")
            .arg(format!("{width}x{height}"))
            .arg("-r")
            .arg(format!("{}", self.fps))
            .args(["-i", "-", "-an", "-c:v", "libx264"])
            // sRGB frames to BT.709 limited-range YUV (ffmpeg's default matrix is BT.601),
            // tagged as such, so browsers show the colours that were rendered.
            .args(["-vf", "scale=out_color_matrix=bt709:out_range=tv"])
            .args(["-pix_fmt", "yuv420p"])
            .args(["-colorspace", "bt709", "-color_primaries", "bt709"])
            .args(["-color_trc", "bt709", "-color_range", "tv"])
            .arg("-preset")
            .arg(&self.options.preset)
            .arg("-crf")
            .arg(self.options.crf.to_string())
            .arg("-threads")
            .arg(self.options.threads.max(1).to_string())
            // No version strings in the container: same frames, same bytes.
            .args(["-fflags", "+bitexact", "-map_metadata", "-1"])
            // The index (`moov`) before the data, so a browser plays while downloading.
            .args(["-movflags", "+faststart"])
            .args(["-f", "mp4", "-y"])
            .arg(ctx.tmp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        let mut child = cmd.spawn().map_err(|e| {
            if e.kind() == io::ErrorKind::NotFound {
                EncodeError::FfmpegMissing {
                    program: self.options.ffmpeg.clone(),
                    path: ctx.path.to_path_buf(),
                }
            } else {
                EncodeError::FfmpegFailed {
                    path: ctx.path.to_path_buf(),
                    status: format!("cannot start `{}`: {e}", self.options.ffmpeg),
                    stderr: String::new(),
                }
            }
        })?;
        let stdin = child.stdin.take();
        // Drain stderr on a thread so ffmpeg never blocks on a full pipe.
        let stderr = child.stderr.take().map(|mut err| {
            std::thread::spawn(move || {
                let mut kept = Vec::new();
                let mut buf = [0u8; 4096];
                while let Ok(n) = err.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    kept.extend_from_slice(&buf[..n]);
                    if kept.len() > 2 * STDERR_TAIL {
                        kept.drain(..kept.len() - STDERR_TAIL);
                    }
                }
                kept
            })
        });
        let child = LiveChild::adopt(child).map_err(|e| EncodeError::FfmpegFailed {
            path: ctx.path.to_path_buf(),
            status: e.to_string(),
            stderr: String::new(),
        })?;
        Ok(Running {
            child,
            stdin,
            stderr,
        })
    }

    /// Writes frame `frame` into ffmpeg's stdin (starting ffmpeg if it is not running).
    fn pipe(&mut self, ctx: &Ctx<'_>, frame: &Frame<'_>) -> Result<(), EncodeError> {
        let (w, h) = (frame.width, frame.height);
        let (ew, eh) = (w + (w & 1), h + (h & 1));
        if self.running.is_none() {
            self.running = Some(self.spawn(ctx, ew, eh)?);
        }
        let data: &[u8] = if (ew, eh) == (w, h) {
            frame.rgba
        } else {
            pad_even(frame, &mut self.padded);
            &self.padded
        };
        let t = Instant::now();
        let result = match self.running.as_mut().and_then(|r| r.stdin.as_mut()) {
            Some(stdin) => stdin.write_all(data),
            None => Err(io::Error::from(io::ErrorKind::BrokenPipe)),
        };
        ctx.counters.add_write(t.elapsed());
        match result {
            Ok(()) => Ok(()),
            Err(e) => {
                // ffmpeg died: its stderr says why.
                let err = match self.running.take() {
                    Some(r) => match wait(ctx.path, r, true) {
                        Err(failed) => failed,
                        Ok(()) => EncodeError::FfmpegFailed {
                            path: ctx.path.to_path_buf(),
                            status: format!("writing to ffmpeg failed: {e}"),
                            stderr: String::new(),
                        },
                    },
                    None => EncodeError::FfmpegFailed {
                        path: ctx.path.to_path_buf(),
                        status: format!("writing to ffmpeg failed: {e}"),
                        stderr: String::new(),
                    },
                };
                Err(err)
            }
        }
    }
}

/// Stops ffmpeg (closing its stdin first so it can finish) and returns its failure, if any.
fn wait(path: &Path, mut running: Running, kill: bool) -> Result<(), EncodeError> {
    drop(running.stdin.take());
    if kill {
        running.child.kill();
    }
    let status = running.child.wait();
    let stderr = running
        .stderr
        .take()
        .and_then(|h| h.join().ok())
        .map(|b| tail(&b))
        .unwrap_or_default();
    match status {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(EncodeError::FfmpegFailed {
            path: path.to_path_buf(),
            status: s.to_string(),
            stderr,
        }),
        Err(e) => Err(EncodeError::FfmpegFailed {
            path: path.to_path_buf(),
            status: format!("waiting for ffmpeg failed: {e}"),
            stderr,
        }),
    }
}

impl InOrderFormat for Mp4Writer {
    type Pending = OwnedFrame;
    type Out = ();

    /// ffmpeg opens the temporary itself (by name, `-y`): this sink's handle is closed.
    /// ffmpeg is started with the first frame, which knows the padded size.
    fn start(&mut self, _: &Ctx<'_>, file: File) -> Result<(), EncodeError> {
        drop(file);
        Ok(())
    }

    fn take_turn(&mut self, ctx: &Ctx<'_>, _: u32, frame: OwnedFrame) -> Result<(), EncodeError> {
        self.pipe(ctx, &frame.as_frame())
    }

    /// Closes ffmpeg's stdin and waits for it to write the file (counted as writing).
    fn end(&mut self, ctx: &Ctx<'_>) -> Result<(), EncodeError> {
        let Some(running) = self.running.take() else {
            return Err(EncodeError::NoFrames {
                path: ctx.path.to_path_buf(),
            });
        };
        let t = Instant::now();
        let result = wait(ctx.path, running, false);
        ctx.counters.add_write(t.elapsed());
        // The bytes of the file ffmpeg wrote (not the raw frames piped to it).
        if result.is_ok() {
            let len = std::fs::metadata(ctx.tmp).map_or(0, |m| m.len());
            ctx.counters
                .add_bytes(usize::try_from(len).unwrap_or(usize::MAX));
        }
        result
    }

    /// Kills ffmpeg.
    fn discard(&mut self) {
        if let Some(r) = self.running.take() {
            let _ = wait(Path::new(""), r, true);
        }
    }
}

/// Copies `frame` into `out` padded to even dimensions by repeating the last column/row.
fn pad_even(frame: &Frame<'_>, out: &mut Vec<u8>) {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let ew = w + (w & 1);
    out.clear();
    for row in frame.rgba.chunks_exact(w * 4) {
        out.extend_from_slice(row);
        if ew != w {
            out.extend_from_slice(&row[(w - 1) * 4..]);
        }
    }
    if h & 1 == 1 {
        let start = out.len() - ew * 4;
        out.extend_from_within(start..);
    }
}

impl std::fmt::Debug for Mp4Sink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mp4Sink")
            .field("path", &self.core.path())
            .finish_non_exhaustive()
    }
}

impl FrameSink for Mp4Sink {
    fn write(&self, index: u32, frame: &Frame<'_>) -> Result<(), EncodeError> {
        frame.validate()?;
        self.core.check_index(index)?;
        if !super::frame::is_opaque(frame.rgba) {
            return Err(EncodeError::Mp4Alpha {
                path: self.core.path().to_path_buf(),
            });
        }
        // The frame whose turn it is goes to ffmpeg as it is; only early ones are copied.
        self.core
            .feed_with(
                index,
                frame,
                frame,
                OwnedFrame::from_frame,
                |w, ctx, _, f| w.pipe(ctx, f),
            )
            .map(drop)
    }

    delegate_to_core!();

    fn order(&self) -> FrameOrder {
        FrameOrder::InOrder
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pads_odd_frames_by_repeating_edges() {
        // 3x1: pixels 1,2,3 → 4x2: 1,2,3,3 / 1,2,3,3
        let rgba: Vec<u8> = [1u8, 2, 3].iter().flat_map(|&v| [v, v, v, 255]).collect();
        let f = Frame::new(3, 1, &rgba).expect("frame");
        let mut out = Vec::new();
        pad_even(&f, &mut out);
        let firsts: Vec<u8> = out.chunks_exact(4).map(|p| p[0]).collect();
        assert_eq!(firsts, [1, 2, 3, 3, 1, 2, 3, 3]);
    }

    #[test]
    fn missing_program_is_reported_with_hint() {
        let err = ffmpeg_available("strider-no-such-ffmpeg", Path::new("out.mp4"))
            .expect_err("must fail");
        assert!(matches!(err, EncodeError::FfmpegMissing { .. }));
        assert!(err.to_string().contains("apt-get install ffmpeg"));
    }
}
