"""A node of this process in its own rclpy context and ROS domain, spun by a thread of its own
or by the caller.

Supervisors, test collectors and the inspection probe join a graph they did not start, or
started in other processes, without touching the global rclpy context (the caller may have
its own). Discovery is localhost-only, as for every graph we start.
"""

from __future__ import annotations

import itertools
import os
import threading

_ids = itertools.count()


class BackgroundNode:
    """An rclpy node in its own context (domain ``domain_id``) with its own executor.

    Args:
        domain_id: ROS_DOMAIN_ID of the graph to watch.
        name_prefix: Node name prefix; the process id and a counter make it unique. A name
            starting with ``_`` is hidden from ``arm node list``.
        spin: Spin :attr:`executor` in a daemon thread (False: the caller spins it).
    """

    def __init__(self, domain_id: int, name_prefix: str = "_arm_background", *,
                 spin: bool = True) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        os.environ.pop("ROS_STATIC_PEERS", None)
        self.domain_id = int(domain_id)
        self.lock = threading.Condition()
        self._closed = False
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        try:
            self.node = rclpy.create_node(f"{name_prefix}_{os.getpid()}_{next(_ids)}",
                                          context=self.context, start_parameter_services=False,
                                          enable_rosout=False)
            self.executor = SingleThreadedExecutor(context=self.context)
            self.executor.add_node(self.node)
        except BaseException:
            self.context.try_shutdown()
            raise
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True,
                                        name=f"{name_prefix}-{self.domain_id}")
        if spin:
            self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        while not self._stop.is_set():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except ExternalShutdownException:
                break
            except Exception:  # context shut down under us during close()
                if self._stop.is_set() or not self.context.ok():
                    break
                raise

    def is_own(self, info) -> bool:
        """Whether an endpoint info belongs to this node."""
        return info.node_name == self.node.get_name() and \
            info.node_namespace == self.node.get_namespace()

    def subscribers(self, topic: str) -> list:
        """Subscription endpoint infos of ``topic``, without this node's own."""
        return [i for i in self.node.get_subscriptions_info_by_topic(topic) if not self.is_own(i)]

    def publishers(self, topic: str) -> list:
        """Publisher endpoint infos of ``topic``, without this node's own."""
        return [i for i in self.node.get_publishers_info_by_topic(topic) if not self.is_own(i)]

    def close(self) -> None:
        """Stop spinning, destroy the node, shut the context down (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        try:
            self.executor.remove_node(self.node)
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            self.context.try_shutdown()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> BackgroundNode:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
