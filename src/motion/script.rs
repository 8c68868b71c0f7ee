//! Scripted low-level motion (Memişoğlu et al., §4.1 and §5): the scene's `<keyframes>`,
//! `<path>` and `<goal>` elements ([`crate::scene::Script`]) applied on top of the walk or
//! rest pose.
//!
//! Order at each time `t` (a pure function of `t`; nothing is carried between frames):
//! 1. keyframes set their joints' local rotations;
//! 2. a `HumanoidRoot` path sets the root's world position;
//! 3. each IK-driven limb end (wrist or ankle) gets its world target — the active goal, else
//!    its path — converted into the limb frame (the limb root's parent frame, origin at the
//!    limb root) with the parent's world rotation from a partial forward kinematics of the
//!    pose so far, and is solved analytically with an explicit swivel ψ = 0 (the elbow
//!    nearest −Z, i.e. back; the knee nearest +Z, forward). An arm's hand keeps its local
//!    rotation (it moves rigidly with the forearm); a foot keeps the world orientation it had
//!    before the solve (flat at rest).
//!
//! A goal moves the end joint in a straight line from where it is at the goal's start (the
//! motion evaluated with the earlier goals of that joint) to the target, with the distance
//! eased in and out by a triangle velocity curve (the double interpolant of a straight path),
//! arriving exactly at the goal's `t`, then holds the target.

use glam::{DQuat, DVec3};

use crate::curves::{DoubleInterpolant, KeyframeTrack};
use crate::hanim::JointName;
use crate::ik::{EndOrientation, LimbGoal, LimbLimits, LimbRig, LimbSolution, Swivel, Target};
use crate::pipeline::Cancel;
use crate::scene::script::limb_chain;
use crate::scene::Script;
use crate::skeleton::{Pose, Skeleton, WorldPose};
use crate::xml::Loc;

use super::error::MotionError;

/// Misses below this are not reported, metres.
pub const MISS_WARNING: f64 = 1e-6;

/// What gave a limb its target at some time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Source {
    /// The limb's path.
    Path,
    /// Goal `i` of the limb.
    Goal(usize),
}

#[derive(Debug, Clone)]
struct Goal {
    start: f64,
    arrive: f64,
    /// Where the end joint was at `start`, world, m.
    from: DVec3,
    /// Target, world, m.
    to: DVec3,
    loc: Loc,
}

impl Goal {
    /// The eased target at `t ≥ start`.
    fn at(&self, t: f64) -> DVec3 {
        if t >= self.arrive {
            return self.to;
        }
        let tau = ((t - self.start) / (self.arrive - self.start)).clamp(0.0, 1.0);
        // ∫ of a triangle velocity curve peaking at mid-time, normalised to 1.
        let s = if tau <= 0.5 {
            2.0 * tau * tau
        } else {
            1.0 - 2.0 * (1.0 - tau) * (1.0 - tau)
        };
        self.from.lerp(self.to, s)
    }
}

#[derive(Debug, Clone)]
struct Limb {
    joint: JointName,
    is_leg: bool,
    root: usize,
    mid: usize,
    end: usize,
    /// Ancestors of `root`, the skeleton root first, ending at `root`'s parent.
    chain: Vec<usize>,
    rig: LimbRig,
    path: Option<(DoubleInterpolant, Loc)>,
    goals: Vec<Goal>,
}

impl Limb {
    /// The world target at `t`, and where it comes from.
    fn target(&self, t: f64) -> Option<(DVec3, Source)> {
        // Goals are in time order (each starts at or after the previous one arrives): the
        // last one started is found by bisection, so a scene with many goals costs log G a
        // frame.
        let started = self.goals.partition_point(|g| g.start <= t);
        if let Some(i) = started.checked_sub(1) {
            return Some((self.goals[i].at(t), Source::Goal(i)));
        }
        self.path
            .as_ref()
            .map(|(p, _)| (p.position(t), Source::Path))
    }

    fn source_loc(&self, s: Source) -> Option<&Loc> {
        match s {
            Source::Path => self.path.as_ref().map(|p| &p.1),
            Source::Goal(i) => self.goals.get(i).map(|g| &g.loc),
        }
    }
}

/// The scene's script, ready to evaluate.
#[derive(Debug, Clone, Default)]
pub(crate) struct ScriptMotion {
    keyframes: Vec<(usize, KeyframeTrack)>,
    root_path: Option<DoubleInterpolant>,
    limbs: Vec<Limb>,
}

