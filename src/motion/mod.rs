//! Motion: the pose of the figure at any time, a pure function of (scene, t).
//!
//! A scene without `<walk>` stands in its rest pose. With `<walk>`, the [`WalkPlan`]
//! gives the pelvis and foot targets, the legs are solved by analytical IK (hip, knee,
//! ankle), the toes stay flat while the heel rises, and the thorax, head and arms follow
//! mean curves of real walkers by gait phase ([`upper_body`]). A scene's explicit curves
//! (`<path>`, `<keyframes>`, `<goal>`) are applied on top, see [`script`].

mod error;
pub mod limits;
pub mod script;
pub mod upper_body;

pub use error::MotionError;

use glam::{DQuat, DVec3};

use crate::gait::{PlanError, WalkPlan, WalkSample};
use crate::pipeline::Cancel;
use crate::scene::Scene;
use crate::skeleton::{Pose, Side, Skeleton, WorldPose};

/// `Err(Interrupted)` once `cancel` is set.
fn cancel_check(cancel: &Cancel) -> Result<(), MotionError> {
    if cancel.is_cancelled() {
        Err(MotionError::Interrupted)
    } else {
        Ok(())
    }
}

/// The state of one frame, filled by [`Animator::sample`]. Caller-owned and reused from
/// frame to frame for its allocations; every field is overwritten by each sample.
#[derive(Debug, Clone)]
pub struct FrameState {
    /// Scene time sampled, s.
    pub t: f64,
    /// The walk at `t` (pelvis, feet, leg solutions; world space and limb frames), when
    /// the scene walks; left at its default otherwise.
    pub walk: WalkSample,
    /// Local joint rotations and root position (model space relative to rest, metres).
    pub pose: Pose,
    /// Joint positions and rotations, world space, metres.
    pub world: WorldPose,
    /// The point a following camera follows: the pelvis averaged over one gait cycle
    /// centred on `t` (world, metres).
    pub follow: DVec3,
    /// The walker's heading a following side or front camera turns with: the route's
    /// heading angle at the pelvis averaged over the same cycle, rad about +Y (0 along +Z;
    /// see [`crate::gait::route::RouteFrame::yaw`]); exactly 0 without a route.
    pub follow_heading: f64,
}

impl FrameState {
    /// A state for frames of `skeleton` (its rest pose until the first sample).
    pub fn new(skeleton: &Skeleton) -> FrameState {
        FrameState {
            t: 0.0,
            walk: WalkSample::default(),
            pose: skeleton.rest_pose(),
            world: WorldPose::default(),
            follow: skeleton.rest()[0],
            follow_heading: 0.0,
        }
    }
}

#[derive(Debug, Clone)]
struct Walk {
    plan: WalkPlan,
    legs: [(usize, usize, usize, Option<usize>); 2],
    upper: upper_body::UpperBody,
}

/// Evaluates the scene's motion at any time.
#[derive(Debug, Clone)]
pub struct Animator {
    walk: Option<Walk>,
    script: Option<script::ScriptMotion>,
    /// The joint-limit warnings (found at build, scene-wide).
    limit_warnings: Vec<String>,
    warnings: Vec<String>,
}

impl Animator {
    /// Builds the motion for a scene: the walk (if any), then the script (if any). Targets
    /// out of reach are found here by sampling every frame time of the scene, and joints
    /// taken outside the figure's limits at up to [`limits::MAX_CHECKED_INSTANTS`] instants,
    /// see [`warnings`](Self::warnings); a caller that shows only some frames builds with
    /// [`build`](Self::build) and checks those with [`check_reach`](Self::check_reach).
    /// Stops with [`MotionError::Interrupted`] once the thread's current flag
    /// ([`Cancel::current`]) is set.
    pub fn new(scene: &Scene) -> Result<Animator, MotionError> {
        let cancel = Cancel::current();
        let mut a = Animator::build(scene, &cancel)?;
        let times = (0..scene.frame_count).map(|i| i as f64 / scene.fps);
        a.check_reach(scene, times, &cancel)?;
        Ok(a)
    }

