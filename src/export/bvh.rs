//! BVH (Biovision hierarchy) export and a small reader for checking it.
//!
//! # What [`write_bvh`] writes
//!
//! * Axes and units are the H-Anim humanoid frame, unchanged: +Y up, +Z the figure's
//!   front, +X the figure's left, metres. (BVH is Y-up; import into Blender with
//!   `axis_forward='-Z', axis_up='Y'`, which maps a BVH point (x, y, z) to Blender's
//!   (x, −z, y).)
//! * Joint names are the H-Anim 1.1 spellings (`HumanoidRoot`, `l_knee`) and the tree is
//!   the skeleton's. Each joint's `OFFSET` is its rest centre minus its parent's rest
//!   centre; the **root's `OFFSET` is `0 0 0`** and its position channels carry the root
//!   joint's world position per frame. Readers that add the channels to the offset and
//!   readers (Blender) that replace the offset by them then agree, and every joint lands
//!   where strider's forward kinematics puts it.
//! * Channels: the root `Xposition Yposition Zposition Yrotation Xrotation Zrotation`,
//!   every other joint `Yrotation Xrotation Zrotation`: the joint's local rotation
//!   (relative to rest, in the parent's frame, as in [`Pose::local`]) as YXZ Euler angles
//!   in degrees, q = Ry·Rx·Rz, the project's order.
//! * Leaves get an `End Site`: a `*_tip` site carried by the leaf (`skull_tip`,
//!   `l_forefoot_tip`, finger tips), else the foot's `l_toe`/`r_toe`, the hand's
//!   `*_hand_tip` or `skull_tip` for the head, else a point 30 % of the incoming bone's
//!   length beyond the joint along it.
//! * Offsets and root positions have 9 decimals (nm), angles 7 (0.1 µdeg), so a
//!   write/read round trip reproduces joint positions to about 1e-7 m.

use std::fmt;
use std::io::{self, Write};

use glam::{DQuat, DVec3, EulerRot};

pub use super::csv::write_positions_csv;
use crate::hanim::JointName;
use crate::skeleton::{Pose, Skeleton};

/// Writes a skeleton and its motion as BVH.
///
/// `frames` are poses of `skeleton` (root world position, metres, and local rotations);
/// `fps` is the frame rate, frames per second (`Frame Time` = 1 / `fps` seconds).
pub fn write_bvh(
    skeleton: &Skeleton,
    frames: &[Pose],
    fps: f64,
    out: &mut impl Write,
) -> io::Result<()> {
    check_fps(fps)?;
    let n = skeleton.len();
    for (i, f) in frames.iter().enumerate() {
        if f.local.len() != n {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "frame {i} has {} joint rotations; the skeleton has {n} joints",
                    f.local.len()
                ),
            ));
        }
    }
    write_header(skeleton, frames.len(), fps, out)?;
    let mut line = String::new();
    for f in frames {
        write_row(f, &mut line, out)?;
    }
    Ok(())
}

/// As [`write_bvh`], with the motion streamed: `pose_of(k, pose)` writes frame `k` of
/// `frames` into `pose` (a pose of `skeleton`, reused from frame to frame), and each frame's
/// row is written before the next is asked for, so memory does not grow with the number of
/// frames. An error of `pose_of` (e.g. an interruption) stops the output there.
pub fn write_bvh_with(
    skeleton: &Skeleton,
    frames: usize,
    fps: f64,
    mut pose_of: impl FnMut(usize, &mut Pose) -> io::Result<()>,
    out: &mut impl Write,
) -> io::Result<()> {
    check_fps(fps)?;
    write_header(skeleton, frames, fps, out)?;
    let n = skeleton.len();
    let mut pose = skeleton.rest_pose();
    let mut line = String::new();
    for k in 0..frames {
        pose_of(k, &mut pose)?;
        if pose.local.len() != n {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "frame {k} has {} joint rotations; the skeleton has {n} joints",
                    pose.local.len()
                ),
            ));
        }
        write_row(&pose, &mut line, out)?;
    }
    Ok(())
}

