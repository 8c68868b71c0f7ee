//! The normative gait curves shipped with strider.

/// Normative curves shipped with strider (see `assets/gait/SOURCES.md`).
pub const NORMATIVE_CSV: &str = include_str!("../../assets/gait/normative.csv");
