//! Figures: the strider figure XML format, the built-in default figure, and the raw joint
//! tree both turn into before a [`Skeleton`] is built.
//!
//! The figure format (documented in `docs/scene-format.md`):
//!
//! ```xml
//! <figure name="tall" height="1.90">
//!   <joint name="HumanoidRoot" center="0 0.824 0.0277">
//!     <joint name="l_hip" center="0.0961 0.9124 -0.0001">
//!       <limit axis="x" min="-120" max="20"/>
//!       ...
//!     </joint>
//!   </joint>
//!   <site name="l_heel" joint="l_ankle" position="0.1101 0 -0.117"/>
//! </figure>
//! ```
//!
//! `center` is the joint's absolute rest position in the H-Anim humanoid frame (metres,
//! +Y up, +Z forward, +X the figure's left, origin on the ground between the feet), as in
//! H-Anim. Joint names are H-Anim 1.1, 200x or V2 spellings.

mod error;
mod raw;
pub mod x3d;

pub use error::FigureError;
pub use raw::{RawFigure, RawJoint, RawMesh, RawSite};

use std::path::Path;

use glam::DVec3;

use crate::hanim::{JointName, DEFAULT_HEIGHT, JOINTS};
use crate::skeleton::{JointLimits, JointSpec, Side, Skeleton};
use crate::xml::{self, Element, Loc, XmlError, XmlLimits};

/// Checks that a skeleton has everything the walk needs, naming what is missing.
pub fn check_walkable(skeleton: &Skeleton, file: &str) -> Result<(), FigureError> {
    let missing = skeleton.missing_for_walk();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(FigureError::NotWalkable {
            file: file.to_string(),
            missing,
        })
    }
}

/// Largest coordinate of a joint centre or site position in a figure file, metres.
pub const MAX_COORD: f64 = 100.0;

/// Valid body heights, metres.
pub const HEIGHT_RANGE: (f64, f64) = (0.3, 3.0);

impl RawFigure {
    /// The figure's body height: declared, else the `skull_tip` site, else estimated from
    /// the skull base with the H-Anim default proportions.
    pub fn natural_height(&self) -> f64 {
        if let Some(h) = self.height {
            return h;
        }
        if let Some(s) = self.sites.iter().find(|s| s.name == "skull_tip") {
            return s.position.y;
        }
        let skullbase = JOINTS[JointName::Skullbase as usize].center[1];
        let mut best: Option<f64> = None;
        let mut highest = 0.0f64;
        walk(&self.root, &mut |j| {
            highest = highest.max(j.center.y);
            if j.name == JointName::Skullbase {
                best = Some(j.center.y * DEFAULT_HEIGHT / skullbase);
            }
        });
        best.unwrap_or(highest * 1.08)
    }

    /// The uniform factor [`RawFigure::build`] applies to centres, sites and meshes for
    /// a requested body height (1 when `height` is `None`).
    pub fn scale_for(&self, height: Option<f64>) -> Result<f64, FigureError> {
        let natural = self.natural_height();
        let target = height.unwrap_or(natural);
        if !(HEIGHT_RANGE.0..=HEIGHT_RANGE.1).contains(&target) || !target.is_finite() {
            return Err(FigureError::Height(target));
        }
        Ok(if natural > 0.0 { target / natural } else { 1.0 })
    }

