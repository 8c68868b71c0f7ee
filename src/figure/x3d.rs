//! X3D H-Anim humanoid import.
//!
//! Reads the rest skeleton, the feature-point sites and the segment geometry of an
//! `HAnimHumanoid` in an X3D (XML encoding) document, in either form:
//!
//! * the X3D 3.x nodes `HAnimHumanoid`, `HAnimJoint`, `HAnimSegment`, `HAnimSite`;
//! * the H-Anim 1.1 prototype form, `<ProtoInstance name="Joint">` with
//!   `<fieldValue name="center" value="…"/>` and `<fieldValue name="children">…`
//!   (`Humanoid`, `Joint`, `Segment`, `Site`; the 1.1 field `humanoidBody` is read as
//!   `skeleton`).
//!
//! Conventions of the files, and what we do with them:
//!
//! * The skeleton is the humanoid's joint children with `containerField='skeleton'` (or
//!   no containerField). `USE` copies in the `joints`, `segments` and `sites` lists are
//!   references, not new nodes. Lily-style files put the whole tree under
//!   `containerField='joints'` and only a `USE` under `skeleton`: `USE` is resolved to its
//!   `DEF` wherever it appears. A file with no skeleton field at all falls back to the
//!   one joint tree declared under `joints`.
//! * A joint's `center` is its absolute rest position in the humanoid frame (moved by the
//!   joint's own `translation`, zero in a rest-pose file). Nodes are
//!   composed as X3D transforms, `T · C · R · SR · S · −SR · −C` each, nested (the humanoid's `translation`, `rotation` (axis-angle),
//!   `scale`, `scaleOrientation`, `center`; likewise any `Transform` and the joints' own
//!   transform fields, identity in a rest-pose file), so a centimetre file whose humanoid
//!   has `scale='0.01 0.01 0.01'` yields metre centres.
//! * A joint's parent is its nearest ancestor joint in the X3D tree, so files that skip
//!   levels of articulation are fine.
//! * Names: the `name` field, else the `DEF` (with any `prefix_` stripped when the whole
//!   DEF is not a joint name). H-Anim 1.1, 200x and V2 spellings and the `hanim_` prefix
//!   are accepted whatever the humanoid's `version` says. V2 LOA4 foot and hand joints
//!   that strider does not model ([`V2_UNMODELLED`]) are merged into their nearest
//!   modelled ancestor (their sites and geometry ride on it). Any other name is carried
//!   along the same way, with a warning ([`RawFigure::warnings`]) that lists the names with
//!   their positions; it is an error when the skeleton's root itself is not a modelled
//!   joint, or when the modelled and carried joints together pass [`MAX_JOINTS`].
//! * Sites (`HAnimSite` inside segments) keep their names; their `translation` composed
//!   with the enclosing transforms is an absolute humanoid-frame position (true of the
//!   Web3D files). Contact sites for the walk are derived from the feature points:
//!   `l_heel`/`r_heel` from `*_calcaneous_post_pt` and `l_toe`/`r_toe` from
//!   `*_forefoot_tip` (else `*_middistal_tip`, else `*_digit2_pt`), projected to the
//!   ground plane y = 0 and attached to that side's ankle (the foot the walk places is
//!   the ankle's rigid body, as for the built-in figure).
//! * Joint limits `llimit`/`ulimit` (3 numbers each, radians, about the joint's X, Y, Z
//!   axes) become [`JointLimits`]; an axis whose two limits are both 0 is unlimited (the
//!   X3D default `0 0 0` means "no limits").
//! * Geometry: every `Shape` with an `IndexedFaceSet` + `Coordinate` inside a joint's
//!   segment becomes a [`RawMesh`] on that joint (polygons fan-triangulated). A seamless
//!   skin (`Coordinate containerField='skinCoord'` and shapes under `skin` that `USE` it)
//!   is split rigidly: each skin vertex goes to the joint with the largest
//!   `skinCoordWeight` for it, each triangle to the joint owning most of its vertices.
//!   Other geometry nodes (`Sphere`, `Box`, `IndexedLineSet`, …) are ignored.

use std::collections::{HashMap, HashSet};

use glam::{DAffine3, DQuat, DVec3};

use super::error::FigureError;
use super::raw::{RawFigure, RawJoint, RawMesh, RawSite};
use crate::hanim::JointName;
use crate::skeleton::{JointLimits, Side, MAX_JOINTS};
use crate::xml::{self, Attr, Element, Loc, XmlError};

