"""Take the messages already queued on an rclpy subscription, without the executor.

rclpy's executor hands a subscription callback one message per wake-up, and each wake-up is a
full wait-set round trip in Python (about 0.4 ms on the 2-core development VM), so one
callback per message caps a subscription at about 2 000-2 500 messages/s whatever the handler
costs: a 1 kHz topic alone spends a large part of a core on it, and a burst (a replay faster
than real time, a stage catching up) cannot be absorbed. ``bench/bench_recorder.py`` measured
about 2 200 messages/s for one callback per message and about 30 000 with this drain (its
baselines A and B), in the same run. A callback that calls :func:`drain` after handling the
message it was given takes the ones queued behind it directly from the subscription handle
instead, so one wake-up serves a whole batch (the recorder: :mod:`arm_rostools.record.node`;
the pipeline's stage nodes: ``arm_pipeline.node``).

Order is preserved: the middleware queue is FIFO and the executor's own take and this one read
the same queue. ``limit`` bounds the work per wake-up, so the other callbacks of the executor
(timers, services, other topics) still run while a topic is flooded.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def drain(subscription: Any, handler: Callable[..., Any], raw: bool, limit: int, *,
          with_info: bool = False) -> int:
    """Take up to ``limit`` already-queued messages from ``subscription`` and hand each to
    ``handler``, in arrival order; returns how many were taken (0 when the queue is empty).

    Args:
        subscription: An ``rclpy.subscription.Subscription``; call this from its own callback
            (the executor's thread), as the executor would take from it.
        handler: ``handler(message)``, or ``handler(message, info)`` with ``with_info``
            (``info``: rmw's message info dict: ``source_timestamp``, ``received_timestamp``,
            ...).
        raw: Take serialized bytes (True: the subscription was created with ``raw=True``) or
            deserialized messages.
        limit: At most this many messages (<= 0: none).
        with_info: Pass the message info as the second argument.
    """
    taken = 0
    if limit <= 0:
        return 0
    handle = subscription.handle
    msg_type = subscription.msg_type
    with handle:  # the handle must stay valid while we take (destroy_subscription waits)
        take = handle.take_message
        while taken < limit:
            item = take(msg_type, raw)
            if item is None:
                break
            if with_info:
                handler(item[0], item[1])
            else:
                handler(item[0])
            taken += 1
    return taken
