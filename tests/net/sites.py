#!/usr/bin/env python3
"""Two sites and a central site over Zenoh, through a router with access control, and a WAN that drops.

Four hosts on one bridge (tests/net/lab.py), each its own network namespace:

  site_a   a gearbox monitor (/line1/gb01/gearbox_monitor, the built-in configuration), its plant
           (rclpy, shaft speed and a vibration far above the band: the alarm raises) and
           `gearbox_monitor uplink --site plant_a`; its DDS stays on the site (LOCALHOST). Its WAN
           link runs through a delay line (--delay each way).
  site_b   a container of two gearboxes (/line2/gb01, /line2/gb02, run --fleet), its plant, and
           `uplink --site plant_b --fleet`: no alarm (the vibration inside the band).
  router   a Zenoh router (tests/net/zenoh_router.py with config/zenoh/router.json5: user/password
           authentication, each site may only publish under its own name).
  central  tests/net/central.py, a Zenoh client of the router that reads every site.

The scenarios, in order:

  steady       latency plant sample sent (site_a) → its prediction at the centre, p50/p99; the alarm
               state at the centre must be site_a's state in force (Active), site_b's Normal.
  wan-long     site_a's WAN link cut for --cut seconds (longer than Zenoh's 10 s lease: the router
               closes the session, the uplink reconnects by itself): recovery = heal → first
               prediction of a sample sent after healing; the alarm state in force must reach the
               centre again; site_b must not notice (its longest gap at the centre during the cut).
  wan-short    cut for --short seconds (under the lease): recovery likewise.
  late-central a second central client joins: the first alarm state it gets must be the one in force.
  intruder     a client with the site_b's credentials publishing under plant_a's key space, and one
               with a wrong password: nothing of theirs reaches the centre.

Prints one JSON object; exit 1 if a scenario failed. Needs root, iproute2, nftables, the peers'
Python (tests/interop/setup.sh: rclpy and eclipse-zenoh) and a gearbox_monitor built with
`--features zenoh`.

    sites.py --bin target/release/gearbox_monitor --cut 15 --short 3 --delay 0.025
"""
import argparse
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lab import Lab, Peer, rclpy_env, report, wait_until  # noqa: E402
from partition import STATES, journal_check, journal_state  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
BASE, STEP = 590.0, 0.001  # tests/net/peer.py's plant: the k-th speed is BASE + STEP·k [rad/s]
PORT = 7447
HIGH, LOW = 1e-3, 1e-6  # site_a's vibration [m]: far above the band (the alarm raises), below it


