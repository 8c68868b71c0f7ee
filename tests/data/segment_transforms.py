#!/usr/bin/env python3
"""Writes segment_transforms.x3d: an H-Anim figure (200x default joint centres) whose
segment geometry is placed the way many Web3D-archive humanoids place it -- a box modelled
at the origin, moved onto its bone by two nested Transforms that use every field
(translation, rotation, center, scale, scaleOrientation). A reader that gets any of the
fields wrong puts the box centimetres to metres away from its bone. Also one joint name
outside the H-Anim table (`ponytail`) with geometry and sites of its own.

Written for strider's tests (tests/x3d.rs); run `python3 segment_transforms.py` here to
regenerate. Needs numpy.
"""
import numpy as np

J = {  # H-Anim 200x default centres (humanoid frame, metres), left side; right mirrors x
    "humanoid_root": (0.0, 0.824, 0.0277),
    "sacroiliac": (0.0, 0.9149, 0.0016),
    "l_hip": (0.0961, 0.9124, -0.0001),
    "l_knee": (0.1040, 0.4867, 0.0308),
    "l_ankle": (0.1101, 0.0656, -0.0736),
    "vl5": (0.0028, 1.0568, -0.0776),
    "skullbase": (0.0044, 1.6209, 0.0236),
    "l_shoulder": (0.2029, 1.4376, -0.0387),
    "l_elbow": (0.2014, 1.1357, -0.0682),
    "l_wrist": (0.1984, 0.8663, -0.0583),
}
SITES = {  # name: position; the segment end of terminal segments
    "l_forefoot_tip": (0.1086, 0.0, 0.1700),
    "l_calcaneous_post_pt": (0.1101, 0.0, -0.1200),
    "l_hand_tip": (0.1980, 0.6900, -0.0500),
    "skull_tip": (0.0044, 1.7504, 0.0200),
    "ponytail_root": (0.0044, 1.6600, -0.0900),
    "ponytail_tip": (0.0044, 1.4000, -0.1300),
}


def mirror(name, p):
    if name.startswith("l_"):
        return "r_" + name[2:], (-p[0], p[1], p[2])
    return None


for d in (J, SITES):
    for n, p in list(d.items()):
        m = mirror(n, p)
        if m:
            d[m[0]] = m[1]


def rot(axis, angle):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    x, y, z = a
    c, s = np.cos(angle), np.sin(angle)
    C = 1 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def axis_angle(R):
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return (0.0, 0.0, 1.0), 0.0
    if np.pi - angle < 1e-6:
        # 180 degrees: the axis is the column of R + I with the largest norm.
        M = R + np.eye(3)
        k = np.argmax(np.linalg.norm(M, axis=0))
        return tuple(M[:, k] / np.linalg.norm(M[:, k])), float(angle)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return tuple(v / np.linalg.norm(v)), float(angle)


def from_to(a, b):
    """The rotation taking unit vector a to unit vector b."""
    v = np.cross(a, b)
    c = float(np.dot(a, b))
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else rot((1, 0, 0), np.pi)
    return rot(v, np.arccos(np.clip(c, -1, 1)))


def f(v):
    return " ".join(repr(round(float(x), 12)) for x in v)


def rot_attr(R):
    axis, angle = axis_angle(R)
    return f(list(axis) + [angle])


BOX_POINTS = "-1 -1 -1, 1 -1 -1, 1 1 -1, -1 1 -1, -1 -1 1, 1 -1 1, 1 1 1, -1 1 1"
BOX_FACES = "0 3 2 1 -1 4 5 6 7 -1 0 1 5 4 -1 2 3 7 6 -1 1 2 6 5 -1 0 4 7 3 -1"
count = [0]


