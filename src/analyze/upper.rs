//! Upper-body measures of a walk, from the world pose frame by frame, as geometric angles
//! between joint centres (the way a lab measures marker lines):
//!
//! * the **trunk line** runs from the hip midpoint to the shoulder midpoint: its lean
//!   (sagittal, + forward) and obliquity (frontal, + left shoulder up) from vertical;
//! * **thorax − pelvis rotation**: the heading of the shoulder line (left minus right
//!   shoulder) minus that of the hip line, about the vertical (+ left side forward);
//! * the **neck line** runs from the shoulder midpoint to the skull base: its 3-D angle from
//!   vertical, and the skull base's fore-aft offset from the shoulder midpoint along the
//!   walk (+Z, + ahead);
//! * the **arm**: shoulder→elbow against the trunk line in the sagittal plane (+ forward);
//!   the **elbow**: the 3-D angle between shoulder→elbow and elbow→wrist (0 = straight);
//! * the **head's pitch**: its forward axis from horizontal (world), for how much it follows
//!   the trunk;
//! * the largest change of an upper-body joint's velocity between consecutive samples
//!   (the spine joint and every joint below it in the tree: shoulders, arms, wrists, head).
//!
//! Ranges and extremes come from the steady stretch; the velocity jump from the whole clip.

use std::fmt::Write as _;

use glam::DVec3;

use crate::hanim::JointName;
use crate::skeleton::{Side, Skeleton, WorldPose};

/// Upper-body measures (degrees, centimetres, m/s). Zero where the figure lacks the
/// joints.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UpperReport {
    /// Range (max − min) of the trunk line's lean, degrees.
    pub trunk_lean_range: f64,
    /// Mean trunk lean, degrees (+ forward).
    pub trunk_lean_mean: f64,
    /// Range of the trunk line's obliquity, degrees.
    pub trunk_obliquity_range: f64,
    /// Range of the shoulder line's heading minus the hip line's, degrees.
    pub thorax_pelvis_rotation_range: f64,
    /// Range of the hip line's heading (the pelvis rotation), degrees.
    pub pelvis_rotation_range: f64,
    /// Correlation of the shoulder line's heading with the hip line's over the steady
    /// stretch (−1 = exactly counter-rotating, +1 = turning together).
    pub thorax_pelvis_correlation: f64,
    /// Largest angle of the neck line from vertical, degrees.
    pub neck_from_vertical_max: f64,
    /// Skull base ahead of the shoulder midpoint, smallest and largest, cm.
    pub head_ahead_cm: (f64, f64),
    /// Range of the head's pitch in the world, degrees.
    pub head_pitch_range: f64,
    /// Largest arm angle forward of the trunk line, degrees (both arms).
    pub arm_forward_max: f64,
    /// Largest arm angle behind the trunk line, degrees (positive = behind).
    pub arm_back_max: f64,
    /// Smallest and largest elbow flexion, degrees (both arms).
    pub elbow_range: (f64, f64),
    /// Largest per-sample velocity change of an upper-body joint, m/s, and the joint.
    pub max_velocity_jump: (f64, String),
    /// Trunk lean over the normalised left cycle (51 samples, 0–100 % from the left heel
    /// strike, steady strides averaged), degrees; empty without a whole steady stride.
    pub trunk_lean_curve: Vec<f64>,
    /// Left arm angle against the trunk line over the left cycle, degrees (+ forward).
    pub arm_curve: Vec<f64>,
    /// Left elbow flexion over the left cycle, degrees.
    pub elbow_curve: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
struct ArmJoints {
    shoulder: usize,
    elbow: usize,
    wrist: usize,
}

/// One sample's upper-body angles.
#[derive(Debug, Clone, Copy, Default)]
struct Row {
    lean: f64,
    obliquity: f64,
    thorax_yaw: f64,
    pelvis_yaw: f64,
    neck: f64,
    ahead: f64,
    head_pitch: f64,
    arms: [f64; 2],
    elbows: [f64; 2],
}

/// Smallest and largest of a stream of values.
#[derive(Debug, Clone, Copy)]
struct Ext(f64, f64);

impl Default for Ext {
    fn default() -> Ext {
        Ext(f64::INFINITY, f64::NEG_INFINITY)
    }
}

