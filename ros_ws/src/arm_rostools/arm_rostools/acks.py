"""Waiting until subscribers acknowledged what a publisher sent, across a shutdown.

A SIGINT shuts the rclpy context down at any moment, also while a node waits at its end for
reliable subscribers to acknowledge (``Publisher.wait_for_all_acked``); rclpy then raises
"publisher's context is invalid". That is not an error of the node: there is nothing left to
wait for. Every node that waits for acknowledgements (the stage nodes, the player) uses this.
"""

from __future__ import annotations


def wait_for_all_acked(publisher, timeout_s: float, context) -> bool | None:
    """True when every reliable subscriber acknowledged, False after ``timeout_s`` [s], None
    when ``context`` is (or gets) shut down; another rclpy error is raised."""
    from rclpy.duration import Duration
    from rclpy.impl.implementation_singleton import rclpy_implementation

    if not context.ok():
        return None
    try:
        return bool(publisher.wait_for_all_acked(
            Duration(nanoseconds=int(max(0.0, timeout_s) * 1e9))))
    except rclpy_implementation.RCLError:
        if context.ok():
            raise
        return None
