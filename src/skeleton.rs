//! The built, immutable skeleton and forward kinematics.
//!
//! A [`Skeleton`] is built once from a raw figure tree ([`crate::figure::RawFigure`]) and
//! validated (one root, unique joint names, bone lengths > 0, ordered joint limits). It is
//! stored as flat arrays in depth-first order, so a parent always precedes its children
//! and forward kinematics is one forward pass.
//!
//! Spaces: **model space** is the H-Anim humanoid frame of the rest pose (+Y up, +Z the
//! figure's front, +X the figure's left, metres, origin on the ground between the feet).
//! **World space** uses the same axes; the walk moves the figure along +Z in it.
//! Joint rotations are H-Anim style: relative to the rest pose, expressed in the parent's
//! frame (at rest every frame is aligned with the humanoid frame).

use glam::{DQuat, DVec3};

use crate::hanim::{JointName, JOINT_COUNT};

/// Which side of the body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The figure's left (+X).
    Left,
    /// The figure's right (−X).
    Right,
}

impl Side {
    /// Both sides, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// `l` or `r`, as in H-Anim names.
    pub fn prefix(self) -> &'static str {
        match self {
            Side::Left => "l",
            Side::Right => "r",
        }
    }

    /// 0 for left, 1 for right.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }

    /// The other side.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// The foot's toe joint, at the ball: the metatarsal (H-Anim LOA 2) if `has` it, else the
    /// midtarsal (LOA 1), else none. `has` decides what counts as having a joint (declared in
    /// the figure, or also placed between heel and toe); it is asked in that order and no
    /// further than the first yes.
    pub fn toe_joint(self, mut has: impl FnMut(JointName) -> bool) -> Option<JointName> {
        let candidates = match self {
            Side::Left => [JointName::LMetatarsal, JointName::LMidtarsal],
            Side::Right => [JointName::RMetatarsal, JointName::RMidtarsal],
        };
        candidates.into_iter().find(|&j| has(j))
    }
}

/// Joint limits as YXZ Euler ranges (q = Ry·Rx·Rz) of the joint's local rotation, radians.
/// `None` on an axis means unlimited.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointLimits {
    /// Range of the rotation about X (the figure's left axis), radians.
    pub x: Option<(f64, f64)>,
    /// Range of the rotation about Y (up), radians.
    pub y: Option<(f64, f64)>,
    /// Range of the rotation about Z (forward), radians.
    pub z: Option<(f64, f64)>,
}

impl JointLimits {
    /// True when no axis is limited.
    pub fn is_unlimited(&self) -> bool {
        self.x.is_none() && self.y.is_none() && self.z.is_none()
    }

    /// The same limits in the IK's form (an unlimited axis spans the whole circle);
    /// `None` when no axis is limited.
    pub fn to_ik(&self) -> Option<crate::ik::JointLimits> {
        if self.is_unlimited() {
            return None;
        }
        let range = |r: Option<(f64, f64)>| {
            r.map_or([-std::f64::consts::PI, std::f64::consts::PI], |(lo, hi)| {
                [lo, hi]
            })
        };
        Some(crate::ik::JointLimits {
            x: range(self.x),
            y: range(self.y),
            z: range(self.z),
        })
    }
}

/// A named point rigidly attached to a joint's segment (heel, toe, hand tip).
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    /// Site name (`l_heel`, `r_toe`, `l_hand_tip`, …).
    pub name: String,
    /// Index of the joint whose segment carries the site.
    pub joint: usize,
    /// Rest position, model space, metres.
    pub rest: DVec3,
}

/// Surface geometry rigidly attached to one joint's segment (from an X3D figure).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentMesh {
    /// Index of the joint whose segment carries the mesh.
    pub joint: usize,
    /// Vertex rest positions, model space, metres.
    pub vertices: Vec<DVec3>,
    /// Triangles as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

/// Indices of one leg's joints and contact sites.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    /// Hip joint index.
    pub hip: usize,
    /// Knee joint index.
    pub knee: usize,
    /// Ankle joint index.
    pub ankle: usize,
    /// Heel contact site index (into [`Skeleton::sites`]).
    pub heel: usize,
    /// Toe tip contact site index.
    pub toe: usize,
    /// Ball of the foot (toe-off pivot): the toe joint's centre, or a point on the sole
    /// without one; model space rest position, metres.
    pub ball: DVec3,
    /// The toe joint at the ball ([`Side::toe_joint`]: metatarsal, else midtarsal), if the
    /// figure has one between heel and toe: it keeps the toes flat while the heel rises.
    pub toe_joint: Option<usize>,
}

