#!/usr/bin/env python3
"""The central site of the Zenoh tests: what every plant's `gearbox_monitor uplink` relays, read back.

    central.py --connect tcp/10.77.20.1:7447 --user central --password … [--duration S] [--domain 0]

A Zenoh client of the central router (config/zenoh/router.json5, tests/net/zenoh_router.py) that
declares, on everything of the ROS domain (`<domain>/**`):
  - an AdvancedSubscriber with history (detect_late_publishers: it queries the cache of every
    AdvancedPublisher it discovers, so the latched alarm, alert and diagnosis in force arrive even
    if this central starts after them or reconnects) and recovery (heartbeat: a lost last sample
    is fetched again from the cache);
  - a liveliness subscriber, with history, on the rmw_zenoh graph `@ros2_lv/<domain>/**`.
The uplink's keys follow rmw_zenoh: <domain>/<site>/<namespace…>/<node>/<leaf>/<dds type>/<type hash>,
the payload is the ROS 2 serialized message (CDR little endian, encapsulation 00 01 00 00), the
attachment the zenoh-ext serialization of (i64 sequence number, i64 source timestamp [ns],
[u8; 16] gid) — the array with its length first, as every zenoh-ext sequence (a LEB128 16):
8 + 8 + 1 + 16 = 33 bytes. Each sample is decoded with rclpy.serialization into the
gearbox_monitor_msgs type its key names, after checking that the key's type hash is the type's
own (RIHS01, read from the type support gearbox_monitor_msgs was built with). Prints one JSON line
(flushed) per event, "t" being CLOCK_MONOTONIC [s]:
  {"ev": "ready", "zid": …, "hash_check": true}
  {"ev": "pred", "site": "plant_a", "ns": "/line1/gb01", "node": "gearbox_monitor", "speed": …,
   "channel": …, "mean": …, "seq": …, "src_ts": …, "gid": …, "key": …, "t": …}
   (ns: the namespace at the site, "/" for its root; seq, src_ts [ns], gid: the attachment's)
  {"ev": "alarm", "site", "ns", "node", "state", "decision", "asserted", "latched", "channel", "seq", …}
  {"ev": "alert", … "state", "decision", "channel", "change", "shift"}
  {"ev": "diagnosis", … "channel", "explained", "cause", "summary"}
  {"ev": "delete", "key": …}
  {"ev": "token", "kind": "NN"|"MP", "put": true|false, "key": …, "ns": …, "node": …[, "topic": …]}
   (ns, topic unmangled, with the site: "/plant_a/line1/gb01")
  {"ev": "miss", "source": …, "nb": …}       (samples the AdvancedSubscriber knows it lost)
  {"ev": "undecodable", "key": …, "why": …}  (counted, never fatal)
  {"ev": "end", "undecodable": n, "samples": n}  (at SIGTERM/SIGINT or after --duration)
Runs in a network namespace (`unshare --net`, tests/net/lab.py) like everything that opens sockets.
Needs gearbox_monitor_msgs on PYTHONPATH / LD_LIBRARY_PATH (tests/interop/build_msgs.sh; see
tests/net/zenoh_acl.py's msgs_env).
"""
import argparse
import ctypes
import glob
import importlib
import json
import os
import re
import signal
import sys
import threading
import time

import zenoh
from rclpy.serialization import deserialize_message
from zenoh import ext

CDR_LE = b"\x00\x01\x00\x00"
# leaf -> (event, gearbox_monitor_msgs type)
LEAVES = {"prediction": ("pred", "Prediction"), "alarm": ("alarm", "AlarmState"),
          "alert": ("alert", "Alert"), "diagnosis": ("diagnosis", "Diagnosis")}
DDS_TYPE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)::msg::dds_::([A-Za-z_][A-Za-z0-9_]*)_$")

_out = threading.Lock()


def emit(**kw):
    kw["t"] = time.monotonic()
    line = json.dumps(kw)
    with _out:
        sys.stdout.write(line + "\n")
        sys.stdout.flush()


class _TypeHash(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint8), ("value", ctypes.c_uint8 * 32)]


class _MessageTypeSupport(ctypes.Structure):
    # rosidl_message_type_support_t (rosidl_runtime_c/message_type_support_struct.h, Iron and
    # later): identifier, data, handle function, then get_type_hash_func.
    _fields_ = [("typesupport_identifier", ctypes.c_char_p), ("data", ctypes.c_void_p),
                ("func", ctypes.c_void_p), ("get_type_hash_func", ctypes.c_void_p),
                ("get_type_description_func", ctypes.c_void_p),
                ("get_type_description_sources_func", ctypes.c_void_p)]


