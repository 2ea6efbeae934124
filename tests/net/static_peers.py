#!/usr/bin/env python3
"""gearbox_monitor across a network that carries no multicast: `ROS_STATIC_PEERS`.

Three hosts on one bridge (tests/net/lab.py) whose bridge drops every multicast frame, as many plant
networks do: the node on `node`, a plant publishing /shaft_speed on `plant` and a subscriber of the
predictions on `sub`, both rclpy on FastDDS. Without static peers nobody discovers anybody (the
control: no prediction within --control seconds); with `ROS_STATIC_PEERS` naming the node on each
peer and the peers on the node, the predictions flow, and also when only the node names its peers
(its own unicast announcements must reach them). Run with the node's discovery range SUBNET
and LOCALHOST (ROS 2's table: a LOCALHOST node still reaches its static peers). Prints one JSON
object; exit 1 if the control saw a prediction or a static-peer run saw none within --within s.
Needs root, iproute2, nftables and the rclpy venv of tests/interop/setup.sh.

    static_peers.py --bin target/release/gearbox_monitor --python ~/.cache/gearbox_monitor/ros-venv/bin/python
"""
import argparse
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lab import Lab, Peer, rclpy_env, stop_all, wait_until  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def run(lab, args, logdir, name, node_env, peer_env, within):
    """One run: the node and both peers with these environments; the time to the first prediction
    the subscriber received (None if none within `within` s)."""
    log = open(os.path.join(logdir, f"{name}.log"), "w")
    env = {"RUST_LOG": os.environ.get("RUST_LOG", "error"), "ROS_DOMAIN_ID": "17"}
    node = lab.spawn("node", [args.bin, "run"], env={**env, **node_env}, stderr=log)
    penv = {**env, **rclpy_env()}
    peer = [args.python, os.path.join(HERE, "peer.py"), "--dds", "rclpy"]
    t0 = time.monotonic()
    plant = Peer(lab, "plant", peer + ["--role", "plant"], {**penv, **peer_env})
    sub = Peer(lab, "sub", peer + ["--role", "sub"], {**penv, **peer_env})
    try:
        got = wait_until(lambda: len(sub.of("pred")) > 0, within)
        first = time.monotonic() - t0 if got else None
        if got:
            wait_until(lambda: len(sub.of("pred")) >= 50, 10)
        return {"first_prediction_s": None if first is None else round(first, 2),
                "predictions": len(sub.of("pred")), "sent": len(plant.of("sent"))}
    finally:
        stop_all(node, (plant, sub), log)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--python", required=True, help="the rclpy venv's python")
    ap.add_argument("--control", type=float, default=12.0, help="how long the control waits [s]")
    ap.add_argument("--within", type=float, default=30.0, help="the static peers' deadline [s]")
    args = ap.parse_args()
    logdir = tempfile.mkdtemp(prefix="gm-static-")
    result = {"logs": logdir, "runs": {}}
    ok = True
    with Lab(["node", "plant", "sub"]) as lab:
        # No multicast crosses the bridge: discovery by multicast cannot work.
        lab.nft_script("add rule bridge lab faults ip daddr 224.0.0.0/4 drop\n")
        node_ip, plant_ip, sub_ip = (lab.addr[h] for h in ("node", "plant", "sub"))
        to_node = {"ROS_STATIC_PEERS": node_ip}
        cases = [
            ("control", {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, {}, args.control, False),
            ("subnet", {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
                        "ROS_STATIC_PEERS": f"{plant_ip};{sub_ip}"}, to_node, args.within, True),
            ("localhost", {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                           "ROS_STATIC_PEERS": f"{plant_ip}; {sub_ip}"}, to_node, args.within, True),
            # Only the node names its peers: its own unicast announcements must find them.
            ("node_only", {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
                           "ROS_STATIC_PEERS": f"{plant_ip};{sub_ip}"}, {}, args.within, True),
        ]
        for name, node_env, peer_env, within, want in cases:
            r = run(lab, args, logdir, name, node_env, peer_env, within)
            r["expected"] = "predictions" if want else "none"
            r["passed"] = (r["predictions"] > 0) == want
            ok &= r["passed"]
            result["runs"][name] = r
    result["passed"] = ok
    print(json.dumps(result, indent=1))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
