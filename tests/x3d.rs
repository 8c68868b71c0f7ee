//! X3D H-Anim import: the two Web3D reference humanoids and hand-written odd cases.

mod common;

use std::path::{Path, PathBuf};

use glam::DVec3;
use strider::figure::{self, FigureError, RawFigure, RawJoint};
use strider::hanim::JointName;
use strider::xml::{self, Element, XmlLimits};

fn data(name: &str) -> PathBuf {
    common::repo_path("scenes/figures").join(name)
}

fn parse_str(src: &str) -> Result<RawFigure, FigureError> {
    let root = xml::parse_document(src.as_bytes(), Path::new("t.x3d"), XmlLimits::X3D)?;
    figure::parse_root(&root)
}

fn joints(fig: &RawFigure) -> Vec<&RawJoint> {
    fn walk<'a>(j: &'a RawJoint, out: &mut Vec<&'a RawJoint>) {
        out.push(j);
        for c in &j.children {
            walk(c, out);
        }
    }
    let mut out = Vec::new();
    walk(&fig.root, &mut out);
    out
}

fn joint(fig: &RawFigure, name: JointName) -> &RawJoint {
    joints(fig)
        .into_iter()
        .find(|j| j.name == name)
        .unwrap_or_else(|| panic!("no joint {name}"))
}

fn parent_of(fig: &RawFigure, name: JointName) -> Option<JointName> {
    joints(fig)
        .into_iter()
        .find(|j| j.children.iter().any(|c| c.name == name))
        .map(|j| j.name)
}

fn close(a: DVec3, b: [f64; 3]) -> bool {
    a.distance(DVec3::from_array(b)) < 1e-9
}

/// Every non-USE `HAnimJoint` of a file, read straight from the XML: (name, center).
fn file_joints(path: &Path) -> Vec<(String, DVec3)> {
    fn walk(e: &Element, out: &mut Vec<(String, DVec3)>) {
        if e.name == "HAnimJoint" && e.attr("USE").is_none() {
            let name = e.attr("name").map(|a| a.value.clone()).unwrap_or_default();
            let c = e
                .attr("center")
                .map(|a| DVec3::from_array(xml::parse_vec::<3>(a).unwrap()))
                .unwrap_or(DVec3::ZERO);
            out.push((name, c));
        }
        for c in &e.children {
            walk(c, out);
        }
    }
    let bytes = std::fs::read(path).unwrap();
    let root = xml::parse_document(&bytes, path, XmlLimits::X3D).unwrap();
    let mut out = Vec::new();
    walk(&root, &mut out);
    out
}

fn check_against_file(fig: &RawFigure, path: &Path) {
    let expected = file_joints(path);
    let got = joints(fig);
    assert_eq!(got.len(), expected.len());
    for (name, c) in &expected {
        let j = JointName::parse(name).unwrap();
        let found = joint(fig, j);
        assert!(
            found.center.distance(*c) < 1e-12,
            "{name}: {} vs {c}",
            found.center
        );
    }
}

