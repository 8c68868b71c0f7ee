//! Turns on the spot ([`crate::gait::turn`]) in the plan: step turns laid out while the
//! figure stands, and everything after a turn carried round its axis.
//!
//! The walk itself is planned as without turns ("base" space: straight along +Z). A turn
//! at `t` with angle `A` happens while the base walk stands still, about the vertical axis
//! through the midpoint `P` of the standing ankles: in its window the feet step round `P`
//! (the planted one fixed, the stepping one lifted, turned and set down), and after it the
//! base motion is turned by `A` about `P` — the standing that follows, or the walk that
//! starts later, heads the new way. Turns compose: the base motion after several turns is
//! carried by the latest turn's rotation first, then the earlier ones'.
//!
//! A rigid turn of the pelvis and both feet together leaves each leg's solution (in the
//! pelvis frame) unchanged, so outside the windows the base sample is carried as is.

use glam::{DQuat, DVec3};

use super::{Contact, FootTarget, PelvisTarget, PlanError, WalkPlan, WalkSample};
use crate::gait::transition::SETTLE;
use crate::gait::turn::{step_fraction, turn_steps, TurnKey};
use crate::skeleton::Side;

/// Part of each turning step the stepping foot is in the air: from `SWING.0` to `SWING.1`
/// of the step (double support around it, for the weight to shift).
const SWING: (f64, f64) = (0.15, 0.85);

/// Part of the swing (by its progress) over which the stepping foot turns and moves: it
/// is more than a centimetre up at both ends.
const ROTATE: (f64, f64) = (0.2, 0.8);

/// The knee's swivel per radian a foot is turned from the pelvis's heading (to the
/// figure's left): −1 points the knee along the foot (measured on `turn_on_spot.xml`:
/// within 0.5° of the foot's heading; 0 leaves it 15–30° off, +1 doubles the error).
const SWIVEL_PER_FOOT_YAW: f64 = -1.0;

/// How long the figure takes to sink into its knees before the first step, and to rise
/// after the last, s: a standing leg is straight, and a knee bent from straight moves
/// sideways with no bound on its speed, so the turn starts and ends on slightly bent knees.
const PREP: f64 = 0.3;

/// How far the pelvis sinks for the turn, m (the knees flex ~15–20°).
const DIP: f64 = 0.012;

fn smootherstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (u * (6.0 * u - 15.0) + 10.0)
}

/// How high the stepping foot lifts, m (at mid swing).
const LIFT: f64 = 0.04;

/// How far the pelvis shifts towards the planted foot in mid step, as a fraction of the
/// way from the feet's midpoint to it.
const WEIGHT_SHIFT: f64 = 0.3;

/// A rotation about the vertical through a point, as a map of world points: `x → R x + o`.
#[derive(Debug, Clone, Copy)]
struct Carry {
    yaw: f64,
    offset: DVec3,
}

impl Carry {
    const IDENTITY: Carry = Carry {
        yaw: 0.0,
        offset: DVec3::ZERO,
    };

    /// The turn by `yaw` about the vertical through `pivot`.
    fn about(pivot: DVec3, yaw: f64) -> Carry {
        let r = DQuat::from_rotation_y(yaw);
        Carry {
            yaw,
            offset: pivot - r * pivot,
        }
    }

    fn rotation(&self) -> DQuat {
        DQuat::from_rotation_y(self.yaw)
    }

    fn point(&self, p: DVec3) -> DVec3 {
        self.rotation() * p + self.offset
    }

    /// `self` after `inner`: `x → self(inner(x))`.
    fn after(&self, inner: &Carry) -> Carry {
        Carry {
            yaw: self.yaw + inner.yaw,
            offset: self.rotation() * inner.offset + self.offset,
        }
    }

    fn pelvis(&self, p: &PelvisTarget) -> PelvisTarget {
        PelvisTarget {
            position: self.point(p.position),
            yaw: p.yaw + self.yaw,
            list: p.list,
        }
    }

    fn foot(&self, f: &FootTarget) -> FootTarget {
        FootTarget {
            ankle: self.point(f.ankle),
            rotation: f.rotation.map(|r| self.rotation() * r),
            ..*f
        }
    }
}

/// One turn, laid out.
#[derive(Debug, Clone)]
struct Window {
    /// Its span, s.
    from: f64,
    to: f64,
    angle: f64,
    steps: usize,
    /// The foot that steps first (the one on the side turned to).
    first: Side,
    t_step: f64,
    /// The axis (base space, y = 0) and the standing targets it turns (base space).
    pivot: DVec3,
    pelvis: PelvisTarget,
    feet: [FootTarget; 2],
    /// The carry of the turns before this one, and this one's own.
    before: Carry,
    turn: Carry,
}

