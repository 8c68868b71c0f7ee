//! Checking the frames of a clip against a directory of reference PNGs.

use std::io::{Read, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::compare::{compare_images, diff_image, Comparison, FrameDiff};
use super::image::{decode_png, png_size, ImageRef};
use super::CheckError;
use crate::encode::{self, Frame, PngSequenceSink};
use crate::frame::FrameSource;
use crate::pipeline::Cancel;

/// Which references a check may write (always atomically). A written reference is not a
/// failure: it was asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpdateMode {
    /// Write none (the default): a missing reference fails its frame.
    #[default]
    None,
    /// Write the references that are missing.
    Missing,
    /// Write the references that are missing or fail the comparison (also ones of another
    /// size, or unreadable).
    Changed,
    /// Rewrite every reference whose bytes are not the frame's (also ones that match within
    /// a tolerance).
    All,
}

impl UpdateMode {
    /// The mode's name: `none`, `missing`, `changed`, `all`.
    pub fn name(self) -> &'static str {
        match self {
            UpdateMode::None => "none",
            UpdateMode::Missing => "missing",
            UpdateMode::Changed => "changed",
            UpdateMode::All => "all",
        }
    }

    fn writes_missing(self) -> bool {
        self != UpdateMode::None
    }

    fn replaces_bad(self) -> bool {
        matches!(self, UpdateMode::Changed | UpdateMode::All)
    }
}

/// How [`check_clip`] compares and what it writes.
#[derive(Debug, Clone, Default)]
pub struct CheckOptions {
    /// The pixel comparison.
    pub comparison: Comparison,
    /// Which references may be written.
    pub update: UpdateMode,
    /// Where to write the expected | difference | actual image of each differing frame
    /// (`DIR/frame_NNNN.png`); `None`: not written.
    pub diff_dir: Option<PathBuf>,
    /// Where to write the rendered frame of each failing frame (`DIR/frame_NNNN.png`, the
    /// bytes `strider render` writes: the new reference, if it is right); `None`: not
    /// written.
    pub candidate_dir: Option<PathBuf>,
    /// Checked before each frame; once set, the check stops with
    /// [`CheckError::Interrupted`].
    pub cancel: Cancel,
}

/// The outcome of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameStatus {
    /// It matches its reference under the comparison.
    Match,
    /// It does not (a failure).
    Differ,
    /// It has no reference (a failure).
    Missing,
    /// It had no reference, and one was written ([`UpdateMode::Missing`] and up).
    Created,
    /// Its reference was rewritten ([`UpdateMode::Changed`], [`UpdateMode::All`]).
    Updated,
}

impl FrameStatus {
    /// Whether the frame fails the check.
    pub fn failed(self) -> bool {
        matches!(self, FrameStatus::Differ | FrameStatus::Missing)
    }

    /// Its name in reports: `match`, `differ`, `missing`, `created`, `updated`.
    pub fn name(self) -> &'static str {
        match self {
            FrameStatus::Match => "match",
            FrameStatus::Differ => "differ",
            FrameStatus::Missing => "missing",
            FrameStatus::Created => "created",
            FrameStatus::Updated => "updated",
        }
    }
}

/// One frame's result.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameResult {
    /// The frame index.
    pub index: usize,
    /// Its reference file, `REFS/frame_NNNN.png`.
    pub reference: PathBuf,
    /// The outcome.
    pub status: FrameStatus,
    /// The comparison, when there was a reference of the frame's size to compare with.
    pub diff: Option<FrameDiff>,
    /// The diff image written, if any.
    pub diff_image: Option<PathBuf>,
    /// The candidate frame written, if any.
    pub candidate: Option<PathBuf>,
}

/// The result of checking one clip.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipReport {
    /// The clip's name (for a scene file, its stem).
    pub name: String,
    /// The scene it was rendered from (its source: a path or `<built-in>`).
    pub scene: String,
    /// The reference directory.
    pub references: PathBuf,
    /// The frames checked.
    pub range: Range<usize>,
    /// The comparison used.
    pub comparison: Comparison,
    /// One result per frame of `range`, in order.
    pub frames: Vec<FrameResult>,
}