impl Ext {
    fn push(&mut self, v: f64) {
        self.0 = self.0.min(v);
        self.1 = self.1.max(v);
    }

    fn range(self) -> f64 {
        self.1 - self.0
    }
}

/// The steady stretch's extremes and sums, gathered sample by sample.
#[derive(Debug, Clone, Copy, Default)]
struct Steady {
    count: usize,
    lean: Ext,
    lean_sum: f64,
    obliquity: Ext,
    thorax_pelvis: Ext,
    pelvis_yaw: Ext,
    thorax_sum: f64,
    pelvis_sum: f64,
    neck: Ext,
    ahead: Ext,
    head_pitch: Ext,
    arm_hi: Ext,
    arm_lo: Ext,
    elbow_lo: Ext,
    elbow_hi: Ext,
}

/// Measures the upper body sample by sample, in two passes over the same samples: the
/// first ([`UpperSampler::push`]) gathers the steady stretch's extremes and means and the
/// velocity jumps, the second ([`UpperSampler::second`]) the cycle curves and the
/// thorax–pelvis correlation (which needs the means first). Its memory does not grow with
/// the samples.
#[derive(Debug, Clone)]
pub struct UpperSampler {
    hips: Option<(usize, usize)>,
    arms: Option<[ArmJoints; 2]>,
    head: Option<usize>,
    /// Upper-body joints whose velocity is watched.
    watched: Vec<usize>,
    steady: Steady,
    /// Samples pushed.
    samples: usize,
    /// The watched joints' positions at the two samples before the latest one.
    prev: [Vec<DVec3>; 2],
    /// Largest velocity jump so far: m/s, index into `watched`.
    worst: (f64, usize),
    /// Second pass: the cycle curves (lean, left arm, left elbow) and the correlation's
    /// sums.
    curves: Option<CycleMean<3>>,
    corr: (f64, f64, f64),
}

fn deg(a: f64) -> f64 {
    a.to_degrees()
}

fn angle(u: DVec3, v: DVec3) -> f64 {
    let (u, v) = (u.normalize_or_zero(), v.normalize_or_zero());
    u.dot(v).clamp(-1.0, 1.0).acos()
}

impl UpperSampler {
    /// A sampler for `skeleton`.
    pub fn new(skeleton: &Skeleton) -> UpperSampler {
        let ix = |n: JointName| skeleton.index_of(n);
        let hips = ix(JointName::LHip).zip(ix(JointName::RHip));
        let arm = |side: Side| {
            skeleton.arm(side).map(|a| ArmJoints {
                shoulder: a.shoulder,
                elbow: a.elbow,
                wrist: a.wrist,
            })
        };
        let arms = arm(Side::Left).zip(arm(Side::Right)).map(|(l, r)| [l, r]);
        let mut watched = Vec::new();
        if let Some(spine) = ix(JointName::Vl5) {
            // The spine joint and every joint below it (parents come before children).
            let parents = skeleton.parents();
            let mut under = vec![false; skeleton.len()];
            under[spine] = true;
            for j in 0..skeleton.len() {
                if let Some(p) = parents[j] {
                    under[j] = under[j] || under[p];
                }
            }
            watched = (0..skeleton.len()).filter(|&j| under[j]).collect();
        }
        UpperSampler {
            hips,
            arms,
            head: ix(JointName::Skullbase),
            watched,
            steady: Steady {
                // As `Iterator::sum` of floats starts.
                lean_sum: -0.0,
                thorax_sum: -0.0,
                pelvis_sum: -0.0,
                ..Steady::default()
            },
            samples: 0,
            prev: [Vec::new(), Vec::new()],
            worst: (0.0, usize::MAX),
            curves: None,
            corr: (0.0, 0.0, 0.0),
        }
    }

