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
    /// The ground's height profile along the path (flat: the plane y = 0).
    pub terrain: &'a crate::terrain::Terrain,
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

/// Grid samples per octave of age in a thinned trail (see [`trail_grid`]).
pub const TRAIL_OCTAVE: i64 = 4096;

/// The grid indices `k` in `[from, now]` that a trail drawn at grid index `now` (the
/// frame's time over the grid spacing, rounded down) passes through, oldest first.
///
/// The rule depends on the absolute grid and `now` only, never on the frames a clip was
/// made for, so shards of a render draw what one render draws. A sample `d = now − k`
/// steps old is kept when `k` is a multiple of `2^L`, where `L = 0` for `d < 2R` and
/// `L = ⌊log₂(d / R)⌋` beyond (`R` = [`TRAIL_OCTAVE`]): the last `2R` samples are all
/// kept (over two minutes at the 60 Hz grid, which no shipped scene reaches, so their
/// trails are untouched), and each octave of age further back keeps `R` evenly spaced
/// samples. A trail of an hour's walk is then about a dozen octaves of `R` points, not a
/// million, and the points it drops lie at least `R` samples behind each point kept
/// closer to now, where an hour's trail spans kilometres of ground.
pub fn trail_grid(now: i64, from: i64) -> impl Iterator<Item = i64> {
    let level = move |k: i64| -> u32 {
        let q = now.saturating_sub(k) / TRAIL_OCTAVE;
        if q < 2 {
            0
        } else {
            63 - q.leading_zeros()
        }
    };
    let mut k = from;
    std::iter::from_fn(move || loop {
        if k > now {
            return None;
        }
        let step = 1i64 << level(k).min(62);
        let r = k.rem_euclid(step);
        if r == 0 {
            let out = k;
            k += 1;
            return Some(out);
        }
        // The next multiple of the step, or the first sample of the next finer octave
        // if that comes first (its samples are kept at a finer step).
        let finer = now.saturating_sub(TRAIL_OCTAVE.saturating_mul(step)) + 1;
        k = (k + (step - r)).min(finer.max(k + 1));
    })
}

/// The samples a trail of the whole walk (`trail="all"`) is drawn through, for the frames
/// of a clip: the ankles and the pelvis at the grid indices [`trail_grid`] keeps for the
/// clip's first frame, then every index up to its last frame's (a later frame keeps a
/// subset of these: its octaves are coarser at every age).
#[derive(Debug, Clone, Default)]
pub struct TrailPath {
    /// Grid spacing, s (the same grid as [`Samples`]).
    dt: f64,
    /// Grid indices of the samples, ascending.
    keys: Vec<i64>,
    /// Left ankle, right ankle and pelvis centres at each key, world, m.
    points: Vec<[DVec3; 3]>,
}

impl TrailPath {
    /// The path from time 0 for frames whose times lie in `[t_a, t_b]`, on the grid of
    /// spacing `dt`; `at(t)` gives the left ankle, right ankle and pelvis at time `t`.
    pub fn new(dt: f64, (t_a, t_b): (f64, f64), mut at: impl FnMut(f64) -> [DVec3; 3]) -> Self {
        let mut path = TrailPath {
            dt,
            ..TrailPath::default()
        };
        let (Some(a), Some(b)) = (path.now(t_a), path.now(t_b)) else {
            return path;
        };
        for k in trail_grid(a, 0).chain((a + 1).max(0)..=b) {
            path.keys.push(k);
            path.points.push(at(k as f64 * dt));
        }
        path
    }

    /// Grid index of time `t`, rounded down (`None` off the grid's range).
    fn now(&self, t: f64) -> Option<i64> {
        let k = (t / self.dt).floor();
        (self.dt > 0.0 && k.is_finite() && k.abs() < 1e15).then_some(k as i64)
    }

