//! Locomotion parameters and the paper's timing laws (Bruderlin and Calvert 1989, as used
//! by Memişoğlu et al. §4.2).
//!
//! ```text
//! velocity     = step_length × step_frequency        (frequency in steps/s)
//! step_length  = 0.004 × step_frequency × body_height (frequency in steps/min)
//! t_cycle      = 2 × t_step = 2 / step_frequency
//! t_step       = t_stance − t_ds = t_swing + t_ds
//! t_ds         = (−0.0016 × step_frequency + 0.2908) × t_cycle   (steps/min)
//! ```

use super::transition::Timeline;
use crate::scene::WalkSpec;

/// The highest step frequency the laws allow, steps/min (paper: above it, not a walk).
pub const MAX_STEP_FREQUENCY: f64 = 182.0;

/// Default velocity when a `<walk>` gives none of velocity, step length or frequency, m/s.
pub const DEFAULT_VELOCITY: f64 = 1.3;

/// Default pelvic rotation amplitude, degrees (Saunders et al.).
pub const DEFAULT_PELVIC_ROTATION: f64 = 3.0;

/// Default pelvic tilt (list) amplitude, degrees (the paper).
pub const DEFAULT_PELVIC_TILT: f64 = 5.0;

/// Default lateral pelvic displacement, peak to peak, as a fraction of body height
/// (4.5 cm for a 1.75 m figure: Saunders et al.'s "about 4.5 cm").
pub const DEFAULT_LATERAL_FRACTION: f64 = 0.045 / 1.75;

/// Relative disagreement tolerated between velocity, step length and frequency when all
/// three are given (their own rounding).
pub const CONSISTENCY_TOLERANCE: f64 = 0.005;

/// Fully resolved walk parameters. Times in seconds, lengths in metres, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitParams {
    /// Body height, m.
    pub body_height: f64,
    /// Mean forward speed, m/s.
    pub velocity: f64,
    /// Step length (heel strike to opposite heel strike), m.
    pub step_length: f64,
    /// Step frequency, steps/min.
    pub step_frequency: f64,
    /// Gait cycle (stride) time, s.
    pub t_cycle: f64,
    /// Step time, s: half a cycle.
    pub t_step: f64,
    /// One double-support period, s (there are two per cycle).
    pub t_ds: f64,
    /// Stance time of one foot, s.
    pub t_stance: f64,
    /// Swing time of one foot, s.
    pub t_swing: f64,
    /// Pelvic rotation amplitude about the vertical, rad.
    pub pelvic_rotation: f64,
    /// Pelvic tilt (list) amplitude about the forward axis, rad.
    pub pelvic_tilt: f64,
    /// Lateral pelvic displacement, peak to peak, m.
    pub lateral_displacement: f64,
    /// Standing start: when the figure starts to move, scene s (`None`: steady from frame 0).
    pub start_at: Option<f64>,
    /// Stop: from when the figure comes to a stop, scene s (`None`: it walks on).
    pub stop_at: Option<f64>,
}

/// A walk that the laws cannot produce. The message names the parameters and the range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct GaitError(pub String);