/// Indices of one arm's joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm {
    /// Shoulder joint index.
    pub shoulder: usize,
    /// Elbow joint index.
    pub elbow: usize,
    /// Wrist joint index.
    pub wrist: usize,
}

/// Errors building a skeleton from a raw figure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SkeletonError {
    /// The figure has no joints.
    #[error("the figure has no joints")]
    Empty,
    /// The same joint name appears twice.
    #[error("joint `{0}` appears twice in the figure")]
    DuplicateJoint(JointName),
    /// A joint sits exactly where its parent does, so the bone has no direction.
    #[error(
        "joint `{joint}` has the same centre as its parent `{parent}`: bones need a length > 0"
    )]
    ZeroBone {
        /// The child joint.
        joint: JointName,
        /// Its parent.
        parent: JointName,
    },
    /// A limit's minimum exceeds its maximum.
    #[error("joint `{joint}`: limit on axis {axis} has min {min}° > max {max}°")]
    BadLimit {
        /// The joint.
        joint: JointName,
        /// `x`, `y` or `z`.
        axis: char,
        /// Minimum, degrees.
        min: f64,
        /// Maximum, degrees.
        max: f64,
    },
    /// Too many joints.
    #[error("the figure has {0} joints; the limit is {max}", max = MAX_JOINTS)]
    TooManyJoints(usize),
    /// A site names a joint the figure lacks.
    #[error("site `{site}` is attached to joint `{joint}`, which the figure lacks")]
    SiteJoint {
        /// The site.
        site: String,
        /// The joint it names.
        joint: JointName,
    },
}

/// Most joints a figure may have (H-Anim LOA3 has 94; V2 LOA4 146).
pub const MAX_JOINTS: usize = 256;

/// The immutable, validated skeleton.
#[derive(Debug, Clone)]
pub struct Skeleton {
    names: Vec<JointName>,
    parents: Vec<Option<usize>>,
    rest: Vec<DVec3>,
    limits: Vec<JointLimits>,
    index: [Option<u16>; JOINT_COUNT],
    sites: Vec<Site>,
    height: f64,
    meshes: Vec<SegmentMesh>,
}

/// One joint handed to [`Skeleton::from_parts`], in depth-first order.
#[derive(Debug, Clone)]
pub struct JointSpec {
    /// The joint.
    pub name: JointName,
    /// Index of the parent in the same list (must precede this entry), `None` for the root.
    pub parent: Option<usize>,
    /// Rest centre, model space, metres.
    pub center: DVec3,
    /// Limits, radians.
    pub limits: JointLimits,
}

