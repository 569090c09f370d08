#!/usr/bin/env bash
# Fresh rclpy clients' first calls: feasibility_node against an rclpy server
# of the same service, alternating, with the node's part of each call taken
# from the packets on the wire. Root (unshare -n).
# Then fresh reliable publishers' wait_for_all_acked, with the node's part.
# Usage: scripts/first_call_bench.sh [CALLS per server, default 90] [PUBLISHERS, default CALLS]
#        scripts/first_call_bench.sh stalls ROUNDS [udp]   # where slow acknowledgements wait
#          (tests/python/bench/ack_stalls.py)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
if [[ -z "${DARLING_FIRST_CALL_IN_NETNS:-}" ]]; then
  [[ "$(id -u)" == 0 ]] || { echo "first_call_bench: must run as root (unshare -n)" >&2; exit 1; }
  scripts/ros_env.sh
  cargo build --release --bin feasibility_node
  export DARLING_FIRST_CALL_IN_NETNS=1
  exec unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && exec "$0" "$@"' "${BASH_SOURCE[0]}" "$@"
fi
export ROS_DOMAIN_ID=87 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST RMW_IMPLEMENTATION=rmw_fastrtps_cpp
target/release/feasibility_node --ros-args --log-level warn -p persist:=false &
node=$!
.venv/bin/python tests/python/bench/rclpy_server.py &
server=$!
trap 'kill -INT $node $server 2>/dev/null; wait $node $server 2>/dev/null' EXIT
sleep 1.5
if [[ "${1:-}" == stalls ]]; then
  .venv/bin/python tests/python/bench/ack_stalls.py "${2:-60}" ${3:+"$3"}
else
  .venv/bin/python tests/python/bench/first_calls.py "${1:-90}" "${2:-${1:-90}}"
fi
