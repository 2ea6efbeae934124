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

The plant also sends a vibration far above the band (--measured), so the alarm raises; the node
keeps an alarm journal, and at the end every alarm state the subscriber received must be one the
journal passed through, in order; after the subscriber's cut it must hold the state in force.

With --delay the plant's link runs through a delay line (tests/net/delay.py), each way. With --fleet N
the node host runs a container of N gearboxes (`run --fleet`, namespaces /gb01 …): the plant feeds
each, the subscriber reads each, and every figure is the worst gearbox's.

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
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lab import Lab, Peer, rclpy_env, report, stop_all, wait_until  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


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
    ap.add_argument("--fleet", type=int, default=0,
                    help="a container of this many gearboxes (run --fleet, /gb01…) instead of one node")
    ap.add_argument("--measured", type=float, default=1e-3,
                    help="the plant's vibration [m], far above the band: the alarm raises; 0: none")
    args = ap.parse_args()

    logdir = tempfile.mkdtemp(prefix="gearbox-net-")
    result = {"plant": args.plant, "sub": args.sub, "lease_s": args.lease, "cut_s": args.cut,
              "delay_ms": args.delay * 1e3, "jitter_ms": args.jitter * 1e3,
              "gearboxes": max(args.fleet, 1), "logs": logdir, "scenarios": {}}
    ok = True
    delay = {"plant": (args.delay, args.jitter)} if args.delay else None
    # One node on the root namespace, or a container of --fleet gearboxes, /gb01, /gb02, …; each
    # with its own journal.
    nss = [f"/gb{i + 1:02d}" for i in range(args.fleet)] if args.fleet else [""]
    journals = {ns: os.path.join(logdir, f"journal{ns.replace('/', '_')}.jsonl") for ns in nss}
    if args.fleet:
        fleet = os.path.join(logdir, "fleet.yaml")
        with open(fleet, "w") as f:
            f.write("gearboxes:\n")
            for ns in nss:
                f.write(f"  - {{name: gearbox_monitor, namespace: {ns}, "
                        f"params: {{journal_file: {journals[ns]}}}}}\n")
        argv = [args.bin, "run", "--fleet", fleet]
    else:
        argv = [args.bin, "run", "--ros-args", "-p", f"journal_file:={journals['']}"]
    with Lab(["node", "plant", "sub"], delay=delay) as lab:
        env = {"RUST_LOG": os.environ.get("RUST_LOG", "error"), "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
        node_log = open(os.path.join(logdir, "node.log"), "w")
        node = lab.spawn("node", argv, env=env, stderr=node_log)
        env.update(rclpy_env())
        peer = [args.python, os.path.join(HERE, "peer.py"), "--namespaces", ",".join(nss)]
        lease = ["--lease", str(args.lease)]
        measured = ["--measured", str(args.measured)] if args.measured else []
        plant = Peer(lab, "plant", peer + ["--dds", args.plant, "--role", "plant"] + lease + measured, env)
        sub = Peer(lab, "sub", peer + ["--dds", args.sub, "--role", "sub"] + lease, env)
        t0 = time.monotonic()
        try:
            if not wait_until(lambda: all(len(sub.of("pred", ns)) >= 20 for ns in nss), 120):
                raise SystemExit(report(result, os.path.join(logdir, "node.log"),
                                        "the subscriber never received 20 predictions of each gearbox"))
            result["first_predictions_s"] = round(time.monotonic() - t0, 3)
            t_steady = time.monotonic()
            time.sleep(3.0)
            result["latency_ms"] = latency(plant, sub, t_steady, nss)

            def first_pred_after(t_heal, fresh_speed, ns):
                """First prediction of gearbox `ns` received after t_heal (of a speed sent after it,
                if fresh_speed)."""
                sent = {e["k"]: e["t"] for e in plant.of("sent")}
                for e in sub.of("pred", ns):
                    if e["t"] < t_heal:
                        continue
                    if fresh_speed and sent.get(e["k"], 0.0) < t_heal:
                        continue
                    return e
                return None

            def latest(values):
                """The worst (largest) of per-gearbox times, None if any is missing."""
                return None if any(v is None for v in values) else round(max(values), 3)

            def cut(host, length, fresh_speed):
                lab.partition(host)
                t_cut = time.monotonic()
                time.sleep(length)
                lab.heal(host)
                t_heal = time.monotonic()
                got = wait_until(lambda: all(first_pred_after(t_heal, fresh_speed, ns) for ns in nss),
                                 args.recover)
                firsts = [first_pred_after(t_heal, fresh_speed, ns) for ns in nss]
                during = [p for p in sub.of("pred") if t_cut + 0.5 < p["t"] < t_heal]
                r = {"cut_s": round(t_heal - t_cut, 2), "recovered": got,
                     "recovery_s": latest([e["t"] - t_heal if e else None for e in firsts]),
                     "received_during_cut": len(during)}
                if host == "sub":
                    # The alarm state the healed subscriber holds against the journal's state in
                    # force, per gearbox (a state that changed during the cut is a new sample,
                    # resent on rediscovery; an unchanged one is the sample it already has).
                    held = {}
                    for ns in nss:
                        mine = measured_alarms(sub, ns)
                        held[ns] = (STATES[mine[-1]["state"]] if mine else None, journal_state(journals[ns]))
                    r["alarm_held"] = sorted({h for h, _ in held.values()}, key=str)
                    r["alarm_in_force"] = sorted({f for _, f in held.values()}, key=str)
                    r["recovered"] = r["recovered"] and all(h == f for h, f in held.values())
                if host == "plant":
                    stale, back = [], []
                    for ns in nss:
                        alarms = measured_alarms(sub, ns)
                        st = [a for a in alarms if t_cut <= a["t"] < t_heal and a["decision"] == STALE]
                        bk = [a for a in alarms if a["t"] >= t_heal and a["decision"] != STALE]
                        stale.append(st[0]["t"] - t_cut if st else None)
                        back.append(bk[0]["t"] - t_heal if bk else None)
                    r["stale_after_s"] = latest(stale)
                    r["decided_again_after_s"] = latest(back)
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
                    gaps, predicted = [], 0
                    for ns in nss:
                        times = [p["t"] for p in sub.of("pred", ns) if t_start <= p["t"] <= t_stop]
                        predicted += len(times)
                        gaps += [b - a for a, b in zip([t_start] + times, times + [t_stop])]
                    sent = (len(plant.of("sent")) - n0) * len(nss)
                    r = {"loss_percent": args.loss, "sent": sent, "predicted": predicted,
                         "longest_gap_s": round(max(gaps), 3),
                         "recovered": max(gaps) < max(2.0, args.lease)}
                elif sc == "late-sub":
                    in_force = {ns: (measured_alarms(sub, ns) or [None])[-1] for ns in nss}
                    t_join = time.monotonic()
                    late = Peer(lab, "sub", peer + ["--dds", args.sub, "--role", "sub"] + lease, env)
                    try:
                        wait_until(lambda: all(measured_alarms(late, ns) for ns in nss), args.recover)
                        first = {ns: (measured_alarms(late, ns) or [None])[0] for ns in nss}
                    finally:
                        late.stop()
                    key = lambda a: a and (a["state"], a["decision"])
                    r = {"in_force": sorted({key(a) for a in in_force.values()}, key=str),
                         "first_received": sorted({key(a) for a in first.values()}, key=str),
                         "after_s": latest([a["t"] - t_join if a else None for a in first.values()]),
                         "recovered": all(key(first[ns]) is not None and key(first[ns]) == key(in_force[ns])
                                          for ns in nss)}
                else:
                    raise SystemExit(f"unknown scenario {sc}")
                result["scenarios"][sc] = r
                ok = ok and r["recovered"]
                print(f"{sc}: {json.dumps(r)}", file=sys.stderr, flush=True)
        finally:
            stop_all(node, (plant, sub), node_log)
    if delay:
        result["delay_line"] = lab.relayed()[0]
    checks = {ns: journal_check(journals[ns], sub, ns) for ns in nss}
    result["journal"] = checks[nss[0]] if len(nss) == 1 else {
        "passed": all(c["passed"] for c in checks.values()),
        "transitions": sorted({t for c in checks.values() for t in c["transitions"]}),
        "gearboxes_passed": sum(c["passed"] for c in checks.values())}
    ok = ok and result["journal"]["passed"]
    result["passed"] = ok
    return report(result, os.path.join(logdir, "node.log"))


def measured_alarms(peer, ns):
    """The main alarm's states a subscriber received for gearbox `ns`."""
    return [a for a in peer.of("alarm", ns) if a.get("channel") == "measured"]


STALE = 4  # gearbox_monitor_msgs/AlarmState.DECISION_STALE
STATES = ["Normal", "Pending", "Active", "Clearing", "Latched"]  # AlarmState.STATE_*


def journal_entries(path):
    entries = []
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    entries.append(json.loads(line))
                except ValueError:
                    pass
    return [e for e in entries if e.get("kind") == "transition" and e.get("channel") == "measured"]


def journal_state(path):
    """The main alarm's state in force by the journal (Normal before any transition)."""
    tr = journal_entries(path)
    return tr[-1]["to"] if tr else "Normal"


def journal_check(path, sub, ns):
    """The node's journal against what the first subscriber saw: every alarm state it received, in
    order, is a state the journal passed through (nothing a journal should hold was lost)."""
    tr = journal_entries(path)
    journal = ([tr[0]["from"]] if tr else []) + [e["to"] for e in tr]
    seen = []
    for a in measured_alarms(sub, ns):
        s = STATES[a["state"]]
        if not seen or seen[-1] != s:
            seen.append(s)
    it = iter(journal if journal else ["Normal"])
    covered = all(any(s == j for j in it) for s in seen)
    return {"transitions": [f"{e['from']}→{e['to']}" for e in tr], "subscriber_saw": seen,
            "passed": covered and bool(seen)}


def latency(plant, sub, since, nss):
    """Plant sample sent → its prediction received at the subscriber, for the samples sent after
    `since` (discovery done), over every gearbox [ms]: p50, p99 and the count."""
    sent = {e["k"]: e["t"] for e in plant.of("sent") if e["t"] >= since}
    lat = []
    for ns in nss:
        seen = set()
        for e in sub.of("pred", ns):
            if e["k"] in sent and e["k"] not in seen:
                seen.add(e["k"])
                lat.append((e["t"] - sent[e["k"]]) * 1e3)
    lat.sort()
    if not lat:
        return None
    pick = lambda q: round(lat[min(len(lat) - 1, int(q * len(lat)))], 2)
    return {"p50": pick(0.5), "p99": pick(0.99), "n": len(lat)}


if __name__ == "__main__":
    sys.exit(main())
