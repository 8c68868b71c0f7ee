//! The data `strider plot` draws, computed from the scene's walk: the ankle curves of the
//! walk plan (Fig. 1 of the paper) and the knee and hip flexion, the trunk lean, the arm and
//! the elbow, the ankle, the foot pitch and the pelvis of the posed figure against the
//! normative curves.

use crate::analyze;
use crate::gait::{Contact, WalkPlan};
use crate::motion::{upper_body, Animator};
use crate::scene::Scene;
use crate::skeleton::Side;

use super::error::PlotError;
use super::sizes::{CYCLES, SAMPLE_RATE};

/// One ankle's curves, sampled at the times of [`AnkleSeries::time`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AnkleCurves {
    /// Forward (world z) position of the ankle joint centre, m.
    pub z: Vec<f64>,
    /// Forward velocity by central differences of `z`, m/s.
    pub velocity: Vec<f64>,
    /// Distance travelled since the first sample, `z − z(t0)`, m.
    pub distance: Vec<f64>,
    /// The foot's phase at each sample.
    pub contact: Vec<Contact>,
}

/// The data of the ankle figures (Fig. 1 of the paper).
#[derive(Debug, Clone, PartialEq)]
pub struct AnkleSeries {
    /// Sample times, s, from 0 every `1 / SAMPLE_RATE` over [`CYCLES`] cycles.
    pub time: Vec<f64>,
    /// Left then right ankle.
    pub feet: [AnkleCurves; 2],
    /// Cycle duration, s.
    pub t_cycle: f64,
    /// Stance duration, s.
    pub t_stance: f64,
    /// Walking speed, m/s.
    pub velocity: f64,
}

fn walk_plan(animator: &Animator) -> Result<&WalkPlan, PlotError> {
    animator.plan().ok_or(PlotError::NoWalk)
}

/// Samples both ankles of the scene's walk plan at [`SAMPLE_RATE`] over the first
/// [`CYCLES`] gait cycles (t = 0 is the left heel strike).
pub fn ankle_series(scene: &Scene) -> Result<AnkleSeries, PlotError> {
    if scene.walk.is_none() {
        return Err(PlotError::NoWalk);
    }
    let animator = Animator::build(scene, &crate::pipeline::Cancel::current())?;
    Ok(plan_series(walk_plan(&animator)?))
}

fn plan_series(plan: &WalkPlan) -> AnkleSeries {
    let p = plan.params();
    let h = 1.0 / SAMPLE_RATE;
    let n = (CYCLES * p.t_cycle * SAMPLE_RATE).round() as usize + 1;
    let time: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
    let feet = Side::BOTH.map(|side| {
        let z_at = |t: f64| plan.foot(side, t).ankle.z;
        // Positions from one sample before to one after, for central differences.
        let zs: Vec<f64> = (0..n + 2).map(|i| z_at((i as f64 - 1.0) * h)).collect();
        let z: Vec<f64> = zs[1..=n].to_vec();
        let velocity = (1..=n)
            .map(|i| (zs[i + 1] - zs[i - 1]) / (2.0 * h))
            .collect();
        let distance = z.iter().map(|v| v - z[0]).collect();
        let contact = time.iter().map(|&t| plan.foot(side, t).contact).collect();
        AnkleCurves {
            z,
            velocity,
            distance,
            contact,
        }
    });
    AnkleSeries {
        time,
        feet,
        t_cycle: p.t_cycle,
        t_stance: p.t_stance,
        velocity: p.velocity,
    }
}

/// One joint's flexion over the normalised gait cycle, with the normative curves.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct JointCurves {
    /// The walk's samples' positions in the cycle, % from heel strike.
    pub pct: Vec<f64>,
    /// The walk's flexion at `pct`, degrees.
    pub walk: Vec<f64>,
    /// The normative samples' positions in the cycle, %.
    pub norm_pct: Vec<f64>,
    /// Normative mean flexion at `norm_pct`, degrees.
    pub mean: Vec<f64>,
    /// Normative standard deviation at `norm_pct`, degrees.
    pub sd: Vec<f64>,
}

