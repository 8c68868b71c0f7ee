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

/// The highest step frequency the laws allow, steps/min (paper: above it, not a walk).
pub const MAX_STEP_FREQUENCY: f64 = 182.0;

/// Default velocity when a `<walk>` gives none of velocity, step length or frequency, m/s.
pub const DEFAULT_VELOCITY: f64 = 1.3;

/// Pelvic rotation amplitude of Saunders et al. (1953), the paper's value, degrees. It is
/// no longer the default: modern gait labs measure about twice that (see
/// [`default_pelvic_rotation`]); a `<walk pelvic-rotation="3"/>` gives the paper's walk.
pub const DEFAULT_PELVIC_ROTATION: f64 = 3.0;

/// Pelvic rotation range (peak to peak) of adults at their comfortable speed, degrees:
/// the WBDS overground median (Fukuchi et al. 2018, `assets/gait/SOURCES.md`), 13.7°.
pub const COMFORTABLE_PELVIC_ROTATION_RANGE: f64 = 13.7;

/// The comfortable speed that range is taken at, m/s (the WBDS young adults overground).
pub const COMFORTABLE_SPEED: f64 = 1.3;

/// Default pelvic rotation amplitude (half the range) for a walk at `velocity` m/s,
/// degrees: half of [`COMFORTABLE_PELVIC_ROTATION_RANGE`] at [`COMFORTABLE_SPEED`],
/// growing with speed as `(v / 1.3)^0.8` (the range rises from the "Free" to the
/// "VeryFast" speed class of Schwartz et al. 2008 by ×1.8, and hardly changes below
/// "Free"), the speed ratio clamped to 0.5–2. 6.85° at 1.3 m/s, 8.9° at 1.8 m/s, 5.1° at
/// 0.9 m/s. Saunders' 3° ([`DEFAULT_PELVIC_ROTATION`]) is the paper's value.
pub fn default_pelvic_rotation(velocity: f64) -> f64 {
    let ratio = (velocity / COMFORTABLE_SPEED).clamp(0.5, 2.0);
    0.5 * COMFORTABLE_PELVIC_ROTATION_RANGE * ratio.powf(0.8)
}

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

/// The `<walk>` attributes as given (each validated on its own by the scene loader; the
/// laws resolve them together in [`GaitParams::resolve`]). Units as in the scene format.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WalkAttributes {
    /// Mean speed, m/s.
    pub velocity: Option<f64>,
    /// Step length, m.
    pub step_length: Option<f64>,
    /// Step frequency, steps/min.
    pub step_frequency: Option<f64>,
    /// Double-support time, s.
    pub double_support: Option<f64>,
    /// Pelvic rotation amplitude, degrees.
    pub pelvic_rotation: Option<f64>,
    /// Pelvic tilt (list) amplitude, degrees.
    pub pelvic_tilt: Option<f64>,
    /// Lateral pelvic displacement amplitude, m.
    pub lateral_displacement: Option<f64>,
    /// `start="standing"`: the scene time (s) the figure starts to walk from standing
    /// still (`start-at`, default 0); `None` walks steadily from frame 0.
    pub start_at: Option<f64>,
    /// `stop-at`: the scene time (s) from which the figure comes to a stop (it slows from
    /// the next heel strike on and stands still about one and a half cycles later).
    pub stop_at: Option<f64>,
}

/// Which of velocity, step length and step frequency a walk gave (the others follow from
/// the laws); for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Given {
    /// `velocity` was given.
    pub velocity: bool,
    /// `step-length` was given.
    pub step_length: bool,
    /// `step-frequency` was given.
    pub step_frequency: bool,
}

impl std::fmt::Display for Given {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<&str> = [
            (self.velocity, "velocity"),
            (self.step_length, "step-length"),
            (self.step_frequency, "step-frequency"),
        ]
        .into_iter()
        .filter_map(|(on, n)| on.then_some(n))
        .collect();
        if names.is_empty() {
            write!(f, "the default velocity {DEFAULT_VELOCITY} m/s")
        } else {
            f.write_str(&names.join(" and "))
        }
    }
}

