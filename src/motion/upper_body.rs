//! The upper body of the walk from published data: thorax, head, shoulders and elbows
//! driven by the gait phase along mean curves of real walkers.
//!
//! The curves are Van Criekinge et al. 2023's (Sci Data 10:852, CC0; see
//! `assets/gait/SOURCES.md`): thorax and head in the lab, shoulder flexion and abduction,
//! elbow flexion, on the 2 % cycle grid from the reference side's heel strike. They are
//! Plug-in-Gait angles, so strider keeps their **shapes and phases** (each curve becomes a
//! Fourier series of [`HARMONICS`] harmonics, smooth to every derivative) and chooses the
//! **offsets and gains for geometric angles** measured on the figure's own joint centres,
//! the way [`crate::analyze::upper`] measures them:
//! * trunk lean and obliquity: the thorax's excursions are applied to the spine joint and
//!   scaled by the figure's geometry so that the *trunk line* (hip midpoint → shoulder
//!   midpoint) shows the data's obliquity range and, sagittally, Chung et al. 2010's
//!   4.0° trunk range (the Plug-in-Gait thorax tilt range, 1.7°, is below what trunk
//!   lines of walkers show), about a nearly upright mean ([`TRUNK_LEAN_MEAN`]) whatever
//!   the figure's rest lean;
//! * thorax rotation: the lab curve as it is; the pelvis is the plan's, so the thorax −
//!   pelvis rotation follows whatever pelvis the plan gives;
//! * head: the lab curves' excursions (a stabilised head that partly follows the trunk);
//! * arm: the shoulder-flexion shape centred on the trunk line, its half range
//!   [`ARM_HALF_RANGE`] at the data's reference speed and growing with speed;
//! * elbow: the elbow-flexion shape from [`ELBOW_MIN`] (near straight at the back of the
//!   swing), its range growing with speed.
//!
//! Speed is non-dimensional: the walking speed over the speed of the data's intercept
//! (Froude number [`REF_FROUDE`] on a leg of 0.53 × height). Every excursion is multiplied
//! by the plan's activity, so starts and stops ease in and out and a figure standing still
//! holds its rest pose.

use glam::{DQuat, DVec3};

use crate::gait::WalkPlan;
use crate::hanim::JointName;
use crate::skeleton::{Side, Skeleton};

/// The upper-body curves shipped with strider (see `assets/gait/SOURCES.md`).
pub const UPPER_BODY_CSV: &str = include_str!("../../assets/gait/normative_upper_body.csv");

/// Harmonics kept of each curve (the source is a three-harmonic fit; the derived lab angles
/// carry a little of a fourth).
pub const HARMONICS: usize = 4;

/// Froude number of the data's intercept walker (see `assets/gait/SOURCES.md`).
pub const REF_FROUDE: f64 = 0.177;

/// Half range of the geometric arm swing (shoulder→elbow against the trunk line) at the
/// reference speed, degrees.
pub const ARM_HALF_RANGE: f64 = 21.0;

/// Geometric elbow flexion at the back of the swing, degrees.
pub const ELBOW_MIN: f64 = 4.0;

/// Range of the trunk line's lean over a stride at the reference speed, degrees (Chung et
/// al. 2010, J NeuroEng Rehabil 7:9: 4.0 ± 1.8°).
pub const TRUNK_LEAN_RANGE: f64 = 4.0;

/// Mean lean of the trunk line (hip midpoint → shoulder midpoint) while walking, degrees
/// from vertical, + forward: nearly upright, between the two motion-capture walkers (−0.5°
/// and −2.8° on their joint centres). The H-Anim 200x centres put the shoulders 6.6 cm
/// behind the hips, a trunk line 4.2° back at rest, which read as a figure leaning back.
/// (Leaning further forward would carry the head, a child of the spine in an LOA1 figure,
/// past the neck-line and head-over-shoulders targets.)
pub const TRUNK_LEAN_MEAN: f64 = -1.0;

/// Errors reading the upper-body curves. The shipped file always parses (a test holds
/// it): an error here is a bug.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UpperDataError {
    /// The file has no header line.
    #[error("upper-body data: empty file")]
    Empty,
    /// A column the walk needs is missing.
    #[error("upper-body data: no column `{0}`")]
    MissingColumn(String),
    /// A line does not have one number per column.
    #[error("upper-body data: line {0}: {1}")]
    BadLine(usize, String),
    /// The grid is not 0, 2, …, 100 %.
    #[error("upper-body data: the cycle grid is not 0, 2, ..., 100 %")]
    BadGrid,
}

