#!/usr/bin/env bash
# Service latency (Rust node vs an rclpy server, alternating) and outcome
# ingest rate, over loopback in a private network namespace, release build.
# Usage: scripts/ros_bench.sh   (BENCH_CALLS, BENCH_OUTCOMES override the sizes)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
if [[ -z "${DARLING_ROS_BENCH_IN_NETNS:-}" ]]; then
  [[ "$(id -u)" == 0 ]] || { echo "ros_bench: must run as root (unshare -n)" >&2; exit 1; }
  scripts/ros_env.sh
  cargo build --release --bin feasibility_node
  export DARLING_ROS_BENCH_IN_NETNS=1
  exec unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && exec "$0"' "${BASH_SOURCE[0]}"
fi
export ROS_DOMAIN_ID=88 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST RMW_IMPLEMENTATION=rmw_fastrtps_cpp
target/release/feasibility_node --ros-args --log-level warn &
node=$!
trap 'kill -INT $node 2>/dev/null; wait $node 2>/dev/null' EXIT
sleep 1
if [[ -n "${BENCH_WIRE:-}" ]]; then
  # Also record kernel timestamps of the DATA packets on loopback, to split
  # each round trip into the server's part and the client's.
  .venv/bin/python tests/python/bench/wire_split.py record "$BENCH_WIRE" &
  recorder=$!
  sleep 0.5
  BENCH_OUTCOMES=0 .venv/bin/python tests/python/bench/bench_ros.py
  kill -INT $recorder; wait $recorder
  .venv/bin/python tests/python/bench/wire_split.py split "$BENCH_WIRE"
else
  .venv/bin/python tests/python/bench/bench_ros.py
fi