#[test]
fn loa3_reference_loads_with_94_joints() {
    let path = data("HAnim1SpecificationLOA3Invisible.x3d");
    let fig = figure::load_file(&path).unwrap();
    assert_eq!(joints(&fig).len(), 94);
    assert_eq!(fig.root.name, JointName::HumanoidRoot);
    check_against_file(&fig, &path);
    assert!(close(
        joint(&fig, JointName::LKnee).center,
        [0.104, 0.4867, 0.0308]
    ));
    assert!(close(
        joint(&fig, JointName::RWrist).center,
        [-0.1984, 0.8663, -0.0583]
    ));
    assert!(close(
        joint(&fig, JointName::LMetatarsal).center,
        [0.1086, 0.0, 0.0762]
    ));
    assert_eq!(
        parent_of(&fig, JointName::LHip),
        Some(JointName::Sacroiliac)
    );
    // 95 sites in the skeleton (91 feature points and 4 view sites at the eyes and
    // hands; the other 14 view sites hang off the humanoid's `viewpoints`), plus 4
    // derived contact sites.
    assert_eq!(fig.sites.len(), 95 + 4);
    assert!(fig.sites.iter().all(|s| !s.name.ends_with("inclined_view")));
    let site = |n: &str| fig.sites.iter().find(|s| s.name == n).unwrap();
    assert!(close(site("skull_tip").position, [0.005, 1.7504, 0.0055]));
    assert_eq!(site("skull_tip").joint, JointName::Skullbase);
    assert_eq!(site("l_calcaneous_post_pt").joint, JointName::LAnkle);
    assert_eq!(site("l_forefoot_tip").joint, JointName::LMetatarsal);
    assert!(close(site("r_heel").position, [-0.0692, 0.0, -0.1221]));
    assert!(close(site("l_toe").position, [0.1354, 0.0, 0.1476]));
    // The toe contact rides on the toe joint, so it stays down while the heel rises.
    assert_eq!(site("l_toe").joint, JointName::LMetatarsal);
    assert!(fig.meshes.is_empty(), "the Invisible model has no geometry");
    assert!((fig.natural_height() - 1.7504).abs() < 1e-12);

    let sk = fig.build(None, "loa3").unwrap();
    assert_eq!(sk.len(), 94);
    assert!(sk.missing_for_walk().is_empty());
    figure::check_walkable(&sk, "loa3").unwrap();
    let leg = sk.leg(strider::skeleton::Side::Left).unwrap();
    assert_eq!(sk.sites()[leg.heel].rest.y, 0.0);
}

#[test]
fn boxman_loads_with_17_joints_and_skin() {
    let path = data("BoxMan.x3d");
    let fig = figure::load_file(&path).unwrap();
    let all = joints(&fig);
    assert_eq!(all.len(), 17);
    check_against_file(&fig, &path);
    assert!(all.iter().all(|j| j.name != JointName::Sacroiliac));
    assert_eq!(
        parent_of(&fig, JointName::LHip),
        Some(JointName::HumanoidRoot)
    );
    assert_eq!(
        parent_of(&fig, JointName::RHip),
        Some(JointName::HumanoidRoot)
    );
    assert!(close(
        joint(&fig, JointName::LAnkle).center,
        [0.0946, 0.0762, -0.0261]
    ));
    let site = |n: &str| fig.sites.iter().find(|s| s.name == n);
    assert!(close(
        site("skull_tip").unwrap().position,
        [-0.0029, 1.7771, 0.0274]
    ));
    // No calcaneus site in BoxMan: the toe comes from the middistal tip; the heel is
    // derived from the ankle when the skeleton is built.
    assert!(close(site("l_toe").unwrap().position, [0.095, 0.0, 0.1924]));
    assert!(site("l_heel").is_none());
    let sk = fig.build(None, "boxman").unwrap();
    assert!(
        sk.missing_for_walk().is_empty(),
        "{:?}",
        sk.missing_for_walk()
    );
    assert!(sk.site_index("l_heel").is_some() && sk.site_index("r_toe").is_some());

    // The seamless skin, split per joint by the largest weight.
    assert!(!fig.meshes.is_empty());
    let tris: usize = fig.meshes.iter().map(|m| m.triangles.len()).sum();
    // All 444 triangles of the four skin face sets, none dropped.
    assert_eq!(tris, 444);
    for m in &fig.meshes {
        for t in &m.triangles {
            assert!(t.iter().all(|&i| (i as usize) < m.vertices.len()));
        }
    }
    let head = fig
        .meshes
        .iter()
        .filter(|m| m.joint == JointName::Skullbase)
        .flat_map(|m| m.vertices.iter())
        .fold(f64::MIN, |a, v| a.max(v.y));
    assert!(head > 1.6 && head < 1.9, "head top {head}");
}

const HEAD: &str = "<X3D><Scene>";
const TAIL: &str = "</Scene></X3D>";

fn doc(body: &str) -> String {
    format!("{HEAD}{body}{TAIL}")
}

