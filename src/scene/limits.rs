//! The limits a scene must stay within, checked at load before any work.

/// Most frames one scene may have.
pub const MAX_FRAMES: usize = 1_000_000;
/// Largest image side, pixels.
pub const MAX_SIDE: u32 = 8192;
/// Largest image area, pixels.
pub const MAX_PIXELS: u64 = 8192 * 4608;
/// Frame-rate range, frames per second.
pub const FPS_RANGE: (f64, f64) = (1.0, 1000.0);
/// Longest scene, seconds.
pub const MAX_DURATION: f64 = 3600.0;
/// Largest world coordinate a scene may give (camera target and position), metres: a
/// walk of the longest scene at the highest speed covers 18 km.
pub const MAX_COORD: f64 = 100_000.0;
