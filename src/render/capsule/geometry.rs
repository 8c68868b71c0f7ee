//! Capsule geometry: where the rows of the image cross a capsule.
//!
//! A [`Stadium`] is the set of points within a reach of a segment (pixels); its
//! [`columns`](Stadium::columns) on a row are the pixel centres that may lie inside it, its
//! [`inner_columns`](Stadium::inner_columns) the ones surely inside. A capsule's outer
//! stadium and its fully covered core give its [`RowSpan`] on each row. Image space,
//! pixels, +y down; pixel x has its centre at x + 0.5.

/// Where the rows of the image cross a stadium: the points within `reach` of the segment
/// a–b (pixels), the hull of the two end discs and the straight part. Everything that does
/// not change from row to row (the reciprocals of the segment's slopes, the straight
/// part's half width) is worked out once per shape, so a row costs two square roots and a
/// few multiplications — it is done for every row of every limb.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stadium {
    a: (f32, f32),
    b: (f32, f32),
    reach2: f32,
    straight: Straight,
}

/// The straight part of a [`Stadium`], by the segment's direction.
#[derive(Debug, Clone, Copy)]
enum Straight {
    /// A point (a = b): only the end discs.
    None,
    /// Horizontal: the straight part spans the row between the end points where the row
    /// is within `reach` of the line.
    Horizontal { reach: f32 },
    /// Vertical: the straight part is `xc ± half` on the rows the segment spans.
    Vertical { half: f32, bb: f32, by: f32 },
    /// Slanted: the row is within reach of the line over `xc ± half` around its crossing
    /// `xc = a.x + dxdy · (y − a.y)`, and projects inside the segment between
    /// `a.x − dydx · (y − a.y)` and that plus `bb_bx`.
    Slanted {
        dxdy: f32,
        half: f32,
        dydx: f32,
        bb_bx: f32,
    },
}

impl Stadium {
    /// The stadium of the segment a–b grown by `reach` (pixels).
    pub(crate) fn new(a: (f32, f32), b: (f32, f32), reach: f32) -> Stadium {
        let (bx, by) = (b.0 - a.0, b.1 - a.1);
        let bb = bx * bx + by * by;
        let len = bb.sqrt();
        let straight = if len <= 1e-6 {
            Straight::None
        } else if by.abs() <= 1e-6 * len {
            Straight::Horizontal { reach }
        } else {
            let half = reach * len / by.abs();
            if bx.abs() > 1e-6 * len {
                Straight::Slanted {
                    dxdy: bx / by,
                    half,
                    dydx: by / bx,
                    bb_bx: bb / bx,
                }
            } else {
                Straight::Vertical { half, bb, by }
            }
        };
        Stadium {
            a,
            b,
            reach2: reach * reach,
            straight,
        }
    }

    /// The part of the row at height `yc` (pixels) inside the stadium: an interval
    /// `(lo, hi)` of x (pixels), or `None` when the row misses it. Exact up to rounding;
    /// [`Stadium::columns`] widens it.
    pub(crate) fn span(&self, yc: f32) -> Option<(f32, f32)> {
        let (a, b) = (self.a, self.b);
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for c in [a, b] {
            let dy = yc - c.1;
            let h2 = self.reach2 - dy * dy;
            if h2 > 0.0 {
                let h = h2.sqrt();
                lo = lo.min(c.0 - h);
                hi = hi.max(c.0 + h);
            }
        }
        let py = yc - a.1;
        let part = match self.straight {
            Straight::None => None,
            Straight::Horizontal { reach } => {
                (py.abs() < reach).then_some((a.0.min(b.0), a.0.max(b.0)))
            }
            Straight::Vertical { half, bb, by } => (0.0..=bb)
                .contains(&(py * by))
                .then_some((a.0 - half, a.0 + half)),
            Straight::Slanted {
                dxdy,
                half,
                dydx,
                bb_bx,
            } => {
                let xc = a.0 + dxdy * py;
                let xt0 = a.0 - py * dydx;
                let xt1 = xt0 + bb_bx;
                Some(((xc - half).max(xt0.min(xt1)), (xc + half).min(xt0.max(xt1))))
            }
        };
        if let Some((s0, s1)) = part.filter(|(s0, s1)| s0 < s1) {
            lo = lo.min(s0);
            hi = hi.max(s1);
        }
        (lo < hi).then_some((lo, hi))
    }