    /// Builds the motion for a scene without checking whether its targets are in reach
    /// (its [`warnings`](Self::warnings) hold only the joint-limit ones, checked at up to
    /// [`limits::MAX_CHECKED_INSTANTS`] instants, until [`check_reach`](Self::check_reach)):
    /// the cost does not depend on the scene's length. Stops with
    /// [`MotionError::Interrupted`] once `cancel` is set.
    pub fn build(scene: &Scene, cancel: &Cancel) -> Result<Animator, MotionError> {
        cancel_check(cancel)?;
        let mut a = Animator {
            walk: Self::build_walk(scene)?,
            script: None,
            limit_warnings: Vec::new(),
            warnings: Vec::new(),
        };
        cancel_check(cancel)?;
        if !scene.script.is_empty() {
            let sk = &scene.skeleton;
            let sample = std::cell::RefCell::new(WalkSample::default());
            let base = |t: f64, pose: &mut Pose| {
                a.walk_pose_at(sk, t, &mut sample.borrow_mut(), pose);
            };
            let s = script::ScriptMotion::new(sk, &scene.script, &base, cancel)?;
            a.script = Some(s);
        }
        // The figure's joint limits, checked on the motion as it will be drawn.
        let times = limits::checked_instants(scene.frame_count, scene.fps);
        let sk = &scene.skeleton;
        let mut outside = limits::limit_warnings(sk, &times, &mut |t, pose| a.pose_at(sk, t, pose));
        if let (Some(w), Some(spec)) = (&a.walk, &scene.walk) {
            let at = spec
                .loc
                .as_ref()
                .map(|l| format!("{l}: "))
                .unwrap_or_default();
            outside.extend(
                w.plan
                    .route_warnings()
                    .into_iter()
                    .map(|m| format!("{at}warning: <route>: {m}")),
            );
        }
        a.warnings.clone_from(&outside);
        a.limit_warnings = outside;
        Ok(a)
    }

    /// Samples the motion at `times` (the frames to be shown, s) and sets
    /// [`warnings`](Self::warnings) to one per `<path>` or `<goal>` whose target is out of
    /// reach at some of them: the cost is one pose per time, whatever comes before the
    /// first. Polls `cancel` and stops with [`MotionError::Interrupted`] once it is set.
    pub fn check_reach(
        &mut self,
        scene: &Scene,
        times: impl IntoIterator<Item = f64>,
        cancel: &Cancel,
    ) -> Result<(), MotionError> {
        let Some(s) = &self.script else {
            self.warnings.clone_from(&self.limit_warnings);
            return Ok(());
        };
        let sk = &scene.skeleton;
        let sample = std::cell::RefCell::new(WalkSample::default());
        let base = |t: f64, pose: &mut Pose| {
            self.walk_pose_at(sk, t, &mut sample.borrow_mut(), pose);
        };
        let mut warnings = s.reach_warnings(sk, times.into_iter(), &base, cancel)?;
        warnings.extend(self.limit_warnings.iter().cloned());
        self.warnings = warnings;
        Ok(())
    }

    /// Warnings found while building the motion (one per unreachable `<path>` or `<goal>`,
    /// `file:line:col: warning: …` with the miss distance in metres; one per joint taken
    /// outside the figure's limits, with the axis, the amount and the time); the run goes on.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The pose at time `t` seconds, written into `pose` (resized as needed): the walk or
    /// rest pose, then the scene's script. (A frame uses [`Animator::sample`], which also
    /// keeps the walk sample and the world pose.)
    pub fn pose_at(&self, skeleton: &Skeleton, t: f64, pose: &mut Pose) {
        let mut sample = WalkSample::default();
        self.walk_pose_at(skeleton, t, &mut sample, pose);
        if let Some(s) = &self.script {
            s.apply(skeleton, t, pose, &mut |_, _, _| {});
        }
    }

