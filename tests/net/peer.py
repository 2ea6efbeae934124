#!/usr/bin/env python3
"""A plant or a subscriber of gearbox_monitor on another DDS, for the network tests (tests/net/).

    peer.py --dds cyclone|rclpy --role plant|sub [--rate HZ] [--lease S] [--duration S]

plant: publishes /shaft_speed (std_msgs/Float64) at --rate, the k-th sample being 590 + 0.001·k
       rad/s (inside the paper's 5600–6100 r/min), so that a prediction tells which sample it
       answers, and with --measured M the vibration M [m] on /vibration/measured beside each; prints
       {"ev": "sent", "k": k, "t": …} for each.
sub:   subscribes to /gearbox_monitor/prediction (reliable) and the latched /gearbox_monitor/alarm
       (reliable, transient local) and prints {"ev": "pred", "k": …, "t": …} and
       {"ev": "alarm", "state": …, "decision": …, "t": …} for each sample received.
With --namespaces /a,/b the plant publishes the same samples to each namespace's topics and the
subscriber reads each one's, every event naming its "ns" (a container of gearboxes, run --fleet).
Times are CLOCK_MONOTONIC [s], which every namespace shares. --lease sets the participant's lease
duration (Cyclone: Discovery/LeaseDuration; FastDDS: leaseDuration, announcements every lease/3).
Both backends speak the same types (the rclpy one through gearbox_monitor_msgs built by
tests/interop/build_msgs.sh; the Cyclone one through the IDL below, as rmw_cyclonedds names it).
"""
import argparse
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "interop"))
import cyclone_types  # noqa: E402  (tests/interop/cyclone_types.py)

BASE, STEP = 590.0, 0.001


def emit(**kw):
    kw["t"] = time.monotonic()
    sys.stdout.write(json.dumps(kw) + "\n")
    sys.stdout.flush()


def index_of(speed):
    return int(round((speed - BASE) / STEP))


def run_cyclone(args):
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    t = cyclone_types.types()
    Float64, Prediction, AlarmState = t.Float64, t.Prediction, t.AlarmState

    if args.lease:
        os.environ["CYCLONEDDS_URI"] = (
            "<CycloneDDS><Domain><Discovery><LeaseDuration>%gs</LeaseDuration></Discovery></Domain></CycloneDDS>"
            % args.lease)
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    t_end = time.monotonic() + args.duration
    if args.role == "plant":
        qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(10))
        ws = [DataWriter(dp, Topic(dp, f"rt{ns}/shaft_speed", Float64), qos=qos) for ns in args.ns]
        wms = [DataWriter(dp, Topic(dp, f"rt{ns}/vibration/measured", Float64), qos=qos)
               for ns in args.ns] if args.measured else []
        emit(ev="ready")
        k, period, t0 = 0, 1.0 / args.rate, time.monotonic()
        while time.monotonic() < t_end:
            for w in ws:
                w.write(Float64(data=BASE + STEP * k))
            for wm in wms:
                wm.write(Float64(data=args.measured))
            emit(ev="sent", k=k)
            k += 1
            time.sleep(max(0.0, t0 + k * period - time.monotonic()))
    else:
        rel = Policy.Reliability.Reliable(duration(seconds=1))
        readers = []
        for ns in args.ns:
            preds = DataReader(dp, Topic(dp, f"rt{ns}/gearbox_monitor/prediction", Prediction),
                               qos=Qos(rel, Policy.History.KeepLast(100)))
            alarms = DataReader(dp, Topic(dp, f"rt{ns}/gearbox_monitor/alarm", AlarmState),
                                qos=Qos(rel, Policy.Durability.TransientLocal, Policy.History.KeepLast(1)))
            readers.append((ns, preds, alarms))
        emit(ev="ready")
        while time.monotonic() < t_end:
            got = False
            for ns, preds, alarms in readers:
                for s in preds.take(N=100):
                    if isinstance(s, Prediction) and s.channel == "measured":
                        emit(ev="pred", k=index_of(s.shaft_speed), ns=ns)
                        got = True
                for s in alarms.take(N=10):
                    if isinstance(s, AlarmState):
                        emit(ev="alarm", state=int(s.state), decision=int(s.decision),
                             channel=s.channel, ns=ns)
                        got = True
            if not got:
                time.sleep(0.005)


def run_rclpy(args):
    if args.lease:
        lease, announce = args.lease, max(args.lease / 3.0, 0.1)
        xml = f"""<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="lab" is_default_profile="true">
    <rtps><builtin><discovery_config>
      <leaseDuration><sec>{int(lease)}</sec><nanosec>{int((lease % 1) * 1e9)}</nanosec></leaseDuration>
      <leaseAnnouncement><sec>{int(announce)}</sec><nanosec>{int((announce % 1) * 1e9)}</nanosec></leaseAnnouncement>
    </discovery_config></builtin></rtps>
  </participant>
</profiles>
"""
        f = tempfile.NamedTemporaryFile("w", suffix=".xml", delete=False)
        f.write(xml)
        f.close()
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = f.name
        os.environ["FASTDDS_DEFAULT_PROFILES_FILE"] = f.name
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    rclpy.init()
    node = rclpy.create_node(f"lab_{args.role}")
    t_end = time.monotonic() + args.duration
    if args.role == "plant":
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        pubs = [node.create_publisher(Float64, f"{ns}/shaft_speed", best_effort) for ns in args.ns]
        pubs_m = [node.create_publisher(Float64, f"{ns}/vibration/measured", best_effort)
                  for ns in args.ns] if args.measured else []
        emit(ev="ready")
        k, period, t0 = 0, 1.0 / args.rate, time.monotonic()
        while time.monotonic() < t_end:
            for pub in pubs:
                pub.publish(Float64(data=BASE + STEP * k))
            for pub_m in pubs_m:
                pub_m.publish(Float64(data=args.measured))
            emit(ev="sent", k=k)
            k += 1
            rclpy.spin_once(node, timeout_sec=max(0.0, t0 + k * period - time.monotonic()))
    else:
        from gearbox_monitor_msgs.msg import AlarmState, Prediction

        def on_pred(ns):
            def f(m):
                if m.channel == "measured":
                    emit(ev="pred", k=index_of(m.shaft_speed), ns=ns)
            return f

        def on_alarm(ns):
            def f(m):
                emit(ev="alarm", state=int(m.state), decision=int(m.decision), channel=m.channel, ns=ns)
            return f

        for ns in args.ns:
            node.create_subscription(Prediction, f"{ns}/gearbox_monitor/prediction", on_pred(ns),
                                     QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
            node.create_subscription(AlarmState, f"{ns}/gearbox_monitor/alarm", on_alarm(ns),
                                     QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                                durability=DurabilityPolicy.TRANSIENT_LOCAL))
        emit(ev="ready")
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dds", choices=["cyclone", "rclpy"], required=True)
    ap.add_argument("--role", choices=["plant", "sub"], required=True)
    ap.add_argument("--rate", type=float, default=50.0)
    ap.add_argument("--measured", type=float, default=0.0,
                    help="plant: also publish this vibration on /vibration/measured at each sample [m]")
    ap.add_argument("--lease", type=float, default=0.0, help="participant lease [s]; 0: the DDS's default")
    ap.add_argument("--duration", type=float, default=3600.0)
    ap.add_argument("--namespaces", default="",
                    help="the gearboxes' namespaces, comma-separated (/gb01,/gb02); none: the root")
    args = ap.parse_args()
    args.ns = [n for n in args.namespaces.split(",") if n] or [""]
    (run_cyclone if args.dds == "cyclone" else run_rclpy)(args)


if __name__ == "__main__":
    main()
