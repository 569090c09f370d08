"""Where a slow `wait_for_all_acked` waits: the node, or the publisher.

Each round starts a fresh reliable publisher of 4 samples against the node
(`wait_for_all_acked` after each publish), then a fresh one-sample
publisher against the rclpy subscriber of tests/python/bench/rclpy_server.py,
as the loop of first_calls.py does. The publisher reports its own clock at
`publish` and at the return, and each sample's DATA is found on the wire by
its writer, sequence number and time, as test_fresh_peers.py finds it. For each sample that took 100 ms
or more it prints when the node's ACKNACK covering it went out, when the
call returned, and the longest time in between that the publisher's
participant sent nothing at all. Run through
`scripts/first_call_bench.sh stalls ROUNDS [udp]` (network namespace, node and
rclpy server started there); `udp` gives every other measured publisher
`FASTDDS_BUILTIN_TRANSPORTS=UDPv4` (no Fast DDS shared memory), alternating.
"""

import os
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
import rtps_capture  # noqa: E402
from test_fresh_peers import OUTCOME_WRITER, RUSTDDS, acked_times  # noqa: E402

SLOW_NS = 100_000_000

class Timeline(rtps_capture.Capture):
    """A capture that also keeps when each participant sent anything at all:
    (kernel time ns, source GUID prefix) per RTPS message."""

    def __init__(self):
        super().__init__()
        self.sends = []

    def _record(self, when, payload):
        super()._record(when, payload)
        self.sends.append((when, payload[8:20].hex()))


def explain(wire, sn, start, end):
    """For one slow sample, in ms from `start`: its DATA, the node's ACKNACK
    covering it, the publisher's longest silence until the return, and when
    each of the publisher's bursts of sends began; None if not on the wire."""
    for writer, data in wire.samples_between(OUTCOME_WRITER, sn, start, end):
        ack = wire.first_acknack(writer, sn, data, RUSTDDS)
        if ack is None:
            continue
        publisher = writer[:24]  # its participant's GUID prefix
        sent = sorted(t for t, src in list(wire.sends) if src == publisher and start <= t <= end)
        # The publisher's silences, until the call returned.
        marks = [start] + sent + [end]
        silence = max(b - a for a, b in zip(marks, marks[1:]))
        bursts = [b for a, b in zip(marks, sent) if b - a > 2_000_000]
        return (data - start) / 1e6, (ack - start) / 1e6, silence / 1e6, [(t - start) / 1e6 for t in bursts]
    return None


def main(rounds, alternate_udp):
    wire = Timeline().start()
    slow, total = {}, {}
    try:
        for run in range(rounds):
            modes = ["default", "udp"] if alternate_udp else ["default"]
            for mode in modes:
                env = dict(os.environ)
                if mode == "udp":
                    env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
                times = acked_times(f"stall_{run}_{mode}", 4, env)
                total[mode] = total.get(mode, 0) + len(times)
                for i, (start, end) in enumerate(times):
                    if end - start < SLOW_NS:
                        continue
                    slow[mode] = slow.get(mode, 0) + 1
                    parts = explain(wire, i + 1, start, end)
                    shown = "not found on the wire" if parts is None else (
                        "DATA at {:.1f} ms, node's ACKNACK at {:.1f} ms, returned at {:.1f} ms; "
                        "the publisher's longest silence {:.1f} ms; its bursts of sends began at {} ms".format(
                            *parts[:2], (end - start) / 1e6, parts[2], " ".join(f"{t:.0f}" for t in parts[3])))
                    print(f"round {run} {mode} sample {i}: {shown}", flush=True)
                acked_times(f"ref{run}", 1, os.environ, "/bench/grasp_outcomes")
    finally:
        wire.stop()
    for mode, n in total.items():
        print(f"{mode}: {slow.get(mode, 0)} of {n} samples took >= 100 ms")


if __name__ == "__main__":
    main(int(sys.argv[1]), len(sys.argv) > 2 and sys.argv[2] == "udp")
