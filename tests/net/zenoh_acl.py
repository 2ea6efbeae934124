#!/usr/bin/env python3
"""Does the central router's configuration (config/zenoh/router.json5) keep every site to its own keys?

    unshare --net sh -c 'ip link set lo up; exec python tests/net/zenoh_acl.py'

Starts tests/net/zenoh_router.py with the configuration on 127.0.0.1 (it must run in a network
namespace of its own, as above, where nothing else listens) and, as Zenoh clients with the
passwords of the configuration's dictionary (config/zenoh/users.txt), checks:
  auth      a wrong password, an unknown user and no credentials at all are refused
  spoof     a client logged in as plant_b cannot put under 0/plant_a/** (a central subscriber does
            not receive it) nor declare plant_a's graph or publisher-detection tokens, while its
            own puts and tokens, and plant_a's, arrive (to a liveliness subscriber and to a
            liveliness query); plant_a cannot declare the graph tokens of a namespace that merely
            begins with its name (/plant_ab)
  readonly  a client logged in as central cannot put or delete (under 0/plant_a/** or
            elsewhere), declare a liveliness token or answer a query: another central receives
            none of it
  latched   an AdvancedPublisher as plant_a (cache 1, publisher detection, sporadic heartbeat 1 s:
            what the uplink declares for the latched alarm, alert and diagnosis) that published two
            samples before any central existed: a late-joining AdvancedSubscriber with history
            gets the last one only (the alarm state in force), a newer one live, the publisher's
            detection token and heartbeat arrive, and a second central, started after the first
            closed (a reconnection), gets the newest; a plant_b AdvancedPublisher on the same key,
            which published first, reaches none of them
  restart   the router restarts while plant_a's alarm changes: the central, subscribed throughout,
            gets the state that changed while the router was down once both have reconnected
  central   tests/net/central.py, started after a stand-in uplink (plant_a: an AdvancedPublisher of
            an AlarmState, a publisher of Predictions, rmw_zenoh's graph tokens, and two samples
            it cannot decode), prints the alarm in force, the predictions with their sequence
            numbers, the tokens, and counts the two undecodable samples without stopping
            (needs gearbox_monitor_msgs, tests/interop/build_msgs.sh; --skip-central without)
Every rule of the configuration is needed by one of these: without it a check fails (and with
any rule loosened, one of the refusals does).
With Python zenoh's AdvancedPublisher standing in for the Rust uplink. Prints one JSON object
(every check's findings, "passed"); exit 1 on any failure. --config runs the same checks on
another configuration (e.g. a loosened copy, to see the checks fail).
"""
import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
from lab import Peer, msgs_env, wait_until  # noqa: E402

SETTLE = 1.5   # how long to wait for something that must not arrive [s]
ARRIVE = 5.0   # how long something that must arrive may take [s]
ALARM_HASH = "RIHS01_" + "0" * 64   # the type-hash chunk of the keys of the ACL checks (arbitrary)


# The message libraries must be on LD_LIBRARY_PATH before the process starts: re-exec once.
if __name__ == "__main__" and "--skip-central" not in sys.argv and not os.environ.get("_ZENOH_ACL_ENV"):
    _env = msgs_env()
    if _env:
        os.execve(sys.executable, [sys.executable] + sys.argv,
                  {**os.environ, **_env, "_ZENOH_ACL_ENV": "1"})

import zenoh  # noqa: E402
from zenoh import ext  # noqa: E402


class Local:
    """What lab.Peer needs of a Lab, for processes in this namespace."""

    def spawn(self, _host, argv, env=None, **kw):
        return subprocess.Popen(list(argv), env={**os.environ, **(env or {})},
                                stdout=subprocess.PIPE, text=True, bufsize=1, **kw)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def passwords(path):
    out = {}
    with open(path) as f:
        for line in f:
            if ":" in line:
                user, pw = line.strip().split(":", 1)
                out[user.strip()] = pw.strip()
    return out


class Sites:
    """Opens Zenoh clients of the router at `endpoint`; closes them all at the end."""

    def __init__(self, endpoint, pw):
        self.endpoint, self.pw, self.sessions = endpoint, pw, []

    def open(self, user, password=None):
        conf = {"mode": "client", "connect": {"endpoints": [self.endpoint]},
                "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}}}
        if user is not None:
            conf["transport"] = {"auth": {"usrpwd": {
                "user": user, "password": self.pw.get(user, "x") if password is None else password}}}
        s = zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))
        self.sessions.append(s)
        return s

    def refused(self, user, password=None):
        """True if the router refuses the session (zenoh.open fails)."""
        try:
            s = self.open(user, password)
        except zenoh.ZError:
            return True
        s.close()
        return False

    def close(self):
        for s in self.sessions:
            try:
                s.close()
            except zenoh.ZError:
                pass


