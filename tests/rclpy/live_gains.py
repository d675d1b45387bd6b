#!/usr/bin/env python3
"""rclpy: a live gain change with rclpy's parameter client (CI: tests/e2e/ros2_rclpy.sh).

    python3 tests/rclpy/live_gains.py --name gains.k2 --value 20.0

With rclpy.parameter_client.AsyncParameterClient against /hybrid_smc_controller:
list_parameters (prefix "gains") names the parameter; describe_parameters gives its type
(double) and a description; get_parameters reads its value; set_parameters of --value is
accepted, read back, and announced on /parameter_events by the controller; an invalid
value (negative gain) is refused with a reason and leaves the value unchanged; the loop
then converges to a new force setpoint with the new gain. The old value is restored at
the end. Exit 0 = PASS.
"""
import argparse
import sys

import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rcl_interfaces.msg import ParameterEvent, ParameterType

from hsmc_rclpy import Monitor

CONTROLLER = "/hybrid_smc_controller"


def call(node, future, what, timeout=5.0):
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    if not future.done() or future.result() is None:
        raise SystemExit(f"FAIL: {what}: no answer in {timeout} s")
    return future.result()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--name", default="gains.k2")
    ap.add_argument("--value", type=float, default=20.0)
    ap.add_argument("--force", type=float, default=18.0)
    ap.add_argument("--x", type=float, default=0.55)
    ap.add_argument("--y", type=float, default=-0.02)
    ap.add_argument("--timeout", type=float, default=30.0)
    a = ap.parse_args()
    rclpy.init()
    n = Monitor("hybrid_smc_live_gains")
    events = []

    def on_event(e):
        if e.node == CONTROLLER:
            events.extend((p.name, p.value.double_value) for p in list(e.changed_parameters) + list(e.new_parameters))

    n.create_subscription(ParameterEvent, "/parameter_events", on_event, 100)
    n.wait_ready(a.timeout)
    c = AsyncParameterClient(n, CONTROLLER)
    if not c.wait_for_services(timeout_sec=10.0):
        print(f"FAIL: parameter services of {CONTROLLER} not found", file=sys.stderr)
        return 1
    names = list(call(n, c.list_parameters(prefixes=[a.name.split(".")[0]], depth=0), "list_parameters").result.names)
    if a.name not in names:
        print(f"FAIL: list_parameters: {a.name} not in {names}", file=sys.stderr)
        return 1
    d = call(n, c.describe_parameters([a.name]), "describe_parameters").descriptors[0]
    if d.type != ParameterType.PARAMETER_DOUBLE or not d.description:
        print(f"FAIL: describe_parameters: type {d.type}, description {d.description!r}", file=sys.stderr)
        return 1

    def get():
        v = call(n, c.get_parameters([a.name]), "get_parameters").values[0]
        if v.type != ParameterType.PARAMETER_DOUBLE:
            raise SystemExit(f"FAIL: get_parameters: {a.name} has type {v.type}")
        return v.double_value

    old = get()
    print(f"{a.name} = {old} ({d.description[:70]})", flush=True)
    r = call(n, c.set_parameters([Parameter(a.name, Parameter.Type.DOUBLE, a.value)]), "set_parameters").results[0]
    if not r.successful:
        print(f"FAIL: set {a.name} = {a.value} refused: {r.reason}", file=sys.stderr)
        return 1
    if get() != a.value:
        print(f"FAIL: {a.name} reads {get()} after the set, not {a.value}", file=sys.stderr)
        return 1
    n.spin_for(1.0)
    if (a.name, a.value) not in events:
        print(f"FAIL: no /parameter_events sample from {CONTROLLER} with {a.name} = {a.value} (saw {events})",
              file=sys.stderr)
        return 1
    r = call(n, c.set_parameters([Parameter(a.name, Parameter.Type.DOUBLE, -1.0)]), "set_parameters").results[0]
    if r.successful or not r.reason:
        print(f"FAIL: set {a.name} = -1.0: successful={r.successful}, reason {r.reason!r}", file=sys.stderr)
        return 1
    if get() != a.value:
        print(f"FAIL: a refused set changed {a.name} to {get()}", file=sys.stderr)
        return 1
    print(f"refused as expected: {a.name} = -1.0: {r.reason}", flush=True)
    n.position(a.x, a.y)
    n.force(a.force)
    ok, t = n.wait_converged(a.force, a.x, a.y, timeout=10.0)
    r = call(n, c.set_parameters([Parameter(a.name, Parameter.Type.DOUBLE, old)]), "set_parameters").results[0]
    if not ok:
        print(f"FAIL: with {a.name} = {a.value}: {t}", file=sys.stderr)
        return 1
    if not r.successful:
        print(f"FAIL: restoring {a.name} = {old}: {r.reason}", file=sys.stderr)
        return 1
    print(f"PASS: {a.name} {old} -> {a.value} live (get, /parameter_events), -1.0 refused, converged to {a.force} N "
          f"in {t:.2f} s with it; restored {old}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
