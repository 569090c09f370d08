"""Fresh clients' first calls, the node against an rclpy server, with the
node's part of each call (request to response, on the wire) beside them;
then fresh reliable publishers' `wait_for_all_acked` against the node and
against an rclpy subscriber of the same QoS, alternating, with the node's
part of each (the publisher's DATA to the node's ACKNACK). The rclpy
server's and subscriber's parts cannot be taken: Fast DDS talks to other Fast DDS
processes over shared memory, not loopback. Run through
scripts/first_call_bench.sh (network namespace, node and rclpy server
started there).

    first_calls.py CALLS [PUBLISHERS]   # CALLS fresh clients per server, alternating;
                                        # PUBLISHERS (default CALLS) fresh publishers of 4 samples each, per subscriber
"""

import os
import pathlib
import statistics
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from rtps_capture import Capture  # noqa: E402
from test_fresh_peers import acked_publisher, first_call  # noqa: E402

SLOW = 0.100


def line(name, times):
    times = sorted(times)
    slow = [f"{t * 1000:.0f}" for t in times if t >= SLOW]
    return (f"{name:<34} n={len(times):3}  median {statistics.median(times) * 1000:6.1f} ms  "
            f"max {times[-1] * 1000:6.1f} ms  >= 100 ms: {len(slow)} {' '.join(slow)}")


def main(calls, publishers):
    ours, reference = [], []
    wire = Capture().start()
    try:
        for _ in range(calls):
            ours.append(first_call("/grasp_feasibility", os.environ))
            reference.append(first_call("/bench/grasp_feasibility", os.environ))
    finally:
        wire.stop()
    print(line("first call, feasibility_node", ours))
    print(line("first call, rclpy server", reference))
    print(line("node's part, on the wire", wire.server_parts("0112")))
    acks, reference_acks = [], []
    wire = Capture().start()
    try:
        for run in range(publishers):
            acks += acked_publisher(f"acked_bench_{run}", 4, os.environ)
            reference_acks += acked_publisher(f"acked_ref_{run}", 4, os.environ, "/bench/grasp_outcomes")
    finally:
        wire.stop()
    print(line("wait_for_all_acked, feasibility_node", acks))
    print(line("wait_for_all_acked, rclpy subscriber", reference_acks))
    print(line("node's part (DATA to ACKNACK)", wire.acknowledgements("010f", "0112")))


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2] if len(sys.argv) > 2 else sys.argv[1]))