fn check_fps(fps: f64) -> io::Result<()> {
    if fps.is_finite() && fps > 0.0 {
        Ok(())
    } else {
        Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("frame rate {fps} is not a positive number of frames per second"),
        ))
    }
}

/// `HIERARCHY` … `Frame Time:`.
fn write_header(
    skeleton: &Skeleton,
    frames: usize,
    fps: f64,
    out: &mut impl Write,
) -> io::Result<()> {
    let n = skeleton.len();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, p) in skeleton.parents().iter().enumerate() {
        if let Some(p) = p {
            children[*p].push(i);
        }
    }
    writeln!(out, "HIERARCHY")?;
    write_joint(skeleton, &children, 0, 0, out)?;
    writeln!(out, "MOTION")?;
    writeln!(out, "Frames: {frames}")?;
    writeln!(out, "Frame Time: {:.9}", 1.0 / fps)?;
    Ok(())
}

/// One frame's line of the `MOTION` section (`line` is scratch).
fn write_row(f: &Pose, line: &mut String, out: &mut impl Write) -> io::Result<()> {
    line.clear();
    let p = f.root_position;
    line.push_str(&format!("{:.9} {:.9} {:.9}", p.x, p.y, p.z));
    for q in &f.local {
        let (y, x, z) = q.normalize().to_euler(EulerRot::YXZ);
        line.push_str(&format!(
            " {:.7} {:.7} {:.7}",
            clean(y.to_degrees()),
            clean(x.to_degrees()),
            clean(z.to_degrees())
        ));
    }
    writeln!(out, "{line}")
}

/// Turns −0.000000 into 0.000000 for tidier files.
fn clean(v: f64) -> f64 {
    if v.abs() < 5e-8 {
        0.0
    } else {
        v
    }
}

fn write_joint(
    sk: &Skeleton,
    children: &[Vec<usize>],
    j: usize,
    depth: usize,
    out: &mut impl Write,
) -> io::Result<()> {
    let pad = "\t".repeat(depth);
    let name = sk.names()[j].as_str();
    let offset = match sk.parents()[j] {
        None => DVec3::ZERO,
        Some(p) => sk.rest()[j] - sk.rest()[p],
    };
    if depth == 0 {
        writeln!(out, "ROOT {name}")?;
    } else {
        writeln!(out, "{pad}JOINT {name}")?;
    }
    writeln!(out, "{pad}{{")?;
    writeln!(
        out,
        "{pad}\tOFFSET {:.9} {:.9} {:.9}",
        offset.x, offset.y, offset.z
    )?;
    if depth == 0 {
        writeln!(
            out,
            "{pad}\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation"
        )?;
    } else {
        writeln!(out, "{pad}\tCHANNELS 3 Yrotation Xrotation Zrotation")?;
    }
    if children[j].is_empty() {
        let e = end_site(sk, j);
        writeln!(out, "{pad}\tEnd Site")?;
        writeln!(out, "{pad}\t{{")?;
        writeln!(out, "{pad}\t\tOFFSET {:.9} {:.9} {:.9}", e.x, e.y, e.z)?;
        writeln!(out, "{pad}\t}}")?;
    }
    for &c in &children[j] {
        write_joint(sk, children, c, depth + 1, out)?;
    }
    writeln!(out, "{pad}}}")?;
    Ok(())
}