    /// The sampling job of one frame: fills `out` with everything the frame shows at `t`
    /// seconds — the walk sample (pelvis, feet, leg solutions, each evaluated once), the
    /// local pose, the world pose and the camera's follow point. Nothing is kept between
    /// calls: `out` is the caller's, reused only for its allocations.
    pub fn sample(&self, skeleton: &Skeleton, t: f64, out: &mut FrameState) {
        out.t = t;
        self.walk_pose_at(skeleton, t, &mut out.walk, &mut out.pose);
        if let Some(s) = &self.script {
            s.apply(skeleton, t, &mut out.pose, &mut |_, _, _| {});
        }
        skeleton.forward(&out.pose, &mut out.world);
        out.follow = self.smoothed_root(skeleton, t);
        out.follow_heading = self.smoothed_heading(t);
    }

    /// The walk, if the scene has one.
    fn build_walk(scene: &Scene) -> Result<Option<Walk>, MotionError> {
        let Some(spec) = &scene.walk else {
            return Ok(None);
        };
        let loc = spec
            .loc
            .as_ref()
            .map(|l| format!("{l}: "))
            .unwrap_or_default();
        let sk = &scene.skeleton;
        // A speed key's or a turn's clash is reported at that element, others at the walk.
        let plan_error = |source: PlanError| {
            let at = match &source {
                PlanError::Speed { index, .. } => spec.speed_locs.get(*index),
                PlanError::Turn { index, .. } => spec.turn_locs.get(*index),
                _ => None,
            };
            let loc = at.map(|l| format!("{l}: ")).unwrap_or_else(|| loc.clone());
            MotionError::Plan { loc, source }
        };
        let plan = if spec.route.is_some() || !spec.speeds.is_empty() {
            WalkPlan::with_route_and_speeds(
                sk,
                spec.params,
                spec.route.clone(),
                &spec.speeds,
                scene.duration,
            )
            .map_err(plan_error)?
        } else {
            // Ramps and stairs: the straight one-speed walk moved onto the surface (flat
            // ground leaves the plan as it is); then its turns on the spot, while it stands
            // (the loader refuses them with a route, speed keys or terrain).
            WalkPlan::new(sk, spec.params)
                .and_then(|plan| {
                    plan.on_ground(&scene.ground.terrain, |i| scene.ground.describe(i))
                })
                .and_then(|plan| plan.with_turns(&spec.turns))
                .map_err(plan_error)?
        };
        let leg = |side: Side| {
            sk.leg(side)
                .map(|l| (l.hip, l.knee, l.ankle, l.toe_joint))
                .ok_or_else(|| MotionError::Plan {
                    loc: loc.clone(),
                    source: PlanError::Figure(format!("the {side:?} leg")),
                })
        };
        let legs = [leg(Side::Left)?, leg(Side::Right)?];
        let upper = upper_body::UpperBody::new(sk, &plan)?;
        Ok(Some(Walk { plan, legs, upper }))
    }

    /// The walk plan, when the scene walks.
    pub fn plan(&self) -> Option<&WalkPlan> {
        self.walk.as_ref().map(|w| &w.plan)
    }

