#!/usr/bin/env python3
"""The container of gearboxes driven as `ros2 component` drives a component container.

Started by the Rust test `node::container::rclpy_loads_lists_and_unloads_gearboxes_as_ros2_component_does`
beside `gearbox_monitor run --fleet` (one gearbox, /line1/gb01). Does what ros2component's
`list`, `load` and `unload` verbs do, through rclpy's API (the verbs are not on PyPI):
finds the containers as the nodes that serve a `composition_interfaces/srv/ListNodes` service
named `<node>/_container/list_nodes`, lists one, loads a gearbox into /line1/gb02 with
`-p alarm.margin:=0.25` (a Parameter) and `-e config:=…` (an extra argument) when GM_CONFIG is
set, checks that the new node is in the graph and answers a speed on its own topics, unloads it,
and checks that it left the graph. Prints one JSON line.
"""
import json
import os
import sys
import time

import rclpy
from composition_interfaces.srv import ListNodes, LoadNode, UnloadNode
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64
from gearbox_monitor_msgs.msg import Prediction

LIMIT = 30.0


def call(node, client, request):
    if not client.wait_for_service(timeout_sec=LIMIT):
        print(f"no service {client.srv_name}", file=sys.stderr)
        sys.exit(1)
    f = client.call_async(request)
    rclpy.spin_until_future_complete(node, f, timeout_sec=LIMIT)
    if f.result() is None:
        print(f"no answer from {client.srv_name}", file=sys.stderr)
        sys.exit(1)
    return f.result()


def containers(node):
    """As ros2component.api.find_container_node_names: nodes with a ListNodes service."""
    found = []
    t0 = time.monotonic()
    while not found and time.monotonic() - t0 < LIMIT:
        rclpy.spin_once(node, timeout_sec=0.1)
        for name, ns in node.get_node_names_and_namespaces():
            fqn = (ns.rstrip("/") + "/" + name)
            for srv, types in node.get_service_names_and_types_by_node(name, ns):
                if srv == fqn + "/_container/list_nodes" and "composition_interfaces/srv/ListNodes" in types:
                    found.append(fqn)
    return sorted(set(found))


def in_graph(node, fqn):
    rclpy.spin_once(node, timeout_sec=0.05)
    return any((ns.rstrip("/") + "/" + n) == fqn for n, ns in node.get_node_names_and_namespaces())


def main():
    rclpy.init()
    node = rclpy.create_node("composer")
    found = containers(node)
    out = {"containers": found}
    c = found[0]
    ls = node.create_client(ListNodes, c + "/_container/list_nodes")
    load = node.create_client(LoadNode, c + "/_container/load_node")
    unload = node.create_client(UnloadNode, c + "/_container/unload_node")
    out["before"] = list(call(node, ls, ListNodes.Request()).full_node_names)
    req = LoadNode.Request(package_name="gearbox_monitor", plugin_name="gearbox_monitor::GearboxMonitor",
                           node_namespace="/line1/gb02")
    req.parameters = [Parameter(name="alarm.margin",
                                value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.25))]
    if os.environ.get("GM_CONFIG"):
        req.extra_arguments = [Parameter(name="config", value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value=os.environ["GM_CONFIG"]))]
    r = call(node, load, req)
    out["load"] = {"success": r.success, "error": r.error_message, "name": r.full_node_name, "id": r.unique_id}
    listed = call(node, ls, ListNodes.Request())
    out["listed"] = list(zip(listed.full_node_names, [int(i) for i in listed.unique_ids]))
    t0 = time.monotonic()
    while not in_graph(node, r.full_node_name) and time.monotonic() - t0 < LIMIT:
        pass
    out["in_graph_after_load"] = in_graph(node, r.full_node_name)
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    got = []
    node.create_subscription(Prediction, "/line1/gb02/gearbox_monitor/prediction", got.append, qos)
    pub = node.create_publisher(Float64, "/line1/gb02/shaft_speed", qos)
    t0 = time.monotonic()
    while not got and time.monotonic() - t0 < LIMIT:
        pub.publish(Float64(data=600.0))
        rclpy.spin_once(node, timeout_sec=0.05)
    out["prediction"] = ({"upper": got[0].upper, "threshold": got[0].alarm_threshold} if got else None)
    u = call(node, unload, UnloadNode.Request(unique_id=r.unique_id))
    out["unload"] = {"success": u.success, "error": u.error_message}
    t0 = time.monotonic()
    while in_graph(node, r.full_node_name) and time.monotonic() - t0 < LIMIT:
        pass
    out["in_graph_after_unload"] = in_graph(node, r.full_node_name)
    out["after"] = list(call(node, ls, ListNodes.Request()).full_node_names)
    gone = call(node, unload, UnloadNode.Request(unique_id=12345))
    out["unknown"] = {"success": gone.success, "error": gone.error_message}
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
