//! What the renderer draws from: one frame's [`FrameInput`], and the [`ClipData`] computed
//! once per clip before its frames (trajectory samples, footprints, the HUD's curves).
//!
//! Everything per clip is computed once; a frame only reads it, so rendering stays a pure
//! function of the frame. These types depend on nothing else in [`crate::render`].

use glam::DVec3;

use crate::camera::Camera;
use crate::scene::{ImageSpec, LookSpec, OverlaySpec};
use crate::skeleton::{Leg, Side, Skeleton, WorldPose};

/// Everything one frame is drawn from. All borrowed; the renderer keeps no per-clip state.
#[derive(Clone, Copy)]
pub struct FrameInput<'a> {
    /// Frame index (for the label).
    pub index: usize,
    /// Time, s (`index / fps`).
    pub t: f64,
    /// Image settings.
    pub image: &'a ImageSpec,
    /// Figure and ground look.
    pub look: &'a LookSpec,
    /// Overlays.
    pub overlay: &'a OverlaySpec,
    /// The camera for this frame.
    pub camera: &'a Camera,
    /// The figure.
    pub skeleton: &'a Skeleton,
    /// The posed figure, world space.
    pub world: &'a WorldPose,
    /// Per-clip data (trajectories, footprints).
    pub clip: &'a ClipData,
}

/// Trajectory and contact samples on the absolute time grid `k · dt`, for the indices
/// `k = first, first + 1, …`. Everything is indexed on that grid, never from the first
/// sample's time, so a frame reads the same samples whichever range of frames they were
/// made for (shards of a render are the frames of one render).
#[derive(Debug, Clone, Default)]
pub struct Samples {
    /// Grid index of sample 0: its time is `first · dt`.
    pub first: i64,
    /// Sample spacing, s.
    pub dt: f64,
    /// Left ankle centre, world, m.
    pub left: Vec<DVec3>,
    /// Right ankle centre, world, m.
    pub right: Vec<DVec3>,
    /// Pelvis (HumanoidRoot) centre, world, m.
    pub pelvis: Vec<DVec3>,
    /// Whether each foot (left, right) is on the ground.
    pub stance: Vec<[bool; 2]>,
}

impl Samples {
    /// Index range of the samples with times in `[a, b]`, clamped to what exists.
    pub fn range(&self, a: f64, b: f64) -> std::ops::Range<usize> {
        let n = self.pelvis.len();
        if n == 0 || self.dt <= 0.0 || !(a.is_finite() && b.is_finite()) {
            return 0..0;
        }
        // Grid indices first (the same for every range the samples were made for), then
        // positions in the arrays.
        let to_pos = |k: f64| (k - self.first as f64).clamp(0.0, n as f64) as usize;
        let i = to_pos((a / self.dt).ceil());
        let j = to_pos((b / self.dt).floor() + 1.0);
        i..j.max(i)
    }

    /// Time of sample `k`, s.
    pub fn time(&self, k: usize) -> f64 {
        (self.first + k as i64) as f64 * self.dt
    }
}

/// One planted foot, on the ground plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Heel strike, s: the print appears then.
    pub t: f64,
    /// Which foot.
    pub side: Side,
    /// Heel contact point, world, m (y = 0).
    pub heel: DVec3,
    /// Toe tip, world, m (y = 0).
    pub toe: DVec3,
}

/// What the renderer needs about a whole clip, computed once before its frames.
#[derive(Debug, Clone, Default)]
pub struct ClipData {
    /// Leg indices of each side (left, right), when the figure has legs.
    pub legs: [Option<Leg>; 2],
    /// Distance between the hip centres at rest, m (for far-side shading).
    pub hip_width: f64,
    /// Trajectory and contact samples; empty when the figure does not walk.
    pub samples: Samples,
    /// Footprints in heel-strike order.
    pub footprints: Vec<Footprint>,
    /// The curve HUD's values (left, right) at the sample times, and its axis.
    pub hud: HudCurves,
}

/// The HUD's curves, computed once per clip.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HudCurves {
    /// Value of the left and right leg at each sample time (m/s or degrees).
    pub values: Vec<[f64; 2]>,
    /// Top of the value axis (the bottom is 0), in the values' unit.
    pub axis_max: f64,
    /// Spacing of the axis's grid lines, in the values' unit.
    pub grid_step: f64,
}

impl HudCurves {
    /// A value axis from 0 that holds `peak` with a little headroom, on a 1–2–5 grid of
    /// about four lines.
    pub fn axis_for(peak: f64) -> (f64, f64) {
        let peak = if peak.is_finite() && peak > 0.0 {
            peak * 1.08
        } else {
            1.0
        };
        let raw = peak / 4.0;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|&s| s >= raw)
            .unwrap_or(10.0 * mag);
        ((peak / step).ceil() * step, step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_ranges_hold_the_times_in_the_interval() {
        let s = Samples {
            first: 2,
            dt: 0.25,
            pelvis: vec![DVec3::ZERO; 9], // times 0.5, 0.75, …, 2.5
            ..Samples::default()
        };
        assert_eq!(s.time(0), 0.5);
        assert_eq!(s.time(4), 1.5);
        assert_eq!(
            s.range(1.0, 1.5),
            2..5,
            "both ends on the grid are included"
        );
        assert_eq!(s.range(0.9, 1.6), 2..5, "ends between samples");
        assert_eq!(s.range(1.1, 1.1), 3..3, "no sample at 1.1");
        assert_eq!(s.range(1.25, 1.25), 3..4, "exactly one sample");
        assert_eq!(s.range(-5.0, 0.6), 0..1, "clamped at the first sample");
        assert_eq!(s.range(2.0, 9.0), 6..9, "clamped at the last sample");
        assert_eq!(s.range(3.0, 4.0), 9..9, "after the samples: empty");
        assert_eq!(s.range(-3.0, -2.0), 0..0, "before the samples: empty");
        assert_eq!(s.range(2.0, 1.0), 6..6, "reversed: empty");
        let empty = Samples::default();
        assert_eq!(empty.range(0.0, 10.0), 0..0, "no samples, no spacing");
    }

    #[test]
    fn axes_hold_the_peak_on_a_round_grid() {
        for (peak, max, step) in [
            (2.3, 3.0, 1.0),
            (1.0, 1.5, 0.5),
            (63.0, 80.0, 20.0),
            (0.0, 1.0, 0.5),
            (f64::NAN, 1.0, 0.5),
        ] {
            let (m, s) = HudCurves::axis_for(peak);
            assert!(
                (m - max).abs() < 1e-9 && (s - step).abs() < 1e-9,
                "{peak}: {m} {s}"
            );
        }
    }
}
