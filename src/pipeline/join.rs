//! Joining the PNG frames of a sharded render into the clip one machine would have written.
//!
//! Shards of a render write `DIR/frame_NNNN.png` (absolute frame numbers; see
//! [`super::shard`]). [`join`] reads the frames of a range from one or more such
//! directories and feeds them, in order, through the same encoder sinks a one-process
//! render uses, with the same settings (fps, loop count, GIF palette, MP4 quality): an APNG
//! or a GIF has the same bytes as the one-process render, an MP4 the same frames. The GIF
//! palette comes from the same frames of the whole clip that a one-process render samples
//! ([`super::gif_sample_indices`]), never from one shard.
//!
//! Every frame is found and its header checked (size, RGBA 8-bit) before anything is
//! written, so a missing frame or one of another size is an error that names it and leaves
//! no file behind; the output is written to a temporary and renamed when complete.

use std::fs::File;
use std::io::BufReader;
use std::ops::Range;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::{Cancel, PipelineError, Progress};
use crate::encode::{
    self, EncodeError, Frame, FrameOrder, OutputFormat, PngSequenceSink, SinkOptions, SinkStats,
};

/// What to join and where.
#[derive(Debug, Clone)]
pub struct JoinJob<'a> {
    /// Directories holding the shards' `frame_NNNN.png` files. A frame found in more than
    /// one is taken from the first that has it.
    pub dirs: &'a [PathBuf],
    /// Frames of the clip (half-open, absolute frame numbers).
    pub range: Range<usize>,
    /// The size every frame must have, pixels (the scene's image size).
    pub size: (u32, u32),
    /// The clip's format: APNG, GIF or MP4.
    pub format: OutputFormat,
    /// The clip file.
    pub output: &'a Path,
    /// Encoder settings, as the one-process render would use them (its `fps`, GIF, MP4
    /// and APNG settings); `frame_count` and `first_index` are set from `range`.
    pub options: SinkOptions,
    /// Stops the join ([`JoinError::Interrupted`]; nothing partial is left).
    pub cancel: Cancel,
}