class Collector:
    """Keys (and payloads) of what a subscriber or liveliness subscriber received."""

    def __init__(self):
        self.got = []

    def __call__(self, sample):
        self.got.append((str(sample.key_expr), sample.payload.to_bytes(), sample.kind == zenoh.SampleKind.PUT))

    def keys(self):
        return [k for k, _, _ in self.got]

    def payloads(self, key=None):
        return [p for k, p, _ in self.got if key is None or k == key]


def data_key(site, leaf="prediction", ns="line1/gb01", type_name="Prediction", hash_=ALARM_HASH):
    """The uplink's key of node gearbox_monitor at namespace /<ns> of `site` ("": its root)."""
    return "/".join(c for c in ("0", site, ns, "gearbox_monitor", leaf,
                                f"gearbox_monitor_msgs::msg::dds_::{type_name}_", hash_) if c)


def graph_key(zid, ns, kind="NN", topic=None):
    """An rmw_zenoh graph token of node gearbox_monitor at namespace `ns` (and of its publisher of
    `topic`)."""
    mangled = ns.replace("/", "%")
    key = f"@ros2_lv/0/{zid}/0/{11 if kind == 'MP' else 0}/{kind}/%/{mangled}/gearbox_monitor"
    if kind == "MP":
        key += (f"/{topic.replace('/', '%')}/gearbox_monitor_msgs::msg::dds_::AlarmState_/"
                f"{ALARM_HASH}/1:2:1,1:,:,:,,")
    return key


def rmw_attachment(seq, gid=bytes(range(16))):
    """What rmw_zenoh attaches to a sample: zenoh-ext (i64 seq, i64 source timestamp [ns], [u8; 16] gid)."""
    return ext.z_serialize((ext.Int64(seq), ext.Int64(time.time_ns()), gid))


def check_auth(sites):
    r = {"wrong_password_refused": sites.refused("plant_a", "not-the-password"),
         "unknown_user_refused": sites.refused("intruder", "whatever"),
         "no_credentials_refused": sites.refused(None),
         "right_password_accepted": not sites.refused("plant_a")}
    r["passed"] = all(r.values())
    return r


def check_spoof(sites):
    central = sites.open("central")
    data, tokens = Collector(), Collector()
    central.declare_subscriber("0/**", data)
    central.liveliness().declare_subscriber("@ros2_lv/0/**", tokens)
    central.liveliness().declare_subscriber("0/**/@adv/**", tokens)
    b, a = sites.open("plant_b"), sites.open("plant_a")
    time.sleep(0.5)
    forged_token = graph_key(b.zid(), "/plant_a/line1/gb01")
    forged_adv = data_key("plant_a", "alarm", type_name="AlarmState") + f"/@adv/pub/{b.zid()}/1/_"
    forged_prefix = graph_key(a.zid(), "/plant_ab/line1")
    own_b, own_a_root = graph_key(b.zid(), "/plant_b/line1/gb01"), graph_key(a.zid(), "/plant_a")
    held = [b.liveliness().declare_token(k) for k in (forged_token, forged_adv)]
    held.append(a.liveliness().declare_token(forged_prefix))
    # Declared publishers, as the uplink's (they send only once they know of the central's
    # subscription, so the drop is the router's), and a plain put.
    spoof = b.declare_publisher(data_key("plant_a"))
    own_b_pub, own_a_pub = b.declare_publisher(data_key("plant_b")), a.declare_publisher(data_key("plant_a"))
    time.sleep(0.5)
    spoof.put(b"spoof", attachment=rmw_attachment(1))
    b.put(data_key("plant_a", ns="line9"), b"spoof")
    b.put("0/central/anything", b"spoof")
    held += [b.liveliness().declare_token(own_b), a.liveliness().declare_token(own_a_root)]
    own_b_pub.put(b"own", attachment=rmw_attachment(1))
    own_a_pub.put(b"own", attachment=rmw_attachment(1))
    arrived = wait_until(lambda: data_key("plant_b") in data.keys() and data_key("plant_a") in data.keys()
                         and {own_b, own_a_root} <= set(tokens.keys()), ARRIVE)
    time.sleep(SETTLE)
    # The graph as a snapshot (a liveliness query), by a central without a liveliness subscriber
    # (a session that has one answers from what it holds): the same tokens.
    fresh = sites.open("central")
    snapshot = sorted({str(rep.ok.key_expr) for rep in fresh.liveliness().get("@ros2_lv/0/**", timeout=SETTLE)
                       if rep.ok is not None})
    r = {"own_puts_and_tokens_arrived": arrived,
         "graph_query_answered": snapshot == sorted([own_b, own_a_root]),
         "plant_b_put_under_plant_a_dropped": b"spoof" not in data.payloads(),
         "plant_b_put_elsewhere_dropped": "0/central/anything" not in data.keys(),
         "plant_b_graph_token_of_plant_a_dropped": forged_token not in tokens.keys(),
         "plant_b_adv_token_of_plant_a_dropped": forged_adv not in tokens.keys(),
         "plant_a_graph_token_of_plant_ab_dropped": forged_prefix not in tokens.keys(),
         "received": sorted(set(data.keys())), "tokens": sorted(set(tokens.keys())), "graph": snapshot}
    r["passed"] = all(v for k, v in r.items() if k not in ("received", "tokens", "graph"))
    for x in held + [spoof, own_b_pub, own_a_pub]:
        x.undeclare()
    return r