def k_of(speed):
    return int(round((speed - BASE) / STEP))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="gearbox_monitor built with --features zenoh")
    ap.add_argument("--python", default=sys.executable, help="Python with rclpy and eclipse-zenoh")
    ap.add_argument("--cut", type=float, default=15.0, help="a long WAN cut [s] (Zenoh's lease: 10 s)")
    ap.add_argument("--short", type=float, default=3.0, help="a short WAN cut [s]")
    ap.add_argument("--delay", type=float, default=0.025, help="site_a's one-way WAN delay [s]")
    ap.add_argument("--jitter", type=float, default=0.002, help="its jitter (uniform, ±) [s]")
    ap.add_argument("--recover", type=float, default=20.0, help="longest accepted recovery [s]")
    ap.add_argument("--scenarios", default="steady,wan-long,wan-short,late-central,intruder")
    args = ap.parse_args()
    scenarios = args.scenarios.split(",")

    logdir = tempfile.mkdtemp(prefix="gearbox-sites-")
    result = {"cut_s": args.cut, "short_s": args.short, "delay_ms": args.delay * 1e3,
              "jitter_ms": args.jitter * 1e3, "logs": logdir, "scenarios": {}}
    ns_a, nss_b = "/line1/gb01", ["/line2/gb01", "/line2/gb02"]
    fleet_b = os.path.join(logdir, "fleet_b.yaml")
    with open(fleet_b, "w") as f:
        f.write("gearboxes:\n" + "".join(f"  - {{namespace: {ns}}}\n" for ns in nss_b))
    users = os.path.join(ROOT, "config", "zenoh", "users.txt")
    creds = dict(line.strip().split(":", 1) for line in open(users)
                 if line.strip() and not line.startswith("#"))
    delay = {"site_a": (args.delay, args.jitter)} if args.delay else None
    procs, peers, logs = [], [], []
    with Lab(["site_a", "site_b", "router", "central"], delay=delay) as lab:
        router_ep = f"tcp/{lab.addr['router']}:{PORT}"

        def log(name):
            f = open(os.path.join(logdir, name + ".log"), "w")
            logs.append(f)
            return f

        # The ROS side of each site: its DDS on loopback only; the peers' Python finds the
        # project's messages (tests/interop/build_msgs.sh).
        env = {"RUST_LOG": os.environ.get("RUST_LOG", "error"),
               "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", **rclpy_env()}
        py = lambda script: [args.python, os.path.join(HERE, script)]
        router = Peer(lab, "router", py("zenoh_router.py") + [
            "--config", os.path.join(ROOT, "config", "zenoh", "router.json5"),
            "--listen", f"tcp/0.0.0.0:{PORT}"], env, stderr=log("router"))
        peers.append(router)
        if not wait_until(lambda: router.of("ready"), 30):
            raise SystemExit(report(result, os.path.join(logdir, "router.log"), "the router never said ready"))

        journal_a = os.path.join(logdir, "journal_a.jsonl")
        node_a = lab.spawn("site_a", [args.bin, "run", "--ros-args", "-r", f"__ns:={ns_a}",
                                      "-p", f"journal_file:={journal_a}"], env=env, stderr=log("node_a"))
        node_b = lab.spawn("site_b", [args.bin, "run", "--fleet", fleet_b], env=env, stderr=log("node_b"))
        procs += [node_a, node_b]
        def plant_on_a(measured):
            p = Peer(lab, "site_a", py("peer.py") + ["--dds", "rclpy", "--role", "plant", "--namespaces",
                                                      ns_a, "--measured", str(measured)], env)
            peers.append(p)
            return p

        plant = {"a": plant_on_a(HIGH)}
        plant_b = Peer(lab, "site_b", py("peer.py") + ["--dds", "rclpy", "--role", "plant", "--namespaces",
                                                        ",".join(nss_b), "--rate", "20"], env)
        peers.append(plant_b)

        def uplink(host, site, where, name):
            return lab.spawn(host, [args.bin, "uplink", "--site", site] + where + [
                "--zenoh-config", os.path.join(ROOT, "config", "zenoh", "uplink.json5"),
                "--connect", router_ep,
                "--cfg", f'transport/auth/usrpwd/user:"{site}"',
                "--cfg", f'transport/auth/usrpwd/password:"{creds[site]}"'], env=env, stderr=log(name))

        def central(name):
            return Peer(lab, "central", py("central.py") + [
                "--connect", router_ep, "--user", "central", "--password", creds["central"]],
                env, stderr=log(name))

        t0 = time.monotonic()
        up_a = uplink("site_a", "plant_a", ["--node", f"{ns_a}/gearbox_monitor"], "uplink_a")
        up_b = uplink("site_b", "plant_b", ["--fleet", fleet_b], "uplink_b")
        procs += [up_a, up_b]
        cen = central("central")
        peers.append(cen)
        preds = lambda site, ns=None: [e for e in cen.of("pred") if e.get("site") == site
                                       and (ns is None or e.get("ns") == ns)]
        alarms = lambda c, site, ns: [e for e in c.of("alarm") if e.get("site") == site and e.get("ns") == ns]
        ok = True
        try:
            everyone = [("plant_a", ns_a)] + [("plant_b", ns) for ns in nss_b]
            if not wait_until(lambda: all(len(preds(s, ns)) >= 20 for s, ns in everyone), 120):
                raise SystemExit(report(result, os.path.join(logdir, "uplink_a.log"),
                                        "the centre never received 20 predictions of every gearbox"))
            result["first_predictions_s"] = round(time.monotonic() - t0, 3)

            if "steady" in scenarios:
                t_steady = time.monotonic()
                wait_until(lambda: alarms(cen, "plant_a", ns_a) and
                           alarms(cen, "plant_a", ns_a)[-1]["state"] == 2, 15)
                time.sleep(3.0)
                lat = latency(plant["a"], preds("plant_a", ns_a), t_steady)
                state_a = last_state(alarms(cen, "plant_a", ns_a))
                states_b = [last_state(alarms(cen, "plant_b", ns)) for ns in nss_b]
                s = {"latency_ms": lat, "alarm_a": state_a, "alarms_b": states_b,
                     "ok": lat is not None and state_a == 2 and states_b == [0, 0]}
                result["scenarios"]["steady"] = s
                ok &= s["ok"]

            # During each cut site_a's vibration changes (into the band, then above it again), so
            # that its alarm moves while the centre cannot hear: after healing the centre must
            # get the state in force, recovered from the uplink's cache.
            for name, length, measured in (("wan-long", args.cut, LOW), ("wan-short", args.short, HIGH)):
                if name not in scenarios:
                    continue

                def swap():
                    plant["a"].stop()
                    plant["a"] = plant_on_a(measured)

                s = wan_cut(lab, cen, plant, swap, preds, alarms, journal_a, ns_a, nss_b, length,
                            args.recover)
                result["scenarios"][name] = s
                ok &= s["ok"]

            if "late-central" in scenarios:
                t_join = time.monotonic()
                late = central("central_late")
                peers.append(late)
                got = wait_until(lambda: alarms(late, "plant_a", ns_a), 20)
                first = alarms(late, "plant_a", ns_a)[0] if got else None
                s = {"first_alarm_s": round(first["t"] - t_join, 3) if first else None,
                     "state": first["state"] if first else None,
                     "in_force": last_state(alarms(cen, "plant_a", ns_a))}
                s["ok"] = first is not None and s["state"] == s["in_force"]
                result["scenarios"]["late-central"] = s
                ok &= s["ok"]

            result["journal"] = journal_check(journal_a, cen, ns_a)
            ok &= result["journal"]["passed"]

            if "intruder" in scenarios:
                s = intruders(lab, args.python, router_ep, creds, cen, ns_a)
                result["scenarios"]["intruder"] = s
                ok &= s["ok"]
        finally:
            for p in procs[2:]:  # the uplinks first: they print their counts on SIGINT
                p.send_signal(2)
            counts = {}
            for p, site in zip(procs[2:], ("plant_a", "plant_b")):
                try:
                    out, _ = p.communicate(timeout=10)
                    counts[site] = json.loads(out.strip().splitlines()[-1]) if out.strip() else None
                except Exception as e:  # noqa: BLE001 (a report, not a decision)
                    counts[site] = f"no counts: {e}"
                    p.kill()
            result["uplink_counts"] = counts
            for p in peers:
                p.stop()
            for p in procs[:2]:
                p.terminate()
                try:
                    p.wait(10)
                except Exception:  # noqa: BLE001
                    p.kill()
            for f in logs:
                f.close()
    result["passed"] = bool(ok)
    return report(result, os.path.join(logdir, "uplink_a.log"))


