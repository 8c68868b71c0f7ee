//! The GIF palette: at most 256 colours for a whole clip, built from sample frames, with
//! a fast exact nearest-colour look-up.
//!
//! The palette is built once from a few sample frames (median cut over the exact colours,
//! splitting the box with the largest pixel count × side²; if the samples have ≤ 256
//! colours they are used as they are). Each frame is then mapped to its nearest palette
//! entry (exact nearest in RGB, ties to the lowest index) through a 32 768-entry RGB555
//! table of candidate entries, so a frame costs a table look-up and a handful of distance
//! checks per pixel, and repeated colours are answered from a per-frame memo. Everything
//! is integer or plain `f64` arithmetic over sorted data: the same samples give the same
//! palette and the same bytes.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::encode::frame::Frame;

/// Number of RGB555 bins in the look-up table.
const BINS: usize = 1 << 15;

/// A fixed palette of at most 256 colours with a fast nearest-colour look-up, and
/// possibly one more index for transparent pixels.
#[derive(Debug, Clone)]
pub struct Palette {
    colors: Vec<[u8; 3]>,
    /// The index transparent pixels (alpha under [`TRANSPARENT_BELOW`]) map to: one past
    /// the colours, never a nearest colour. `None` when the sample frames had no such
    /// pixel.
    transparent: Option<u8>,
    /// For each RGB555 bin, `candidates[offsets[bin]..offsets[bin + 1]]` are the palette
    /// entries that can be nearest to some colour in the bin (ascending index).
    offsets: Vec<u32>,
    candidates: Vec<u8>,
}

#[inline]
fn bin_of(r: u8, g: u8, b: u8) -> usize {
    (usize::from(r >> 3) << 10) | (usize::from(g >> 3) << 5) | usize::from(b >> 3)
}

#[inline]
fn dist2(a: [u8; 3], b: [i32; 3]) -> i32 {
    let dr = i32::from(a[0]) - b[0];
    let dg = i32::from(a[1]) - b[1];
    let db = i32::from(a[2]) - b[2];
    dr * dr + dg * dg + db * db
}

/// A hasher for 24-bit colour keys (Fibonacci hashing of the one `u32` written): the
/// histogram of sample colours hashes every run of a pixel colour, and SipHash cost more
/// than the rest of the palette's construction.
#[derive(Default)]
struct ColorHasher(u64);

impl Hasher for ColorHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u32(&mut self, x: u32) {
        // The table indexes by the low bits: fold the product's well-mixed high half down.
        let h = u64::from(x).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = h ^ (h >> 32);
    }
}

/// Pixels with alpha below this (of 255) are transparent in a GIF (when its palette has a
/// transparent index); those at or above it are drawn opaque with their straight colour.
/// GIF has one bit of alpha, and with no matte colour to blend onto, the middle is the
/// fairest cut: an anti-aliased edge keeps the half of its pixels that are more figure
/// than background.
pub const TRANSPARENT_BELOW: u8 = 128;

/// Slots of the per-frame memo of nearest colours (2^12: 32 KB, cleared per frame).
const MEMO_BITS: u32 = 12;
const MEMO_SLOTS: usize = 1 << MEMO_BITS;