/// Columns of the upper-body file, each a curve over the cycle grid (degrees).
#[derive(Debug, Clone, PartialEq)]
pub struct UpperBodyData {
    /// Column names, in file order.
    pub names: Vec<String>,
    /// `columns[c][i]`: column `c` at grid point `i` (cycle_pct = 2 i).
    pub columns: Vec<Vec<f64>>,
}

impl UpperBodyData {
    /// Parses the CSV text: a header of column names, then one row of numbers per 2 % of
    /// the cycle, 0 to 100 (51 rows; the first column is `cycle_pct`).
    pub fn parse(text: &str) -> Result<UpperBodyData, UpperDataError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or(UpperDataError::Empty)?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (i, line) in lines {
            let v: Vec<&str> = line.split(',').collect();
            if v.len() != names.len() {
                return Err(UpperDataError::BadLine(
                    i + 1,
                    format!("{} fields, expected {}", v.len(), names.len()),
                ));
            }
            for (c, x) in v.iter().enumerate() {
                let x: f64 = x.trim().parse().map_err(|_| {
                    UpperDataError::BadLine(i + 1, format!("`{}` is not a number", x.trim()))
                })?;
                if !x.is_finite() {
                    return Err(UpperDataError::BadLine(i + 1, "not finite".into()));
                }
                columns[c].push(x);
            }
        }
        let data = UpperBodyData { names, columns };
        let pct = data.column("cycle_pct")?;
        if pct.len() != 51 || pct.iter().enumerate().any(|(i, &p)| p != 2.0 * i as f64) {
            return Err(UpperDataError::BadGrid);
        }
        Ok(data)
    }

    /// The shipped curves.
    pub fn shipped() -> Result<UpperBodyData, UpperDataError> {
        UpperBodyData::parse(UPPER_BODY_CSV)
    }

    /// One column by name.
    pub fn column(&self, name: &str) -> Result<&[f64], UpperDataError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|c| self.columns[c].as_slice())
            .ok_or_else(|| UpperDataError::MissingColumn(name.to_string()))
    }

    /// One column as a periodic curve.
    pub fn curve(&self, name: &str) -> Result<CycleCurve, UpperDataError> {
        Ok(CycleCurve::fit(self.column(name)?))
    }
}

/// A periodic curve over the gait cycle: a Fourier series (mean, then a cosine and a sine
/// coefficient per harmonic), in the unit of its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleCurve {
    coef: Vec<f64>,
}

impl CycleCurve {
    /// Least-squares fit of [`HARMONICS`] harmonics to samples on a uniform grid from 0 to
    /// 100 % of the cycle, both ends included (the last sample, 100 % = 0 %, is dropped).
    pub fn fit(samples: &[f64]) -> CycleCurve {
        let n = samples.len().saturating_sub(1).max(1);
        let s = &samples[..n.min(samples.len())];
        let n = s.len().max(1) as f64;
        let mut coef = vec![0.0; 2 * HARMONICS + 1];
        coef[0] = s.iter().sum::<f64>() / n;
        for k in 1..=HARMONICS {
            let (mut a, mut b) = (0.0, 0.0);
            for (i, y) in s.iter().enumerate() {
                let (sn, cs) = (std::f64::consts::TAU * (k * i) as f64 / n).sin_cos();
                a += y * cs;
                b += y * sn;
            }
            coef[2 * k - 1] = 2.0 * a / n;
            coef[2 * k] = 2.0 * b / n;
        }
        CycleCurve { coef }
    }

    /// The value at `phase` cycles (any real; period 1).
    pub fn at(&self, phase: f64) -> f64 {
        let mut y = self.coef[0];
        let w = std::f64::consts::TAU * (phase - phase.floor());
        for k in 1..=HARMONICS {
            let (s, c) = (k as f64 * w).sin_cos();
            y += self.coef[2 * k - 1] * c + self.coef[2 * k] * s;
        }
        y
    }

    /// The mean over the cycle.
    pub fn mean(&self) -> f64 {
        self.coef[0]
    }

