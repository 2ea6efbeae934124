#!/usr/bin/env python3
"""A secured node whose DDS Security handshakes went unanswered for a while: does it authenticate later?

Two hosts on one bridge (tests/net/lab.py): gearbox_monitor under DDS Security (sros2's encrypting
governance, a keystore made by `gearbox_monitor keystore`) on `node`, and --peers Cyclone DDS
participants with Cyclone's own security plugins (tests/interop/cyclone_secure_peer.py) on `peer`,
each publishing a speed of its own and reading the predictions. Everything the node sends is
dropped (one way: it still hears the peers) from before the peers start until --mute seconds
later; then the network is whole.

During the mute the node discovers each peer and, for about half of them (the side that begins a
handshake is chosen by the participants' GUIDs), sends a handshake request that is lost. The
peers' leases are longer than the mute, so nothing is forgotten and no handshake starts afresh:
only resending the request brings the two together. RustDDS 0.15.1 resent it ten times, once a
second, then never again; the peer, which had not heard of the node, waited for a request for
good, and the two never exchanged (vendor/rustdds/PATCHES.md, 14). Passes if every peer's speed
is predicted and every peer receives predictions within --recover seconds of the unmute; prints
one JSON object. Needs root, iproute2, nftables and the Cyclone venv of tests/interop/setup.sh.

    secure_handshake.py --bin target/release/gearbox_monitor --python CYCLONE_SEC_VENV/bin/python
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lab import Lab, Peer, report, stop_all, wait_until  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PEER = os.path.join(HERE, "..", "interop", "cyclone_secure_peer.py")
DOMAIN = 31


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="the gearbox_monitor binary")
    ap.add_argument("--python", required=True, help="Python with Cyclone's security-enabled binding")
    ap.add_argument("--peers", type=int, default=4, help="Cyclone peers (each a handshake)")
    ap.add_argument("--mute", type=float, default=14.0,
                    help="how long the node's frames are dropped [s]; more than RustDDS's 10 resends")
    ap.add_argument("--lease", type=float, default=40.0, help="the peers' lease, longer than --mute [s]")
    ap.add_argument("--recover", type=float, default=30.0, help="longest accepted time after the unmute [s]")
    args = ap.parse_args()

    logdir = tempfile.mkdtemp(prefix="gearbox-sechs-")
    ks = os.path.join(logdir, "keystore")
    d = str(DOMAIN)
    for cmd in (["create", ks, "--domain", d, "--protection", "encrypt"],
                ["enclave", ks, "/gearbox_monitor", "--domain", d],
                ["enclave", ks, "/peer", "--domain", d]):
        subprocess.run([args.bin, "keystore"] + cmd, check=True, capture_output=True)
    result = {"peers": args.peers, "mute_s": args.mute, "peer_lease_s": args.lease, "logs": logdir}
    with Lab(["node", "peer"]) as lab:
        env = {"RUST_LOG": os.environ.get("RUST_LOG", "error"), "ROS_DOMAIN_ID": d,
               "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_SECURITY_ENABLE": "true",
               "ROS_SECURITY_STRATEGY": "Enforce", "ROS_SECURITY_KEYSTORE": ks}
        log_path = os.path.join(logdir, "node.log")
        node_log = open(log_path, "w")
        node = lab.spawn("node", [args.bin, "run", "--ros-args", "--enclave", "/gearbox_monitor"],
                         env=env, stderr=node_log)
        peers = []
        try:
            ready = lambda: "DDS Security on" in open(log_path).read()
            if not wait_until(ready, 120):
                raise SystemExit(report(result, log_path, "the node never said it was ready"))
            lab.mute("node")
            t_mute = time.monotonic()
            speeds = [600.0 + 10.0 * i for i in range(args.peers)]
            for w in speeds:
                argv = [args.python, PEER, "--speed", str(w), "--duration", "600", "--interface",
                        "eth0", "--lease", str(args.lease), "--enclave",
                        os.path.join(ks, "enclaves", "peer")]
                peers.append(Peer(lab, "peer", argv, {"ROS_DOMAIN_ID": d}, stamp=True,
                                  stderr=subprocess.DEVNULL))
            time.sleep(max(0.0, args.mute - (time.monotonic() - t_mute)))
            lab.unmute("node")
            t_heal = time.monotonic()
            result["muted_s"] = round(t_heal - t_mute, 2)

            def served(p, w):
                """The first prediction of this peer's own speed that it received, or None."""
                mine = [e for e in p.of("pred") if e["w"] == w]
                return mine[0] if mine else None

            wait_until(lambda: all(served(p, w) for p, w in zip(peers, speeds)), args.recover)
            firsts = [served(p, w) for p, w in zip(peers, speeds)]
            result["received_while_muted"] = sum(len([e for e in p.of("pred") if e["t"] < t_heal])
                                                 for p in peers)
            result["recovery_s"] = [round(e["t"] - t_heal, 2) if e else None for e in firsts]
            result["passed"] = all(firsts)
        finally:
            stop_all(node, peers, node_log)
    return report(result, log_path)


if __name__ == "__main__":
    sys.exit(main())
