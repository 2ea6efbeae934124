#!/usr/bin/env python3
"""rclpy (FastDDS, PyPI ros-jazzy-* wheels) reads the node's type hashes and type descriptions.

The Rust test (tests/it/node/type_hashes.rs) starts the node. This peer:
1. reads, from rclpy's graph (what `ros2 topic info -v` prints), the type hash of the node's
   publishers and subscriptions on its topics, on the standard ones and on a service's request
   and reply topics;
2. calls GM_NODE/get_type_description (type_description_interfaces/srv/GetTypeDescription) for
   the hash it saw on the prediction topic, with the sources, and for a type the node does not use;
3. reads the lifespan of the node's /rosout writer (rcl's: 10 s).
Prints one JSON line with what it saw.
"""
import json
import os
import sys
import time

import rclpy
from type_description_interfaces.srv import GetTypeDescription

NODE = os.environ.get("GM_NODE", "/gearbox_monitor")


def fail(what):
    print(f"rclpy: {what}", file=sys.stderr)
    sys.exit(1)


def individual(t):
    return {
        "type_name": t.type_name,
        "fields": [{
            "name": f.name,
            "type": {
                "type_id": f.type.type_id,
                "capacity": f.type.capacity,
                "string_capacity": f.type.string_capacity,
                "nested_type_name": f.type.nested_type_name,
            },
            "default_value": f.default_value,
        } for f in t.fields],
    }


def main():
    rclpy.init()
    node = rclpy.create_node("rclpy_type_hash_peer")
    endpoints = {
        # (what, topic, no_mangle)
        "prediction": ("pub", f"{NODE}/prediction", False),
        "alarm": ("pub", f"{NODE}/alarm", False),
        "diagnostics": ("pub", "/diagnostics", False),
        "rosout": ("pub", "/rosout", False),
        "parameter_events": ("pub", "/parameter_events", False),
        "shaft_speed": ("sub", "/shaft_speed", False),
        "acknowledge": ("sub", f"{NODE}/acknowledge", False),
        "get_parameters_request": ("sub", f"rq{NODE}/get_parametersRequest", True),
        "get_parameters_reply": ("pub", f"rr{NODE}/get_parametersReply", True),
        "get_type_description_request":
            ("sub", f"rq{NODE}/get_type_descriptionRequest", True),
    }

    def seen():
        out = {}
        for key, (kind, topic, no_mangle) in endpoints.items():
            get = (node.get_publishers_info_by_topic if kind == "pub"
                   else node.get_subscriptions_info_by_topic)
            infos = [i for i in get(topic, no_mangle=no_mangle)
                     if i.node_name != "rclpy_type_hash_peer"]
            if infos:
                out[key] = [str(i.topic_type_hash) for i in infos]
        return out

    t0 = time.monotonic()
    hashes = seen()
    while len(hashes) < len(endpoints) and time.monotonic() - t0 < 30.0:
        rclpy.spin_once(node, timeout_sec=0.1)
        hashes = seen()
    missing = sorted(set(endpoints) - set(hashes))
    if missing:
        fail(f"no endpoint of the node seen on {missing} within 30 s")

    client = node.create_client(GetTypeDescription, f"{NODE}/get_type_description")
    if not client.wait_for_service(timeout_sec=30.0):
        fail("no get_type_description service within 30 s")

    def call(type_name, type_hash, sources):
        req = GetTypeDescription.Request(
            type_name=type_name, type_hash=type_hash, include_type_sources=sources)
        future = client.call_async(req)
        rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
        if not future.done():
            fail(f"no answer from get_type_description for {type_name}")
        return future.result()

    r = call("gearbox_monitor_msgs/msg/Prediction", hashes["prediction"][0], True)
    described = {
        "successful": r.successful,
        "failure_reason": r.failure_reason,
        "type_description": {
            "type_description": individual(r.type_description.type_description),
            "referenced_type_descriptions":
                [individual(t) for t in r.type_description.referenced_type_descriptions],
        },
        "type_sources": [{"type_name": s.type_name, "encoding": s.encoding,
                          "raw_file_contents": s.raw_file_contents} for s in r.type_sources],
    }
    rosout_lifespan = [i.qos_profile.lifespan.nanoseconds
                       for i in node.get_publishers_info_by_topic("/rosout")
                       if i.node_name != "rclpy_type_hash_peer"]
    unused = call("builtin_interfaces/msg/Duration",
                  "RIHS01_" + "0" * 64, False)
    print(json.dumps({
        "hashes": hashes,
        "rosout_lifespan_ns": rosout_lifespan,
        "described": described,
        "unused": {"successful": unused.successful, "failure_reason": unused.failure_reason},
    }))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
