//! Leg and pelvis measures of a walk, taken from the posed figure's world pose (what the
//! CSV export gives) the way a gait lab measures them: geometric angles between segments,
//! time-normalised over the steady cycles of the left leg (0 % = left heel strike).
//!
//! Angle definitions (degrees):
//! * **knee flexion**: the 3-D angle between hip→knee and knee→ankle, 0 = straight;
//! * **hip** (thigh from vertical): the thigh's angle from the world vertical in the
//!   sagittal plane (the plane of up and the walking direction +Z), positive forward;
//! * **ankle** dorsiflexion: the rest angle between ankle→knee and heel→ball minus the
//!   current one (positive = toes towards the shin), 0 at rest;
//! * **foot pitch**: the hind foot (heel → ball) from the horizontal in the sagittal
//!   plane, positive toe up, 0 with the foot flat;
//! * **pelvis rotation**: the pelvis's yaw about the vertical (its forward axis projected
//!   on the ground); over the cycle, the right hip → left hip line's angle about the
//!   vertical, positive with the left (reference) side forward;
//! * **pelvis obliquity**: the same line's angle from the horizontal, positive with the
//!   left side up (the sign conventions of the normative pelvis curves).
//!
//! Shape errors against the normative curves are RMS differences with the mean offset
//! removed (the offset reported beside them), on the 2 % grid of the norms.

use std::fmt::Write as _;

use glam::DVec3;

use super::norms::NORMATIVE_CSV;
use super::upper::CycleMean;
use crate::motion::Animator;
use crate::pipeline::Cancel;
use crate::scene::Scene;
use crate::skeleton::{Pose, Side, Skeleton, WorldPose};

/// Normative hind-foot pitch over the cycle (see `assets/gait/SOURCES.md`).
pub const FOOT_PITCH_CSV: &str = include_str!("../../assets/gait/foot_pitch.csv");

/// Normative pelvis obliquity and rotation over the cycle (see `assets/gait/SOURCES.md`).
pub const PELVIS_CSV: &str = include_str!("../../assets/gait/normative_pelvis.csv");

/// Samples per cycle of the normalised curves: every 0.5 %.
const GRID: usize = 201;

/// A curve's shape against a normative one, degrees.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Shape {
    /// RMS difference with the mean offset removed.
    pub rmse: f64,
    /// Mean offset (walk − norm).
    pub offset: f64,
}

/// The leg and pelvis measures of `strider analyze` (left leg, steady cycles).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LegsReport {
    /// Steady left cycles averaged.
    pub cycles: usize,
    /// Knee flexion at heel strike (0 %), degrees.
    pub knee_heel_strike: f64,
    /// Largest knee flexion over 94–100 % (terminal swing), degrees.
    pub knee_terminal: f64,
    /// Knee flexion at 50 % of the cycle, degrees.
    pub knee_50: f64,
    /// Loading-response peak (largest over 0–30 %): degrees, percent of the cycle.
    pub knee_loading_peak: (f64, f64),
    /// Mid-stance minimum (smallest between the loading peak and 50 %), degrees.
    pub knee_midstance_min: f64,
    /// Swing peak (largest over 50–100 %): degrees, percent of the cycle.
    pub knee_swing_peak: (f64, f64),
    /// Knee shape against the normative knee.
    pub knee_shape: Shape,
    /// Hip (thigh from vertical) shape against the normative hip flexion.
    pub hip_shape: Shape,
    /// Ankle dorsiflexion shape against the normative ankle.
    pub ankle_shape: Shape,
    /// Foot pitch shape against the normative foot pitch.
    pub foot_pitch_shape: Shape,
    /// Pelvis obliquity shape against the normative obliquity.
    pub pelvis_obliquity_shape: Shape,
    /// Pelvis rotation shape against the normative rotation.
    pub pelvis_rotation_shape: Shape,
    /// Hip (thigh from vertical) range, degrees.
    pub hip_range: f64,
    /// Where the hip's extension peak (its minimum) is, percent of the cycle.
    pub hip_extension_peak_pct: f64,
    /// Where the thigh stops advancing (the hip's flexion maximum in swing), percent.
    pub hip_flexion_peak_pct: f64,
    /// Pelvis rotation (yaw) range over the steady stretch, degrees.
    pub pelvis_rotation_range: f64,
    /// Pelvis vertical excursion over the steady stretch (max − min), cm.
    pub pelvis_vertical_cm: f64,
    /// Where the pelvis is lowest after each heel strike (either foot), percent of the
    /// cycle after that strike: earliest and latest over the steps (negative = before).
    pub pelvis_min_after_strike_pct: (f64, f64),
    /// Largest change of any leg joint's velocity between consecutive samples over the
    /// whole clip, m/s, the joint, and the time, s.
    pub max_velocity_jump: (f64, String, f64),
    /// The normalised curves (left leg, `GRID` samples, 0–100 %), degrees: knee, hip,
    /// ankle, foot pitch, pelvis obliquity, pelvis rotation.
    pub curves: [Vec<f64>; 6],
}

