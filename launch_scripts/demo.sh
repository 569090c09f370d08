#!/usr/bin/env bash
# The jammed-finger demo over ROS 2: builds both nodes, starts the feasibility
# node and the simulated gripper with config/demo.yaml, and ends by itself
# (or on Ctrl-C) with a summary: trials, final error, where the plots are.
#
# Usage: launch_scripts/demo.sh [OUT_DIR] [extra --ros-args for the gripper...]
#   OUT_DIR defaults to out/ros_demo. The error curve (CSV + PNG) goes there.
# Environment: ROS_DOMAIN_ID (default 42). As root the nodes run in a private
# network namespace (loopback only), so the demo never talks to other
# machines or runs; otherwise ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST keeps
# discovery on this host.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(realpath -m "${1:-$repo/out/ros_demo}")"
shift $(( $# > 0 ? 1 : 0 ))
params="$repo/config/demo.yaml"

if [[ -z "${DARLING_DEMO_IN_NETNS:-}" && "$(id -u)" == 0 ]] && command -v unshare >/dev/null; then
  echo "demo: building (release)..." >&2
  (cd "$repo" && cargo build --release --quiet --bin feasibility_node --bin gripper_sim_node)
  export DARLING_DEMO_IN_NETNS=1 DARLING_DEMO_BUILT=1
  exec unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && exec "$0" "$@"' \
    "${BASH_SOURCE[0]}" "$out" "$@"
fi
if [[ -z "${DARLING_DEMO_BUILT:-}" ]]; then
  echo "demo: building (release)..." >&2
  (cd "$repo" && cargo build --release --quiet --bin feasibility_node --bin gripper_sim_node)
fi

export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
bin="$repo/target/release"
mkdir -p "$out"

# A fresh state directory per demo run: the demo starts from an empty map.
rm -rf "$out/state"
"$bin/feasibility_node" --ros-args --params-file "$params" -p "state_dir:=$out/state" >"$out/feasibility_node.log" 2>&1 &
learner=$!
stop() {
  kill -INT "$learner" 2>/dev/null || true
  wait "$learner" 2>/dev/null || true
}
trap 'echo "demo: interrupted" >&2; kill -INT "${gripper:-0}" 2>/dev/null || true; wait "${gripper:-0}" 2>/dev/null || true; stop; exit 130' INT TERM

echo "demo: feasibility_node (pid $learner) and gripper_sim on ROS_DOMAIN_ID=$ROS_DOMAIN_ID; logs in $out" >&2
"$bin/gripper_sim_node" --ros-args --params-file "$params" -p "plot_dir:=$out" "$@" \
  2> >(tee "$out/gripper_sim.log" | grep --line-buffered -E "error|jammed|done" >&2) >"$out/summary.txt" &
gripper=$!
status=0
wait "$gripper" || status=$?
stop
sleep 0.2
echo
if [[ $status -ne 0 ]]; then
  echo "demo: gripper_sim failed (exit $status); see $out/gripper_sim.log and $out/feasibility_node.log" >&2
  exit "$status"
fi
summary="$(grep '^summary:' "$out/summary.txt" || true)"
trials="$(sed -n 's/^summary: trials=\([^ ]*\).*/\1/p' <<<"$summary")"
final="$(sed -n 's/.*final_error=\([^ ]*\).*/\1/p' <<<"$summary")"
echo "demo finished: $trials trials, final error $final (fraction of query objects mispredicted)"
echo "  error curve: $out/error_curve.png ($out/error_curve.csv)"
echo "  logs:        $out/feasibility_node.log, $out/gripper_sim.log"