    /// One sample's angles (zero without hips and arms).
    fn row(&self, world: &WorldPose) -> Row {
        let (Some((lh, rh)), Some(arms)) = (self.hips, self.arms) else {
            return Row::default();
        };
        let p = &world.pos;
        let hip_mid = 0.5 * (p[lh] + p[rh]);
        let (ls, rs) = (p[arms[0].shoulder], p[arms[1].shoulder]);
        let sh_mid = 0.5 * (ls + rs);
        let trunk = sh_mid - hip_mid;
        let heading = |d: DVec3| d.z.atan2(d.x);
        let mut row = Row {
            lean: deg(trunk.z.atan2(trunk.y)),
            obliquity: deg((-trunk.x).atan2(trunk.y)),
            thorax_yaw: deg(heading(ls - rs)),
            pelvis_yaw: deg(heading(p[lh] - p[rh])),
            ..Row::default()
        };
        if let Some(h) = self.head {
            let neck = p[h] - sh_mid;
            row.neck = deg(angle(neck, DVec3::Y));
            row.ahead = 100.0 * neck.z;
            let f = world.rot[h] * DVec3::Z;
            row.head_pitch = deg((-f.y).atan2(f.z.hypot(f.x)));
        }
        let down = sagittal(hip_mid - sh_mid);
        for (k, a) in arms.iter().enumerate() {
            let upper = p[a.elbow] - p[a.shoulder];
            let fore = p[a.wrist] - p[a.elbow];
            row.arms[k] = deg(wrap(sagittal(upper) - down));
            row.elbows[k] = deg(angle(upper, fore));
        }
        row
    }

    /// First pass: adds the next sample of the world pose, `dt` seconds after the last,
    /// and whether it lies in the steady stretch.
    pub fn push(&mut self, world: &WorldPose, dt: f64, steady: bool) {
        let now: Vec<DVec3> = self.watched.iter().map(|&j| world.pos[j]).collect();
        if self.samples >= 2 {
            let [a, b] = &self.prev;
            for (k, ((p0, p1), p2)) in a.iter().zip(b).zip(&now).enumerate() {
                let v1 = (*p1 - *p0) / dt;
                let v2 = (*p2 - *p1) / dt;
                let jump = (v2 - v1).length();
                if jump > self.worst.0 {
                    self.worst = (jump, k);
                }
            }
        }
        self.prev.swap(0, 1);
        self.prev[1] = now;
        self.samples += 1;
        if !steady {
            return;
        }
        let r = self.row(world);
        let s = &mut self.steady;
        s.count += 1;
        s.lean.push(r.lean);
        s.lean_sum += r.lean;
        s.obliquity.push(r.obliquity);
        s.thorax_pelvis.push(r.thorax_yaw - r.pelvis_yaw);
        s.pelvis_yaw.push(r.pelvis_yaw);
        s.thorax_sum += r.thorax_yaw;
        s.pelvis_sum += r.pelvis_yaw;
        s.neck.push(r.neck);
        s.ahead.push(r.ahead);
        s.head_pitch.push(r.head_pitch);
        s.arm_hi.push(r.arms[0].max(r.arms[1]));
        s.arm_lo.push(r.arms[0].min(r.arms[1]));
        s.elbow_lo.push(r.elbows[0].min(r.elbows[1]));
        s.elbow_hi.push(r.elbows[0].max(r.elbows[1]));
    }

    /// Starts the second pass: the cycle curves over the left strides (between
    /// consecutive `left_strikes`, s) within `span` (s), the samples `dt` seconds apart,
    /// `n` of them.
    pub fn start_second(&mut self, left_strikes: &[f64], span: (f64, f64), dt: f64, n: usize) {
        let cycles = if n < 2 {
            Vec::new()
        } else {
            left_strikes
                .windows(2)
                .map(|w| (w[0], w[1]))
                .filter(|&(t0, t1)| t0 >= span.0 && t1 <= span.1)
                .collect()
        };
        self.curves = Some(CycleMean::new(cycles, 51, dt, n));
    }

    /// Second pass: the sample `i` again (as pushed in the first), and whether it lies in
    /// the steady stretch.
    pub fn second(&mut self, i: usize, world: &WorldPose, steady: bool) {
        let r = self.row(world);
        if let Some(c) = &mut self.curves {
            c.push(i, [r.lean, r.arms[0], r.elbows[0]]);
        }
        let n = self.steady.count as f64;
        if steady && n >= 2.0 {
            let (ma, mb) = (self.steady.thorax_sum / n, self.steady.pelvis_sum / n);
            let (x, y) = (r.thorax_yaw, r.pelvis_yaw);
            self.corr.0 += (x - ma) * (y - mb);
            self.corr.1 += (x - ma).powi(2);
            self.corr.2 += (y - mb).powi(2);
        }
    }

