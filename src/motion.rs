//! Motion: the pose of the figure at any time, a pure function of (scene, t).
//!
//! Until the walk lands, a `<walk>` moves the rest-pose figure along +Z at its velocity.

use glam::DVec3;

use crate::scene::Scene;
use crate::skeleton::{Pose, Skeleton};

/// Evaluates the scene's motion at any time.
#[derive(Debug, Clone)]
pub struct Animator {
    velocity: f64,
}

/// Errors building the motion of a scene.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// Walk parameters that contradict each other or the laws.
    #[error("{0}")]
    Walk(String),
}

impl Animator {
    /// Builds the motion for a scene.
    pub fn new(scene: &Scene) -> Result<Animator, MotionError> {
        let velocity = scene.walk.as_ref().and_then(|w| w.velocity).unwrap_or(0.0);
        Ok(Animator { velocity })
    }

    /// The pose at time `t` seconds, written into `pose` (resized as needed).
    pub fn pose_at(&self, skeleton: &Skeleton, t: f64, pose: &mut Pose) {
        pose.local.clear();
        pose.local.resize(skeleton.len(), glam::DQuat::IDENTITY);
        pose.root_position = skeleton.rest()[0] + DVec3::new(0.0, 0.0, self.velocity * t);
    }

    /// The pelvis position smoothed over a gait cycle, for following cameras (world, m).
    pub fn smoothed_root(&self, skeleton: &Skeleton, t: f64) -> DVec3 {
        skeleton.rest()[0] + DVec3::new(0.0, 0.0, self.velocity * t)
    }
}