/// ISO 19774-1:2019 (V2) LOA4 joint names that have no counterpart in strider's H-Anim
/// 1.1 / 200x joint table. A file may use them: they are merged into their nearest
/// modelled ancestor joint.
pub const V2_UNMODELLED: [&str; 52] = [
    "l_talocalcaneonavicular",
    "l_cuneonavicular_1",
    "l_tarsometatarsal_1",
    "l_metatarsophalangeal_1",
    "l_tarsal_interphalangeal_1",
    "l_cuneonavicular_2",
    "l_tarsal_proximal_interphalangeal_2",
    "l_cuneonavicular_3",
    "l_tarsometatarsal_3",
    "l_metatarsophalangeal_3",
    "l_tarsal_proximal_interphalangeal_3",
    "l_tarsal_distal_interphalangeal_3",
    "l_calcaneuscuboid",
    "l_transversetarsal",
    "l_tarsometatarsal_4",
    "l_metatarsophalangeal_4",
    "l_tarsal_proximal_interphalangeal_4",
    "l_tarsal_distal_interphalangeal_4",
    "l_tarsometatarsal_5",
    "l_metatarsophalangeal_5",
    "l_tarsal_proximal_interphalangeal_5",
    "l_tarsal_distal_interphalangeal_5",
    "r_talocalcaneonavicular",
    "r_cuneonavicular_1",
    "r_tarsometatarsal_1",
    "r_metatarsophalangeal_1",
    "r_tarsal_interphalangeal_1",
    "r_cuneonavicular_2",
    "r_tarsal_proximal_interphalangeal_2",
    "r_cuneonavicular_3",
    "r_tarsometatarsal_3",
    "r_metatarsophalangeal_3",
    "r_tarsal_proximal_interphalangeal_3",
    "r_tarsal_distal_interphalangeal_3",
    "r_calcaneuscuboid",
    "r_transversetarsal",
    "r_tarsometatarsal_4",
    "r_metatarsophalangeal_4",
    "r_tarsal_proximal_interphalangeal_4",
    "r_tarsal_distal_interphalangeal_4",
    "r_tarsometatarsal_5",
    "r_metatarsophalangeal_5",
    "r_tarsal_proximal_interphalangeal_5",
    "r_tarsal_distal_interphalangeal_5",
    "l_midcarpal_1",
    "l_midcarpal_2",
    "l_midcarpal_3",
    "l_midcarpal_4_5",
    "r_midcarpal_1",
    "r_midcarpal_2",
    "r_midcarpal_3",
    "r_midcarpal_4_5",
];

/// Feature-point sites a heel contact site is derived from, best first (without the
/// `l_`/`r_` prefix).
const HEEL_SOURCES: [&str; 4] = [
    "calcaneous_post_pt",
    "calcaneus_post_pt",
    "calcaneous_posterior_pt",
    "calcaneus_posterior_pt",
];

/// Sites a toe contact site is derived from, best first (without the side prefix).
const TOE_SOURCES: [&str; 4] = ["forefoot_tip", "middistal_tip", "toe_tip", "digit2_pt"];

/// Most node visits while walking the skeleton: bounds the work `USE` fan-out can cause.
const MAX_VISITS: usize = 2_000_000;

/// The node types the importer understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Humanoid,
    Joint,
    Segment,
    Site,
    Transform,
    Group,
    Shape,
    FaceSet,
    Coordinate,
    Other,
}

/// One X3D node, normalised from either the node form or the ProtoInstance form.
#[derive(Debug)]
struct Node {
    kind: Kind,
    /// Node type as written (element name or prototype name), for messages.
    type_name: String,
    loc: Loc,
    /// Value fields (attributes, or `fieldValue` values with the fieldValue's position).
    fields: Vec<Attr>,
    def: Option<String>,
    use_: Option<Attr>,
    /// Explicit `containerField` (or the `fieldValue` name holding the node).
    container: Option<String>,
    children: Vec<Node>,
}

impl Node {
    fn field(&self, name: &str) -> Option<&Attr> {
        self.fields.iter().find(|a| a.name == name)
    }

    fn error(&self, message: impl Into<String>) -> XmlError {
        XmlError {
            loc: self.loc.clone(),
            message: message.into(),
        }
    }

    /// True when the node sits in its parent's `children` field (explicitly or by
    /// default).
    fn in_children(&self) -> bool {
        matches!(self.container.as_deref(), None | Some("children"))
    }
}

fn kind_of(name: &str) -> Kind {
    match name {
        "HAnimHumanoid" | "Humanoid" => Kind::Humanoid,
        "HAnimJoint" | "Joint" => Kind::Joint,
        "HAnimSegment" | "Segment" => Kind::Segment,
        "HAnimSite" | "Site" => Kind::Site,
        "Transform" => Kind::Transform,
        "Group" | "StaticGroup" | "Collision" | "Anchor" => Kind::Group,
        "Shape" => Kind::Shape,
        "IndexedFaceSet" => Kind::FaceSet,
        "Coordinate" | "CoordinateDouble" => Kind::Coordinate,
        _ => Kind::Other,
    }
}

/// Polls the interrupt flag ([`crate::pipeline::Cancel::current`]) every few thousand
/// nodes: a 64 MB file has up to a million of them.
struct Poll {
    cancel: crate::pipeline::Cancel,
    count: usize,
}

impl Poll {
    fn new() -> Poll {
        Poll {
            cancel: crate::pipeline::Cancel::current(),
            count: 0,
        }
    }

