"""Where a slow `wait_for_all_acked` waits: the node, or the publisher.

Each round starts a fresh reliable publisher of 4 samples against the node
(`wait_for_all_acked` after each publish), then a fresh one-sample
publisher against the rclpy subscriber of tests/python/bench/rclpy_server.py,
as the loop of first_calls.py does. Every sample carries a marker, so its
DATA is found on the wire among all others, and the publisher reports its
own clock at `publish` and at the return. For each sample that took 100 ms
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
from test_fresh_peers import OUTCOME_WRITER, acked_times  # noqa: E402

SLOW_NS = 100_000_000
MARKER = "ACKPROBE"  # in each sample's source field, so its DATA is found on the wire

class Timeline(rtps_capture.Capture):
    """Every RTPS message on lo: (kernel time ns, source GUID prefix, the
    marked DATA in it as (writer entity, sequence number), its ACKNACKs as
    (destination GUID prefix, writer entity, base))."""

    def __init__(self):
        super().__init__()
        self.messages = []

    def _record(self, when, payload):
        source, subs = rtps_capture.submessages(payload)
        marked, acks = [], []
        for kind, _flags, little, body, dest in subs:
            if kind == rtps_capture.DATA and len(body) >= 20 and MARKER.encode() in body:
                marked.append((body[8:12].hex(), rtps_capture.sequence_number(body[12:20], little)))
            elif kind == rtps_capture.ACKNACK and len(body) >= 16 and dest:
                acks.append((dest, body[4:8].hex(), rtps_capture.sequence_number(body[8:16], little)))
        self.messages.append((when, source, marked, acks))


def explain(messages, sn, start, end):
    """For one slow sample, in ms from `start`: its DATA, the node's ACKNACK
    covering it, the publisher's longest silence until the return, and when
    each of the publisher's bursts of sends began."""
    data, publisher = next(((t, src) for t, src, marked, _ in messages if t >= start and (OUTCOME_WRITER, sn) in marked),
                           (None, None))
    ack = next((t for t, src, _, acks in messages if data and t >= data and src.startswith("0112")
                for dest, writer, base in acks if dest == publisher and writer == OUTCOME_WRITER and base > sn), None)
    if data is None or ack is None:
        return None
    sent = sorted(t for t, src, _, _ in messages if src == publisher and start <= t <= end)
    # The publisher's silences, until the call returned.
    marks = [start] + sent + [end]
    silence = max(b - a for a, b in zip(marks, marks[1:]))
    bursts = [b for a, b in zip(marks, sent) if b - a > 2_000_000]
    return (data - start) / 1e6, (ack - start) / 1e6, silence / 1e6, [(t - start) / 1e6 for t in bursts]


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
                times = acked_times(f"{MARKER}{run}{mode}", 4, env)
                total[mode] = total.get(mode, 0) + len(times)
                for i, (start, end) in enumerate(times):
                    if end - start < SLOW_NS:
                        continue
                    slow[mode] = slow.get(mode, 0) + 1
                    parts = explain(list(wire.messages), i + 1, start, end)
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