/// A normative curve: column `col` of a CSV on the 2 % grid (51 values).
pub(crate) fn norm_column(csv: &str, col: usize) -> Vec<f64> {
    csv.lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(col).and_then(|x| x.trim().parse().ok()))
        .collect()
}

/// Shape error of a [`GRID`]-sample curve against a 51-sample norm.
fn shape(curve: &[f64], norm: &[f64]) -> Shape {
    let d: Vec<f64> = norm
        .iter()
        .enumerate()
        .filter_map(|(j, nv)| curve.get(4 * j).map(|c| c - nv))
        .collect();
    if d.is_empty() {
        return Shape::default();
    }
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let rmse = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
    Shape { rmse, offset: mean }
}

/// Sagittal angle of `v` from `reference` (both projected on the y–z plane), degrees,
/// positive when `v` turns from `reference` towards +Z-up (toe up / forward).
fn sagittal(v: DVec3) -> (f64, f64) {
    (v.z, v.y)
}

/// Largest value of `c` over the grid indices `range` and its percent.
fn peak(c: &[f64], range: std::ops::RangeInclusive<usize>, max: bool) -> (f64, f64) {
    let mut best = (
        if max {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        },
        0.0,
    );
    for j in range {
        let v = c[j];
        if (max && v > best.0) || (!max && v < best.0) {
            best = (v, 100.0 * j as f64 / (GRID - 1) as f64);
        }
    }
    best
}

