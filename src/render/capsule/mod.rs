//! Shaded capsules rasterised directly from their distance field.
//!
//! A limb is the set of points within `r(h)` of the segment a–b (the radius varies linearly
//! from `ra` to `rb`, so perspective tapers limbs). For each pixel centre in the capsule's
//! bounding box: the distance to the segment gives the coverage (a one-pixel anti-aliasing
//! ramp across the edge) and the offset from the bone axis towards the light gives the
//! shade — a gradient across the limb that also wraps the round ends. This does in one pass
//! what a tiny-skia gradient fill does in several pipeline stages, about 4× faster for the
//! figure (the limbs were the largest share of the frame), and the shading is exact for
//! tapered capsules.
//!
//! Plain `f32` arithmetic in a fixed order (no fused multiply-add), so pixels are the same
//! on every machine and thread count.
//!
//! The module has three parts, each depending only on the ones before it:
//!
//! * [`geometry`]: where image rows cross a capsule — the [`Stadium`](geometry::Stadium)
//!   of a segment grown by a reach, and a capsule's [`RowSpan`](geometry::RowSpan)s;
//! * [`paint`]: the shaded fill of a capsule prepared for one band, row by row, and the
//!   anti-aliased [`polyline`] (trails and HUD curves) from the same distance field;
//! * [`plan`]: the occlusion plan ([`CapsulePlan`]) that paints each capsule pixel of a
//!   band only when no later capsule's core covers it.
//!
//! The packed-pixel blends are [`super::pixel`]'s; everything paints into a
//! [`Band`](super::band::Band).

pub(crate) mod geometry;
pub(crate) mod paint;
pub(crate) mod plan;

pub(crate) use self::paint::{polyline, LineScratch, Shade};
pub(crate) use self::plan::CapsulePlan;