#[test]
fn unknown_joint_names_are_carried_along_with_a_warning() {
    let src = doc(
        "<HAnimHumanoid>\n<HAnimJoint containerField='skeleton' name='humanoid_root' center='0 1 0'>\n  <HAnimJoint name='l_hipp' center='0.1 0.9 0'><HAnimJoint name='l_knee' center='0.1 0.5 0'/>\n  <HAnimSite name='l_hipp_pt' translation='0.1 0.8 0'/></HAnimJoint>\n  <HAnimJoint name='tail' center='0 0.9 -0.1'/>\n</HAnimJoint></HAnimHumanoid>",
    );
    let fig = parse_str(&src).expect("unknown joints are carried along");
    assert_eq!(fig.warnings.len(), 1, "{:?}", fig.warnings);
    let w = &fig.warnings[0];
    assert!(
        w.starts_with("t.x3d:3:") && w.contains(": warning: "),
        "{w}"
    );
    assert!(w.contains("`l_hipp` at 3:"), "{w}");
    assert!(w.contains("did you mean `l_hip`"), "{w}");
    assert!(w.contains("`tail` at 5:"), "{w}");
    // The knee under the unknown joint hangs on its nearest modelled ancestor, and so does
    // the unknown joint's site.
    assert_eq!(
        parent_of(&fig, JointName::LKnee),
        Some(JointName::HumanoidRoot)
    );
    assert_eq!(fig.sites[0].joint, JointName::HumanoidRoot);
    // A root outside the table has nothing to ride on: still an error naming the joint.
    let bad = doc(
        "<HAnimHumanoid>\n<HAnimJoint containerField='skeleton' name='pelvis_root' center='0 1 0'>\n  <HAnimJoint name='l_hip' center='0.1 0.9 0'/>\n  <HAnimJoint name='r_hip' center='-0.1 0.9 0'/>\n</HAnimJoint></HAnimHumanoid>",
    );
    let err = parse_str(&bad).unwrap_err().to_string();
    assert!(err.starts_with("t.x3d:2:"), "{err}");
    assert!(
        err.contains("root joint is not a modelled H-Anim joint"),
        "{err}"
    );
    assert!(err.contains("`pelvis_root` at 2:"), "{err}");
}

#[test]
fn carried_joints_count_towards_the_joint_limit() {
    let extra: String = (0..300)
        .map(|i| {
            format!(
                "<HAnimJoint name='extra_{i}' center='0 {} 0'/>",
                1.0 + f64::from(i) * 1e-3
            )
        })
        .collect();
    let src = doc(&format!(
        "<HAnimHumanoid><HAnimJoint containerField='skeleton' name='humanoid_root' center='0 1 0'>{extra}</HAnimJoint></HAnimHumanoid>"
    ));
    let err = parse_str(&src).unwrap_err().to_string();
    assert!(err.contains("301 joints, over the limit of 256"), "{err}");
    assert!(err.contains("and 290 more"), "{err}");
}

#[test]
fn a_joints_translation_moves_its_centre_and_its_subtree() {
    // X3D: a joint's transform is T·C·R·SR·S·−SR·−C, so its pivot is at T + C in the
    // parent's frame and everything under it moves with it; a rotation about the centre
    // leaves the centre where it is and turns the children about it.
    let src = doc(
        "<HAnimHumanoid><HAnimJoint containerField='skeleton' name='humanoid_root' center='0 1 0'>
           <HAnimJoint name='l_shoulder' center='0.2 1.4 0' translation='0 0.1 0' rotation='0 0 1 1.5707963267948966'>
             <HAnimJoint name='l_elbow' center='0.2 1.1 0'/>
           </HAnimJoint></HAnimJoint></HAnimHumanoid>",
    );
    let fig = parse_str(&src).unwrap();
    let sh = joint(&fig, JointName::LShoulder).center;
    let el = joint(&fig, JointName::LElbow).center;
    assert!(sh.distance(DVec3::new(0.2, 1.5, 0.0)) < 1e-9, "{sh}");
    // The elbow, 0.3 m below the shoulder, turned +90° about Z: 0.3 m to the shoulder's +X.
    assert!(el.distance(DVec3::new(0.5, 1.5, 0.0)) < 1e-9, "{el}");
}

