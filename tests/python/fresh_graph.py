"""One round of a fresh rclpy participant meeting two new nodes.

A new rclpy participant (this process) starts, and right after it both nodes
(in the namespace of tests/python/test_type_hashes.py, with use_sim_time so
they have /clock readers too). Waits up to SECONDS for rclpy to discover every
endpoint of both nodes, attributed to its node, then stops the nodes and
prints one JSON line: whether the graph was complete, how long it took, and
what was missing.

Usage: fresh_graph.py SECONDS LOG_DIR   (environment: the suite's, see conftest.py)
"""

import json
import os
import pathlib
import sys
import time
from collections import Counter

import rclpy

from conftest import spin_until
from test_ros_user import start
from test_type_hashes import NS, expected_endpoints, our_endpoints


def main():
    seconds = float(sys.argv[1])
    log_dir = pathlib.Path(sys.argv[2])
    (log_dir / NS.strip("/")).mkdir(parents=True, exist_ok=True)
    rclpy.init()
    node = rclpy.create_node("fresh_graph_probe")
    began = time.monotonic()
    env = dict(os.environ)
    learner = start("feasibility_node", NS, env, log_dir, "persist:=false", "use_sim_time:=true")
    gripper = start("gripper_sim_node", NS, env, log_dir, "use_sim_time:=true", "rate_hz:=20.0",
                    "eval_every:=1000000", "startup_timeout_s:=600.0")
    expected = expected_endpoints()
    found = []

    def complete():
        found[:] = our_endpoints(node)
        return not expected - Counter((topic, kind) for topic, kind, _, _ in found)

    try:
        ok = spin_until(node, complete, seconds)
        took = time.monotonic() - began
        missing = expected - Counter((topic, kind) for topic, kind, _, _ in found)
    finally:
        codes = (gripper.stop(), learner.stop())
    print(json.dumps({"complete": ok, "seconds": round(took, 3), "exit_codes": codes,
                      "missing": sorted(f"{topic} {kind}" for topic, kind in missing),
                      "nodes": sorted(f"{ns} {name}" for name, ns in node.get_node_names_and_namespaces())}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
