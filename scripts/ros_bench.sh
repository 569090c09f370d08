#!/usr/bin/env bash
# Service latency (Rust node vs an rclpy server, alternating) and outcome
# ingest rate, over loopback in a private network namespace, release build.
# Usage: scripts/ros_bench.sh   (BENCH_CALLS, BENCH_OUTCOMES override the sizes)
#        scripts/ros_bench.sh jam [RUNS, default 3]
#   The live cost of a jam: gripper_sim_node (1200 trials at 1000/s, the
#   finger jams after 500, error on 100 objects every 100 trials) against the
#   node with each variant, alternating; prints the error before the jam, its
#   peak 100-200 trials after, the error at the end, and improved / paper.
#        scripts/ros_bench.sh ingest [RATE, default 5000] [SECONDS, default 20]
#   The node's CPU while it ingests outcomes: gripper_sim_node publishes
#   RATE trials/s (no evaluation calls) to the node with its defaults
#   (improved variant, durable state); prints the node's user+system CPU
#   over SECONDS after a 5 s warm-up, as a share of one core, and the
#   outcomes it journaled (from `darling verify`).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
if [[ -z "${DARLING_ROS_BENCH_IN_NETNS:-}" ]]; then
  [[ "$(id -u)" == 0 ]] || { echo "ros_bench: must run as root (unshare -n)" >&2; exit 1; }
  [[ "${1:-}" == jam || "${1:-}" == ingest ]] || scripts/ros_env.sh  # these need no rclpy
  cargo build --release --bin feasibility_node --bin gripper_sim_node --bin darling
  export DARLING_ROS_BENCH_IN_NETNS=1
  exec unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && exec "$0" "$@"' "${BASH_SOURCE[0]}" "$@"
fi
if [[ "${1:-}" == ingest ]]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=87
  rate=${2:-5000} secs=${3:-20}
  dir="$(mktemp -d)"
  XDG_DATA_HOME="$dir" target/release/feasibility_node --ros-args --log-level warn &
  node=$!
  s0=$(date +%s.%N)
  target/release/gripper_sim_node --ros-args --log-level warn -p "rate_hz:=$rate.0" \
    -p "max_trials:=$((rate * (secs + 10)))" -p eval_every:=1000000000000 -p "plot_dir:=$dir/plots" \
    >"$dir/sim.out" &
  sim=$!
  ticks() { awk '{print $14 + $15}' "/proc/$node/stat"; }
  sleep 5
  c0=$(ticks) t0=$(date +%s.%N)
  sleep "$secs"
  c1=$(ticks) t1=$(date +%s.%N)
  kill -INT $sim 2>/dev/null || true; wait $sim || true
  s1=$(date +%s.%N)
  sent=$(sed -n 's/^summary: trials=\([0-9]*\).*/\1/p' "$dir/sim.out")
  awk -v n="$sent" -v s0="$s0" -v s1="$s1" \
    'BEGIN{printf "gripper_sim sent %d trials in %.1f s (%.0f/s, start-up included)\n", n, s1 - s0, n / (s1 - s0)}'
  sleep 2
  kill -INT $node; wait $node
  hz=$(getconf CLK_TCK)
  awk -v c="$((c1 - c0))" -v hz="$hz" -v t0="$t0" -v t1="$t1" -v r="$rate" \
    'BEGIN{printf "ingest at %d outcomes/s: node CPU %.1f %% of one core over %.1f s\n", r, 100 * c / hz / (t1 - t0), t1 - t0}'
  target/release/darling verify --state-dir "$dir/darling_grasp/feasibility_node"
  rm -rf "$dir"
  exit 0
fi
if [[ "${1:-}" == jam ]]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  # One run: prints "before peak end" of the error curve.
  jam_run() {
    local variant=$1 domain=$2 dir
    dir="$(mktemp -d)"
    ROS_DOMAIN_ID=$domain XDG_DATA_HOME="$dir" target/release/feasibility_node \
      --ros-args --log-level warn -p persist:=false -p "variant:=$variant" &
    local node=$!
    ROS_DOMAIN_ID=$domain target/release/gripper_sim_node --ros-args --log-level warn \
      -p max_trials:=1200 -p jam_after_trials:=500 -p rate_hz:=1000.0 -p eval_every:=100 \
      -p eval_objects:=100 -p 'combinations:=[z_up/z]' -p "plot_dir:=$dir" >/dev/null
    kill -INT $node; wait $node
    awk -F, '$1==500{b=$2} $1==600||$1==700{if($2>p)p=$2} $1==1200{e=$2} END{print b, p, e}' "$dir/error_curve.csv"
    rm -rf "$dir"
  }
  printf '%-4s %-9s %8s %8s %8s\n' run variant before peak end
  for run in $(seq "${2:-3}"); do
    read -r pb pp pe < <(jam_run paper 89)
    read -r ib ip ie < <(jam_run improved 89)
    printf '%-4s %-9s %8s %8s %8s\n' "$run" paper "$pb" "$pp" "$pe" "$run" improved "$ib" "$ip" "$ie"
    awk -v p="$pp" -v i="$ip" 'BEGIN{printf "     peak improved / paper: %.2f\n", (p > 0 ? i / p : 0)}'
  done
  exit 0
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