/// The `End Site` offset of a leaf joint (rest frame, metres).
fn end_site(sk: &Skeleton, j: usize) -> DVec3 {
    let rest = sk.rest()[j];
    let name = sk.names()[j];
    let usable = |p: DVec3| (p - rest).length() > 1e-4;
    // A tip site carried by the leaf itself.
    if let Some(s) = sk
        .sites()
        .iter()
        .find(|s| s.joint == j && s.name.ends_with("_tip") && usable(s.rest))
    {
        return s.rest - rest;
    }
    let info = name.as_str();
    let side = if info.starts_with("l_") {
        "l"
    } else if info.starts_with("r_") {
        "r"
    } else {
        ""
    };
    let is_foot = matches!(
        name,
        JointName::LAnkle
            | JointName::LSubtalar
            | JointName::LMidtarsal
            | JointName::LMetatarsal
            | JointName::RAnkle
            | JointName::RSubtalar
            | JointName::RMidtarsal
            | JointName::RMetatarsal
    );
    let wanted: Vec<String> = if is_foot {
        vec![format!("{side}_toe"), format!("{side}_forefoot_tip")]
    } else if matches!(name, JointName::LWrist | JointName::RWrist) {
        vec![
            format!("{side}_hand_tip"),
            format!("{side}_middle_distal_tip"),
        ]
    } else if matches!(
        name,
        JointName::Skullbase | JointName::Vc1 | JointName::Vc2 | JointName::Vc4
    ) {
        vec!["skull_tip".to_string()]
    } else {
        Vec::new()
    };
    for w in &wanted {
        if let Some(s) = sk.sites().iter().find(|s| &s.name == w && usable(s.rest)) {
            return s.rest - rest;
        }
    }
    match sk.parents()[j] {
        Some(p) if usable(sk.rest()[p]) => (rest - sk.rest()[p]) * 0.3,
        _ => DVec3::new(0.0, 0.1, 0.0),
    }
}

/// One BVH channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Translation along X, file units.
    Xposition,
    /// Translation along Y, file units.
    Yposition,
    /// Translation along Z, file units.
    Zposition,
    /// Rotation about X, degrees.
    Xrotation,
    /// Rotation about Y, degrees.
    Yrotation,
    /// Rotation about Z, degrees.
    Zrotation,
}

impl Channel {
    fn parse(s: &str) -> Option<Channel> {
        Some(match s.to_ascii_lowercase().as_str() {
            "xposition" => Channel::Xposition,
            "yposition" => Channel::Yposition,
            "zposition" => Channel::Zposition,
            "xrotation" => Channel::Xrotation,
            "yrotation" => Channel::Yrotation,
            "zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }
}

/// One joint of a BVH hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    /// Name as written.
    pub name: String,
    /// Index of the parent joint (`None` for the root).
    pub parent: Option<usize>,
    /// `OFFSET` from the parent, file units.
    pub offset: DVec3,
    /// Channels in file order.
    pub channels: Vec<Channel>,
    /// Index of this joint's first channel in a frame's values.
    pub first_channel: usize,
    /// `End Site` offset, if the joint has one.
    pub end_site: Option<DVec3>,
}

/// A parsed BVH file: the hierarchy and the frames.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhClip {
    /// Joints in file (depth-first) order; parents precede children.
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Channel values per frame, in hierarchy order.
    pub frames: Vec<Vec<f64>>,
}

/// A BVH syntax or consistency problem, with its 1-based line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct BvhError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// Most joints accepted by [`read_bvh`].
pub const MAX_BVH_JOINTS: usize = 4096;

/// Most channel values accepted by [`read_bvh`] (frames × channels).
pub const MAX_BVH_VALUES: usize = 50_000_000;

struct Tokens<'a> {
    toks: Vec<(usize, &'a str)>,
    pos: usize,
    last_line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let mut toks = Vec::new();
        let mut last_line = 1;
        for (i, line) in text.lines().enumerate() {
            last_line = i + 1;
            for t in line.split_whitespace() {
                toks.push((i + 1, t));
            }
        }
        Tokens {
            toks,
            pos: 0,
            last_line,
        }
    }

    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .map(|t| t.0)
            .unwrap_or(self.last_line)
    }

    fn err(&self, message: impl Into<String>) -> BvhError {
        BvhError {
            line: self.line(),
            message: message.into(),
        }
    }

    fn next(&mut self, what: &str) -> Result<(usize, &'a str), BvhError> {
        let t = self
            .toks
            .get(self.pos)
            .copied()
            .ok_or_else(|| self.err(format!("unexpected end of file; expected {what}")))?;
        self.pos += 1;
        Ok(t)
    }

    fn peek(&self) -> Option<&'a str> {
        self.toks.get(self.pos).map(|t| t.1)
    }

    fn expect(&mut self, word: &str) -> Result<(), BvhError> {
        let (line, t) = self.next(&format!("`{word}`"))?;
        if t.eq_ignore_ascii_case(word) {
            Ok(())
        } else {
            Err(BvhError {
                line,
                message: format!("expected `{word}`, found `{}`", truncate(t)),
            })
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let (line, t) = self.next(what)?;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(BvhError {
                line,
                message: format!("expected {what} (a finite number), found `{}`", truncate(t)),
            }),
        }
    }

    fn vec3(&mut self, what: &str) -> Result<DVec3, BvhError> {
        Ok(DVec3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }
}

