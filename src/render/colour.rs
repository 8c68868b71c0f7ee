//! Colours: the scene's sRGB colours as the tiny-skia colours the display list paints
//! with — scaled by a shade, tinted towards white, given an alpha — and the smooth ramp the
//! fades and shading follow. Depends on nothing else in [`crate::render`].

use tiny_skia::{Color, ColorU8};

use crate::scene::Rgba;

/// An opaque or translucent tiny-skia colour from an sRGB colour scaled by `shade`.
pub(crate) fn color(c: Rgba, shade: f32) -> Color {
    let s = |v: u8| (f32::from(v) / 255.0 * shade).clamp(0.0, 1.0);
    Color::from_rgba(s(c.r), s(c.g), s(c.b), f32::from(c.a) / 255.0).unwrap_or(Color::BLACK)
}

/// `c` moved towards white by `k` (0–1), alpha `alpha`.
pub(crate) fn tint(c: Rgba, k: f32, alpha: f32) -> Color {
    let s = |v: u8| {
        let v = f32::from(v) / 255.0;
        (v + (1.0 - v) * k).clamp(0.0, 1.0)
    };
    Color::from_rgba(s(c.r), s(c.g), s(c.b), alpha.clamp(0.0, 1.0)).unwrap_or(Color::BLACK)
}

/// `c` scaled by `shade` with alpha `alpha`.
pub(crate) fn shaded(c: Rgba, shade: f32, alpha: f32) -> Color {
    let s = |v: u8| (f32::from(v) / 255.0 * shade).clamp(0.0, 1.0);
    Color::from_rgba(s(c.r), s(c.g), s(c.b), alpha.clamp(0.0, 1.0)).unwrap_or(Color::BLACK)
}

/// The smooth ramp 3x² − 2x³ of `x` clamped to 0–1: the fades (grid lines towards the rim
/// of the ground, a lifting foot's shadow) and the far-side shading follow it.
pub(crate) fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// `c` scaled by `shade` then moved towards white by `k`.
pub(crate) fn tint_shaded(c: Rgba, shade: f32, k: f32) -> Color {
    let s = |v: u8| {
        let v = (f32::from(v) / 255.0 * shade).clamp(0.0, 1.0);
        (v + (1.0 - v) * k).clamp(0.0, 1.0)
    };
    Color::from_rgba(s(c.r), s(c.g), s(c.b), 1.0).unwrap_or(Color::BLACK)
}

/// The sRGB colour `c` as a tiny-skia 8-bit colour, unchanged (the text colour).
pub(crate) fn rgba_u8(c: Rgba) -> ColorU8 {
    ColorU8::from_rgba(c.r, c.g, c.b, c.a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A colour's channels as bytes, rounded.
    fn bytes(c: Color) -> [u8; 4] {
        [c.red(), c.green(), c.blue(), c.alpha()].map(|v| (v * 255.0).round() as u8)
    }

    #[test]
    fn colours_are_shaded_tinted_and_given_their_alpha() {
        let c = Rgba {
            r: 200,
            g: 100,
            b: 0,
            a: 128,
        };
        assert_eq!(bytes(color(c, 1.0)), [200, 100, 0, 128]);
        assert_eq!(bytes(color(c, 0.5)), [100, 50, 0, 128]);
        assert_eq!(bytes(color(c, 2.0)), [255, 200, 0, 128], "clamped");
        assert_eq!(bytes(shaded(c, 0.5, 0.25)), [100, 50, 0, 64]);
        assert_eq!(
            bytes(shaded(c, 1.0, 3.0)),
            [200, 100, 0, 255],
            "alpha clamped"
        );
        assert_eq!(bytes(tint(c, 0.0, 1.0)), [200, 100, 0, 255]);
        assert_eq!(bytes(tint(c, 1.0, 0.25)), [255, 255, 255, 64]);
        assert_eq!(bytes(tint(c, 0.2, 1.0)), [211, 131, 51, 255]);
        // Shaded first, then tinted; always opaque.
        assert_eq!(bytes(tint_shaded(c, 0.5, 0.2)), [131, 91, 51, 255]);
        assert_eq!(bytes(tint_shaded(c, 1.0, 0.0)), [200, 100, 0, 255]);
        let u = rgba_u8(c);
        assert_eq!(
            [u.red(), u.green(), u.blue(), u.alpha()],
            [200, 100, 0, 128]
        );
    }

    #[test]
    fn smoothstep_is_a_clamped_smooth_ramp() {
        assert_eq!(smoothstep(-1.0), 0.0);
        assert_eq!(smoothstep(0.0), 0.0);
        assert_eq!(smoothstep(0.5), 0.5);
        assert_eq!(smoothstep(1.0), 1.0);
        assert_eq!(smoothstep(7.0), 1.0);
        let mut prev = 0.0;
        for i in 1..=100 {
            let v = smoothstep(f64::from(i) / 100.0);
            assert!(v > prev, "rises");
            prev = v;
        }
        assert!((smoothstep(0.25) - 0.156_25).abs() < 1e-12);
    }
}
