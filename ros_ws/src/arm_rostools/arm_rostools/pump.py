"""Serve busy raw subscriptions from a wait set of their own; the executor for everything else.

rclpy's executor rebuilds its wait set in Python on every wake-up from every entity of its
nodes (subscriptions, timers, services, guard conditions and the QoS event handlers every
publisher and subscription carries), then wraps the one callback it runs in a task: about
0.3 ms of Python per wake-up on the 2-core development VM. :func:`arm_rostools.drain.drain`
spreads that over the messages already queued, but a stream that arrives one message at a
time (a 1 kHz topic played in real time) wakes the executor once per message: in ``arm run``
with a compute-free stage (``bench/bench_live.py``) the executor's own work was about 85 % of
the recorder's busy time (over half a core) and 40 % of the stage node's.

A :class:`SubscriptionPump` waits on the subscriptions given to it, and nothing else, with one
rcl wait set (built once, refilled per wait); when one is ready it calls that subscription's
``on_ready`` (which takes what is queued, e.g. with :func:`~arm_rostools.drain.drain`).
Everything else of the node (timers, services, parameter events, subscriptions not in the
pump) is left to the executor, which the pump runs without blocking (``spin_once(0)``) every
``service_period_s``; the pumped subscriptions stay registered with the node as usual, so that
executor pass may serve one of their messages too (the same FIFO queue: order is kept
whichever path takes a message). ``batch_interval_s`` trades latency for fewer wake-ups.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

__all__ = ["SubscriptionPump"]


class SubscriptionPump:
    """Raw subscriptions served from their own wait set (see the module docstring).

    Args:
        executor: The executor of the node(s) the subscriptions belong to (it serves the rest).
        context: Their rclpy context.
        service_period_s: The executor runs at least this often [s] (timers, services).
        batch_interval_s: Wake up at most once per this interval [s]: what arrives meanwhile
            is taken in one go (0: wake up for every message). For a consumer that needs
            throughput rather than latency (the recorder): every wake-up of a waiting thread
            costs far more CPU than taking one more message.
    """

    def __init__(self, executor: Any, context: Any, *, service_period_s: float = 0.05,
                 batch_interval_s: float = 0.0) -> None:
        from rclpy.impl.implementation_singleton import rclpy_implementation

        self._rclpy = rclpy_implementation
        self.executor = executor
        self.context = context
        self.service_period_s = float(service_period_s)
        self.batch_interval_s = float(batch_interval_s)
        self._entries: list[tuple[Any, Callable[[], Any]]] = []
        self._wait_set = None
        self._next_service = 0.0
        self._next_wake = 0.0
        self.wakeups = 0  #: wake-ups with a ready subscription

    def add(self, subscription: Any, on_ready: Callable[[], Any]) -> None:
        """Wait on ``subscription``; ``on_ready()`` runs (in the spinning thread) whenever it
        has messages queued, and must take them (a ready subscription that is not taken from
        stays ready)."""
        self._entries.append((subscription, on_ready))
        self._wait_set = None

    def remove(self, subscription: Any) -> None:
        self._entries = [e for e in self._entries if e[0] is not subscription]
        self._wait_set = None

    def service(self) -> None:
        """Run the executor once without blocking (one ready timer, service, callback)."""
        self.executor.spin_once(timeout_sec=0)
        self._next_service = time.monotonic() + self.service_period_s

    def spin_once(self, timeout_sec: float) -> int:
        """Wait up to ``timeout_sec`` [s] for a pumped subscription (the executor's turn comes
        first when it is due, and after the wait when it has become due), call ``on_ready``
        of every ready one; returns how many were ready (0: timed out). Returns at once when
        the context is shut down."""
        if not self.context.ok():
            return 0
        if not self._entries:
            return self._executor_only(timeout_sec)
        now = time.monotonic()
        if now >= self._next_service:
            self.service()
            now = time.monotonic()
            # the executor's callbacks may have removed every subscription of ours (a live
            # view whose last client left): an empty rcl wait set is an error, not a wait
            if not self._entries:
                return self._executor_only(timeout_sec)
        deadline = now + max(0.0, float(timeout_sec))
        if now < self._next_wake:  # batching: let more arrive before we look
            time.sleep(min(self._next_wake, deadline) - now)
            now = time.monotonic()
            if now < self._next_wake:  # the caller's timeout came first
                return 0
        ready = self._wait(max(0.0, min(deadline, self._next_service) - now))
        if not ready:
            if time.monotonic() >= self._next_service:
                self.service()
            return 0
        self.wakeups += 1
        if self.batch_interval_s > 0:
            self._next_wake = time.monotonic() + self.batch_interval_s
        for on_ready in ready:
            on_ready()
        return len(ready)

    def _executor_only(self, timeout_sec: float) -> int:
        """Nothing of ours to wait on: the executor waits for everything."""
        self.executor.spin_once(timeout_sec=timeout_sec)
        self._next_service = time.monotonic() + self.service_period_s
        return 0

    def _wait(self, timeout_s: float) -> list[Callable[[], Any]]:
        from rclpy.exceptions import InvalidHandle

        entries = self._entries
        if not entries:  # removed since the caller looked (see spin_once)
            return []
        handles = [sub.handle for sub, _ in entries]
        entered = []
        try:
            with self.context.handle:
                for (sub, _), handle in zip(entries, handles):
                    try:
                        handle.__enter__()
                    except InvalidHandle:  # destroyed: not ours to wait on any more
                        self.remove(sub)
                        return []
                    entered.append(handle)
                ws = self._wait_set
                if ws is None:
                    ws = self._wait_set = self._rclpy.WaitSet(len(handles), 0, 0, 0, 0, 0,
                                                              self.context.handle)
                ws.clear_entities()
                for handle in handles:
                    ws.add_subscription(handle)
                try:
                    ws.wait(int(timeout_s * 1e9))
                except self._rclpy.RCLError:
                    if self.context.ok():
                        raise
                    return []  # shut down while waiting
                ready = ws.get_ready_entities("subscription")
        finally:
            for handle in reversed(entered):
                handle.__exit__(None, None, None)
        if not ready:
            return []
        return [on_ready for (sub, on_ready), handle in zip(entries, handles)
                if handle.pointer in ready]
