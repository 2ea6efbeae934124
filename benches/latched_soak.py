#!/usr/bin/env python3
"""A flapping alarm for a long time: does the node keep one alarm writer, and flat memory?

Run by benches/latched_soak.sh inside a loopback-only network namespace, beside a node started with
zero alarm delays. Publishes /shaft_speed at 50 Hz and /vibration/measured alternately at twice and
half the node's alarm threshold (read from its predictions) every --period seconds, so that the alarm
goes NORMAL → ACTIVE → CLEARING → NORMAL over and over. Every --sample seconds it records the node's
VmRSS and thread count (/proc/PID/status) and the alarm topic's publishers in rmw's graph (what
`ros2 topic info` prints). Prints one JSON object.
"""
import argparse
import json
import time

import rclpy
from gearbox_monitor_msgs.msg import AlarmState, Prediction
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64


def status(pid):
    out = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            k, _, v = line.partition(":")
            if k in ("VmRSS", "Threads"):
                out[k] = int(v.split()[0])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pid", type=int, required=True)
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--period", type=float, default=0.3)
    ap.add_argument("--sample", type=float, default=10.0)
    args = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("latched_soak")
    speed = node.create_publisher(Float64, "/shaft_speed", 10)
    measured = node.create_publisher(Float64, "/vibration/measured", 10)
    threshold = {}
    states = []

    def on_pred(p):
        if p.channel == "measured" and p.alarm_threshold == p.alarm_threshold:
            threshold["v"] = p.alarm_threshold

    node.create_subscription(Prediction, "/gearbox_monitor/prediction", on_pred,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    node.create_subscription(AlarmState, "/gearbox_monitor/alarm", lambda a: states.append(a.state),
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    t0 = time.monotonic()
    while "v" not in threshold and time.monotonic() - t0 < 60:
        speed.publish(Float64(data=620.0))
        rclpy.spin_once(node, timeout_sec=0.02)
    if "v" not in threshold:
        raise SystemExit("no prediction with an alarm threshold within 60 s")
    samples, high, t_flip, t_sample = [], True, 0.0, 0.0
    t0 = time.monotonic()
    while (t := time.monotonic() - t0) < args.duration:
        if t - t_flip >= args.period:
            high, t_flip = not high, t
        speed.publish(Float64(data=620.0))
        measured.publish(Float64(data=threshold["v"] * (2.0 if high else 0.5)))
        rclpy.spin_once(node, timeout_sec=0.02)
        if t - t_sample >= args.sample or not samples:
            t_sample = t
            st = status(args.pid)
            samples.append({"t_s": round(t, 1), "rss_kib": st["VmRSS"], "threads": st["Threads"],
                            "alarm_publishers": node.count_publishers("/gearbox_monitor/alarm"),
                            "alarm_states": len(states)})
    rss = [s["rss_kib"] for s in samples]
    half = len(rss) // 2
    print(json.dumps({
        "duration_s": args.duration,
        "alarm_states_received": len(states),
        "alarm_publishers_min": min(s["alarm_publishers"] for s in samples),
        "alarm_publishers_max": max(s["alarm_publishers"] for s in samples),
        "rss_kib_first": rss[0], "rss_kib_last": rss[-1], "rss_kib_max": max(rss),
        # Growth over the second half, when start-up allocations are done [KiB].
        "rss_kib_growth_second_half": rss[-1] - rss[half],
        "threads_first": samples[0]["threads"], "threads_last": samples[-1]["threads"],
        "samples": samples,
    }))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
