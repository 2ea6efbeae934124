#!/usr/bin/env python3
"""A delay line between two interfaces: every Ethernet frame that arrives on one leaves the other
--delay seconds later (± --jitter, uniformly; frames keep their order), both ways.

    delay.py --a IF --b IF --delay S [--jitter S]

This kernel has no netem, so tests/net/lab.py puts this on a delayed host's link inside the switch's
namespace: the host's veth end on one side, a veth pair into the bridge on the other. Raw AF_PACKET
sockets, the standard library only; UDP over IPv4 only (what DDS uses): a datagram's checksum is
cleared, since veth checksum offload leaves it unfilled. On SIGTERM it prints {"relayed": n, "dropped": n} to stderr (a
frame the far side refused, e.g. larger than its MTU, is dropped and counted).
"""
import argparse
import heapq
import json
import random
import select
import signal
import socket
import sys
import time

ETH_P_ALL = 0x0003
PACKET_OUTGOING = 4


def without_udp_checksum(frame):
    """The frame with an IPv4 UDP datagram's checksum set to 0 ("none", RFC 768). A veth hands a
    packet socket its frames before the checksum is filled in (checksum offload), and relayed as
    they are the receiver would drop them."""
    if len(frame) < 34 or frame[12:14] != b"\x08\x00" or frame[23] != 17:
        return frame
    if int.from_bytes(frame[20:22], "big") & 0x1FFF:  # a later fragment: no UDP header
        return frame
    ihl = (frame[14] & 0x0F) * 4
    at = 14 + ihl + 6
    return frame[:at] + b"\x00\x00" + frame[at + 2:]


def open_raw(ifname):
    s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    s.bind((ifname, 0))
    s.setblocking(False)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    return s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--a", required=True)
    ap.add_argument("--b", required=True)
    ap.add_argument("--delay", type=float, required=True, help="one-way delay [s]")
    ap.add_argument("--jitter", type=float, default=0.0, help="uniform jitter around it [s]")
    args = ap.parse_args()
    socks = {args.a: open_raw(args.a), args.b: open_raw(args.b)}
    other = {socks[args.a]: socks[args.b], socks[args.b]: socks[args.a]}
    queue = []  # (due, seq, out socket, frame)
    last_due = {s: 0.0 for s in other}  # per direction, so that frames keep their order
    seq = 0
    counts = {"relayed": 0, "dropped": 0}

    def stop(_signum, _frame):
        print(json.dumps(counts), file=sys.stderr, flush=True)
        sys.exit(0)

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    while True:
        timeout = max(0.0, queue[0][0] - time.monotonic()) if queue else 1.0
        ready, _, _ = select.select(list(other), [], [], timeout)
        now = time.monotonic()
        for s in ready:
            while True:
                try:
                    frame, addr = s.recvfrom(65536)
                except BlockingIOError:
                    break
                if addr[2] == PACKET_OUTGOING:  # our own sends, seen again
                    continue
                out = other[s]
                due = max(now + args.delay + random.uniform(-args.jitter, args.jitter), last_due[out])
                last_due[out] = due
                heapq.heappush(queue, (due, seq, out, without_udp_checksum(frame)))
                seq += 1
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            _, _, out, frame = heapq.heappop(queue)
            try:
                out.send(frame)
                counts["relayed"] += 1
            except OSError:
                counts["dropped"] += 1


if __name__ == "__main__":
    main()
