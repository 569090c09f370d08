"""Counts the DDS packets a process sends on a LAN-like interface.

Run as root inside a fresh network namespace (`unshare -n`): it brings up
loopback and a LAN-like interface `lan0` (one end of a veth pair) with an address and a default route,
as a host on a LAN would have, then starts the command given after `--`,
sniffs both interfaces with packet sockets for the given seconds, stops the
command with SIGINT and prints one JSON line: UDP packets and destination
ports seen per interface.

Usage: probe_discovery.py SECONDS -- COMMAND...
"""

import json
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

ETH_P_ALL = 0x0003


def sh(*args):
    subprocess.run(args, check=True)


def setup_interfaces():
    sh("ip", "link", "set", "lo", "up")
    sh("ip", "link", "set", "lo", "multicast", "on")
    # A veth pair: lan0 is the host's LAN port, lan1 the (silent) wire end.
    sh("ip", "link", "add", "lan0", "type", "veth", "peer", "name", "lan1")
    sh("ip", "link", "set", "lan1", "up")
    sh("ip", "addr", "add", "10.77.0.1/24", "dev", "lan0")
    sh("ip", "link", "set", "lan0", "up")
    sh("ip", "link", "set", "lan0", "multicast", "on")
    sh("ip", "route", "add", "default", "dev", "lan0")


def udp_dst_port(frame, ethernet):
    ip = frame[14:] if ethernet else frame
    if len(ip) < 28 or ip[0] >> 4 != 4 or ip[9] != 17:
        return None
    ihl = (ip[0] & 0x0F) * 4
    return struct.unpack("!H", ip[ihl + 2 : ihl + 4])[0]


def sniff(interface, stop, counts):
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    sock.bind((interface, 0))
    sock.settimeout(0.1)
    while not stop.is_set():
        try:
            frame, addr = sock.recvfrom(65535)
        except socket.timeout:
            continue
        # Loopback frames carry a zeroed Ethernet header too (ARPHRD_LOOPBACK).
        port = udp_dst_port(frame, ethernet=True)
        if port is None:
            continue
        # On lo every packet is seen twice (outgoing and incoming): count outgoing only.
        if interface == "lo" and addr[2] != socket.PACKET_OUTGOING:
            continue
        counts[port] = counts.get(port, 0) + 1


def main():
    seconds = float(sys.argv[1])
    assert sys.argv[2] == "--", __doc__
    command = sys.argv[3:]
    setup_interfaces()
    stop = threading.Event()
    counts = {"lo": {}, "lan0": {}}
    threads = [threading.Thread(target=sniff, args=(i, stop, counts[i])) for i in counts]
    for t in threads:
        t.start()
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(seconds)
    alive = proc.poll() is None
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    stop.set()
    for t in threads:
        t.join()
    print(json.dumps({"alive": alive, "stderr": err[-2000:],
                      "packets": {i: sum(c.values()) for i, c in counts.items()},
                      "ports": {i: sorted(c) for i, c in counts.items()}}))


if __name__ == "__main__":
    if os.geteuid() != 0:
        sys.exit("probe_discovery.py needs root (packet sockets, ip link)")
    main()
