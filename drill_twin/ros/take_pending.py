"""Take what a subscription's reader holds now and hand each message to its callback.

A node's start-up safety net (the controller's, :mod:`drill_twin.ros.nodes.controller_node`)
for a first message that no executor delivers. In separate processes the lockstep rig
stalled at step 0 about once in 500 starts: the simulator had sent the state at t = 0 and
nothing more comes until it is answered, and the controller never answered it. What kept
the message from the controller is not established. The controller subscribes to its
feedback while its executor spins, and rclpy's experimental EventsExecutor (Jazzy, rclpy
7.1.6) then registers a new-message callback with the middleware; a sample that reaches
the reader while that registration is under way is the suspected case (a sample in the
reader with no event queued for it). The controller polls with this until its first
feedback has been handled, so that such a message costs one poll period, not a stall.

Taking from the reader outside the executor is what the executors do themselves
(``Executor._take_subscription``): a message is taken once, by whoever takes it first, so an
executor that does deliver later finds the reader empty. :func:`take_pending` returns how
many it took and the age of the oldest (the time since the reader received it), so that the
caller can tell a message the executor was about to deliver from one it had left.
"""

from __future__ import annotations

import time


def take_pending(subscription) -> tuple[int, int]:
    """Take every message ``subscription``'s reader holds and call its callback with each,
    in the order received; (messages taken, age [ns] of the oldest when it was taken; 0 if
    none was taken or the middleware gives no receive time)."""
    taken, oldest_ns = 0, 0
    while True:
        with subscription.handle:
            got = subscription.handle.take_message(subscription.msg_type, subscription.raw)
        if got is None:
            return taken, oldest_ns
        msg, info = got
        received_ns = int(info.get("received_timestamp") or 0)
        if taken == 0 and received_ns:
            oldest_ns = max(0, time.time_ns() - received_ns)
        taken += 1
        subscription.callback(msg)