#[test]
fn use_of_undefined_def_is_an_error() {
    let src = doc(
        "<HAnimHumanoid>\n<HAnimJoint containerField='skeleton' USE='nobody'/></HAnimHumanoid>",
    );
    let err = parse_str(&src).unwrap_err().to_string();
    assert!(err.contains("USE `nobody`"), "{err}");
    assert!(err.starts_with("t.x3d:2:"), "{err}");
}

#[test]
fn use_cycles_are_refused() {
    let src = doc(
        "<HAnimHumanoid><HAnimJoint DEF='a' containerField='skeleton' name='humanoid_root' center='0 1 0'><HAnimJoint USE='a'/></HAnimJoint></HAnimHumanoid>",
    );
    let err = parse_str(&src).unwrap_err().to_string();
    assert!(err.contains("cycle"), "{err}");
}

#[test]
fn lily_style_tree_under_joints() {
    let src = doc(
        "<HAnimHumanoid>
           <HAnimJoint USE='hanim_root' containerField='skeleton'/>
           <HAnimJoint DEF='hanim_root' containerField='joints' name='humanoid_root' center='0 0.8 0'>
             <HAnimJoint DEF='hanim_l_hip' name='l_hip' center='0.1 0.8 0'>
               <HAnimJoint DEF='hanim_l_knee' name='l_knee' center='0.1 0.45 0'/>
             </HAnimJoint>
           </HAnimJoint>
           <HAnimJoint USE='hanim_l_hip' containerField='joints'/>
           <HAnimJoint USE='hanim_l_knee' containerField='joints'/>
         </HAnimHumanoid>",
    );
    let fig = parse_str(&src).unwrap();
    assert_eq!(joints(&fig).len(), 3);
    assert_eq!(parent_of(&fig, JointName::LKnee), Some(JointName::LHip));
}

#[test]
fn centimetre_file_scaled_by_the_humanoid() {
    let src = doc(
        "<HAnimHumanoid scale='0.01 0.01 0.01' translation='0 0 0.5'>
           <HAnimJoint containerField='skeleton' name='humanoid_root' center='0 82.4 2.77'>
             <HAnimJoint name='l_hip' center='9.61 91.24 0'>
               <HAnimSegment name='l_thigh'>
                 <HAnimSite name='l_knee_crease_pt' translation='10 48 -3'/>
               </HAnimSegment>
             </HAnimJoint>
           </HAnimJoint>
         </HAnimHumanoid>",
    );
    let fig = parse_str(&src).unwrap();
    assert!(close(fig.root.center, [0.0, 0.824, 0.5277]));
    assert!(close(
        joint(&fig, JointName::LHip).center,
        [0.0961, 0.9124, 0.5]
    ));
    assert!(close(fig.sites[0].position, [0.1, 0.48, 0.47]));
}

#[test]
fn humanoid_rotation_applies_to_centres() {
    // A figure authored facing +X, turned to face +Z: rotate −90° about Y.
    let src = doc(&format!(
        "<HAnimHumanoid rotation='0 1 0 {}'>
           <HAnimJoint containerField='skeleton' name='humanoid_root' center='0.1 1 0'/>
         </HAnimHumanoid>",
        -std::f64::consts::FRAC_PI_2
    ));
    let fig = parse_str(&src).unwrap();
    assert!(fig.root.center.distance(DVec3::new(0.0, 1.0, 0.1)) < 1e-12);
}

