"""Kernel timestamps of service requests and their responses on loopback.

A fresh client's first call has two parts: the server's (request DATA on the
wire until response DATA on the wire) and the client's own (its call path,
and how soon its DDS threads deliver the response). Only the first is the
server's doing. A response is paired with its request exactly, from the
related sample identities in their inline QoS: a request names the client's
reply reader with an unknown sequence number, and its response names either
the request (writer GUID and sequence number, as rmw_fastrtps does) or the
reply reader and the request's sequence number (as ros2-client does).

Needs root and a private network namespace (a packet socket on lo).
"""

import socket
import struct
import threading

ETH_P_ALL = 0x0003
SO_TIMESTAMPNS = 35
DATA = 0x15
INFO_DST = 0x0E
# PID_RELATED_SAMPLE_IDENTITY: the value Fast DDS and RustDDS use, and the
# one of the DDS-RPC specification.
RELATED_SAMPLE_IDENTITY = (0x800F, 0x0083)
UNKNOWN_SN = -(1 << 32)  # SEQUENCENUMBER_UNKNOWN: {high -1, low 0}


def sequence_number(raw, little):
    high, low = struct.unpack("<iI" if little else ">iI", raw)
    return (high << 32) + low


def related_identity(body, flags, little):
    """(writer GUID hex, sequence number) named by a DATA's inline QoS, or None."""
    if not flags & 0x02:
        return None
    octets = struct.unpack("<H" if little else ">H", body[2:4])[0]
    pos = 4 + octets
    while pos + 4 <= len(body):
        pid, size = struct.unpack("<HH" if little else ">HH", body[pos : pos + 4])
        if pid == 0x0001:  # PID_SENTINEL
            return None
        if pid in RELATED_SAMPLE_IDENTITY and size >= 24:
            value = body[pos + 4 : pos + 28]
            return value[:16].hex(), sequence_number(value[16:24], little)
        pos += 4 + size
    return None


def data_submessages(payload):
    """(writer GUID hex, sequence number, related identity) of each DATA in an RTPS message."""
    prefix, pos, found = payload[8:20].hex(), 20, []
    while pos + 4 <= len(payload):
        kind, flags = payload[pos], payload[pos + 1]
        little = bool(flags & 1)
        size = struct.unpack("<H" if little else ">H", payload[pos + 2 : pos + 4])[0]
        body = payload[pos + 4 : pos + 4 + size] if size else payload[pos + 4 :]
        if kind == DATA and len(body) >= 20:
            writer = prefix + body[8:12].hex()
            found.append((writer, sequence_number(body[12:20], little), related_identity(body, flags, little)))
        if size == 0:
            break
        pos += 4 + size
    return found


class Capture:
    """Records, from start() to stop(), when each DATA first went out on lo."""

    def __init__(self):
        self.requests = {}  # (writer GUID or reply reader GUID, sn) -> first time on the wire, ns
        # request (writer GUID, sn) -> (last time its response went out, ns;
        # the response's writer). The last: a response sent again on a
        # repair counts from the copy that could deliver it.
        self.answered = {}
        self._stop = threading.Event()
        self._sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        self._sock.bind(("lo", 0))
        self._sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 24)
        self._sock.settimeout(0.1)
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self):
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        self._thread.join()
        self._sock.close()

    def _run(self):
        while not self._stop.is_set():
            try:
                frame, anc, _, addr = self._sock.recvmsg(65535, 64)
            except (socket.timeout, InterruptedError):
                continue
            if addr[2] != socket.PACKET_OUTGOING:
                continue  # each loopback packet is seen twice
            ip = frame[14:]
            if len(ip) < 28 or ip[0] >> 4 != 4 or ip[9] != 17:
                continue
            payload = ip[(ip[0] & 0x0F) * 4 + 8 :]
            if payload[:4] != b"RTPS" or len(payload) < 20:
                continue
            when = next(struct.unpack("qq", d[:16]) for _, kind, d in anc if kind == SO_TIMESTAMPNS)
            when = when[0] * 1_000_000_000 + when[1]
            for writer, sn, related in data_submessages(payload):
                if related is None:
                    continue
                if related[1] == UNKNOWN_SN:
                    self.requests.setdefault((writer, sn), when)
                    self.requests.setdefault((related[0], sn), when)
                else:
                    self.answered[related] = (when, writer)

    def server_parts(self, responder_vendor):
        """Seconds from each request on the wire to its response, for the
        responders whose GUID prefix starts with `responder_vendor` (the
        vendor id: "0112" RustDDS, "010f" Fast DDS)."""
        return [
            (answered - self.requests[request]) / 1e9
            for request, (answered, writer) in self.answered.items()
            if writer.startswith(responder_vendor) and request in self.requests
        ]
