"""Imports a BVH with Blender's own importer and compares every pose bone's head with
expected joint positions.

Run headless (see blender_bvh_check.sh):

    blender -b --factory-startup --python-exit-code 1 \
        --python scripts/blender_bvh_check.py -- FILE.bvh EXPECTED.csv [TOLERANCE_M]

EXPECTED.csv has the columns frame,time,joint,x,y,z: metres in the H-Anim humanoid
frame (+Y up, +Z forward, +X the figure's left), frame 0 = the BVH's first frame.
The BVH is imported with axis_forward='-Z', axis_up='Y', so Blender's world is
(x, -z, y) of the BVH's Y-up coordinates; a Blender bone's head sits at its joint's
centre. Prints the largest error per joint and overall; exits 1 when the overall
error exceeds the tolerance (default 0.001 m = 1 mm), 2 on a missing joint or frame.
"""

import builtins
import csv
import sys
from collections import defaultdict

import bpy
from mathutils import Vector


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) < 2:
        print("usage: blender -b --python blender_bvh_check.py -- FILE.bvh EXPECTED.csv [TOL_M]")
        sys.exit(2)
    bvh_path, csv_path = argv[0], argv[1]
    tol = float(argv[2]) if len(argv) > 2 else 0.001

    # Start from an empty scene.
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)

    # Blender 3.4's importer opens the file with mode 'rU', which Python 3.11 rejects:
    # shadow `open` in its module with one that drops the 'U'.
    import io_anim_bvh.import_bvh as import_bvh

    def open_without_u(file, mode="r", *args, **kwargs):
        return builtins.open(file, mode.replace("U", ""), *args, **kwargs)

    import_bvh.open = open_without_u

    frame_start = 1
    result = bpy.ops.import_anim.bvh(
        filepath=bvh_path,
        target="ARMATURE",
        global_scale=1.0,
        frame_start=frame_start,
        use_fps_scale=False,
        update_scene_fps=True,
        update_scene_duration=True,
        use_cyclic=False,
        rotate_mode="NATIVE",
        axis_forward="-Z",
        axis_up="Y",
    )
    if "FINISHED" not in result:
        print(f"import failed: {result}")
        sys.exit(2)
    arms = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    if len(arms) != 1:
        print(f"expected one armature after import, found {len(arms)}")
        sys.exit(2)
    arm = arms[0]

    expected = defaultdict(dict)
    with open(csv_path, newline="") as f:
        for row in csv.DictReader(f):
            x, y, z = float(row["x"]), float(row["y"]), float(row["z"])
            # H-Anim / BVH Y-up (x, y, z) -> Blender Z-up (x, -z, y).
            expected[int(row["frame"])][row["joint"]] = Vector((x, -z, y))

    scene = bpy.context.scene
    worst = defaultdict(float)
    missing = set()
    for frame in sorted(expected):
        scene.frame_set(frame_start + frame)
        for joint, want in expected[frame].items():
            pb = arm.pose.bones.get(joint)
            if pb is None:
                missing.add(joint)
                continue
            got = arm.matrix_world @ pb.head
            worst[joint] = max(worst[joint], (got - want).length)

    print(f"blender {bpy.app.version_string}: {bvh_path}: {len(expected)} frames, "
          f"{len(worst)} joints compared")
    for joint in sorted(worst, key=lambda j: -worst[j]):
        print(f"  {joint:24s} max error {worst[joint] * 1000:.6f} mm")
    overall = max(worst.values()) if worst else float("inf")
    print(f"overall max error {overall * 1000:.6f} mm (tolerance {tol * 1000:.3f} mm)")
    if missing:
        print(f"joints in the CSV but not in the armature: {sorted(missing)}")
        sys.exit(2)
    if overall > tol:
        print("FAIL")
        sys.exit(1)
    print("OK")


main()
