"""Progress and health of a live run, from the stages' diagnostics (not their 1 kHz output).

Every stage node reports on ``/diagnostics`` a few times per second while it works
(:class:`arm_pipeline.node.StageNode`); :class:`RunMonitor` keeps the latest status of each
stage, so ``arm run`` knows how many samples the last stage has processed and whether one
failed, at the cost of a handful of messages per second.
"""

from __future__ import annotations

from collections.abc import Sequence

from arm_pipeline import qos as pipeline_qos
from arm_pipeline.diagnostics import StatusReport, read_status
from arm_pipeline.topics import DIAGNOSTICS
from arm_rostools.background import BackgroundNode


class RunMonitor:
    """Latest diagnostics status per stage in ``domain_id``.

    Args:
        domain_id: The run's ROS_DOMAIN_ID.
        diagnostic_names: ``DiagnosticStatus.name`` of every stage, in pipeline order.
    """

    def __init__(self, domain_id: int, diagnostic_names: Sequence[str]) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        self.names = list(diagnostic_names)
        self._latest: dict[str, StatusReport] = {}
        self._background = BackgroundNode(domain_id, "_arm_run_monitor")
        self._background.node.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_msg,
                                                  pipeline_qos.rclpy_profile(1000))

    def _on_msg(self, msg) -> None:
        for name in self.names:
            report = read_status(msg, name)
            if report is not None:
                with self._background.lock:
                    self._latest[name] = report

    def latest(self, name: str) -> StatusReport | None:
        with self._background.lock:
            return self._latest.get(name)

    def processed(self, name: str) -> int:
        """Samples the stage called ``name`` reported processed (0 before its first report)."""
        report = self.latest(name)
        return report.processed if report is not None else 0

    def dropped(self) -> int:
        """Input samples the stages reported missing, summed (their ``samples_dropped``)."""
        total = 0
        for name in self.names:
            report = self.latest(name)
            if report is not None:
                total += int(report.values.get("samples_dropped", 0))
        return total

    def errors(self) -> list[tuple[str, str]]:
        """``(stage diagnostic name, message)`` of every stage that reported ERROR."""
        with self._background.lock:
            return [(n, r.message) for n, r in self._latest.items() if r.level == "ERROR"]

    def publishers_matched(self) -> int:
        """Diagnostics publishers discovered (one per stage node once they are up)."""
        return len(self._background.publishers(DIAGNOSTICS))

    def subscribed_by(self, topic: str, node_name: str) -> bool:
        """Whether a node called ``node_name`` subscribes to ``topic``."""
        return any(i.node_name == node_name for i in self._background.subscribers(topic))

    def close(self) -> None:
        self._background.close()