fn truncate(s: &str) -> String {
    crate::xml::truncate(s, 40)
}

/// Parses BVH text: the hierarchy (channels in any order, any number of channels per
/// joint) and the frames.
pub fn read_bvh(text: &str) -> Result<BvhClip, BvhError> {
    let mut t = Tokens::new(text);
    t.expect("HIERARCHY")?;
    t.expect("ROOT")?;
    let mut joints = Vec::new();
    let mut channels = 0usize;
    read_joint(&mut t, None, &mut joints, &mut channels, 0)?;
    if let Some(extra) = t.peek().filter(|w| !w.eq_ignore_ascii_case("MOTION")) {
        return Err(t.err(format!(
            "expected `MOTION` after the hierarchy, found `{}` (a BVH file has one ROOT)",
            truncate(extra)
        )));
    }
    t.expect("MOTION")?;
    t.expect("Frames:")?;
    let (line, count) = t.next("the frame count")?;
    let frames_n: usize = count.parse().map_err(|_| BvhError {
        line,
        message: format!(
            "`Frames:` needs a whole number of frames, found `{}`",
            truncate(count)
        ),
    })?;
    t.expect("Frame")?;
    t.expect("Time:")?;
    let time_line = t.line();
    let frame_time = t.number("the frame time in seconds")?;
    if frame_time <= 0.0 {
        return Err(BvhError {
            line: time_line,
            message: format!(
                "`Frame Time:` is {frame_time}; it must be a positive number of seconds"
            ),
        });
    }
    if frames_n.saturating_mul(channels.max(1)) > MAX_BVH_VALUES {
        return Err(BvhError {
            line,
            message: format!(
                "{frames_n} frames × {channels} channels is more than {MAX_BVH_VALUES} values"
            ),
        });
    }
    let mut frames = Vec::with_capacity(frames_n);
    for f in 0..frames_n {
        let mut values = Vec::with_capacity(channels);
        for _ in 0..channels {
            if t.peek().is_none() {
                return Err(t.err(format!(
                    "the file ends in frame {f} of {frames_n}: each frame needs {channels} values"
                )));
            }
            values.push(t.number("a channel value")?);
        }
        frames.push(values);
    }
    if let Some(extra) = t.peek() {
        return Err(t.err(format!(
            "`{}` after the last of {frames_n} frames: the frame count does not match the data",
            truncate(extra)
        )));
    }
    Ok(BvhClip {
        joints,
        frame_time,
        frames,
    })
}

