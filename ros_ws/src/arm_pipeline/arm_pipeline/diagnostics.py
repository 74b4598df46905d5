"""``/diagnostics`` (diagnostic_msgs/DiagnosticArray): one status per stage and report.

Every stage reports under its own status ``name`` with key/value pairs; floats are written
``%.3e``. The counters every stage carries (:class:`arm_pipeline.stage.StageStats`) use the
keys ``samples_received``, ``samples_processed`` and ``samples_dropped``; a supervisor follows a
run's progress from them (:func:`read_status`).
"""

from __future__ import annotations

from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from .stamps import stamp_from_ns

LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN,
          "ERROR": DiagnosticStatus.ERROR, "STALE": DiagnosticStatus.STALE}
LEVEL_NAMES = {int.from_bytes(v, "little") if isinstance(v, bytes) else int(v): k
               for k, v in LEVELS.items()}


def diagnostics(stamp_ns: int, name: str, hardware_id: str, level: str, message: str,
                values: dict[str, object]) -> DiagnosticArray:
    """A DiagnosticArray with one status at sample time ``stamp_ns``."""
    status = DiagnosticStatus()
    status.level = LEVELS[level]
    status.name = name
    status.message = message
    status.hardware_id = hardware_id
    status.values = [KeyValue(key=k, value=(f"{v:.3e}" if isinstance(v, float) else str(v)))
                     for k, v in values.items()]
    msg = DiagnosticArray()
    msg.header.stamp = stamp_from_ns(stamp_ns)
    msg.status = [status]
    return msg


@dataclass(frozen=True)
class StatusReport:
    """One stage status read back: level name, message and the key/value pairs (strings)."""

    name: str
    level: str
    message: str
    values: dict[str, str]

    @property
    def processed(self) -> int:
        return int(self.values.get("samples_processed", 0))


def read_status(msg: DiagnosticArray, name: str) -> StatusReport | None:
    """The status called ``name`` in a DiagnosticArray, or None."""
    for status in msg.status:
        if status.name == name:
            level = status.level
            level = int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)
            return StatusReport(name, LEVEL_NAMES.get(level, str(level)), status.message,
                                {kv.key: kv.value for kv in status.values})
    return None
