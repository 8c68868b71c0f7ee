//! Pixel comparison of two frames: exact, within a per-channel tolerance and a budget of
//! differing pixels, or perceptual (YIQ colour distance, anti-aliased pixels left out).
//!
//! The perceptual mode follows the method pixelmatch describes (written here from that
//! description): the difference of two pixels is the weighted squared distance of their
//! colours in YIQ space (Kotsarenko & Ramos, 2010: Y 0.5053, I 0.299, Q 0.1957), colours
//! with alpha below 255 blended onto white first; a pixel differs when that distance
//! exceeds `35215 · threshold²` (35215 is the largest distance two colours can have;
//! black against white is 32857).
//! A differing pixel counts as anti-aliasing, not as a difference, when the
//! anti-aliasing test of Vyšniauskas (2009, "Anti-aliased pixel and intensity slope
//! detector") finds it on an intensity slope in either image: among its eight neighbours
//! at most two equal it and there are both darker and brighter ones, and the darkest or
//! the brightest neighbour lies in a flat area (three or more equal neighbours) in both
//! images.

use super::image::{Image, ImageRef};
use super::CheckError;

/// How many differing pixels a frame may have and still pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// At most this many pixels.
    Count(u64),
    /// At most this fraction of the frame's pixels, 0 to 1 (e.g. 0.001 = 0.1 %).
    Ratio(f64),
}

impl Budget {
    /// Whether `differing` of `total` pixels is within the budget.
    pub fn allows(&self, differing: u64, total: u64) -> bool {
        match *self {
            Budget::Count(n) => differing <= n,
            Budget::Ratio(r) => differing as f64 <= r * total as f64,
        }
    }
}

impl std::fmt::Display for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Budget::Count(n) => write!(f, "{n} pixels"),
            Budget::Ratio(r) => write!(f, "{} % of the pixels", r * 100.0),
        }
    }
}

/// How two frames are compared.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Comparison {
    /// Every channel of every pixel equal (the default).
    #[default]
    Exact,
    /// A pixel differs when any channel (R, G, B or A, 0–255) differs by more than
    /// `threshold`; the frame passes when the differing pixels stay within `budget`.
    Tolerance {
        /// Largest per-channel difference that is not a difference, 0–255.
        threshold: u8,
        /// Differing pixels allowed.
        budget: Budget,
    },
    /// A pixel differs when its YIQ colour distance exceeds `threshold` (0 to 1; the
    /// distance compared is `35215 · threshold²`, pixelmatch's scale; its default is 0.1); with `aa`,
    /// anti-aliased pixels are counted apart and not as differences. The frame passes when
    /// the differing pixels stay within `budget`.
    Perceptual {
        /// Colour distance threshold, 0 (any change) to 1 (nothing but the most distant
        /// colours).
        threshold: f64,
        /// Detect anti-aliased pixels and leave them out of the differing count.
        aa: bool,
        /// Differing pixels allowed.
        budget: Budget,
    },
}

/// The perceptual threshold pixelmatch and Playwright use by default.
pub const DEFAULT_PERCEPTUAL_THRESHOLD: f64 = 0.1;

/// The largest YIQ distance of two colours, pixelmatch's scale.
const MAX_YIQ_DELTA: f64 = 35215.0;

impl Comparison {
    /// Checks the parameters: a ratio budget and a perceptual threshold from 0 to 1.
    pub fn validate(&self) -> Result<(), CheckError> {
        let budget = |b: &Budget| match *b {
            Budget::Ratio(r) if !(0.0..=1.0).contains(&r) => Err(CheckError::BadComparison(
                format!("a differing-pixel ratio of {r}: it must be from 0 to 1"),
            )),
            _ => Ok(()),
        };
        match self {
            Comparison::Exact => Ok(()),
            Comparison::Tolerance { budget: b, .. } => budget(b),
            Comparison::Perceptual {
                threshold,
                budget: b,
                ..
            } => {
                if !(0.0..=1.0).contains(threshold) {
                    return Err(CheckError::BadComparison(format!(
                        "a perceptual threshold of {threshold}: it must be from 0 to 1"
                    )));
                }
                budget(b)
            }
        }
    }