    /// Builds the skeleton, scaled to `height` metres when given. Heel and toe sites the
    /// figure lacks are derived from its ankles with the H-Anim default foot proportions.
    pub fn build(&self, height: Option<f64>, file: &str) -> Result<Skeleton, FigureError> {
        let target = height.unwrap_or(self.natural_height());
        let scale = self.scale_for(height)?;
        let mut specs = Vec::new();
        flatten(&self.root, None, scale, &mut specs);
        let mut sites: Vec<(String, JointName, DVec3)> = self
            .sites
            .iter()
            .map(|s| (s.name.clone(), s.joint, s.position * scale))
            .collect();
        // Derived contact sites: relative to the ankle, from the 200x default model
        // (calcaneus posterior at z −0.117, forefoot tip at z +0.148, ankle at z −0.074),
        // on the ground plane of the rest pose.
        let k = target / DEFAULT_HEIGHT;
        // The toe site rides on the toe joint ([`Side::toe_joint`]) when the figure has one,
        // so it stays on the ground while the heel rises.
        for (side, ankle) in [
            (Side::Left, JointName::LAnkle),
            (Side::Right, JointName::RAnkle),
        ] {
            let prefix = side.prefix();
            let Some(a) = specs.iter().find(|s| s.name == ankle).map(|s| s.center) else {
                continue;
            };
            let toe_joint = side
                .toe_joint(|t| specs.iter().any(|s| s.name == t))
                .unwrap_or(ankle);
            for (site, dz, joint) in [("heel", -0.0435, ankle), ("toe", 0.2212, toe_joint)] {
                let name = format!("{prefix}_{site}");
                if !sites.iter().any(|s| s.0 == name) {
                    sites.push((name, joint, DVec3::new(a.x, 0.0, a.z + dz * k)));
                }
            }
        }
        let meshes = self
            .meshes
            .iter()
            .map(|m| {
                (
                    m.joint,
                    m.vertices.iter().map(|v| *v * scale).collect(),
                    m.triangles.clone(),
                )
            })
            .collect();
        Skeleton::from_parts(specs, sites, target)
            .map(|sk| sk.with_meshes(meshes))
            .map_err(|source| FigureError::Skeleton {
                file: file.to_string(),
                source,
            })
    }
}

fn walk(j: &RawJoint, f: &mut impl FnMut(&RawJoint)) {
    f(j);
    for c in &j.children {
        walk(c, f);
    }
}

fn flatten(j: &RawJoint, parent: Option<usize>, scale: f64, out: &mut Vec<JointSpec>) {
    let me = out.len();
    out.push(JointSpec {
        name: j.name,
        parent,
        center: j.center * scale,
        limits: j.limits,
    });
    for c in &j.children {
        flatten(c, Some(me), scale, out);
    }
}

/// The joints of the built-in figure with their parents: the H-Anim LOA1 set plus the
/// metatarsals (LOA2), the toe joints at the ball of the foot that let the heel rise while
/// the toes stay on the ground.
const LOA1: [(JointName, Option<JointName>); 20] = [
    (JointName::HumanoidRoot, None),
    (JointName::Sacroiliac, Some(JointName::HumanoidRoot)),
    (JointName::LHip, Some(JointName::Sacroiliac)),
    (JointName::LKnee, Some(JointName::LHip)),
    (JointName::LAnkle, Some(JointName::LKnee)),
    (JointName::LMidtarsal, Some(JointName::LAnkle)),
    (JointName::LMetatarsal, Some(JointName::LMidtarsal)),
    (JointName::RHip, Some(JointName::Sacroiliac)),
    (JointName::RKnee, Some(JointName::RHip)),
    (JointName::RAnkle, Some(JointName::RKnee)),
    (JointName::RMidtarsal, Some(JointName::RAnkle)),
    (JointName::RMetatarsal, Some(JointName::RMidtarsal)),
    (JointName::Vl5, Some(JointName::HumanoidRoot)),
    (JointName::Skullbase, Some(JointName::Vl5)),
    (JointName::LShoulder, Some(JointName::Vl5)),
    (JointName::LElbow, Some(JointName::LShoulder)),
    (JointName::LWrist, Some(JointName::LElbow)),
    (JointName::RShoulder, Some(JointName::Vl5)),
    (JointName::RElbow, Some(JointName::RShoulder)),
    (JointName::RWrist, Some(JointName::RElbow)),
];

