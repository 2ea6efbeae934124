#!/usr/bin/env python3
"""rclpy (FastDDS, PyPI ros-jazzy-* wheels) against the node's own parameter services.

Started by the Rust test `node::params::rclpy_describes_and_sets_parameters`. With the clients of
rcl_interfaces/srv/{ListParameters, DescribeParameters, GetParameters, GetParameterTypes,
SetParameters, SetParametersAtomically} on GM_NODE/<service> it checks what `ros2 param` and
rqt_reconfigure rely on:

1. list_parameters: every name, the `alarm` prefix at depth 2 and the top level at depth 1
   (rclcpp's semantics);
2. describe_parameters: a description for every parameter, a unit in brackets at the end of every
   double's, ranges, read-only flags; a request naming an undeclared parameter gets no descriptors, as from rclcpp;
3. set_parameters: a value outside its range is refused (successful=false, the reason names the
   parameter, the value and the range) and get_parameters shows it unchanged; a value inside is
   accepted and visible; a read-only parameter and a change of type are refused;
4. set_parameters_atomically with one bad value changes nothing; with good values, all;
5. /parameter_events carries the accepted change.

Prints one JSON line with what it saw; the Rust test asserts on it. Exit 1 on a timeout.
"""
import json
import os
import sys
import time

import rclpy
from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterType, ParameterValue
from rcl_interfaces.srv import (DescribeParameters, GetParameters, GetParameterTypes,
                                ListParameters, SetParameters, SetParametersAtomically)

NODE = os.environ.get("GM_NODE", "/gearbox_monitor")


def fail(what):
    print(f"rclpy params: {what}", file=sys.stderr)
    sys.exit(1)


