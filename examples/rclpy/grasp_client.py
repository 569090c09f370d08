#!/usr/bin/env python3
"""A robot's side of darling_grasp in rclpy: ask the feasibility node which
grasp to try, try it, report the outcome, repeat.

    python3 grasp_client.py [--namespace /cell_1] [--mode learn|exploit] [--trials 50]

Needs rclpy and darling_grasp_msgs (source the workspace that built them) and
a running feasibility_node in the same namespace. This script has no robot:
`toy_grasp` stands in for one (a 38 mm parallel-jaw gripper that holds an
object only when it comes down on it from above, z_up/z, and the object is
narrower than its jaws). On a robot, replace it with the real grasp.
"""

import argparse
import random
import time

import rclpy
from builtin_interfaces.msg import Time
from darling_grasp_msgs.msg import GraspOutcome
from darling_grasp_msgs.srv import GraspFeasibility

MODES = {"exploit": GraspFeasibility.Request.MODE_EXPLOIT, "learn": GraspFeasibility.Request.MODE_LEARN}


def advise(node, client, extents, mode, timeout=5.0):
    """The candidate to try for an object: (response, candidate)."""
    future = client.call_async(GraspFeasibility.Request(object_extents=list(extents), mode=mode))
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.01)
    if not future.done():
        raise TimeoutError(f"no answer from {client.srv_name} within {timeout} s")
    response = future.result()
    if response.status != GraspFeasibility.Response.STATUS_OK:
        raise ValueError(f"refused ({response.status}): {response.message}")
    return response, response.candidates[response.try_index]


def report(publisher, node, source, trial_id, candidate, extents, success):
    """Publishes the outcome of one trial."""
    now = node.get_clock().now().to_msg()
    publisher.publish(GraspOutcome(
        stamp=Time(sec=now.sec, nanosec=now.nanosec), source=source, trial_id=trial_id,
        orientation=candidate.orientation, approach=candidate.approach,
        object_extents=list(extents), success=success))


def toy_grasp(orientation, approach, extents):
    """Stands in for the robot: only z_up/z holds, and only objects under 38 mm wide."""
    return orientation == "z_up" and approach == "z" and extents[0] < 0.038


def random_object(rng):
    """Extents a_x <= a_y <= a_z in metres."""
    return sorted([rng.uniform(0.005, 0.035), rng.uniform(0.04, 0.08), rng.uniform(0.04, 0.08)])


def run(node, namespace, mode, trials, seed=1, source="rclpy_example", grasp=toy_grasp, settle=0.03):
    """Runs `trials` trials; returns the list of successes (booleans)."""
    prefix = namespace.rstrip("/")
    client = node.create_client(GraspFeasibility, f"{prefix}/grasp_feasibility")
    publisher = node.create_publisher(GraspOutcome, f"{prefix}/grasp_outcomes", 100)
    if not client.wait_for_service(timeout_sec=20.0):
        raise TimeoutError(f"{prefix}/grasp_feasibility is not available")
    deadline = time.monotonic() + 20.0
    while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    rng = random.Random(seed)
    # Trial ids are unique per source across runs: microseconds at start, plus the trial number.
    base = time.time_ns() // 1000
    results = []
    for trial in range(1, trials + 1):
        extents = random_object(rng)
        _, candidate = advise(node, client, extents, mode)
        success = grasp(candidate.orientation, candidate.approach, extents)
        report(publisher, node, source, base + trial, candidate, extents, success)
        results.append(success)
        # Give the learner a moment to learn the outcome before the next question.
        end = time.monotonic() + settle
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.005)
    node.destroy_client(client)
    node.destroy_publisher(publisher)
    return results


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--namespace", default="/")
    parser.add_argument("--mode", choices=sorted(MODES), default="learn")
    parser.add_argument("--trials", type=int, default=50)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("grasp_client")
    try:
        results = run(node, args.namespace, MODES[args.mode], args.trials)
        print(f"{args.mode}: {sum(results)} of {len(results)} grasps held; "
              f"last 10: {sum(results[-10:])} of {len(results[-10:])}")
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