def check_readonly(sites):
    reader, writer, a = sites.open("central"), sites.open("central"), sites.open("plant_a")
    data, tokens = Collector(), Collector()
    reader.declare_subscriber("0/**", data)
    reader.liveliness().declare_subscriber("@ros2_lv/0/**", tokens)
    time.sleep(0.5)
    token = graph_key(writer.zid(), "/plant_a/line1/gb01")
    held = writer.liveliness().declare_token(token)
    queryable = writer.declare_queryable("0/plant_a/**", lambda q: q.reply(q.key_expr, b"forged"))
    # Plain puts: a session sends them to the router whether or not it knows of a subscriber (a
    # declared publisher of central's would not: no subscription is ever declared to central).
    writer.put(data_key("plant_a"), b"from-central", attachment=rmw_attachment(1))
    writer.put("0/central/status", b"from-central")
    writer.delete(data_key("plant_a", "alarm", type_name="AlarmState"))
    a.put(data_key("plant_a"), b"control", attachment=rmw_attachment(1))
    arrived = wait_until(lambda: b"control" in data.payloads(), ARRIVE)
    time.sleep(0.5)
    replies = [rep for rep in reader.get(data_key("plant_a"), timeout=SETTLE) if rep.ok is not None]
    time.sleep(SETTLE)
    r = {"control_arrived": arrived,
         "central_puts_dropped": b"from-central" not in data.payloads(),
         "central_delete_dropped": all(put for _, _, put in data.got),
         "central_token_dropped": token not in tokens.keys(),
         "central_replies_dropped": not replies,
         "received": sorted(set(data.keys()))}
    r["passed"] = all(v for k, v in r.items() if k != "received")
    held.undeclare()
    queryable.undeclare()
    return r


def advanced_publisher(session, key):
    """What the uplink declares for a latched topic (rmw_zenoh's TRANSIENT_LOCAL, depth 1)."""
    return ext.declare_advanced_publisher(
        session, key, cache=ext.CacheConfig(max_samples=1), publisher_detection=True,
        sample_miss_detection=ext.MissDetectionConfig(heartbeat=None, sporadic_heartbeat=1.0))


def late_subscriber(session, key, cb):
    """The central site's: history of late publishers, recovery by heartbeat."""
    return ext.declare_advanced_subscriber(
        session, key, cb, history=ext.HistoryConfig(detect_late_publishers=True),
        recovery=ext.RecoveryConfig(periodic_queries=None, heartbeat=True))