    /// Smallest and largest value, sampled at 1000 points over the cycle.
    pub fn range(&self) -> (f64, f64) {
        (0..1000)
            .map(|i| self.at(i as f64 / 1000.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// The same curve with every coefficient but the mean times `gain`, the mean moved to
    /// `mean` and the whole converted by `unit` (e.g. degrees to radians).
    fn shaped(&self, mean: f64, gain: f64, unit: f64) -> CycleCurve {
        let mut coef: Vec<f64> = self.coef.iter().map(|c| c * gain * unit).collect();
        coef[0] = mean * unit;
        CycleCurve { coef }
    }
}

/// One arm: its joints and rest geometry.
#[derive(Debug, Clone)]
struct Arm {
    shoulder: usize,
    elbow: usize,
    /// Phase shift of this side's curves, cycles (0 left, 0.5 right).
    shift: f64,
    /// +1 left, −1 right (abduction is about +Z for the left arm).
    sign: f64,
    /// Rest arm angle against the rest trunk line, sagittal, rad (+ forward).
    arm_rest: f64,
    /// Rest geometric elbow flexion, sagittal, rad.
    elbow_rest: f64,
}

/// The upper body of one walk: curves shaped for the figure and the walk's speed.
#[derive(Debug, Clone)]
pub(crate) struct UpperBody {
    spine: Option<usize>,
    head: Option<usize>,
    /// The head's ancestors from the root down.
    head_chain: Vec<usize>,
    arms: Vec<Arm>,
    /// The fraction of the trunk line (hip midpoint → shoulder midpoint) above the spine
    /// joint: the line turns by about this fraction of the spine's rotation, and by the
    /// rest of the pelvis's.
    lever: f64,
    /// What the trunk line must turn forward from its rest lean to lean
    /// [`TRUNK_LEAN_MEAN`] on average, rad.
    lean_offset: f64,
    /// The trunk line's lean and obliquity, and the thorax's rotation, in the lab,
    /// excursions (rad): tilt (+ forward), obliquity (+ left up), rotation (+ left
    /// forward), with the left side as reference.
    thorax: [CycleCurve; 3],
    /// Head in the lab, excursions (rad), same axes.
    head_curves: [CycleCurve; 3],
    /// Geometric arm angle against the trunk line (rad, + forward), left arm.
    arm: CycleCurve,
    /// Shoulder abduction excursion (rad), left arm.
    abduction: CycleCurve,
    /// Geometric elbow flexion (rad), left arm.
    elbow: CycleCurve,
}

/// Sagittal angle of a vector from straight down, rad (+ forward, +Z).
pub(crate) fn sagittal(v: DVec3) -> f64 {
    v.z.atan2(-v.y)
}

/// The route's part of the upper body's frames at an instant.
struct Turn {
    /// Heading of the route at the pelvis, now.
    pelvis: DQuat,
    /// Heading the trunk turns to (the route's, [`crate::gait::plan::TRUNK_LEAD`] ahead).
    trunk: DQuat,
    /// Heading the head turns to (the route's, [`crate::gait::plan::HEAD_LEAD`] ahead).
    head: DQuat,
    /// Lean into the turn, rad, + to the figure's left.
    lean: f64,
}

/// The rotation of yaw (about +Y), then obliquity (about +Z), then tilt (about +X), rad.
fn lab_rotation(tilt: f64, obliquity: f64, yaw: f64) -> DQuat {
    DQuat::from_rotation_y(yaw) * DQuat::from_rotation_z(obliquity) * DQuat::from_rotation_x(tilt)
}

impl UpperBody {
    /// Shapes the data for `skeleton` walking by `plan`.
    pub(crate) fn new(skeleton: &Skeleton, plan: &WalkPlan) -> Result<UpperBody, UpperDataError> {
        let data = UpperBodyData::shipped()?;
        let p = plan.params();
        let rest = skeleton.rest();
        let deg = 1f64.to_radians();
        let height = p.body_height;
        let v_ref = (REF_FROUDE * 9.81 * 0.53 * height).sqrt();
        let s = (p.velocity / v_ref).clamp(0.0, 2.5);
        let mid = |a: JointName, b: JointName| -> Option<DVec3> {
            Some(0.5 * (rest[skeleton.index_of(a)?] + rest[skeleton.index_of(b)?]))
        };
        let hips = mid(JointName::LHip, JointName::RHip).unwrap_or(rest[0]);
        let shoulders = mid(JointName::LShoulder, JointName::RShoulder);
        let spine = skeleton.index_of(JointName::Vl5);
        // The trunk line turns by this fraction of the spine joint's rotation.
        let lever = match (spine, shoulders) {
            (Some(sp), Some(sh)) => {
                let whole = (sh - hips).length();
                if whole > 1e-6 {
                    ((sh - rest[sp]).length() / whole).clamp(0.2, 1.0)
                } else {
                    1.0
                }
            }
            _ => 1.0,
        };
        let rest_lean = shoulders.map_or(0.0, |sh| {
            let v = sh - hips;
            v.z.atan2(v.y)
        });
        let lean_offset = TRUNK_LEAN_MEAN.to_radians() - rest_lean;
        let tilt = data.curve("thorax_tilt_deg")?;
        let (lo, hi) = tilt.range();
        let tilt_gain = TRUNK_LEAN_RANGE / (hi - lo).max(1e-6);
        let thorax = [
            tilt.shaped(0.0, tilt_gain, deg),
            data.curve("thorax_obliquity_deg")?.shaped(0.0, 1.0, deg),
            data.curve("thorax_rotation_deg")?.shaped(0.0, 1.0, deg),
        ];
        let head_curves = [
            data.curve("head_tilt_deg")?.shaped(0.0, 1.0, deg),
            data.curve("head_obliquity_deg")?.shaped(0.0, 1.0, deg),
            data.curve("head_rotation_deg")?.shaped(0.0, 1.0, deg),
        ];
        let flex = data.curve("shoulder_flex_deg")?;
        let (lo, hi) = flex.range();
        let arm_gain = ARM_HALF_RANGE * (0.35 + 0.65 * s) / (0.5 * (hi - lo)).max(1e-6);
        // Centred on the trunk line: the mean moves by the mid-range's offset from it.
        let arm = flex.shaped(flex.mean() - 0.5 * (lo + hi), arm_gain, deg);
        let abduction = data.curve("shoulder_abd_deg")?.shaped(0.0, 1.0, deg);
        let el = data.curve("elbow_flex_deg")?;
        let (lo, _) = el.range();
        let el_gain = 1.4 * (0.5 + 0.5 * s);
        let elbow = el.shaped(ELBOW_MIN + el_gain * (el.mean() - lo), el_gain, deg);
        let mut arms = Vec::new();
        for side in Side::BOTH {
            if let (Some(a), Some(sh)) = (skeleton.arm(side), shoulders) {
                let upper = rest[a.elbow] - rest[a.shoulder];
                let fore = rest[a.wrist] - rest[a.elbow];
                arms.push(Arm {
                    shoulder: a.shoulder,
                    elbow: a.elbow,
                    shift: if side == Side::Left { 0.0 } else { 0.5 },
                    sign: if side == Side::Left { 1.0 } else { -1.0 },
                    arm_rest: sagittal(upper) - sagittal(hips - sh),
                    elbow_rest: sagittal(fore) - sagittal(upper),
                });
            }
        }
        let head = skeleton.index_of(JointName::Skullbase);
        let head_chain = head
            .map(|h| {
                let mut chain = Vec::new();
                let mut j = skeleton.parents()[h];
                while let Some(p) = j {
                    chain.push(p);
                    j = skeleton.parents()[p];
                }
                chain.reverse();
                chain
            })
            .unwrap_or_default();
        Ok(UpperBody {
            spine,
            head,
            head_chain,
            arms,
            lever,
            lean_offset,
            thorax,
            head_curves,
            arm,
            abduction,
            elbow,
        })
    }

    /// Writes the spine, arms and head of the pose at `t` seconds into `local` (local joint
    /// rotations relative to rest), with the pelvis's world rotation `pelvis`.
    pub(crate) fn pose(&self, plan: &WalkPlan, t: f64, pelvis: DQuat, local: &mut [DQuat]) {
        let phase = plan.cycle_phase(t);
        let a = plan.activity(t);
        let [ti, ob, ro] = &self.thorax;
        // The trunk line follows the curves: the spine makes up for the pelvis's own tilt
        // and obliquity, which turn the line's lower part.
        // On a route the lab frame turns with the heading: the pelvis's part of it now,
        // the trunk's and the head's a little ahead (they lead into a turn), and the
        // trunk line and the head lean into the turn (obliquity is + to the right).
        let turn = (plan.route().is_some() || plan.has_turns()).then(|| Turn {
            pelvis: DQuat::from_rotation_y(plan.heading(t, 0.0)),
            trunk: DQuat::from_rotation_y(plan.heading(t, crate::gait::plan::TRUNK_LEAD)),
            head: DQuat::from_rotation_y(plan.heading(t, crate::gait::plan::HEAD_LEAD)),
            lean: plan.lean(t),
        });
        let up = match &turn {
            Some(turn) => turn.pelvis.inverse() * pelvis * DVec3::Y,
            None => pelvis * DVec3::Y,
        };
        let (p_tilt, p_obl) = (up.z.atan2(up.y), (-up.x).atan2(up.y));
        let k = 1.0 - self.lever;
        let lean = turn.as_ref().map_or(0.0, |turn| turn.lean);
        let ground = plan.ground_pitch(t);
        let mut thorax = lab_rotation(
            (a * (self.lean_offset + ti.at(phase)) + ground - k * p_tilt) / self.lever,
            (a * ob.at(phase) - lean - k * p_obl) / self.lever,
            -a * ro.at(phase),
        );
        if let Some(turn) = &turn {
            thorax = turn.trunk * thorax;
        }
        if let Some(spine) = self.spine {
            local[spine] = (pelvis.inverse() * thorax).normalize();
        }
        let abduct = 6f64.to_radians();
        for arm in &self.arms {
            let ph = phase + arm.shift;
            let target = self.arm.at(ph) - arm.arm_rest;
            let abd = abduct + a * self.abduction.at(ph);
            // Negative x swings the arm (and the forearm) forward.
            local[arm.shoulder] =
                DQuat::from_rotation_z(arm.sign * abd) * DQuat::from_rotation_x(-a * target);
            local[arm.elbow] = DQuat::from_rotation_x(-a * (self.elbow.at(ph) - arm.elbow_rest));
        }
        if let Some(head) = self.head {
            let [ti, ob, ro] = &self.head_curves;
            let world = match &turn {
                Some(turn) => {
                    turn.head
                        * lab_rotation(a * ti.at(phase), a * ob.at(phase) - lean, -a * ro.at(phase))
                }
                None => lab_rotation(a * ti.at(phase), a * ob.at(phase), -a * ro.at(phase)),
            };
            let mut parent_world = DQuat::IDENTITY;
            for &p in &self.head_chain {
                parent_world *= local[p];
            }
            local[head] = (parent_world.inverse() * world).normalize();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_curves_parse_with_every_column_the_walk_needs() {
        let d = UpperBodyData::shipped().expect("shipped data");
        for c in [
            "thorax_tilt_deg",
            "thorax_obliquity_deg",
            "thorax_rotation_deg",
            "shoulder_flex_deg",
            "shoulder_abd_deg",
            "elbow_flex_deg",
            "head_tilt_deg",
            "head_obliquity_deg",
            "head_rotation_deg",
        ] {
            assert_eq!(d.column(c).expect(c).len(), 51, "{c}");
        }
    }

    #[test]
    fn the_parser_names_what_is_wrong() {
        assert_eq!(UpperBodyData::parse(""), Err(UpperDataError::Empty));
        assert!(matches!(
            UpperBodyData::parse("cycle_pct,a\n0,1\n2\n"),
            Err(UpperDataError::BadLine(3, _))
        ));
        assert!(matches!(
            UpperBodyData::parse("cycle_pct,a\n0,x\n"),
            Err(UpperDataError::BadLine(2, _))
        ));
        assert_eq!(
            UpperBodyData::parse("cycle_pct,a\n0,1\n2,1\n"),
            Err(UpperDataError::BadGrid)
        );
        let rows: String = (0..51).map(|i| format!("{},1\n", 2 * i)).collect();
        let d = UpperBodyData::parse(&format!("cycle_pct,a\n{rows}")).expect("grid");
        assert_eq!(
            d.column("b"),
            Err(UpperDataError::MissingColumn("b".into()))
        );
    }

    #[test]
    fn a_cycle_curve_reproduces_its_samples_and_is_periodic() {
        let d = UpperBodyData::shipped().expect("shipped data");
        for (name, col) in d.names.iter().zip(&d.columns).skip(1) {
            let c = CycleCurve::fit(col);
            for (i, &y) in col.iter().enumerate() {
                let e = (c.at(i as f64 / 50.0) - y).abs();
                // Two decimals in the file and the harmonics kept.
                assert!(e < 0.02, "{name} at {} %: {e}", 2 * i);
            }
            assert!((c.at(0.3) - c.at(1.3)).abs() < 1e-9, "{name}");
            assert!((c.at(-0.2) - c.at(0.8)).abs() < 1e-9, "{name}");
        }
    }
}