def last_state(events):
    return events[-1]["state"] if events else None


def latency(plant, preds, since):
    """Plant sample sent → its prediction at the centre, for samples sent after `since` [ms]."""
    sent = {e["k"]: e["t"] for e in plant.of("sent") if e["t"] >= since}
    lat, seen = [], set()
    for e in preds:
        k = k_of(e["speed"])
        if k in sent and k not in seen:
            seen.add(k)
            lat.append((e["t"] - sent[k]) * 1e3)
    lat.sort()
    if not lat:
        return None
    pick = lambda q: round(lat[min(len(lat) - 1, int(q * len(lat)))], 2)
    return {"p50": pick(0.5), "p99": pick(0.99), "n": len(lat)}


def longest_gap(times):
    times = sorted(times)
    return max((b - a for a, b in zip(times, times[1:])), default=None)


def wan_cut(lab, cen, plant, swap, preds, alarms, journal, ns_a, nss_b, length, recover):
    """site_a's WAN link cut for `length` s while its plant changes (`swap`), then healed: the
    recovery of its predictions, the alarm state in force at the centre again, site_b undisturbed."""
    t_cut = time.monotonic()
    lab.partition("site_a")
    swap()
    time.sleep(length)
    in_force = journal_state(journal)  # no transition is pending: the new plant's level is steady
    t_heal = time.monotonic()
    lab.heal("site_a")

    def fresh():
        sent = {e["k"] for e in plant["a"].of("sent") if e["t"] > t_heal}
        return [e for e in preds("plant_a", ns_a) if e["t"] > t_heal and k_of(e["speed"]) in sent]

    recovered = wait_until(lambda: fresh(), recover)
    t_first = fresh()[0]["t"] if recovered else None
    agreed = lambda: [e for e in alarms(cen, "plant_a", ns_a)
                      if e["t"] > t_heal and STATES[e["state"]] == in_force]
    wait_until(agreed, recover)
    got = agreed()
    during_b = {ns: longest_gap([e["t"] for e in preds("plant_b", ns) if t_cut - 1 <= e["t"] <= t_heal + 1])
                for ns in nss_b}
    s = {"recovery_s": round(t_first - t_heal, 3) if t_first else None,
         "alarm_in_force": in_force,
         "alarm_in_force_at_centre_s": round(got[0]["t"] - t_heal, 3) if got else None,
         "predictions_during_cut": len([e for e in preds("plant_a", ns_a) if t_cut + 1 < e["t"] < t_heal]),
         # The router closed site_a's session (the lease ran out): its graph tokens went away.
         "tokens_withdrawn": len([e for e in cen.of("token") if not e.get("put") and
                                  e.get("ns", "").startswith("/plant_a") and t_cut < e["t"] < t_heal]),
         "site_b_longest_gap_s": {ns: round(g, 3) if g else None for ns, g in during_b.items()}}
    s["ok"] = (t_first is not None and bool(got) and
               all(g is not None and g < 1.0 for g in during_b.values()))
    return s


