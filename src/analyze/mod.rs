//! Gait analysis of a scene's motion, measured on the posed figure frame by frame (not
//! read back from the plan), the way a motion-capture lab would measure a walker.
//!
//! Contact is detected from the feet's heel, ball and toe points: a foot is on the ground
//! while one of them is within [`CONTACT_HEIGHT`] of it. Events are located between frames
//! by linear interpolation of the lowest point's height.

mod json;
pub mod legs;
mod norms;
pub mod upper;

use std::fmt::Write as _;

use glam::DVec3;

use crate::motion::Animator;
use crate::scene::Scene;
use crate::skeleton::{Pose, Side, Skeleton, WorldPose};

/// A foot point this close to the ground (m) counts as touching it.
pub const CONTACT_HEIGHT: f64 = 0.0005;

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
    let animator = Animator::build(scene, &crate::pipeline::Cancel::new())
        .map_err(|_| AnalyzeError::NoWalk)?;
    analyze_with(scene, &animator, samples_per_frame)
}

/// As [`analyze`], with the scene's motion already built.
pub fn analyze_with(
    scene: &Scene,
    animator: &Animator,
    samples_per_frame: usize,
) -> Result<GaitReport, AnalyzeError> {
    let plan = animator.plan().ok_or(AnalyzeError::NoWalk)?;
    let tc = plan.params().t_cycle;
    if scene.duration < 2.0 * tc {
        return Err(AnalyzeError::TooShort(2.0 * tc));
    }
    let sk = &scene.skeleton;
    let rate = scene.fps * samples_per_frame.max(1) as f64;
    let n = (scene.duration * rate).round() as usize;
    let dt = 1.0 / rate;
    let mut pose = Pose {
        root_position: DVec3::ZERO,
        local: Vec::new(),
    };
    let mut world = WorldPose::default();
    let mut low: [Vec<f64>; 2] = [Vec::with_capacity(n), Vec::with_capacity(n)];
    let mut points: [Vec<[DVec3; 3]>; 2] = [Vec::with_capacity(n), Vec::with_capacity(n)];
    let mut root = Vec::with_capacity(n);
    let mut knee = Vec::with_capacity(n);
    let mut hip = Vec::with_capacity(n);
    let mut joints: Vec<Vec<DVec3>> = Vec::with_capacity(n);
    let mut upper = upper::UpperSampler::new(sk);
    let legs = [sk.leg(Side::Left), sk.leg(Side::Right)];
    let Some(lleg) = legs[0] else {
        return Err(AnalyzeError::NoWalk);
    };
    for i in 0..n {
        let t = i as f64 * dt;
        animator.world_at(sk, t, &mut pose, &mut world);
        for side in Side::BOTH {
            let pts = foot_points(sk, &world, side).unwrap_or([DVec3::ZERO; 3]);
            low[side.index()].push(pts.iter().map(|p| p.y).fold(f64::INFINITY, f64::min));
            points[side.index()].push(pts);
        }
        root.push(world.pos[0]);
        let (h, k, a) = (
            world.pos[lleg.hip],
            world.pos[lleg.knee],
            world.pos[lleg.ankle],
        );
        knee.push(flexion(h, k, a));
        // Hip flexion: the thigh in the pelvis's sagittal plane, positive forward.
        let thigh = world.rot[0].inverse() * (k - h);
        hip.push(thigh.z.atan2(-thigh.y).to_degrees());
        joints.push(world.pos.clone());
        upper.push(&world);
    }
    let mut rep = GaitReport {
        frames: n,
        ..GaitReport::default()
    };
    // Contact intervals per foot.
    let mut contact_frac = [0.0; 2];
    let mut both = 0usize;
    let mut counted = 0usize;
    // Cycle measures come from steady walking only: not the first and last cycle of the
    // scene (a lab discards those too), nor a start from standing or a stop.
    let (s0, s1) = plan.steady_span();
    let (steady_a, steady_b) = (s0.max(tc), s1.min(scene.duration - tc));
    let steady_t = |t: f64| t >= steady_a && t <= steady_b;
    let steady = |i: usize| steady_t(i as f64 * dt);
    for (i, (&lo_l, &lo_r)) in low[0].iter().zip(low[1].iter()).enumerate() {
        if !steady(i) {
            continue;
        }
        counted += 1;
        let l = lo_l <= CONTACT_HEIGHT;
        let r = lo_r <= CONTACT_HEIGHT;
        contact_frac[0] += f64::from(u8::from(l));
        contact_frac[1] += f64::from(u8::from(r));
        if l && r {
            both += 1;
        }
    }
    let counted_f = counted.max(1) as f64;
    rep.double_support_pct = 100.0 * both as f64 / counted_f;
    rep.double_support_s = rep.double_support_pct / 200.0 * tc;
    let mut lowest = f64::INFINITY;
    for side in Side::BOTH {
        let s = side.index();
        let foot = &mut rep.feet[s];
        foot.stance_pct = 100.0 * contact_frac[s] / counted_f;
        for i in 1..n {
            let (a, b) = (low[s][i - 1], low[s][i]);
            if a > CONTACT_HEIGHT && b <= CONTACT_HEIGHT {
                let f = (a - CONTACT_HEIGHT) / (a - b);
                foot.heel_strikes.push((i as f64 - 1.0 + f) * dt);
            }
        }
        // Slide: for every pair of frames where a point is on the ground in both, its
        // horizontal travel, summed over one stance.
        let mut slide = 0.0f64;
        let mut worst = 0.0f64;
        for i in 1..n {
            let on = low[s][i] <= CONTACT_HEIGHT;
            if !on {
                worst = worst.max(slide);
                slide = 0.0;
                continue;
            }
            for (p, q) in points[s][i - 1].iter().zip(points[s][i].iter()) {
                if p.y <= CONTACT_HEIGHT && q.y <= CONTACT_HEIGHT {
                    slide += ((q.x - p.x).powi(2) + (q.z - p.z).powi(2)).sqrt() / 3.0;
                }
            }
        }
        foot.max_slide_mm = worst.max(slide) * 1000.0;
        let rest_toe = 0.0;
        let mut toe_max = f64::NEG_INFINITY;
        let mut clear = f64::INFINITY;
        let mut i = 0;
        while i < n {
            if low[s][i] <= CONTACT_HEIGHT {
                i += 1;
                continue;
            }
            let start = i;
            while i < n && low[s][i] > CONTACT_HEIGHT {
                i += 1;
            }
            if start == 0 || i == n {
                continue;
            }
            let len = i - start;
            for j in start..i {
                toe_max = toe_max.max(points[s][j][2].y - rest_toe);
                let frac = (j - start) as f64 / len as f64;
                if (0.25..=0.75).contains(&frac) {
                    clear = clear.min(low[s][j]);
                }
            }
        }
        foot.toe_rise = toe_max.is_finite().then_some(toe_max);
        foot.min_swing_clearance = clear.is_finite().then_some(clear);
        lowest = lowest.min(low[s].iter().copied().fold(f64::INFINITY, f64::min));
    }
    rep.lowest_foot_mm = lowest * 1000.0;
    rep.stance_pct = 0.5 * (rep.feet[0].stance_pct + rep.feet[1].stance_pct);
    // Cadence and step length from heel strikes of both feet in steady walking.
    let mut strikes: Vec<(f64, usize)> = Vec::new();
    for s in 0..2 {
        for &t in &rep.feet[s].heel_strikes {
            if t >= (0.5 * tc).max(s0) && t <= (scene.duration - 0.5 * tc).min(s1) {
                strikes.push((t, s));
            }
        }
    }
    strikes.sort_by(|a, b| a.0.total_cmp(&b.0));
    if strikes.len() >= 3 {
        let span = strikes[strikes.len() - 1].0 - strikes[0].0;
        rep.cadence = 60.0 * (strikes.len() - 1) as f64 / span;
        // Step length: heel positions at consecutive opposite heel strikes.
        let heel_z = |t: f64, s: usize| {
            let i = ((t / dt).round() as usize).min(n - 1);
            points[s][i][0].z
        };
        let mut total = 0.0;
        let mut count = 0;
        for w in strikes.windows(2) {
            if w[0].1 != w[1].1 {
                total += heel_z(w[1].0, w[1].1) - heel_z(w[0].0, w[0].1);
                count += 1;
            }
        }
        rep.step_length = total / count.max(1) as f64;
    }
    let steady_range: Vec<usize> = (0..n).filter(|&i| steady(i)).collect();
    if let (Some(&a), Some(&b)) = (steady_range.first(), steady_range.last()) {
        rep.speed = (root[b].z - root[a].z) / ((b - a) as f64 * dt);
        let ys = steady_range.iter().map(|&i| root[i].y);
        let xs = steady_range.iter().map(|&i| root[i].x);
        let range = |it: &mut dyn Iterator<Item = f64>| {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in it {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            hi - lo
        };
        rep.pelvis_vertical_cm = 100.0 * range(&mut ys.into_iter());
        rep.pelvis_lateral_cm = 100.0 * range(&mut xs.into_iter());
    }
    // Time-normalised left cycles, averaged.
    let hs: Vec<f64> = rep.feet[0].heel_strikes.clone();
    let mut kc = vec![0.0; 51];
    let mut hc = vec![0.0; 51];
    let mut cycles = 0;
    for w in hs.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        if !(t0 >= s0 && t1 <= s1) {
            continue;
        }
        for (j, (kv, hv)) in kc.iter_mut().zip(hc.iter_mut()).enumerate() {
            let t = t0 + (t1 - t0) * j as f64 / 50.0;
            let x = t / dt;
            let i = (x.floor() as usize).min(n - 2);
            let f = x - i as f64;
            *kv += knee[i] * (1.0 - f) + knee[i + 1] * f;
            *hv += hip[i] * (1.0 - f) + hip[i + 1] * f;
        }
        cycles += 1;
    }
    if cycles > 0 {
        for v in kc.iter_mut().chain(hc.iter_mut()) {
            *v /= cycles as f64;
        }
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
    }
    rep.knee_curve = kc;
    rep.hip_curve = hc;
    // Velocity jumps: the change of each joint's velocity between consecutive frames.
    let mut worst = (0.0f64, String::new());
    let mut all = Vec::new();
    for i in 2..n {
        for (j, name) in sk.names().iter().enumerate() {
            let v1 = (joints[i - 1][j] - joints[i - 2][j]) / dt;
            let v2 = (joints[i][j] - joints[i - 1][j]) / dt;
            let jump = (v2 - v1).length();
            all.push(jump);
            if jump > worst.0 {
                worst = (jump, name.as_str().to_string());
            }
        }
    }
    all.sort_by(f64::total_cmp);
    rep.typical_velocity_jump = all.get(all.len() / 2).copied().unwrap_or(0.0);
    rep.max_velocity_jump = worst;
    rep.steady_span = (steady_a, steady_b);
    rep.upper = upper.finish(sk, dt, &steady, &rep.feet[0].heel_strikes, (s0, s1));
    let all_strikes: Vec<f64> = strikes.iter().map(|s| s.0).collect();
    rep.legs = legs::measure(
        scene,
        animator,
        rate,
        (steady_a, steady_b),
        &rep.feet[0].heel_strikes,
        &all_strikes,
    );
    // Standing still: every joint within STILL of the first (last) sample.
    let near = |a: &[DVec3], b: &[DVec3]| a.iter().zip(b).all(|(p, q)| p.distance(*q) <= STILL);
    if let (Some(first), Some(last)) = (joints.first(), joints.last()) {
        let moved = joints.iter().position(|j| !near(j, first)).unwrap_or(n);
        rep.still_at_start = moved.saturating_sub(1) as f64 * dt;
        let moved = joints
            .iter()
            .rposition(|j| !near(j, last))
            .map_or(0, |i| i + 1);
        rep.still_at_end = (n - 1).saturating_sub(moved) as f64 * dt;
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
        let _ = write!(s, ",\"legs\":{{{}}}}}", self.legs.json_members());
        s
    }

    /// A human-readable report.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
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
        s
    }
}
