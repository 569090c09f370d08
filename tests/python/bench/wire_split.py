"""Splits service round trips into the server's part and the client's part,
from kernel timestamps of the packets on loopback.

    wire_split.py record OUT.jsonl     # sniff lo until SIGINT/SIGTERM (root)
    wire_split.py split OUT.jsonl      # per server: time from request DATA to response DATA

Every RTPS message carries its sender's GUID prefix, so a request is a DATA
submessage sent by the client's participant and its response the next DATA
sent by the server's. The server's part, taken on the wire, includes its
DDS receive path, the handler and its DDS send path; what the client
measures beyond that is its own call path and the loopback hops.
"""

import json
import signal
import socket
import struct
import sys

ETH_P_ALL = 0x0003
SO_TIMESTAMPNS = 35
DATA, DATA_FRAG = 0x15, 0x16
# GUID prefixes start with the vendor id (DDS-RTPS 2.5, 9.3.1.5).
RUSTDDS, FAST_DDS = "0112", "010f"


def rtps(frame):
    """(guid prefix hex, has DATA) of an RTPS message in an Ethernet frame, or None."""
    ip = frame[14:]
    if len(ip) < 28 or ip[0] >> 4 != 4 or ip[9] != 17:
        return None
    payload = ip[(ip[0] & 0x0F) * 4 + 8 :]
    if payload[:4] != b"RTPS" or len(payload) < 20:
        return None
    prefix, pos, has_data = payload[8:20].hex(), 20, False
    while pos + 4 <= len(payload):
        kind, flags = payload[pos], payload[pos + 1]
        size = struct.unpack("<H" if flags & 1 else ">H", payload[pos + 2 : pos + 4])[0]
        has_data |= kind in (DATA, DATA_FRAG)
        if size == 0:
            break
        pos += 4 + size
    return prefix, has_data


def record(path):
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    sock.bind(("lo", 0))
    sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))
    sock.settimeout(0.2)
    with open(path, "w") as out:
        while not stop:
            try:
                frame, anc, _, addr = sock.recvmsg(65535, 64)
            except (socket.timeout, InterruptedError):
                continue
            if addr[2] != socket.PACKET_OUTGOING:
                continue
            parsed = rtps(frame)
            if parsed is None or not parsed[1]:
                continue
            sec, nsec = next(struct.unpack("qq", data[:16]) for lvl, kind, data in anc if kind == SO_TIMESTAMPNS)
            out.write(json.dumps([sec * 1_000_000_000 + nsec, parsed[0]]) + "\n")


def split(path):
    """Server time per response, in µs, by server vendor: from the client's DATA
    to the next DATA of a server. The client is the Fast DDS participant that
    sent the most DATA (it sends every request; each server answers half)."""
    events = [json.loads(line) for line in open(path)]
    counts = {}
    for _, prefix in events:
        counts[prefix] = counts.get(prefix, 0) + 1
    client_prefixes = {max((p for p in counts if p.startswith(FAST_DDS)), key=counts.get)}
    times, pending = {}, None
    for t, prefix in events:
        if prefix in client_prefixes:
            pending = t
        elif pending is not None:
            server = "rustdds" if prefix.startswith(RUSTDDS) else "fastdds"
            times.setdefault(server, []).append((t - pending) / 1000.0)
            pending = None
    return times


if __name__ == "__main__":
    if sys.argv[1] == "record":
        record(sys.argv[2])
    else:
        for server, ts in split(sys.argv[2]).items():
            ts.sort()
            print(f"{server}: {len(ts)} responses, server part p50 {ts[len(ts) // 2]:.0f} µs, "
                  f"p99 {ts[int(0.99 * len(ts))]:.0f} µs")
