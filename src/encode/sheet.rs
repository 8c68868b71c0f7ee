//! Contact sheet: one PNG with a grid of frames, for documentation.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use super::error::EncodeError;
use super::frame::{Frame, FrameOrder, FrameSink, SinkStats};
use super::limits::MAX_DIMENSION;
use super::png::{encode_png_with, PngFilter};
use super::util::{
    check_size, commit, create_temp, io_err, prepare_file_output, OwnedFrame, SinkCounters,
};

/// Contact sheet settings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SheetOptions {
    /// Number of columns; `None` → `ceil(sqrt(n))` for `n` frames.
    pub columns: Option<u32>,
    /// Frames wider than this are shrunk by the smallest integer factor that fits (box
    /// filter), so a 1280-wide clip gives 320-wide cells. Default 320.
    pub max_cell_width: u32,
    /// Gutter between cells and around the sheet, in pixels. Default 2.
    pub gutter: u32,
    /// Gutter colour, opaque RGB.
    pub gutter_rgb: [u8; 3],
}

impl Default for SheetOptions {
    fn default() -> Self {
        SheetOptions {
            columns: None,
            max_cell_width: 320,
            gutter: 2,
            gutter_rgb: [160, 160, 160],
        }
    }
}

struct SheetState {
    closed: bool,
    clip: Option<(u32, u32)>,
    cells: BTreeMap<u32, OwnedFrame>,
}

/// One PNG with the frames it is given laid out in index order, left to right, top to bottom.
///
/// Holds **every frame in memory, scaled down** to its cell size, until `finish`; give it the
/// handful of frames you want on the sheet (e.g. every 10th), not a whole long clip. Frames
/// may arrive in any order from any thread (scaling runs in the caller's thread). Written at
/// `finish` to a temporary beside the output (`.NAME.<pid>.<n>.tmp`) and renamed.
pub struct SheetSink {
    path: PathBuf,
    options: SheetOptions,
    state: Mutex<SheetState>,
    counters: SinkCounters,
}

/// Integer shrink factor for a frame `width` wide.
fn factor(width: u32, max_cell_width: u32) -> u32 {
    width.div_ceil(max_cell_width.max(1)).max(1)
}

/// Box-filter shrink by an integer factor (edge blocks average the pixels they have).
fn shrink(frame: &Frame<'_>, f: u32) -> OwnedFrame {
    if f == 1 {
        return OwnedFrame::from_frame(frame);
    }
    let (w, h) = (frame.width as usize, frame.height as usize);
    let f = f as usize;
    let (cw, ch) = (w.div_ceil(f), h.div_ceil(f));
    let mut rgba = Vec::with_capacity(cw * ch * 4);
    for cy in 0..ch {
        let y1 = ((cy + 1) * f).min(h);
        for cx in 0..cw {
            let x1 = ((cx + 1) * f).min(w);
            let mut sum = [0u32; 4];
            // Colours weighted by their alpha, for a block that is not opaque.
            let mut weighted = [0u64; 3];
            let mut n = 0u32;
            for y in cy * f..y1 {
                let row = &frame.rgba[(y * w + cx * f) * 4..(y * w + x1) * 4];
                for px in row.chunks_exact(4) {
                    for (s, &v) in sum.iter_mut().zip(px) {
                        *s += u32::from(v);
                    }
                    for (s, &v) in weighted.iter_mut().zip(px) {
                        *s += u64::from(v) * u64::from(px[3]);
                    }
                    n += 1;
                }
            }
            if sum[3] == 255 * n {
                for s in sum {
                    rgba.push(((s + n / 2) / n) as u8);
                }
            } else {
                // Straight alpha: a transparent pixel's colour counts for nothing, so a
                // figure's edge does not darken towards a transparent background.
                let a = u64::from(sum[3]);
                for s in weighted {
                    rgba.push((s + a / 2).checked_div(a).unwrap_or(0) as u8);
                }
                rgba.push(((sum[3] + n / 2) / n) as u8);
            }
        }
    }
    OwnedFrame {
        width: cw as u32,
        height: ch as u32,
        rgba,
    }
}