    /// The measures: ranges over the steady samples, the velocity jump over all samples,
    /// of the figure `skeleton`; the cycle curves from the second pass.
    pub fn finish(&self, skeleton: &Skeleton) -> UpperReport {
        let mut rep = self.measure(skeleton);
        if let Some(c) = &self.curves {
            if let Some([lean, arm, elbow]) = c.means() {
                rep.trunk_lean_curve = lean;
                rep.arm_curve = arm;
                rep.elbow_curve = elbow;
            }
        }
        rep
    }

    fn measure(&self, skeleton: &Skeleton) -> UpperReport {
        let s = &self.steady;
        let mut rep = UpperReport::default();
        if s.count == 0 {
            return rep;
        }
        rep.trunk_lean_range = s.lean.range();
        rep.trunk_lean_mean = s.lean_sum / s.count as f64;
        rep.trunk_obliquity_range = s.obliquity.range();
        rep.thorax_pelvis_rotation_range = s.thorax_pelvis.range();
        rep.pelvis_rotation_range = s.pelvis_yaw.range();
        let (sab, saa, sbb) = self.corr;
        rep.thorax_pelvis_correlation = if s.count < 2 || saa <= 0.0 || sbb <= 0.0 {
            0.0
        } else {
            sab / (saa * sbb).sqrt()
        };
        rep.neck_from_vertical_max = s.neck.1;
        rep.head_ahead_cm = (s.ahead.0, s.ahead.1);
        rep.head_pitch_range = s.head_pitch.range();
        rep.arm_forward_max = s.arm_hi.1;
        rep.arm_back_max = -s.arm_lo.0;
        rep.elbow_range = (s.elbow_lo.0, s.elbow_hi.1);
        if let Some(&j) = self.watched.get(self.worst.1) {
            rep.max_velocity_jump = (self.worst.0, skeleton.names()[j].as_str().to_string());
        }
        rep
    }
}

/// Means over cycles of series sampled every `dt` seconds, taken sample by sample: each
/// cycle `(t0, t1)` is resampled on a grid of `grid` points from `t0` to `t1` by linear
/// interpolation between the samples either side, and the cycles averaged, in the order
/// and with the arithmetic of interpolating stored series (so the curves are the same to
/// the bit), holding only the previous sample.
#[derive(Debug, Clone)]
pub(crate) struct CycleMean<const K: usize> {
    cycles: Vec<(f64, f64)>,
    grid: usize,
    dt: f64,
    n: usize,
    /// Next grid point: cycle, point.
    at: (usize, usize),
    sums: [Vec<f64>; K],
    prev: Option<[f64; K]>,
}

impl<const K: usize> CycleMean<K> {
    /// Means over `cycles` (s, in time order) on `grid` points, of `n` samples `dt` apart.
    pub(crate) fn new(cycles: Vec<(f64, f64)>, grid: usize, dt: f64, n: usize) -> Self {
        CycleMean {
            cycles,
            grid,
            dt,
            n,
            at: (0, 0),
            sums: std::array::from_fn(|_| vec![0.0; grid]),
            prev: None,
        }
    }

    /// The grid point's sample index (the one before it, clamped to the last pair) and
    /// interpolation fraction.
    fn point(&self) -> Option<(usize, f64)> {
        let &(t0, t1) = self.cycles.get(self.at.0)?;
        let t = t0 + (t1 - t0) * self.at.1 as f64 / (self.grid - 1) as f64;
        let x = t / self.dt;
        let i = (x.floor().max(0.0) as usize).min(self.n.saturating_sub(2));
        Some((i, x - i as f64))
    }

