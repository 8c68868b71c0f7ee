//! A figure as parsed, before it is validated into a skeleton.

use glam::DVec3;

use crate::hanim::JointName;
use crate::skeleton::JointLimits;
use crate::xml::Loc;

/// One joint of a raw (not yet validated) figure tree.
#[derive(Debug, Clone)]
pub struct RawJoint {
    /// The joint.
    pub name: JointName,
    /// Where it was declared, for error messages (`None` for built-in figures).
    pub loc: Option<Loc>,
    /// Absolute rest centre, humanoid frame, metres.
    pub center: DVec3,
    /// Limits, radians.
    pub limits: JointLimits,
    /// Child joints.
    pub children: Vec<RawJoint>,
}

/// A site declared on a raw figure.
#[derive(Debug, Clone)]
pub struct RawSite {
    /// Site name.
    pub name: String,
    /// Joint whose segment carries it.
    pub joint: JointName,
    /// Absolute rest position, humanoid frame, metres.
    pub position: DVec3,
}

/// A rigid triangle mesh carried by one joint's segment (from X3D segment geometry).
#[derive(Debug, Clone, PartialEq)]
pub struct RawMesh {
    /// Joint whose segment carries the mesh.
    pub joint: JointName,
    /// Vertex rest positions: absolute, humanoid frame, metres (after the X3D humanoid's
    /// transform), unscaled (multiply by [`RawFigure::scale_for`] like the joint centres).
    pub vertices: Vec<DVec3>,
    /// Triangles as indices into `vertices`, in the file's winding order.
    pub triangles: Vec<[u32; 3]>,
}

/// A raw figure: a joint tree, sites, optional segment meshes and an optional declared
/// height.
#[derive(Debug, Clone)]
pub struct RawFigure {
    /// The root joint.
    pub root: RawJoint,
    /// Sites.
    pub sites: Vec<RawSite>,
    /// Declared body height, metres (top of the head above the ground).
    pub height: Option<f64>,
    /// Segment geometry per joint (empty for figures without geometry).
    pub meshes: Vec<RawMesh>,
    /// What the user should hear about how the file was read, each a line of the form
    /// `FILE:LINE:COL: warning: …` (X3D joints outside the H-Anim table, carried along on
    /// their nearest modelled ancestor). Empty for built-in figures.
    pub warnings: Vec<String>,
}