impl Window {
    /// The yaw of foot `side` relative to the base at `t` (within the window), rad, and the
    /// progress of its swing when it is in the air.
    fn foot_yaw(&self, side: Side, t: f64) -> (f64, Option<f64>) {
        let x = self.steps_done(t);
        let mut yaw = 0.0;
        for n in 0..self.steps {
            let stepping = if n % 2 == 0 {
                self.first
            } else {
                self.first.other()
            };
            if stepping != side {
                continue;
            }
            let target = self.angle * step_fraction(n, self.steps);
            let u = (x - n as f64 - SWING.0) / (SWING.1 - SWING.0);
            if u <= 0.0 {
                break;
            }
            if u < 1.0 {
                // The foot turns once it is off the ground (ROTATE of the swing), so it
                // never skims the ground turning.
                let r = ((u - ROTATE.0) / (ROTATE.1 - ROTATE.0)).clamp(0.0, 1.0);
                let s = r * r * (3.0 - 2.0 * r);
                return (yaw + (target - yaw) * s, Some(u));
            }
            yaw = target;
        }
        (yaw, None)
    }

    /// Steps taken at `t`, continuous (0 until the first starts, `steps` after the last).
    fn steps_done(&self, t: f64) -> f64 {
        ((t - self.from - PREP) / self.t_step).clamp(0.0, self.steps as f64)
    }

    /// The turn's own motion at `t` (base space): the pelvis, both feet and each foot's
    /// yaw relative to the base (rad).
    fn motion(&self, t: f64) -> (PelvisTarget, [FootTarget; 2], [f64; 2]) {
        let mut yaws = [0.0; 2];
        let mut feet = self.feet;
        for side in Side::BOTH {
            let i = side.index();
            let (yaw, swing) = self.foot_yaw(side, t);
            yaws[i] = yaw;
            let c = Carry::about(self.pivot, yaw);
            let mut f = c.foot(&self.feet[i]);
            if let Some(u) = swing {
                // Up and down with no jump in speed at lift off or touch down.
                f.ankle.y += LIFT * 16.0 * u * u * (1.0 - u) * (1.0 - u);
                f.contact = Contact::Swing;
            }
            feet[i] = f;
        }
        // The pelvis turns with the feet's mean heading, shifted towards the planted foot
        // in mid step.
        let psi = 0.5 * (yaws[0] + yaws[1]);
        let mut pelvis = Carry::about(self.pivot, psi).pelvis(&self.pelvis);
        let sink = smootherstep((t - self.from) / PREP).min(smootherstep((self.to - t) / PREP));
        pelvis.position.y -= DIP * sink;
        let x = self.steps_done(t);
        let n = (x.floor() as usize).min(self.steps - 1);
        let tau = x - n as f64;
        let stepping = if n % 2 == 0 {
            self.first
        } else {
            self.first.other()
        };
        let planted = feet[stepping.other().index()].ankle;
        let mid = 0.5 * (feet[0].ankle + feet[1].ankle);
        let toward = DVec3::new(planted.x - mid.x, 0.0, planted.z - mid.z);
        let bump = (std::f64::consts::PI * tau).sin().powi(2);
        pelvis.position += toward * (WEIGHT_SHIFT * bump);
        (pelvis, feet, yaws)
    }
}

/// The walk's turns on the spot.
#[derive(Debug, Clone)]
pub(super) struct Turns {
    windows: Vec<Window>,
}

enum When<'a> {
    /// Within a turn.
    In(&'a Window),
    /// Between turns: the base motion, carried.
    Carried(Carry),
}

impl Turns {
    fn when(&self, t: f64) -> When<'_> {
        let mut carry = Carry::IDENTITY;
        for w in &self.windows {
            if t < w.from {
                break;
            }
            if t < w.to {
                return When::In(w);
            }
            // Later turns are carried first (see the module documentation).
            carry = w.before.after(&w.turn);
        }
        When::Carried(carry)
    }
}

impl WalkPlan {
    /// This plan with the turns on the spot `keys` (in increasing time). Each must fall
    /// where the figure stands: before a standing start's `start-at` (the whole turn), or
    /// after a stop has settled; and turns must not overlap. [`PlanError::Turn`] names the
    /// key and the valid times.
    pub fn with_turns(mut self, keys: &[TurnKey]) -> Result<WalkPlan, PlanError> {
        if keys.is_empty() {
            return Ok(self);
        }
        let p = self.params;
        let tl = self.timeline;
        let settled = tl
            .closing_step()
            .map(|j| tl.step_time(j) + SETTLE * p.t_cycle);
        let mut windows: Vec<Window> = Vec::new();
        for (index, key) in keys.iter().enumerate() {
            let steps = turn_steps(key.angle);
            let (from, to) = (key.t, key.t + 2.0 * PREP + steps as f64 * p.t_step);
            let before_start = tl.start_at.is_some_and(|s| to <= s);
            let after_stop = settled.is_some_and(|s| from >= s);
            if !(before_start || after_stop) {
                let mut valid = Vec::new();
                if let Some(s) = tl.start_at {
                    valid.push(format!(
                        "t ≤ {:.3} s (ending by start-at = {s} s)",
                        s - (to - from)
                    ));
                }
                if let Some(s) = settled {
                    valid.push(format!("t ≥ {s:.3} s (after the stop has settled)"));
                }
                let valid = if valid.is_empty() {
                    "none: this walk never stands (give it start=\"standing\" start-at or a stop-at)".to_string()
                } else {
                    valid.join(" or ")
                };
                return Err(PlanError::Turn {
                    index,
                    message: format!(
                        "<turn> t = {} s: a turn on the spot is taken standing, but its {steps} steps ({:.3} s to {:.3} s) are not within a time the figure stands; valid: {valid}",
                        key.t, from, to
                    ),
                });
            }
            if let Some(prev) = windows.last() {
                if from < prev.to {
                    return Err(PlanError::Turn {
                        index,
                        message: format!(
                            "<turn> t = {} s starts before the previous turn's steps end at {:.3} s; valid: t ≥ {:.3} s",
                            key.t, prev.to, prev.to
                        ),
                    });
                }
            }
            // The standing targets at the turn (base space) and the axis between the feet.
            let pelvis = self.pelvis(from);
            let feet = Side::BOTH.map(|side| self.foot(side, from));
            let mid = 0.5 * (feet[0].ankle + feet[1].ankle);
            let pivot = DVec3::new(mid.x, 0.0, mid.z);
            let before = windows
                .last()
                .map_or(Carry::IDENTITY, |w| w.before.after(&w.turn));
            windows.push(Window {
                from,
                to,
                angle: key.angle,
                steps,
                first: if key.angle > 0.0 {
                    Side::Left
                } else {
                    Side::Right
                },
                t_step: p.t_step,
                pivot,
                pelvis,
                feet,
                before,
                turn: Carry::about(pivot, key.angle),
            });
        }
        self.turns = Some(Box::new(Turns { windows }));
        Ok(self)
    }