/// Everything the figures show.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct WalkCurves {
    /// The ankle figures' data.
    pub ankles: AnkleSeries,
    /// Left knee flexion.
    pub knee: JointCurves,
    /// Left hip flexion.
    pub hip: JointCurves,
    /// Trunk lean (hip midpoint → shoulder midpoint from vertical, + forward).
    pub trunk: JointCurves,
    /// Left arm (shoulder → elbow) against the trunk line, + forward.
    pub shoulder: JointCurves,
    /// Left elbow flexion.
    pub elbow: JointCurves,
    /// Left ankle dorsiflexion (0 at rest).
    pub ankle: JointCurves,
    /// Left hind-foot pitch (0 flat, + toe up).
    pub foot_pitch: JointCurves,
    /// Pelvis obliquity (+ left side up).
    pub pelvis_obliquity: JointCurves,
    /// Pelvis rotation (+ left side forward).
    pub pelvis_rotation: JointCurves,
    /// Toe-off, % of the cycle (the walk plan's stance over its cycle).
    pub toe_off: f64,
}

/// Computes the curves of the scene's walk: the ankles from the walk plan, the knee and
/// hip measured on the posed figure by [`crate::analyze`] (sampled at ≥ 120 Hz).
pub(super) fn walk_curves(scene: &Scene) -> Result<WalkCurves, PlotError> {
    if scene.walk.is_none() {
        return Err(PlotError::NoWalk);
    }
    let animator = Animator::build(scene, &crate::pipeline::Cancel::current())?;
    let plan = walk_plan(&animator)?;
    let ankles = plan_series(plan);
    // Sample the figure at ≥ 120 Hz so events and curves are well resolved.
    let per_frame = (120.0 / scene.fps).ceil().max(1.0) as usize;
    let report = analyze::analyze_with(scene, &animator, per_frame)?;
    let toe_off = 100.0 * plan.params().t_stance / plan.params().t_cycle;
    let norm = analyze::normative();
    let pct: Vec<f64> = (0..report.knee_curve.len())
        .map(|i| 100.0 * i as f64 / (report.knee_curve.len().max(2) - 1) as f64)
        .collect();
    let knee = JointCurves {
        pct: pct.clone(),
        walk: report.knee_curve.clone(),
        norm_pct: norm.iter().map(|s| s.pct).collect(),
        mean: norm.iter().map(|s| s.knee).collect(),
        sd: norm.iter().map(|s| s.knee_sd).collect(),
    };
    let hip = JointCurves {
        pct,
        walk: report.hip_curve.clone(),
        norm_pct: norm.iter().map(|s| s.pct).collect(),
        mean: norm.iter().map(|s| s.hip).collect(),
        sd: norm.iter().map(|s| s.hip_sd).collect(),
    };
    let upper = upper_norms(&report)?;
    let [trunk, shoulder, elbow] = upper;
    let [ankle, foot_pitch, pelvis_obliquity, pelvis_rotation] = leg_norms(&report);
    Ok(WalkCurves {
        ankles,
        knee,
        hip,
        trunk,
        shoulder,
        elbow,
        ankle,
        foot_pitch,
        pelvis_obliquity,
        pelvis_rotation,
        toe_off,
    })
}

