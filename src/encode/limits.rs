//! Limits every sink shares.

/// Largest width or height accepted by any sink, in pixels.
pub const MAX_DIMENSION: u32 = 16_384;
