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

/// Collects the upper body sample by sample ([`UpperSampler::push`]), then measures it
/// ([`UpperSampler::finish`]).
#[derive(Debug, Clone)]
pub struct UpperSampler {
    hips: Option<(usize, usize)>,
    arms: Option<[ArmJoints; 2]>,
    head: Option<usize>,
    /// Upper-body joints whose velocity is watched.
    watched: Vec<usize>,
    rows: Vec<Row>,
    /// Positions of the watched joints, sample by sample.
    positions: Vec<Vec<DVec3>>,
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
            rows: Vec::new(),
            positions: Vec::new(),
        }
    }

    /// Adds one sample of the world pose.
    pub fn push(&mut self, world: &WorldPose) {
        self.positions
            .push(self.watched.iter().map(|&j| world.pos[j]).collect());
        let (Some((lh, rh)), Some(arms)) = (self.hips, self.arms) else {
            self.rows.push(Row::default());
            return;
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
        self.rows.push(row);
    }

    /// The measures: ranges over the samples where `steady(i)` holds, the velocity jump
    /// over all samples, `dt` seconds apart, of the figure `skeleton`; the cycle curves
    /// over the left strides (between consecutive `left_strikes`, s) within `span` (s).
    pub fn finish(
        &self,
        skeleton: &Skeleton,
        dt: f64,
        steady: &dyn Fn(usize) -> bool,
        left_strikes: &[f64],
        span: (f64, f64),
    ) -> UpperReport {
        let mut rep = self.measure(skeleton, dt, steady);
        let n = self.rows.len();
        let mut curves = [vec![0.0; 51], vec![0.0; 51], vec![0.0; 51]];
        let mut cycles = 0;
        for w in left_strikes.windows(2) {
            let (t0, t1) = (w[0], w[1]);
            if !(t0 >= span.0 && t1 <= span.1) || n < 2 {
                continue;
            }
            let [lean, arm, elbow] = &mut curves;
            for (j, ((l, a), e)) in lean.iter_mut().zip(arm).zip(elbow).enumerate() {
                let x = (t0 + (t1 - t0) * j as f64 / 50.0) / dt;
                let i = (x.floor().max(0.0) as usize).min(n - 2);
                let f = x - i as f64;
                let (p, q) = (&self.rows[i], &self.rows[i + 1]);
                let lerp = |u: f64, v: f64| u * (1.0 - f) + v * f;
                *l += lerp(p.lean, q.lean);
                *a += lerp(p.arms[0], q.arms[0]);
                *e += lerp(p.elbows[0], q.elbows[0]);
            }
            cycles += 1;
        }
        if cycles > 0 {
            for c in curves.iter_mut() {
                for v in c.iter_mut() {
                    *v /= cycles as f64;
                }
            }
            let [lean, arm, elbow] = curves;
            rep.trunk_lean_curve = lean;
            rep.arm_curve = arm;
            rep.elbow_curve = elbow;
        }
        rep
    }

    fn measure(&self, skeleton: &Skeleton, dt: f64, steady: &dyn Fn(usize) -> bool) -> UpperReport {
        let rows: Vec<&Row> = self
            .rows
            .iter()
            .enumerate()
            .filter(|(i, _)| steady(*i))
            .map(|(_, r)| r)
            .collect();
        let mut rep = UpperReport::default();
        if rows.is_empty() {
            return rep;
        }
        let ext = |f: &dyn Fn(&Row) -> f64| {
            rows.iter()
                .map(|r| f(r))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                })
        };
        let range = |f: &dyn Fn(&Row) -> f64| {
            let (lo, hi) = ext(f);
            hi - lo
        };
        rep.trunk_lean_range = range(&|r| r.lean);
        rep.trunk_lean_mean = rows.iter().map(|r| r.lean).sum::<f64>() / rows.len() as f64;
        rep.trunk_obliquity_range = range(&|r| r.obliquity);
        rep.thorax_pelvis_rotation_range = range(&|r| r.thorax_yaw - r.pelvis_yaw);
        rep.pelvis_rotation_range = range(&|r| r.pelvis_yaw);
        rep.thorax_pelvis_correlation = correlation(
            &rows.iter().map(|r| r.thorax_yaw).collect::<Vec<_>>(),
            &rows.iter().map(|r| r.pelvis_yaw).collect::<Vec<_>>(),
        );
        rep.neck_from_vertical_max = ext(&|r| r.neck).1;
        rep.head_ahead_cm = ext(&|r| r.ahead);
        rep.head_pitch_range = range(&|r| r.head_pitch);
        let arm = ext(&|r| r.arms[0].max(r.arms[1]));
        let arm_lo = ext(&|r| r.arms[0].min(r.arms[1]));
        rep.arm_forward_max = arm.1;
        rep.arm_back_max = -arm_lo.0;
        rep.elbow_range = (
            ext(&|r| r.elbows[0].min(r.elbows[1])).0,
            ext(&|r| r.elbows[0].max(r.elbows[1])).1,
        );
        let mut worst = (0.0f64, String::new());
        for i in 2..self.positions.len() {
            for (k, &j) in self.watched.iter().enumerate() {
                let v1 = (self.positions[i - 1][k] - self.positions[i - 2][k]) / dt;
                let v2 = (self.positions[i][k] - self.positions[i - 1][k]) / dt;
                let jump = (v2 - v1).length();
                if jump > worst.0 {
                    worst = (jump, skeleton.names()[j].as_str().to_string());
                }
            }
        }
        rep.max_velocity_jump = worst;
        rep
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

/// Pearson correlation of two equally long series (0 when either is constant).
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    if n < 2.0 {
        return 0.0;
    }
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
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