    /// The differing pixels allowed.
    pub fn budget(&self) -> Budget {
        match *self {
            Comparison::Exact => Budget::Count(0),
            Comparison::Tolerance { budget, .. } | Comparison::Perceptual { budget, .. } => budget,
        }
    }

    /// A short description, e.g. `tolerance (channel threshold 2, budget 10 pixels)`.
    pub fn describe(&self) -> String {
        match *self {
            Comparison::Exact => "exact".to_string(),
            Comparison::Tolerance { threshold, budget } => {
                format!("tolerance (channel threshold {threshold}, budget {budget})")
            }
            Comparison::Perceptual {
                threshold,
                aa,
                budget,
            } => format!(
                "perceptual (YIQ threshold {threshold}, anti-aliasing {}, budget {budget})",
                if aa { "detected" } else { "counted" }
            ),
        }
    }
}

/// A rectangle of pixels: columns `x..x + width`, rows `y..y + height` (image space, origin
/// top-left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width, pixels (at least 1).
    pub width: u32,
    /// Height, pixels (at least 1).
    pub height: u32,
}

/// How two frames of the same size differ under a [`Comparison`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameDiff {
    /// Width of both frames, pixels.
    pub width: u32,
    /// Height of both frames, pixels.
    pub height: u32,
    /// Pixels that differ (for the perceptual mode, anti-aliased ones not included).
    pub differing: u64,
    /// Pixels that differ but were found to be anti-aliasing (perceptual mode with `aa`).
    pub anti_aliased: u64,
    /// The largest difference of any channel of any pixel, 0–255 (also where it is
    /// within the tolerance).
    pub max_channel_delta: u8,
    /// The smallest rectangle holding every differing pixel; `None` if there are none.
    pub bbox: Option<Rect>,
    /// Whether the differing pixels are within the comparison's budget.
    pub passed: bool,
}

impl FrameDiff {
    /// Differing pixels as a fraction of all pixels, 0 to 1.
    pub fn ratio(&self) -> f64 {
        let total = u64::from(self.width) * u64::from(self.height);
        if total == 0 {
            0.0
        } else {
            self.differing as f64 / total as f64
        }
    }
}

/// What one pixel is under a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    Same,
    Differs,
    AntiAliased,
}

/// Classifies the pixels of two images; anti-aliasing neighbourhoods are taken inside
/// the area both images cover.
struct Classifier<'a> {
    expected: ImageRef<'a>,
    actual: ImageRef<'a>,
    comparison: Comparison,
    /// Common width and height.
    w: u32,
    h: u32,
    /// `35215 · threshold²` for the perceptual mode.
    max_delta: f64,
}

impl<'a> Classifier<'a> {
    fn new(expected: ImageRef<'a>, actual: ImageRef<'a>, comparison: &Comparison) -> Self {
        let max_delta = match *comparison {
            Comparison::Perceptual { threshold, .. } => MAX_YIQ_DELTA * threshold * threshold,
            _ => 0.0,
        };
        Classifier {
            expected,
            actual,
            comparison: *comparison,
            w: expected.width.min(actual.width),
            h: expected.height.min(actual.height),
            max_delta,
        }
    }

    /// Pixel (`x`, `y`), inside both images.
    fn classify(&self, x: u32, y: u32, p: [u8; 4], q: [u8; 4]) -> Class {
        if p == q {
            return Class::Same;
        }
        match self.comparison {
            Comparison::Exact => Class::Differs,
            Comparison::Tolerance { threshold, .. } => {
                if p.iter()
                    .zip(q.iter())
                    .any(|(a, b)| a.abs_diff(*b) > threshold)
                {
                    Class::Differs
                } else {
                    Class::Same
                }
            }
            Comparison::Perceptual { aa, .. } => {
                if color_delta(p, q, false).abs() <= self.max_delta {
                    Class::Same
                } else if aa
                    && (antialiased(self.expected, x, y, self.w, self.h, self.actual)
                        || antialiased(self.actual, x, y, self.w, self.h, self.expected))
                {
                    Class::AntiAliased
                } else {
                    Class::Differs
                }
            }
        }
    }
}