    /// The walk (or rest) pose at `t` seconds, without the script; `sample` receives the
    /// walk's sample at `t` (untouched when the scene does not walk).
    fn walk_pose_at(&self, skeleton: &Skeleton, t: f64, sample: &mut WalkSample, pose: &mut Pose) {
        pose.local.clear();
        pose.local.resize(skeleton.len(), DQuat::IDENTITY);
        pose.root_position = skeleton.rest()[0];
        let Some(walk) = &self.walk else {
            return;
        };
        let plan = &walk.plan;
        plan.sample(t, sample);
        let pelvis = sample.pelvis;
        let prot = pelvis.rotation();
        pose.root_position = pelvis.position;
        pose.local[0] = prot;
        for side in Side::BOTH {
            let (hip, knee, ankle, toe) = walk.legs[side.index()];
            let foot = &sample.feet[side.index()];
            let sol = &sample.legs[side.index()];
            // The hip's parent frame is the pelvis (the root, through an unrotated
            // sacroiliac where the figure has one), which is the IK's limb frame.
            pose.local[hip] = sol.root_rot;
            pose.local[knee] = sol.mid_rot;
            pose.local[ankle] = match foot.rotation {
                Some(_) => sol.end_rot,
                None => crate::gait::plan::euler_quat(foot.ankle_euler),
            };
            if let Some(toe) = toe {
                pose.local[toe] = DQuat::from_rotation_x(-foot.toe_bend);
            }
        }
        walk.upper.pose(plan, t, prot, &mut pose.local);
    }

    /// The pelvis position averaged over one gait cycle centred on `t`, for following
    /// cameras (world, m): the camera glides instead of bobbing with each step.
    pub fn smoothed_root(&self, skeleton: &Skeleton, t: f64) -> DVec3 {
        match &self.walk {
            None => self
                .script
                .as_ref()
                .and_then(|s| s.root_position(t))
                .unwrap_or(skeleton.rest()[0]),
            Some(w) => {
                let tc = w.plan.params().t_cycle;
                let n = 8;
                let mut sum = DVec3::ZERO;
                for i in 0..n {
                    let dt = (i as f64 + 0.5) / n as f64 - 0.5;
                    sum += w.plan.pelvis_world(t + dt * tc).position;
                }
                sum / n as f64
            }
        }
    }

    /// The route's heading at the pelvis averaged over one gait cycle centred on `t`, rad
    /// (0 without a route): what a following side or front camera turns with, so it
    /// glides round a curve instead of swinging with each step.
    pub fn smoothed_heading(&self, t: f64) -> f64 {
        match &self.walk {
            Some(w) if w.plan.route().is_some() => {
                let tc = w.plan.params().t_cycle;
                let n = 8;
                let sum: f64 = (0..n)
                    .map(|i| {
                        let dt = (i as f64 + 0.5) / n as f64 - 0.5;
                        w.plan.heading(t + dt * tc, 0.0)
                    })
                    .sum();
                sum / n as f64
            }
            _ => 0.0,
        }
    }

    /// Forward kinematics convenience: pose at `t` and world positions.
    pub fn world_at(&self, skeleton: &Skeleton, t: f64, pose: &mut Pose, world: &mut WorldPose) {
        self.pose_at(skeleton, t, pose);
        skeleton.forward(pose, world);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::plan::counts;

    #[test]
    fn a_frame_sample_evaluates_the_pelvis_once_for_the_pose_and_each_leg_once() {
        let scene = crate::scene::builtin();
        let animator = Animator::new(&scene).expect("motion");
        let mut state = FrameState::new(&scene.skeleton);
        for i in 0..scene.frame_count {
            let t = i as f64 / scene.fps;
            let p0 = counts::PELVIS.with(|c| c.get());
            let l0 = counts::LEG_SOLVES.with(|c| c.get());
            animator.sample(&scene.skeleton, t, &mut state);
            // One for the pose, eight for the camera's follow point (its one-cycle average).
            assert_eq!(counts::PELVIS.with(|c| c.get()) - p0, 1 + 8, "frame {i}");
            assert_eq!(counts::LEG_SOLVES.with(|c| c.get()) - l0, 2, "frame {i}");
            // The state is the frame's, whatever was sampled before.
            let mut fresh = FrameState::new(&scene.skeleton);
            animator.sample(&scene.skeleton, t, &mut fresh);
            assert_eq!(fresh.world, state.world, "frame {i}");
            assert_eq!(fresh.follow, state.follow, "frame {i}");
        }
    }
}
