#!/usr/bin/env bash
# The fleet benchmark through the node (launch_scripts/fleet_demo.sh runs):
#   jam_<r>:     4 simulated grippers (seeds S..S+3, S = 1 + 10 (r - 1)),
#                the last (gripper_3) jams after its trial 2,000; error every
#                20 trials;
#   solo_<r>:    gripper_3's stream alone on a learner of its own (the
#                baseline its recovery is compared with);
#   healthy_<r>: 4 healthy grippers with p_flip 0.05, 25,000 trials each, at
#                1,000 trials/s each (seeds 100 r..100 r + 3): every
#                departure raised is a false alarm.
# Prints one line per run (scripts/fleet_summary.py) and exits 1 if a jam
# went undetected or any false alarm was raised.
#
# Usage: scripts/fleet_bench.sh [OUT_DIR] [JAM_RUNS] [HEALTHY_RUNS]
#   defaults: out/fleet_bench, 3, 1.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(realpath -m "${1:-$repo/out/fleet_bench}")"
jam_runs="${2:-3}"
healthy_runs="${3:-1}"
demo="$repo/launch_scripts/fleet_demo.sh"
rm -rf "$out"
mkdir -p "$out"
# A run that fails (e.g. a gripper that never found the learner) is recorded
# and reported, and the others still run.
run() {
  local dir="$1"; shift
  "$demo" "$dir" "$@" >/dev/null || echo "$(basename "$dir"): fleet_demo exited $?" >>"$out/failed_runs"
}
for r in $(seq 1 "$jam_runs"); do
  s=$((1 + 10 * (r - 1)))
  DARLING_FLEET_SEED=$s run "$out/jam_$r" 4 -p eval_every:=20
  DARLING_FLEET_SEED=$((s + 3)) run "$out/solo_$r" 1 -p eval_every:=20
done
for r in $(seq 1 "$healthy_runs"); do
  DARLING_FLEET_SEED=$((100 * r)) run "$out/healthy_$r" 4 -p jam_after_trials:=0 -p p_flip:=0.05 \
    -p max_trials:=25000 -p eval_every:=5000 -p rate_hz:=1000.0
done
python3 "$repo/scripts/fleet_summary.py" "$out" 2000
