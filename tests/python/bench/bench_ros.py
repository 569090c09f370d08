"""Service round trip over loopback: rclpy client -> the Rust feasibility node,
against rclpy client -> an rclpy server of the same service, in the same run,
alternating call by call. Then: outcomes per second the node ingests, and how
many are lost.

Run through scripts/ros_bench.sh (private network namespace, release build).
"""

import os
import pathlib
import signal
import statistics
import subprocess
import sys
import time

import rclpy
from darling_grasp_msgs.msg import GraspOutcome
from darling_grasp_msgs.srv import GraspFeasibility
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

HERE = pathlib.Path(__file__).resolve().parent
CALLS = int(os.environ.get("BENCH_CALLS", "2000"))
OUTCOMES = int(os.environ.get("BENCH_OUTCOMES", "20000"))


def percentile(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def call(node, client, req):
    start = time.perf_counter()
    future = client.call_async(req)
    rclpy.spin_until_future_complete(node, future, timeout_sec=5)
    if not future.done():
        raise RuntimeError(f"{client.srv_name}: no answer within 5 s")
    return time.perf_counter() - start


def accepted(node):
    got = []
    sub = node.create_subscription(DiagnosticArray, "/diagnostics", got.append, 10)
    deadline = time.monotonic() + 5
    while not got and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_subscription(sub)
    if not got:
        raise RuntimeError("no /diagnostics")
    return next(int(kv.value) for kv in got[-1].status[0].values if kv.key == "outcomes_accepted")


def main():
    server = subprocess.Popen([sys.executable, str(HERE / "rclpy_server.py")])
    rclpy.init()
    node = rclpy.create_node("bench_client")
    try:
        rust = node.create_client(GraspFeasibility, "/grasp_feasibility")
        ref = node.create_client(GraspFeasibility, "/bench/grasp_feasibility")
        for c in (rust, ref):
            if not c.wait_for_service(timeout_sec=20):
                raise RuntimeError(f"{c.srv_name} not available")
        req = GraspFeasibility.Request(object_extents=[0.01, 0.02, 0.03])
        for _ in range(200):  # warm-up
            call(node, rust, req)
            call(node, ref, req)
        t_rust, t_ref = [], []
        for _ in range(CALLS):
            t_rust.append(call(node, rust, req))
            t_ref.append(call(node, ref, req))
        print(f"service round trip, {CALLS} alternating calls each (rclpy client, loopback):")
        rows = []
        for name, xs in (("Rust feasibility_node", t_rust), ("rclpy server", t_ref)):
            p50, p99, mx = (percentile(xs, 0.5), percentile(xs, 0.99), max(xs))
            rows.append((p50, p99, mx))
            print(f"  {name:<22} p50 {p50 * 1e6:8.0f} us  p99 {p99 * 1e6:8.0f} us  max {mx * 1e6:8.0f} us")
        print(f"  ratio Rust/rclpy       p50 {rows[0][0] / rows[1][0]:.2f}     p99 {rows[0][1] / rows[1][1]:.2f}")

        if OUTCOMES == 0:
            return
        qos = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
        pub = node.create_publisher(GraspOutcome, "/grasp_outcomes", qos)
        while pub.get_subscription_count() < 1:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(0.5)
        before = accepted(node)
        msgs = [
            GraspOutcome(source="bench", trial_id=i, orientation="z_up", approach="z",
                         object_extents=[0.005 + 0.06 * (i % 997) / 997, 0.07, 0.075], success=(i % 997) < 500)
            for i in range(OUTCOMES)
        ]
        start = time.perf_counter()
        for m in msgs:
            pub.publish(m)
        published = time.perf_counter() - start
        learned = 0
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            learned = accepted(node) - before
            if learned >= OUTCOMES:
                break
        settled = time.perf_counter() - start
        print(f"ingest: {OUTCOMES} outcomes published in {published:.2f} s ({OUTCOMES / published:.0f}/s, "
              f"the rclpy publisher's limit); learned {learned} ({OUTCOMES - learned} lost), "
              f"all in by {settled:.2f} s (/diagnostics is 1 Hz, so this bound is coarse)")
    finally:
        node.destroy_node()
        rclpy.shutdown()
        server.send_signal(signal.SIGINT)
        server.wait(timeout=10)


if __name__ == "__main__":
    main()