def main():
    rclpy.init()
    node = rclpy.create_node("rclpy_params_peer")
    events = []

    def on_event(e):
        if e.node == NODE:
            events.append(e)

    node.create_subscription(ParameterEvent, "/parameter_events", on_event, 100)
    clients = {}
    for srv, name in [(ListParameters, "list_parameters"),
                      (DescribeParameters, "describe_parameters"),
                      (GetParameters, "get_parameters"),
                      (GetParameterTypes, "get_parameter_types"),
                      (SetParameters, "set_parameters"),
                      (SetParametersAtomically, "set_parameters_atomically")]:
        c = node.create_client(srv, f"{NODE}/{name}")
        if not c.wait_for_service(timeout_sec=30.0):
            fail(f"no service {NODE}/{name}")
        clients[name] = c

    def call(name, req):
        fut = clients[name].call_async(req)
        t0 = time.monotonic()
        while not fut.done() and time.monotonic() - t0 < 10.0:
            rclpy.spin_once(node, timeout_sec=0.05)
        if not fut.done() or fut.result() is None:
            fail(f"no answer from {name}")
        return fut.result()

    def param(name, **kw):
        kinds = {"double_value": ParameterType.PARAMETER_DOUBLE,
                 "integer_value": ParameterType.PARAMETER_INTEGER,
                 "string_value": ParameterType.PARAMETER_STRING,
                 "bool_value": ParameterType.PARAMETER_BOOL}
        (field, v), = kw.items()
        return Parameter(name=name, value=ParameterValue(type=kinds[field], **{field: v}))

    def get(*names):
        r = call("get_parameters", GetParameters.Request(names=list(names)))
        out = []
        for v in r.values:
            out.append({ParameterType.PARAMETER_DOUBLE: v.double_value,
                        ParameterType.PARAMETER_STRING: v.string_value,
                        ParameterType.PARAMETER_BOOL: v.bool_value,
                        ParameterType.PARAMETER_INTEGER: v.integer_value}.get(v.type))
        return out

    def set1(p):
        r = call("set_parameters", SetParameters.Request(parameters=[p]))
        return {"successful": r.results[0].successful, "reason": r.results[0].reason}

    def set_atomic(*ps):
        r = call("set_parameters_atomically", SetParametersAtomically.Request(parameters=list(ps)))
        return {"successful": r.result.successful, "reason": r.result.reason}

    # 1. Listing.
    names = list(call("list_parameters", ListParameters.Request(prefixes=[], depth=0)).result.names)
    # rclcpp counts the separator after a prefix: "alarm.margin" is at depth 2 under "alarm".
    alarm = call("list_parameters", ListParameters.Request(prefixes=["alarm"], depth=2)).result
    top = call("list_parameters", ListParameters.Request(prefixes=[], depth=1)).result.names

    # 2. Descriptions.
    d = call("describe_parameters", DescribeParameters.Request(names=names))
    described = {}
    for desc in d.descriptors:
        described[desc.name] = {
            "type": desc.type,
            "description": desc.description,
            "constraints": desc.additional_constraints,
            "read_only": desc.read_only,
            "range": [[r.from_value, r.to_value, r.step] for r in desc.floating_point_range],
        }
    # As rclcpp: a name the node does not declare empties the whole answer.
    with_unknown = call("describe_parameters",
                        DescribeParameters.Request(names=["alarm.margin", "nonsense"])).descriptors
    types = list(call("get_parameter_types", GetParameterTypes.Request(
        names=["alarm.margin", "hardware_id", "alarm.latching", "nonsense"])).types)

    # 3. Single sets.
    margin_before = get("alarm.margin")[0]
    outside = set1(param("alarm.margin", double_value=10.5))
    margin_after_outside = get("alarm.margin")[0]
    inside = set1(param("alarm.margin", double_value=0.3))
    margin_after_inside = get("alarm.margin")[0]
    read_only = set1(param("measurement_type", string_value="stamped"))
    measurement_type = get("measurement_type")[0]
    wrong_type = set1(param("alarm.margin", string_value="abc"))
    # The rules of -p and parameter files: an integer for a double, a bool for commissioning
    # (what `ros2 param set … calibration.commissioning off` sends, YAML reading off as false).
    integer_for_double = set1(param("stale_timeout", integer_value=3))
    stale_timeout = get("stale_timeout")[0]
    commissioning_false = set1(param("calibration.commissioning", bool_value=False))
    commissioning = get("calibration.commissioning")[0]
    undeclared = set1(param("surrogate.degree", integer_value=3))
    sim_time = set1(param("use_sim_time", bool_value=False))

    # 4. Atomic sets.
    atomic_bad = set_atomic(param("alarm.on_delay", double_value=1.0),
                            param("alarm.hysteresis", double_value=0.95))
    after_bad = get("alarm.on_delay", "alarm.hysteresis")
    atomic_good = set_atomic(param("alarm.on_delay", double_value=1.0),
                             param("alarm.hysteresis", double_value=0.1))
    after_good = get("alarm.on_delay", "alarm.hysteresis")

    # 5. The change on /parameter_events.
    t0 = time.monotonic()

    def changed(name):
        return [p.value.double_value for e in events for p in e.changed_parameters
                if p.name == name]

    while not changed("alarm.margin") and time.monotonic() - t0 < 5.0:
        rclpy.spin_once(node, timeout_sec=0.05)

    print(json.dumps({
        "names": names,
        "alarm_depth2": {"names": list(alarm.names), "prefixes": list(alarm.prefixes)},
        "top_depth1": list(top),
        "described": described,
        "describe_with_unknown": len(with_unknown),
        "types": types,
        "margin_before": margin_before,
        "outside": outside,
        "margin_after_outside": margin_after_outside,
        "inside": inside,
        "margin_after_inside": margin_after_inside,
        "read_only": read_only,
        "measurement_type": measurement_type,
        "wrong_type": wrong_type,
        "integer_for_double": integer_for_double,
        "stale_timeout": stale_timeout,
        "commissioning_false": commissioning_false,
        "commissioning": commissioning,
        "undeclared": undeclared,
        "use_sim_time": sim_time,
        "atomic_bad": atomic_bad,
        "after_atomic_bad": after_bad,
        "atomic_good": atomic_good,
        "after_atomic_good": after_good,
        "events_margin": changed("alarm.margin"),
    }))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
