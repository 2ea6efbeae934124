#!/usr/bin/env python3
"""gearbox_monitor across a (virtual) network with partitions and loss: does it come back by itself?

Three hosts on one bridge (tests/net/lab.py): the node on `node`, a plant publishing /shaft_speed on
`plant`, a subscriber of the predictions and the latched alarm on `sub`, each peer on a DDS of its own
choosing (CycloneDDS through its Python binding, or rclpy on FastDDS). The scenarios, in order:

  plant-long   the plant is cut off for --cut seconds (longer than its lease: the node loses it)
  plant-short  cut off for --short seconds (less than its lease)
  sub-long     the subscriber is cut off for --cut seconds
  loss         --loss % of the plant's frames (each way) are dropped for --loss-time seconds
  late-sub     a second subscriber joins: the alarm state it gets first must be the one in force

With --delay the plant's link runs through a delay line (tests/net/delay.py), each way.

After each heal it measures the recovery: the time from healing to the first prediction the
subscriber receives for a speed the plant sent after healing (and, for the subscriber's cut, to the
first prediction it receives at all). Prints one JSON object; exit 1 if a scenario did not recover
within --recover seconds. Also measured: the speed→prediction latency before the faults (plant
sample sent to prediction received, p50/p99), and for the plant's long cut the staleness delay (cut
to the subscriber's first alarm state with DECISION_STALE) and back (heal to its first without).
Needs root, iproute2, nftables and the peers' Python (tests/interop/setup.sh).

    partition.py --bin target/release/gearbox_monitor --plant cyclone --sub rclpy --lease 3 --cut 10
"""
import argparse
import glob
import json
import os
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lab import Lab, stop_all, wait_until  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


