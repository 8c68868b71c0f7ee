//! Exporters: motion to interchange formats.
pub mod bvh;
