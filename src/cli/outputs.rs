//! What `render` and `export` write: checks that no output is an input (or another output),
//! stale `frame_NNNN.png` files in a PNG sequence's directory, and single PNG stills.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

use strider::encode::{self, Frame, PngSequenceSink};
use strider::pipeline::{self, FrameSource, Stats};

use super::common::usage;

/// `path` made absolute with symbolic links and `..` resolved as far as it exists (an
/// output usually does not exist yet: its parent is resolved and its name appended).
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    match (abs.parent(), abs.file_name()) {
        (Some(parent), Some(name)) => parent
            .canonicalize()
            .map(|p| p.join(name))
            .unwrap_or_else(|_| abs.clone()),
        _ => abs,
    }
}

/// Refuses (a usage error, before any work) an output path that is an input of the run —
/// the scene file or the figure file it names — or another output of the run. `outputs`
/// are (flag, path) pairs, e.g. `("-o", out)`.
pub fn check_outputs(scene: Option<&Path>, outputs: &[(&str, &Path)]) -> anyhow::Result<()> {
    // An unreadable or invalid scene is reported by the load that follows.
    let inputs = scene
        .and_then(|s| strider::scene::input_files(s).ok())
        .unwrap_or_default();
    let inputs: Vec<(usize, PathBuf, &Path)> = inputs
        .iter()
        .enumerate()
        .map(|(k, p)| (k, resolved(p), p.as_path()))
        .collect();
    let mut seen: Vec<(&str, PathBuf, &Path)> = Vec::new();
    for &(flag, out) in outputs {
        let r = resolved(out);
        for (k, input, shown) in &inputs {
            if *input == r {
                let what = if *k == 0 {
                    "the scene file"
                } else {
                    "the figure file the scene reads"
                };
                return Err(usage(format!(
                    "{flag} {}: that is {what} ({}); an output may not overwrite an input of \
                     the run, choose another path",
                    out.display(),
                    shown.display()
                )));
            }
        }
        if let Some((other, _, _)) = seen.iter().find(|(_, p, _)| *p == r) {
            return Err(usage(format!(
                "{flag} {}: the same path as {other}; each output needs its own path",
                out.display()
            )));
        }
        seen.push((flag, r, out));
    }
    Ok(())
}

/// The frame number of a file named like a PNG sequence frame (`frame_` + at least four
/// digits + `.png`), and whether it is the name strider gives that number.
fn frame_number(name: &str) -> Option<(usize, bool)> {
    let digits = name.strip_prefix("frame_")?.strip_suffix(".png")?;
    if digits.len() < 4 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n: usize = digits.parse().ok()?;
    Some((
        n,
        PngSequenceSink::file_name(u32::try_from(n).ok()?) == name,
    ))
}

/// The `frame_NNNN.png` files in `dir`, with their numbers, sorted by number then name.
fn frame_files(dir: &Path) -> Vec<(usize, bool, PathBuf)> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<(usize, bool, PathBuf)> = rd
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| {
            let name = e.file_name().to_str()?.to_string();
            let (n, canonical) = frame_number(&name)?;
            Some((n, canonical, e.path()))
        })
        .collect();
    v.sort();
    v
}

/// Width and height from a PNG's header, if `path` starts like a PNG.
fn png_size(path: &Path) -> Option<(u32, u32)> {
    use std::io::Read;
    let mut head = [0u8; 24];
    std::fs::File::open(path).ok()?.read_exact(&mut head).ok()?;
    if &head[..8] != b"\x89PNG\r\n\x1a\n" || &head[12..16] != b"IHDR" {
        return None;
    }
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    Some((be(&head[16..20]), be(&head[20..24])))
}

/// Frame files in `dir` that this render will not overwrite and that do not belong to the
/// clip of `count` frames at `size`: numbers past the clip, names of another width
/// (`frame_00001.png`), or images of another size. Frames of other shards of the same clip
/// are not stale.
pub fn stale_frames(
    dir: &Path,
    range: &Range<usize>,
    count: usize,
    size: (u32, u32),
) -> Vec<PathBuf> {
    frame_files(dir)
        .into_iter()
        .filter(|(n, canonical, path)| {
            !(*canonical && range.contains(n))
                && (*n >= count || !canonical || png_size(path).is_some_and(|s| s != size))
        })
        .map(|(_, _, p)| p)
        .collect()
}

/// The warning for [`stale_frames`], if there are any.
pub fn stale_frames_warning(
    dir: &Path,
    range: &Range<usize>,
    count: usize,
    size: (u32, u32),
) -> Option<String> {
    let stale = stale_frames(dir, range, count, size);
    let first = stale.first()?;
    Some(format!(
        "warning: {} holds {} frame file(s) that are not part of this {count}-frame {}×{} \
         clip (first: {}); a video made from the folder would mix them in. Pass --clean to \
         remove the frame files outside the rendered range",
        dir.display(),
        stale.len(),
        size.0,
        size.1,
        first.display()
    ))
}

/// `--clean`: removes the `frame_NNNN.png` files in `dir` outside `range` (the ones in it
/// are about to be overwritten); nothing else. Returns how many were removed.
pub fn clean_frames(dir: &Path, range: &Range<usize>) -> anyhow::Result<usize> {
    let mut removed = 0;
    for (n, canonical, path) in frame_files(dir) {
        if canonical && range.contains(&n) {
            continue;
        }
        std::fs::remove_file(&path)
            .map_err(|e| anyhow::anyhow!("--clean: cannot remove {}: {e}", path.display()))?;
        removed += 1;
    }
    Ok(removed)
}

/// Renders frame `index` of `source` into one PNG at `path` (the bytes the PNG sequence
/// writes for that frame), through a temporary and a rename.
pub fn write_still(source: &FrameSource<'_>, index: usize, path: &Path) -> anyhow::Result<Stats> {
    let started = Instant::now();
    let cancel = super::common::cancel();
    cancel.check()?;
    let mut scratch = source.scratch()?;
    let mut pixmap = source.new_pixmap()?;
    let times = source.render_into(index, &mut scratch, &mut pixmap);
    let t = Instant::now();
    let mut png = Vec::new();
    encode::encode_png(&Frame::from_pixmap(&pixmap), &mut png)?;
    let encode_s = t.elapsed().as_secs_f64();
    cancel.check()?;
    let t = Instant::now();
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| anyhow::anyhow!("cannot write to directory {}: {e}", parent.display()))?;
    }
    encode::atomic::write_atomically(path, |out| {
        use std::io::Write;
        out.write_all(&png).map_err(anyhow::Error::from)
    })?;
    let img = &source.scene().image;
    Ok(Stats {
        frames: 1,
        width: img.width,
        height: img.height,
        format: "png",
        wall: started.elapsed().as_secs_f64(),
        pose: times.pose.as_secs_f64(),
        raster: times.raster.as_secs_f64(),
        encode: encode_s,
        write: t.elapsed().as_secs_f64(),
        bytes: png.len() as u64,
        peak_memory: pipeline::peak_memory(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names() {
        assert_eq!(frame_number("frame_0000.png"), Some((0, true)));
        assert_eq!(frame_number("frame_0123.png"), Some((123, true)));
        assert_eq!(frame_number("frame_12345.png"), Some((12345, true)));
        assert_eq!(frame_number("frame_00001.png"), Some((1, false)));
        assert_eq!(frame_number("frame_001.png"), None);
        assert_eq!(frame_number("frame_0001.png.bak"), None);
        assert_eq!(frame_number("frame_00a1.png"), None);
        assert_eq!(frame_number("notes.txt"), None);
        assert_eq!(frame_number("Frame_0001.png"), None);
    }
}