def check_latched(sites):
    key = data_key("plant_a", "alarm", type_name="AlarmState")
    b = sites.open("plant_b")
    forged = advanced_publisher(b, key)
    forged.put(b"forged-state", attachment=rmw_attachment(1))
    a = sites.open("plant_a")
    pub = advanced_publisher(a, key)
    pub.put(b"state-1", attachment=rmw_attachment(1))
    pub.put(b"state-2", attachment=rmw_attachment(2))
    time.sleep(1.0)
    first = sites.open("central")
    got, publishers, beats = Collector(), Collector(), Collector()
    t0 = time.monotonic()
    sub = late_subscriber(first, "0/**", got)
    history = wait_until(lambda: got.payloads(key), ARRIVE)
    t_history = time.monotonic() - t0
    # What the AdvancedSubscriber's detection and recovery rest on: the publisher's liveliness
    # token (<key>/@adv/pub/<zid>/<eid>/_) and its heartbeat (the last sequence number, on the
    # same key, sent within a period after a publication).
    detector = sub.detect_publishers(publishers, history=True)
    first.declare_subscriber(f"{key}/@adv/pub/**", beats)
    time.sleep(SETTLE)
    pub.put(b"state-3", attachment=rmw_attachment(3))
    live = wait_until(lambda: b"state-3" in got.payloads(key), ARRIVE)
    beat = wait_until(lambda: beats.got, ARRIVE)
    time.sleep(SETTLE)
    detector.undeclare()
    sub.undeclare()
    first.close()
    again = sites.open("central")
    got2 = Collector()
    sub2 = late_subscriber(again, "0/**", got2)
    reconnect = wait_until(lambda: got2.payloads(key), ARRIVE)
    time.sleep(SETTLE)
    r = {"history_s": round(t_history, 3) if history else None,
         "first_received": [p.decode() for p in got.payloads(key)],
         "reconnected_received": [p.decode() for p in got2.payloads(key)]}
    r["in_force_then_live"] = r["first_received"] == ["state-2", "state-3"]
    r["reconnect_gets_newest"] = r["reconnected_received"] == ["state-3"]
    r["plant_b_forgery_dropped"] = b"forged-state" not in got.payloads() + got2.payloads()
    r["publishers_detected"] = sorted({k.split("/@adv/")[1].split("/")[1] for k in publishers.keys()})
    r["publisher_detected"] = r["publishers_detected"] == [str(a.zid())]
    r["heartbeat_seqs"] = [int(ext.z_deserialize(ext.UInt32, zenoh.ZBytes(p))) for p in beats.payloads()]
    r["heartbeat_received"] = bool(beat) and 2 in r["heartbeat_seqs"]  # state-3 is the third sample
    r["passed"] = bool(history and live and reconnect and r["in_force_then_live"] and r["reconnect_gets_newest"]
                       and r["plant_b_forgery_dropped"] and r["publisher_detected"] and r["heartbeat_received"])
    sub2.undeclare()
    pub.undeclare()
    forged.undeclare()
    return r


def check_restart(sites, router):
    """The central router restarts while plant_a's alarm changes: once both have reconnected, the
    central, which was subscribed throughout, must get the state that changed while it was away
    (detect_late_publishers: the publisher's token comes back, its cache is queried)."""
    key = data_key("plant_a", "alarm", ns="line2/gb07", type_name="AlarmState")
    central, a = sites.open("central"), sites.open("plant_a")
    got = Collector()
    sub = late_subscriber(central, "0/**", got)
    pub = advanced_publisher(a, key)
    time.sleep(0.5)
    pub.put(b"before", attachment=rmw_attachment(1))
    before = wait_until(lambda: b"before" in got.payloads(key), ARRIVE)
    router.stop()
    time.sleep(1.0)
    pub.put(b"while-down", attachment=rmw_attachment(2))
    t_down = time.monotonic()
    router.start()
    after = wait_until(lambda: b"while-down" in got.payloads(key), 30)
    r = {"before_received": before, "recovered": after,
         "recovery_s": round(time.monotonic() - t_down, 3) if after else None,
         "received": [p.decode() for p in got.payloads(key)]}
    r["passed"] = bool(before and after) and r["received"] == ["before", "while-down"]
    sub.undeclare()
    pub.undeclare()
    return r


