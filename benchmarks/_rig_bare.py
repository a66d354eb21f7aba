"""Bare rclpy baselines for ``bench_rig``: the same executor and QoS as the rig, no physics.

* :func:`bare_realtime`: a steady-clock timer at the rig's rate publishes a ``Float64`` ping
  per tick, an echo node answers it; tick start times and ping -> pong round trips [ns];
* :func:`bare_pingpong`: event-driven ping-pong (the next ping goes out in the pong's
  callback), the shape of one lockstep step with the smallest message; round trips per second.

Both nodes live in one context on one executor, like the in-process rig.
"""

from __future__ import annotations

import time

import numpy as np

PING, PONG = "/bench_rig/ping", "/bench_rig/pong"


class _Pair:
    """A pinger and an echo node on one executor (own context)."""

    def __init__(self, executor_kind: str):
        import rclpy
        from rclpy.node import Node
        from std_msgs.msg import Float64

        from drill_twin.ros import qos
        from drill_twin.ros.spin import make_executor

        self.ctx = rclpy.Context()
        rclpy.init(args=[], context=self.ctx)
        self.pinger = Node("bench_rig_pinger", context=self.ctx)
        self.echo = Node("bench_rig_echo", context=self.ctx)
        self.ping = self.pinger.create_publisher(Float64, PING, qos.command_qos())
        self.pong = self.echo.create_publisher(Float64, PONG, qos.command_qos())
        self.echo.create_subscription(Float64, PING, self.pong.publish, qos.command_qos())
        self.on_pong = None
        self.pinger.create_subscription(Float64, PONG, lambda msg: self.on_pong(msg),
                                        qos.command_qos())
        self.msg = Float64()
        self.executor = make_executor(executor_kind, self.ctx)
        self.executor.add_node(self.pinger)
        self.executor.add_node(self.echo)

    def wait_matched(self, timeout_s: float = 30.0) -> None:
        deadline = time.monotonic() + timeout_s
        while self.ping.get_subscription_count() < 1 or self.pong.get_subscription_count() < 1:
            if time.monotonic() > deadline:
                raise RuntimeError("bare ping/pong endpoints did not match")
            self.executor.spin_once(timeout_sec=0.05)

    def spin(self, future, timeout_s: float) -> None:
        from drill_twin.ros.spin import spin_until_complete

        if not spin_until_complete(self.executor, future, timeout_s):
            raise RuntimeError(f"bare baseline did not finish within {timeout_s:g} s")

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.pinger.destroy_node()
        self.echo.destroy_node()
        rclpy.shutdown(context=self.ctx)


def bare_realtime(duration_s: float, rate_hz: float, executor_kind: str) -> dict:
    """Timer at ``rate_hz`` for ``duration_s``: tick starts, the timer's creation, each
    ping's send and pong's receipt [ns, steady clock], and the CPU share of this process."""
    from rclpy.clock import Clock, ClockType
    from rclpy.task import Future

    pair = _Pair(executor_kind)
    n = int(round(duration_s * rate_hz))
    ticks, sent, received = (np.zeros(n, dtype=np.int64) for _ in range(3))
    state = {"k": 0, "back": 0}
    done = Future()

    def on_tick():
        k = state["k"]
        ticks[k] = time.monotonic_ns()
        pair.msg.data = float(k)
        sent[k] = time.monotonic_ns()
        pair.ping.publish(pair.msg)
        state["k"] = k + 1
        if k + 1 == n:
            timer.cancel()

    def on_pong(msg):
        received[int(msg.data)] = time.monotonic_ns()
        state["back"] += 1
        if state["back"] == n:
            done.set_result(True)

    try:
        pair.on_pong = on_pong
        pair.wait_matched()
        timer = pair.pinger.create_timer(1.0 / rate_hz, on_tick,
                                         clock=Clock(clock_type=ClockType.STEADY_TIME))
        created, cpu0, wall0 = time.monotonic_ns(), time.process_time(), time.perf_counter()
        pair.spin(done, duration_s * 2 + 30.0)
        cpu = (time.process_time() - cpu0) / (time.perf_counter() - wall0)
    finally:
        pair.close()
    return {"ticks_ns": ticks, "created_ns": created, "sent_ns": sent, "received_ns": received,
            "cpu": cpu}


def bare_pingpong(round_trips: int, executor_kind: str) -> float:
    """Event-driven ping-pong: round trips per second over ``round_trips``."""
    from rclpy.task import Future

    pair = _Pair(executor_kind)
    done = Future()
    left = [round_trips]

    def on_pong(_msg):
        left[0] -= 1
        if left[0] == 0:
            done.set_result(True)
        else:
            pair.ping.publish(pair.msg)

    try:
        pair.on_pong = on_pong
        pair.wait_matched()
        t0 = time.perf_counter()
        pair.ping.publish(pair.msg)
        pair.spin(done, 600.0)
        wall = time.perf_counter() - t0
    finally:
        pair.close()
    return round_trips / wall

