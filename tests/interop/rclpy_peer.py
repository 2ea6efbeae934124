#!/usr/bin/env python3
"""A real ROS 2 peer (rclpy on FastDDS, from the PyPI ros-jazzy-* wheels) talking to gearbox_monitor.

Started by the Rust test `node::rclpy_interop` while the node runs in the Rust test process.
It publishes shaft_speed (std_msgs/Float64), reads /diagnostics (diagnostic_msgs/DiagnosticArray)
and checks that the node saw the speed it sent, then sets parameters through the node's
parameter services (rcl_interfaces/srv/SetParameters): a valid one must be accepted and lead to a
new surrogate id, an invalid one must be refused with a reason. Exit 0 on success.

Environment: GM_NODE (the node's FQN, default /gearbox_monitor), GM_SPEED (rad/s, default 600).
"""
import os
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

NODE = os.environ.get("GM_NODE", "/gearbox_monitor")
SPEED = float(os.environ.get("GM_SPEED", "600.0"))


def values(arr, suffix):
    for s in arr.status:
        if s.name.endswith(suffix):
            return {kv.key: kv.value for kv in s.values}
    return None


def main():
    rclpy.init()
    node = rclpy.create_node("rclpy_peer")
    pub = node.create_publisher(Float64, "/shaft_speed", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    latest = {}

    def on_diag(msg):
        if any(s.name.startswith(NODE + ":") for s in msg.status):
            latest["d"] = msg

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)

    def spin_until(pred, timeout, feed=True):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if feed:
                pub.publish(Float64(data=SPEED))
            rclpy.spin_once(node, timeout_sec=0.02)
            if pred():
                return True
        return False

    def inputs():
        d = latest.get("d")
        return values(d, "inputs") if d else None

    def surrogate():
        d = latest.get("d")
        return values(d, "surrogate") if d else None

    ok = spin_until(lambda: inputs() is not None and inputs().get("shaft_speed [rad/s]") == str(SPEED)
                    and int(inputs()["predictions"]) > 0, 20.0)
    assert ok, f"node never reported our speed; last diagnostics: {latest.get('d')}"
    print(f"rclpy: node reports shaft_speed {SPEED} and {inputs()['predictions']} predictions")
    assert surrogate()["surrogate_id"] == "1", surrogate()

    setp = node.create_client(SetParameters, f"{NODE}/set_parameters")
    getp = node.create_client(GetParameters, f"{NODE}/get_parameters")
    assert setp.wait_for_service(timeout_sec=20.0), "set_parameters service not found"
    assert getp.wait_for_service(timeout_sec=20.0), "get_parameters service not found"

    def call(client, req):
        fut = client.call_async(req)
        t0 = time.monotonic()
        while not fut.done() and time.monotonic() - t0 < 10.0:
            rclpy.spin_once(node, timeout_sec=0.05)
        assert fut.done(), "service call timed out"
        return fut.result()

    def dbl(name, v):
        return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v))

    # Invalid: ξ ≥ 1 must be refused with a reason naming it.
    r = call(setp, SetParameters.Request(parameters=[dbl("bearing_damping.deviation", 1.0)]))
    assert not r.results[0].successful, r
    assert "bearing_damping.deviation" in r.results[0].reason, r.results[0].reason
    print(f"rclpy: refused as expected: {r.results[0].reason}")

    # Valid: accepted, read back, and a new surrogate appears.
    r = call(setp, SetParameters.Request(parameters=[dbl("mesh_stiffness.deviation", 0.15)]))
    assert r.results[0].successful, r
    g = call(getp, GetParameters.Request(names=["mesh_stiffness.deviation"]))
    assert g.values[0].double_value == 0.15, g
    ok = spin_until(lambda: surrogate() is not None and surrogate()["surrogate_id"] == "2"
                    and surrogate().get("mesh_stiffness.deviation") == "0.15", 20.0)
    assert ok, f"no new surrogate; last: {surrogate()}"
    print("rclpy: parameter accepted, surrogate 2 in use")
    node.destroy_node()
    rclpy.shutdown()
    print("rclpy interop: 3 passed, 0 failed")


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"rclpy interop FAILED: {e}", file=sys.stderr)
        sys.exit(1)