impl Skeleton {
    /// Builds and validates a skeleton from joints in depth-first order and sites.
    ///
    /// `height` is the body height in metres (top of the head above the ground).
    pub fn from_parts(
        joints: Vec<JointSpec>,
        sites: Vec<(String, JointName, DVec3)>,
        height: f64,
    ) -> Result<Skeleton, SkeletonError> {
        if joints.is_empty() {
            return Err(SkeletonError::Empty);
        }
        if joints.len() > MAX_JOINTS {
            return Err(SkeletonError::TooManyJoints(joints.len()));
        }
        let mut index = [None; JOINT_COUNT];
        for (i, j) in joints.iter().enumerate() {
            if index[j.name as usize].is_some() {
                return Err(SkeletonError::DuplicateJoint(j.name));
            }
            index[j.name as usize] = Some(i as u16);
            if let Some(p) = j.parent {
                debug_assert!(p < i, "parents precede children");
                if joints[p].center.distance(j.center) < 1e-9 {
                    return Err(SkeletonError::ZeroBone {
                        joint: j.name,
                        parent: joints[p].name,
                    });
                }
            }
            for (axis, lim) in [('x', j.limits.x), ('y', j.limits.y), ('z', j.limits.z)] {
                if let Some((lo, hi)) = lim {
                    if lo > hi {
                        return Err(SkeletonError::BadLimit {
                            joint: j.name,
                            axis,
                            min: lo.to_degrees(),
                            max: hi.to_degrees(),
                        });
                    }
                }
            }
        }
        let mut site_list = Vec::with_capacity(sites.len());
        for (name, joint, pos) in sites {
            let Some(ji) = index[joint as usize] else {
                return Err(SkeletonError::SiteJoint { site: name, joint });
            };
            site_list.push(Site {
                name,
                joint: ji as usize,
                rest: pos,
            });
        }
        Ok(Skeleton {
            names: joints.iter().map(|j| j.name).collect(),
            parents: joints.iter().map(|j| j.parent).collect(),
            rest: joints.iter().map(|j| j.center).collect(),
            limits: joints.iter().map(|j| j.limits).collect(),
            index,
            sites: site_list,
            height,
            meshes: Vec::new(),
        })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Always false: a built skeleton has at least its root.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Joint names in depth-first order.
    pub fn names(&self) -> &[JointName] {
        &self.names
    }

    /// Parent index of each joint (`None` for the root, index 0).
    pub fn parents(&self) -> &[Option<usize>] {
        &self.parents
    }

    /// Rest centres, model space, metres.
    pub fn rest(&self) -> &[DVec3] {
        &self.rest
    }

    /// Limits per joint.
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// Sites (heel, toe, …).
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// Body height, metres.
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Segment meshes (empty for figures without geometry).
    pub fn meshes(&self) -> &[SegmentMesh] {
        &self.meshes
    }

    /// Attaches segment meshes; those naming a joint the figure lacks, or with an index out
    /// of range, are dropped (the importer validates them; this keeps the invariant).
    pub fn with_meshes(mut self, meshes: Vec<(JointName, Vec<DVec3>, Vec<[u32; 3]>)>) -> Skeleton {
        for (joint, vertices, triangles) in meshes {
            let Some(j) = self.index_of(joint) else {
                continue;
            };
            let n = vertices.len() as u32;
            let triangles: Vec<[u32; 3]> = triangles
                .into_iter()
                .filter(|t| t.iter().all(|&i| i < n))
                .collect();
            if !triangles.is_empty() {
                self.meshes.push(SegmentMesh {
                    joint: j,
                    vertices,
                    triangles,
                });
            }
        }
        self
    }

    /// Index of a joint, if the figure has it.
    pub fn index_of(&self, name: JointName) -> Option<usize> {
        self.index[name as usize].map(usize::from)
    }

    /// Index of a site by name.
    pub fn site_index(&self, name: &str) -> Option<usize> {
        self.sites.iter().position(|s| s.name == name)
    }

    /// The parent of `joint` (an index into this skeleton's joints), `None` for the root.
    pub fn parent_of(&self, joint: usize) -> Option<usize> {
        self.parents[joint]
    }

    /// The leg chain of one side, if the figure has hip, knee, ankle, heel and toe.
    pub fn leg(&self, side: Side) -> Option<Leg> {
        let (h, k, a) = match side {
            Side::Left => (JointName::LHip, JointName::LKnee, JointName::LAnkle),
            Side::Right => (JointName::RHip, JointName::RKnee, JointName::RAnkle),
        };
        let hip = self.index_of(h)?;
        let knee = self.index_of(k)?;
        let ankle = self.index_of(a)?;
        let heel = self.site_index(&format!("{}_heel", side.prefix()))?;
        let toe = self.site_index(&format!("{}_toe", side.prefix()))?;
        let heel_p = self.sites[heel].rest;
        let toe_p = self.sites[toe].rest;
        // The ball (metatarsophalangeal line) is where the foot rolls at toe-off: the
        // toe joint's centre when the figure has one (the hind foot and the toes then turn
        // about the same point, so the toes stay put), else ~73 % of the way heel → toe on
        // the sole, the proportion of the H-Anim default foot.
        let between = |j: usize| self.rest[j].z > heel_p.z && self.rest[j].z < toe_p.z;
        let toe_joint = side
            .toe_joint(|name| self.index_of(name).is_some_and(between))
            .and_then(|name| self.index_of(name));
        let ball = toe_joint
            .map(|j| self.rest[j])
            .unwrap_or_else(|| heel_p.lerp(toe_p, 0.73));
        Some(Leg {
            hip,
            knee,
            ankle,
            heel,
            toe,
            ball,
            toe_joint,
        })
    }

    /// The arm chain of one side, if the figure has shoulder, elbow and wrist.
    pub fn arm(&self, side: Side) -> Option<Arm> {
        let (s, e, w) = match side {
            Side::Left => (JointName::LShoulder, JointName::LElbow, JointName::LWrist),
            Side::Right => (JointName::RShoulder, JointName::RElbow, JointName::RWrist),
        };
        Some(Arm {
            shoulder: self.index_of(s)?,
            elbow: self.index_of(e)?,
            wrist: self.index_of(w)?,
        })
    }

    /// Joints the walk needs that this figure lacks (empty when it can walk).
    pub fn missing_for_walk(&self) -> Vec<String> {
        let mut missing = Vec::new();
        for j in [
            JointName::HumanoidRoot,
            JointName::LHip,
            JointName::LKnee,
            JointName::LAnkle,
            JointName::RHip,
            JointName::RKnee,
            JointName::RAnkle,
        ] {
            if self.index_of(j).is_none() {
                missing.push(j.as_str().to_string());
            }
        }
        for s in ["l_heel", "l_toe", "r_heel", "r_toe"] {
            if self.site_index(s).is_none() {
                missing.push(format!("site {s}"));
            }
        }
        missing
    }

    /// A pose with every joint at rest and the root at its rest position.
    pub fn rest_pose(&self) -> Pose {
        Pose {
            root_position: self.rest[0],
            local: vec![DQuat::IDENTITY; self.len()],
        }
    }

    /// Forward kinematics: local rotations → world positions and rotations.
    ///
    /// `out` is resized once and reused; no allocation after the first call.
    pub fn forward(&self, pose: &Pose, out: &mut WorldPose) {
        let n = self.len();
        out.pos.resize(n, DVec3::ZERO);
        out.rot.resize(n, DQuat::IDENTITY);
        for i in 0..n {
            match self.parents[i] {
                None => {
                    out.pos[i] = pose.root_position;
                    out.rot[i] = pose.local[i];
                }
                Some(p) => {
                    let offset = self.rest[i] - self.rest[p];
                    out.pos[i] = out.pos[p] + out.rot[p] * offset;
                    out.rot[i] = (out.rot[p] * pose.local[i]).normalize();
                }
            }
        }
    }

    /// World position of a site in a posed skeleton.
    pub fn site_world(&self, site: usize, world: &WorldPose) -> DVec3 {
        let s = &self.sites[site];
        world.pos[s.joint] + world.rot[s.joint] * (s.rest - self.rest[s.joint])
    }
}

/// The animated state of a skeleton at one instant: the root's world position and every
/// joint's local rotation (relative to rest, in the parent's frame; the root's is its
/// world rotation).
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// World position of the root joint's centre, metres.
    pub root_position: DVec3,
    /// Local rotation per joint, depth-first order.
    pub local: Vec<DQuat>,
}