/// A number as the messages print it: at most four decimals, no trailing zeros.
struct Num(f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = format!("{:.4}", self.0);
        f.write_str(s.trim_end_matches('0').trim_end_matches('.'))
    }
}

/// A walk that the laws cannot produce. Each message names the parameters and the valid
/// range. Speeds m/s, lengths m, frequencies steps/min, times s.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// Velocity, step length and step frequency were all given and disagree.
    #[error("walk parameters contradict each other: velocity = {} m/s, but step-length × step-frequency = {} m × {} steps/min = {} m/s (velocity = step-length × step-frequency / 60); give any two of velocity, step-length and step-frequency, or three that agree within {} %", Num(*velocity), Num(*step_length), Num(*step_frequency), Num(*implied), CONSISTENCY_TOLERANCE * 100.0)]
    Contradiction {
        /// The velocity given.
        velocity: f64,
        /// The step length given.
        step_length: f64,
        /// The step frequency given.
        step_frequency: f64,
        /// step length × step frequency / 60.
        implied: f64,
    },
    /// The step frequency the walk implies is above the laws' maximum.
    #[error("step frequency {} steps/min (from {given}, body height {} m) is above the maximum of {MAX_STEP_FREQUENCY} steps/min; valid: step-frequency > 0 and ≤ {MAX_STEP_FREQUENCY}", Num(*step_frequency), Num(*body_height))]
    FrequencyTooHigh {
        /// The step frequency implied.
        step_frequency: f64,
        /// What it came from.
        given: Given,
        /// The figure's height.
        body_height: f64,
    },
    /// The step length the walk implies is longer than 0.9 × the body height.
    #[error("step length {} m (from {given}) is longer than 0.9 × body height ({} m): not a walk; valid: step-length ≤ {} m for this figure", Num(*step_length), Num(*max), Num(*max))]
    StepTooLong {
        /// The step length implied.
        step_length: f64,
        /// What it came from.
        given: Given,
        /// 0.9 × body height.
        max: f64,
    },
    /// The double-support time given leaves no swing.
    #[error("double-support {} s leaves no swing: it must be shorter than the step time {} s (step-frequency {} steps/min); valid: 0 < double-support < {} s", Num(*double_support), Num(*t_step), Num(*step_frequency), Num(*t_step))]
    NoSwing {
        /// The double-support time given.
        double_support: f64,
        /// The step time.
        t_step: f64,
        /// The step frequency.
        step_frequency: f64,
    },
    /// The double-support law gives a time that is not positive.
    #[error("the derived double-support time (−0.0016 × {} + 0.2908) × {} s = {} s is not positive: step frequency {} steps/min is too high for a walk; valid: step-frequency < 181.75 steps/min, or give double-support", Num(*step_frequency), Num(*t_cycle), Num(*double_support), Num(*step_frequency))]
    NoDoubleSupport {
        /// The step frequency.
        step_frequency: f64,
        /// The cycle time.
        t_cycle: f64,
        /// The derived double-support time.
        double_support: f64,
    },
    /// `stop-at` comes before the starting steps are taken.
    #[error("stop-at = {} s is too early: starting from standing at start-at = {} s, the figure takes its two starting steps until {} s (step time {} s); valid: stop-at > {} s", Num(*stop_at), Num(*start_at), Num(*earliest), Num(*t_step), Num(*earliest))]
    StopTooEarly {
        /// The `stop-at` given.
        stop_at: f64,
        /// The `start-at` given.
        start_at: f64,
        /// The earliest `stop-at` (exclusive).
        earliest: f64,
        /// The step time.
        t_step: f64,
    },
}

