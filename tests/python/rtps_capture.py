"""Kernel timestamps of service calls and of acknowledgements on loopback.

A fresh client's first call has two parts: the server's (request DATA on the
wire until response DATA on the wire) and the client's own (its call path,
and how soon its DDS threads deliver the response). Only the first is the
server's doing. A response is paired with its request exactly, from the
related sample identities in their inline QoS: a request names the client's
reply reader with an unknown sequence number, and its response names either
the request (writer GUID and sequence number, as rmw_fastrtps does) or the
reply reader and the request's sequence number (as ros2-client does).

An acknowledgement (`wait_for_all_acked`) has two marks on the wire: the
sample's DATA and the reader's first ACKNACK whose base passes it. The time
between them is the reader's part; the rest is the writer's.

Needs root and a private network namespace (a packet socket on lo).
"""

import socket
import struct
import threading

ETH_P_ALL = 0x0003
SO_TIMESTAMPNS = 35
ACKNACK = 0x06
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


def submessages(payload):
    """(kind, flags, little-endian, body, destination GUID prefix) of each
    submessage of an RTPS message, with the source GUID prefix."""
    source, dest, pos, found = payload[8:20].hex(), None, 20, []
    while pos + 4 <= len(payload):
        kind, flags = payload[pos], payload[pos + 1]
        little = bool(flags & 1)
        size = struct.unpack("<H" if little else ">H", payload[pos + 2 : pos + 4])[0]
        body = payload[pos + 4 : pos + 4 + size] if size else payload[pos + 4 :]
        if kind == INFO_DST and len(body) >= 12:
            dest = body[:12].hex()
        found.append((kind, flags, little, body, dest))
        if size == 0:
            break
        pos += 4 + size
    return source, found


def user_entity(entity):
    """Whether an entity id (4 bytes) is a user endpoint, not a built-in one."""
    return entity[3] & 0xC0 == 0


class Capture:
    """Records, from start() to stop(), when each DATA first went out on lo."""

    def __init__(self):
        self.requests = {}  # (writer GUID or reply reader GUID, sn) -> first time on the wire, ns
        # request (writer GUID, sn) -> (last time its response went out, ns;
        # the response's writer). The last: a response sent again on a
        # repair counts from the copy that could deliver it.
        self.answered = {}
        self.samples = {}  # user (writer GUID, sn) -> first time its DATA went out, ns
        self.acknacks = []  # (time, reader GUID prefix, writer GUID, base: all below acknowledged)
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
            self._record(when, payload)

    def _record(self, when, payload):
        source, subs = submessages(payload)
        for kind, flags, little, body, dest in subs:
            if kind == DATA and len(body) >= 20:
                writer, sn = source + body[8:12].hex(), sequence_number(body[12:20], little)
                related = related_identity(body, flags, little)
                if user_entity(body[8:12]):
                    self.samples.setdefault((writer, sn), when)
                if related is None:
                    continue
                if related[1] == UNKNOWN_SN:
                    self.requests.setdefault((writer, sn), when)
                    self.requests.setdefault((related[0], sn), when)
                else:
                    self.answered[related] = (when, writer)
            elif kind == ACKNACK and len(body) >= 20 and dest and user_entity(body[4:8]):
                self.acknacks.append((when, source, dest + body[4:8].hex(), sequence_number(body[8:16], little)))

    def server_parts(self, responder_vendor):
        """Seconds from each request on the wire to its response, for the
        responders whose GUID prefix starts with `responder_vendor` (the
        vendor id: "0112" RustDDS, "010f" Fast DDS)."""
        return [
            (answered - self.requests[request]) / 1e9
            for request, (answered, writer) in self.answered.items()
            if writer.startswith(responder_vendor) and request in self.requests
        ]

    def acknowledgements(self, writer_vendor, reader_vendor):
        """Seconds from each user sample's DATA, written by a `writer_vendor`
        participant, to the first ACKNACK of a `reader_vendor` participant
        that passes it, in the order the samples went out. The reader's whole
        part: a RustDDS reader acknowledges DATA on its own, without waiting
        for a HEARTBEAT (VENDORED.md)."""
        by_writer = {}  # writer GUID -> [(time, base)] of the reader vendor's ACKNACKs, in capture order
        for t, reader, writer, base in self.acknacks:
            if reader.startswith(reader_vendor):
                by_writer.setdefault(writer, []).append((t, base))
        parts = []
        for (writer, sn), sent in sorted(self.samples.items(), key=lambda kv: kv[1]):
            if not writer.startswith(writer_vendor):
                continue
            acked = next((t for t, base in by_writer.get(writer, ()) if base > sn and t >= sent), None)
            if acked is not None:
                parts.append((acked - sent) / 1e9)
        return parts

    def samples_between(self, writer_entity, sn, start, end):
        """(writer GUID, time) of each DATA of sample `sn` by a writer with
        entity id `writer_entity` (hex) first sent between `start` and `end`
        (wall-clock ns). Safe while capturing: it reads a copy."""
        return [(writer, t) for (writer, n), t in list(self.samples.items())
                if n == sn and writer.endswith(writer_entity) and start <= t <= end]

    def first_acknack(self, writer, sn, after, reader_vendor):
        """Time of the first ACKNACK from a `reader_vendor` participant to
        `writer` (GUID) at or after `after` that passes sample `sn`; None if
        none was seen."""
        acked = [when for when, reader, w, base in list(self.acknacks)
                 if w == writer and reader.startswith(reader_vendor) and base > sn and when >= after]
        return min(acked, default=None)

    def acknowledgement_between(self, writer_entity, sn, start, end, reader_vendor):
        """Seconds from the DATA of sample `sn` of a writer with entity id
        `writer_entity` (hex), sent between `start` and `end` (wall-clock ns),
        to the first ACKNACK of a `reader_vendor` participant that passes it;
        None if no such DATA or ACKNACK was seen."""
        for writer, t in self.samples_between(writer_entity, sn, start, end):
            acked = self.first_acknack(writer, sn, t, reader_vendor)
            if acked is not None:
                return (acked - t) / 1e9
        return None