/// World positions and rotations of every joint, the output of forward kinematics.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorldPose {
    /// World position per joint, metres.
    pub pos: Vec<DVec3>,
    /// World rotation per joint (relative to rest).
    pub rot: Vec<DQuat>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figure::builtin_skeleton;

    #[test]
    fn the_toe_joint_is_the_metatarsal_else_the_midtarsal() {
        use JointName::*;
        let asked = |side: Side, has: &[JointName]| {
            let mut seen = Vec::new();
            let got = side.toe_joint(|j| {
                seen.push(j);
                has.contains(&j)
            });
            (got, seen)
        };
        assert_eq!(
            asked(Side::Left, &[LMidtarsal, LMetatarsal]),
            (Some(LMetatarsal), vec![LMetatarsal])
        );
        assert_eq!(
            asked(Side::Right, &[RMidtarsal, LMetatarsal]),
            (Some(RMidtarsal), vec![RMetatarsal, RMidtarsal])
        );
        assert_eq!(asked(Side::Left, &[RMetatarsal]).0, None);
        // The built-in figure has both on each side, between heel and toe.
        let sk = builtin_skeleton(1.75).unwrap();
        for side in Side::BOTH {
            let leg = sk.leg(side).unwrap();
            let want = side.toe_joint(|_| true).and_then(|j| sk.index_of(j));
            assert_eq!(leg.toe_joint, want, "{side:?}");
        }
    }

    #[test]
    fn rest_pose_reproduces_rest_centres() {
        let sk = builtin_skeleton(1.75).unwrap();
        let mut w = WorldPose::default();
        sk.forward(&sk.rest_pose(), &mut w);
        for (a, b) in w.pos.iter().zip(sk.rest()) {
            assert!(a.distance(*b) < 1e-12);
        }
    }

    #[test]
    fn rotating_the_hip_moves_the_leg_rigidly() {
        let sk = builtin_skeleton(1.75).unwrap();
        let mut pose = sk.rest_pose();
        let hip = sk.index_of(JointName::LHip).unwrap();
        let knee = sk.index_of(JointName::LKnee).unwrap();
        let ankle = sk.index_of(JointName::LAnkle).unwrap();
        pose.local[hip] = DQuat::from_rotation_x(-0.5);
        let mut w = WorldPose::default();
        sk.forward(&pose, &mut w);
        let rest = sk.rest();
        assert!(
            ((w.pos[knee] - w.pos[hip]).length() - (rest[knee] - rest[hip]).length()).abs() < 1e-12
        );
        assert!(
            ((w.pos[ankle] - w.pos[knee]).length() - (rest[ankle] - rest[knee]).length()).abs()
                < 1e-12
        );
        // Negative rotation about +X swings the leg forward (+Z).
        assert!(w.pos[ankle].z > rest[ankle].z + 0.2);
    }
}
