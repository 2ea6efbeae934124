#!/usr/bin/env python3
"""rclpy (FastDDS, PyPI ros-jazzy-* wheels) drives the managed node (`run --managed`) through its
lifecycle with the lifecycle_msgs services, as `ros2 lifecycle set` and a lifecycle manager do.

Needs the Python classes of our interface package (tests/interop/build_msgs.sh) and lifecycle_msgs.
1. get_state: unconfigured; shaft speed published: no prediction; activate (id 3): refused.
2. configure (by label): inactive; still no prediction.
3. activate: active; predictions arrive.
4. deactivate: inactive; predictions stop.
5. cleanup: unconfigured, its topics and services gone from the ROS graph; configure again: each
   topic once; cleanup; shutdown (by label): finalized (the node may be gone by then).
Every phase publishes its own speed, so a late prediction of an earlier phase is told apart.
get_available_transitions is asked in every state; every TransitionEvent is recorded.
Prints one JSON line with what it saw; the Rust test (tests/it/node/lifecycle.rs) checks it.
Environment: GM_NODE (default /gearbox_monitor).
"""
import json
import os
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64
from lifecycle_msgs.msg import Transition, TransitionEvent
from lifecycle_msgs.srv import ChangeState, GetAvailableStates, GetAvailableTransitions, GetState
from gearbox_monitor_msgs.msg import Prediction

NODE = os.environ.get("GM_NODE", "/gearbox_monitor")
QUIET = 2.0  # [s] of speed samples in a phase that must give no prediction


def main():
    rclpy.init()
    node = rclpy.create_node("rclpy_lifecycle_peer")
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    preds = []
    events = []
    node.create_subscription(Prediction, f"{NODE}/prediction", preds.append, reliable)
    node.create_subscription(TransitionEvent, f"{NODE}/transition_event", events.append, reliable)
    speed = node.create_publisher(Float64, "/shaft_speed", reliable)
    clients = {
        "change": node.create_client(ChangeState, f"{NODE}/change_state"),
        "get": node.create_client(GetState, f"{NODE}/get_state"),
        "states": node.create_client(GetAvailableStates, f"{NODE}/get_available_states"),
        "avail": node.create_client(GetAvailableTransitions, f"{NODE}/get_available_transitions"),
        "graph": node.create_client(GetAvailableTransitions, f"{NODE}/get_transition_graph"),
    }
    for name, c in clients.items():
        if not c.wait_for_service(timeout_sec=30.0):
            print(f"rclpy: no service {c.srv_name} within 30 s", file=sys.stderr)
            sys.exit(1)

    def spin(secs, w=None):
        t0 = time.monotonic()
        while time.monotonic() - t0 < secs:
            if w is not None:
                speed.publish(Float64(data=w))
            rclpy.spin_once(node, timeout_sec=0.02)

    def call(name, req, timeout=10.0):
        future = clients[name].call_async(req)
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
        return future.result()

    def state(timeout=10.0):
        r = call("get", GetState.Request(), timeout)
        return None if r is None else [r.current_state.id, r.current_state.label]

    def descriptions(r):
        return None if r is None else [
            [d.transition.id, d.transition.label, d.start_state.id, d.goal_state.id]
            for d in r.available_transitions]

    def avail(timeout=10.0):
        return descriptions(call("avail", GetAvailableTransitions.Request(), timeout))

    def change(tid, label=""):
        r = call("change", ChangeState.Request(transition=Transition(id=tid, label=label)))
        return None if r is None else r.success

    def predictions_at(w, secs):
        """Publishes speed w for secs; the predictions made for it."""
        spin(secs, w)
        return sum(1 for p in preds if p.shaft_speed == w)

    def until_prediction(w, timeout=30.0):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            spin(0.1, w)
            if any(p.shaft_speed == w for p in preds):
                return True
        return False

    def matched():
        """Whether the node's prediction publisher and speed subscription are discovered."""
        return [node.count_publishers(f"{NODE}/prediction"), speed.get_subscription_count()]

    out = {"phases": []}
    out["states"] = [[s.id, s.label] for s in call("states", GetAvailableStates.Request())
                     .available_states]
    out["graph"] = descriptions(call("graph", GetAvailableTransitions.Request()))

    def phase(name, success, w=None):
        """Records the state, the available transitions and (speed w) the predictions now."""
        p = {"name": name, "success": success, "state": state(), "available": avail()}
        if w is not None:
            # Give discovery of the node's topics a chance (they may not exist in this state).
            t0 = time.monotonic()
            while min(matched()) == 0 and time.monotonic() - t0 < 3.0:
                spin(0.1)
            p["matched"] = matched()
            p["predictions"] = predictions_at(w, QUIET)
        out["phases"].append(p)
        return p

    phase("start", None, 601.0)
    phase("activate_unconfigured", change(Transition.TRANSITION_ACTIVATE))
    phase("configure", change(Transition.TRANSITION_CONFIGURE, "configure"), 602.0)
    active = phase("activate", change(Transition.TRANSITION_ACTIVATE))
    active["predictions"] = 1 if until_prediction(603.0) else 0
    deact = change(Transition.TRANSITION_DEACTIVATE)
    spin(0.5)  # what was in flight before the deactivation
    phase("deactivate", deact, 604.0)
    phase("cleanup", change(Transition.TRANSITION_CLEANUP))

    def graph(settle):
        """What ROS 2 graph tools see of the node's topics and services, once the counts have been
        steady for `settle` s (up to 10 s)."""
        t0, last, since = time.monotonic(), None, time.monotonic()
        while time.monotonic() - t0 < 10.0:
            spin(0.1)
            now = {"prediction_publishers": node.count_publishers(f"{NODE}/prediction"),
                   "speed_subscriptions": node.count_subscribers("/shaft_speed"),
                   "acknowledge_listed": any(n == f"{NODE}/acknowledge"
                                             for n, _ in node.get_service_names_and_types())}
            if now != last:
                last, since = now, time.monotonic()
            elif time.monotonic() - since >= settle:
                break
        return last

    # After cleanup the topics and services are gone from the graph ...
    out["graph_after_cleanup"] = graph(1.5)
    # ... and a second configure makes each of them once.
    reconfigured = change(Transition.TRANSITION_CONFIGURE)
    out["graph_after_reconfigure"] = dict(graph(1.5), success=reconfigured)
    change(Transition.TRANSITION_CLEANUP)
    ok = change(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN, "shutdown")
    # The node may end after shutdown: a short wait for each answer, None if it is gone.
    out["phases"].append({"name": "shutdown", "success": ok, "state": state(3.0),
                          "available": avail(3.0)})
    spin(1.0)
    out["events"] = [[e.transition.id, e.transition.label, e.start_state.id, e.goal_state.id,
                      e.timestamp] for e in events]
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