/// 4×4 Bayer matrix for ordered dithering.
const BAYER4: [[i32; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];

impl Palette {
    /// Builds a palette of at most `max_colors` (1..=256) colours from sample frames.
    /// Returns `None` if there are no samples. If a sample has a pixel with alpha under
    /// [`TRANSPARENT_BELOW`], one entry (the last) is kept for transparency
    /// ([`transparent`](Self::transparent)) and such pixels are left out of the colours.
    pub fn from_frames(samples: &[Frame<'_>], max_colors: usize) -> Option<Palette> {
        if samples.is_empty() {
            return None;
        }
        let mut max_colors = max_colors.clamp(1, 256);
        let transparent = samples
            .iter()
            .any(|f| f.rgba.chunks_exact(4).any(|px| px[3] < TRANSPARENT_BELOW));
        if transparent {
            max_colors = (max_colors - 1).max(1);
        }
        // Counted run by run (flat backgrounds are long runs of one colour), hashed with a
        // multiplicative hash: the histogram's order never matters, it is sorted below.
        let mut hist: HashMap<u32, u32, BuildHasherDefault<ColorHasher>> = HashMap::default();
        for frame in samples {
            let mut run: Option<(u32, u32)> = None;
            for px in frame.rgba.chunks_exact(4) {
                if transparent && px[3] < TRANSPARENT_BELOW {
                    continue;
                }
                let key = u32::from(px[0]) << 16 | u32::from(px[1]) << 8 | u32::from(px[2]);
                run = match run {
                    Some((k, n)) if k == key => Some((k, n + 1)),
                    Some((k, n)) => {
                        *hist.entry(k).or_insert(0) += n;
                        Some((key, 1))
                    }
                    None => Some((key, 1)),
                };
            }
            if let Some((k, n)) = run {
                *hist.entry(k).or_insert(0) += n;
            }
        }
        let mut colors: Vec<(u32, u64)> =
            hist.into_iter().map(|(k, c)| (k, u64::from(c))).collect();
        // HashMap order is random: sort before anything depends on the order.
        colors.sort_unstable_by_key(|&(k, _)| k);
        let unpack = |k: u32| [(k >> 16) as u8, (k >> 8) as u8, k as u8];
        let palette: Vec<[u8; 3]> = if colors.len() <= max_colors {
            colors.iter().map(|&(k, _)| unpack(k)).collect()
        } else {
            median_cut(&mut colors, max_colors).into_iter().collect()
        };
        let mut palette = Palette::from_colors(palette);
        if transparent {
            palette.transparent = u8::try_from(palette.colors.len()).ok();
        }
        Some(palette)
    }

    /// A palette of the given colours (at most 256; extra colours are dropped).
    pub fn from_colors(mut colors: Vec<[u8; 3]>) -> Palette {
        colors.truncate(256);
        if colors.is_empty() {
            colors.push([0, 0, 0]);
        }
        // Candidate lists: for a bin with centre c, an entry p can be nearest to some x in the
        // bin only if |c - p| <= d + 2h, where d is the distance from c to its nearest entry and
        // h the bin's half-diagonal (|x - p*| <= |x - p_c| <= d + h, |c - p*| <= |x - p*| + h).
        // Work in doubled coordinates so the centre (8k + 3.5) is an integer.
        let half_diag2 = (3.0f64 * 7.0 * 7.0).sqrt(); // half-diagonal, doubled coordinates
                                                      // Channels apart (doubled coordinates, at most 510; a squared distance at most
                                                      // 3 · 510² < 2³¹), so the distance loop over the palette vectorises.
        let channel =
            |k: usize| -> Vec<i32> { colors.iter().map(|c| 2 * i32::from(c[k])).collect() };
        let (pr, pg, pb) = (channel(0), channel(1), channel(2));
        let mut offsets = Vec::with_capacity(BINS + 1);
        let mut candidates = Vec::new();
        let mut d2 = vec![0i32; colors.len()];
        for bin in 0..BINS {
            offsets.push(candidates.len() as u32);
            let c = [
                ((bin >> 10) & 31) as i32 * 16 + 7,
                ((bin >> 5) & 31) as i32 * 16 + 7,
                (bin & 31) as i32 * 16 + 7,
            ];
            for (((slot, r), g), b) in d2.iter_mut().zip(&pr).zip(&pg).zip(&pb) {
                let (dr, dg, db) = (c[0] - r, c[1] - g, c[2] - b);
                *slot = dr * dr + dg * dg + db * db;
            }
            let best = d2.iter().copied().min().unwrap_or(0);
            let limit = f64::from(best).sqrt() + 2.0 * half_diag2 + 1.0;
            let limit2 = (limit * limit).ceil().min(f64::from(i32::MAX)) as i32;
            for (i, &d) in d2.iter().enumerate() {
                if d <= limit2 {
                    candidates.push(i as u8);
                }
            }
        }
        offsets.push(candidates.len() as u32);
        Palette {
            colors,
            transparent: None,
            offsets,
            candidates,
        }
    }

    /// The colours, in palette order (without the transparent entry).
    pub fn colors(&self) -> &[[u8; 3]] {
        &self.colors
    }

    /// The transparent index, if the palette has one (it follows the colours).
    pub fn transparent(&self) -> Option<u8> {
        self.transparent
    }

    /// `r, g, b, r, g, b, …` as the gif crate wants it (the transparent entry, if any, as
    /// black).
    pub fn to_rgb_bytes(&self) -> Vec<u8> {
        let mut bytes: Vec<u8> = self.colors.iter().flatten().copied().collect();
        if self.transparent.is_some() {
            bytes.extend_from_slice(&[0, 0, 0]);
        }
        bytes
    }

    /// Index of the nearest palette colour (squared RGB distance; ties to the lowest index).
    #[inline]
    pub fn nearest(&self, r: u8, g: u8, b: u8) -> u8 {
        let bin = bin_of(r, g, b);
        let (lo, hi) = (self.offsets[bin] as usize, self.offsets[bin + 1] as usize);
        let cands = &self.candidates[lo..hi];
        if cands.len() == 1 {
            return cands[0];
        }
        let x = [i32::from(r), i32::from(g), i32::from(b)];
        let mut best = u8::MAX;
        let mut best_d = i32::MAX;
        for &i in cands {
            let d = dist2(self.colors[usize::from(i)], x);
            if d < best_d {
                best_d = d;
                best = i;
            }
        }
        best
    }

    /// Maps an RGBA frame to palette indices, writing `width * height` bytes into `out`
    /// (cleared first): pixels with alpha under [`TRANSPARENT_BELOW`] to the transparent
    /// index if the palette has one, every other pixel to its nearest colour (alpha
    /// ignored). With `dither`, a 4×4 ordered (Bayer) dither of ±6 levels is applied
    /// before the look-up.
    pub fn map_frame(&self, frame: &Frame<'_>, dither: bool, out: &mut Vec<u8>) {
        self.map_colours(frame, dither, out);
        if let Some(t) = self.transparent {
            for (dst, px) in out.iter_mut().zip(frame.rgba.chunks_exact(4)) {
                if px[3] < TRANSPARENT_BELOW {
                    *dst = t;
                }
            }
        }
    }

    /// [`map_frame`](Self::map_frame) without the transparency.
    fn map_colours(&self, frame: &Frame<'_>, dither: bool, out: &mut Vec<u8>) {
        out.clear();
        out.resize(frame.rgba.len() / 4, 0);
        if !dither {
            // Flat regions repeat the same colour: remember the last one (compared as one
            // word, alpha masked off). Anti-aliased edges and gradients repeat their colours
            // all over the frame: a direct-mapped memo of exact answers catches those.
            let mut memo = vec![0u64; MEMO_SLOTS];
            let mut last = 0u32;
            let mut last_idx = self.nearest(0, 0, 0);
            for (dst, px) in out.iter_mut().zip(frame.rgba.chunks_exact(4)) {
                let rgb = u32::from_le_bytes([px[0], px[1], px[2], 0]);
                if rgb != last {
                    last = rgb;
                    // Entry: valid bit, colour, index.
                    let slot = (rgb.wrapping_mul(0x9E37_79B1) >> (32 - MEMO_BITS)) as usize;
                    let key = 1u64 << 40 | u64::from(rgb) << 8;
                    let entry = memo[slot];
                    last_idx = if entry & !0xff == key {
                        entry as u8
                    } else {
                        let i = self.nearest(px[0], px[1], px[2]);
                        memo[slot] = key | u64::from(i);
                        i
                    };
                }
                *dst = last_idx;
            }
            return;
        }
        let width = frame.width as usize;
        let rows = out
            .chunks_exact_mut(width)
            .zip(frame.rgba.chunks_exact(width * 4));
        for (y, (dst_row, row)) in rows.enumerate() {
            for (x, (dst, px)) in dst_row.iter_mut().zip(row.chunks_exact(4)).enumerate() {
                let off = (BAYER4[y & 3][x & 3] - 8) * 3 / 4;
                let d = |v: u8| (i32::from(v) + off).clamp(0, 255) as u8;
                *dst = self.nearest(d(px[0]), d(px[1]), d(px[2]));
            }
        }
    }
}

/// Median cut over `(rgb, count)` sorted by rgb: splits the box with the largest
/// `count × (longest side)²` at the weighted median of its longest side until there are
/// `max_colors` boxes or none can be split. Each box becomes its count-weighted mean colour.
fn median_cut(colors: &mut [(u32, u64)], max_colors: usize) -> Vec<[u8; 3]> {
    #[derive(Clone, Copy)]
    struct Cut {
        start: usize,
        end: usize,
        weight: u64,
        axis: usize,
        range: u32,
    }
    let channel = |k: u32, axis: usize| (k >> (16 - 8 * axis)) & 0xff;
    let describe = |colors: &[(u32, u64)], start: usize, end: usize| -> Cut {
        let mut lo = [255u32; 3];
        let mut hi = [0u32; 3];
        let mut weight = 0;
        for &(k, c) in &colors[start..end] {
            weight += c;
            for a in 0..3 {
                lo[a] = lo[a].min(channel(k, a));
                hi[a] = hi[a].max(channel(k, a));
            }
        }
        let mut axis = 0;
        for a in 1..3 {
            if hi[a] - lo[a] > hi[axis] - lo[axis] {
                axis = a;
            }
        }
        Cut {
            start,
            end,
            weight,
            axis,
            range: hi[axis] - lo[axis],
        }
    };
    let mut boxes = vec![describe(colors, 0, colors.len())];
    while boxes.len() < max_colors {
        let mut pick: Option<usize> = None;
        let mut best = 0u128;
        for (i, b) in boxes.iter().enumerate() {
            if b.end - b.start < 2 {
                continue;
            }
            let r = u128::from(b.range.max(1));
            let p = u128::from(b.weight) * r * r;
            if pick.is_none() || p > best {
                best = p;
                pick = Some(i);
            }
        }
        let Some(i) = pick else { break };
        let b = boxes[i];
        let slice = &mut colors[b.start..b.end];
        // Keys are unique (rgb), so this order is total and deterministic.
        slice.sort_unstable_by_key(|&(k, _)| (channel(k, b.axis), k));
        let half = b.weight.div_ceil(2);
        let mut acc = 0;
        let mut split = 1;
        for (j, &(_, c)) in slice.iter().enumerate() {
            acc += c;
            if acc >= half {
                split = j + 1;
                break;
            }
        }
        let split = split.clamp(1, slice.len() - 1);
        boxes[i] = describe(colors, b.start, b.start + split);
        boxes.push(describe(colors, b.start + split, b.end));
    }
    let mut out: Vec<[u8; 3]> = boxes
        .iter()
        .map(|b| {
            let mut sum = [0u64; 3];
            for &(k, c) in &colors[b.start..b.end] {
                for (a, s) in sum.iter_mut().enumerate() {
                    *s += u64::from(channel(k, a)) * c;
                }
            }
            let w = b.weight.max(1);
            [
                ((sum[0] + w / 2) / w) as u8,
                ((sum[1] + w / 2) / w) as u8,
                ((sum[2] + w / 2) / w) as u8,
            ]
        })
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_nearest(p: &Palette, r: u8, g: u8, b: u8) -> u8 {
        let x = [i32::from(r), i32::from(g), i32::from(b)];
        let mut best = 0;
        let mut best_d = i32::MAX;
        for (i, c) in p.colors().iter().enumerate() {
            let d = dist2(*c, x);
            if d < best_d {
                best_d = d;
                best = i as u8;
            }
        }
        best
    }

    /// `n` colours spread over the RGB cube (a multiplicative hash of the index).
    fn scattered_colors(n: u32) -> Vec<[u8; 3]> {
        (0..n)
            .map(|i| {
                let h = i.wrapping_mul(2_654_435_761);
                [(h >> 8) as u8, (h >> 16) as u8, (h >> 24) as u8]
            })
            .collect()
    }

    #[test]
    fn frame_mapping_with_its_memo_is_the_nearest_colour_of_every_pixel() {
        let p = Palette::from_colors(scattered_colors(256));
        // 20 000 pixels drawn from 6000 colours: every colour repeats, runs break often,
        // and the 4096-slot memo sees collisions and evictions.
        let pool: Vec<[u8; 3]> = (0..6000u32)
            .map(|i| {
                let h = i.wrapping_mul(0x85EB_CA6B).rotate_left(7) ^ 0x2545_F491;
                [h as u8, (h >> 8) as u8, (h >> 16) as u8]
            })
            .collect();
        let mut s = 7u32;
        let mut rgba = Vec::new();
        for _ in 0..20_000 {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let c = pool[(s >> 8) as usize % pool.len()];
            // Short runs too, as flat regions give.
            for _ in 0..1 + (s >> 30) {
                rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
            }
        }
        // Whole rows of 100 pixels (frames are at most 8192 wide).
        rgba.truncate(rgba.len() / 400 * 400);
        let frame = Frame::new(100, (rgba.len() / 400) as u32, &rgba).expect("frame");
        let mut out = Vec::new();
        p.map_frame(&frame, false, &mut out);
        for (px, &i) in rgba.chunks_exact(4).zip(&out) {
            assert_eq!(i, brute_nearest(&p, px[0], px[1], px[2]), "{px:?}");
        }
    }

    #[test]
    fn lookup_matches_brute_force() {
        let p = Palette::from_colors(scattered_colors(200));
        let mut s = 12345u32;
        for _ in 0..200_000 {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let (r, g, b) = ((s >> 8) as u8, (s >> 16) as u8, (s >> 24) as u8);
            let fast = p.nearest(r, g, b);
            let slow = brute_nearest(&p, r, g, b);
            assert_eq!(
                dist2(
                    p.colors()[usize::from(fast)],
                    [r.into(), g.into(), b.into()]
                ),
                dist2(
                    p.colors()[usize::from(slow)],
                    [r.into(), g.into(), b.into()]
                ),
            );
            assert_eq!(fast, slow, "tie-break must match too");
        }
    }

    #[test]
    fn median_cut_is_deterministic_and_bounded() {
        let mut rgba = Vec::new();
        for y in 0..64u32 {
            for x in 0..64u32 {
                rgba.extend_from_slice(&[(x * 4) as u8, (y * 4) as u8, ((x + y) * 2) as u8, 255]);
            }
        }
        let f = Frame::new(64, 64, &rgba).expect("frame");
        let a = Palette::from_frames(&[f], 256).expect("palette");
        let b = Palette::from_frames(&[f], 256).expect("palette");
        assert_eq!(a.colors(), b.colors());
        assert!(a.colors().len() <= 256 && a.colors().len() > 200);
        assert_eq!(a.transparent(), None, "opaque samples");
    }

    #[test]
    fn transparent_pixels_get_their_own_index() {
        // 300 opaque colours and a transparent run: 255 colours and index 255 for
        // transparency; a pixel at alpha 127 is transparent, one at 128 is a colour.
        let mut rgba = Vec::new();
        for i in 0..300u32 {
            rgba.extend_from_slice(&[(i % 256) as u8, (i / 2) as u8, 7, 255]);
        }
        rgba.extend_from_slice(&[0, 0, 0, 0, 9, 9, 9, 127, 250, 10, 10, 128, 0, 0, 0, 0]);
        let f = Frame::new(76, 4, &rgba).expect("frame");
        let p = Palette::from_frames(&[f], 256).expect("palette");
        assert_eq!(p.colors().len(), 255);
        assert_eq!(p.transparent(), Some(255));
        assert_eq!(p.to_rgb_bytes().len(), 256 * 3);
        let mut out = Vec::new();
        p.map_frame(&f, false, &mut out);
        assert_eq!(&out[300..], &[255, 255, p.nearest(250, 10, 10), 255]);
        assert!(out[..300].iter().all(|&i| i != 255), "no colour maps to it");
        p.map_frame(&f, true, &mut out);
        assert_eq!(out[300], 255, "dithered too");
    }
}