/// Measures the legs and pelvis of the scene's walk at `rate` samples per second over the
/// steady span `steady` (s), from the left heel strikes and all heel strikes (s, sorted),
/// sample by sample: its memory does not grow with the samples.
/// `visit(i, world)` is called with every sample's world pose (a second pass of the
/// analysis rides on this one). `None` when `cancel` is raised (checked every few hundred
/// samples).
pub fn measure(
    scene: &Scene,
    animator: &Animator,
    rate: f64,
    steady: (f64, f64),
    (strikes, all_strikes): (&[f64], &[f64]),
    cancel: &Cancel,
    visit: &mut dyn FnMut(usize, &WorldPose),
) -> Option<LegsReport> {
    let sk: &Skeleton = &scene.skeleton;
    let mut rep = LegsReport::default();
    let (Some(leg), Some(right_leg)) = (sk.leg(Side::Left), sk.leg(Side::Right)) else {
        return Some(rep);
    };
    let Some(plan) = animator.plan() else {
        return Some(rep);
    };
    let tc = plan.params().t_cycle;
    let n = (scene.duration * rate).round() as usize;
    if n < 3 {
        return Some(rep);
    }
    let dt = 1.0 / rate;
    // Leg joints: the hips and everything below them.
    let mut leg_joint = vec![false; sk.len()];
    for side in Side::BOTH {
        if let Some(l) = sk.leg(side) {
            leg_joint[l.hip] = true;
        }
    }
    for j in 0..sk.len() {
        if let Some(p) = sk.parents()[j] {
            if leg_joint[p] {
                leg_joint[j] = true;
            }
        }
    }
    let rest = sk.rest();
    let ball_rest = leg.ball - rest[leg.ankle];
    let heel_rest = sk.sites()[leg.heel].rest;
    let rest_foot = leg.ball - heel_rest;
    let rest_shank = rest[leg.knee] - rest[leg.ankle];
    let rest_ankle = rest_shank.angle_between(rest_foot).to_degrees();
    let rest_pitch = {
        let (z, y) = sagittal(rest_foot);
        y.atan2(z).to_degrees()
    };
    let mut pose = Pose {
        root_position: DVec3::ZERO,
        local: Vec::new(),
    };
    let mut world = WorldPose::default();
    // Time-normalised steady left cycles.
    let cycles: Vec<(f64, f64)> = strikes
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|&(t0, t1)| t0 >= steady.0 && t1 <= steady.1)
        .collect();
    let mut curves = CycleMean::<6>::new(cycles, GRID, dt, n);
    // The pelvis's lowest point in each step, from half a step before its heel strike to
    // half a step after the next: the sample windows, in order of their first sample,
    // each with its lowest sample so far (height, time).
    let mut windows: Vec<(usize, usize, f64, (f64, f64))> = Vec::new();
    for w in all_strikes.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let half = 0.5 * (t1 - t0);
        if t0 - half < steady.0 || t1 > steady.1 {
            continue;
        }
        let (a, b) = (
            ((t0 - half) / dt).ceil() as usize,
            ((t1 - half) / dt) as usize,
        );
        windows.push((a, b.min(n - 1), t0, (f64::INFINITY, t0)));
    }
    let mut order: Vec<usize> = (0..windows.len()).collect();
    order.sort_by_key(|&k| windows[k].0);
    let (mut next_window, mut open): (usize, Vec<usize>) = (0, Vec::new());
    let (mut yaw, mut height) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    let mut prev: [Vec<DVec3>; 2] = [Vec::new(), Vec::new()];
    let mut worst = (0.0f64, String::new(), 0.0);
    for i in 0..n {
        if i % 256 == 0 && cancel.is_cancelled() {
            return None;
        }
        let t = i as f64 * dt;
        animator.world_at(sk, t, &mut pose, &mut world);
        visit(i, &world);
        let (h, k, a) = (
            world.pos[leg.hip],
            world.pos[leg.knee],
            world.pos[leg.ankle],
        );
        let heel = sk.site_world(leg.heel, &world);
        let ball = a + world.rot[leg.ankle] * ball_rest;
        let thigh = k - h;
        let foot = ball - heel;
        let (z, y) = sagittal(foot);
        // Right hip → left hip: +X is the figure's left, +Z the walking direction.
        let across = h - world.pos[right_leg.hip];
        curves.push(
            i,
            [
                (k - h).angle_between(a - k).to_degrees(),
                thigh.z.atan2(-thigh.y).to_degrees(),
                rest_ankle - (k - a).angle_between(foot).to_degrees(),
                y.atan2(z).to_degrees() - rest_pitch,
                across.y.atan2(across.x.hypot(across.z)).to_degrees(),
                across.z.atan2(across.x).to_degrees(),
            ],
        );
        let root = world.pos[0];
        if (steady.0..=steady.1).contains(&t) {
            let f = world.rot[0] * DVec3::Z;
            let v = f.x.atan2(f.z).to_degrees();
            yaw = (yaw.0.min(v), yaw.1.max(v));
            height = (height.0.min(root.y), height.1.max(root.y));
        }
        while next_window < order.len() && windows[order[next_window]].0 <= i {
            open.push(order[next_window]);
            next_window += 1;
        }
        open.retain(|&w| {
            let (_, b, _, best) = &mut windows[w];
            if i > *b {
                return false;
            }
            if root.y < best.0 {
                *best = (root.y, t);
            }
            true
        });
        if i >= 2 {
            for (j, name) in sk.names().iter().enumerate() {
                if !leg_joint[j] {
                    continue;
                }
                let v1 = (prev[1][j] - prev[0][j]) / dt;
                let v2 = (world.pos[j] - prev[1][j]) / dt;
                let jump = (v2 - v1).length();
                if jump > worst.0 {
                    worst = (jump, name.as_str().to_string(), t);
                }
            }
        }
        prev.swap(0, 1);
        prev[1].clone_from(&world.pos);
    }
    rep.max_velocity_jump = worst;
    let range = |(lo, hi): (f64, f64)| if hi >= lo { hi - lo } else { 0.0 };
    rep.pelvis_rotation_range = range(yaw);
    rep.pelvis_vertical_cm = 100.0 * range(height);
    let mut after = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, _, t0, best) in &windows {
        let p = 100.0 * (best.1 - t0) / tc;
        after = (after.0.min(p), after.1.max(p));
    }
    if after.0.is_finite() {
        rep.pelvis_min_after_strike_pct = after;
    }
    rep.cycles = curves.count();
    let Some(curves) = curves.means() else {
        return Some(rep);
    };

    let pct = |p: f64| ((p / 100.0) * (GRID - 1) as f64).round() as usize;
    let knee = &curves[0];
    rep.knee_heel_strike = knee[0];
    rep.knee_terminal = peak(knee, pct(94.0)..=GRID - 1, true).0;
    rep.knee_50 = knee[pct(50.0)];
    rep.knee_loading_peak = peak(knee, 0..=pct(30.0), true);
    let lp = pct(rep.knee_loading_peak.1);
    rep.knee_midstance_min = peak(knee, lp..=pct(50.0), false).0;
    rep.knee_swing_peak = peak(knee, pct(50.0)..=GRID - 1, true);
    let hip = &curves[1];
    let (lo, lo_pct) = peak(hip, 0..=GRID - 1, false);
    let (hi, _) = peak(hip, 0..=GRID - 1, true);
    rep.hip_range = hi - lo;
    rep.hip_extension_peak_pct = lo_pct;
    rep.hip_flexion_peak_pct = peak(hip, pct(60.0)..=GRID - 1, true).1;
    rep.knee_shape = shape(knee, &norm_column(NORMATIVE_CSV, 3));
    rep.hip_shape = shape(hip, &norm_column(NORMATIVE_CSV, 1));
    rep.ankle_shape = shape(&curves[2], &norm_column(NORMATIVE_CSV, 5));
    rep.foot_pitch_shape = shape(&curves[3], &norm_column(FOOT_PITCH_CSV, 1));
    rep.pelvis_obliquity_shape = shape(&curves[4], &norm_column(PELVIS_CSV, 1));
    rep.pelvis_rotation_shape = shape(&curves[5], &norm_column(PELVIS_CSV, 2));
    rep.curves = curves;
    Some(rep)
}