    /// `Err` (at `loc`) once the flag is set; looks at it every 1024th call.
    fn tick(&mut self, loc: &Loc) -> Result<(), XmlError> {
        self.count += 1;
        if self.count % 1024 == 0 && self.cancel.is_cancelled() {
            return Err(XmlError {
                loc: loc.clone(),
                message: xml::INTERRUPTED.to_string(),
            });
        }
        Ok(())
    }
}

/// Converts the element tree into nodes. Prototype declarations are skipped (their
/// bodies are templates, not scene content, and have their own DEF namespace).
fn normalize(el: &Element, poll: &mut Poll) -> Result<Node, XmlError> {
    poll.tick(&el.loc)?;
    let def = el.attr("DEF").map(|a| a.value.trim().to_string());
    let use_ = el.attr("USE").cloned();
    let container = el
        .attr("containerField")
        .map(|a| a.value.trim().to_string());
    let mut node = Node {
        kind: Kind::Other,
        type_name: el.name.clone(),
        loc: el.loc.clone(),
        fields: Vec::new(),
        def,
        use_,
        container,
        children: Vec::new(),
    };
    match el.name.as_str() {
        "ProtoDeclare" | "ExternProtoDeclare" | "head" | "ROUTE" | "Script" => {}
        "ProtoInstance" => {
            let proto = el.attr("name").map(|a| a.value.trim()).unwrap_or("");
            node.kind = kind_of(proto);
            node.type_name = format!("ProtoInstance {proto}");
            for fv in &el.children {
                if fv.name != "fieldValue" {
                    continue;
                }
                let fname = fv.required("name")?.value.trim().to_string();
                if let Some(v) = fv.attr("value") {
                    node.fields.push(Attr {
                        name: fname.clone(),
                        value: v.value.clone(),
                        loc: v.loc.clone(),
                    });
                }
                let container = match fname.as_str() {
                    "humanoidBody" => "skeleton".to_string(),
                    _ => fname,
                };
                for c in &fv.children {
                    let mut child = normalize(c, poll)?;
                    child.container = Some(container.clone());
                    node.children.push(child);
                }
            }
        }
        name => {
            node.kind = kind_of(name);
            node.fields = el
                .attrs
                .iter()
                .filter(|a| !matches!(a.name.as_str(), "DEF" | "USE" | "containerField"))
                .cloned()
                .collect();
            for c in &el.children {
                node.children.push(normalize(c, poll)?);
            }
        }
    }
    Ok(node)
}

/// Records every DEF; a name defined twice is an error.
fn index_defs<'a>(
    n: &'a Node,
    defs: &mut HashMap<&'a str, &'a Node>,
    poll: &mut Poll,
) -> Result<(), XmlError> {
    poll.tick(&n.loc)?;
    if let Some(d) = &n.def {
        if let Some(prev) = defs.insert(d.as_str(), n) {
            return Err(n.error(format!(
                "DEF `{}` is defined twice (first at {}); DEF names must be unique",
                xml::truncate(d, 60),
                prev.loc
            )));
        }
    }
    for c in &n.children {
        index_defs(c, defs, poll)?;
    }
    Ok(())
}

fn find_humanoid(n: &Node) -> Option<&Node> {
    if n.kind == Kind::Humanoid && n.use_.is_none() {
        return Some(n);
    }
    n.children.iter().find_map(find_humanoid)
}

fn vec3_field(n: &Node, name: &str, default: DVec3) -> Result<DVec3, XmlError> {
    match n.field(name) {
        Some(a) => Ok(DVec3::from_array(xml::parse_vec::<3>(a)?)),
        None => Ok(default),
    }
}

fn rotation_field(n: &Node, name: &str) -> Result<DQuat, XmlError> {
    let Some(a) = n.field(name) else {
        return Ok(DQuat::IDENTITY);
    };
    let [x, y, z, angle] = xml::parse_vec::<4>(a)?;
    let axis = DVec3::new(x, y, z);
    if angle == 0.0 {
        return Ok(DQuat::IDENTITY);
    }
    if axis.length() < 1e-12 {
        return Err(XmlError {
            loc: a.loc.clone(),
            message: format!(
                "`{name}` has a zero axis with a non-zero angle; an X3D rotation is `x y z angle` with a non-zero axis"
            ),
        });
    }
    Ok(DQuat::from_axis_angle(axis.normalize(), angle))
}

/// The node's X3D transform: T · C · R · SR · S · −SR · −C.
fn transform_of(n: &Node) -> Result<DAffine3, XmlError> {
    let t = vec3_field(n, "translation", DVec3::ZERO)?;
    let c = vec3_field(n, "center", DVec3::ZERO)?;
    let s = vec3_field(n, "scale", DVec3::ONE)?;
    if s.abs().min_element() < 1e-12 {
        let a = n
            .field("scale")
            .map(|a| a.loc.clone())
            .unwrap_or(n.loc.clone());
        return Err(XmlError {
            loc: a,
            message: format!(
                "<{}> `scale` {} {} {} has a zero component; the node would collapse",
                n.type_name, s.x, s.y, s.z
            ),
        });
    }
    let r = rotation_field(n, "rotation")?;
    let sr = rotation_field(n, "scaleOrientation")?;
    Ok(DAffine3::from_translation(t + c)
        * DAffine3::from_quat(r)
        * DAffine3::from_quat(sr)
        * DAffine3::from_scale(s)
        * DAffine3::from_quat(sr.inverse())
        * DAffine3::from_translation(-c))
}

