#!/bin/sh
# Regenerates every image in docs/img/ with exactly the command shown under it in the
# README (.ci/run checks that each README gallery command is a line of this script).
#
#   scripts/gallery.sh            # builds the release binary and uses it
#   STRIDER=path/to/strider scripts/gallery.sh
set -eu
cd "$(dirname "$0")/.."
if [ -z "${STRIDER:-}" ]; then
    cargo build --release --quiet
    STRIDER="${CARGO_TARGET_DIR:-target}/release/strider"
fi
strider() { "$STRIDER" "$@"; }

strider render -o docs/img/default.png --frames 100
strider render -o docs/img/walk.gif --cycles 1 --size 320x240
strider render scenes/three-quarter.xml -o docs/img/three-quarter.png --frames 40 --size 480x360
strider render scenes/overlays.xml -o docs/img/overlays.png --frames 50 --size 480x360
strider render scenes/top.xml -o docs/img/top.png --frames 55 --size 480x360
strider render scenes/walk_start_stop.xml -o docs/img/start_stop.png --format sheet --sheet-frames 12 --size 320x180
strider render -o docs/img/walk_after.png --format sheet --sheet-frames 8 --frames 120..154 --size 320x240
strider plot -o docs/img