/// Default limits of the built-in figure, degrees, YXZ Euler axes (x = flexion axis:
/// negative x swings a limb forward).
fn default_limits(name: JointName) -> JointLimits {
    let r = |lo: f64, hi: f64| Some((lo.to_radians(), hi.to_radians()));
    match name {
        JointName::LHip | JointName::RHip => JointLimits {
            x: r(-125.0, 30.0),
            y: r(-45.0, 45.0),
            z: r(-45.0, 45.0),
        },
        JointName::LKnee | JointName::RKnee => JointLimits {
            x: r(-5.0, 150.0),
            y: None,
            z: None,
        },
        // The H-Anim 200x centres bend the elbow 7.7° at rest, so 13° past rest is a
        // straight arm and 5° of hyperextension.
        JointName::LElbow | JointName::RElbow => JointLimits {
            x: r(-150.0, 13.0),
            y: None,
            z: None,
        },
        // Dorsiflexion (toes up, negative x) 30°, plantarflexion 50°; turning the foot
        // in or out and inverting or everting it, 30°.
        JointName::LAnkle | JointName::RAnkle => JointLimits {
            x: r(-30.0, 50.0),
            y: r(-30.0, 30.0),
            z: r(-30.0, 30.0),
        },
        _ => JointLimits::default(),
    }
}

/// Fore-aft offset of the built-in figure's skull base from the shoulders' midpoint, m
/// (+Z forward): the head sits over the shoulders, as in the standing posture of adults
/// (the H-Anim 200x default puts it 6.2 cm ahead, a forward head).
pub const BUILTIN_HEAD_AHEAD: f64 = 0.01;

/// The built-in figure's rest centre of `name`, humanoid frame, metres: the H-Anim 200x
/// default centre ([`JOINTS`]), except where the defaults do not stand straight.
///
/// * **Legs**: the defaults put the knee 3 cm ahead of the hip–ankle line (an 18° bent
///   knee at rest). The knee and the ankle are re-placed on the line from the hip towards
///   the default ankle, at the default thigh and shank lengths (the bone lengths are kept;
///   the ankle comes down 1.1 cm and forward 0.1 cm, the contact sites stay on the ground).
/// * **Head**: the skull base moves back over the shoulders, [`BUILTIN_HEAD_AHEAD`] ahead
///   of their midpoint (same height).
pub fn builtin_center(name: JointName) -> DVec3 {
    let c = |n: JointName| DVec3::from_array(JOINTS[n as usize].center);
    let straight = |hip: JointName, knee: JointName, ankle: JointName, second: bool| {
        let (h, k, a) = (c(hip), c(knee), c(ankle));
        let u = (a - h).normalize();
        let thigh = k.distance(h);
        let shank = a.distance(k);
        if second {
            h + u * (thigh + shank)
        } else {
            h + u * thigh
        }
    };
    use JointName as J;
    match name {
        J::LKnee => straight(J::LHip, J::LKnee, J::LAnkle, false),
        J::LAnkle => straight(J::LHip, J::LKnee, J::LAnkle, true),
        J::RKnee => straight(J::RHip, J::RKnee, J::RAnkle, false),
        J::RAnkle => straight(J::RHip, J::RKnee, J::RAnkle, true),
        J::Skullbase => {
            let s = c(J::Skullbase);
            let mid_z = 0.5 * (c(J::LShoulder).z + c(J::RShoulder).z);
            DVec3::new(s.x, s.y, mid_z + BUILTIN_HEAD_AHEAD)
        }
        _ => c(name),
    }
}

/// The built-in figure as a raw tree: H-Anim LOA1 joints at the 200x default centres
/// (1.7504 m tall) straightened where they stand bent ([`builtin_center`]), with the
/// default limits, plus heel and toe sites.
pub fn builtin_raw() -> RawFigure {
    fn build(name: JointName) -> RawJoint {
        RawJoint {
            name,
            loc: None,
            center: builtin_center(name),
            limits: default_limits(name),
            children: LOA1
                .iter()
                .filter(|(_, p)| *p == Some(name))
                .map(|(j, _)| build(*j))
                .collect(),
        }
    }
    RawFigure {
        root: build(JointName::HumanoidRoot),
        sites: Vec::new(),
        height: Some(DEFAULT_HEIGHT),
        meshes: Vec::new(),
        warnings: Vec::new(),
    }
}

/// The built-in figure scaled to `height` metres.
pub fn builtin_skeleton(height: f64) -> Result<Skeleton, FigureError> {
    builtin_raw().build(Some(height), "<built-in figure>")
}