#[test]
fn v2_names_defs_and_skipped_levels() {
    // V2 spelling, `hanim_` names, a joint known only by its DEF, an unmodelled V2 joint
    // (merged into its parent) and a knee hanging straight off the root.
    let src = doc("<HAnimHumanoid version='2.0'>
           <HAnimJoint containerField='skeleton' DEF='hanim_humanoid_root' center='0 0.9 0'>
             <HAnimJoint name='hanim_l_knee' center='0.1 0.5 0'>
               <HAnimJoint name='l_talocrural' center='0.1 0.07 0'>
                 <HAnimJoint name='l_calcaneuscuboid' center='0.1 0.03 0.02'>
                   <HAnimJoint DEF='lily_l_midtarsal' center='0.1 0.01 0.05'/>
                 </HAnimJoint>
               </HAnimJoint>
             </HAnimJoint>
           </HAnimJoint>
         </HAnimHumanoid>");
    let fig = parse_str(&src).unwrap();
    let names: Vec<JointName> = joints(&fig).iter().map(|j| j.name).collect();
    assert_eq!(
        names,
        [
            JointName::HumanoidRoot,
            JointName::LKnee,
            JointName::LAnkle,
            JointName::LMidtarsal
        ]
    );
    assert_eq!(
        parent_of(&fig, JointName::LMidtarsal),
        Some(JointName::LAnkle)
    );
}

#[test]
fn proto_instance_form() {
    let src = doc("<ProtoInstance name='Humanoid' DEF='HUMANOID'>
           <fieldValue name='name' value='old'/>
           <fieldValue name='version' value='1.1'/>
           <fieldValue name='humanoidBody'>
             <ProtoInstance name='Joint' DEF='hanim_HumanoidRoot'>
               <fieldValue name='name' value='HumanoidRoot'/>
               <fieldValue name='center' value='0 0.824 0.0277'/>
               <fieldValue name='children'>
                 <ProtoInstance name='Joint' DEF='hanim_l_hip'>
                   <fieldValue name='name' value='l_hip'/>
                   <fieldValue name='center' value='0.0961 0.9124 -0.0001'/>
                   <fieldValue name='llimit' value='-2 -0.5 -0.7'/>
                   <fieldValue name='ulimit' value='0.5 0.5 0.7'/>
                   <fieldValue name='children'>
                     <ProtoInstance name='Segment'>
                       <fieldValue name='name' value='l_thigh'/>
                       <fieldValue name='children'>
                         <ProtoInstance name='Site'>
                           <fieldValue name='name' value='l_knee_crease_pt'/>
                           <fieldValue name='translation' value='0.0993 0.4881 -0.0309'/>
                         </ProtoInstance>
                       </fieldValue>
                     </ProtoInstance>
                   </fieldValue>
                 </ProtoInstance>
               </fieldValue>
             </ProtoInstance>
           </fieldValue>
           <fieldValue name='joints'>
             <ProtoInstance USE='hanim_HumanoidRoot'/>
             <ProtoInstance USE='hanim_l_hip'/>
           </fieldValue>
         </ProtoInstance>");
    let fig = parse_str(&src).unwrap();
    assert_eq!(joints(&fig).len(), 2);
    let hip = joint(&fig, JointName::LHip);
    assert!(close(hip.center, [0.0961, 0.9124, -0.0001]));
    assert_eq!(hip.limits.x, Some((-2.0, 0.5)));
    assert_eq!(hip.limits.z, Some((-0.7, 0.7)));
    assert_eq!(fig.sites.len(), 1);
    assert_eq!(fig.sites[0].joint, JointName::LHip);
}

#[test]
fn segment_face_sets_become_meshes() {
    let src = doc("<HAnimHumanoid>
           <HAnimJoint containerField='skeleton' name='humanoid_root' center='0 1 0'>
             <HAnimSegment name='sacrum'>
               <Transform translation='0 1 0'>
                 <Shape><IndexedFaceSet coordIndex='0 1 2 3 -1 0 2 1'>
                   <Coordinate point='0 0 0, 1 0 0, 1 1 0, 0 1 0'/>
                 </IndexedFaceSet></Shape>
               </Transform>
             </HAnimSegment>
           </HAnimJoint>
         </HAnimHumanoid>");
    let fig = parse_str(&src).unwrap();
    assert_eq!(fig.meshes.len(), 1);
    let m = &fig.meshes[0];
    assert_eq!(m.joint, JointName::HumanoidRoot);
    assert_eq!(m.triangles.len(), 3);
    assert!(m.vertices.contains(&DVec3::new(1.0, 2.0, 0.0)));

    let bad = src.replace("0 2 1'", "0 2 9'");
    let err = parse_str(&bad).unwrap_err().to_string();
    assert!(err.contains("index 9") && err.contains("4 points"), "{err}");
}

#[test]
fn figure_lacking_legs_is_not_walkable() {
    let src = doc(
        "<HAnimHumanoid><HAnimJoint containerField='skeleton' name='humanoid_root' center='0 1 0'>
           <HAnimJoint name='l_hip' center='0.1 0.9 0'/></HAnimJoint></HAnimHumanoid>",
    );
    let sk = parse_str(&src)
        .unwrap()
        .build(Some(1.75), "stub.x3d")
        .unwrap();
    let err = figure::check_walkable(&sk, "stub.x3d")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("stub.x3d: this figure cannot walk"),
        "{err}"
    );
    assert!(err.contains("l_knee") && err.contains("r_hip"), "{err}");
}

#[test]
fn no_humanoid_and_two_roots_are_errors() {
    let err = parse_str(&doc("<Group/>")).unwrap_err().to_string();
    assert!(err.contains("no HAnimHumanoid"), "{err}");
    let two = doc(
        "<HAnimHumanoid><HAnimJoint containerField='skeleton' name='humanoid_root' center='0 1 0'/>
         <HAnimJoint containerField='skeleton' name='l_hip' center='0 1 0'/></HAnimHumanoid>",
    );
    let err = parse_str(&two).unwrap_err().to_string();
    assert!(err.contains("second root joint"), "{err}");
}

#[test]
fn use_fan_out_and_duplicate_defs_are_refused() {
    // Each group USEs the previous one twice: 2^40 visits if nothing stopped it.
    let mut groups = String::from("<Group DEF='g0'/>");
    for i in 1..=40 {
        groups.push_str(&format!(
            "<Group DEF='g{i}'><Group USE='g{}'/><Group USE='g{}'/></Group>",
            i - 1,
            i - 1
        ));
    }
    let src = doc(&format!(
        "<HAnimHumanoid><HAnimJoint containerField='skeleton' name='humanoid_root' center='0 1 0'><HAnimSegment>{groups}</HAnimSegment></HAnimJoint></HAnimHumanoid>"
    ));
    let err = parse_str(&src).unwrap_err().to_string();
    assert!(err.contains("node visits"), "{err}");

    let dup = doc(
        "<HAnimHumanoid><HAnimJoint DEF='a' containerField='skeleton' name='humanoid_root' center='0 1 0'><HAnimJoint DEF='a' name='l_hip' center='0.1 1 0'/></HAnimJoint></HAnimHumanoid>",
    );
    let err = parse_str(&dup).unwrap_err().to_string();
    assert!(err.contains("DEF `a` is defined twice"), "{err}");
}

#[test]
fn boxman_geometry_reaches_the_skeleton_and_moves_with_its_joints() {
    let path = data("BoxMan.x3d");
    let fig = figure::load_file(&path).unwrap();
    let sk = fig.build(Some(1.75), "BoxMan").unwrap();
    let tris: usize = sk.meshes().iter().map(|m| m.triangles.len()).sum();
    assert_eq!(tris, 444, "every skin triangle is kept");
    // Scaled with the figure: vertices lie within the body's height.
    for m in sk.meshes() {
        for v in &m.vertices {
            assert!(v.y > -0.05 && v.y < 1.8, "{v}");
        }
    }
    // A mesh on the left knee's segment follows a rotation of the hip rigidly.
    let knee = sk.index_of(strider::hanim::JointName::LKnee).unwrap();
    let hip = sk.index_of(strider::hanim::JointName::LHip).unwrap();
    let m = sk
        .meshes()
        .iter()
        .find(|m| m.joint == knee)
        .expect("a calf mesh");
    let mut pose = sk.rest_pose();
    pose.local[hip] = glam::DQuat::from_rotation_x(-0.6);
    let mut w = strider::skeleton::WorldPose::default();
    sk.forward(&pose, &mut w);
    let moved = w.pos[knee] + w.rot[knee] * (m.vertices[0] - sk.rest()[knee]);
    let d_rest = m.vertices[0].distance(sk.rest()[knee]);
    assert!((moved.distance(w.pos[knee]) - d_rest).abs() < 1e-12);
    assert!(moved.z > m.vertices[0].z + 0.05, "the calf swung forward");
}

/// Every vertex of every mesh within `tol` metres of a bone of its joint: a segment between
/// two of the joint's points (its centre, its child joints' centres, its sites), all posed
/// by `w` (`None`: the rest pose).
fn meshes_ride_on_their_joints(
    sk: &strider::skeleton::Skeleton,
    w: &strider::skeleton::WorldPose,
    tol: f64,
    when: &str,
) {
    let rest = sk.rest();
    let posed = |j: usize, p: DVec3| w.pos[j] + w.rot[j] * (p - rest[j]);
    let dist_to_segment = |p: DVec3, a: DVec3, b: DVec3| {
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(1e-18)).clamp(0.0, 1.0);
        p.distance(a + ab * t)
    };
    for m in sk.meshes() {
        let j = m.joint;
        let mut points = vec![w.pos[j]];
        points.extend(
            (0..rest.len())
                .filter(|&c| sk.parent_of(c) == Some(j))
                .map(|c| w.pos[c]),
        );
        points.extend(
            sk.sites()
                .iter()
                .filter(|s| s.joint == j)
                .map(|s| posed(j, s.rest)),
        );
        for v in &m.vertices {
            let p = posed(j, *v);
            let mut best = f64::INFINITY;
            for (k, a) in points.iter().enumerate() {
                for b in &points[k..] {
                    best = best.min(dist_to_segment(p, *a, *b));
                }
            }
            assert!(
                best <= tol,
                "{when}: a vertex of the mesh on `{}` is {:.3} m from its joint's bones",
                sk.names()[j],
                best
            );
        }
    }
}

/// Segment boxes placed by nested Transforms that use every field (translation, rotation,
/// center, scale, scaleOrientation; one under a joint outside any segment, one on a joint
/// outside the H-Anim table): each rides on its joint, at rest and while walking.
#[test]
fn segment_geometry_placed_by_nested_transforms_rides_on_its_joint() {
    let data = common::repo_path("tests/data");
    let dir = common::TempDir::new("x3d-segment-transforms");
    let figure = data.join("segment_transforms.x3d");
    let scene_path = dir.join("walk.xml");
    std::fs::write(
        &scene_path,
        format!(
            "<scene fps=\"30\" duration=\"2\"><figure src=\"{}\"/><walk velocity=\"1.3\"/><look geometry=\"mesh\"/></scene>",
            figure.display()
        ),
    )
    .unwrap();
    let sc = strider::scene::load_with(&scene_path, &[data]).expect("scene");
    let sk = &sc.skeleton;
    assert_eq!(sk.meshes().len(), 15, "one box per segment");
    let tris: usize = sk.meshes().iter().map(|m| m.triangles.len()).sum();
    assert_eq!(tris, 15 * 12);
    // The joint outside the table (`ponytail`) is carried on the skull base, with a warning.
    let skullbase = sk.index_of(JointName::Skullbase).unwrap();
    assert_eq!(
        sk.meshes().iter().filter(|m| m.joint == skullbase).count(),
        2
    );
    assert!(
        sc.figure_warnings.len() == 1 && sc.figure_warnings[0].contains("`ponytail`"),
        "{:?}",
        sc.figure_warnings
    );
    // Boxes are 6 cm × 4 cm across, so their corners are 3.6 cm from the bone's axis.
    let mut w = strider::skeleton::WorldPose::default();
    sk.forward(&sk.rest_pose(), &mut w);
    meshes_ride_on_their_joints(sk, &w, 0.04, "rest");
    let anim = strider::motion::Animator::new(&sc).expect("motion");
    let mut pose = sk.rest_pose();
    for k in 0..12 {
        let t = f64::from(k) * 0.15;
        anim.pose_at(sk, t, &mut pose);
        sk.forward(&pose, &mut w);
        // The walk moves the figure: this is not the rest pose again.
        assert!(w.pos[0].z > 0.1 * t, "t = {t}: the figure walks");
        meshes_ride_on_their_joints(sk, &w, 0.04, &format!("walking, t = {t} s"));
    }
}
