//! The occlusion plan of a band's capsules: which of their pixels are still visible at
//! the end of the frame ([`CapsulePlan`]), as sorted, disjoint column intervals per row.

use super::geometry::RowSpan;
use super::paint::{Capsule, Shade};
use crate::render::band::Band;

/// Which pixels of a band's capsules are still visible at the end of the frame.
///
/// A capsule's core replaces its pixels outright, so whatever was painted under a later
/// capsule's core is lost: those pixels of an earlier capsule need not be painted at all.
/// Side views put the far limbs behind the torso and the torso's own capsules overlap at
/// every joint (the default walk paints each core pixel about twice), so capsules are
/// planned once per band, nearest first — each row's columns less the cores of the
/// capsules painted after it — and then painted in order with only their visible columns.
/// The pixels are exactly those of painting everything: a skipped pixel's value is
/// overwritten whole by a later core, whatever it was.
#[derive(Debug, Default)]
pub(crate) struct CapsulePlan {
    capsules: Vec<Option<Capsule>>,
    /// Per capsule, its planned rows in `rows`.
    ranges: Vec<std::ops::Range<u32>>,
    rows: Vec<PlannedRow>,
    /// Visible column intervals, `[start, end)`.
    pieces: Vec<(u32, u32)>,
    /// Per band row: the union of the cores planned so far (sorted, disjoint).
    cover: Vec<Vec<(u32, u32)>>,
}

/// One row of a planned capsule.
#[derive(Debug, Clone, Copy)]
struct PlannedRow {
    y: i32,
    span: RowSpan,
    /// Its visible columns in `CapsulePlan::pieces`.
    pieces: (u32, u32),
}

impl CapsulePlan {
    /// Plans the capsules `caps` (a–b, shade; in painting order) for `band`.
    pub(crate) fn plan<'c>(
        &mut self,
        band: &Band<'_>,
        caps: impl Iterator<Item = ((f32, f32, f32), (f32, f32, f32), &'c Shade)>,
        n: usize,
    ) {
        self.capsules.clear();
        self.capsules.resize(n, None);
        self.ranges.clear();
        self.ranges.resize(n, 0..0);
        self.rows.clear();
        self.pieces.clear();
        let (top, end) = band.rows();
        let band_rows = (end - top) as usize;
        if self.cover.len() < band_rows {
            self.cover.resize_with(band_rows, Vec::new);
        }
        for c in &mut self.cover[..band_rows] {
            c.clear();
        }
        // Prepared in painting order, then planned nearest (last painted) first.
        for (slot, (a, b, s)) in self.capsules.iter_mut().zip(caps) {
            *slot = Capsule::new(band, a, b, s);
        }
        for i in (0..n).rev() {
            let Some(cap) = self.capsules[i] else {
                continue;
            };
            let first = self.rows.len() as u32;
            let (y0, y1) = cap.rows();
            for y in y0..y1 {
                let Some(span) = cap.row(y) else {
                    continue;
                };
                let cover = &mut self.cover[(y as u32 - top) as usize];
                let p0 = self.pieces.len() as u32;
                subtract(span.xs, span.xe, cover, &mut self.pieces);
                let p1 = self.pieces.len() as u32;
                if p1 > p0 {
                    self.rows.push(PlannedRow {
                        y,
                        span,
                        pieces: (p0, p1),
                    });
                }
                if span.cs < span.ce {
                    insert(cover, span.cs, span.ce);
                }
            }
            self.ranges[i] = first..self.rows.len() as u32;
        }
    }

    /// Paints capsule `i` (its index among the planned ones) into `band`.
    pub(crate) fn paint(&self, band: &mut Band<'_>, i: usize) {
        let (Some(Some(cap)), Some(range)) = (self.capsules.get(i), self.ranges.get(i)) else {
            return;
        };
        for r in &self.rows[range.start as usize..range.end as usize] {
            let visible = &self.pieces[r.pieces.0 as usize..r.pieces.1 as usize];
            cap.paint_row(band, r.y, r.span, visible);
        }
    }
}