impl GaitParams {
    /// Applies the laws to a `<walk>` for a figure `body_height` metres tall: any
    /// consistent subset of velocity, step length and step frequency; the rest follows.
    /// (The footstep timeline of a start and a stop is checked by
    /// [`super::resolve`], which is what a scene uses.)
    pub fn resolve(spec: &WalkAttributes, body_height: f64) -> Result<GaitParams, GaitError> {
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
                    return Err(GaitError::Contradiction {
                        velocity: v,
                        step_length: l,
                        step_frequency: f,
                        implied,
                    });
                }
                (v, l, f)
            }
        };
        let given = Given {
            velocity: spec.velocity.is_some(),
            step_length: spec.step_length.is_some(),
            step_frequency: spec.step_frequency.is_some(),
        };
        if f > MAX_STEP_FREQUENCY {
            return Err(GaitError::FrequencyTooHigh {
                step_frequency: f,
                given,
                body_height: h,
            });
        }
        if l > 0.9 * h {
            return Err(GaitError::StepTooLong {
                step_length: l,
                given,
                max: 0.9 * h,
            });
        }
        let t_step = 60.0 / f;
        let t_cycle = 2.0 * t_step;
        let t_ds = match spec.double_support {
            Some(ds) => {
                if ds >= t_step {
                    return Err(GaitError::NoSwing {
                        double_support: ds,
                        t_step,
                        step_frequency: f,
                    });
                }
                ds
            }
            None => {
                let ds = (-0.0016 * f + 0.2908) * t_cycle;
                if ds <= 0.0 {
                    return Err(GaitError::NoDoubleSupport {
                        step_frequency: f,
                        t_cycle,
                        double_support: ds,
                    });
                }
                ds
            }
        };
        let lateral = spec
            .lateral_displacement
            .unwrap_or(DEFAULT_LATERAL_FRACTION * h);
        Ok(GaitParams {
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
                .unwrap_or_else(|| default_pelvic_rotation(v))
                .to_radians(),
            pelvic_tilt: spec.pelvic_tilt.unwrap_or(DEFAULT_PELVIC_TILT).to_radians(),
            lateral_displacement: lateral,
            start_at: spec.start_at,
            stop_at: spec.stop_at,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> WalkAttributes {
        WalkAttributes::default()
    }

    #[test]
    fn worked_example_of_gait_md() {
        let p = GaitParams::resolve(
            &WalkAttributes {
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
            &WalkAttributes {
                velocity: Some(1.3),
                ..spec()
            },
            1.75,
        )
        .unwrap();
        let variants = [
            WalkAttributes {
                step_length: Some(base.step_length),
                ..spec()
            },
            WalkAttributes {
                step_frequency: Some(base.step_frequency),
                ..spec()
            },
            WalkAttributes {
                velocity: Some(1.3),
                step_length: Some(base.step_length),
                ..spec()
            },
            WalkAttributes {
                velocity: Some(1.3),
                step_frequency: Some(base.step_frequency),
                ..spec()
            },
            WalkAttributes {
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
            &WalkAttributes {
                velocity: Some(1.3),
                step_length: Some(0.5),
                step_frequency: Some(100.0),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("velocity") && e.contains("step-length") && e.contains("step-frequency"),
            "{e}"
        );
        let e = GaitParams::resolve(
            &WalkAttributes {
                step_frequency: Some(190.0),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("182"), "{e}");
        let e = GaitParams::resolve(
            &WalkAttributes {
                velocity: Some(4.5),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("182"), "{e}");
        let e = GaitParams::resolve(
            &WalkAttributes {
                velocity: Some(1.3),
                double_support: Some(0.9),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("double-support"), "{e}");
        // 181.9 steps/min passes the 182 cap, but the derived double support is negative.
        let e = GaitParams::resolve(
            &WalkAttributes {
                step_frequency: Some(181.9),
                step_length: Some(0.8),
                ..spec()
            },
            1.75,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("not positive"), "{e}");
    }
}
