#!/bin/sh
# Checks strider's BVH export with Blender's own BVH importer (headless).
#
#   scripts/blender_bvh_check.sh FILE.bvh EXPECTED.csv [TOLERANCE_M]
#   scripts/blender_bvh_check.sh            # writes and checks the synthetic fixtures
#
# Without arguments it runs `cargo run --example bvh_blender_fixture` (built-in LOA1
# figure and the 94-joint LOA3 reference figure) and checks both. Exits 0 with
# "skipped: blender not installed" when Blender is absent; non-zero when any joint is
# more than the tolerance (default 1 mm) from strider's forward kinematics.
set -eu
if ! command -v blender >/dev/null 2>&1; then
    echo "skipped: blender not installed"
    exit 0
fi
here=$(cd "$(dirname "$0")" && pwd)
check() {
    blender -b --factory-startup -noaudio --python-exit-code 3 \
        --python "$here/blender_bvh_check.py" -- "$@" 2>&1 |
        grep -v -e '^Blender quit' -e '^Read prefs' -e '^Warning: Falling back' || true
}
if [ "$#" -ge 2 ]; then
    out=$(check "$@")
    echo "$out"
    echo "$out" | grep -q '^OK$'
    exit $?
fi
root=$(cd "$here/.." && pwd)
dir="$root/target/bvh_check"
(cd "$root" && cargo run --quiet --example bvh_blender_fixture -- "$dir")
status=0
for stem in builtin loa3; do
    out=$(check "$dir/$stem.bvh" "$dir/$stem.csv")
    echo "$out"
    echo "$out" | grep -q '^OK$' || status=1
done
exit $status
