#!/usr/bin/env python3
"""rclpy (FastDDS, PyPI ros-jazzy-* wheels) reads the node's calibration and starts a new one.

Needs the Python classes of our interface package (tests/interop/build_msgs.sh) and std_srvs.
1. Reads gearbox_monitor_msgs/Calibration on GM_NODE/calibration (reliable, transient-local: a
   late joiner gets the state in force) until it is CALIBRATED.
2. Calls GM_NODE/calibration/start (std_srvs/srv/Trigger).
3. Waits for the state LEARNING, with speed samples flowing, and a Prediction from the prior band;
   reads the parameter calibration.commissioning (`learn` once a calibration is asked for).
Prints one JSON line with what it saw; the Rust test checks it.
"""
import json
import os
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
from rcl_interfaces.srv import GetParameters
from gearbox_monitor_msgs.msg import Calibration, Prediction

NODE = os.environ.get("GM_NODE", "/gearbox_monitor")
SPEED = float(os.environ.get("GM_SPEED", "610.0"))


def main():
    rclpy.init()
    node = rclpy.create_node("rclpy_calibration_peer")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    seen = []
    preds = []
    node.create_subscription(Calibration, f"{NODE}/calibration", seen.append, latched)
    node.create_subscription(Prediction, f"{NODE}/prediction", preds.append, reliable)
    speed = node.create_publisher(Float64, "/shaft_speed", reliable)

    def wait(cond, what, timeout=30.0):
        t0 = time.monotonic()
        while not cond() and time.monotonic() - t0 < timeout:
            speed.publish(Float64(data=SPEED))
            rclpy.spin_once(node, timeout_sec=0.02)
        if not cond():
            print(f"rclpy: no {what} within {timeout} s", file=sys.stderr)
            sys.exit(1)

    wait(lambda: any(c.state == Calibration.STATE_CALIBRATED for c in seen), "CALIBRATED state")
    calibrated = [c for c in seen if c.state == Calibration.STATE_CALIBRATED][-1]
    wait(lambda: any(p.band_source == Prediction.BAND_CALIBRATED for p in preds),
         "calibrated prediction")
    client = node.create_client(Trigger, f"{NODE}/calibration/start")
    if not client.wait_for_service(timeout_sec=30.0):
        print("rclpy: no calibration/start service", file=sys.stderr)
        sys.exit(1)
    future = client.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
    resp = future.result()
    if resp is None:
        print("rclpy: no answer from calibration/start", file=sys.stderr)
        sys.exit(1)
    wait(lambda: seen[-1].state == Calibration.STATE_LEARNING, "LEARNING state")
    preds.clear()
    wait(lambda: any(p.band_source == Prediction.BAND_PRIOR for p in preds), "prior prediction")
    prior = [p for p in preds if p.band_source == Prediction.BAND_PRIOR][-1]

    def get_param(name):
        c = node.create_client(GetParameters, f"{NODE}/get_parameters")
        c.wait_for_service(timeout_sec=30.0)
        f = c.call_async(GetParameters.Request(names=[name]))
        rclpy.spin_until_future_complete(node, f, timeout_sec=30.0)
        return f.result().values[0].string_value if f.result() else None

    commissioning = get_param("calibration.commissioning")
    print(json.dumps({
        "calibrated_id": calibrated.calibration_id,
        "unknowns": [u.name for u in calibrated.unknowns],
        "excitation_q50": calibrated.unknowns[0].q50,
        "misfit": calibrated.misfit,
        "start_success": resp.success,
        "start_message": resp.message,
        "learning_samples_needed": seen[-1].samples_needed,
        "prior_alarm_armed": prior.alarm_armed,
        "prior_calibration_id": prior.calibration_id,
        "commissioning_while_learning": commissioning,
    }))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
