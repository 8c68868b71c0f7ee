//! Low-level motion control in a scene (Memişoğlu et al., §4.1 and §5): `<path>` elements
//! (a Cardinal position curve timed by a velocity or distance curve — the double
//! interpolant), `<keyframes>` (joint angles over time) and `<goal>` (goal-directed motion
//! of a hand or foot). Parsed and resolved here into a [`Script`]; evaluated by
//! [`crate::motion`].
//!
//! All positions are world metres in the H-Anim frame, times scene seconds, angles degrees
//! in the file and radians once resolved.

use glam::DVec3;

use crate::curves::{
    CardinalSpline, CurveError, DistanceCurve, DoubleInterpolant, EulerKey, KeyframeTrack,
    SpeedProfile, VelocityCurve,
};
use crate::figure;
use crate::hanim::JointName;
use crate::skeleton::Skeleton;
use crate::xml::{Element, Loc, XmlError};

use super::limits::MAX_DURATION;

/// Joints a `<path>` may drive: the pelvis (root position) and the limb end joints (by IK).
pub const PATH_JOINTS: [JointName; 5] = [
    JointName::HumanoidRoot,
    JointName::LAnkle,
    JointName::RAnkle,
    JointName::LWrist,
    JointName::RWrist,
];

/// Joints a `<goal>` may drive: the hand and foot end joints (by IK).
pub const GOAL_JOINTS: [JointName; 4] = [
    JointName::LWrist,
    JointName::RWrist,
    JointName::LAnkle,
    JointName::RAnkle,
];

/// Largest coordinate magnitude of a path point or goal target, metres.
pub const MAX_COORD: f64 = 1000.0;

/// The scene's explicit motion curves, resolved and validated.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Script {
    /// `<path>` elements in file order (at most one per joint).
    pub paths: Vec<ScriptPath>,
    /// `<keyframes>` elements in file order (at most one per joint).
    pub keyframes: Vec<ScriptKeyframes>,
    /// `<goal>` elements in file order; per joint in time order, not overlapping.
    pub goals: Vec<ScriptGoal>,
}

impl Script {
    /// True when the scene has no explicit curves.
    pub fn is_empty(&self) -> bool {
        self.paths.is_empty() && self.keyframes.is_empty() && self.goals.is_empty()
    }
}

/// A joint moving along a path: world position `motion.position(t)` at scene time `t`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptPath {
    /// The driven joint (one of [`PATH_JOINTS`]).
    pub joint: JointName,
    /// Position curve (world, m) and kinetic curve over scene seconds.
    pub motion: DoubleInterpolant,
    /// The `<path>` element.
    pub loc: Loc,
}

/// Keyframed local rotation of one joint.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptKeyframes {
    /// The joint (the figure has it).
    pub joint: JointName,
    /// Euler keys (radians, scene seconds), YXZ order.
    pub track: KeyframeTrack,
    /// The `<keyframes>` element.
    pub loc: Loc,
}

/// A hand or foot moving to a world target.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptGoal {
    /// The end joint (one of [`GOAL_JOINTS`]).
    pub joint: JointName,
    /// When the motion starts, scene seconds.
    pub start: f64,
    /// When the end joint arrives, scene seconds (`> start`).
    pub arrive: f64,
    /// World target of the end joint's centre, metres.
    pub target: DVec3,
    /// The `<goal>` element.
    pub loc: Loc,
}

/// The joints an IK-driven end joint needs: `(root, mid, end)` names.
pub fn limb_chain(end: JointName) -> Option<[JointName; 3]> {
    use JointName as J;
    match end {
        J::LWrist => Some([J::LShoulder, J::LElbow, J::LWrist]),
        J::RWrist => Some([J::RShoulder, J::RElbow, J::RWrist]),
        J::LAnkle => Some([J::LHip, J::LKnee, J::LAnkle]),
        J::RAnkle => Some([J::RHip, J::RKnee, J::RAnkle]),
        _ => None,
    }
}