impl LegsReport {
    /// The measures as JSON members (no braces), units in the key names.
    pub fn json_members(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "\"cycles\":{},\"knee_heel_strike_deg\":{:.3},\"knee_terminal_swing_max_deg\":{:.3},\"knee_50_pct_deg\":{:.3},\"knee_loading_peak_deg\":{:.3},\"knee_loading_peak_pct\":{:.1},\"knee_midstance_min_deg\":{:.3},\"knee_swing_peak_deg\":{:.3},\"knee_swing_peak_pct\":{:.1}",
            self.cycles,
            self.knee_heel_strike,
            self.knee_terminal,
            self.knee_50,
            self.knee_loading_peak.0,
            self.knee_loading_peak.1,
            self.knee_midstance_min,
            self.knee_swing_peak.0,
            self.knee_swing_peak.1
        );
        for (name, sh) in [
            ("knee", self.knee_shape),
            ("hip", self.hip_shape),
            ("ankle", self.ankle_shape),
            ("foot_pitch", self.foot_pitch_shape),
            ("pelvis_obliquity", self.pelvis_obliquity_shape),
            ("pelvis_rotation", self.pelvis_rotation_shape),
        ] {
            let _ = write!(
                s,
                ",\"{name}_rmse_deg\":{:.3},\"{name}_offset_deg\":{:.3}",
                sh.rmse, sh.offset
            );
        }
        let _ = write!(
            s,
            ",\"hip_range_deg\":{:.3},\"hip_extension_peak_pct\":{:.1},\"hip_flexion_peak_pct\":{:.1},\"pelvis_rotation_range_deg\":{:.3},\"pelvis_vertical_cm\":{:.3},\"pelvis_min_after_strike_pct_min\":{:.2},\"pelvis_min_after_strike_pct_max\":{:.2},\"max_velocity_jump_m_per_s\":{:.5},\"max_velocity_jump_joint\":\"{}\",\"max_velocity_jump_t_s\":{:.4}",
            self.hip_range,
            self.hip_extension_peak_pct,
            self.hip_flexion_peak_pct,
            self.pelvis_rotation_range,
            self.pelvis_vertical_cm,
            self.pelvis_min_after_strike_pct.0,
            self.pelvis_min_after_strike_pct.1,
            self.max_velocity_jump.0,
            self.max_velocity_jump.1,
            self.max_velocity_jump.2
        );
        s
    }

    /// Human-readable lines.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        if self.cycles == 0 {
            let _ = writeln!(
                s,
                "legs (geometric)   n/a (no whole steady left cycle in the clip)"
            );
        } else {
            s.push_str(&self.cycle_text());
        }
        let _ = writeln!(
            s,
            "pelvis             rotation range {:.1}°, vertical {:.2} cm, lowest {:.1}–{:.1} % after heel strike",
            self.pelvis_rotation_range,
            self.pelvis_vertical_cm,
            self.pelvis_min_after_strike_pct.0,
            self.pelvis_min_after_strike_pct.1
        );
        let _ = writeln!(
            s,
            "leg velocity jump  {:8.4} m/s ({} at {:.3} s)",
            self.max_velocity_jump.0, self.max_velocity_jump.1, self.max_velocity_jump.2
        );
        s
    }

    /// The lines of the cycle measures.
    fn cycle_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "legs (geometric)   knee {:.1}° at heel strike, {:.1}° loading peak at {:.1} %, {:.1}° mid-stance min, {:.1}° at 50 %, {:.1}° swing peak at {:.1} %, ≤ {:.1}° at 94–100 %",
            self.knee_heel_strike,
            self.knee_loading_peak.0,
            self.knee_loading_peak.1,
            self.knee_midstance_min,
            self.knee_50,
            self.knee_swing_peak.0,
            self.knee_swing_peak.1,
            self.knee_terminal
        );
        let _ = writeln!(
            s,
            "                   hip (thigh from vertical) range {:.1}°, extension peak at {:.1} %, flexion peak at {:.1} %",
            self.hip_range, self.hip_extension_peak_pct, self.hip_flexion_peak_pct
        );
        let _ = writeln!(
            s,
            "                   shape RMSE (offset): knee {:.1}° ({:+.1}°), hip {:.1}° ({:+.1}°), ankle {:.1}° ({:+.1}°), foot pitch {:.1}° ({:+.1}°)",
            self.knee_shape.rmse,
            self.knee_shape.offset,
            self.hip_shape.rmse,
            self.hip_shape.offset,
            self.ankle_shape.rmse,
            self.ankle_shape.offset,
            self.foot_pitch_shape.rmse,
            self.foot_pitch_shape.offset
        );
        let _ = writeln!(
            s,
            "                   pelvis shape RMSE (offset): obliquity {:.1}° ({:+.1}°), rotation {:.1}° ({:+.1}°)",
            self.pelvis_obliquity_shape.rmse,
            self.pelvis_obliquity_shape.offset,
            self.pelvis_rotation_shape.rmse,
            self.pelvis_rotation_shape.offset
        );
        s
    }
}
