//! The figures' sizes, sampling and file names.

/// Width of every figure, pixels.
pub const WIDTH: u32 = 800;
/// Height of every figure, pixels.
pub const HEIGHT: u32 = 500;
/// Sampling rate of the ankle curves, Hz.
pub const SAMPLE_RATE: f64 = 240.0;
/// Gait cycles shown by the ankle figures.
pub const CYCLES: f64 = 2.0;
/// The files `strider plot` writes, in order.
pub const FILES: [&str; 11] = [
    "ankle_velocity.png",
    "ankle_distance.png",
    "knee.png",
    "hip.png",
    "trunk.png",
    "shoulder.png",
    "elbow.png",
    "ankle.png",
    "foot_pitch.png",
    "pelvis_obliquity.png",
    "pelvis_rotation.png",
];
