#!/usr/bin/env bash
# The fleet demo over ROS 2 without a ROS installation: what
# `ros2 launch darling_grasp demo.launch.py grippers:=N` starts. One
# feasibility node in /cell_1 and N simulated grippers, gripper i in
# /cell_1/gripper_<i> with source gripper_<i> and seed 1 + i, all with
# config/demo.yaml; only the last jams (after its jam_after_trials, 2000).
# Ends when every gripper has done its max_trials, with each one's summary
# and the learner's fleet log lines (departures raised and cleared).
#
# Usage: launch_scripts/fleet_demo.sh [OUT_DIR] [N] [-p NAME:=VALUE ...]
#   OUT_DIR defaults to out/fleet_demo, N to 4 (1: a lone gripper, the
#   baseline a fleet is measured against). Each gripper's error curve goes to
#   OUT_DIR/gripper_<i>. Parameters after N go to every gripper, after its
#   own (e.g. -p jam_after_trials:=0 -p p_flip:=0.05 for a healthy, noisy
#   fleet); scripts/fleet_bench.sh measures the fleet this way.
# Environment: ROS_DOMAIN_ID (default 43); DARLING_FLEET_SEED (default 1:
# gripper i gets seed DARLING_FLEET_SEED + i); DARLING_DEMO_PROFILE release
# (default) or debug. As root the nodes run in a private network namespace
# (loopback only); otherwise ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST keeps
# discovery on this host.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(realpath -m "${1:-$repo/out/fleet_demo}")"
count="${2:-4}"
seed="${DARLING_FLEET_SEED:-1}"
extra=("${@:3}")
params="$repo/config/demo.yaml"
profile="${DARLING_DEMO_PROFILE:-release}"
if ! [[ "$seed" =~ ^[0-9]+$ ]]; then
  echo "fleet_demo: DARLING_FLEET_SEED must be a whole number, got '$seed'" >&2
  exit 2
fi
if ! [[ "$count" =~ ^[0-9]+$ ]] || (( count < 1 || count > 64 )); then
  echo "fleet_demo: N must be a whole number from 1 to 64, got '$count'" >&2
  exit 2
fi
build() {
  echo "fleet_demo: building ($profile)..." >&2
  local flag=()
  [[ "$profile" == release ]] && flag=(--release)
  (cd "$repo" && cargo build "${flag[@]}" --quiet --bin feasibility_node --bin gripper_sim_node)
}

if [[ -z "${DARLING_DEMO_IN_NETNS:-}" && "$(id -u)" == 0 ]] && command -v unshare >/dev/null; then
  build
  export DARLING_DEMO_IN_NETNS=1 DARLING_DEMO_BUILT=1
  exec unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && exec "$0" "$@"' \
    "${BASH_SOURCE[0]}" "$out" "$count" "${extra[@]}"
fi
[[ -n "${DARLING_DEMO_BUILT:-}" ]] || build

export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-43}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
bin="$repo/target/$profile"
mkdir -p "$out"
rm -rf "$out/state"
"$bin/feasibility_node" --ros-args -r __ns:=/cell_1 --params-file "$params" -p "state_dir:=$out/state" \
  >"$out/feasibility_node.log" 2>&1 &
learner=$!
grippers=()
stop() {
  for g in "${grippers[@]}"; do kill -INT "$g" 2>/dev/null || true; done
  for g in "${grippers[@]}"; do wait "$g" 2>/dev/null || true; done
  kill -INT "$learner" 2>/dev/null || true
  wait "$learner" 2>/dev/null || true
}
trap 'echo "fleet_demo: interrupted" >&2; stop; exit 130' INT TERM

last=$((count - 1))
echo "fleet_demo: feasibility_node and $count grippers on ROS_DOMAIN_ID=$ROS_DOMAIN_ID; logs in $out" >&2
for i in $(seq 0 "$last"); do
  mkdir -p "$out/gripper_$i"
  own=(-p "source:=gripper_$i" -p "seed:=$((seed + i))" -p "plot_dir:=$out/gripper_$i"
       -p outcome_topic:=/cell_1/grasp_outcomes -p feasibility_service:=/cell_1/grasp_feasibility
       # N grippers discover the learner at once: as in the launch file.
       -p startup_timeout_s:=120.0)
  [[ $i -ne $last ]] && own+=(-p jam_after_trials:=0)
  "$bin/gripper_sim_node" --ros-args -r "__ns:=/cell_1/gripper_$i" --params-file "$params" "${own[@]}" "${extra[@]}" \
    >"$out/gripper_$i/summary.txt" 2>"$out/gripper_$i/gripper_sim.log" &
  grippers+=($!)
done
status=0
for g in "${grippers[@]}"; do wait "$g" || status=$?; done
kill -INT "$learner" 2>/dev/null || true
wait "$learner" 2>/dev/null || true
echo
for i in $(seq 0 "$last"); do
  echo "gripper_$i: $(grep '^summary:' "$out/gripper_$i/summary.txt" || echo 'no summary')"
done
echo "fleet (from $out/feasibility_node.log):"
grep -E "departed from the fleet|agrees with the fleet again" "$out/feasibility_node.log" | sed 's/^/  /' || echo "  no departure"
if [[ $status -ne 0 ]]; then
  echo "fleet_demo: a gripper failed (exit $status); see $out/gripper_*/gripper_sim.log" >&2
  exit "$status"
fi
