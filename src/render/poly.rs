//! Polygons filled with exact area coverage, band by band: the perspective ground disc,
//! checker squares and mesh triangles.
//!
//! A pixel's coverage is the area of its square inside the polygon, computed by signed-area
//! accumulation (as font rasterisers such as font-rs do): every edge adds, to the cells of
//! each row it crosses, the signed area between it and the cell's right side; a running
//! sum along the row is then the covered fraction of each pixel (non-zero winding: its
//! absolute value, capped at 1, so contours of either orientation fill, and contours that
//! do not overlap — checker squares — fill exactly). One pass over the polygon's bounding
//! box in the band, with no supersampling: where tiny-skia's anti-aliased path fill samples
//! 4 sub-rows per row and runs a blending pipeline, this is one add per cell and one blend
//! per pixel, and the result is the exact coverage where tiny-skia's is its 4 × 1/256
//! approximation (edge pixels differ by a few levels).
//!
//! Image pixels, +y down; pixel (x, y) is the square [x, x + 1) × [y, y + 1). Plain `f32`
//! arithmetic in a fixed order, so a pixel is the same on every machine and thread count,
//! and the same whichever band it is in (rows are independent: a band only skips the rows
//! it does not have).

use tiny_skia::Color;

use super::band::Band;
use super::capsule::geometry::{ceil_i32, floor_i32};
use super::pixel::{over_cov, pack, premultiplied};

/// Reusable accumulation cells for [`fill`]: all zero between calls (each call zeroes the
/// cells it touched), so a small polygon costs its own area, not its box's.
#[derive(Debug, Default)]
pub(crate) struct PolyScratch {
    cells: Vec<f32>,
    /// Per row of the box: the first and last cell an edge touched (`first > last`: none).
    touched: Vec<(u32, u32)>,
}

