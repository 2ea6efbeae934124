#!/usr/bin/env python3
"""rclpy (FastDDS, PyPI ros-jazzy-* wheels) receives gearbox_monitor_msgs/Prediction.

Needs the Python classes of our interface package, built without colcon by
tests/interop/build_msgs.sh (its env file puts them on PYTHONPATH / LD_LIBRARY_PATH).
Publishes shaft_speed GM_SPEED [rad/s] until a Prediction for exactly that speed arrives, then
prints it as one JSON line on stdout (the Rust test compares it with the library's band).
Environment: GM_NODE (default /gearbox_monitor), GM_SPEED (default 620.0).
"""
import json
import os
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64
from gearbox_monitor_msgs.msg import Prediction

NODE = os.environ.get("GM_NODE", "/gearbox_monitor")
SPEED = float(os.environ.get("GM_SPEED", "620.0"))


def main():
    rclpy.init()
    node = rclpy.create_node("rclpy_prediction_peer")
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(Float64, "/shaft_speed", reliable)
    got = {}

    def on_prediction(msg):
        if msg.shaft_speed == SPEED:
            got["p"] = msg

    node.create_subscription(Prediction, f"{NODE}/prediction", on_prediction, reliable)
    t0 = time.monotonic()
    while "p" not in got and time.monotonic() - t0 < 30.0:
        pub.publish(Float64(data=SPEED))
        rclpy.spin_once(node, timeout_sec=0.02)
    if "p" not in got:
        print("rclpy: no Prediction within 30 s", file=sys.stderr)
        sys.exit(1)
    p = got["p"]
    fields = ["shaft_speed", "monitored_node", "direction", "mean", "std", "lower", "upper",
              "alarm_threshold", "bounds_kind", "in_range", "surrogate_id"]
    out = {f: getattr(p, f) for f in fields}
    out["stamp_sec"] = p.header.stamp.sec
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
