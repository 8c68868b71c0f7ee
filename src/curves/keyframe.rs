//! Keyframed joint rotations: per-axis Euler angles interpolated by timed Cardinal splines.

use glam::{DQuat, DVec3, EulerRot};

use super::cardinal::{check_tension, TimedCardinal};
use super::error::{check_finite, check_times, CurveError};

/// One keyframe: a time and Euler angles about the joint's local X, Y, Z axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerKey {
    /// Time, seconds.
    pub time: f64,
    /// Rotation about X, radians.
    pub rx: f64,
    /// Rotation about Y, radians.
    pub ry: f64,
    /// Rotation about Z, radians.
    pub rz: f64,
}

impl EulerKey {
    /// A key at `time` seconds with angles `rx, ry, rz` in radians.
    pub fn new(time: f64, rx: f64, ry: f64, rz: f64) -> Self {
        EulerKey { time, rx, ry, rz }
    }
}

/// A joint's keyframed rotation.
///
/// Each of `rx`, `ry`, `rz` is interpolated on its own by a [`TimedCardinal`] with the track's
/// tension, and the rotation is `DQuat::from_euler(EulerRot::YXZ, ry, rx, rz)` (the project
/// convention). Angles are taken literally, with no wrapping: keys 170° → 190° pass through
/// 180°, and 170° → −170° turns the long way through 0°. Because the angles are continuous in
/// time and the Euler map is continuous, the quaternion never flips sign or jumps between
/// frames (unlike slerp between keys re-wrapped to (−180°, 180°]).
///
/// Before the first key and after the last the end key is held. A track with one key is that
/// constant rotation.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyframeTrack {
    curve: Option<TimedCardinal<DVec3>>,
    first: EulerKey,
}

impl KeyframeTrack {
    /// Builds a track from `keys` (at least 1, finite, strictly increasing times) with tension
    /// `tension` in `[-1, 1]` (0 = Catmull–Rom).
    pub fn new(keys: &[EulerKey], tension: f64) -> Result<Self, CurveError> {
        let Some(&first) = keys.first() else {
            return Err(CurveError::TooFewPoints {
                what: "keyframes",
                got: 0,
                min: 1,
            });
        };
        check_tension(tension)?;
        let times: Vec<f64> = keys.iter().map(|k| k.time).collect();
        check_times(&times)?;
        for (i, k) in keys.iter().enumerate() {
            for a in [k.rx, k.ry, k.rz] {
                check_finite("keyframe angle", i, a)?;
            }
        }
        let curve = if keys.len() >= 2 {
            let pts: Vec<(f64, DVec3)> = keys
                .iter()
                .map(|k| (k.time, DVec3::new(k.rx, k.ry, k.rz)))
                .collect();
            Some(TimedCardinal::new(&pts, tension)?)
        } else {
            None
        };
        Ok(KeyframeTrack { curve, first })
    }

    /// Euler angles `(rx, ry, rz)` in radians at time `t` seconds.
    pub fn euler(&self, t: f64) -> DVec3 {
        match &self.curve {
            Some(c) => c.eval(t),
            None => DVec3::new(self.first.rx, self.first.ry, self.first.rz),
        }
    }

    /// Angular rates `(drx/dt, dry/dt, drz/dt)` in rad/s; zero outside the key range.
    pub fn euler_rate(&self, t: f64) -> DVec3 {
        match &self.curve {
            Some(c) => c.derivative(t),
            None => DVec3::ZERO,
        }
    }

    /// The rotation at time `t` seconds: `DQuat::from_euler(EulerRot::YXZ, ry, rx, rz)`.
    pub fn rotation(&self, t: f64) -> DQuat {
        let e = self.euler(t);
        DQuat::from_euler(EulerRot::YXZ, e.y, e.x, e.z)
    }

    /// First key time, seconds.
    pub fn start(&self) -> f64 {
        self.curve.as_ref().map_or(self.first.time, |c| c.start())
    }

    /// Last key time, seconds.
    pub fn end(&self) -> f64 {
        self.curve.as_ref().map_or(self.first.time, |c| c.end())
    }
}