/// Loads a figure file: strider figure XML or an X3D H-Anim humanoid, recognised by
/// content (the root element), not by extension.
pub fn load_file(path: &Path) -> Result<RawFigure, FigureError> {
    let bytes = xml::read_limited(path, XmlLimits::X3D.max_bytes)?;
    parse_bytes(&bytes, path)
}

/// Parses a figure file's bytes (strider figure XML or X3D, recognised by content);
/// `path` names it in messages. The entry point of [`load_file`] and of the fuzz targets.
pub fn parse_bytes(bytes: &[u8], path: &Path) -> Result<RawFigure, FigureError> {
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    let limits = if head.contains("<X3D") || head.contains("<HAnimHumanoid") {
        XmlLimits::X3D
    } else {
        XmlLimits::SCENE
    };
    let root = xml::parse_document(bytes, path, limits)?;
    parse_root(&root)
}

/// Parses a parsed document's root as a figure: `<figure>` or X3D.
pub fn parse_root(root: &Element) -> Result<RawFigure, FigureError> {
    match root.name.as_str() {
        "figure" => Ok(parse_figure(root)?),
        "X3D" | "HAnimHumanoid" => x3d::parse_x3d(root),
        other => Err(root
            .error(format!(
                "the root element is <{other}>; a figure file has <figure> (strider format) or <X3D> (an H-Anim humanoid)"
            ))
            .into()),
    }
}

/// Parses the strider `<figure>` element.
pub fn parse_figure(el: &Element) -> Result<RawFigure, XmlError> {
    el.check_attrs(&["name", "height"])?;
    el.check_children(&["joint", "site"])?;
    let height = el.f64_in("height", HEIGHT_RANGE.0, HEIGHT_RANGE.1, "m")?;
    let mut joints = el.children_named("joint");
    let root_el = joints
        .next()
        .ok_or_else(|| el.error("<figure> needs one root <joint>"))?;
    if let Some(second) = joints.next() {
        return Err(
            second.error("a figure has exactly one root <joint>; nest the others inside it")
        );
    }
    let root = parse_joint(root_el)?;
    // Duplicate joints (in any spelling) are refused here, where both positions are known.
    let mut seen: Vec<(JointName, Option<Loc>)> = Vec::new();
    let mut duplicate: Option<XmlError> = None;
    walk(&root, &mut |j| {
        if duplicate.is_some() {
            return;
        }
        if let Some((_, first)) = seen.iter().find(|(n, _)| *n == j.name) {
            let loc = j.loc.clone().unwrap_or_else(|| el.loc.clone());
            let first = first
                .as_ref()
                .map(|l| format!(" (first declared at {l})"))
                .unwrap_or_default();
            duplicate = Some(XmlError {
                loc,
                message: format!(
                    "joint `{}` appears twice in the figure{first}; joint names must be unique",
                    j.name
                ),
            });
        } else {
            seen.push((j.name, j.loc.clone()));
        }
    });
    if let Some(e) = duplicate {
        return Err(e);
    }
    let mut sites: Vec<RawSite> = Vec::new();
    for s in el.children_named("site") {
        s.check_attrs(&["name", "joint", "position"])?;
        s.check_children(&[])?;
        let name_attr = s.required("name")?;
        let name = name_attr.value.trim().to_string();
        if name.is_empty() || name.len() > 64 {
            return Err(XmlError {
                loc: name_attr.loc.clone(),
                message: "a site name must be 1 to 64 characters long".to_string(),
            });
        }
        if sites.iter().any(|x| x.name == name) {
            return Err(XmlError {
                loc: name_attr.loc.clone(),
                message: format!("site `{name}` is declared twice; site names must be unique"),
            });
        }
        let joint_attr = s.required("joint")?;
        let joint = joint_name(joint_attr)?;
        if !seen.iter().any(|(n, _)| *n == joint) {
            return Err(XmlError {
                loc: joint_attr.loc.clone(),
                message: format!(
                    "site `{name}` is attached to joint `{joint}`, which the figure does not declare"
                ),
            });
        }
        let position = s.required("position")?;
        let p: [f64; 3] = xml::parse_vec(position)?;
        if p.iter().any(|v| v.abs() > MAX_COORD) {
            return Err(XmlError {
                loc: position.loc.clone(),
                message: format!(
                    "site `{name}` position `{}` is out of range; valid: each coordinate -{MAX_COORD} to {MAX_COORD} m",
                    xml::truncate(position.value.trim(), 60)
                ),
            });
        }
        sites.push(RawSite {
            name,
            joint,
            position: DVec3::from_array(p),
        });
    }
    Ok(RawFigure {
        root,
        sites,
        height,
        meshes: Vec::new(),
        warnings: Vec::new(),
    })
}

