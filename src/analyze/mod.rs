//! Gait analysis of a scene's motion, measured on the posed figure frame by frame (not
//! read back from the plan), the way a motion-capture lab would measure a walker.
//!
//! Contact is detected from the feet's heel, ball and toe points: a foot is on the ground
//! while one of them is within [`CONTACT_HEIGHT`] of it. Events are located between frames
//! by linear interpolation of the lowest point's height.

mod json;
pub mod legs;
mod norms;
pub mod route;
pub mod stretch;
pub mod terrain;
pub mod turn;
pub mod upper;

use std::fmt::Write as _;

use glam::DVec3;

use crate::motion::Animator;
use crate::pipeline::Cancel;
use crate::scene::Scene;
use crate::skeleton::{Pose, Side, Skeleton, WorldPose};

/// A foot point this close to the ground (m) counts as touching it.
pub const CONTACT_HEIGHT: f64 = 0.0005;

/// Halvings of the sample interval that locate a heel strike or a lift-off (12: within
/// 8 µs at 30 fps).
const EVENT_BISECTIONS: usize = 12;

use json::{json_list, json_opt};
pub use norms::NORMATIVE_CSV;

/// One normative curve sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormSample {
    /// Percent of the gait cycle from heel strike.
    pub pct: f64,
    /// Hip flexion mean, degrees.
    pub hip: f64,
    /// Hip flexion SD, degrees.
    pub hip_sd: f64,
    /// Knee flexion mean, degrees.
    pub knee: f64,
    /// Knee flexion SD, degrees.
    pub knee_sd: f64,
}

/// The normative hip and knee curves (51 samples, 0–100 % every 2 %).
pub fn normative() -> Vec<NormSample> {
    NORMATIVE_CSV
        .lines()
        .skip(1)
        .filter_map(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|x| x.trim().parse().ok()).collect();
            (v.len() >= 5).then(|| NormSample {
                pct: v[0],
                hip: v[1],
                hip_sd: v[2],
                knee: v[3],
                knee_sd: v[4],
            })
        })
        .collect()
}

/// Per-foot measurements.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FootReport {
    /// Heel-strike times, s.
    pub heel_strikes: Vec<f64>,
    /// Largest horizontal travel of a planted point during one stance, mm.
    pub max_slide_mm: f64,
    /// Mean stance duration as a percentage of the cycle.
    pub stance_pct: f64,
    /// Highest toe point during swing minus its height at rest on the ground, m; `None`
    /// when the clip holds no whole swing of this foot (a figure standing still).
    pub toe_rise: Option<f64>,
    /// Lowest point of the foot in the middle half of the swing, m above the ground;
    /// `None` without a whole swing.
    pub min_swing_clearance: Option<f64>,
}

/// Everything `strider analyze` reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GaitReport {
    /// Frames analysed.
    pub frames: usize,
    /// Steps per minute, measured from heel strikes.
    pub cadence: f64,
    /// Mean step length, m.
    pub step_length: f64,
    /// Mean forward speed of the pelvis, m/s.
    pub speed: f64,
    /// Stance, percent of the cycle (mean of both feet).
    pub stance_pct: f64,
    /// Double support (both periods), percent of the cycle.
    pub double_support_pct: f64,
    /// Mean duration of one double-support period, s.
    pub double_support_s: f64,
    /// Per-foot results, left then right.
    pub feet: [FootReport; 2],
    /// Lowest foot point over the clip vs the ground, mm (negative = below).
    pub lowest_foot_mm: f64,
    /// Pelvis vertical excursion (max − min), cm.
    pub pelvis_vertical_cm: f64,
    /// Pelvis lateral excursion (max − min), cm.
    pub pelvis_lateral_cm: f64,
    /// Left knee flexion over the normalised cycle (51 samples, 0–100 %), degrees.
    pub knee_curve: Vec<f64>,
    /// Left hip flexion over the normalised cycle, degrees.
    pub hip_curve: Vec<f64>,
    /// Knee flexion peak in early stance (0–30 %), degrees.
    pub knee_stance_peak: f64,
    /// Knee flexion peak in swing, degrees, and where (percent of cycle).
    pub knee_swing_peak: (f64, f64),
    /// Hip flexion range, degrees.
    pub hip_range: f64,
    /// RMS difference from the normative knee mean with the mean offset removed, and the
    /// offset, degrees.
    pub knee_rms: (f64, f64),
    /// The same for the hip.
    pub hip_rms: (f64, f64),
    /// Largest frame-to-frame change of any joint's velocity, m/s, and the joint.
    pub max_velocity_jump: (f64, String),
    /// Each joint's largest frame-to-frame velocity change over the clip, m/s, in the
    /// skeleton's joint order (the largest of all can hide a joint's own: compare walks
    /// joint by joint).
    pub velocity_jumps: Vec<(String, f64)>,
    /// Smallest and largest per-frame velocity jump ratios are not reported; this is the
    /// median velocity jump over joints and frames, m/s, for scale.
    pub typical_velocity_jump: f64,
    /// The stretch of steady walking the cycle measures come from, s (the scene minus a
    /// cycle at each end, and minus a start from standing and a stop).
    pub steady_span: (f64, f64),
    /// How long the figure stands still at the beginning, s: every joint within 0.1 mm of
    /// where it is in the first sample (0 for a walk under way from frame 0).
    pub still_at_start: f64,
    /// How long the figure stands still at the end, s (within 0.1 mm of the last sample).
    pub still_at_end: f64,
    /// Upper-body measures (trunk, neck and head, arms), see [`upper`].
    pub upper: upper::UpperReport,
    /// Leg and pelvis measures (geometric angles, shapes against the norms).
    pub legs: legs::LegsReport,
    /// Per-step measures along the walk's route (empty without one), see [`route`].
    pub route_steps: Vec<route::RouteStep>,
    /// Each steady stretch of a walk with speed changes, measured (empty at one speed).
    pub stretches: Vec<stretch::StretchReport>,
    /// Each turn on the spot, measured (empty without any), see [`turn`].
    pub turns: Vec<turn::TurnReport>,
    /// Each step on ramps and stairs, measured (empty on flat ground), see [`terrain`].
    pub terrain_steps: Vec<terrain::TerrainStep>,
}