    /// Sample `i`'s values (samples come in order, from 0).
    pub(crate) fn push(&mut self, i: usize, v: [f64; K]) {
        if let Some(p) = self.prev {
            while let Some((k, f)) = self.point() {
                if k + 1 > i {
                    break;
                }
                for (sum, (a, b)) in self.sums.iter_mut().zip(p.iter().zip(&v)) {
                    sum[self.at.1] += a * (1.0 - f) + b * f;
                }
                self.at.1 += 1;
                if self.at.1 == self.grid {
                    self.at = (self.at.0 + 1, 0);
                }
            }
        }
        self.prev = Some(v);
    }

    /// Cycles averaged.
    pub(crate) fn count(&self) -> usize {
        self.cycles.len()
    }

    /// The mean curves, `None` without a cycle.
    pub(crate) fn means(&self) -> Option<[Vec<f64>; K]> {
        if self.cycles.is_empty() {
            return None;
        }
        let c = self.cycles.len() as f64;
        let mut out = self.sums.clone();
        for v in out.iter_mut().flatten() {
            *v /= c;
        }
        Some(out)
    }
}

/// Sagittal angle of a vector from straight down, rad (+ forward, +Z).
fn sagittal(v: DVec3) -> f64 {
    v.z.atan2(-v.y)
}

/// An angle into (−π, π].
fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + 0.5 * t) / t).floor()
}

impl UpperReport {
    /// The measures as JSON members (no braces), units in the key names.
    pub fn json_members(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "\"trunk_lean_range_deg\":{:.3},\"trunk_lean_mean_deg\":{:.3},\"trunk_obliquity_range_deg\":{:.3},\"thorax_pelvis_rotation_range_deg\":{:.3},\"pelvis_rotation_range_deg\":{:.3},\"thorax_pelvis_correlation\":{:.4},\"neck_from_vertical_max_deg\":{:.3},\"head_ahead_min_cm\":{:.3},\"head_ahead_max_cm\":{:.3},\"head_pitch_range_deg\":{:.3},\"arm_forward_max_deg\":{:.3},\"arm_back_max_deg\":{:.3},\"elbow_min_deg\":{:.3},\"elbow_max_deg\":{:.3},\"max_velocity_jump_m_per_s\":{:.5},\"max_velocity_jump_joint\":\"{}\",\"trunk_lean_curve_deg\":{},\"arm_curve_deg\":{},\"elbow_curve_deg\":{}",
            self.trunk_lean_range,
            self.trunk_lean_mean,
            self.trunk_obliquity_range,
            self.thorax_pelvis_rotation_range,
            self.pelvis_rotation_range,
            self.thorax_pelvis_correlation,
            self.neck_from_vertical_max,
            self.head_ahead_cm.0,
            self.head_ahead_cm.1,
            self.head_pitch_range,
            self.arm_forward_max,
            self.arm_back_max,
            self.elbow_range.0,
            self.elbow_range.1,
            self.max_velocity_jump.0,
            self.max_velocity_jump.1,
            super::json::json_list(&self.trunk_lean_curve),
            super::json::json_list(&self.arm_curve),
            super::json::json_list(&self.elbow_curve),
        );
        s
    }

    /// Human-readable lines.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "trunk              lean range {:.1}° (mean {:+.1}°), obliquity range {:.1}°",
            self.trunk_lean_range, self.trunk_lean_mean, self.trunk_obliquity_range
        );
        let _ = writeln!(
            s,
            "thorax − pelvis    rotation range {:.1}° (pelvis {:.1}°, correlation {:+.2})",
            self.thorax_pelvis_rotation_range,
            self.pelvis_rotation_range,
            self.thorax_pelvis_correlation
        );
        let _ = writeln!(
            s,
            "neck and head      neck line ≤ {:.1}° from vertical, head {:+.1} to {:+.1} cm ahead of the shoulders, head pitch range {:.1}°",
            self.neck_from_vertical_max, self.head_ahead_cm.0, self.head_ahead_cm.1, self.head_pitch_range
        );
        let _ = writeln!(
            s,
            "arms               {:.1}° forward, {:.1}° back of the trunk line; elbow {:.1}–{:.1}°",
            self.arm_forward_max, self.arm_back_max, self.elbow_range.0, self.elbow_range.1
        );
        let _ = writeln!(
            s,
            "upper-body jump    {:8.4} m/s ({})",
            self.max_velocity_jump.0, self.max_velocity_jump.1
        );
        s
    }
}