    /// Pixel columns `[xs, xe)` of the row at `yc` whose centres may be inside the
    /// stadium, clipped to `[0, w)`. The margin of 0.01 px covers rounding in
    /// [`Stadium::span`]: a distance field changes by at most the distance moved, so a
    /// centre the span misses by rounding is within 10⁻⁴ px of the edge and gets no
    /// visible coverage.
    pub(crate) fn columns(&self, yc: f32, w: i32) -> Option<(i32, i32)> {
        let (lo, hi) = self.span(yc)?;
        // Pixel x has its centre at x + 0.5: columns with lo < x + 0.5 < hi.
        const MARGIN: f32 = 0.01;
        let xs = ceil_i32(lo - 0.5 - MARGIN).max(0);
        let xe = floor_i32(hi - 0.5 + MARGIN).saturating_add(1).min(w);
        (xs < xe).then_some((xs, xe))
    }
}

impl Stadium {
    /// Pixel columns `[xs, xe)` of the row at `yc` whose centres are surely inside the
    /// stadium: [`Stadium::span`] shrunk by the same margin [`Stadium::columns`] grows it
    /// by. Not clipped to the image (the caller intersects it with clipped columns).
    pub(crate) fn inner_columns(&self, yc: f32) -> Option<(i32, i32)> {
        let (lo, hi) = self.span(yc)?;
        const MARGIN: f32 = 0.01;
        let xs = ceil_i32(lo - 0.5 + MARGIN);
        let xe = floor_i32(hi - 0.5 - MARGIN).saturating_add(1);
        (xs < xe).then_some((xs, xe))
    }
}

/// `v.floor() as i32` without the library call (the baseline x86-64 target has no
/// rounding instruction, and these run once per row): truncation, one step down for a
/// negative non-integer. Saturates like the cast; NaN gives 0.
#[inline]
pub(crate) fn floor_i32(v: f32) -> i32 {
    let t = v as i32;
    if (t as f32) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `v.ceil() as i32` without the library call, as [`floor_i32`].
#[inline]
pub(crate) fn ceil_i32(v: f32) -> i32 {
    let t = v as i32;
    if (t as f32) < v {
        t.saturating_add(1)
    } else {
        t
    }
}

/// A capsule's columns on one image row: `[xs, xe)` may hold pixel centres inside it,
/// `[cs, ce)` are surely fully covered (its core; empty when `cs >= ce`). Both clipped to
/// the image.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowSpan {
    pub xs: u32,
    pub xe: u32,
    pub cs: u32,
    pub ce: u32,
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A small deterministic generator (xorshift), so the test needs no dependency.
    pub(crate) struct Rng(pub u64);
    impl Rng {
        pub(crate) fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    fn dist(p: (f32, f32), a: (f32, f32), b: (f32, f32)) -> f32 {
        let (bx, by) = (b.0 - a.0, b.1 - a.1);
        let bb = bx * bx + by * by;
        let t = if bb > 0.0 {
            (((p.0 - a.0) * bx + (p.1 - a.1) * by) / bb).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p.0 - a.0 - bx * t).hypot(p.1 - a.1 - by * t)
    }

    #[test]
    fn stadium_columns_hold_every_pixel_within_reach_and_little_else() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let w = 64;
        for case in 0..4000 {
            let mut pt = || (rng.next() * 80.0 - 8.0, rng.next() * 80.0 - 8.0);
            let a = pt();
            // Horizontal, vertical, degenerate and slanted segments.
            let b = match case % 4 {
                0 => (pt().0, a.1),
                1 => (a.0, pt().1),
                2 => a,
                _ => pt(),
            };
            let reach = 0.5 + rng.next() * 12.0;
            let st = Stadium::new(a, b, reach);
            for y in 0..w {
                let yc = y as f32 + 0.5;
                let cols = st.columns(yc, w);
                for x in 0..w {
                    let d = dist((x as f32 + 0.5, yc), a, b);
                    let inside = cols.is_some_and(|(xs, xe)| (xs..xe).contains(&x));
                    assert!(
                        inside || d >= reach - 1e-3,
                        "case {case}: pixel ({x}, {y}) at {d} of a {reach} reach is outside {cols:?}"
                    );
                    assert!(
                        !inside || d <= reach + 0.05,
                        "case {case}: pixel ({x}, {y}) at {d} of a {reach} reach is in {cols:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn floor_and_ceil_are_the_library_ones_cast() {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999_999_8,
            -2.999_999_8,
            1e-30,
            -1e-30,
            8_388_607.5,
            -8_388_607.5,
            1e20,
            -1e20,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let mut rng = Rng(0x1234_5678_9abc_def1);
        values.extend((0..10_000).map(|_| (rng.next() - 0.5) * 4000.0));
        values.extend((-40..=40).map(|i| i as f32 * 0.25));
        for v in values {
            assert_eq!(floor_i32(v), v.floor() as i32, "floor {v}");
            assert_eq!(ceil_i32(v), v.ceil() as i32, "ceil {v}");
        }
    }
}