/// A joint this close (m) to where it was counts as still.
const STILL: f64 = 1e-4;

/// Errors of the analysis.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// The scene has no walk to analyse.
    #[error("the scene has no <walk>: nothing to analyse")]
    NoWalk,
    /// Too short to measure a cycle.
    #[error(
        "the scene is too short to measure: it needs at least two full gait cycles ({0:.2} s)"
    )]
    TooShort(f64),
    /// Cancelled (SIGINT/SIGTERM) before the analysis finished.
    #[error("interrupted")]
    Interrupted,
}

fn foot_points(sk: &Skeleton, world: &WorldPose, side: Side) -> Option<[DVec3; 3]> {
    let leg = sk.leg(side)?;
    let heel = sk.site_world(leg.heel, world);
    let toe = sk.site_world(leg.toe, world);
    let ball = world.pos[leg.ankle] + world.rot[leg.ankle] * (leg.ball - sk.rest()[leg.ankle]);
    Some([heel, ball, toe])
}

/// Geometric angle between two segment vectors, degrees (0 = straight).
fn flexion(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let u = (b - a).normalize_or_zero();
    let v = (c - b).normalize_or_zero();
    u.dot(v).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Analyses the scene's walk, sampling it at `samples_per_frame` × the scene's frame rate.
pub fn analyze(scene: &Scene, samples_per_frame: usize) -> Result<GaitReport, AnalyzeError> {
    let animator = Animator::build(scene, &Cancel::current()).map_err(|_| AnalyzeError::NoWalk)?;
    analyze_with(scene, &animator, samples_per_frame)
}

/// As [`analyze`], with the scene's motion already built. Both stop (an error) once the
/// thread's current flag ([`Cancel::current`]) is set.
pub fn analyze_with(
    scene: &Scene,
    animator: &Animator,
    samples_per_frame: usize,
) -> Result<GaitReport, AnalyzeError> {
    analyze_cancellable(scene, animator, samples_per_frame, &Cancel::current())
}

/// Velocity jumps kept one by one for their median up to this many; beyond, the median is
/// found from histograms of their bits ([`Median`]).
const EXACT_MEDIAN: usize = 1 << 22;

/// The median of a stream of values in bounded memory: exact (every value kept) up to
/// [`EXACT_MEDIAN`] values; beyond, the values' order-preserving bit patterns are counted
/// in a histogram of their top 16 bits, and a second pass over the same values counts the
/// next 20 bits of those in the median's bucket: the median to 36 bits (sign, exponent and
/// 24 bits of mantissa, a relative error under 1e-7), rounded down.
struct Median {
    exact: Option<Vec<f64>>,
    count: u64,
    coarse: Vec<u64>,
    /// The second pass: the coarse bucket and rank in it, and the fine counts.
    fine: Option<(u64, u64, Vec<u64>)>,
}

impl Median {
    fn new() -> Median {
        Median {
            exact: Some(Vec::new()),
            count: 0,
            coarse: vec![0; 1 << 16],
            fine: None,
        }
    }

    /// A value's bits, ordered as `f64::total_cmp` orders the values.
    fn key(v: f64) -> u64 {
        let b = v.to_bits();
        if b >> 63 == 1 {
            !b
        } else {
            b | 1 << 63
        }
    }

    fn value(key: u64) -> f64 {
        if key >> 63 == 1 {
            f64::from_bits(key & !(1 << 63))
        } else {
            f64::from_bits(!key)
        }
    }

    /// First pass.
    fn push(&mut self, v: f64) {
        self.count += 1;
        self.coarse[(Self::key(v) >> 48) as usize] += 1;
        if let Some(e) = &mut self.exact {
            if e.len() < EXACT_MEDIAN {
                e.push(v);
            } else {
                self.exact = None;
            }
        }
    }

    /// Whether a second pass over the same values is needed.
    fn needs_second(&self) -> bool {
        self.exact.is_none()
    }

    /// Second pass: the same values again, in any order.
    fn second(&mut self, v: f64) {
        if self.fine.is_none() {
            let mut rank = self.count / 2;
            let mut bucket = 0;
            for (b, &c) in self.coarse.iter().enumerate() {
                if rank < c {
                    bucket = b as u64;
                    break;
                }
                rank -= c;
            }
            self.fine = Some((bucket, rank, vec![0; 1 << 20]));
        }
        let k = Self::key(v);
        if let Some((bucket, _, fine)) = &mut self.fine {
            if k >> 48 == *bucket {
                fine[((k >> 28) & 0xf_ffff) as usize] += 1;
            }
        }
    }

    fn finish(mut self) -> f64 {
        if let Some(e) = &mut self.exact {
            e.sort_by(f64::total_cmp);
            return e.get(e.len() / 2).copied().unwrap_or(0.0);
        }
        let Some((bucket, mut rank, fine)) = self.fine else {
            return 0.0;
        };
        for (b, &c) in fine.iter().enumerate() {
            if rank < c {
                return Self::value(bucket << 48 | (b as u64) << 28);
            }
            rank -= c;
        }
        0.0
    }
}

/// One foot's contact measures, gathered sample by sample.
struct FootStream {
    /// The previous sample: lowest point's height, heel, ball and toe.
    prev: Option<(f64, [DVec3; 3])>,
    /// Heel strikes: time, s, and the heel's position (world, m) at the sample nearest it.
    strikes: Vec<(f64, DVec3)>,
    /// Lift-offs (the lowest point rising through [`CONTACT_HEIGHT`]), s.
    lifts: Vec<f64>,
    /// Whether the foot is on the ground at the first sample.
    starts_on: bool,
    contact: usize,
    slide: f64,
    worst_slide: f64,
    /// The swing under way: its first sample, its lowest points' heights and its highest
    /// toe.
    swing: Option<(usize, Vec<f64>, f64)>,
    toe_max: f64,
    clear: f64,
    lowest: f64,
}

impl FootStream {
    fn new() -> FootStream {
        FootStream {
            prev: None,
            strikes: Vec::new(),
            lifts: Vec::new(),
            starts_on: false,
            contact: 0,
            slide: 0.0,
            worst_slide: 0.0,
            swing: None,
            toe_max: f64::NEG_INFINITY,
            clear: f64::INFINITY,
            lowest: f64::INFINITY,
        }
    }

    /// Sample `i` (at `dt` spacing, `n` in all) with the foot's points `pts`.
    fn push(&mut self, i: usize, pts: [DVec3; 3], dt: f64, n: usize) {
        let low = pts.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        self.lowest = self.lowest.min(low);
        let on = low <= CONTACT_HEIGHT;
        if let Some((a, prev_pts)) = self.prev {
            if a > CONTACT_HEIGHT && on {
                let f = (a - CONTACT_HEIGHT) / (a - low);
                let t = (i as f64 - 1.0 + f) * dt;
                let k = ((t / dt).round() as usize).min(n - 1);
                let heel = if k + 1 == i { prev_pts[0] } else { pts[0] };
                self.strikes.push((t, heel));
            }
            if a <= CONTACT_HEIGHT && !on {
                let f = (CONTACT_HEIGHT - a) / (low - a);
                self.lifts.push((i as f64 - 1.0 + f) * dt);
            }
            // Slide: for every pair of samples where a point is on the ground in both,
            // its horizontal travel, summed over one stance.
            if on {
                for (p, q) in prev_pts.iter().zip(pts.iter()) {
                    if p.y <= CONTACT_HEIGHT && q.y <= CONTACT_HEIGHT {
                        self.slide += ((q.x - p.x).powi(2) + (q.z - p.z).powi(2)).sqrt() / 3.0;
                    }
                }
            } else {
                self.worst_slide = self.worst_slide.max(self.slide);
                self.slide = 0.0;
            }
        }
        // Swings: the toe's highest point, and the lowest foot point over the middle
        // half, of each whole swing (not one under way at either end of the clip).
        if on {
            if let Some((start, lows, toe)) = self.swing.take() {
                if start != 0 {
                    let len = lows.len();
                    self.toe_max = self.toe_max.max(toe);
                    for (j, &l) in lows.iter().enumerate() {
                        let frac = j as f64 / len as f64;
                        if (0.25..=0.75).contains(&frac) {
                            self.clear = self.clear.min(l);
                        }
                    }
                }
            }
        } else {
            let s = self.swing.get_or_insert((i, Vec::new(), f64::NEG_INFINITY));
            s.1.push(low);
            s.2 = s.2.max(pts[2].y - 0.0);
        }
        if self.prev.is_none() {
            self.starts_on = on;
        }
        self.prev = Some((low, pts));
    }

    /// The foot's ground contacts as time intervals (s), from its strikes and lift-offs
    /// (a contact under way at either end of the clip runs to that end, `end` s).
    fn contacts(&self, end: f64) -> Vec<(f64, f64)> {
        let mut events: Vec<(f64, bool)> = self.strikes.iter().map(|s| (s.0, true)).collect();
        events.extend(self.lifts.iter().map(|&t| (t, false)));
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut out = Vec::new();
        let mut since = self.starts_on.then_some(0.0);
        for (t, down) in events {
            match (down, since) {
                (true, None) => since = Some(t),
                (false, Some(a)) => {
                    out.push((a, t));
                    since = None;
                }
                _ => {}
            }
        }
        if let Some(a) = since {
            out.push((a, end));
        }
        out
    }
}

/// Total length of the parts of `intervals` (s) inside `[a, b]`.
fn overlap(intervals: &[(f64, f64)], a: f64, b: f64) -> f64 {
    intervals
        .iter()
        .map(|&(s, e)| (e.min(b) - s.max(a)).max(0.0))
        .sum()
}

/// The intervals (s) where both lists of intervals hold.
fn intersect(x: &[(f64, f64)], y: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for &(a, b) in x {
        for &(c, d) in y {
            let (s, e) = (a.max(c), b.min(d));
            if e > s {
                out.push((s, e));
            }
        }
    }
    out
}

/// Whole cycles of a foot (from one of its heel strikes to the next, s) inside `[a, b]`.
fn whole_cycles(strikes: &[(f64, DVec3)], a: f64, b: f64) -> Vec<(f64, f64)> {
    strikes
        .windows(2)
        .map(|w| (w[0].0, w[1].0))
        .filter(|&(s, e)| s >= a && e <= b)
        .collect()
}

/// As [`analyze_with`], stopping with [`AnalyzeError::Interrupted`] once `cancel` is
/// raised (checked every few hundred samples). The walk is sampled twice, sample by
/// sample, and nothing per sample is kept: the memory does not grow with the scene's
/// length (beyond its heel strikes, which the report lists, and the longest swing's
/// samples).
pub fn analyze_cancellable(
    scene: &Scene,
    animator: &Animator,
    samples_per_frame: usize,
    cancel: &Cancel,
) -> Result<GaitReport, AnalyzeError> {
    let plan = animator.plan().ok_or(AnalyzeError::NoWalk)?;
    let tc = plan.params().t_cycle;
    if scene.duration < 2.0 * tc {
        return Err(AnalyzeError::TooShort(2.0 * tc));
    }
    let sk = &scene.skeleton;
    let terrain = &scene.ground.terrain;
    let rate = scene.fps * samples_per_frame.max(1) as f64;
    let n = (scene.duration * rate).round() as usize;
    let dt = 1.0 / rate;
    let legs = [sk.leg(Side::Left), sk.leg(Side::Right)];
    let Some(lleg) = legs[0] else {
        return Err(AnalyzeError::NoWalk);
    };
    if n == 0 {
        return Err(AnalyzeError::TooShort(2.0 * tc));
    }
    let mut pose = Pose {
        root_position: DVec3::ZERO,
        local: Vec::new(),
    };
    let mut world = WorldPose::default();
    // Cycle measures come from steady walking only: not the first and last cycle of the
    // scene (a lab discards those too), nor a start from standing or a stop.
    let (s0, s1) = plan.steady_span();
    let (steady_a, steady_b) = (s0.max(tc), s1.min(scene.duration - tc));
    let steady_t = |t: f64| t >= steady_a && t <= steady_b;
    let steady = |i: usize| steady_t(i as f64 * dt);
    // The last sample first, for how long the figure stands still at the end.
    let last = {
        let mut p = Pose {
            root_position: DVec3::ZERO,
            local: Vec::new(),
        };
        let mut w = WorldPose::default();
        animator.world_at(sk, (n - 1) as f64 * dt, &mut p, &mut w);
        w.pos
    };
    let near = |a: &[DVec3], b: &[DVec3]| a.iter().zip(b).all(|(p, q)| p.distance(*q) <= STILL);
    let mut feet = [FootStream::new(), FootStream::new()];
    // Poses between samples, for locating contact events.
    let mut probe_pose = Pose {
        root_position: DVec3::ZERO,
        local: Vec::new(),
    };
    let mut probe_world = WorldPose::default();
    let (mut both, mut counted) = (0usize, 0usize);
    let mut steady_root: Option<((usize, DVec3), (usize, DVec3))> = None;
    let (mut ys, mut xs) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    let mut prev: [Vec<DVec3>; 2] = [Vec::new(), Vec::new()];
    let mut first: Vec<DVec3> = Vec::new();
    let (mut moved_start, mut moved_end) = (None, 0);
    let mut worst = (0.0f64, String::new());
    let mut per_joint = vec![0.0f64; sk.len()];
    let mut median = Median::new();
    let mut upper = upper::UpperSampler::new(sk);
    for i in 0..n {
        if i % 256 == 0 && cancel.is_cancelled() {
            return Err(AnalyzeError::Interrupted);
        }
        let t = i as f64 * dt;
        animator.world_at(sk, t, &mut pose, &mut world);
        let in_steady = steady(i);
        let mut on = [false; 2];
        for side in Side::BOTH {
            let mut pts = foot_points(sk, &world, side).unwrap_or([DVec3::ZERO; 3]);
            if !terrain.is_flat() {
                // Heights above the surface under each point (a straight walk on a terrain:
                // the path distance is z), so contact, clearance and the lowest point
                // measure what a viewer sees on ramps and stairs.
                for p in &mut pts {
                    p.y -= terrain.height(p.z, p.x);
                }
            }
            let foot = &mut feet[side.index()];
            let events = (foot.strikes.len(), foot.lifts.len());
            foot.push(i, pts, dt, n);
            on[side.index()] = foot.prev.is_some_and(|(l, _)| l <= CONTACT_HEIGHT);
            // A strike or lift-off between the previous sample and this one: its time to
            // within dt / 2^EVENT_BISECTIONS, on the posed figure between the samples (a
            // heel comes down slowly and a toe leaves fast, so interpolating the height
            // between 30 fps frames misplaces the events by up to half a frame, ~1.5 % of
            // the cycle each).
            if (foot.strikes.len(), foot.lifts.len()) != events {
                let mut low_at = |t: f64| {
                    animator.world_at(sk, t, &mut probe_pose, &mut probe_world);
                    foot_points(sk, &probe_world, side)
                        .unwrap_or([DVec3::ZERO; 3])
                        .iter()
                        .map(|p| {
                            if terrain.is_flat() {
                                p.y
                            } else {
                                p.y - terrain.height(p.z, p.x)
                            }
                        })
                        .fold(f64::INFINITY, f64::min)
                };
                let (mut a, mut b) = ((i as f64 - 1.0) * dt, t);
                let down_at_b = on[side.index()];
                for _ in 0..EVENT_BISECTIONS {
                    let m = 0.5 * (a + b);
                    if (low_at(m) <= CONTACT_HEIGHT) == down_at_b {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                let te = 0.5 * (a + b);
                if foot.strikes.len() != events.0 {
                    if let Some(last) = foot.strikes.last_mut() {
                        last.0 = te;
                    }
                } else if let Some(last) = foot.lifts.last_mut() {
                    *last = te;
                }
            }
        }
        if in_steady {
            counted += 1;
            for s in 0..2 {
                feet[s].contact += usize::from(on[s]);
            }
            if on[0] && on[1] {
                both += 1;
            }
            let r = world.pos[0];
            steady_root = Some(match steady_root {
                None => ((i, r), (i, r)),
                Some((a, _)) => (a, (i, r)),
            });
            ys = (ys.0.min(r.y), ys.1.max(r.y));
            xs = (xs.0.min(r.x), xs.1.max(r.x));
        }
        // Velocity jumps: the change of each joint's velocity between consecutive samples.
        if i >= 2 {
            for (j, name) in sk.names().iter().enumerate() {
                let v1 = (prev[1][j] - prev[0][j]) / dt;
                let v2 = (world.pos[j] - prev[1][j]) / dt;
                let jump = (v2 - v1).length();
                median.push(jump);
                per_joint[j] = per_joint[j].max(jump);
                if jump > worst.0 {
                    worst = (jump, name.as_str().to_string());
                }
            }
        }
        // Standing still: every joint within STILL of the first (last) sample.
        if i == 0 {
            first.clone_from(&world.pos);
        }
        if moved_start.is_none() && !near(&world.pos, &first) {
            moved_start = Some(i);
        }
        if !near(&world.pos, &last) {
            moved_end = i + 1;
        }
        upper.push(&world, dt, in_steady);
        prev.swap(0, 1);
        prev[1].clone_from(&world.pos);
    }
    let mut rep = GaitReport {
        frames: n,
        ..GaitReport::default()
    };
    // Stance and double support over each foot's whole cycles in steady walking, from
    // the contact events located between samples: a count of samples over the steady
    // span would weigh the part-cycles at its ends (a clip that starts in stance reads
    // ~2 % more stance than its cycles have) and be quantised to the frame.
    let end = n as f64 * dt;
    let contacts = [feet[0].contacts(end), feet[1].contacts(end)];
    let both_down = intersect(&contacts[0], &contacts[1]);
    let share = |cycles: &[(f64, f64)], intervals: &[(f64, f64)]| -> Option<f64> {
        let total: f64 = cycles.iter().map(|c| c.1 - c.0).sum();
        (total > 0.0).then(|| {
            100.0
                * cycles
                    .iter()
                    .map(|c| overlap(intervals, c.0, c.1))
                    .sum::<f64>()
                / total
        })
    };
    let cycles = [
        whole_cycles(&feet[0].strikes, steady_a, steady_b),
        whole_cycles(&feet[1].strikes, steady_a, steady_b),
    ];
    let counted_f = counted.max(1) as f64;
    rep.double_support_pct =
        share(&cycles[0], &both_down).unwrap_or(100.0 * both as f64 / counted_f);
    rep.double_support_s = rep.double_support_pct / 200.0 * tc;
    let mut lowest = f64::INFINITY;
    for (s, (foot, stream)) in rep.feet.iter_mut().zip(&feet).enumerate() {
        foot.stance_pct =
            share(&cycles[s], &contacts[s]).unwrap_or(100.0 * stream.contact as f64 / counted_f);
        foot.heel_strikes = stream.strikes.iter().map(|s| s.0).collect();
        foot.max_slide_mm = stream.worst_slide.max(stream.slide) * 1000.0;
        foot.toe_rise = stream.toe_max.is_finite().then_some(stream.toe_max);
        foot.min_swing_clearance = stream.clear.is_finite().then_some(stream.clear);
        lowest = lowest.min(stream.lowest);
    }
    rep.lowest_foot_mm = lowest * 1000.0;
    rep.stance_pct = 0.5 * (rep.feet[0].stance_pct + rep.feet[1].stance_pct);
    // Cadence and step length from heel strikes of both feet in steady walking (and in
    // each steady stretch of a walk with speed changes).
    // The heel's forward position: its world z on a straight walk, its distance along the
    // route on a route (the nearest point of the route, searched from the previous one).
    let mut all_strikes: Vec<(f64, usize, DVec3)> = Vec::new();
    for (s, stream) in feet.iter().enumerate() {
        for &(t, heel) in &stream.strikes {
            all_strikes.push((t, s, heel));
        }
    }
    all_strikes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut along = 0.0;
    let all_strikes: Vec<(f64, usize, f64)> = all_strikes
        .into_iter()
        .map(|(t, s, heel)| match plan.route() {
            Some(route) => {
                along = route::nearest_s(route, heel, along);
                (t, s, along)
            }
            None => (t, s, heel.z),
        })
        .collect();
    let strikes: Vec<(f64, usize, f64)> = all_strikes
        .iter()
        .filter(|s| s.0 >= (0.5 * tc).max(s0) && s.0 <= (scene.duration - 0.5 * tc).min(s1))
        .copied()
        .collect();
    if let Some((cadence, step)) = stretch::cadence_and_step(&strikes) {
        rep.cadence = cadence;
        rep.step_length = step;
    }
    rep.stretches = stretch::measure(&plan.steady_stretches(), &all_strikes, scene.duration);
    if let Some(((a, ra), (b, rb))) = steady_root {
        rep.speed = (rb.z - ra.z) / ((b - a) as f64 * dt);
        rep.pelvis_vertical_cm = 100.0 * (ys.1 - ys.0);
        rep.pelvis_lateral_cm = 100.0 * (xs.1 - xs.0);
    }
    rep.max_velocity_jump = worst;
    rep.velocity_jumps = sk
        .names()
        .iter()
        .map(|n| n.as_str().to_string())
        .zip(per_joint)
        .collect();
    rep.steady_span = (steady_a, steady_b);
    rep.still_at_start = moved_start.unwrap_or(n).saturating_sub(1) as f64 * dt;
    rep.still_at_end = (n - 1).saturating_sub(moved_end) as f64 * dt;
    // The second pass: the time-normalised left cycles (knee and hip here, the upper
    // body's, the legs'), the upper body's correlation, the median's refinement.
    let left: Vec<(f64, f64)> = rep.feet[0]
        .heel_strikes
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|&(t0, t1)| t0 >= s0 && t1 <= s1)
        .collect();
    let mut cycle = upper::CycleMean::<2>::new(left, 51, dt, n);
    upper.start_second(&rep.feet[0].heel_strikes, (s0, s1), dt, n);
    let refine = median.needs_second();
    prev = [Vec::new(), Vec::new()];
    let all_strikes: Vec<f64> = strikes.iter().map(|s| s.0).collect();
    let visited = std::cell::Cell::new(0usize);
    let mut visit = |i: usize, world: &WorldPose| {
        visited.set(visited.get() + 1);
        {
            let (h, k, a) = (
                world.pos[lleg.hip],
                world.pos[lleg.knee],
                world.pos[lleg.ankle],
            );
            // Hip flexion: the thigh in the pelvis's sagittal plane, positive forward.
            let thigh = world.rot[0].inverse() * (k - h);
            cycle.push(i, [flexion(h, k, a), thigh.z.atan2(-thigh.y).to_degrees()]);
            upper.second(i, world, steady(i));
            if refine {
                if i >= 2 {
                    for ((p0, p1), p2) in prev[0].iter().zip(&prev[1]).zip(&world.pos) {
                        let v1 = (*p1 - *p0) / dt;
                        let v2 = (*p2 - *p1) / dt;
                        median.second((v2 - v1).length());
                    }
                }
                prev.swap(0, 1);
                prev[1].clone_from(&world.pos);
            }
        }
    };
    rep.legs = legs::measure(
        scene,
        animator,
        rate,
        (steady_a, steady_b),
        (&rep.feet[0].heel_strikes, &all_strikes),
        cancel,
        &mut visit,
    )
    .ok_or(AnalyzeError::Interrupted)?;
    rep.route_steps = route::route_steps(scene, animator, rate);
    rep.turns = turn::turns(scene, animator, rate);
    rep.terrain_steps = terrain::terrain_steps(scene, animator, rate);
    // The legs' measures need both legs: without them, the second pass on its own.
    let mut pose = Pose {
        root_position: DVec3::ZERO,
        local: Vec::new(),
    };
    for i in visited.get()..n {
        if i % 256 == 0 && cancel.is_cancelled() {
            return Err(AnalyzeError::Interrupted);
        }
        animator.world_at(sk, i as f64 * dt, &mut pose, &mut world);
        visit(i, &world);
    }
    rep.upper = upper.finish(sk);
    rep.typical_velocity_jump = median.finish();
    if let Some([kc, hc]) = cycle.means() {
        let norm = normative();
        let rms = |c: &[f64], nv: &dyn Fn(&NormSample) -> f64| {
            let d: Vec<f64> = c.iter().zip(&norm).map(|(a, b)| a - nv(b)).collect();
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let r = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
            (r, mean)
        };
        rep.knee_rms = rms(&kc, &|s| s.knee);
        rep.hip_rms = rms(&hc, &|s| s.hip);
        rep.knee_stance_peak = kc[..=15].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (j, v) = kc
            .iter()
            .enumerate()
            .skip(25)
            .fold(
                (0, f64::NEG_INFINITY),
                |acc, (j, &v)| if v > acc.1 { (j, v) } else { acc },
            );
        rep.knee_swing_peak = (v, 2.0 * j as f64);
        let (lo, hi) = hc.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
        rep.hip_range = hi - lo;
        rep.knee_curve = kc;
        rep.hip_curve = hc;
    } else {
        rep.knee_curve = vec![0.0; 51];
        rep.hip_curve = vec![0.0; 51];
    }
    Ok(rep)
}

impl GaitReport {
    /// One JSON object with every measurement (units in the key names).
    pub fn to_json(&self) -> String {
        let mut s = String::from("{");
        let _ = write!(
            s,
            "\"frames\":{},\"cadence_steps_per_min\":{:.4},\"step_length_m\":{:.5},\"speed_m_per_s\":{:.5},\"stance_pct\":{:.3},\"double_support_pct\":{:.3},\"double_support_s\":{:.5},",
            self.frames, self.cadence, self.step_length, self.speed, self.stance_pct, self.double_support_pct, self.double_support_s
        );
        for (name, f) in [("left", &self.feet[0]), ("right", &self.feet[1])] {
            let _ = write!(
                s,
                "\"{name}\":{{\"slide_mm_per_step\":{:.4},\"stance_pct\":{:.3},\"toe_rise_m\":{},\"min_swing_clearance_m\":{},\"heel_strikes_s\":{}}},",
                f.max_slide_mm,
                f.stance_pct,
                json_opt(f.toe_rise),
                json_opt(f.min_swing_clearance),
                json_list(&f.heel_strikes)
            );
        }
        let _ = write!(
            s,
            "\"lowest_foot_mm\":{:.4},\"pelvis_vertical_cm\":{:.3},\"pelvis_lateral_cm\":{:.3},\"knee_stance_peak_deg\":{:.3},\"knee_swing_peak_deg\":{:.3},\"knee_swing_peak_pct\":{:.1},\"hip_range_deg\":{:.3},\"knee_rms_deg\":{:.3},\"knee_offset_deg\":{:.3},\"hip_rms_deg\":{:.3},\"hip_offset_deg\":{:.3},\"steady_from_s\":{:.4},\"steady_to_s\":{:.4},\"still_at_start_s\":{:.4},\"still_at_end_s\":{:.4},\"max_velocity_jump_m_per_s\":{:.5},\"max_velocity_jump_joint\":\"{}\",\"knee_curve_deg\":{},\"hip_curve_deg\":{},\"upper\":{{{}}}}}",
            self.lowest_foot_mm,
            self.pelvis_vertical_cm,
            self.pelvis_lateral_cm,
            self.knee_stance_peak,
            self.knee_swing_peak.0,
            self.knee_swing_peak.1,
            self.hip_range,
            self.knee_rms.0,
            self.knee_rms.1,
            self.hip_rms.0,
            self.hip_rms.1,
            self.steady_span.0,
            self.steady_span.1,
            self.still_at_start,
            self.still_at_end,
            self.max_velocity_jump.0,
            self.max_velocity_jump.1,
            json_list(&self.knee_curve),
            json_list(&self.hip_curve),
            self.upper.json_members()
        );
        s.pop();
        let _ = write!(s, ",\"velocity_jumps_m_per_s\":{{");
        for (k, (name, v)) in self.velocity_jumps.iter().enumerate() {
            let _ = write!(s, "{}\"{}\":{:.5}", if k > 0 { "," } else { "" }, name, v);
        }
        s.push_str("}}");
        s.pop();
        let _ = write!(s, ",\"legs\":{{{}}}}}", self.legs.json_members());
        if !self.route_steps.is_empty() {
            s.pop();
            let _ = write!(
                s,
                ",\"route_steps\":{}}}",
                route::to_json(&self.route_steps)
            );
        }
        if !self.stretches.is_empty() {
            s.pop();
            let _ = write!(s, ",\"stretches\":{}}}", stretch::to_json(&self.stretches));
        }
        if !self.turns.is_empty() {
            s.pop();
            let _ = write!(s, ",\"turns\":{}}}", turn::to_json(&self.turns));
        }
        if !self.terrain_steps.is_empty() {
            s.pop();
            let _ = write!(
                s,
                ",\"terrain_steps\":{}}}",
                terrain::to_json(&self.terrain_steps)
            );
        }
        s
    }

    /// A human-readable report.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        if self.steady_span.1 <= self.steady_span.0 {
            // A start running into a stop (a short route, say): the cycle measures below
            // (cadence, stance, the joint curves) have no steady walking to be taken on.
            let _ = writeln!(
                s,
                "no steady walking in the scene (between the first and last cycle, outside a start or stop): the cycle measures read 0"
            );
        }
        let _ = writeln!(s, "cadence            {:8.2} steps/min", self.cadence);
        let _ = writeln!(s, "step length        {:8.4} m", self.step_length);
        let _ = writeln!(s, "speed              {:8.4} m/s", self.speed);
        let _ = writeln!(s, "stance             {:8.2} % of cycle", self.stance_pct);
        let _ = writeln!(
            s,
            "double support     {:8.2} % of cycle ({:.4} s per period)",
            self.double_support_pct, self.double_support_s
        );
        for (name, f) in [("left ", &self.feet[0]), ("right", &self.feet[1])] {
            let cm = |v: Option<f64>| match v {
                Some(v) => format!("{:.1} cm", 100.0 * v),
                None => "n/a (no whole swing)".to_string(),
            };
            let _ = writeln!(
                s,
                "{name} foot         slide {:.4} mm/step, toe rise {}, mid-swing clearance {}",
                f.max_slide_mm,
                cm(f.toe_rise),
                cm(f.min_swing_clearance)
            );
        }
        let _ = writeln!(s, "lowest foot point  {:8.3} mm", self.lowest_foot_mm);
        let _ = writeln!(
            s,
            "pelvis excursion   {:8.2} cm vertical, {:.2} cm lateral",
            self.pelvis_vertical_cm, self.pelvis_lateral_cm
        );
        let _ = writeln!(
            s,
            "knee flexion       {:8.1}° early-stance peak, {:.1}° swing peak at {:.0} %",
            self.knee_stance_peak, self.knee_swing_peak.0, self.knee_swing_peak.1
        );
        let _ = writeln!(s, "hip flexion range  {:8.1}°", self.hip_range);
        let _ = writeln!(
            s,
            "vs normative       knee {:.1}° RMS (offset {:+.1}°), hip {:.1}° RMS (offset {:+.1}°)",
            self.knee_rms.0, self.knee_rms.1, self.hip_rms.0, self.hip_rms.1
        );
        let _ = writeln!(
            s,
            "max velocity jump  {:8.4} m/s ({}), median {:.4} m/s",
            self.max_velocity_jump.0, self.max_velocity_jump.1, self.typical_velocity_jump
        );
        let _ = writeln!(
            s,
            "steady walking     {:.2} – {:.2} s (the cycle measures above)",
            self.steady_span.0, self.steady_span.1
        );
        s.push_str(&self.upper.to_text());
        if self.still_at_start > 0.0 || self.still_at_end > 0.0 {
            let _ = writeln!(
                s,
                "standing still     {:.2} s at the start, {:.2} s at the end",
                self.still_at_start, self.still_at_end
            );
        }
        s.push_str(&self.legs.to_text());
        s.push_str(&route::to_text(&self.route_steps));
        s.push_str(&stretch::to_text(&self.stretches));
        s.push_str(&turn::to_text(&self.turns));
        s.push_str(&terrain::to_text(&self.terrain_steps));
        s
    }
}

