//! Rasterisation stage (tiny-skia).

pub mod text;
