//! Motion export: joint positions as CSV and the animation as BVH.
pub mod bvh;
pub mod csv;