def intruders(lab, python, router_ep, creds, cen, ns_a):
    """site_b's credentials publishing under plant_a, and a wrong password: neither gets through."""
    code = r"""
import json, sys, time, zenoh
ep, user, pw, key = sys.argv[1:5]
c = {"mode": "client", "connect": {"endpoints": [ep]}, "scouting": {"multicast": {"enabled": False}},
     "transport": {"auth": {"usrpwd": {"user": user, "password": pw}}}}
try:
    s = zenoh.open(zenoh.Config.from_json5(json.dumps(c)))
except Exception as e:
    print(json.dumps({"opened": False, "why": str(e)[:120]})); sys.exit(0)
p = s.declare_publisher(key)
time.sleep(1.0)
for i in range(10):
    p.put(b"\x00\x01\x00\x00intruder"); time.sleep(0.05)
time.sleep(1.0)
print(json.dumps({"opened": True}))
"""
    key = f"0/plant_a{ns_a}/gearbox_monitor/alarm/gearbox_monitor_msgs::msg::dds_::AlarmState_/RIHS01_intruder"
    n_before = len(cen.of("undecodable"))
    runs = {}
    for who, pw in (("plant_b", creds["plant_b"]), ("plant_a", "not-the-password")):
        r = lab.spawn("central", [python, "-c", code, router_ep, who, pw, key])
        out, _ = r.communicate(timeout=30)
        runs[who] = json.loads(out.strip().splitlines()[-1]) if out.strip() else None
    time.sleep(1.0)
    reached = [e for e in cen.of("undecodable")[n_before:] if "intruder" in e.get("key", "")]
    reached += [e for e in cen.of("alarm") if "intruder" in e.get("key", "")]
    s = {"plant_b_opened": (runs["plant_b"] or {}).get("opened"),
         "wrong_password_opened": (runs["plant_a"] or {}).get("opened"),
         "reached_the_centre": len(reached)}
    s["ok"] = s["plant_b_opened"] is True and s["wrong_password_opened"] is False and not reached
    return s


if __name__ == "__main__":
    sys.exit(main())