fn located(loc: &Loc, message: impl Into<String>) -> MotionError {
    MotionError::Script {
        loc: loc.to_string(),
        message: message.into(),
    }
}

fn index(sk: &Skeleton, j: JointName, loc: &Loc) -> Result<usize, MotionError> {
    sk.index_of(j)
        .ok_or_else(|| located(loc, format!("the figure has no joint `{j}`")))
}

impl ScriptMotion {
    /// Resolves `script` for the skeleton. `base` writes the pose without the script (walk
    /// or rest) at a time; it is used to find where each goal starts from.
    pub(crate) fn new(
        sk: &Skeleton,
        script: &Script,
        base: &dyn Fn(f64, &mut Pose),
        cancel: &Cancel,
    ) -> Result<ScriptMotion, MotionError> {
        let mut m = ScriptMotion::default();
        for k in &script.keyframes {
            m.keyframes
                .push((index(sk, k.joint, &k.loc)?, k.track.clone()));
        }
        for p in &script.paths {
            if p.joint == JointName::HumanoidRoot {
                m.root_path = Some(p.motion.clone());
            } else {
                let l = m.limb(sk, p.joint, &p.loc)?;
                m.limbs[l].path = Some((p.motion.clone(), p.loc.clone()));
            }
        }
        let mut pose = sk.rest_pose();
        let mut world = WorldPose::default();
        for (k, g) in script.goals.iter().enumerate() {
            if k % 1024 == 0 && cancel.is_cancelled() {
                return Err(MotionError::Interrupted);
            }
            let l = m.limb(sk, g.joint, &g.loc)?;
            base(g.start, &mut pose);
            m.apply(sk, g.start, &mut pose, &mut |_, _, _| {});
            sk.forward(&pose, &mut world);
            let from = world.pos[m.limbs[l].end];
            m.limbs[l].goals.push(Goal {
                start: g.start,
                arrive: g.arrive,
                from,
                to: g.target,
                loc: g.loc.clone(),
            });
        }
        Ok(m)
    }

    /// The limb driving `end`, made on first use.
    fn limb(&mut self, sk: &Skeleton, end: JointName, loc: &Loc) -> Result<usize, MotionError> {
        if let Some(i) = self.limbs.iter().position(|l| l.joint == end) {
            return Ok(i);
        }
        let [r, mj, e] =
            limb_chain(end).ok_or_else(|| located(loc, format!("`{end}` is not a limb end")))?;
        let (root, mid, end_i) = (index(sk, r, loc)?, index(sk, mj, loc)?, index(sk, e, loc)?);
        let is_leg = matches!(end, JointName::LAnkle | JointName::RAnkle);
        let rest = sk.rest();
        // Knees bend forward (+Z), elbows back (−Z); ψ = 0 puts the mid joint nearest the
        // reference. With the goal along the reference, the secondary axis: knee up, elbow
        // down.
        let (hint, secondary) = if is_leg {
            (DVec3::Z, DVec3::Y)
        } else {
            (DVec3::NEG_Z, DVec3::NEG_Y)
        };
        let limits = sk.limits();
        let rig = LimbRig::new(rest[root], rest[mid], rest[end_i], hint)
            .and_then(|rig| rig.with_reference(hint, Some(secondary)))
            .and_then(|rig| {
                rig.with_limits(LimbLimits {
                    root: limits[root].to_ik(),
                    mid: limits[mid].to_ik(),
                    end: limits[end_i].to_ik(),
                })
            })
            .map_err(|e| located(loc, format!("cannot rig `{end}` for IK: {e}")))?;
        let mut chain = Vec::new();
        let mut j = sk.parents()[root];
        while let Some(p) = j {
            chain.push(p);
            j = sk.parents()[p];
        }
        chain.reverse();
        if chain.is_empty() {
            return Err(located(
                loc,
                format!("`{r}` is the figure's root; it cannot be a limb"),
            ));
        }
        self.limbs.push(Limb {
            joint: end,
            is_leg,
            root,
            mid,
            end: end_i,
            chain,
            rig,
            path: None,
            goals: Vec::new(),
        });
        Ok(self.limbs.len() - 1)
    }

    /// True when some limb is solved by IK (so reach can fail).
    pub(crate) fn has_ik(&self) -> bool {
        !self.limbs.is_empty()
    }

    /// The root path's position at `t`, if the script moves the root.
    pub(crate) fn root_position(&self, t: f64) -> Option<DVec3> {
        self.root_path.as_ref().map(|p| p.position(t))
    }