class Peer:
    """A peer process whose JSON lines are collected by a thread."""

    def __init__(self, lab, host, argv, env=None):
        self.events = []
        self.lock = threading.Lock()
        self.proc = lab.spawn(host, argv, env=env)
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stdout:
            try:
                ev = json.loads(line)
            except ValueError:
                continue
            with self.lock:
                self.events.append(ev)

    def of(self, kind):
        with self.lock:
            return [e for e in self.events if e.get("ev") == kind]

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except Exception:
                self.proc.kill()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="the gearbox_monitor binary")
    ap.add_argument("--python", default=sys.executable, help="Python with cyclonedds and rclpy")
    ap.add_argument("--plant", choices=["cyclone", "rclpy"], default="cyclone")
    ap.add_argument("--sub", choices=["cyclone", "rclpy"], default="rclpy")
    ap.add_argument("--lease", type=float, default=3.0,
                    help="the peers' participant lease [s]; 0: their DDS's default")
    ap.add_argument("--cut", type=float, default=10.0, help="length of a long partition [s]")
    ap.add_argument("--short", type=float, default=0.0,
                    help="length of a short partition [s]; 0: half of --lease")
    ap.add_argument("--recover", type=float, default=20.0, help="longest accepted recovery [s]")
    ap.add_argument("--loss", type=float, default=10.0, help="loss of the loss scenario [%%]")
    ap.add_argument("--loss-time", type=float, default=20.0, help="length of the loss scenario [s]")
    ap.add_argument("--scenarios", default="plant-long,plant-short,sub-long,loss,late-sub")
    ap.add_argument("--delay", type=float, default=0.0, help="one-way delay of the plant's link [s]")
    ap.add_argument("--jitter", type=float, default=0.0, help="its jitter (uniform, ±) [s]")
    args = ap.parse_args()

    logdir = tempfile.mkdtemp(prefix="gearbox-net-")
    result = {"plant": args.plant, "sub": args.sub, "lease_s": args.lease, "cut_s": args.cut,
              "delay_ms": args.delay * 1e3, "jitter_ms": args.jitter * 1e3,
              "logs": logdir, "scenarios": {}}
    ok = True
    delay = {"plant": (args.delay, args.jitter)} if args.delay else None
    with Lab(["node", "plant", "sub"], delay=delay) as lab:
        env = {"RUST_LOG": os.environ.get("RUST_LOG", "error"), "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
        node_log = open(os.path.join(logdir, "node.log"), "w")
        node = lab.spawn("node", [args.bin, "run"],
                         env=env, stderr=node_log)
        prefix = os.environ.get("GEARBOX_MSGS_PREFIX",
                                os.path.expanduser("~/.cache/gearbox_monitor/msgs"))
        site = glob.glob(os.path.join(prefix, "lib", "python3*", "site-packages"))
        env.update({"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp", "PYTHONPATH": ":".join(site),
                    "LD_LIBRARY_PATH": os.path.join(prefix, "lib")})
        peer = [args.python, os.path.join(HERE, "peer.py")]
        lease = ["--lease", str(args.lease)]
        plant = Peer(lab, "plant", peer + ["--dds", args.plant, "--role", "plant"] + lease, env)
        sub = Peer(lab, "sub", peer + ["--dds", args.sub, "--role", "sub"] + lease, env)
        t0 = time.monotonic()
        try:
            if not wait_until(lambda: len(sub.of("pred")) >= 20, 90):
                raise SystemExit(fail(result, logdir, "the subscriber never received 20 predictions"))
            result["first_predictions_s"] = round(time.monotonic() - t0, 3)
            time.sleep(3.0)
            result["latency_ms"] = latency(plant, sub)

            def first_pred_after(t_heal, fresh_speed):
                """First prediction received after t_heal (of a speed sent after it, if fresh_speed)."""
                sent = {e["k"]: e["t"] for e in plant.of("sent")}
                for e in sub.of("pred"):
                    if e["t"] < t_heal:
                        continue
                    if fresh_speed and sent.get(e["k"], 0.0) < t_heal:
                        continue
                    return e
                return None

            def cut(host, length, fresh_speed):
                lab.partition(host)
                t_cut = time.monotonic()
                time.sleep(length)
                lab.heal(host)
                t_heal = time.monotonic()
                got = wait_until(lambda: first_pred_after(t_heal, fresh_speed) is not None, args.recover)
                e = first_pred_after(t_heal, fresh_speed)
                during = [p for p in sub.of("pred") if t_cut + 0.5 < p["t"] < t_heal]
                r = {"cut_s": round(t_heal - t_cut, 2), "recovered": got,
                     "recovery_s": round(e["t"] - t_heal, 3) if e else None,
                     "received_during_cut": len(during)}
                if host == "plant":
                    alarms = [a for a in sub.of("alarm") if a.get("channel") == "measured"]
                    stale = [a for a in alarms if t_cut <= a["t"] < t_heal and a["decision"] == STALE]
                    back = [a for a in alarms if a["t"] >= t_heal and a["decision"] != STALE]
                    r["stale_after_s"] = round(stale[0]["t"] - t_cut, 3) if stale else None
                    r["decided_again_after_s"] = round(back[0]["t"] - t_heal, 3) if back else None
                return r

            for sc in args.scenarios.split(","):
                time.sleep(2.0)
                if sc == "plant-long":
                    r = cut("plant", args.cut, True)
                elif sc == "plant-short":
                    r = cut("plant", args.short or args.lease / 2, True)
                elif sc == "sub-long":
                    r = cut("sub", args.cut, False)
                elif sc == "loss":
                    n0, t_start = len(plant.of("sent")), time.monotonic()
                    lab.set_loss("plant", args.loss)
                    time.sleep(args.loss_time)
                    lab.set_loss("plant", 0)
                    t_stop = time.monotonic()
                    times = [p["t"] for p in sub.of("pred") if t_start <= p["t"] <= t_stop]
                    gaps = [b - a for a, b in zip([t_start] + times, times + [t_stop])]
                    sent = len(plant.of("sent")) - n0
                    r = {"loss_percent": args.loss, "sent": sent, "predicted": len(times),
                         "longest_gap_s": round(max(gaps), 3),
                         "recovered": max(gaps) < max(2.0, args.lease)}
                elif sc == "late-sub":
                    measured = lambda p: [a for a in p.of("alarm") if a.get("channel") == "measured"]
                    in_force = measured(sub)[-1] if measured(sub) else None
                    t_join = time.monotonic()
                    late = Peer(lab, "sub", peer + ["--dds", args.sub, "--role", "sub"] + lease, env)
                    try:
                        wait_until(lambda: measured(late), args.recover)
                        first = measured(late)[0] if measured(late) else None
                    finally:
                        late.stop()
                    same = bool(first and in_force and (first["state"], first["decision"])
                                == (in_force["state"], in_force["decision"]))
                    r = {"in_force": in_force and {k: in_force[k] for k in ("state", "decision")},
                         "first_received": first and {k: first[k] for k in ("state", "decision")},
                         "after_s": round(first["t"] - t_join, 3) if first else None,
                         "recovered": same}
                else:
                    raise SystemExit(f"unknown scenario {sc}")
                result["scenarios"][sc] = r
                ok = ok and r["recovered"]
                print(f"{sc}: {json.dumps(r)}", file=sys.stderr, flush=True)
        finally:
            stop_all(node, (plant, sub), node_log)
    if delay:
        result["delay_line"] = lab.relayed()[0]
    result["passed"] = ok
    print(json.dumps(result, indent=1))
    if not ok:
        with open(os.path.join(logdir, "node.log")) as f:
            print("node log (tail):\n" + "".join(f.readlines()[-30:]), file=sys.stderr)
    return 0 if ok else 1


STALE = 4  # gearbox_monitor_msgs/AlarmState.DECISION_STALE


def latency(plant, sub):
    """Plant sample sent → its prediction received at the subscriber, over what was received so far
    [ms]: p50, p99 and the count."""
    sent = {e["k"]: e["t"] for e in plant.of("sent")}
    seen, lat = set(), []
    for e in sub.of("pred"):
        if e["k"] in sent and e["k"] not in seen:
            seen.add(e["k"])
            lat.append((e["t"] - sent[e["k"]]) * 1e3)
    lat.sort()
    if not lat:
        return None
    pick = lambda q: round(lat[min(len(lat) - 1, int(q * len(lat)))], 2)
    return {"p50": pick(0.5), "p99": pick(0.99), "n": len(lat)}


def fail(result, logdir, why):
    result["passed"] = False
    result["error"] = why
    print(json.dumps(result, indent=1))
    with open(os.path.join(logdir, "node.log")) as f:
        print("node log (tail):\n" + "".join(f.readlines()[-30:]), file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
