#!/usr/bin/env bash
# Runs one fuzz target under libFuzzer (cargo fuzz) for a number of seconds.
#   fuzz/run.sh TARGET [SECONDS]        (default 600)
# Needs cargo-fuzz (`cargo install cargo-fuzz`); on a stable toolchain RUSTC_BOOTSTRAP=1
# lets rustc accept the -Z flags cargo-fuzz passes. The corpus grows in fuzz/corpus/TARGET
# (not committed), starting from fuzz/seeds/TARGET and the replayed regression cases in
# tests/data/fuzz-regressions/TARGET; crashes land in fuzz/artifacts/TARGET; the log is
# fuzz/fuzz-TARGET.log.
set -euo pipefail
target=${1:?usage: fuzz/run.sh TARGET [SECONDS]}
seconds=${2:-600}
here=$(cd "$(dirname "$0")" && pwd)
cd "$here"
mkdir -p "corpus/$target"
seeds=("seeds/$target")
[ -d "../tests/data/fuzz-regressions/$target" ] && seeds+=("../tests/data/fuzz-regressions/$target")
# Scenes: the shipped ones too.
[ "$target" = scene ] && seeds+=("../scenes")
# -timeout: an input slower than 10 s is a finding (a hang); -rss_limit_mb: 2 GB is one.
td=()
[ -n "${CARGO_TARGET_DIR:-}" ] && td=(--target-dir "$CARGO_TARGET_DIR")
RUSTC_BOOTSTRAP=1 cargo fuzz run -O "${td[@]}" "$target" "corpus/$target" "${seeds[@]}" -- \
  -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
  -dict=dict/strider.dict -print_final_stats=1 2>&1 | tee "fuzz-$target.log"