def type_hash(cls):
    """The RIHS01 hash of a generated message class, as its type support gives it to the RMW (what
    rmw_zenoh puts in keys). rclpy has no call for a class's hash (only the graph's TypeHash of
    other endpoints), so it is read through the class's type-support capsule; failing that, from
    the type description JSON rosidl installed beside the package (share/<pkg>/msg/<Type>.json).
    None if neither is available (then the key's hash is not checked)."""
    try:
        meta = cls.__class__
        if meta._TYPE_SUPPORT is None:
            meta.__import_type_support__()
        capsule = meta._TYPE_SUPPORT
        api = ctypes.pythonapi
        api.PyCapsule_GetName.restype = ctypes.c_char_p
        api.PyCapsule_GetName.argtypes = [ctypes.py_object]
        api.PyCapsule_GetPointer.restype = ctypes.c_void_p
        api.PyCapsule_GetPointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
        ptr = api.PyCapsule_GetPointer(capsule, api.PyCapsule_GetName(capsule))
        ts = _MessageTypeSupport.from_address(ptr)
        if ts.get_type_hash_func:
            get = ctypes.CFUNCTYPE(ctypes.POINTER(_TypeHash), ctypes.c_void_p)(ts.get_type_hash_func)
            h = get(ptr).contents
            if h.version == 1:
                return "RIHS01_" + bytes(h.value).hex()
    except Exception:  # noqa: BLE001  (fall back to the JSON)
        pass
    pkg, name = cls.__module__.split(".")[0], cls.__name__
    pkg_dir = os.path.dirname(importlib.import_module(pkg).__file__)  # <prefix>/lib/python3.X/site-packages/<pkg>
    prefix = os.path.abspath(os.path.join(pkg_dir, "..", "..", "..", ".."))
    for path in glob.glob(os.path.join(prefix, "share", pkg, "msg", f"{name}.json")):
        with open(path) as f:
            for h in json.load(f).get("type_hashes", []):
                if h.get("type_name") == f"{pkg}/msg/{name}":
                    return h["hash_string"]
    return None


class Undecodable(Exception):
    pass


def attachment(sample):
    """(sequence number, source timestamp [ns], gid hex) from rmw_zenoh's attachment."""
    if sample.attachment is None:
        raise Undecodable("no attachment")
    raw = sample.attachment.to_bytes()
    # 8 + 8 bytes of i64 LE, then the [u8; 16] as a zenoh-ext sequence: LEB128 length 16, 16 bytes.
    if len(raw) != 33 or raw[16] != 16:
        raise Undecodable(f"attachment of {len(raw)} bytes is not (i64, i64, [u8; 16]): {raw.hex()}")
    try:
        seq, ts, gid = ext.z_deserialize(tuple[ext.Int64, ext.Int64, bytes], sample.attachment)
    except ext.ZDeserializeError as e:
        raise Undecodable(f"attachment: {e}") from None
    return int(seq), int(ts), gid.hex()


