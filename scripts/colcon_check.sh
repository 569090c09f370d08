#!/usr/bin/env bash
# Builds this repository as ROS users do, with colcon (from the PyPI wheels of
# scripts/ros_env.sh) in a workspace that holds it, and checks the result:
#   scripts/colcon_check.sh build WS   colcon build in WS (WS/src/darling_grasp -> this
#                                      repository), then the install tree and the
#                                      launch files (scripts/check_install.py)
#   scripts/colcon_check.sh run WS     the installed nodes, found through the ament
#                                      index as `ros2 run` finds them, run a short
#                                      demo; the gripper must load the installed URDF
#                                      (run inside a private network namespace)
# cargo shares the checkout's target/ (-DDARLING_CARGO_TARGET_DIR), so the
# release build of the test command is reused.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mode="${1:?usage: colcon_check.sh build|run WS}"
ws="${2:?usage: colcon_check.sh build|run WS}"
venv="${ROS_VENV:-$repo/.venv}"
export PATH="$venv/bin:$PATH"

case "$mode" in
  build)
    mkdir -p "$ws/src"
    ln -sfn "$repo" "$ws/src/darling_grasp"
    (
      cd "$ws"
      export AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
      export PYTHONPATH="$venv/lib/python3.11/site-packages${PYTHONPATH:+:$PYTHONPATH}"
      colcon build --event-handlers console_cohesion- --cmake-args \
        -DDARLING_CARGO_TARGET_DIR="$repo/target" -DBUILD_TESTING=OFF \
        -DPython3_EXECUTABLE="$venv/bin/python" >"$ws/colcon_build.log" 2>&1 ||
        { tail -60 "$ws/colcon_build.log" >&2; echo "colcon_check: colcon build failed" >&2; exit 1; }
    )
    grep -q "2 packages finished" "$ws/colcon_build.log" ||
      { cat "$ws/colcon_build.log" >&2; echo "colcon_check: expected darling_grasp and darling_grasp_msgs" >&2; exit 1; }
    "$venv/bin/python" "$repo/scripts/check_install.py" "$ws/install"
    ;;
  run)
    prefix="$(AMENT_PREFIX_PATH="$ws/install/darling_grasp" "$venv/bin/python" -c '
from ament_index_python.packages import get_package_prefix
print(get_package_prefix("darling_grasp"))')"
    bin="$prefix/lib/darling_grasp"
    out="$(mktemp -d)"
    # Not from the checkout: a copy of the install tree elsewhere must work too.
    ROS_DOMAIN_ID=71 "$bin/feasibility_node" --ros-args -r __ns:=/installed -p persist:=false >"$out/learner.log" 2>&1 &
    learner=$!
    status=0
    ROS_DOMAIN_ID=71 "$bin/gripper_sim_node" --ros-args -r __ns:=/installed --params-file \
      "$prefix/share/darling_grasp/config/demo.yaml" -p max_trials:=200 -p eval_every:=100 \
      -p eval_objects:=20 -p rate_hz:=1000.0 >"$out/gripper.out" 2>"$out/gripper.log" || status=$?
    kill -INT "$learner"; wait "$learner" || status=$?
    if [[ $status -ne 0 ]] || ! grep -q "^summary: trials=200 " "$out/gripper.out" ||
      ! grep -q "gripper from $prefix/share/darling_grasp/urdf/parallel_jaw_gripper.urdf" "$out/gripper.log"; then
      cat "$out"/* >&2
      echo "colcon_check: the installed nodes did not run the demo (status $status)" >&2
      exit 1
    fi
    echo "colcon_check: installed nodes from $prefix ran 200 trials with the installed URDF"
    rm -rf "$out"
    ;;
  *) echo "colcon_check: unknown mode $mode" >&2; exit 2 ;;
esac