    /// Applies the script at `t` on top of `pose`. `report(limb, source, miss)` is called
    /// for every IK solve that misses its target by more than [`MISS_WARNING`].
    pub(crate) fn apply(
        &self,
        sk: &Skeleton,
        t: f64,
        pose: &mut Pose,
        report: &mut dyn FnMut(usize, Source, f64),
    ) {
        for (j, track) in &self.keyframes {
            pose.local[*j] = track.rotation(t);
        }
        if let Some(p) = &self.root_path {
            pose.root_position = p.position(t);
        }
        let rest = sk.rest();
        for (li, limb) in self.limbs.iter().enumerate() {
            let Some((target, source)) = limb.target(t) else {
                continue;
            };
            // Partial forward kinematics down to the limb root's parent.
            let mut pos = pose.root_position;
            let mut rot = DQuat::IDENTITY;
            let mut prev = None;
            for &j in &limb.chain {
                if let Some(p) = prev {
                    pos += rot * (rest[j] - rest[p]);
                }
                rot = (rot * pose.local[j]).normalize();
                prev = Some(j);
            }
            let parent = limb.chain[limb.chain.len() - 1];
            let root_world = pos + rot * (rest[limb.root] - rest[parent]);
            let local_target = rot.inverse() * (target - root_world);
            let orientation = if limb.is_leg {
                // The foot's world orientation before the solve, in the limb frame.
                EndOrientation::Full(
                    (pose.local[limb.root] * pose.local[limb.mid] * pose.local[limb.end])
                        .normalize(),
                )
            } else {
                EndOrientation::Rigid
            };
            let goal = LimbGoal {
                target: Target::End(local_target),
                orientation,
                swivel: Swivel::Angle(0.0),
                // The figure's limits choose the swivel where they can; the animator's
                // limit check reports where they cannot be met.
                apply_limits: true,
                transport_frame: false,
            };
            let mut sol = LimbSolution::default();
            if limb.rig.solve(&goal, &mut sol).is_err() {
                // Only non-finite inputs fail; the scene's numbers are finite, so this
                // would be a bug upstream. Leave the limb as it was.
                continue;
            }
            pose.local[limb.root] = sol.root_rot;
            pose.local[limb.mid] = sol.mid_rot;
            if limb.is_leg {
                pose.local[limb.end] = sol.end_rot;
            }
            if sol.miss > MISS_WARNING {
                report(li, source, sol.miss);
            }
        }
    }

    /// Samples the script at `times` (with `base` under it) and returns one warning per path
    /// or goal whose target is out of reach, in file order. Polls `cancel` every few
    /// hundred times.
    pub(crate) fn reach_warnings(
        &self,
        sk: &Skeleton,
        times: impl Iterator<Item = f64>,
        base: &dyn Fn(f64, &mut Pose),
        cancel: &Cancel,
    ) -> Result<Vec<String>, MotionError> {
        if !self.has_ik() {
            return Ok(Vec::new());
        }
        // (limb, source) → (largest miss, its time, first time).
        let mut worst: Vec<(usize, Source, f64, f64, f64)> = Vec::new();
        let mut pose = sk.rest_pose();
        for (k, t) in times.enumerate() {
            if k % 256 == 0 && cancel.is_cancelled() {
                return Err(MotionError::Interrupted);
            }
            base(t, &mut pose);
            self.apply(sk, t, &mut pose, &mut |li, src, miss| match worst
                .iter_mut()
                .find(|w| w.0 == li && w.1 == src)
            {
                Some(w) if miss > w.2 => {
                    w.2 = miss;
                    w.3 = t;
                }
                Some(_) => {}
                None => worst.push((li, src, miss, t, t)),
            });
        }
        let mut out: Vec<(u32, u32, String)> = worst
            .iter()
            .filter_map(|&(li, src, miss, at, first)| {
                let limb = &self.limbs[li];
                let loc = limb.source_loc(src)?;
                let what = match src {
                    Source::Path => "<path>",
                    Source::Goal(_) => "<goal>",
                };
                Some((
                    loc.line,
                    loc.col,
                    format!(
                        "{loc}: warning: {what} for `{}` is out of reach from t = {first:.3} s: \
                         missed by up to {miss:.4} m (at t = {at:.3} s); the limb points at \
                         the target",
                        limb.joint
                    ),
                ))
            })
            .collect();
        out.sort();
        Ok(out.into_iter().map(|(_, _, m)| m).collect())
    }
}