/// Why a join failed. Nothing is written under the output name on any of them.
#[derive(Debug, thiserror::Error)]
pub enum JoinError {
    /// The format is not a clip.
    #[error("{}: join writes a clip (.apng, .gif or .mp4), not a {what}", path.display())]
    Format {
        /// The output.
        path: PathBuf,
        /// The format asked for.
        what: &'static str,
    },
    /// No frame directory was given.
    #[error("join: no frame directory given (--from DIR, repeatable)")]
    NoDirs,
    /// A frame directory is not a directory.
    #[error("--from {}: not a directory", .0.display())]
    NotADir(PathBuf),
    /// Frames of the range are in none of the directories.
    #[error("{count} of the {total} frames of {start}..{end} are missing from {dirs}: frame(s) {list} (frame_NNNN.png); render the shards that hold them first")]
    Missing {
        /// Frames missing.
        count: usize,
        /// Frames in the range.
        total: usize,
        /// First frame of the range.
        start: usize,
        /// End of the range (exclusive).
        end: usize,
        /// The directories searched, comma-separated.
        dirs: String,
        /// The missing frame numbers, as compact ranges (`3, 7..10`).
        list: String,
    },
    /// A frame has another size than the clip's.
    #[error("{}: the frame is {width}×{height} but the clip is {expected_width}×{expected_height}; all frames of a clip must have the scene's size (render every shard with the same --size)", path.display())]
    Size {
        /// The frame file.
        path: PathBuf,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The clip's width.
        expected_width: u32,
        /// The clip's height.
        expected_height: u32,
    },
    /// A frame file is not a PNG strider writes (RGBA, 8 bits a channel) or cannot be read.
    #[error("{}: {why}", path.display())]
    BadFrame {
        /// The frame file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// Encoding or writing the clip failed.
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// Interrupted (SIGINT/SIGTERM); the partial output was removed.
    #[error("interrupted; the partial output was removed")]
    Interrupted,
}

impl From<PipelineError> for JoinError {
    fn from(e: PipelineError) -> JoinError {
        match e {
            PipelineError::Encode(e) => JoinError::Encode(e),
            _ => JoinError::Interrupted,
        }
    }
}

/// `3, 7..10, 12`: sorted frame numbers as half-open runs (at most 20 runs, then `…`).
fn compact(frames: &[usize]) -> String {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for &f in frames {
        match runs.last_mut() {
            Some((_, end)) if *end == f => *end = f + 1,
            _ => runs.push((f, f + 1)),
        }
    }
    let mut parts: Vec<String> = runs
        .iter()
        .take(20)
        .map(|&(a, b)| {
            if b == a + 1 {
                a.to_string()
            } else {
                format!("{a}..{b}")
            }
        })
        .collect();
    if runs.len() > 20 {
        parts.push("…".to_string());
    }
    parts.join(", ")
}

/// The file of each frame of `range`, from the first directory in `dirs` that has it.
pub fn find_frames(dirs: &[PathBuf], range: Range<usize>) -> Result<Vec<PathBuf>, JoinError> {
    if dirs.is_empty() {
        return Err(JoinError::NoDirs);
    }
    if let Some(d) = dirs.iter().find(|d| !d.is_dir()) {
        return Err(JoinError::NotADir(d.clone()));
    }
    let mut found = Vec::with_capacity(range.len());
    let mut missing = Vec::new();
    for i in range.clone() {
        let name = PngSequenceSink::file_name(u32::try_from(i).unwrap_or(u32::MAX));
        match dirs.iter().map(|d| d.join(&name)).find(|p| p.is_file()) {
            Some(p) => found.push(p),
            None => missing.push(i),
        }
    }
    if !missing.is_empty() {
        return Err(JoinError::Missing {
            count: missing.len(),
            total: range.len(),
            start: range.start,
            end: range.end,
            dirs: dirs
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            list: compact(&missing),
        });
    }
    Ok(found)
}

fn bad(path: &Path, why: impl Into<String>) -> JoinError {
    JoinError::BadFrame {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

/// Opens a frame and checks its header: `size`, RGBA, 8 bits a channel.
fn open_frame(path: &Path, size: (u32, u32)) -> Result<png::Reader<BufReader<File>>, JoinError> {
    let file = File::open(path).map_err(|e| bad(path, format!("cannot read the frame: {e}")))?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    // One frame of the clip's size, with room for the decoder's own buffers.
    let bytes = (size.0 as usize * size.1 as usize * 4).saturating_mul(2);
    decoder.set_limits(png::Limits {
        bytes: bytes.max(1 << 20),
    });
    let reader = decoder
        .read_info()
        .map_err(|e| bad(path, format!("not a readable PNG: {e}")))?;
    let info = reader.info();
    if (info.width, info.height) != size {
        return Err(JoinError::Size {
            path: path.to_path_buf(),
            width: info.width,
            height: info.height,
            expected_width: size.0,
            expected_height: size.1,
        });
    }
    if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
        return Err(bad(
            path,
            format!(
                "a {:?} {}-bit PNG; strider's frames are RGBA, 8 bits a channel",
                info.color_type, info.bit_depth as u8
            ),
        ));
    }
    Ok(reader)
}

/// Decodes a frame (checked as [`open_frame`] does) to RGBA bytes.
fn decode_frame(path: &Path, size: (u32, u32)) -> Result<Vec<u8>, JoinError> {
    let mut reader = open_frame(path, size)?;
    let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 4];
    reader
        .next_frame(&mut buf)
        .map_err(|e| bad(path, format!("cannot decode the frame: {e}")))?;
    Ok(buf)
}

/// Frames decoded at a time: two per thread, within 256 MiB.
fn chunk_len(size: (u32, u32)) -> usize {
    let frame = (size.0 as usize * size.1 as usize * 4).max(1);
    (2 * rayon::current_num_threads())
        .clamp(2, 32)
        .min((256 << 20) / frame)
        .max(1)
}

/// Joins the frames of `job.range` from `job.dirs` into `job.output`. Every frame is
/// found and its header checked before the output is opened; on any later error (a frame
/// that does not decode, a write error, an interrupt) the output's temporary is removed.
pub fn join(job: &JoinJob<'_>, progress: &dyn Progress) -> Result<SinkStats, JoinError> {
    let what = match job.format {
        OutputFormat::Apng | OutputFormat::Gif | OutputFormat::Mp4 => None,
        OutputFormat::PngSequence => Some("PNG sequence"),
        OutputFormat::Sheet => Some("contact sheet"),
    };
    if let Some(what) = what {
        return Err(JoinError::Format {
            path: job.output.to_path_buf(),
            what,
        });
    }
    let cancel = &job.cancel;
    let files = find_frames(job.dirs, job.range.clone())?;
    files
        .par_iter()
        .try_for_each(|p| open_frame(p, job.size).map(drop))?;
    cancel.check()?;
    let indices: Vec<usize> = job.range.clone().collect();
    let samples: Vec<Vec<u8>> = if job.format.needs_sample_frames() {
        super::gif_sample_indices(&indices)
            .par_iter()
            .map(|&i| decode_frame(&files[i - job.range.start], job.size))
            .collect::<Result<_, _>>()?
    } else {
        Vec::new()
    };
    let (w, h) = job.size;
    let frames: Vec<Frame<'_>> = samples
        .iter()
        .map(|rgba| Frame::new(w, h, rgba))
        .collect::<Result<_, _>>()?;
    let options = SinkOptions {
        frame_count: u32::try_from(indices.len()).unwrap_or(u32::MAX),
        first_index: u32::try_from(job.range.start).unwrap_or(u32::MAX),
        ..job.options.clone()
    };
    let sink = encode::open_sink(job.format, job.output, &options, &frames)?;
    drop(frames);
    drop(samples);
    let total = indices.len();
    let concurrent = sink.order() == FrameOrder::InOrderConcurrent;
    let run = || -> Result<SinkStats, JoinError> {
        let mut done = 0;
        for (k, chunk) in files.chunks(chunk_len(job.size)).enumerate() {
            cancel.check()?;
            let first = job.range.start + k * chunk_len(job.size);
            let decoded: Vec<Vec<u8>> = chunk
                .par_iter()
                .map(|p| decode_frame(p, job.size))
                .collect::<Result<_, _>>()?;
            let write = |(j, rgba): (usize, &Vec<u8>)| -> Result<(), JoinError> {
                cancel.check()?;
                let index = u32::try_from(first + j).unwrap_or(u32::MAX);
                sink.write(index, &Frame::new(w, h, rgba)?)?;
                Ok(())
            };
            if concurrent {
                decoded.par_iter().enumerate().try_for_each(write)?;
            } else {
                decoded.iter().enumerate().try_for_each(write)?;
            }
            done += chunk.len();
            progress.tick(done, total);
        }
        cancel.check()?;
        Ok(sink.finish()?)
    };
    match run() {
        Ok(stats) => Ok(stats),
        Err(e) => {
            sink.abort();
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_frames_are_listed_as_runs() {
        assert_eq!(compact(&[3, 7, 8, 9, 12]), "3, 7..10, 12");
        assert_eq!(compact(&[0]), "0");
        let many: Vec<usize> = (0..100).step_by(2).collect();
        assert!(compact(&many).ends_with(", …"));
    }
}