impl ClipReport {
    /// Whether no frame failed.
    pub fn passed(&self) -> bool {
        !self.frames.iter().any(|f| f.status.failed())
    }

    /// The first frame that differs or has no reference.
    pub fn first_failure(&self) -> Option<&FrameResult> {
        self.frames.iter().find(|f| f.status.failed())
    }

    /// How many frames have `status`.
    pub fn count(&self, status: FrameStatus) -> usize {
        self.frames.iter().filter(|f| f.status == status).count()
    }
}

/// The reference of frame `index` in `refs`: `refs/frame_NNNN.png`, the name
/// `strider render -o refs` gives it.
pub fn reference_path(refs: &Path, index: usize) -> PathBuf {
    refs.join(PngSequenceSink::file_name(
        u32::try_from(index).unwrap_or(u32::MAX),
    ))
}

/// Checks before any rendering that the references of frames `range` in `refs` can be
/// compared with `size` (width, height) frames: `refs`, if it exists, is a directory, and
/// every reference that exists is a PNG of that size. Under [`UpdateMode::Changed`] and
/// [`UpdateMode::All`] a reference of another size or a file that is not a PNG is allowed
/// (it will be replaced). Missing references are not an error here.
pub fn check_references(
    refs: &Path,
    range: Range<usize>,
    size: (u32, u32),
    update: UpdateMode,
) -> Result<(), CheckError> {
    match std::fs::metadata(refs) {
        Ok(m) if !m.is_dir() => {
            return Err(CheckError::Golden {
                path: refs.to_path_buf(),
                reason: "not a directory (references are REFS/frame_NNNN.png)".into(),
            })
        }
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(source) => {
            return Err(CheckError::Io {
                action: "reading",
                path: refs.to_path_buf(),
                source,
            })
        }
    }
    if update.replaces_bad() {
        return Ok(());
    }
    for i in range {
        let path = reference_path(refs, i);
        let mut head = Vec::with_capacity(24);
        match std::fs::File::open(&path) {
            Ok(f) => f
                .take(24)
                .read_to_end(&mut head)
                .map_err(|source| CheckError::Io {
                    action: "reading",
                    path: path.clone(),
                    source,
                })?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(source) => {
                return Err(CheckError::Io {
                    action: "reading",
                    path,
                    source,
                })
            }
        };
        match png_size(&head) {
            None => {
                return Err(CheckError::Golden {
                    path,
                    reason: "not a PNG file".into(),
                })
            }
            Some(s) if s != size => {
                return Err(CheckError::ReferenceSize {
                    path,
                    reference: s,
                    frame: size,
                })
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically, making its directory first.
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), CheckError> {
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| CheckError::Io {
            action: "creating directory",
            path: dir.to_path_buf(),
            source,
        })?;
    }
    encode::atomic::write_atomically(path, |out| {
        out.write_all(bytes).map_err(|source| CheckError::Io {
            action: "writing",
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Renders frames `range` of `source` (in parallel, one scratch per worker) and compares
/// each in memory with its reference `refs/frame_NNNN.png` under `options.comparison`.
/// Missing references fail their frame unless `options.update` writes them; differing
/// frames get a diff image in `options.diff_dir`, and failing ones their rendered frame in
/// `options.candidate_dir`. `name` names the clip in the report.
///
/// Errors (not results): a reference that cannot be read, is not a PNG or is of another
/// size than the frames (unless the update mode replaces it), a frame outside the source,
/// a file that cannot be written, cancellation. Call [`check_references`] first to find a
/// bad reference before rendering anything.
pub fn check_clip(
    source: &FrameSource<'_>,
    range: Range<usize>,
    refs: &Path,
    name: &str,
    options: &CheckOptions,
) -> Result<ClipReport, CheckError> {
    options.comparison.validate()?;
    if range.end > source.frame_count() {
        return Err(CheckError::Golden {
            path: refs.to_path_buf(),
            reason: format!(
                "frames {}..{} asked for, but the clip has frames 0..{}",
                range.start,
                range.end,
                source.frame_count()
            ),
        });
    }
    let frames = range
        .clone()
        .into_par_iter()
        .map_init(
            || source.fresh_scratch(),
            |scratch, index| check_frame(source, scratch, index, refs, options),
        )
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ClipReport {
        name: name.to_string(),
        scene: source.scene().source.clone(),
        references: refs.to_path_buf(),
        range,
        comparison: options.comparison,
        frames,
    })
}

/// One frame of [`check_clip`].
fn check_frame(
    source: &FrameSource<'_>,
    scratch: &mut crate::Scratch,
    index: usize,
    refs: &Path,
    options: &CheckOptions,
) -> Result<FrameResult, CheckError> {
    if options.cancel.is_cancelled() {
        return Err(CheckError::Interrupted);
    }
    let pixmap = source.render(index, scratch)?;
    let actual = ImageRef::from_pixmap(pixmap);
    let mut png = Vec::new();
    encode::encode_png(&Frame::from_pixmap(pixmap), &mut png)?;
    let reference = reference_path(refs, index);
    let mut result = FrameResult {
        index,
        reference: reference.clone(),
        status: FrameStatus::Match,
        diff: None,
        diff_image: None,
        candidate: None,
    };
    let update = options.update;
    let expected_bytes = match std::fs::read(&reference) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if update.writes_missing() {
                write_file(&reference, &png)?;
                result.status = FrameStatus::Created;
            } else {
                result.status = FrameStatus::Missing;
                result.candidate = write_candidate(options, index, &png)?;
            }
            return Ok(result);
        }
        Err(source) => {
            return Err(CheckError::Io {
                action: "reading",
                path: reference,
                source,
            })
        }
    };
    if expected_bytes == png {
        result.diff = Some(FrameDiff {
            width: actual.width,
            height: actual.height,
            differing: 0,
            anti_aliased: 0,
            max_channel_delta: 0,
            bbox: None,
            passed: true,
        });
        return Ok(result);
    }
    let expected = match decode_png(&expected_bytes) {
        Ok(img) => img,
        Err(_) if update.replaces_bad() => {
            write_file(&reference, &png)?;
            result.status = FrameStatus::Updated;
            return Ok(result);
        }
        Err(e) => {
            return Err(CheckError::Golden {
                path: reference,
                reason: e.to_string(),
            })
        }
    };
    let diff = match compare_images(expected.view(), actual, &options.comparison) {
        Ok(d) => d,
        Err(CheckError::SizeMismatch { .. }) if update.replaces_bad() => {
            write_file(&reference, &png)?;
            result.status = FrameStatus::Updated;
            return Ok(result);
        }
        Err(CheckError::SizeMismatch { expected, actual }) => {
            return Err(CheckError::ReferenceSize {
                path: reference,
                reference: expected,
                frame: actual,
            })
        }
        Err(e) => return Err(e),
    };
    result.diff = Some(diff);
    if diff.passed {
        if update == UpdateMode::All {
            write_file(&reference, &png)?;
            result.status = FrameStatus::Updated;
        }
        return Ok(result);
    }
    if update.replaces_bad() {
        write_file(&reference, &png)?;
        result.status = FrameStatus::Updated;
        return Ok(result);
    }
    result.status = FrameStatus::Differ;
    if let Some(dir) = &options.diff_dir {
        let picture = diff_image(expected.view(), actual, &options.comparison);
        let mut bytes = Vec::new();
        picture.encode_png(&mut bytes)?;
        let path = reference_path(dir, index);
        write_file(&path, &bytes)?;
        result.diff_image = Some(path);
    }
    result.candidate = write_candidate(options, index, &png)?;
    Ok(result)
}

/// Writes the candidate frame, if `options` asks for candidates.
fn write_candidate(
    options: &CheckOptions,
    index: usize,
    png: &[u8],
) -> Result<Option<PathBuf>, CheckError> {
    let Some(dir) = &options.candidate_dir else {
        return Ok(None);
    };
    let path = reference_path(dir, index);
    write_file(&path, png)?;
    Ok(Some(path))
}