/// Parses a joint name attribute, with a suggestion for typos.
pub fn joint_name(a: &xml::Attr) -> Result<JointName, XmlError> {
    JointName::parse(a.value.trim()).ok_or_else(|| XmlError {
        loc: a.loc.clone(),
        message: format!(
            "unknown joint name `{}`{}; joint names are H-Anim 1.1, 200x or V2 names such as HumanoidRoot, l_hip, l_knee, l_ankle",
            xml::truncate(a.value.trim(), 60),
            xml::suggestion(a.value.trim(), JointName::spellings())
        ),
    })
}

fn parse_joint(el: &Element) -> Result<RawJoint, XmlError> {
    el.check_attrs(&["name", "center"])?;
    el.check_children(&["joint", "limit"])?;
    let name = joint_name(el.required("name")?)?;
    let center = el.required("center")?;
    let c: [f64; 3] = xml::parse_vec(center)?;
    if c.iter().any(|v| v.abs() > MAX_COORD) {
        return Err(XmlError {
            loc: center.loc.clone(),
            message: format!(
                "joint `{name}` centre `{}` is out of range; valid: each coordinate -{MAX_COORD} to {MAX_COORD} m",
                xml::truncate(center.value.trim(), 60)
            ),
        });
    }
    let mut limits = JointLimits::default();
    for l in el.children_named("limit") {
        l.check_attrs(&["axis", "min", "max"])?;
        l.check_children(&[])?;
        let axis = l
            .choice("axis", &["x", "y", "z"])?
            .ok_or_else(|| l.error("<limit> needs `axis` (x, y or z)"))?;
        let min = l
            .f64_in("min", -360.0, 360.0, "degrees")?
            .ok_or_else(|| l.error("<limit> needs `min` (degrees)"))?;
        let max = l
            .f64_in("max", -360.0, 360.0, "degrees")?
            .ok_or_else(|| l.error("<limit> needs `max` (degrees)"))?;
        if min > max {
            return Err(l.error(format!("limit min {min}° is greater than max {max}°")));
        }
        let slot = match axis {
            "x" => &mut limits.x,
            "y" => &mut limits.y,
            _ => &mut limits.z,
        };
        if slot.is_some() {
            return Err(l.error(format!("a second limit on axis {axis} for joint `{name}`")));
        }
        *slot = Some((min.to_radians(), max.to_radians()));
    }
    let mut children = Vec::new();
    for c in el.children_named("joint") {
        children.push(parse_joint(c)?);
    }
    Ok(RawJoint {
        name,
        loc: Some(el.loc.clone()),
        center: DVec3::from_array(c),
        limits,
        children,
    })
}