/// Parses an `MFInt32` list.
fn int_list(a: &Attr) -> Result<Vec<i64>, XmlError> {
    a.value
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<i64>().map_err(|_| XmlError {
                loc: a.loc.clone(),
                message: format!("`{}`: `{}` is not an integer", a.name, xml::truncate(t, 40)),
            })
        })
        .collect()
}

/// What a joint's name means to us.
enum JointClass {
    Known(JointName),
    Merged,
    Unknown(String),
}

fn classify_joint(n: &Node) -> JointClass {
    let named = n
        .field("name")
        .map(|a| a.value.trim())
        .filter(|s| !s.is_empty());
    let is_merged = |s: &str| V2_UNMODELLED.contains(&s.strip_prefix("hanim_").unwrap_or(s));
    if let Some(name) = named {
        if let Some(j) = JointName::parse(name) {
            return JointClass::Known(j);
        }
        if is_merged(name) {
            return JointClass::Merged;
        }
        return JointClass::Unknown(name.to_string());
    }
    if let Some(def) = n.def.as_deref() {
        if let Some(j) = JointName::parse(def) {
            return JointClass::Known(j);
        }
        if is_merged(def) {
            return JointClass::Merged;
        }
        // A DEF such as `boxman_l_hip`: try without its prefix.
        if let Some((_, rest)) = def.split_once('_') {
            if let Some(j) = JointName::parse(rest) {
                return JointClass::Known(j);
            }
            if is_merged(rest) {
                return JointClass::Merged;
            }
        }
        return JointClass::Unknown(def.to_string());
    }
    JointClass::Unknown(String::new())
}

/// Skin weights declared by one joint.
struct SkinWeights {
    joint: JointName,
    indices: Vec<i64>,
    weights: Vec<f64>,
    loc: Loc,
}

/// Walk state.
struct Walker<'a> {
    defs: HashMap<&'a str, &'a Node>,
    /// Nodes on the current path, to refuse `USE` cycles.
    active: HashSet<*const Node>,
    visits: usize,
    poll: Poll,
    sites: Vec<RawSite>,
    meshes: Vec<RawMesh>,
    unknown: Vec<(String, Loc)>,
    skin: Vec<SkinWeights>,
}