def check_central(sites, endpoint, pw, python, logdir):
    """central.py against a stand-in uplink of plant_a that started first."""
    from gearbox_monitor_msgs.msg import AlarmState, Alert, Diagnosis, DiagnosisHypothesis, Prediction
    from rclpy.serialization import serialize_message

    import central
    ah, ph = central.type_hash(AlarmState), central.type_hash(Prediction)
    latched = []
    a = sites.open("plant_a")
    ns = "/plant_a/line1/gb01"
    alarm_key = data_key("plant_a", "alarm", type_name="AlarmState", hash_=ah)
    pred_key = data_key("plant_a", "prediction", type_name="Prediction", hash_=ph)
    tokens = [a.liveliness().declare_token(graph_key(a.zid(), ns)),
              a.liveliness().declare_token(graph_key(a.zid(), ns, "MP", ns + "/gearbox_monitor/alarm"))]
    alarm = advanced_publisher(a, alarm_key)
    alarm.put(serialize_message(AlarmState(state=AlarmState.STATE_PENDING, channel="measured")),
              attachment=rmw_attachment(1))
    alarm.put(serialize_message(AlarmState(state=AlarmState.STATE_ACTIVE, asserted=True,
                                           decision=AlarmState.DECISION_EVALUATED, channel="measured")),
              attachment=rmw_attachment(2))
    # An alert and a diagnosis of the same gearbox, latched like the alarm.
    for leaf, msg in (("alert", Alert(state=Alert.STATE_UP, channel="measured", change=0.25)),
                      ("diagnosis", Diagnosis(channel="measured", explained=True, summary="mesh stiffness -8 %",
                                              hypotheses=[DiagnosisHypothesis(name="mesh_stiffness")]))):
        p = advanced_publisher(a, data_key("plant_a", leaf, type_name=type(msg).__name__,
                                           hash_=central.type_hash(type(msg))))
        p.put(serialize_message(msg), attachment=rmw_attachment(1))
        latched.append(p)
    preds = a.declare_publisher(pred_key, congestion_control=zenoh.CongestionControl.DROP,
                                reliability=zenoh.Reliability.RELIABLE)
    # A node at the site's root namespace: 0/plant_a/gearbox_monitor/…
    root_preds = a.declare_publisher(data_key("plant_a", "prediction", ns="", type_name="Prediction", hash_=ph))
    time.sleep(1.0)
    log = open(os.path.join(logdir, "central.log"), "w")
    c = Peer(Local(), "central", [python, os.path.join(HERE, "central.py"), "--connect", endpoint,
                                  "--user", "central"],
             env={"GEARBOX_ZENOH_PASSWORD": pw["central"]}, stderr=log)
    try:
        ready = wait_until(lambda: c.of("ready"), 20)
        got_alarm = wait_until(lambda: c.of("alarm"), ARRIVE)
        for k in range(1, 11):
            preds.put(serialize_message(Prediction(shaft_speed=590.0 + 0.001 * k, channel="measured")),
                      attachment=rmw_attachment(k))
            time.sleep(0.05)
        # Two samples it cannot decode: a wrong type hash, and a payload that is not CDR.
        a.put(data_key("plant_a", "prediction", type_name="Prediction", hash_=ALARM_HASH),
              serialize_message(Prediction()), attachment=rmw_attachment(11))
        a.put(pred_key, b"\x00\x01\x00\x00junk", attachment=rmw_attachment(12))
        preds.put(serialize_message(Prediction(shaft_speed=600.0, channel="measured")),
                  attachment=rmw_attachment(13))
        root_preds.put(serialize_message(Prediction(shaft_speed=601.0)), attachment=rmw_attachment(1))
        wait_until(lambda: {600.0, 601.0} <= {e["speed"] for e in c.of("pred")} and len(c.of("undecodable")) >= 2
                   and len({e["kind"] for e in c.of("token")}) == 2 and c.of("alert") and c.of("diagnosis"),
                   ARRIVE)
        c.proc.terminate()
        c.proc.wait(10)
        time.sleep(0.2)
        alarms = c.of("alarm")
        pred_events = [e for e in c.of("pred") if e["ns"] == "/line1/gb01"]
        root = [e for e in c.of("pred") if e["ns"] == "/"]
        end = (c.of("end") or [{}])[0]
        r = {"ready": bool(ready), "hash_check": bool(ready and c.of("ready")[0].get("hash_check")),
             "alarms": [{k: e[k] for k in ("site", "ns", "state", "asserted", "seq")} for e in alarms],
             "pred_seqs": [e["seq"] for e in pred_events],
             "tokens": sorted({(e["kind"], e.get("ns")) for e in c.of("token") if e["put"]}),
             "undecodable": [e["why"] for e in c.of("undecodable")], "end": end,
             "alert": [{k: e[k] for k in ("state", "change", "seq")} for e in c.of("alert")],
             "diagnosis": [{k: e[k] for k in ("explained", "cause", "summary")} for e in c.of("diagnosis")],
             "root_ns": [{k: e[k] for k in ("site", "ns", "node", "speed")} for e in root]}
        r["alert_and_diagnosis"] = (r["alert"] == [{"state": Alert.STATE_UP, "change": 0.25, "seq": 1}] and
                                    r["diagnosis"] == [{"explained": True, "cause": "mesh_stiffness",
                                                        "summary": "mesh stiffness -8 %"}])
        r["root_namespace"] = r["root_ns"] == [{"site": "plant_a", "ns": "/", "node": "gearbox_monitor",
                                               "speed": 601.0}]
        r["alarm_in_force_first"] = bool(got_alarm and alarms and alarms[0]["state"] == AlarmState.STATE_ACTIVE
                                         and alarms[0]["seq"] == 2 and alarms[0]["ns"] == "/line1/gb01")
        r["predictions_in_order"] = r["pred_seqs"] == list(range(1, 11)) + [13]
        r["tokens_seen"] = [tuple(x) for x in r["tokens"]] == [("MP", ns), ("NN", ns)]
        r["undecodable_counted"] = end.get("undecodable") == 2 and len(r["undecodable"]) == 2
        r["passed"] = all(r[k] for k in ("ready", "hash_check", "alarm_in_force_first", "predictions_in_order",
                                         "tokens_seen", "undecodable_counted", "alert_and_diagnosis",
                                         "root_namespace"))
    finally:
        c.stop()
        log.close()
        for p in [alarm, preds, root_preds] + latched:
            p.undeclare()
        for t in tokens:
            t.undeclare()
    return r