fn read_joint(
    t: &mut Tokens,
    parent: Option<usize>,
    joints: &mut Vec<BvhJoint>,
    channels: &mut usize,
    depth: usize,
) -> Result<(), BvhError> {
    if depth > 256 {
        return Err(t.err("joints nested deeper than 256 levels"));
    }
    if joints.len() >= MAX_BVH_JOINTS {
        return Err(t.err(format!("more than {MAX_BVH_JOINTS} joints")));
    }
    let (_, name) = t.next("a joint name")?;
    if name == "{" {
        return Err(t.err("a joint needs a name before `{`"));
    }
    let me = joints.len();
    joints.push(BvhJoint {
        name: name.to_string(),
        parent,
        offset: DVec3::ZERO,
        channels: Vec::new(),
        first_channel: *channels,
        end_site: None,
    });
    t.expect("{")?;
    let mut seen_offset = false;
    loop {
        let (line, word) = t.next("`}`")?;
        match word.to_ascii_uppercase().as_str() {
            "OFFSET" => {
                joints[me].offset = t.vec3("an OFFSET coordinate")?;
                seen_offset = true;
            }
            "CHANNELS" => {
                let (cl, n) = t.next("the channel count")?;
                let n: usize = n.parse().ok().filter(|n| *n <= 6).ok_or_else(|| BvhError {
                    line: cl,
                    message: format!("CHANNELS needs a count from 0 to 6, found `{}`", truncate(n)),
                })?;
                let mut list = Vec::with_capacity(n);
                for _ in 0..n {
                    let (cl, c) = t.next("a channel name")?;
                    let ch = Channel::parse(c).ok_or_else(|| BvhError {
                        line: cl,
                        message: format!(
                            "unknown channel `{}`; valid: Xposition Yposition Zposition Xrotation Yrotation Zrotation",
                            truncate(c)
                        ),
                    })?;
                    if list.contains(&ch) {
                        return Err(BvhError {
                            line: cl,
                            message: format!("channel `{c}` listed twice"),
                        });
                    }
                    list.push(ch);
                }
                joints[me].first_channel = *channels;
                *channels += n;
                joints[me].channels = list;
            }
            "JOINT" => read_joint(t, Some(me), joints, channels, depth + 1)?,
            "END" => {
                t.expect("Site")?;
                t.expect("{")?;
                t.expect("OFFSET")?;
                joints[me].end_site = Some(t.vec3("an End Site OFFSET coordinate")?);
                t.expect("}")?;
            }
            "}" => break,
            _ => {
                return Err(BvhError {
                    line,
                    message: format!(
                        "unexpected `{}` in joint `{}`; expected OFFSET, CHANNELS, JOINT, End Site or `}}`",
                        truncate(word),
                        joints[me].name
                    ),
                })
            }
        }
    }
    if !seen_offset {
        return Err(t.err(format!("joint `{}` has no OFFSET", joints[me].name)));
    }
    Ok(())
}

impl BvhClip {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True when the clip has no frames.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Local translation and rotation of joint `j` in frame `f`. Position channels are
    /// added to the `OFFSET`; rotations compose in channel order (`Yrotation Xrotation
    /// Zrotation` is Ry·Rx·Rz).
    fn local(&self, f: usize, j: usize) -> (DVec3, DQuat) {
        let joint = &self.joints[j];
        let values =
            &self.frames[f][joint.first_channel..joint.first_channel + joint.channels.len()];
        let mut tr = joint.offset;
        let mut rot = DQuat::IDENTITY;
        for (c, v) in joint.channels.iter().zip(values) {
            match c {
                Channel::Xposition => tr.x += v,
                Channel::Yposition => tr.y += v,
                Channel::Zposition => tr.z += v,
                Channel::Xrotation => rot *= DQuat::from_rotation_x(v.to_radians()),
                Channel::Yrotation => rot *= DQuat::from_rotation_y(v.to_radians()),
                Channel::Zrotation => rot *= DQuat::from_rotation_z(v.to_radians()),
            }
        }
        (tr, rot)
    }

    /// Forward kinematics: world position (file units) of every joint in frame `frame`,
    /// in hierarchy order, with the joint names. Panics if `frame >= self.len()`.
    pub fn joint_positions(&self, frame: usize) -> Vec<(String, DVec3)> {
        let mut pos: Vec<DVec3> = Vec::with_capacity(self.joints.len());
        let mut rot: Vec<DQuat> = Vec::with_capacity(self.joints.len());
        for (j, joint) in self.joints.iter().enumerate() {
            let (tr, r) = self.local(frame, j);
            match joint.parent {
                None => {
                    pos.push(tr);
                    rot.push(r);
                }
                Some(p) => {
                    pos.push(pos[p] + rot[p] * tr);
                    rot.push((rot[p] * r).normalize());
                }
            }
        }
        self.joints
            .iter()
            .zip(pos)
            .map(|(j, p)| (j.name.clone(), p))
            .collect()
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}