fn names(list: &[JointName]) -> String {
    list.iter()
        .map(|j| j.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A curve error as a located scene error.
fn curve_err(el: &Element, what: &str, e: CurveError) -> XmlError {
    el.error(format!("{what}: {e}"))
}

/// The joint named by `el`'s required `joint` attribute, which must be in `allowed`
/// (all joints when `None`) and in the figure (with its IK chain for limb ends).
fn joint_attr(
    el: &Element,
    allowed: Option<&[JointName]>,
    sk: &Skeleton,
) -> Result<JointName, XmlError> {
    let a = el.required("joint")?;
    let j = figure::joint_name(a)?;
    if let Some(allowed) = allowed {
        if !allowed.contains(&j) {
            return Err(XmlError {
                loc: a.loc.clone(),
                message: format!(
                    "<{}> cannot drive `{j}`; valid joints: {}",
                    el.name,
                    names(allowed)
                ),
            });
        }
    }
    let needed = limb_chain(j)
        .filter(|_| allowed.is_some())
        .map(|c| c.to_vec())
        .unwrap_or_else(|| vec![j]);
    if let Some(missing) = needed.iter().find(|n| sk.index_of(**n).is_none()) {
        let why = if needed.len() > 1 {
            format!(" (IK of `{j}` needs {})", names(&needed))
        } else {
            String::new()
        };
        return Err(XmlError {
            loc: a.loc.clone(),
            message: format!(
                "<{}>: the figure has no joint `{missing}`{why}; its joints: {}",
                el.name,
                names(sk.names())
            ),
        });
    }
    Ok(j)
}

/// A required number in `[min, max]`.
fn req_in(el: &Element, name: &str, min: f64, max: f64, unit: &str) -> Result<f64, XmlError> {
    el.required(name)?;
    el.f64_in(name, min, max, unit)?
        .ok_or_else(|| el.error(format!("<{}> needs `{name}`", el.name)))
}

fn point(el: &Element) -> Result<DVec3, XmlError> {
    el.check_attrs(&["x", "y", "z"])?;
    el.check_children(&[])?;
    Ok(DVec3::new(
        req_in(el, "x", -MAX_COORD, MAX_COORD, "m")?,
        req_in(el, "y", -MAX_COORD, MAX_COORD, "m")?,
        req_in(el, "z", -MAX_COORD, MAX_COORD, "m")?,
    ))
}

/// Keys `(t, value)` of a `<velocity>` (`v`, m/s) or `<distance>` (`s`, m) element.
fn kinetic_keys(el: &Element, value: &str, unit: &str) -> Result<Vec<(f64, f64)>, XmlError> {
    el.check_attrs(&[])?;
    el.check_children(&["key"])?;
    let mut keys = Vec::new();
    for k in el.children_named("key") {
        k.check_attrs(&["t", value])?;
        k.check_children(&[])?;
        let t = req_in(k, "t", 0.0, MAX_DURATION, "s")?;
        if let Some(&(prev, _)) = keys.last() {
            if t <= prev {
                return Err(k.error(format!(
                    "key time {t} s is not after the previous key ({prev} s); times must increase"
                )));
            }
        }
        keys.push((t, req_in(k, value, 0.0, 1.0e6, unit)?));
    }
    if keys.len() < 2 {
        return Err(el.error(format!(
            "<{}> needs at least 2 <key> elements, {} given",
            el.name,
            keys.len()
        )));
    }
    Ok(keys)
}

fn parse_path(el: &Element, sk: &Skeleton) -> Result<ScriptPath, XmlError> {
    el.check_attrs(&["joint", "tension", "start"])?;
    el.check_children(&["point", "velocity", "distance"])?;
    let joint = joint_attr(el, Some(&PATH_JOINTS), sk)?;
    let tension = el.f64_in("tension", -1.0, 1.0, "")?.unwrap_or(0.0);
    let start = el.f64_in("start", 0.0, MAX_DURATION, "s")?.unwrap_or(0.0);
    let points = el
        .children_named("point")
        .map(point)
        .collect::<Result<Vec<_>, _>>()?;
    if points.len() < 2 {
        return Err(el.error(format!(
            "<path> needs at least 2 <point> elements, {} given",
            points.len()
        )));
    }
    let spline = CardinalSpline::new(&points, tension).map_err(|e| curve_err(el, "<path>", e))?;
    let velocity = el.single_child("velocity")?;
    let distance = el.single_child("distance")?;
    let (kel, profile): (&Element, SpeedProfile) = match (velocity, distance) {
        (Some(v), None) => {
            let keys = kinetic_keys(v, "v", "m/s")?;
            let c = VelocityCurve::new(&keys).map_err(|e| curve_err(v, "<velocity>", e))?;
            (v, c.into())
        }
        (None, Some(d)) => {
            let keys = kinetic_keys(d, "s", "m")?;
            let c = DistanceCurve::new(&keys).map_err(|e| curve_err(d, "<distance>", e))?;
            (d, c.into())
        }
        (Some(_), Some(d)) => {
            return Err(d.error(
                "<path> has both <velocity> and <distance>; give one (the distance curve is \
                 the velocity curve's integral)",
            ))
        }
        (None, None) => {
            return Err(el.error(
                "<path> needs its timing: a <velocity> (keys t, v in m/s) or a <distance> \
                 (keys t, s in m)",
            ))
        }
    };
    let what = format!("<{}>", kel.name);
    let motion = DoubleInterpolant::starting_at(spline, profile, start)
        .map_err(|e| curve_err(kel, &what, e))?;
    Ok(ScriptPath {
        joint,
        motion,
        loc: el.loc.clone(),
    })
}

fn parse_keyframes(el: &Element, sk: &Skeleton) -> Result<ScriptKeyframes, XmlError> {
    el.check_attrs(&["joint", "tension"])?;
    el.check_children(&["key"])?;
    let joint = joint_attr(el, None, sk)?;
    let tension = el.f64_in("tension", -1.0, 1.0, "")?.unwrap_or(0.0);
    let mut keys: Vec<EulerKey> = Vec::new();
    for k in el.children_named("key") {
        k.check_attrs(&["t", "rx", "ry", "rz"])?;
        k.check_children(&[])?;
        let t = req_in(k, "t", 0.0, MAX_DURATION, "s")?;
        if let Some(prev) = keys.last() {
            if t <= prev.time {
                return Err(k.error(format!(
                    "key time {t} s is not after the previous key ({} s); times must increase",
                    prev.time
                )));
            }
        }
        let angle = |n: &str| -> Result<f64, XmlError> {
            Ok(k.f64_in(n, -3600.0, 3600.0, "degrees")?
                .unwrap_or(0.0)
                .to_radians())
        };
        keys.push(EulerKey::new(t, angle("rx")?, angle("ry")?, angle("rz")?));
    }
    if keys.is_empty() {
        return Err(el.error("<keyframes> needs at least one <key t rx ry rz> (degrees)"));
    }
    let track = KeyframeTrack::new(&keys, tension).map_err(|e| curve_err(el, "<keyframes>", e))?;
    Ok(ScriptKeyframes {
        joint,
        track,
        loc: el.loc.clone(),
    })
}

fn parse_goal(
    el: &Element,
    sk: &Skeleton,
    previous: Option<&ScriptGoal>,
) -> Result<ScriptGoal, XmlError> {
    el.check_attrs(&["joint", "t", "x", "y", "z", "start"])?;
    el.check_children(&[])?;
    let joint = joint_attr(el, Some(&GOAL_JOINTS), sk)?;
    let arrive = req_in(el, "t", 0.0, MAX_DURATION, "s")?;
    let target = DVec3::new(
        req_in(el, "x", -MAX_COORD, MAX_COORD, "m")?,
        req_in(el, "y", -MAX_COORD, MAX_COORD, "m")?,
        req_in(el, "z", -MAX_COORD, MAX_COORD, "m")?,
    );
    let start = el
        .f64_in("start", 0.0, MAX_DURATION, "s")?
        .or(previous.map(|p| p.arrive))
        .unwrap_or(0.0);
    if let Some(p) = previous {
        if start < p.arrive {
            return Err(el.error(format!(
                "<goal> for `{joint}` starts at {start} s, before the previous goal for it \
                 (line {}) arrives at {} s; goals of one joint must follow each other",
                p.loc.line, p.arrive
            )));
        }
    }
    if arrive <= start {
        return Err(el.error(format!(
            "<goal> arrival t = {arrive} s is not after its start {start} s"
        )));
    }
    Ok(ScriptGoal {
        joint,
        start,
        arrive,
        target,
        loc: el.loc.clone(),
    })
}

/// Parses the `<path>`, `<keyframes>` and `<goal>` children of `root` for the figure `sk`.
pub fn parse_script(root: &Element, sk: &Skeleton) -> Result<Script, XmlError> {
    let mut script = Script::default();
    for el in &root.children {
        match el.name.as_str() {
            "path" => {
                let p = parse_path(el, sk)?;
                if let Some(q) = script.paths.iter().find(|q| q.joint == p.joint) {
                    return Err(el.error(format!(
                        "a second <path> for `{}` (the first is at line {}); one path per joint",
                        p.joint, q.loc.line
                    )));
                }
                script.paths.push(p);
            }
            "keyframes" => {
                let k = parse_keyframes(el, sk)?;
                if let Some(q) = script.keyframes.iter().find(|q| q.joint == k.joint) {
                    return Err(el.error(format!(
                        "a second <keyframes> for `{}` (the first is at line {}); merge the keys",
                        k.joint, q.loc.line
                    )));
                }
                script.keyframes.push(k);
            }
            "goal" => {
                let joint = el
                    .attr("joint")
                    .and_then(|a| JointName::parse(a.value.trim()));
                let previous = script.goals.iter().rev().find(|g| Some(g.joint) == joint);
                let g = parse_goal(el, sk, previous)?;
                script.goals.push(g);
            }
            _ => {}
        }
    }
    Ok(script)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_cover_every_ik_joint() {
        for j in GOAL_JOINTS {
            assert!(limb_chain(j).is_some());
        }
        assert!(limb_chain(JointName::HumanoidRoot).is_none());
    }
}
