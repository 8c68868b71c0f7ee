//! Pixel arithmetic shared by the raster primitives ([`super::fill`], [`super::shapes`],
//! [`super::capsule`]): colours premultiplied as tiny-skia holds them, source-over and
//! coverage blends of one pixel's four bytes, and float-to-byte rounding that vectorises.
//!
//! A *packed* pixel is its four bytes (R, G, B, A; premultiplied) as one little-endian
//! `u32`, R in the low byte. The packed blends work on two channels at a time, each in a
//! 16-bit half of a `u32`, and give exactly the bytes of the per-channel arithmetic they
//! stand for (the tests check every input). Nothing here depends on the rest of
//! [`crate::render`].

use tiny_skia::Color;

/// `c` premultiplied by its alpha, 0–255 per channel, as tiny-skia's pipeline holds it.
pub(crate) fn premultiplied(c: Color) -> [u16; 4] {
    let p = c.premultiply();
    [p.red(), p.green(), p.blue(), p.alpha()].map(|v| (v * 255.0 + 0.5) as u16)
}

/// Source-over of the premultiplied colour `src` onto the pixel `px` (tiny-skia's
/// `source_over_rgba`, low precision).
#[inline(always)]
pub(crate) fn over(px: &mut [u8], src: [u16; 4]) {
    let inv = 255 - src[3];
    for (d, s) in px.iter_mut().zip(src) {
        *d = (s + ((u16::from(*d) * inv + 255) >> 8)) as u8;
    }
}

/// A pixel's four bytes as one little-endian `u32` (R in the low byte).
#[inline(always)]
pub(crate) fn load_px(px: &[u8]) -> u32 {
    u32::from_le_bytes([px[0], px[1], px[2], px[3]])
}

/// Premultiplied channels 0–255 packed into a pixel.
#[inline(always)]
pub(crate) fn pack(c: [u16; 4]) -> u32 {
    u32::from_le_bytes(c.map(|v| v as u8))
}

/// Bytes 0 and 2 of a packed pixel, each in its own 16-bit half.
const LOW: u32 = 0x00ff_00ff;

/// [`over`] on a packed pixel: the four channels two at a time, each in a 16-bit half of a
/// `u32` (`d · inv + 255` is at most 65 280, so nothing carries into the other half), and
/// each result cut to its low byte as `over`'s cast does — the same bytes.
#[inline(always)]
pub(crate) fn over_px(dst: u32, src: u32) -> u32 {
    let inv = 255 - (src >> 24);
    let half = |d: u32, s: u32| ((((d * inv + LOW) >> 8) & LOW) + s) & LOW;
    half(dst & LOW, src & LOW) | half((dst >> 8) & LOW, (src >> 8) & LOW) << 8
}

/// A packed premultiplied colour scaled by the coverage byte `k` (0–255), each channel
/// `(s · k + 255) >> 8` as tiny-skia's low-precision pipeline scales it.
#[inline(always)]
pub(crate) fn scale_px(src: u32, k: u32) -> u32 {
    let half = |s: u32| ((s * k + LOW) >> 8) & LOW;
    half(src & LOW) | half((src >> 8) & LOW) << 8
}

/// Source-over of the premultiplied packed `src` scaled by the coverage `cov` (0–1) onto
/// the pixel `px`: untouched at coverage 0 or less, plain [`over_px`] at 1 or more, else
/// the source scaled by the coverage rounded to a byte ([`scale_px`]).
#[inline(always)]
pub(crate) fn over_cov(px: &mut [u8], src: u32, cov: f32) {
    let dst = load_px(px);
    if cov >= 1.0 {
        px.copy_from_slice(&over_px(dst, src).to_le_bytes());
    } else if cov > 0.0 {
        let c = (cov * 255.0 + 0.5) as u32;
        px.copy_from_slice(&over_px(dst, scale_px(src, c)).to_le_bytes());
    }
}

/// `v` (0–255) rounded to the nearest integer (halves to even) with float operations
/// only, which the compiler vectorises where a float-to-integer (saturating) cast does
/// not: adding 2²³ rounds a float in 0 ≤ v < 2²³ to an integer, whose low mantissa bits
/// are then the integer itself. Clamps to 0–255 first.
#[inline(always)]
pub(crate) fn round_byte(v: f32) -> u16 {
    const MAGIC: f32 = 8_388_608.0;
    ((v.clamp(0.0, 255.0) + MAGIC).to_bits() & 0xff) as u16
}

/// A coverage or weight 0–1 as 0–255 (rounded to nearest, halves to even). Callers pass
/// values already clamped to 0–1 (the fields clamp them), so unlike [`round_byte`] it
/// does not clamp again; the mask keeps any value in a byte regardless.
#[inline(always)]
pub(crate) fn unit_byte(c: f32) -> u16 {
    const MAGIC: f32 = 8_388_608.0;
    ((c * 255.0 + MAGIC).to_bits() & 0xff) as u16
}