fn fmt(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

impl GaitParams {
    /// Resolves a `<walk>` for a figure `body_height` metres tall: any consistent subset of
    /// velocity, step length and step frequency; the rest follows from the laws.
    pub fn resolve(spec: &WalkSpec, body_height: f64) -> Result<GaitParams, GaitError> {
        let h = body_height;
        let (v, l, f) = match (spec.velocity, spec.step_length, spec.step_frequency) {
            (None, None, None) => {
                let v = DEFAULT_VELOCITY;
                let f = (15000.0 * v / h).sqrt();
                (v, 60.0 * v / f, f)
            }
            // velocity = 0.004 f H · f / 60  ⇒  f = sqrt(15000 v / H)
            (Some(v), None, None) => {
                let f = (15000.0 * v / h).sqrt();
                (v, 60.0 * v / f, f)
            }
            (None, Some(l), None) => {
                let f = l / (0.004 * h);
                (l * f / 60.0, l, f)
            }
            (None, None, Some(f)) => {
                let l = 0.004 * f * h;
                (l * f / 60.0, l, f)
            }
            (Some(v), Some(l), None) => (v, l, 60.0 * v / l),
            (Some(v), None, Some(f)) => (v, 60.0 * v / f, f),
            (None, Some(l), Some(f)) => (l * f / 60.0, l, f),
            (Some(v), Some(l), Some(f)) => {
                let implied = l * f / 60.0;
                if ((implied - v) / v).abs() > CONSISTENCY_TOLERANCE {
                    return Err(GaitError(format!(
                        "walk parameters contradict each other: velocity = {} m/s, but step-length × step-frequency = {} m × {} steps/min = {} m/s (velocity = step-length × step-frequency / 60); give any two of velocity, step-length and step-frequency, or three that agree within {} %",
                        fmt(v),
                        fmt(l),
                        fmt(f),
                        fmt(implied),
                        CONSISTENCY_TOLERANCE * 100.0
                    )));
                }
                (v, l, f)
            }
        };
        let given = |name: &str, o: Option<f64>| o.map(|_| name.to_string());
        let sources: Vec<String> = [
            given("velocity", spec.velocity),
            given("step-length", spec.step_length),
            given("step-frequency", spec.step_frequency),
        ]
        .into_iter()
        .flatten()
        .collect();
        let from = if sources.is_empty() {
            format!("the default velocity {DEFAULT_VELOCITY} m/s")
        } else {
            sources.join(" and ")
        };
        if f > MAX_STEP_FREQUENCY {
            return Err(GaitError(format!(
                "step frequency {} steps/min (from {from}, body height {} m) is above the maximum of {MAX_STEP_FREQUENCY} steps/min; valid: step-frequency > 0 and ≤ {MAX_STEP_FREQUENCY}",
                fmt(f),
                fmt(h)
            )));
        }
        if l > 0.9 * h {
            return Err(GaitError(format!(
                "step length {} m (from {from}) is longer than 0.9 × body height ({} m): not a walk; valid: step-length ≤ {} m for this figure",
                fmt(l),
                fmt(0.9 * h),
                fmt(0.9 * h)
            )));
        }
        let t_step = 60.0 / f;
        let t_cycle = 2.0 * t_step;
        let t_ds = match spec.double_support {
            Some(ds) => {
                if ds >= t_step {
                    return Err(GaitError(format!(
                        "double-support {} s leaves no swing: it must be shorter than the step time {} s (step-frequency {} steps/min); valid: 0 < double-support < {} s",
                        fmt(ds),
                        fmt(t_step),
                        fmt(f),
                        fmt(t_step)
                    )));
                }
                ds
            }
            None => {
                let ds = (-0.0016 * f + 0.2908) * t_cycle;
                if ds <= 0.0 {
                    return Err(GaitError(format!(
                        "the derived double-support time (−0.0016 × {} + 0.2908) × {} s = {} s is not positive: step frequency {} steps/min is too high for a walk; valid: step-frequency < 181.75 steps/min, or give double-support",
                        fmt(f),
                        fmt(t_cycle),
                        fmt(ds),
                        fmt(f)
                    )));
                }
                ds
            }
        };
        let lateral = spec
            .lateral_displacement
            .unwrap_or(DEFAULT_LATERAL_FRACTION * h);
        let p = GaitParams {
            body_height: h,
            velocity: v,
            step_length: l,
            step_frequency: f,
            t_cycle,
            t_step,
            t_ds,
            t_stance: t_step + t_ds,
            t_swing: t_step - t_ds,
            pelvic_rotation: spec
                .pelvic_rotation
                .unwrap_or(DEFAULT_PELVIC_ROTATION)
                .to_radians(),
            pelvic_tilt: spec.pelvic_tilt.unwrap_or(DEFAULT_PELVIC_TILT).to_radians(),
            lateral_displacement: lateral,
            start_at: spec.start_at,
            stop_at: spec.stop_at,
        };
        if let (Some(start), Some(stop)) = (p.start_at, p.stop_at) {
            let earliest = Timeline::earliest_stop(&p, start);
            if stop <= earliest {
                return Err(GaitError(format!(
                    "stop-at = {} s is too early: starting from standing at start-at = {} s, the figure takes its two starting steps until {} s (step time {} s); valid: stop-at > {} s",
                    fmt(stop),
                    fmt(start),
                    fmt(earliest),
                    fmt(t_step),
                    fmt(earliest)
                )));
            }
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> WalkSpec {
        WalkSpec::default()
    }

    #[test]
    fn worked_example_of_gait_md() {
        let p = GaitParams::resolve(
            &WalkSpec {
                velocity: Some(1.3),
                ..spec()
            },
            1.75,
        )
        .unwrap();
        assert!(
            (p.step_frequency - 105.6).abs() < 0.05,
            "{}",
            p.step_frequency
        );
        assert!((p.step_length - 0.739).abs() < 0.0005);
        assert!((p.t_cycle - 1.136).abs() < 0.001);
        assert!((p.t_ds - 0.138).abs() < 0.001);
        assert!((p.t_stance - 0.706).abs() < 0.001);
        assert!((p.t_swing - 0.430).abs() < 0.001);
        assert!((p.t_stance + p.t_swing - p.t_cycle).abs() < 1e-12);
        assert!((p.step_length - 0.004 * p.step_frequency * 1.75).abs() < 1e-12);
    }

    #[test]
    fn any_consistent_subset_resolves_to_the_same_walk() {
        let base = GaitParams::resolve(
            &WalkSpec {
                velocity: Some(1.3),
                ..spec()
            },
            1.75,
        )
        .unwrap();
        let variants = [
            WalkSpec {
                step_length: Some(base.step_length),
                ..spec()
            },
            WalkSpec {
                step_frequency: Some(base.step_frequency),
                ..spec()
            },
            WalkSpec {
                velocity: Some(1.3),
                step_length: Some(base.step_length),
                ..spec()
            },
            WalkSpec {
                velocity: Some(1.3),
                step_frequency: Some(base.step_frequency),
                ..spec()
            },
            WalkSpec {
                velocity: Some(1.3),
                step_length: Some(base.step_length),
                step_frequency: Some(base.step_frequency),
                ..spec()
            },
        ];
        for v in variants {
            let p = GaitParams::resolve(&v, 1.75).unwrap();
            assert!((p.velocity - base.velocity).abs() < 1e-9);
            assert!((p.step_frequency - base.step_frequency).abs() < 1e-9);
        }
    }

    #[test]
    fn contradictions_and_limits_are_errors_naming_the_parameters() {
        let e = GaitParams::resolve(
            &WalkSpec {
                velocity: Some(1.3),
                step_length: Some(0.5),
                step_frequency: Some(100.0),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .0;
        assert!(
            e.contains("velocity") && e.contains("step-length") && e.contains("step-frequency"),
            "{e}"
        );
        let e = GaitParams::resolve(
            &WalkSpec {
                step_frequency: Some(190.0),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .0;
        assert!(e.contains("182"), "{e}");
        let e = GaitParams::resolve(
            &WalkSpec {
                velocity: Some(4.5),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .0;
        assert!(e.contains("182"), "{e}");
        let e = GaitParams::resolve(
            &WalkSpec {
                velocity: Some(1.3),
                double_support: Some(0.9),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .0;
        assert!(e.contains("double-support"), "{e}");
        // 181.9 steps/min passes the 182 cap, but the derived double support is negative.
        let e = GaitParams::resolve(
            &WalkSpec {
                step_frequency: Some(181.9),
                step_length: Some(0.8),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .0;
        assert!(e.contains("not positive"), "{e}");
    }
}
