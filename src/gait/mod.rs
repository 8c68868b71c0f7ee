//! The walk: high-level locomotion from a few parameters (paper §4.2).
pub mod params;