/// The ankle, foot-pitch and pelvis figures' curves: the walk's, measured on the posed
/// figure by [`crate::analyze::legs`], against the normative means of
/// `assets/gait/SOURCES.md` (the ankle with WBDS's ±1 SD; the foot pitch and pelvis files
/// have no SD the project may ship, so those bands are empty).
fn leg_norms(report: &analyze::GaitReport) -> [JointCurves; 4] {
    use analyze::legs::{norm_column, FOOT_PITCH_CSV, PELVIS_CSV};
    let norm_pct: Vec<f64> = (0..51).map(|i| 2.0 * i as f64).collect();
    let c = &report.legs.curves;
    let curve = |k: usize, mean: Vec<f64>, sd: Vec<f64>| {
        let walk = c[k].clone();
        JointCurves {
            pct: (0..walk.len())
                .map(|i| 100.0 * i as f64 / (walk.len().max(2) - 1) as f64)
                .collect(),
            walk,
            norm_pct: norm_pct.clone(),
            sd: if sd.is_empty() {
                vec![0.0; mean.len()]
            } else {
                sd
            },
            mean,
        }
    };
    [
        curve(
            2,
            norm_column(analyze::NORMATIVE_CSV, 5),
            norm_column(analyze::NORMATIVE_CSV, 6),
        ),
        curve(3, norm_column(FOOT_PITCH_CSV, 1), Vec::new()),
        curve(4, norm_column(PELVIS_CSV, 1), Vec::new()),
        curve(5, norm_column(PELVIS_CSV, 2), Vec::new()),
    ]
}

/// The upper-body figures' curves: the walk's (measured by [`crate::analyze::upper`]) and
/// Van Criekinge et al. 2023's mean curves (Plug-in-Gait) with offsets for geometric
/// angles: the thorax tilt's excursion about the walk's mean lean, with a band of ±1 SD of
/// the trunk's sagittal range (Chung et al. 2010: 4.0 ± 1.8°, the band scales the
/// excursion by 1 ± 1.8 / 4.0); the shoulder flexion centred on the trunk line; the elbow
/// flexion from [`upper_body::ELBOW_MIN`]. The source gives no between-subject SD for the
/// arm: those bands are empty.
fn upper_norms(report: &analyze::GaitReport) -> Result<[JointCurves; 3], PlotError> {
    let data = upper_body::UpperBodyData::shipped()
        .map_err(|e| PlotError::Motion(crate::motion::MotionError::Data(e)))?;
    let col = |name: &str| {
        data.column(name)
            .map(<[f64]>::to_vec)
            .map_err(|e| PlotError::Motion(crate::motion::MotionError::Data(e)))
    };
    let norm_pct: Vec<f64> = (0..51).map(|i| 2.0 * i as f64).collect();
    let walk_pct = |v: &[f64]| -> Vec<f64> {
        (0..v.len())
            .map(|i| 100.0 * i as f64 / (v.len().max(2) - 1) as f64)
            .collect()
    };
    let u = &report.upper;
    let mean_of = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let range_of = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            })
    };
    // Trunk: the thorax tilt's excursion about the walk's mean lean.
    let tilt = col("thorax_tilt_deg")?;
    let tm = mean_of(&tilt[..50]);
    let walk_mean = if u.trunk_lean_curve.is_empty() {
        0.0
    } else {
        mean_of(&u.trunk_lean_curve[..u.trunk_lean_curve.len() - 1])
    };
    let trunk = JointCurves {
        pct: walk_pct(&u.trunk_lean_curve),
        walk: u.trunk_lean_curve.clone(),
        norm_pct: norm_pct.clone(),
        mean: tilt.iter().map(|v| walk_mean + v - tm).collect(),
        sd: tilt.iter().map(|v| (v - tm).abs() * 1.8 / 4.0).collect(),
    };
    let flex = col("shoulder_flex_deg")?;
    let (lo, hi) = range_of(&flex);
    let shoulder = JointCurves {
        pct: walk_pct(&u.arm_curve),
        walk: u.arm_curve.clone(),
        norm_pct: norm_pct.clone(),
        mean: flex.iter().map(|v| v - 0.5 * (lo + hi)).collect(),
        sd: vec![0.0; flex.len()],
    };
    let el = col("elbow_flex_deg")?;
    let (lo, _) = range_of(&el);
    let elbow = JointCurves {
        pct: walk_pct(&u.elbow_curve),
        walk: u.elbow_curve.clone(),
        norm_pct,
        mean: el.iter().map(|v| upper_body::ELBOW_MIN + v - lo).collect(),
        sd: vec![0.0; el.len()],
    };
    Ok([trunk, shoulder, elbow])
}