/// Compares `actual` with `expected` (the reference) under `comparison`: the differing
/// pixels, the largest channel difference, the bounding box of the differing pixels and
/// whether the frame passes. Images of different sizes are an error
/// ([`CheckError::SizeMismatch`]), as is an invalid comparison.
pub fn compare_images(
    expected: ImageRef<'_>,
    actual: ImageRef<'_>,
    comparison: &Comparison,
) -> Result<FrameDiff, CheckError> {
    comparison.validate()?;
    if expected.size() != actual.size() {
        return Err(CheckError::SizeMismatch {
            expected: expected.size(),
            actual: actual.size(),
        });
    }
    let (w, h) = expected.size();
    let mut diff = FrameDiff {
        width: w,
        height: h,
        differing: 0,
        anti_aliased: 0,
        max_channel_delta: 0,
        bbox: None,
        passed: true,
    };
    if expected.rgba == actual.rgba {
        return Ok(diff);
    }
    let c = Classifier::new(expected, actual, comparison);
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0u32, 0u32);
    for y in 0..h {
        for x in 0..w {
            let (p, q) = (expected.px(x, y), actual.px(x, y));
            if p == q {
                continue;
            }
            let delta = p
                .iter()
                .zip(q.iter())
                .map(|(a, b)| a.abs_diff(*b))
                .max()
                .unwrap_or(0);
            diff.max_channel_delta = diff.max_channel_delta.max(delta);
            match c.classify(x, y, p, q) {
                Class::Same => {}
                Class::AntiAliased => diff.anti_aliased += 1,
                Class::Differs => {
                    diff.differing += 1;
                    x0 = x0.min(x);
                    y0 = y0.min(y);
                    x1 = x1.max(x);
                    y1 = y1.max(y);
                }
            }
        }
    }
    if diff.differing > 0 {
        diff.bbox = Some(Rect {
            x: x0,
            y: y0,
            width: x1 - x0 + 1,
            height: y1 - y0 + 1,
        });
    }
    diff.passed = comparison
        .budget()
        .allows(diff.differing, u64::from(w) * u64::from(h));
    Ok(diff)
}

/// Red: a differing pixel in the difference panel.
pub const DIFF_RED: [u8; 4] = [255, 0, 0, 255];
/// Yellow: an anti-aliased pixel (perceptual mode) in the difference panel.
pub const DIFF_YELLOW: [u8; 4] = [255, 255, 0, 255];

/// The side-by-side picture of a comparison: expected | difference | actual, each panel as
/// wide and high as the larger image (white where an image has no pixel). The difference
/// panel is red ([`DIFF_RED`]) where a pixel of `actual` differs under `comparison` or has
/// no counterpart in `expected`, yellow ([`DIFF_YELLOW`]) where it is anti-aliasing, and
/// elsewhere a light grey from the actual pixel's red channel (`r / 4 + 190`), so the
/// figure shows faintly where nothing changed. Images of different sizes are drawn too.
pub fn diff_image(expected: ImageRef<'_>, actual: ImageRef<'_>, comparison: &Comparison) -> Image {
    let w = expected.width.max(actual.width);
    let h = expected.height.max(actual.height);
    let mut out = Image::filled(w * 3, h, [255, 255, 255, 255]);
    for y in 0..expected.height {
        for x in 0..expected.width {
            out.put(x, y, expected.px(x, y));
        }
    }
    let c = Classifier::new(expected, actual, comparison);
    for y in 0..actual.height {
        for x in 0..actual.width {
            let q = actual.px(x, y);
            out.put(2 * w + x, y, q);
            let class = if x < expected.width && y < expected.height {
                c.classify(x, y, expected.px(x, y), q)
            } else {
                Class::Differs
            };
            let d = match class {
                Class::Differs => DIFF_RED,
                Class::AntiAliased => DIFF_YELLOW,
                Class::Same => {
                    let g = q[0] / 4 + 190;
                    [g, g, g, 255]
                }
            };
            out.put(w + x, y, d);
        }
    }
    out
}

/// `c` with alpha `a` (0–1) blended onto white.
fn blend(c: f64, a: f64) -> f64 {
    255.0 + (c - 255.0) * a
}

