"""Serialized (CDR bytes) publish and take at the cost of the middleware call alone.

rclpy's ``Publisher.publish`` checks the argument against the message class and then the
``bytes`` type on every call (about 3 us of Python, more than the middleware's own write to
one local reader); ``Subscription.handle`` is a property and ``take_message`` without
``raw`` builds a message. The lockstep loop pays each of these once per control period, so
the rig's nodes bind the C-level calls once here. Both still hold the handle's destruction
guard (``with handle``) for the call, as rclpy does.
"""

from __future__ import annotations


def raw_writer(publisher):
    """``write(data: bytes)``: publish already serialized bytes on ``publisher``."""
    handle = publisher.handle
    publish_raw = handle.publish_raw

    def write(data: bytes) -> None:
        with handle:
            publish_raw(data)
    return write


def raw_taker(subscription):
    """``take() -> bytes | None``: the oldest sample waiting in ``subscription``'s queue, as
    CDR bytes (None if the queue is empty), without a message object."""
    handle = subscription.handle
    take_message, msg_type = handle.take_message, subscription.msg_type

    def take():
        with handle:
            taken = take_message(msg_type, True)
        return None if taken is None else taken[0]
    return take