/// The rows `[top, bottom)` and columns `[left, right)` of the image a polygon with the
/// given vertices can touch (clipped to the image's columns, not to a band); `None` for a
/// polygon outside the image or with a non-finite vertex.
pub(crate) fn pixel_bounds(
    pts: impl Iterator<Item = (f32, f32)>,
    width: u32,
    height: u32,
) -> Option<(i32, i32, i32, i32)> {
    let (mut x0, mut y0, mut x1, mut y1) = (
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    );
    for (x, y) in pts {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (w, h) = (width as f32, height as f32);
    if !(x0 < w && x1 > 0.0 && y0 < h && y1 > 0.0) {
        return None;
    }
    let left = x0.max(0.0).floor() as i32;
    let right = x1.min(w).ceil() as i32;
    let top = y0.max(0.0).floor() as i32;
    let bottom = y1.min(h).ceil() as i32;
    (left < right && top < bottom).then_some((left, top, right, bottom))
}

/// Fills the closed contours `contours` (each a range of `pts`; the last point joins the
/// first) with `c`, source-over, anti-aliased by exact area coverage (non-zero winding),
/// onto the rows of `band`. `bounds` is [`pixel_bounds`] of all the points.
pub(crate) fn fill(
    band: &mut Band<'_>,
    pts: &[(f32, f32)],
    contours: &[std::ops::Range<usize>],
    bounds: (i32, i32, i32, i32),
    c: Color,
    scratch: &mut PolyScratch,
) {
    let (left, top, right, bottom) = bounds;
    let (top, bottom) = band.clip_rows(top, bottom);
    if top >= bottom || left >= right {
        return;
    }
    // Cells: the box's columns and two more (an edge at the box's right side adds to the
    // cell after it, and nothing reads past that), one row per band row of the box.
    let cols = (right - left) as usize + 2;
    let rows = (bottom - top) as usize;
    let PolyScratch { cells, touched } = scratch;
    if cells.len() < cols * rows {
        cells.resize(cols * rows, 0.0);
    }
    touched.clear();
    touched.resize(rows, (u32::MAX, 0));
    let (lo, hi) = (left as f32, right as f32);
    for range in contours {
        let Some(contour) = pts.get(range.clone()) else {
            continue;
        };
        let n = contour.len();
        if n < 3 {
            continue;
        }
        for i in 0..n {
            let (p, q) = (contour[i], contour[(i + 1) % n]);
            clipped_edge(cells, touched, cols, top, bottom, lo, hi, p, q);
        }
    }
    let src = pack(premultiplied(c));
    let opaque = src >> 24 == 255;
    let n = (right - left) as usize;
    for (r, y) in (top..bottom).enumerate() {
        let (first, last) = touched[r];
        if first > last {
            continue;
        }
        let (first, last) = (first as usize, last as usize);
        // Left of the first touched cell the sum is 0; right of the last it is back to 0
        // (to rounding, below half a coverage level): only the cells between are read.
        let end = n.min(last + 1);
        let acc = &mut cells[r * cols..(r + 1) * cols];
        let row = band.row_mut(y as usize);
        let px = &mut row[left as usize * 4..right as usize * 4];
        let mut sum = 0.0f32;
        let mut x = first;
        while x < end {
            sum += acc[x];
            // Read once: zeroed for the next polygon (the runs below are zero already).
            acc[x] = 0.0;
            let cov = sum.abs().min(1.0);
            over_cov(&mut px[x * 4..x * 4 + 4], src, cov);
            x += 1;
            // Cells that add nothing keep the coverage: a run of them is outside (left
            // alone), inside (the colour; copied when opaque) or uniformly partial.
            let stop = acc[x..end]
                .iter()
                .position(|&a| a != 0.0)
                .map_or(end, |k| x + k);
            let run = &mut px[x * 4..stop * 4];
            if cov >= 1.0 && opaque {
                let bytes = src.to_le_bytes();
                for p in run.chunks_exact_mut(4) {
                    p.copy_from_slice(&bytes);
                }
            } else if cov > 0.0 {
                for p in run.chunks_exact_mut(4) {
                    over_cov(p, src, cov);
                }
            }
            x = stop;
        }
        // Cells left unread: none before `first`; those from `end` on (past the box).
        if last >= end {
            acc[end..=last].fill(0.0);
        }
    }
}

/// Adds the edge p → q to the cells, split where it crosses the box's columns `lo` and
/// `hi`: the parts outside run along the box's side (a part left of the box covers every
/// pixel of the row to its right, as the side does; a part right of it none of the box).
#[allow(clippy::too_many_arguments)]
fn clipped_edge(
    cells: &mut [f32],
    touched: &mut [(u32, u32)],
    cols: usize,
    top: i32,
    bottom: i32,
    lo: f32,
    hi: f32,
    p: (f32, f32),
    q: (f32, f32),
) {
    if p.1 == q.1 {
        return; // A horizontal edge adds no area.
    }
    // Crossing parameters along p → q, in order.
    let mut ts = [0.0f32, 1.0, 1.0, 1.0];
    let mut n = 1;
    let dx = q.0 - p.0;
    for x in [lo, hi] {
        if (p.0 - x) * (q.0 - x) < 0.0 {
            ts[n] = (x - p.0) / dx;
            n += 1;
        }
    }
    if n == 3 && ts[2] < ts[1] {
        ts.swap(1, 2);
    }
    ts[n] = 1.0;
    let at = |t: f32| -> (f32, f32) {
        if t <= 0.0 {
            p
        } else if t >= 1.0 {
            q
        } else {
            (p.0 + dx * t, p.1 + (q.1 - p.1) * t)
        }
    };
    for k in 0..n {
        let (a, b) = (at(ts[k]), at(ts[k + 1]));
        let clamp = |v: (f32, f32)| (v.0.clamp(lo, hi) - lo, v.1);
        edge(cells, touched, cols, top, bottom, clamp(a), clamp(b));
    }
}

/// Adds the signed area of the edge p → q (x relative to the box's left column, within
/// `[0, cols − 2]`; y in image rows) to the cells of the rows `[top, bottom)` it crosses.
fn edge(
    cells: &mut [f32],
    touched: &mut [(u32, u32)],
    cols: usize,
    top: i32,
    bottom: i32,
    p: (f32, f32),
    q: (f32, f32),
) {
    if p.1 == q.1 {
        return;
    }
    // Downward edges add, upward ones subtract.
    let (dir, p, q) = if p.1 < q.1 {
        (1.0f32, p, q)
    } else {
        (-1.0, q, p)
    };
    let dxdy = (q.0 - p.0) / (q.1 - p.1);
    let ya = floor_i32(p.1).max(top);
    let yb = ceil_i32(q.1).min(bottom);
    let max_x = (cols - 2) as f32;
    for y in ya..yb {
        let (r0, r1) = ((y as f32).max(p.1), ((y + 1) as f32).min(q.1));
        if r1 <= r0 {
            continue;
        }
        // Where the edge enters and leaves the row (clamped against rounding).
        let xa = (p.0 + dxdy * (r0 - p.1)).clamp(0.0, max_x);
        let xb = (p.0 + dxdy * (r1 - p.1)).clamp(0.0, max_x);
        let d = (r1 - r0) * dir;
        let r = (y - top) as usize;
        let line = &mut cells[r * cols..(r + 1) * cols];
        let (x0, x1) = if xa < xb { (xa, xb) } else { (xb, xa) };
        // x ≥ 0: truncation is the floor.
        let x0i = x0 as usize;
        let x0f = x0i as f32;
        let x1i = ceil_i32(x1) as usize;
        let x1c = x1i as f32;
        let t = &mut touched[r];
        *t = (t.0.min(x0i as u32), t.1.max((x1i.max(x0i + 1)) as u32));
        if x1i <= x0i + 1 {
            // Within one cell: the part of the cell right of the edge's mean x.
            let xm = 0.5 * (xa + xb) - x0f;
            line[x0i] += d - d * xm;
            line[x0i + 1] += d * xm;
        } else {
            // Across cells: the covered area grows quadratically in the first and last
            // cell and linearly (by `s` per cell) between them.
            let s = 1.0 / (x1 - x0);
            let f0 = x0 - x0f;
            let a0 = 0.5 * s * (1.0 - f0) * (1.0 - f0);
            let f1 = x1 - x1c + 1.0;
            let am = 0.5 * s * f1 * f1;
            line[x0i] += d * a0;
            if x1i == x0i + 2 {
                line[x0i + 1] += d * (1.0 - a0 - am);
            } else {
                let a1 = s * (1.5 - f0);
                line[x0i + 1] += d * (a1 - a0);
                for cell in &mut line[x0i + 2..x1i - 1] {
                    *cell += d * s;
                }
                let a2 = a1 + (x1i - x0i - 3) as f32 * s;
                line[x1i - 1] += d * (1.0 - a2 - am);
            }
            line[x1i] += d * am;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Coverage of every pixel of a `w` × `h` image filled with opaque white over black,
    /// painted in bands of `band_rows` (0–1, from the red channel).
    fn coverage(w: u32, h: u32, band_rows: u32, contours: &[Vec<(f32, f32)>]) -> Vec<f32> {
        let mut img = vec![0u8; (w * h * 4) as usize];
        for px in img.chunks_exact_mut(4) {
            px[3] = 255;
        }
        let pts: Vec<(f32, f32)> = contours.iter().flatten().copied().collect();
        let mut ranges = Vec::new();
        let mut at = 0;
        for c in contours {
            ranges.push(at..at + c.len());
            at += c.len();
        }
        let bounds = pixel_bounds(pts.iter().copied(), w, h);
        let mut scratch = PolyScratch::default();
        for (i, rows) in img.chunks_mut((band_rows * w * 4) as usize).enumerate() {
            let mut band = Band::new(rows, w, h, i as u32 * band_rows).expect("band");
            if let Some(b) = bounds {
                fill(&mut band, &pts, &ranges, b, Color::WHITE, &mut scratch);
            }
        }
        img.chunks(4).map(|p| f32::from(p[0]) / 255.0).collect()
    }

    #[test]
    fn a_square_on_the_pixel_grid_covers_its_pixels_exactly() {
        let cov = coverage(
            8,
            8,
            3,
            &[vec![(2.0, 1.0), (6.0, 1.0), (6.0, 5.0), (2.0, 5.0)]],
        );
        for y in 0..8 {
            for x in 0..8 {
                let inside = (2..6).contains(&x) && (1..5).contains(&y);
                assert_eq!(cov[y * 8 + x], if inside { 1.0 } else { 0.0 }, "({x}, {y})");
            }
        }
    }

    #[test]
    fn coverage_is_the_area_inside_each_pixel() {
        // A right triangle with legs of 6 px: 18 px² in all, half of each diagonal pixel.
        for flip in [false, true] {
            let mut tri = vec![(1.0, 1.0), (7.0, 1.0), (1.0, 7.0)];
            if flip {
                tri.reverse(); // Either orientation fills.
            }
            let cov = coverage(8, 8, 2, &[tri]);
            let total: f32 = cov.iter().sum();
            assert!((total - 18.0).abs() < 0.05, "{total}");
            // Pixel (1, 6) is cut by the diagonal x + y = 8 through its corners: half.
            assert!((cov[6 * 8 + 1] - 0.5).abs() < 0.01, "{}", cov[6 * 8 + 1]);
            assert_eq!(cov[2 * 8 + 2], 1.0);
            assert_eq!(cov[6 * 8 + 6], 0.0);
        }
    }

    #[test]
    fn a_polygon_past_the_image_edges_is_clipped_exactly() {
        // A half-plane-like triangle running far off the left, top and right sides: pixels
        // inside it are fully covered, the sloped edge keeps its exact coverage.
        let tri = vec![(-50.0, -50.0), (60.0, -50.0), (-50.0, 60.0)];
        let cov = coverage(10, 10, 4, &[tri]);
        // The edge is x + y = 10: pixels with x + y + 2 <= 10 are inside.
        for y in 0..10 {
            for x in 0..10 {
                let want = match x + y {
                    s if s + 2 <= 10 => 1.0,
                    9 => 0.5,
                    _ => 0.0,
                };
                assert!((cov[y * 10 + x] - want).abs() < 0.01, "({x}, {y})");
            }
        }
    }

    #[test]
    fn bands_do_not_change_a_pixel() {
        let shape = vec![vec![(0.3, 0.7), (9.6, 2.2), (7.1, 11.4), (2.5, 8.8)]];
        let whole = coverage(12, 12, 12, &shape);
        for rows in [1, 2, 5] {
            assert!(coverage(12, 12, rows, &shape) == whole, "bands of {rows}");
        }
    }

    #[test]
    fn separate_contours_fill_each_and_nothing_between() {
        let a = vec![(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)];
        let b = vec![(2.0, 2.0), (4.0, 2.0), (4.0, 4.0), (2.0, 4.0)];
        let cov = coverage(4, 4, 4, &[a, b]);
        assert_eq!(cov.iter().sum::<f32>(), 8.0);
        assert_eq!((cov[0], cov[3 * 4 + 3], cov[3]), (1.0, 1.0, 0.0));
    }

    #[test]
    fn nothing_outside_the_image_or_non_finite_is_drawn() {
        assert!(pixel_bounds([(-5.0, -5.0), (-1.0, -2.0)].into_iter(), 4, 4).is_none());
        assert!(pixel_bounds([(1.0, f32::NAN), (2.0, 2.0)].into_iter(), 4, 4).is_none());
        assert_eq!(
            pixel_bounds([(0.5, 0.5), (2.5, 1.5), (1.0, 9.0)].into_iter(), 4, 4),
            Some((0, 0, 3, 4))
        );
    }
}