/// The YIQ distance of two pixels (`y_only`: the signed difference of brightness Y,
/// `p` minus `q`); otherwise the weighted squared distance, negative when `p` is brighter.
fn color_delta(p: [u8; 4], q: [u8; 4], y_only: bool) -> f64 {
    if p == q {
        return 0.0;
    }
    let rgb = |c: [u8; 4]| {
        let (r, g, b, a) = (
            f64::from(c[0]),
            f64::from(c[1]),
            f64::from(c[2]),
            f64::from(c[3]),
        );
        if c[3] < 255 {
            let a = a / 255.0;
            (blend(r, a), blend(g, a), blend(b, a))
        } else {
            (r, g, b)
        }
    };
    let (r1, g1, b1) = rgb(p);
    let (r2, g2, b2) = rgb(q);
    let luma = |r: f64, g: f64, b: f64| r * 0.298_895_31 + g * 0.586_622_47 + b * 0.114_482_23;
    let (y1, y2) = (luma(r1, g1, b1), luma(r2, g2, b2));
    let y = y1 - y2;
    if y_only {
        return y;
    }
    let i_of = |r: f64, g: f64, b: f64| r * 0.595_977_99 - g * 0.274_176_10 - b * 0.321_801_89;
    let q_of = |r: f64, g: f64, b: f64| r * 0.211_470_17 - g * 0.522_617_11 + b * 0.311_146_94;
    let i = i_of(r1, g1, b1) - i_of(r2, g2, b2);
    let qd = q_of(r1, g1, b1) - q_of(r2, g2, b2);
    let delta = 0.5053 * y * y + 0.299 * i * i + 0.1957 * qd * qd;
    if y1 > y2 {
        -delta
    } else {
        delta
    }
}

/// The neighbourhood of (`x`, `y`) clamped to `w × h`: (x0, y0, x2, y2) inclusive, and
/// whether the pixel is on the border (which counts as one equal neighbour).
fn neighbourhood(x: u32, y: u32, w: u32, h: u32) -> (u32, u32, u32, u32, u32) {
    let x0 = x.saturating_sub(1);
    let y0 = y.saturating_sub(1);
    let x2 = (x + 1).min(w - 1);
    let y2 = (y + 1).min(h - 1);
    let border = u32::from(x == x0 || x == x2 || y == y0 || y == y2);
    (x0, y0, x2, y2, border)
}

/// Vyšniauskas's test: whether pixel (`x1`, `y1`) of `img` is anti-aliasing — at most two
/// of its neighbours equal it, it has both darker and brighter neighbours, and its darkest
/// or brightest neighbour is in a flat area in both `img` and `other`.
fn antialiased(img: ImageRef<'_>, x1: u32, y1: u32, w: u32, h: u32, other: ImageRef<'_>) -> bool {
    let (x0, y0, x2, y2, mut zeroes) = neighbourhood(x1, y1, w, h);
    let centre = img.px(x1, y1);
    let (mut min, mut max) = (0.0f64, 0.0f64);
    let (mut min_at, mut max_at) = ((0, 0), (0, 0));
    for x in x0..=x2 {
        for y in y0..=y2 {
            if x == x1 && y == y1 {
                continue;
            }
            let delta = color_delta(centre, img.px(x, y), true);
            if delta == 0.0 {
                zeroes += 1;
                if zeroes > 2 {
                    return false;
                }
            } else if delta < min {
                min = delta;
                min_at = (x, y);
            } else if delta > max {
                max = delta;
                max_at = (x, y);
            }
        }
    }
    if min == 0.0 || max == 0.0 {
        return false;
    }
    let flat = |(x, y): (u32, u32)| {
        has_many_siblings(img, x, y, w, h) && has_many_siblings(other, x, y, w, h)
    };
    flat(min_at) || flat(max_at)
}