/// `dst` moved towards `src` by `c`/255, rounded to nearest: `(x + 128) / 255` by the
/// exact shift identity for 0 ≤ x ≤ 255², so in `u16` lanes. The reference for
/// [`mix_px`].
#[cfg(test)]
fn mix(dst: u8, src: u16, c: u16) -> u8 {
    let x = u16::from(dst) * (255 - c) + src * c + 128;
    ((x + (x >> 8)) >> 8) as u8
}

/// `mix` (the per-channel reference in the tests) on the four channels of a packed pixel
/// at once, two per `u32` in 16-bit halves (`c` is 0–255): each half's
/// `dst · (255 − c) + src · c + 128` is at most 255² + 128 and its `x + (x >> 8)` at most
/// 65 407, so nothing carries into the other half and every channel gets exactly `mix`'s
/// byte.
#[inline(always)]
pub(crate) fn mix_px(dst: u32, src: u32, c: u32) -> u32 {
    let half = |d: u32, s: u32| {
        let x = d * (255 - c) + s * c + 0x0080_0080;
        ((x + ((x >> 8) & LOW)) >> 8) & LOW
    };
    half(dst & LOW, src & LOW) | half((dst >> 8) & LOW, (src >> 8) & LOW) << 8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_over_and_scale_are_the_channel_arithmetic() {
        // Premultiplied sources (each channel at most the alpha) over every destination
        // byte, the channels in all four places.
        for a in 0..=255u16 {
            for v in (0..=a).step_by(7).chain([a]) {
                let src = [v, a - v / 2, v / 3, a];
                for d in 0..=255u8 {
                    let dst = [d, 255 - d, d / 2, d ^ 0x55];
                    let mut want = dst;
                    over(&mut want, src);
                    let got = over_px(u32::from_le_bytes(dst), pack(src)).to_le_bytes();
                    assert_eq!(got, want, "src {src:?} dst {dst:?}");
                }
                for k in 0..=255u16 {
                    let want = src.map(|s| ((s * k + 255) >> 8) as u8);
                    let got = scale_px(pack(src), u32::from(k)).to_le_bytes();
                    assert_eq!(got, want, "src {src:?} k {k}");
                }
            }
        }
    }

    #[test]
    fn packed_blend_is_the_channel_blend_on_every_channel() {
        for c in 0..=255u16 {
            for d in 0..=255u8 {
                for s in (0..=255u16).step_by(3) {
                    let want = mix(d, s, c);
                    // The same channel in each of the four places, the others varied.
                    let dst = u32::from_le_bytes([d, 255 - d, d / 2, 255]);
                    let src = u32::from_le_bytes([s as u8, 255 - s as u8, (s / 3) as u8, 255]);
                    let got = mix_px(dst, src, u32::from(c)).to_le_bytes();
                    assert_eq!(got[0], want, "d {d} s {s} c {c}");
                    assert_eq!(got[1], mix(255 - d, 255 - s, c));
                    assert_eq!(got[2], mix(d / 2, s / 3, c));
                    assert_eq!(got[3], 255);
                }
            }
        }
    }

    #[test]
    fn byte_rounding_is_round_half_to_even() {
        // Every value on a 1/8 grid over the byte range and a little beyond.
        for i in -80..=(255 * 8 + 80) {
            let v = i as f32 / 8.0;
            let want = v.clamp(0.0, 255.0).round_ties_even() as u16;
            assert_eq!(round_byte(v), want, "{v}");
        }
        assert_eq!(round_byte(f32::INFINITY), 255);
        assert_eq!(round_byte(f32::NEG_INFINITY), 0);
        for i in 0..=1024 {
            let c = i as f32 / 1024.0;
            let want = (c * 255.0).round_ties_even() as u16;
            assert_eq!(unit_byte(c), want, "{c}");
        }
    }

    #[test]
    fn coverage_blend_is_the_channel_over_of_the_scaled_source() {
        // The per-channel arithmetic of `fill::rect_aa`'s blend: the premultiplied source
        // scaled by the coverage byte, then `over`.
        for a in (0..=255u16).step_by(5) {
            let src = [a / 3, a / 2, a, a];
            for d in (0..=255u8).step_by(3) {
                let dst = [d, 255 - d, d / 2, 255];
                for i in -4..=260 {
                    let cov = i as f32 / 255.0;
                    let mut want = dst;
                    if cov >= 1.0 {
                        over(&mut want, src);
                    } else if cov > 0.0 {
                        let k = (cov * 255.0 + 0.5) as u16;
                        over(&mut want, src.map(|s| (s * k + 255) >> 8));
                    }
                    let mut got = dst;
                    over_cov(&mut got, pack(src), cov);
                    assert_eq!(got, want, "src {src:?} dst {dst:?} coverage {cov}");
                }
            }
        }
    }
}
