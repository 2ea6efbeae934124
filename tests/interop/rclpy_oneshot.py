#!/usr/bin/env python3
"""Single messages from short-lived publishers, as `ros2 topic pub --once` sends them.

Started by the Rust test `node::graph::one_shots_from_short_lived_publishers_arrive`. GM_SHOTS
times (default 12): a fresh rclpy node and publisher on GM_TOPIC (/uncertain/bearing_damping)
(reliable, transient-local, as the node reads it) waits until it has matched the node's reader,
publishes one UncertainParameter with a scale of its own, lives 0.1 s more (`--keep-alive`'s
default) and is destroyed. The node mirrors an accepted update into its parameter
`bearing_damping.scale`; a shot counts as applied if that parameter shows its scale within 5 s.
Prints one JSON line: the scales sent and those applied.
"""
import json
import os
import sys
import time

import rclpy
from rcl_interfaces.srv import GetParameters
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from gearbox_monitor_msgs.msg import UncertainParameter

NODE = os.environ.get("GM_NODE", "/gearbox_monitor")
SHOTS = int(os.environ.get("GM_SHOTS", "12"))
TOPIC = os.environ.get("GM_TOPIC", "/uncertain/bearing_damping")


def main():
    rclpy.init()
    reader = rclpy.create_node("oneshot_checker")
    get = reader.create_client(GetParameters, f"{NODE}/get_parameters")
    if not get.wait_for_service(timeout_sec=30.0):
        print("no get_parameters service", file=sys.stderr)
        sys.exit(1)

    def scale_now():
        f = get.call_async(GetParameters.Request(names=["bearing_damping.scale"]))
        rclpy.spin_until_future_complete(reader, f, timeout_sec=5.0)
        return f.result().values[0].double_value if f.result() else None

    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sent, applied = [], []
    for i in range(SHOTS):
        scale = round(1.0 + 0.01 * (i + 1), 4)
        node = rclpy.create_node(f"oneshot_{i}")
        pub = node.create_publisher(UncertainParameter, TOPIC, qos)
        t0 = time.monotonic()
        while pub.get_subscription_count() < 1 and time.monotonic() - t0 < 10.0:
            rclpy.spin_once(node, timeout_sec=0.01)
        pub.publish(UncertainParameter(scale=scale, deviation=0.1))
        t1 = time.monotonic()
        while time.monotonic() - t1 < 0.1:
            rclpy.spin_once(node, timeout_sec=0.01)
        node.destroy_publisher(pub)
        node.destroy_node()
        sent.append(scale)
        t2 = time.monotonic()
        while time.monotonic() - t2 < 5.0:
            if scale_now() == scale:
                applied.append(scale)
                break
            time.sleep(0.05)
    print(json.dumps({"sent": sent, "applied": applied}))
    reader.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