    /// Whether the walk turns on the spot somewhere.
    pub fn has_turns(&self) -> bool {
        self.turns.is_some()
    }

    /// The turns on the spot as (start s, end s, angle rad, steps), in time order; empty
    /// without any.
    pub fn turn_windows(&self) -> Vec<(f64, f64, f64, usize)> {
        self.turns.as_deref().map_or_else(Vec::new, |tr| {
            tr.windows
                .iter()
                .map(|w| (w.from, w.to, w.angle, w.steps))
                .collect()
        })
    }

    /// Where the turning steps set a foot down: (touch-down time s, side), in time order;
    /// empty without turns. The foot is flat there from that time to its next step.
    pub fn turn_plants(&self) -> Vec<(f64, Side)> {
        let Some(tr) = self.turns.as_deref() else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for w in &tr.windows {
            for n in 0..w.steps {
                let side = if n % 2 == 0 { w.first } else { w.first.other() };
                out.push((w.from + PREP + (n as f64 + SWING.1) * w.t_step, side));
            }
        }
        out
    }

    /// [`WalkPlan::sample`] with turns: within a turn its steps (legs solved for them),
    /// elsewhere the base sample carried round the turns before `t`.
    pub(super) fn sample_turning(&self, tr: &Turns, t: f64, out: &mut WalkSample) {
        match tr.when(t) {
            When::In(w) => {
                out.t = t;
                let (pelvis, feet, yaws) = w.motion(t);
                let pelvis = w.before.pelvis(&pelvis);
                out.pelvis = pelvis;
                for side in Side::BOTH {
                    let i = side.index();
                    let foot = w.before.foot(&feet[i]);
                    // The knee points along its foot, turned from the pelvis's heading
                    // (the feet's mean).
                    let swivel = SWIVEL_PER_FOOT_YAW * (yaws[i] - 0.5 * (yaws[0] + yaws[1]));
                    self.solve_leg_swivel(side, &pelvis, &foot, swivel, &mut out.legs[i]);
                    out.feet[i] = foot;
                }
            }
            When::Carried(c) => {
                self.sample_base(t, out);
                out.pelvis = c.pelvis(&out.pelvis);
                for f in &mut out.feet {
                    *f = c.foot(f);
                }
            }
        }
    }

    /// The pelvis at `t` in the world with the turns (`None` without any).
    pub(super) fn pelvis_turned(&self, t: f64) -> Option<PelvisTarget> {
        let tr = self.turns.as_deref()?;
        Some(match tr.when(t) {
            When::In(w) => w.before.pelvis(&w.motion(t).0),
            When::Carried(c) => c.pelvis(&self.pelvis(t)),
        })
    }

    /// The foot of `side` at `t` in the world with the turns (`None` without any).
    pub(super) fn foot_turned(&self, side: Side, t: f64) -> Option<FootTarget> {
        let tr = self.turns.as_deref()?;
        Some(match tr.when(t) {
            When::In(w) => w.before.foot(&w.motion(t).1[side.index()]),
            When::Carried(c) => c.foot(&self.foot(side, t)),
        })
    }

    /// The heading the turns give at `t`, rad (0 without any): the feet's mean heading
    /// within a turn, the sum of the turns taken outside.
    pub(super) fn turn_heading(&self, t: f64) -> f64 {
        let Some(tr) = self.turns.as_deref() else {
            return 0.0;
        };
        match tr.when(t) {
            When::In(w) => {
                let (l, _) = w.foot_yaw(Side::Left, t);
                let (r, _) = w.foot_yaw(Side::Right, t);
                w.before.yaw + 0.5 * (l + r)
            }
            When::Carried(c) => c.yaw,
        }
    }
}