impl<'a> Walker<'a> {
    /// The node a `USE` refers to (the node itself when it is not a `USE`).
    fn resolve(&self, n: &'a Node) -> Result<&'a Node, XmlError> {
        let Some(u) = &n.use_ else {
            return Ok(n);
        };
        let name = u.value.trim();
        self.defs.get(name).copied().ok_or_else(|| XmlError {
            loc: u.loc.clone(),
            message: format!(
                "USE `{}` refers to a DEF that is not in the file{}",
                xml::truncate(name, 60),
                xml::suggestion(name, self.defs.keys().copied())
            ),
        })
    }

    fn enter(&mut self, n: &'a Node, at: &Node) -> Result<(), XmlError> {
        self.poll.tick(&at.loc)?;
        self.visits += 1;
        if self.visits > MAX_VISITS {
            return Err(at.error(format!(
                "more than {MAX_VISITS} node visits while reading the skeleton (USE fan-out); refusing the file"
            )));
        }
        if !self.active.insert(n as *const Node) {
            return Err(at.error(format!(
                "USE of `{}` inside its own DEF makes a cycle",
                n.def.as_deref().unwrap_or("?")
            )));
        }
        Ok(())
    }

    fn leave(&mut self, n: &'a Node) {
        self.active.remove(&(n as *const Node));
    }

    /// Visits the `children` of a grouping node under `m`, attaching what it finds to
    /// joint `owner` and new joints to `out`.
    fn visit_children(
        &mut self,
        n: &'a Node,
        m: DAffine3,
        owner: Option<JointName>,
        out: &mut Vec<RawJoint>,
    ) -> Result<(), XmlError> {
        for c in &n.children {
            if c.in_children() {
                self.visit(c, m, owner, out)?;
            }
        }
        Ok(())
    }

    fn visit(
        &mut self,
        at: &'a Node,
        m: DAffine3,
        owner: Option<JointName>,
        out: &mut Vec<RawJoint>,
    ) -> Result<(), XmlError> {
        let n = self.resolve(at)?;
        self.enter(n, at)?;
        match n.kind {
            Kind::Joint => self.joint(n, at, m, owner, out)?,
            Kind::Segment | Kind::Group => self.visit_children(n, m, owner, out)?,
            Kind::Transform => {
                let mt = m * transform_of(n)?;
                self.visit_children(n, mt, owner, out)?;
            }
            Kind::Site => {
                if let Some(j) = owner {
                    let p = (m * transform_of(n)?).transform_point3(DVec3::ZERO);
                    let name = n
                        .field("name")
                        .map(|a| a.value.trim().to_string())
                        .filter(|s| !s.is_empty())
                        .or_else(|| {
                            n.def
                                .as_deref()
                                .map(|d| d.strip_prefix("hanim_").unwrap_or(d).to_string())
                        });
                    if let Some(name) = name {
                        self.sites.push(RawSite {
                            name,
                            joint: j,
                            position: p,
                        });
                    }
                }
            }
            Kind::Shape => {
                if let Some(j) = owner {
                    self.shape(n, m, j)?;
                }
            }
            Kind::Humanoid | Kind::FaceSet | Kind::Coordinate | Kind::Other => {}
        }
        self.leave(n);
        Ok(())
    }

    fn joint(
        &mut self,
        n: &'a Node,
        at: &'a Node,
        m: DAffine3,
        owner: Option<JointName>,
        out: &mut Vec<RawJoint>,
    ) -> Result<(), XmlError> {
        // The joint's own transform is X3D's (T·C·R·SR·S·−SR·−C, about its `center`), so
        // its pivot lands at T + C in the parent's frame: the centre moves with the
        // joint's `translation` (zero in a rest-pose file) and not with its rotation.
        let inner = m * transform_of(n)?;
        let center = inner.transform_point3(vec3_field(n, "center", DVec3::ZERO)?);
        match classify_joint(n) {
            JointClass::Known(name) => {
                let limits = limits_of(n)?;
                if let Some(w) = skin_weights(n, name)? {
                    self.skin.push(w);
                }
                let mut joint = RawJoint {
                    name,
                    loc: Some(n.loc.clone()),
                    center,
                    limits,
                    children: Vec::new(),
                };
                self.visit_children(n, inner, Some(name), &mut joint.children)?;
                out.push(joint);
            }
            JointClass::Merged => {
                if let (Some(o), Some(w)) = (owner, skin_weights(n, JointName::HumanoidRoot)?) {
                    self.skin.push(SkinWeights { joint: o, ..w });
                }
                self.visit_children(n, inner, owner, out)?;
            }
            JointClass::Unknown(name) => {
                let loc = n
                    .field("name")
                    .map(|a| a.loc.clone())
                    .unwrap_or_else(|| at.loc.clone());
                self.unknown.push((name, loc));
                // Carried along on the nearest modelled ancestor (its geometry, sites and
                // skin weights ride there; its child joints hang there), as the V2 joints
                // strider does not model are. Under no modelled joint (a root of its own)
                // there is nothing to carry it on: the caller refuses that.
                if let (Some(o), Some(w)) = (owner, skin_weights(n, JointName::HumanoidRoot)?) {
                    self.skin.push(SkinWeights { joint: o, ..w });
                }
                self.visit_children(n, inner, owner, out)?;
            }
        }
        Ok(())
    }

    /// Extracts an `IndexedFaceSet` shape as a mesh on `joint`.
    fn shape(&mut self, n: &'a Node, m: DAffine3, joint: JointName) -> Result<(), XmlError> {
        for g in &n.children {
            if !matches!(g.container.as_deref(), None | Some("geometry")) {
                continue;
            }
            let g = self.resolve(g)?;
            if g.kind != Kind::FaceSet {
                continue;
            }
            let Some((points, tris)) = self.face_set(g)? else {
                continue;
            };
            let vertices: Vec<DVec3> = points.iter().map(|p| m.transform_point3(*p)).collect();
            push_mesh(&mut self.meshes, joint, &vertices, &tris);
        }
        Ok(())
    }

    /// The points (file coordinates) and triangles of a face set; `None` when it has no
    /// `Coordinate`.
    #[allow(clippy::type_complexity)]
    fn face_set(&self, g: &'a Node) -> Result<Option<(Vec<DVec3>, Vec<[u32; 3]>)>, XmlError> {
        let Some(coord) = self.coord_of(g)? else {
            return Ok(None);
        };
        let points = points_of(coord)?;
        let tris = triangles_of(g, points.len())?;
        Ok(Some((points, tris)))
    }

    fn coord_of(&self, g: &'a Node) -> Result<Option<&'a Node>, XmlError> {
        for c in &g.children {
            if matches!(c.container.as_deref(), None | Some("coord")) {
                let c = self.resolve(c)?;
                if c.kind == Kind::Coordinate {
                    return Ok(Some(c));
                }
            }
        }
        Ok(None)
    }
}

fn points_of(coord: &Node) -> Result<Vec<DVec3>, XmlError> {
    let Some(a) = coord.field("point") else {
        return Ok(Vec::new());
    };
    let v = xml::parse_f64_list(a)?;
    if v.len() % 3 != 0 {
        return Err(XmlError {
            loc: a.loc.clone(),
            message: format!(
                "`point` has {} numbers; coordinates come in groups of 3 (x y z)",
                v.len()
            ),
        });
    }
    Ok(v.chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect())
}

/// Fan-triangulates `coordIndex` (polygons separated by −1).
fn triangles_of(g: &Node, n_points: usize) -> Result<Vec<[u32; 3]>, XmlError> {
    let Some(a) = g.field("coordIndex") else {
        return Ok(Vec::new());
    };
    let idx = int_list(a)?;
    let mut tris = Vec::new();
    let mut poly: Vec<u32> = Vec::new();
    let flush = |poly: &mut Vec<u32>, tris: &mut Vec<[u32; 3]>| {
        for k in 2..poly.len() {
            tris.push([poly[0], poly[k - 1], poly[k]]);
        }
        poly.clear();
    };
    for &i in &idx {
        if i == -1 {
            flush(&mut poly, &mut tris);
        } else if i < 0 || i as usize >= n_points {
            return Err(XmlError {
                loc: a.loc.clone(),
                message: format!(
                    "`coordIndex` has index {i}; the Coordinate has {n_points} points (valid: 0 to {}, or -1 between faces)",
                    n_points as i64 - 1
                ),
            });
        } else {
            poly.push(i as u32);
        }
    }
    flush(&mut poly, &mut tris);
    Ok(tris)
}

/// Adds the triangles (indices into `vertices`) as a mesh on `joint`, keeping only the
/// vertices they use.
fn push_mesh(meshes: &mut Vec<RawMesh>, joint: JointName, vertices: &[DVec3], tris: &[[u32; 3]]) {
    if tris.is_empty() {
        return;
    }
    let mut remap: HashMap<u32, u32> = HashMap::new();
    let mut mesh = RawMesh {
        joint,
        vertices: Vec::new(),
        triangles: Vec::with_capacity(tris.len()),
    };
    for t in tris {
        let mut out = [0u32; 3];
        for (k, &i) in t.iter().enumerate() {
            out[k] = *remap.entry(i).or_insert_with(|| {
                mesh.vertices.push(vertices[i as usize]);
                (mesh.vertices.len() - 1) as u32
            });
        }
        mesh.triangles.push(out);
    }
    meshes.push(mesh);
}

fn limits_of(n: &Node) -> Result<JointLimits, XmlError> {
    let read = |name: &str| -> Result<Option<(Vec<f64>, &Attr)>, XmlError> {
        let Some(a) = n.field(name) else {
            return Ok(None);
        };
        let v = xml::parse_f64_list(a)?;
        if v.is_empty() {
            return Ok(None);
        }
        if v.len() != 3 {
            return Err(XmlError {
                loc: a.loc.clone(),
                message: format!(
                    "`{name}` has {} numbers; it needs 3 (radians about X, Y, Z) or none",
                    v.len()
                ),
            });
        }
        if v.iter().any(|x| x.abs() > 4.0 * std::f64::consts::PI) {
            return Err(XmlError {
                loc: a.loc.clone(),
                message: format!("`{name}` values must be radians within ±4π"),
            });
        }
        Ok(Some((v, a)))
    };
    let lo = read("llimit")?;
    let hi = read("ulimit")?;
    let mut limits = JointLimits::default();
    let (lo, hi) = match (lo, hi) {
        (None, None) => return Ok(limits),
        (Some((l, _)), Some((h, _))) => (l, h),
        (Some((l, _)), None) => (l, vec![0.0; 3]),
        (None, Some((h, _))) => (vec![0.0; 3], h),
    };
    let axes = [&mut limits.x, &mut limits.y, &mut limits.z];
    for (k, slot) in axes.into_iter().enumerate() {
        let (a, b) = (lo[k], hi[k]);
        if a == 0.0 && b == 0.0 {
            continue;
        }
        *slot = Some((a.min(b), a.max(b)));
    }
    Ok(limits)
}

fn skin_weights(n: &Node, joint: JointName) -> Result<Option<SkinWeights>, XmlError> {
    let Some(ia) = n.field("skinCoordIndex") else {
        return Ok(None);
    };
    let indices = int_list(ia)?;
    if let Some(bad) = indices.iter().find(|i| **i < 0) {
        return Err(XmlError {
            loc: ia.loc.clone(),
            message: format!("`skinCoordIndex` has the negative index {bad}"),
        });
    }
    let weights = match n.field("skinCoordWeight") {
        Some(w) => xml::parse_f64_list(w)?,
        None => Vec::new(),
    };
    Ok(Some(SkinWeights {
        joint,
        indices,
        weights,
        loc: ia.loc.clone(),
    }))
}

/// Parses an `<X3D>` document (or a bare `<HAnimHumanoid>`) into a raw figure.
pub fn parse_x3d(root: &Element) -> Result<RawFigure, FigureError> {
    let mut poll = Poll::new();
    let doc = normalize(root, &mut poll)?;
    let mut defs = HashMap::new();
    index_defs(&doc, &mut defs, &mut poll)?;
    let humanoid = find_humanoid(&doc).ok_or_else(|| {
        root.error("no HAnimHumanoid in the file (expected <HAnimHumanoid> or <ProtoInstance name='Humanoid'>)")
    })?;
    let m = transform_of(humanoid)?;
    let mut w = Walker {
        defs,
        active: HashSet::new(),
        visits: 0,
        poll,
        sites: Vec::new(),
        meshes: Vec::new(),
        unknown: Vec::new(),
        skin: Vec::new(),
    };
    w.active.insert(humanoid as *const Node);

    // Skeleton roots: joints under `skeleton` (or the default field), else the joint
    // trees declared (not USEd) under `joints`.
    let mut roots: Vec<&Node> = Vec::new();
    for c in &humanoid.children {
        if matches!(
            c.container.as_deref(),
            None | Some("skeleton") | Some("children")
        ) {
            let r = w.resolve(c)?;
            if r.kind == Kind::Joint {
                roots.push(c);
            }
        }
    }
    if roots.is_empty() {
        roots = humanoid
            .children
            .iter()
            .filter(|c| {
                c.container.as_deref() == Some("joints")
                    && c.use_.is_none()
                    && c.kind == Kind::Joint
            })
            .collect();
        // Several DEF'd joints listed flat under `joints`: take the first as the root
        // (files of this kind declare the root first); its subtree is the skeleton.
        roots.truncate(1);
    }
    let Some(&first) = roots.first() else {
        return Err(humanoid
            .error("the HAnimHumanoid has no skeleton: expected an HAnimJoint with containerField='skeleton'")
            .into());
    };
    if let Some(second) = roots.get(1) {
        return Err(second
            .error(format!(
                "a second root joint in the humanoid's skeleton (the first is at {}); H-Anim expects one root HAnimJoint",
                first.loc
            ))
            .into());
    }
    let mut tree = Vec::new();
    w.visit(first, m, None, &mut tree)?;

    let root_joint = match tree.len() {
        1 => tree.pop(),
        _ => None,
    };
    let mut warnings = Vec::new();
    if let Some((_, loc)) = w.unknown.first() {
        let known = root_joint.as_ref().map_or(0, count_joints);
        let total = known + w.unknown.len();
        let names = unknown_list(&w.unknown);
        let message = if root_joint.is_none() {
            format!(
                "the skeleton's root joint is not a modelled H-Anim joint, so the joints outside the table have no joint to ride on: {names}; joint names are H-Anim 1.1, 200x or V2 names such as humanoid_root, l_hip, l_knee, l_ankle (l_talocrural)"
            )
        } else if total > MAX_JOINTS {
            format!("the figure has {total} joints, over the limit of {MAX_JOINTS}: {names}")
        } else {
            warnings.push(format!(
                "{loc}: warning: {names}; {} carried along on the nearest H-Anim joint above {}: {} geometry, sites and child joints ride on that joint, which is what is drawn and exported",
                if w.unknown.len() == 1 { "it is" } else { "they are" },
                if w.unknown.len() == 1 { "it" } else { "each" },
                if w.unknown.len() == 1 { "its" } else { "their" }
            ));
            String::new()
        };
        if !message.is_empty() {
            return Err(XmlError {
                loc: loc.clone(),
                message,
            }
            .into());
        }
    }
    let root_joint = root_joint
        .ok_or_else(|| first.error("the skeleton's root joint is not a modelled H-Anim joint"))?;

    skin_meshes(&mut w, humanoid, m)?;
    derive_contact_sites(&root_joint, &mut w.sites);
    Ok(RawFigure {
        root: root_joint,
        sites: w.sites,
        height: None,
        meshes: w.meshes,
        warnings,
    })
}

/// Joints in the tree under (and with) `j`.
fn count_joints(j: &RawJoint) -> usize {
    1 + j.children.iter().map(count_joints).sum::<usize>()
}

/// `N joint names are not in the H-Anim joint table: …`: the first few names with their
/// positions, each with a suggestion (an edit-distance search over the table), then a
/// count, so a file with 100 000 unknown names gets a short message quickly.
fn unknown_list(unknown: &[(String, Loc)]) -> String {
    const LISTED: usize = 10;
    let mut list: Vec<String> = unknown
        .iter()
        .take(LISTED)
        .map(|(name, l)| {
            if name.is_empty() {
                format!("a joint without name or DEF at {}:{}", l.line, l.col)
            } else {
                format!(
                    "`{}` at {}:{}{}",
                    xml::truncate(name, 60),
                    l.line,
                    l.col,
                    xml::suggestion(name, JointName::spellings())
                )
            }
        })
        .collect();
    if unknown.len() > LISTED {
        list.push(format!("and {} more", unknown.len() - LISTED));
    }
    format!(
        "{} joint name{} not in the H-Anim joint table: {}",
        unknown.len(),
        if unknown.len() == 1 { " is" } else { "s are" },
        list.join(", ")
    )
}

/// Splits a seamless skin into rigid per-joint meshes (largest weight wins).
fn skin_meshes<'a>(w: &mut Walker<'a>, humanoid: &'a Node, m: DAffine3) -> Result<(), XmlError> {
    let mut skin_coord: Option<&Node> = None;
    for c in &humanoid.children {
        if c.container.as_deref() == Some("skinCoord") {
            let r = w.resolve(c)?;
            if r.kind == Kind::Coordinate {
                skin_coord = Some(r);
            }
        }
    }
    let Some(skin_coord) = skin_coord else {
        return Ok(());
    };
    let points = points_of(skin_coord)?;
    let mut best: Vec<Option<(JointName, f64)>> = vec![None; points.len()];
    for sw in &w.skin {
        for (k, &i) in sw.indices.iter().enumerate() {
            let Some(slot) = best.get_mut(i as usize) else {
                return Err(XmlError {
                    loc: sw.loc.clone(),
                    message: format!(
                        "`skinCoordIndex` has index {i}; the skin has {} points",
                        points.len()
                    ),
                });
            };
            let weight = sw
                .weights
                .get(k)
                .or(sw.weights.last())
                .copied()
                .unwrap_or(1.0);
            if slot.is_none_or(|(_, b)| weight > b) {
                *slot = Some((sw.joint, weight));
            }
        }
    }
    let vertices: Vec<DVec3> = points.iter().map(|p| m.transform_point3(*p)).collect();
    // Shapes under `skin`, possibly inside groups.
    let mut shapes: Vec<&Node> = Vec::new();
    fn collect<'b>(w: &Walker<'b>, n: &'b Node, out: &mut Vec<&'b Node>, depth: usize) {
        if depth > 64 {
            return;
        }
        let Ok(n) = w.resolve(n) else { return };
        match n.kind {
            Kind::Shape => out.push(n),
            Kind::Group | Kind::Transform => {
                for c in &n.children {
                    collect(w, c, out, depth + 1);
                }
            }
            _ => {}
        }
    }
    for c in &humanoid.children {
        if c.container.as_deref() == Some("skin") {
            w.resolve(c)?;
            collect(w, c, &mut shapes, 0);
        }
    }
    for shape in shapes {
        for g in &shape.children {
            let g = w.resolve(g)?;
            if g.kind != Kind::FaceSet {
                continue;
            }
            let Some(coord) = w.coord_of(g)? else {
                continue;
            };
            if !std::ptr::eq(coord, skin_coord) {
                continue;
            }
            let tris = triangles_of(g, points.len())?;
            let mut per_joint: Vec<(JointName, Vec<[u32; 3]>)> = Vec::new();
            for t in tris {
                let owners: Vec<JointName> = t
                    .iter()
                    .filter_map(|&i| best[i as usize].map(|b| b.0))
                    .collect();
                let Some(&j) = owners
                    .iter()
                    .max_by_key(|j| owners.iter().filter(|o| *o == *j).count())
                else {
                    continue;
                };
                match per_joint.iter_mut().find(|(pj, _)| *pj == j) {
                    Some((_, v)) => v.push(t),
                    None => per_joint.push((j, vec![t])),
                }
            }
            for (j, t) in per_joint {
                push_mesh(&mut w.meshes, j, &vertices, &t);
            }
        }
    }
    Ok(())
}

