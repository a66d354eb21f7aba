"""A caught Ctrl-C stops a spin on a busy executor at once (drill_twin.ros.spin).

In lockstep every callback queues the next event, so the EventsExecutor never gets to the end
of a timed spin; :func:`spin_until_complete` spins on a wake-up future that the signal
handler completes instead."""

import signal

from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import Float64

from drill_twin.ros.spin import StopSignals, make_executor, spin_until_complete

SIGNAL_AT = 300          # round trips before the signal
GIVE_UP_AT = 50_000      # a spin that ignores the signal ends when the ping-pong does


def test_a_signal_stops_a_busy_events_executor_spin(ros):
    ctx, _single, nodes = ros
    executor = make_executor("events", ctx)
    a, b = Node("ping", context=ctx), Node("pong", context=ctx)
    nodes += [a, b]
    to_b = a.create_publisher(Float64, "/spin_test/x", 10)
    to_a = b.create_publisher(Float64, "/spin_test/y", 10)
    trips = []

    def pong(msg):
        trips.append(1)
        if len(trips) == SIGNAL_AT:
            signal.raise_signal(signal.SIGINT)     # the handler runs right after this call
        if len(trips) < GIVE_UP_AT:
            to_a.publish(msg)

    b.create_subscription(Float64, "/spin_test/x", pong, 10)
    a.create_subscription(Float64, "/spin_test/y", to_b.publish, 10)
    executor.add_node(a)
    executor.add_node(b)
    try:
        while to_b.get_subscription_count() < 1 or to_a.get_subscription_count() < 1:
            executor.spin_once(timeout_sec=0.05)
        with StopSignals() as stop:
            to_b.publish(Float64(data=1.0))
            done = spin_until_complete(executor, Future(), stop=stop)
        assert done is False and stop.signum == signal.SIGINT
        assert SIGNAL_AT <= len(trips) < SIGNAL_AT + 100, len(trips)
    finally:
        executor.shutdown()