    /// Whether the path has no samples.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Calls `visit` with the samples a trail drawn at time `t` passes through, oldest
    /// first (those of [`trail_grid`] from time 0 that the path holds).
    pub fn drawn(&self, t: f64, mut visit: impl FnMut(&[DVec3; 3])) {
        let Some(now) = self.now(t) else {
            return;
        };
        let mut at = 0;
        for k in trail_grid(now, 0) {
            at += self.keys[at..].partition_point(|&x| x < k);
            match self.keys.get(at) {
                Some(&x) if x == k => visit(&self.points[at]),
                Some(_) => {}
                None => return,
            }
        }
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
    /// The samples of a trail of the whole walk; empty unless the scene asks for one.
    pub path: TrailPath,
    /// Footprints in heel-strike order.
    pub footprints: Vec<Footprint>,
    /// The curve HUD's values (left, right) at the sample times, and its axis.
    pub hud: HudCurves,
    /// The walk's route as a ground polyline (world, m), drawn by the top view; empty
    /// otherwise.
    pub route: Vec<DVec3>,
}

/// The HUD's curves, computed once per clip.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HudCurves {
    /// Position in the clip's [`Samples`] of the first value: the values cover only the
    /// samples the HUD's window reaches in the clip's frames.
    pub first: usize,
    /// Value of the left and right leg at each sample time from `first` on (m/s or
    /// degrees).
    pub values: Vec<[f64; 2]>,
    /// Top of the value axis (the bottom is 0), in the values' unit.
    pub axis_max: f64,
    /// Spacing of the axis's grid lines, in the values' unit.
    pub grid_step: f64,
}

impl HudCurves {
    /// The values at sample position `k` of the clip's [`Samples`], if computed.
    pub fn at(&self, k: usize) -> Option<[f64; 2]> {
        self.values.get(k.checked_sub(self.first)?).copied()
    }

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

    /// The rule of [`trail_grid`], one index at a time.
    fn kept(now: i64, k: i64) -> bool {
        let d = now - k;
        let level = if d < 2 * TRAIL_OCTAVE {
            0
        } else {
            (d / TRAIL_OCTAVE).ilog2()
        };
        k.rem_euclid(1 << level) == 0
    }

    #[test]
    fn a_trail_keeps_its_last_two_octaves_whole_and_thins_older_octaves() {
        let r = TRAIL_OCTAVE;
        // Short trails are untouched.
        for now in [0, 1, 5, 2 * r - 1] {
            assert!(trail_grid(now, 0).eq(0..=now), "{now}");
        }
        assert_eq!(trail_grid(-1, 0).count(), 0, "before the start: nothing");
        // Longer ones follow the rule exactly, whatever `now` and `from`.
        for (now, from) in [
            (2 * r, 0),
            (2 * r + 1, 0),
            (5 * r + 3, 0),
            (9 * r + 4095, 7),
            (33 * r + 1, -3 * r - 5),
            (40 * r - 17, 11 * r + 1),
        ] {
            let want: Vec<i64> = (from..=now).filter(|&k| kept(now, k)).collect();
            let got: Vec<i64> = trail_grid(now, from).collect();
            assert_eq!(got, want, "now {now} from {from}");
        }
        // An hour at 1 kHz: a dozen octaves of R points, not 3.6 million.
        let now = 3_600_000;
        let n = trail_grid(now, 0).count() as i64;
        assert!(n <= r * 12 && n > 2 * r, "{n} points");
        assert!(trail_grid(now, 0)
            .skip(1)
            .zip(trail_grid(now, 0))
            .all(|(b, a)| b > a));
        assert!(trail_grid(now, 0).any(|k| k == 0), "the trail starts at 0");
    }

    #[test]
    fn a_later_frame_keeps_a_subset_of_an_earlier_frames_trail() {
        // What a clip samples for its first frame holds what its later frames draw.
        let r = TRAIL_OCTAVE;
        for (a, b) in [
            (3 * r, 3 * r + 1),
            (5 * r + 7, 9 * r),
            (20 * r + 3, 20 * r + 5000),
        ] {
            let first: std::collections::HashSet<i64> = trail_grid(a, 0).collect();
            for k in trail_grid(b, 0).filter(|&k| k <= a) {
                assert!(first.contains(&k), "{k}: drawn at {b}, not kept at {a}");
            }
        }
        // And a path made for a range of frames gives each what the rule says.
        let dt = 0.5;
        let at = |t: f64| [DVec3::splat(t), DVec3::ZERO, DVec3::ONE];
        let (a, b) = (9 * r, 9 * r + 300);
        let path = TrailPath::new(dt, (a as f64 * dt, b as f64 * dt), at);
        for now in [a, a + 1, a + 77, b] {
            let mut got = Vec::new();
            path.drawn(now as f64 * dt + 0.25, |p| got.push(p[0].x / dt));
            let want: Vec<f64> = trail_grid(now, 0).map(|k| k as f64).collect();
            assert_eq!(got, want, "{now}");
        }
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