fn find_joint(j: &RawJoint, name: JointName) -> bool {
    j.name == name || j.children.iter().any(|c| find_joint(c, name))
}

/// Adds `l_heel`, `r_heel`, `l_toe`, `r_toe` on the ground plane from the foot's
/// feature-point sites, unless the file declares them.
fn derive_contact_sites(root: &RawJoint, sites: &mut Vec<RawSite>) {
    for (side, ankle) in [
        (Side::Left, JointName::LAnkle),
        (Side::Right, JointName::RAnkle),
    ] {
        let prefix = side.prefix();
        for (contact, sources) in [("heel", &HEEL_SOURCES[..]), ("toe", &TOE_SOURCES[..])] {
            let name = format!("{prefix}_{contact}");
            if sites.iter().any(|s| s.name == name) {
                continue;
            }
            let found = sources.iter().find_map(|src| {
                let full = format!("{prefix}_{src}");
                sites.iter().find(|s| s.name == full).cloned()
            });
            if let Some(s) = found {
                // The heel rides on the ankle's segment; the toe on the toe joint
                // ([`Side::toe_joint`]) when the figure has one, so it stays on the ground
                // while the heel rises — as on the built-in figure.
                let toe_joint = side.toe_joint(|j| find_joint(root, j));
                let joint = match (contact, toe_joint) {
                    ("toe", Some(j)) => j,
                    _ if find_joint(root, ankle) => ankle,
                    _ => s.joint,
                };
                sites.push(RawSite {
                    name,
                    joint,
                    position: DVec3::new(s.position.x, 0.0, s.position.z),
                });
            }
        }
    }
}