class Router:
    """tests/net/zenoh_router.py with the configuration under test, on `endpoint`; restartable."""

    def __init__(self, args, endpoint, users, logdir):
        self.argv = [args.python, os.path.join(HERE, "zenoh_router.py"), "--config", args.config,
                     "--listen", endpoint] + (["--users", users] if args.users else [])
        self.log = open(os.path.join(logdir, "router.log"), "w")
        self.peer = None

    def start(self):
        self.peer = Peer(Local(), "router", self.argv, stderr=self.log)
        if not wait_until(lambda: self.peer.of("ready"), 20):
            raise SystemExit(f"the router did not start (see {self.log.name})")
        return self.peer.of("ready")[0]["zid"]

    def stop(self):
        if self.peer:
            self.peer.stop()
            self.peer = None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default=os.path.join(REPO, "config", "zenoh", "router.json5"))
    ap.add_argument("--users", help="the dictionary (default: the configuration's)")
    ap.add_argument("--python", default=sys.executable,
                    help="Python with zenoh (and rclpy) for the router and central.py")
    ap.add_argument("--checks", default="auth,spoof,readonly,latched,restart,central")
    ap.add_argument("--skip-central", action="store_true",
                    help="without gearbox_monitor_msgs: no central.py check")
    args = ap.parse_args()
    checks = [c for c in args.checks.split(",") if c and not (args.skip_central and c == "central")]

    zenoh.init_log_from_env_or("off")
    logdir = tempfile.mkdtemp(prefix="gearbox-zenoh-acl-")
    users = args.users
    if users is None:
        # The configuration's dictionary (config/zenoh/users.txt if it has none: the clients'
        # passwords, for a configuration without authentication).
        conf = zenoh.Config.from_file(args.config)
        users = json.loads(conf.get_json("transport/auth/usrpwd/dictionary_file")) or "config/zenoh/users.txt"
        users = users if os.path.isabs(users) else os.path.join(REPO, users)
    pw = passwords(users)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    result = {"config": args.config, "endpoint": endpoint, "logs": logdir, "checks": {}}
    router = Router(args, endpoint, users, logdir)
    sites = Sites(endpoint, pw)
    try:
        result["router_zid"] = router.start()
        for name in checks:
            try:
                if name == "central":
                    if msgs_env() is None:
                        raise RuntimeError("no gearbox_monitor_msgs (tests/interop/build_msgs.sh); --skip-central")
                    r = check_central(sites, endpoint, pw, args.python, logdir)
                elif name == "restart":
                    r = check_restart(sites, router)
                else:
                    r = globals()[f"check_{name}"](sites)
            except (zenoh.ZError, RuntimeError) as e:  # e.g. a session the router should have accepted
                r = {"passed": False, "error": str(e)}
            result["checks"][name] = r
    finally:
        sites.close()
        router.stop()
        router.log.close()
    result["passed"] = bool(checks) and all(c.get("passed") for c in result["checks"].values())
    print(json.dumps(result, indent=1))
    return 0 if result["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