/// The size in pixels (width, height) and column count of a sheet of `n` frames of
/// `width × height` laid out with `options`.
pub fn sheet_size(options: &SheetOptions, n: u32, width: u32, height: u32) -> (u64, u64, u32) {
    let f = factor(width, options.max_cell_width);
    let (cw, ch) = (u64::from(width.div_ceil(f)), u64::from(height.div_ceil(f)));
    let cols = options
        .columns
        .unwrap_or_else(|| (f64::from(n).sqrt().ceil()) as u32)
        .clamp(1, n.max(1));
    let rows = n.div_ceil(cols).max(1);
    let g = u64::from(options.gutter);
    (
        u64::from(cols) * cw + (u64::from(cols) + 1) * g,
        u64::from(rows) * ch + (u64::from(rows) + 1) * g,
        cols,
    )
}

/// Checks before any frame is rendered that a sheet of `n` frames of `width × height`
/// fits the largest PNG strider writes ([`SheetTooLarge`](EncodeError::SheetTooLarge)
/// otherwise, naming `path`).
pub fn check_sheet_fits(
    path: &Path,
    options: &SheetOptions,
    n: u32,
    width: u32,
    height: u32,
) -> Result<(), EncodeError> {
    let (sw, sh, _) = sheet_size(options, n, width, height);
    if sw > u64::from(MAX_DIMENSION) || sh > u64::from(MAX_DIMENSION) {
        return Err(EncodeError::SheetTooLarge {
            path: path.to_path_buf(),
            width: sw,
            height: sh,
        });
    }
    Ok(())
}

/// The sheet of `cells` (already shrunk, all `clip` frames' cell size), in order, as a PNG;
/// `path` names the output in errors.
fn compose<'c>(
    options: &SheetOptions,
    path: &Path,
    (w, h): (u32, u32),
    cells: impl ExactSizeIterator<Item = &'c OwnedFrame>,
) -> Result<Vec<u8>, EncodeError> {
    let n = u32::try_from(cells.len()).unwrap_or(u32::MAX);
    let (sw, sh, cols) = sheet_size(options, n, w, h);
    if sw > u64::from(MAX_DIMENSION) || sh > u64::from(MAX_DIMENSION) {
        return Err(EncodeError::SheetTooLarge {
            path: path.to_path_buf(),
            width: sw,
            height: sh,
        });
    }
    let (sw, sh) = (sw as usize, sh as usize);
    let g = options.gutter as usize;
    let [r, gr, b] = options.gutter_rgb;
    let mut rgba = [r, gr, b, 255].repeat(sw * sh);
    for (slot, cell) in cells.enumerate() {
        let (col, row) = (slot % cols as usize, slot / cols as usize);
        let (cw, ch) = (cell.width as usize, cell.height as usize);
        let x0 = g + col * (cw + g);
        let y0 = g + row * (ch + g);
        for y in 0..ch {
            let dst = ((y0 + y) * sw + x0) * 4;
            rgba[dst..dst + cw * 4].copy_from_slice(&cell.rgba[y * cw * 4..(y + 1) * cw * 4]);
        }
    }
    let frame = Frame {
        width: sw as u32,
        height: sh as u32,
        rgba: &rgba,
    };
    let mut png = Vec::new();
    encode_png_with(&frame, PngFilter::Adaptive, &mut png)?;
    Ok(png)
}