def placed_box(a, b, indent):
    """Two nested Transforms that put a box (half-widths 3 cm and 2 cm) on the segment
    from a to b, covering 10 % to 90 % of it."""
    count[0] += 1
    k = count[0]
    a, b = np.array(a), np.array(b)
    mid, L = (a + b) / 2, np.linalg.norm(b - a)
    d = (b - a) / L
    # Outer: a rotation about a centre, and a translation (values vary per box).
    To = np.array([0.01 * k, -0.02, 0.015])
    Co = np.array([0.1, 0.3 + 0.01 * k, -0.05])
    Ro = rot((0.3, 1.0, 0.2 * k), 0.4 + 0.05 * k)
    # Inner: scale along a turned frame -- scaleOrientation turns +Y onto +Z, so the long
    # side (scale y) ends up along +Z --, then a rotation taking +Z onto the bone.
    SR = rot((1, 0, 0), np.pi / 2)
    S = np.array([0.03, 0.4 * L, 0.02])
    K = SR @ np.diag(S) @ SR.T
    R = Ro.T @ from_to(np.array([0, 0, 1.0]), d)
    # A centre far from the box: a reader that gets S, SR or R wrong moves the box off.
    C = np.array([0.4, -0.6, 0.3 + 0.02 * k])
    target = Co + Ro.T @ (mid - To - Co)  # where the box centre must be, in the outer frame
    T = target - C + R @ K @ C
    p = " " * indent
    return (
        f"{p}<Transform translation='{f(To)}' center='{f(Co)}' rotation='{rot_attr(Ro)}'>\n"
        f"{p}  <Transform translation='{f(T)}' center='{f(C)}' rotation='{rot_attr(R)}' "
        f"scale='{f(S)}' scaleOrientation='{rot_attr(SR)}'>\n"
        f"{p}    <Shape><IndexedFaceSet coordIndex='{BOX_FACES}'><Coordinate point='{BOX_POINTS}'/></IndexedFaceSet></Shape>\n"
        f"{p}  </Transform>\n"
        f"{p}</Transform>\n"
    )


def site(name, indent):
    return " " * indent + f"<HAnimSite name='{name}' translation='{f(SITES[name])}'/>\n"


def joint(name, body, indent, extra=""):
    p = " " * indent
    return f"{p}<HAnimJoint DEF='hanim_{name}' name='{name}' center='{f(J[name])}'{extra}>\n{body}{p}</HAnimJoint>\n"


def segment(name, body, indent):
    p = " " * indent
    return f"{p}<HAnimSegment name='{name}'>\n{body}{p}</HAnimSegment>\n"


def leg(s, i):
    foot = segment(f"{s}_foot", placed_box(J[f"{s}_ankle"], SITES[f"{s}_forefoot_tip"], i + 8)
                   + site(f"{s}_forefoot_tip", i + 8) + site(f"{s}_calcaneous_post_pt", i + 8), i + 6)
    ankle = joint(f"{s}_ankle", foot, i + 4)
    calf = segment(f"{s}_calf", placed_box(J[f"{s}_knee"], J[f"{s}_ankle"], i + 6), i + 4)
    knee = joint(f"{s}_knee", calf + ankle, i + 2)
    thigh = segment(f"{s}_thigh", placed_box(J[f"{s}_hip"], J[f"{s}_knee"], i + 4), i + 2)
    return joint(f"{s}_hip", thigh + knee, i)


def arm(s, i):
    hand = segment(f"{s}_hand", placed_box(J[f"{s}_wrist"], SITES[f"{s}_hand_tip"], i + 8)
                   + site(f"{s}_hand_tip", i + 8), i + 6)
    wrist = joint(f"{s}_wrist", hand, i + 4)
    # The forearm's geometry sits straight under the elbow joint, outside any segment.
    forearm = placed_box(J[f"{s}_elbow"], J[f"{s}_wrist"], i + 4)
    elbow = joint(f"{s}_elbow", forearm + wrist, i + 2)
    upper = segment(f"{s}_upperarm", placed_box(J[f"{s}_shoulder"], J[f"{s}_elbow"], i + 4), i + 2)
    return joint(f"{s}_shoulder", upper + elbow, i)


i = 6
ponytail_seg = segment("ponytail", placed_box(SITES["ponytail_root"], SITES["ponytail_tip"], i + 10)
                       + site("ponytail_root", i + 10) + site("ponytail_tip", i + 10), i + 8)
J["ponytail"] = SITES["ponytail_root"]
ponytail = joint("ponytail", ponytail_seg, i + 6)
skull = segment("skull", placed_box(J["skullbase"], SITES["skull_tip"], i + 8) + site("skull_tip", i + 8), i + 6)
skullbase = joint("skullbase", skull + ponytail, i + 4)
torso = segment("l5", placed_box(J["vl5"], J["skullbase"], i + 6), i + 4)
vl5 = joint("vl5", torso + skullbase + arm("l", i + 4) + arm("r", i + 4), i + 2)
sacro = joint("sacroiliac", leg("l", i + 4) + leg("r", i + 4), i + 2)
root = joint("humanoid_root", sacro + vl5, i, " containerField='skeleton'")

doc = f"""<?xml version='1.0' encoding='UTF-8'?>
<!-- Written by tests/data/segment_transforms.py for strider's tests (MIT OR Apache-2.0, as
     the project): segment boxes placed by nested Transforms with every field set. -->
<X3D profile='Immersive' version='3.3'>
  <head><component name='H-Anim' level='1'/></head>
  <Scene>
    <HAnimHumanoid name='transforms' version='2.0'>
{root}    </HAnimHumanoid>
  </Scene>
</X3D>
"""
open("segment_transforms.x3d", "w").write(doc)