/// Appends to `out` the parts of `[xs, xe)` outside the sorted, disjoint intervals `cover`.
fn subtract(xs: u32, xe: u32, cover: &[(u32, u32)], out: &mut Vec<(u32, u32)>) {
    let mut x = xs;
    for &(c0, c1) in cover {
        if c1 <= x {
            continue;
        }
        if c0 >= xe {
            break;
        }
        if c0 > x {
            out.push((x, c0));
        }
        x = x.max(c1);
        if x >= xe {
            return;
        }
    }
    if x < xe {
        out.push((x, xe));
    }
}

/// Adds `[s, e)` to the sorted, disjoint intervals `cover`, merging what it touches.
fn insert(cover: &mut Vec<(u32, u32)>, s: u32, e: u32) {
    // The first interval ending at or after s, and the first starting after e.
    let lo = cover.partition_point(|c| c.1 < s);
    let hi = cover.partition_point(|c| c.0 <= e);
    if lo == hi {
        cover.insert(lo, (s, e));
    } else {
        cover[lo] = (s.min(cover[lo].0), e.max(cover[hi - 1].1));
        if hi > lo + 1 {
            cover.drain(lo + 1..hi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::geometry::tests::Rng;
    use super::super::paint::fill;
    use super::*;

    /// A capsule's end points (x, y, radius; pixels) and shading.
    type TestCapsule = ((f32, f32, f32), (f32, f32, f32), Shade);

    /// Paints `caps` in order with every pixel of each (no occlusion).
    fn paint_all(band: &mut Band<'_>, caps: &[TestCapsule]) {
        for (a, b, s) in caps {
            fill(band, *a, *b, s);
        }
    }

    #[test]
    fn occluded_capsule_pixels_skipped_give_the_same_bytes_as_painting_everything() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let (w, h) = (96u32, 80u32);
        for case in 0..300 {
            let n = 2 + case % 12;
            let caps: Vec<_> = (0..n)
                .map(|k| {
                    let (r, r2) = (0.3 + rng.next() * 14.0, 0.3 + rng.next() * 14.0);
                    let mut pt = |r: f32| (rng.next() * 120.0 - 12.0, rng.next() * 100.0 - 10.0, r);
                    let a = pt(r);
                    // Tapered, uniform and degenerate (a = b) capsules.
                    let b = match k % 3 {
                        0 => pt(r2),
                        1 => pt(r),
                        _ => a,
                    };
                    let lit = [rng.next() * 255.0, rng.next() * 255.0, rng.next() * 255.0];
                    let dark = lit.map(|v| v * rng.next());
                    let angle = rng.next() * std::f32::consts::TAU;
                    let shade = Shade {
                        lit,
                        dark,
                        light: (angle.cos(), angle.sin()),
                    };
                    (a, b, shade)
                })
                .collect();
            // Bands of several heights and positions, over a noisy background.
            let (y0, rows) = [(0, h), (16, 32), (57, 23)][case % 3];
            let background: Vec<u8> = (0..(w * rows * 4) as usize)
                .map(|i| {
                    if i % 4 == 3 {
                        255
                    } else {
                        (rng.next() * 255.0) as u8
                    }
                })
                .collect();
            let mut want = background.clone();
            let mut got = background;
            paint_all(&mut Band::new(&mut want, w, h, y0).expect("band"), &caps);
            let mut band = Band::new(&mut got, w, h, y0).expect("band");
            let mut plan = CapsulePlan::default();
            plan.plan(&band, caps.iter().map(|(a, b, s)| (*a, *b, s)), caps.len());
            for i in 0..caps.len() {
                plan.paint(&mut band, i);
            }
            assert!(want == got, "case {case}: planned painting differs");
        }
    }

    #[test]
    fn interval_cover_merges_and_subtracts() {
        let mut cover = Vec::new();
        for (s, e) in [(10, 20), (30, 40), (20, 25), (50, 60), (5, 8), (24, 31)] {
            insert(&mut cover, s, e);
        }
        assert_eq!(cover, vec![(5, 8), (10, 40), (50, 60)]);
        let mut out = Vec::new();
        subtract(0, 70, &cover, &mut out);
        assert_eq!(out, vec![(0, 5), (8, 10), (40, 50), (60, 70)]);
        out.clear();
        subtract(12, 38, &cover, &mut out);
        assert!(out.is_empty());
        subtract(6, 12, &cover, &mut out);
        assert_eq!(out, vec![(8, 10)]);
    }
}