#[cfg(test)]
mod median_tests {
    use super::Median;

    #[test]
    fn the_bounded_median_is_the_median_to_a_part_in_ten_million() {
        // Values spread over decades, with repeats and zeros, in a scrambled order.
        let values: Vec<f64> = (0..200_001u64)
            .map(|i| {
                let k = (i * 7919) % 200_001;
                if k % 13 == 0 {
                    0.0
                } else {
                    1e-6 * (1.0 + k as f64).powf(1.7)
                }
            })
            .collect();
        let mut sorted = values.clone();
        sorted.sort_by(f64::total_cmp);
        let want = sorted[sorted.len() / 2];
        let mut exact = Median::new();
        values.iter().for_each(|&v| exact.push(v));
        assert!(!exact.needs_second());
        assert_eq!(exact.finish(), want);
        // The histogram path, as beyond the exact limit.
        let mut bounded = Median::new();
        values.iter().for_each(|&v| bounded.push(v));
        bounded.exact = None;
        assert!(bounded.needs_second());
        values.iter().rev().for_each(|&v| bounded.second(v));
        let got = bounded.finish();
        assert!(
            got <= want && (want - got) <= 1e-7 * want,
            "{got} vs {want}"
        );
        assert_eq!(Median::new().finish(), 0.0, "no values");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stream(starts_on: bool, strikes: &[f64], lifts: &[f64]) -> FootStream {
        let mut s = FootStream::new();
        s.starts_on = starts_on;
        s.strikes = strikes.iter().map(|&t| (t, DVec3::ZERO)).collect();
        s.lifts = lifts.to_vec();
        s
    }

    #[test]
    fn contacts_pair_each_strike_with_the_next_lift_off_and_run_to_the_clip_ends() {
        let s = stream(true, &[1.0, 2.0], &[0.6, 1.6]);
        assert_eq!(s.contacts(2.5), vec![(0.0, 0.6), (1.0, 1.6), (2.0, 2.5)]);
        let s = stream(false, &[0.2], &[]);
        assert_eq!(s.contacts(3.0), vec![(0.2, 3.0)]);
        assert!(stream(false, &[], &[]).contacts(1.0).is_empty());
    }

    #[test]
    fn overlap_and_intersection_measure_the_shared_parts_only() {
        let a = [(0.0, 0.6), (1.0, 1.6)];
        let b = [(0.5, 1.1), (1.5, 2.0)];
        let both = intersect(&a, &b);
        assert_eq!(both.len(), 3);
        let total: f64 = both.iter().map(|i| i.1 - i.0).sum();
        assert!((total - 0.3).abs() < 1e-12, "{total}");
        assert!((overlap(&a, 0.3, 1.2) - 0.5).abs() < 1e-12);
        assert_eq!(overlap(&a, 0.7, 0.9), 0.0);
    }

    #[test]
    fn whole_cycles_lie_inside_the_span() {
        let s = stream(false, &[0.5, 1.6, 2.7, 3.8], &[]);
        assert_eq!(
            whole_cycles(&s.strikes, 1.0, 3.9),
            vec![(1.6, 2.7), (2.7, 3.8)]
        );
        assert!(whole_cycles(&s.strikes, 1.0, 2.0).is_empty());
    }
}