/// Writes a raw figure as strider figure XML (used to ship example figures and in tests).
pub fn to_xml(fig: &RawFigure) -> String {
    fn joint(j: &RawJoint, depth: usize, out: &mut String) {
        let pad = "  ".repeat(depth);
        out.push_str(&format!(
            "{pad}<joint name=\"{}\" center=\"{:.4} {:.4} {:.4}\"",
            j.name, j.center.x, j.center.y, j.center.z
        ));
        let lims: Vec<(char, (f64, f64))> =
            [('x', j.limits.x), ('y', j.limits.y), ('z', j.limits.z)]
                .into_iter()
                .filter_map(|(a, l)| l.map(|l| (a, l)))
                .collect();
        if j.children.is_empty() && lims.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for (a, (lo, hi)) in lims {
            out.push_str(&format!(
                "{pad}  <limit axis=\"{a}\" min=\"{:.1}\" max=\"{:.1}\"/>\n",
                lo.to_degrees(),
                hi.to_degrees()
            ));
        }
        for c in &j.children {
            joint(c, depth + 1, out);
        }
        out.push_str(&format!("{pad}</joint>\n"));
    }
    let mut out = String::from("<figure");
    if let Some(h) = fig.height {
        out.push_str(&format!(" height=\"{h:.4}\""));
    }
    out.push_str(">\n");
    joint(&fig.root, 1, &mut out);
    for s in &fig.sites {
        out.push_str(&format!(
            "  <site name=\"{}\" joint=\"{}\" position=\"{:.4} {:.4} {:.4}\"/>\n",
            s.name, s.joint, s.position.x, s.position.y, s.position.z
        ));
    }
    out.push_str("</figure>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_has_loa1_joints_and_contact_sites() {
        let sk = builtin_skeleton(1.75).unwrap();
        assert_eq!(sk.len(), 20);
        assert!(sk.missing_for_walk().is_empty());
        let leg = sk.leg(crate::skeleton::Side::Left).unwrap();
        let heel = sk.sites()[leg.heel].rest;
        let toe = sk.sites()[leg.toe].rest;
        assert!(heel.z < -0.1 && toe.z > 0.14, "{heel} {toe}");
        assert_eq!(heel.y, 0.0);
    }

    #[test]
    fn builtin_scales_with_height() {
        let a = builtin_skeleton(1.75).unwrap();
        let b = builtin_skeleton(1.75 * 2.0 / 1.75).unwrap();
        let k = b.height() / a.height();
        for (p, q) in a.rest().iter().zip(b.rest()) {
            assert!((*p * k).distance(*q) < 1e-12);
        }
        assert!(builtin_skeleton(0.1).is_err());
    }

    #[test]
    fn figure_xml_round_trips() {
        let raw = builtin_raw();
        let text = to_xml(&raw);
        let el =
            xml::parse_document(text.as_bytes(), Path::new("f.xml"), XmlLimits::SCENE).unwrap();
        let back = parse_figure(&el).unwrap();
        let a = raw.build(None, "a").unwrap();
        let b = back.build(None, "b").unwrap();
        assert_eq!(a.names(), b.names());
        for (p, q) in a.rest().iter().zip(b.rest()) {
            assert!(p.distance(*q) < 1e-4);
        }
    }

    #[test]
    fn bad_figures_are_refused_with_positions() {
        let cases = [
            (
                "<figure><joint name=\"l_hipp\" center=\"0 1 0\"/></figure>",
                "did you mean `l_hip`",
            ),
            (
                "<figure><joint name=\"l_hip\" center=\"0 1\"/></figure>",
                "needs 3 numbers",
            ),
            (
                "<figure><joint name=\"l_hip\" centre=\"0 1 0\"/></figure>",
                "unknown attribute `centre`",
            ),
            (
                "<figure><joint name=\"l_hip\" center=\"0 NaN 0\"/></figure>",
                "finite",
            ),
        ];
        for (src, want) in cases {
            let el =
                xml::parse_document(src.as_bytes(), Path::new("f.xml"), XmlLimits::SCENE).unwrap();
            let err = parse_figure(&el).unwrap_err().to_string();
            assert!(err.contains(want), "{err}");
            assert!(err.starts_with("f.xml:1:"), "{err}");
        }
        let dup = "<figure><joint name=\"HumanoidRoot\" center=\"0 1 0\"><joint name=\"humanoid_root\" center=\"0 2 0\"/></joint></figure>";
        let el = xml::parse_document(dup.as_bytes(), Path::new("f.xml"), XmlLimits::SCENE).unwrap();
        let err = parse_figure(&el).unwrap_err().to_string();
        assert!(err.starts_with("f.xml:1:51:"), "{err}");
        assert!(
            err.contains("appears twice") && err.contains("first declared at f.xml:1:9"),
            "{err}"
        );
    }
}