/// A contact sheet of `frames` (all of one size, laid out in the order given) in memory:
/// the PNG bytes [`SheetSink`] would write for them with `options`. For a page that embeds
/// its sheet (`strider report`).
pub fn encode_sheet(options: &SheetOptions, frames: &[Frame<'_>]) -> Result<Vec<u8>, EncodeError> {
    let path = PathBuf::from("<memory>");
    let Some(first) = frames.first() else {
        return Err(EncodeError::NoFrames { path });
    };
    let size = (first.width, first.height);
    let mut clip = None;
    let mut cells = Vec::with_capacity(frames.len());
    for (k, frame) in (0u32..).zip(frames) {
        frame.validate()?;
        check_size(&mut clip, &path, k, frame)?;
        cells.push(shrink(frame, factor(frame.width, options.max_cell_width)));
    }
    compose(options, &path, size, cells.iter())
}

impl SheetSink {
    /// A sheet at `path` (a `.png`; its directory is created if missing).
    pub fn new(path: impl AsRef<Path>, options: SheetOptions) -> Result<Self, EncodeError> {
        let path = path.as_ref().to_path_buf();
        prepare_file_output(&path)?;
        Ok(SheetSink {
            path,
            options,
            state: Mutex::new(SheetState {
                closed: false,
                clip: None,
                cells: BTreeMap::new(),
            }),
            counters: SinkCounters::default(),
        })
    }

    /// The sheet's size in pixels for `n` frames of `width × height`.
    pub fn sheet_size(&self, n: u32, width: u32, height: u32) -> (u64, u64, u32) {
        sheet_size(&self.options, n, width, height)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, SheetState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl std::fmt::Debug for SheetSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SheetSink")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl FrameSink for SheetSink {
    fn write(&self, index: u32, frame: &Frame<'_>) -> Result<(), EncodeError> {
        frame.validate()?;
        let t = Instant::now();
        let cell = shrink(frame, factor(frame.width, self.options.max_cell_width));
        self.counters.add_encode(t.elapsed());
        let mut st = self.lock();
        if st.closed {
            return Err(EncodeError::Closed {
                path: self.path.clone(),
            });
        }
        check_size(&mut st.clip, &self.path, index, frame)?;
        if st.cells.insert(index, cell).is_some() {
            return Err(EncodeError::BadFrameIndex {
                path: self.path.clone(),
                index,
                reason: "written twice".into(),
            });
        }
        self.counters.frame_written();
        Ok(())
    }

    fn finish(&self) -> Result<SinkStats, EncodeError> {
        let mut st = self.lock();
        if st.closed {
            return Err(EncodeError::Closed {
                path: self.path.clone(),
            });
        }
        st.closed = true;
        let cells = std::mem::take(&mut st.cells);
        let clip = st.clip;
        drop(st);
        let Some((w, h)) = clip.filter(|_| !cells.is_empty()) else {
            return Err(EncodeError::NoFrames {
                path: self.path.clone(),
            });
        };
        let t = Instant::now();
        let png = compose(&self.options, &self.path, (w, h), cells.values())?;
        self.counters.add_encode(t.elapsed());
        let t = Instant::now();
        // On an error the temporary is removed as it is dropped.
        let result = create_temp(&self.path).and_then(|(tmp, mut file)| {
            file.write_all(&png).map_err(|e| io_err(tmp.path(), e))?;
            drop(file);
            commit(tmp)
        });
        self.counters.add_write(t.elapsed());
        result?;
        self.counters.add_bytes(png.len());
        Ok(self.stats())
    }

    fn abort(&self) {
        self.cleanup();
    }

    fn cleanup(&self) {
        let mut st = self.lock();
        st.closed = true;
        st.cells.clear();
        // The sheet's only temporary lives inside `finish`, which removes it on error.
    }

    fn stats(&self) -> SinkStats {
        self.counters.stats()
    }

    fn order(&self) -> FrameOrder {
        FrameOrder::Any
    }

    fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shrink_averages_blocks() {
        // 3x1 → factor 2 → 2x1: (10+20)/2 = 15, 30
        let rgba: Vec<u8> = [10u8, 20, 30]
            .iter()
            .flat_map(|&v| [v, v, v, 255])
            .collect();
        let f = Frame::new(3, 1, &rgba).expect("frame");
        let s = shrink(&f, 2);
        assert_eq!((s.width, s.height), (2, 1));
        assert_eq!(s.rgba, [15, 15, 15, 255, 30, 30, 30, 255]);
    }

    #[test]
    fn shrink_weights_colours_by_alpha() {
        // An opaque red pixel beside a transparent one: half-transparent red, not a
        // darkened red; two transparent pixels stay transparent.
        let rgba = [200, 0, 0, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0];
        let f = Frame::new(4, 1, &rgba).expect("frame");
        let s = shrink(&f, 2);
        assert_eq!(s.rgba, [200, 0, 0, 128, 0, 0, 0, 0]);
    }
}