/// Whether pixel (`x1`, `y1`) of `img` has three or more neighbours equal to it (the
/// border counting as one).
fn has_many_siblings(img: ImageRef<'_>, x1: u32, y1: u32, w: u32, h: u32) -> bool {
    let (x0, y0, x2, y2, mut zeroes) = neighbourhood(x1, y1, w, h);
    let centre = img.px(x1, y1);
    for x in x0..=x2 {
        for y in y0..=y2 {
            if x == x1 && y == y1 {
                continue;
            }
            if img.px(x, y) == centre {
                zeroes += 1;
                if zeroes > 2 {
                    return true;
                }
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(w: u32, h: u32, v: u8) -> Image {
        Image::filled(w, h, [v, v, v, 255])
    }

    /// A vertical black | grey | white edge, 10 × 8: columns 0–4 black, 5 `g`, 6–9 white.
    fn edge(g: u8) -> Image {
        let mut img = grey(10, 8, 255);
        for y in 0..8 {
            for x in 0..5 {
                img.put(x, y, [0, 0, 0, 255]);
            }
            img.put(5, y, [g, g, g, 255]);
        }
        img
    }

    const TOL1: Comparison = Comparison::Tolerance {
        threshold: 1,
        budget: Budget::Count(0),
    };

    #[test]
    fn exact_counts_every_change_and_boxes_it() {
        let a = grey(6, 5, 10);
        let mut b = a.clone();
        let same = compare_images(a.view(), b.view(), &Comparison::Exact).unwrap();
        assert_eq!((same.differing, same.bbox, same.passed), (0, None, true));
        b.put(1, 3, [11, 10, 10, 255]);
        b.put(4, 1, [10, 10, 60, 255]);
        let d = compare_images(a.view(), b.view(), &Comparison::Exact).unwrap();
        assert_eq!(d.differing, 2);
        assert_eq!(d.max_channel_delta, 50);
        assert_eq!(
            d.bbox,
            Some(Rect {
                x: 1,
                y: 1,
                width: 4,
                height: 3
            })
        );
        assert!(!d.passed);
        assert!((d.ratio() - 2.0 / 30.0).abs() < 1e-12);
    }

    #[test]
    fn tolerance_needs_both_the_threshold_and_the_budget() {
        let a = grey(4, 4, 10);
        let mut b = a.clone();
        b.put(1, 1, [11, 10, 10, 255]);
        let d = compare_images(a.view(), b.view(), &TOL1).unwrap();
        assert_eq!((d.differing, d.max_channel_delta, d.passed), (0, 1, true));
        b.put(2, 2, [10, 12, 10, 255]);
        let d = compare_images(a.view(), b.view(), &TOL1).unwrap();
        assert_eq!((d.differing, d.passed), (1, false));
        let with = |budget| Comparison::Tolerance {
            threshold: 1,
            budget,
        };
        assert!(
            compare_images(a.view(), b.view(), &with(Budget::Count(1)))
                .unwrap()
                .passed
        );
        // 1 of 16 pixels: 0.0625.
        assert!(
            compare_images(a.view(), b.view(), &with(Budget::Ratio(0.07)))
                .unwrap()
                .passed
        );
        assert!(
            !compare_images(a.view(), b.view(), &with(Budget::Ratio(0.06)))
                .unwrap()
                .passed
        );
        // Alpha is a channel too.
        let mut c = a.clone();
        c.put(0, 0, [10, 10, 10, 200]);
        assert_eq!(
            compare_images(a.view(), c.view(), &TOL1).unwrap().differing,
            1
        );
    }

    #[test]
    fn images_of_another_size_are_an_error() {
        let e = compare_images(grey(4, 4, 0).view(), grey(2, 4, 0).view(), &TOL1).unwrap_err();
        assert!(matches!(
            e,
            CheckError::SizeMismatch {
                expected: (4, 4),
                actual: (2, 4)
            }
        ));
        assert!(
            e.to_string().contains("4×4") && e.to_string().contains("2×4"),
            "{e}"
        );
    }

    #[test]
    fn bad_parameters_are_refused() {
        let a = grey(2, 2, 0);
        for bad in [
            Comparison::Tolerance {
                threshold: 0,
                budget: Budget::Ratio(1.5),
            },
            Comparison::Perceptual {
                threshold: f64::NAN,
                aa: true,
                budget: Budget::Count(0),
            },
            Comparison::Perceptual {
                threshold: 0.1,
                aa: true,
                budget: Budget::Ratio(-0.1),
            },
        ] {
            let e = compare_images(a.view(), a.view(), &bad).unwrap_err();
            assert!(e.to_string().contains("from 0 to 1"), "{e}");
        }
        assert!(ImageRef::new(2, 2, &[0; 15]).is_err());
    }

    #[test]
    fn perceptual_ignores_small_colour_changes_and_anti_aliasing() {
        let p = |aa| Comparison::Perceptual {
            threshold: DEFAULT_PERCEPTUAL_THRESHOLD,
            aa,
            budget: Budget::Count(0),
        };
        // A small grey step is below the threshold (Y 10 → 0.5053 · 100 < 352).
        let d = compare_images(grey(4, 4, 100).view(), grey(4, 4, 110).view(), &p(true)).unwrap();
        assert_eq!((d.differing, d.max_channel_delta, d.passed), (0, 10, true));
        // The edge moved by a fraction of a pixel: only its anti-aliased column changed.
        let (a, b) = (edge(128), edge(90));
        let d = compare_images(a.view(), b.view(), &p(true)).unwrap();
        assert_eq!((d.differing, d.anti_aliased, d.passed), (0, 8, true));
        let d = compare_images(a.view(), b.view(), &p(false)).unwrap();
        assert_eq!((d.differing, d.anti_aliased, d.passed), (8, 0, false));
        // Exact and tolerance modes count it.
        assert_eq!(
            compare_images(a.view(), b.view(), &TOL1).unwrap().differing,
            8
        );
        // A real change in a flat area is not anti-aliasing.
        let mut c = a.clone();
        c.put(8, 4, [255, 0, 0, 255]);
        let d = compare_images(a.view(), c.view(), &p(true)).unwrap();
        assert_eq!((d.differing, d.anti_aliased), (1, 0));
        assert_eq!(
            d.bbox,
            Some(Rect {
                x: 8,
                y: 4,
                width: 1,
                height: 1
            })
        );
    }

    #[test]
    fn the_yiq_distance_has_pixelmatchs_scale() {
        let black = [0, 0, 0, 255];
        let white = [255, 255, 255, 255];
        let d = color_delta(black, white, false);
        assert!((d - 32857.0).abs() < 1.0 && d < MAX_YIQ_DELTA, "{d}");
        assert!(
            color_delta(white, black, false) < 0.0,
            "brighter first: negative"
        );
        // Transparent is white.
        assert_eq!(color_delta([0, 0, 0, 0], white, false).abs(), 0.0);
    }

    #[test]
    fn the_diff_image_shows_expected_difference_and_actual() {
        let a = edge(128);
        let mut b = edge(90);
        b.put(8, 4, [255, 0, 0, 255]);
        let p = Comparison::Perceptual {
            threshold: 0.1,
            aa: true,
            budget: Budget::Count(0),
        };
        let img = diff_image(a.view(), b.view(), &p);
        assert_eq!((img.width, img.height), (30, 8));
        let v = img.view();
        assert_eq!(v.px(5, 0), [128, 128, 128, 255], "expected on the left");
        assert_eq!(v.px(25, 0), [90, 90, 90, 255], "actual on the right");
        assert_eq!(v.px(15, 0), DIFF_YELLOW, "anti-aliasing");
        assert_eq!(v.px(18, 4), DIFF_RED, "a difference");
        assert_eq!(v.px(10, 0), [190, 190, 190, 255], "black: light grey");
        assert_eq!(v.px(19, 0), [253, 253, 253, 255], "white: lighter grey");
        // Different sizes: the missing part of the smaller image is white, and every
        // pixel of a larger actual image outside the expected one is red.
        let img = diff_image(grey(2, 2, 0).view(), grey(3, 2, 0).view(), &TOL1);
        assert_eq!((img.width, img.height), (9, 2));
        assert_eq!(img.view().px(2, 0), [255, 255, 255, 255]);
        assert_eq!(img.view().px(4, 0), [190, 190, 190, 255]);
        assert_eq!(img.view().px(5, 1), DIFF_RED);
    }
}
