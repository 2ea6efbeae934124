#!/usr/bin/env python3
"""rclpy (FastDDS, PyPI ros-jazzy-* wheels) checks the node as a ROS 2 citizen.

The Rust test (tests/it/node/citizen.rs, rclpy_citizen) starts the node with use_sim_time and
--log-level warn and latches an alarm first. Then this peer:
1. joins ~/alarm late (reliable, transient-local, depth 10) and records every state it receives
   within 2 s: a keep-last-1 latched topic gives exactly the state in force;
2. publishes rosgraph_msgs/Clock 7000.25 s on /clock and a speed, and records the stamp of the
   prediction made from it;
3. reads /rosout (rcl_interfaces/msg/Log) while it publishes a negative speed: a WARN from the
   node's logger, nothing below WARN;
4. calls GM_NODE/acknowledge (std_srvs/srv/Trigger) and reads the alarm state after it.
Prints one JSON line with what it saw.
"""
import json
import os
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import Log
from rosgraph_msgs.msg import Clock
from builtin_interfaces.msg import Time
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
from gearbox_monitor_msgs.msg import AlarmState, Prediction

NODE = os.environ.get("GM_NODE", "/gearbox_monitor")
SPEED = float(os.environ.get("GM_SPEED", "600.0"))


def fail(what):
    print(f"rclpy: {what}", file=sys.stderr)
    sys.exit(1)


def main():
    rclpy.init()
    node = rclpy.create_node("rclpy_citizen_peer")
    latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    alarms, preds, logs = [], [], []
    node.create_subscription(AlarmState, f"{NODE}/alarm", alarms.append, latched)
    node.create_subscription(Prediction, f"{NODE}/prediction", preds.append, reliable)
    node.create_subscription(Log, "/rosout", logs.append, reliable)
    speed = node.create_publisher(Float64, "/shaft_speed", reliable)
    clock = node.create_publisher(Clock, "/clock", reliable)

    def spin_for(seconds, each=None):
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            if each:
                each()
            rclpy.spin_once(node, timeout_sec=0.02)

    def wait(cond, what, each=None, timeout=30.0):
        t0 = time.monotonic()
        while not cond() and time.monotonic() - t0 < timeout:
            if each:
                each()
            rclpy.spin_once(node, timeout_sec=0.02)
        if not cond():
            fail(f"no {what} within {timeout} s")

    # 1. The late joiner.
    wait(lambda: alarms, "alarm state")
    spin_for(2.0)
    late_states = [a.state for a in alarms]

    # 2. Sim time from our /clock.
    stamp = Time(sec=7000, nanosec=250_000_000)

    def tick_and_speed():
        clock.publish(Clock(clock=stamp))
        time.sleep(0.005)
        speed.publish(Float64(data=SPEED))

    wait(lambda: any(p.header.stamp.sec == 7000 for p in preds), "prediction on /clock time",
         tick_and_speed)
    p = [p for p in preds if p.header.stamp.sec == 7000][-1]

    # 3. /rosout: a refused (negative) speed is a WARN of the node's logger.
    name = NODE.strip("/").replace("/", ".")
    wait(lambda: any(m.name == name and m.level == Log.WARN for m in logs), "WARN on /rosout",
         lambda: speed.publish(Float64(data=-1.0)))
    warn = [m for m in logs if m.name == name and m.level == Log.WARN][0]
    below = [m for m in logs if m.name == name and m.level < Log.WARN]

    # 4. Acknowledge through the Trigger service.
    client = node.create_client(Trigger, f"{NODE}/acknowledge")
    if not client.wait_for_service(timeout_sec=30.0):
        fail("no acknowledge service")
    alarms.clear()
    future = client.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
    resp = future.result()
    if resp is None:
        fail("no answer from acknowledge")
    # Wait for the state to settle (an acknowledgement may pass through more than one state).
    t0 = time.monotonic()
    settled = lambda: alarms and alarms[-1].state == AlarmState.STATE_NORMAL  # noqa: E731
    while time.monotonic() - t0 < 10.0 and not settled():
        rclpy.spin_once(node, timeout_sec=0.02)
    spin_for(0.5)
    if not alarms:
        fail("no alarm state after the acknowledgement")
    # What `ros2 topic info` counts: the alarm topic's publishers in rmw's graph (which reads the
    # node's writers from ros_discovery_info and DDS discovery), after several alarm states.
    alarm_publishers = node.count_publishers(f"{NODE}/alarm")
    ids = [(a.header.stamp.sec, a.header.stamp.nanosec, a.state) for a in alarms]
    repeated = sum(1 for x, y in zip(ids, ids[1:]) if x == y)
    print(json.dumps({
        "late_states": late_states,
        "prediction_stamp": [p.header.stamp.sec, p.header.stamp.nanosec],
        "rosout_warn_from_node": True,
        "rosout_warn_text": warn.msg,
        "rosout_warn_file": warn.file,
        "rosout_warn_line": warn.line,
        "rosout_below_warn": len(below),
        "ack_success": resp.success,
        "ack_message": resp.message,
        "state_after_ack": alarms[-1].state,
        "states_after_ack": [a.state for a in alarms],
        "alarm_publishers": alarm_publishers,
        "states_received_twice": repeated,
    }))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