class Decoder:
    def __init__(self, domain):
        self.domain = domain
        self.hashes = {}      # class -> RIHS01 string or None
        self.hash_check = True
        self.undecodable = 0
        self.samples = 0

    def msg_class(self, pkg, name):
        try:
            cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
        except (ImportError, AttributeError):
            raise Undecodable(f"no message type {pkg}/msg/{name} here") from None
        if cls not in self.hashes:
            self.hashes[cls] = type_hash(cls)
        return cls

    def on_sample(self, sample):
        key = str(sample.key_expr)
        try:
            self.decode(sample, key)
        except Undecodable as e:
            self.undecodable += 1
            emit(ev="undecodable", key=key, why=str(e))
        except Exception as e:  # noqa: BLE001  (anything else is undecodable too, never fatal)
            self.undecodable += 1
            emit(ev="undecodable", key=key, why=f"{type(e).__name__}: {e}")

    def decode(self, sample, key):
        self.samples += 1
        c = key.split("/")
        if len(c) < 6 or c[0] != self.domain:
            raise Undecodable("not <domain>/<site>/[<namespace>/]<node>/<leaf>/<dds type>/<type hash>")
        site, (node, leaf, dds_type, key_hash) = c[1], c[-4:]
        ns = "/" + "/".join(c[2:-4])
        if sample.kind == zenoh.SampleKind.DELETE:
            emit(ev="delete", key=key)
            return
        if leaf not in LEAVES:
            raise Undecodable(f"unknown leaf {leaf!r}")
        ev, expected = LEAVES[leaf]
        m = DDS_TYPE.match(dds_type)
        if not m:
            raise Undecodable(f"not a DDS type name: {dds_type!r}")
        pkg, name = m.groups()
        if (pkg, name) != ("gearbox_monitor_msgs", expected):
            raise Undecodable(f"{leaf} carries {pkg}/msg/{name}, not gearbox_monitor_msgs/msg/{expected}")
        cls = self.msg_class(pkg, name)
        own = self.hashes[cls]
        if own is None:
            self.hash_check = False
        elif key_hash != own:
            raise Undecodable(f"type hash {key_hash} is not {pkg}/msg/{name}'s {own}")
        seq, src_ts, gid = attachment(sample)
        raw = sample.payload.to_bytes()
        if raw[:4] != CDR_LE:
            raise Undecodable(f"not CDR little endian: encapsulation {raw[:4].hex()}")
        msg = deserialize_message(raw, cls)
        common = {"site": site, "ns": ns, "node": node, "seq": seq, "src_ts": src_ts, "gid": gid, "key": key}
        if ev == "pred":
            emit(ev=ev, **common, speed=msg.shaft_speed, channel=msg.channel, mean=msg.mean,
                 upper=msg.upper, in_range=msg.in_range)
        elif ev == "alarm":
            emit(ev=ev, **common, state=int(msg.state), decision=int(msg.decision),
                 asserted=bool(msg.asserted), latched=bool(msg.latched), channel=msg.channel)
        elif ev == "alert":
            emit(ev=ev, **common, state=int(msg.state), decision=int(msg.decision),
                 channel=msg.channel, change=msg.change, shift=msg.shift)
        else:
            emit(ev=ev, **common, channel=msg.channel, explained=bool(msg.explained),
                 cause=msg.hypotheses[0].name if msg.hypotheses else None, summary=msg.summary)


def unmangle(chunk):
    return chunk.replace("%", "/")


def on_token(sample):
    """rmw_zenoh's graph: @ros2_lv/<domain>/<zid>/<nid>/<id>/<kind>/<enclave>/<ns>/<node>[/<topic>/…]."""
    key = str(sample.key_expr)
    c = key.split("/")
    ev = {"ev": "token", "kind": c[5] if len(c) > 5 else None,
          "put": sample.kind == zenoh.SampleKind.PUT, "key": key}
    if len(c) > 8:
        ev.update(ns=unmangle(c[7]), node=c[8])
    if len(c) > 9:
        ev["topic"] = unmangle(c[9])
    emit(**ev)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", action="append", default=[],
                    help="the router's endpoint (repeatable); default tcp/127.0.0.1:7447")
    ap.add_argument("--user", default="central")
    ap.add_argument("--password", default=os.environ.get("GEARBOX_ZENOH_PASSWORD"),
                    help="default: $GEARBOX_ZENOH_PASSWORD; none: no credentials")
    ap.add_argument("--domain", default=os.environ.get("ROS_DOMAIN_ID", "0"))
    ap.add_argument("--duration", type=float, default=3600.0)
    args = ap.parse_args()

    conf = {"mode": "client", "connect": {"endpoints": args.connect or ["tcp/127.0.0.1:7447"]},
            "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}}}
    if args.user and args.password is not None:
        conf["transport"] = {"auth": {"usrpwd": {"user": args.user, "password": args.password}}}
    zenoh.init_log_from_env_or("error")
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    dec = Decoder(args.domain)
    try:
        for _, name in LEAVES.values():  # the types and their hashes once, before any sample
            dec.msg_class("gearbox_monitor_msgs", name)
    except Undecodable as e:
        raise SystemExit(f"central.py: {e} (gearbox_monitor_msgs on PYTHONPATH? tests/interop/build_msgs.sh)")
    dec.hash_check = all(h is not None for h in dec.hashes.values())
    session = zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))
    sub = ext.declare_advanced_subscriber(
        session, f"{args.domain}/**", dec.on_sample,
        history=ext.HistoryConfig(detect_late_publishers=True),
        recovery=ext.RecoveryConfig(heartbeat=True))
    misses = sub.sample_miss_listener(lambda m: emit(ev="miss", source=str(m.source), nb=m.nb))
    tokens = session.liveliness().declare_subscriber(f"@ros2_lv/{args.domain}/**", on_token, history=True)
    emit(ev="ready", zid=str(session.zid()), hash_check=dec.hash_check)
    stop.wait(args.duration)
    emit(ev="end", undecodable=dec.undecodable, samples=dec.samples)
    tokens.undeclare()
    misses.undeclare()
    sub.undeclare()
    session.close()


if __name__ == "__main__":
    main()
