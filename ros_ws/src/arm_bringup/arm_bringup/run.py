"""``arm run``: the live graph on a log or bag, every topic recorded, a summary printed.

Graph (separate processes, one exclusive ROS domain, localhost discovery):

    player (the log or bag, /inceptor/collective)  ->  arm_ik  ->  recorder (runs/<name>/)
                     \\______________________________________________/

The player starts only when the recorder subscribes to every IK output and the run's own
monitor is matched with the IK node, and it waits until the IK node and the recorder subscribe
to its topic before it plays: nothing is published before its readers exist. Every pipeline topic is reliable with a queue deep enough for the
whole 60 s trace (:data:`arm_bringup.process.PIPELINE_DEPTH`), so a stage slower than the
replay rate falls behind but loses nothing; the run then waits until the IK has answered every
input sample. Drops are not assumed away: the recorded bag is counted afterwards, and a topic
with fewer messages than the input (or a node that died) makes the run fail (exit 1) and say
which.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from arm_rostools.bags import BagReader
from arm_pipeline.topics import COLLECTIVE as INPUT_TOPIC
from .errors import ArmBringupError
from arm_rostools.launcher import Graph, NodeSpec
from .inputs import read_collective
from arm_rostools.ros_env import DomainLease

#: Topics of the live pipeline that the run records (all of them).
RECORDED = ("/inceptor/collective", "/arm/joint_states", "/arm/joint_kinematics",
            "/arm/muscles/markers", "/diagnostics")
#: One message per input sample on these (the rest are decimated).
PER_SAMPLE = ("/inceptor/collective", "/arm/joint_states", "/arm/joint_kinematics")


class RunError(ArmBringupError):
    """The live run did not complete: a node died, or samples were lost."""


@dataclass
class RunSummary:
    output: Path
    domain_id: int
    input_samples: int
    counts: dict[str, int]
    sample_duration_s: float
    wall_s: float
    streaming_s: float
    problems: list[str] = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        """Sample time per wall time from the first to the last IK report (start-up excluded)."""
        return self.sample_duration_s / self.streaming_s if self.streaming_s > 0 else float("nan")

    def text(self) -> str:
        lines = [f"run recorded to {self.output} (ROS_DOMAIN_ID {self.domain_id})",
                 f"  input: {self.input_samples} samples, {self.sample_duration_s:.3f} s of "
                 f"sample time; wall time {self.wall_s:.1f} s, of which {self.streaming_s:.1f} s "
                 f"from the first to the last IK progress report (real-time factor "
                 f"{self.real_time_factor:.2f})",
                 f"  {'topic':<26} {'recorded':>9} {'expected':>9} {'dropped':>8}"]
        for topic in RECORDED:
            n = self.counts.get(topic, 0)
            if topic in PER_SAMPLE:
                lines.append(f"  {topic:<26} {n:>9} {self.input_samples:>9} "
                             f"{self.input_samples - n:>8}")
            else:
                lines.append(f"  {topic:<26} {n:>9} {'':>9} {'':>8}")
        lines.append("  result: " + ("OK, no samples dropped" if not self.problems
                                     else "FAILED: " + "; ".join(self.problems)))
        return "\n".join(lines)


def build_graphs(input_path: Path, output: Path, rate: float, preset: str, cockpit: str
                 ) -> tuple[Graph, Graph]:
    """(pipeline graph: recorder and stages, player graph), started in that order."""
    recorder = NodeSpec("recorder", module="arm_rostools.recorder",
                        args=[*RECORDED, "-o", str(output)], rename=False)
    ik = NodeSpec("arm_ik", module="arm_ik.node",
                  parameters={"preset": preset, "cockpit": cockpit})
    player = NodeSpec("player", module="arm_rostools.player", on_exit="ignore",
                      parameters={"bag": str(input_path), "rate": float(rate),
                                  "wait_for_subscribers": 2,
                                  "wait_for_subscribers_timeout": 60.0,
                                  # a slower stage still holds unacknowledged samples when
                                  # playback ends: the player must stay until it took them
                                  "wait_acked_timeout": 3600.0,
                                  # 1 kHz needs ~1 ms precision, not the default 0.3 ms
                                  # spin-wait (30 % of a core the stages need)
                                  "spin_threshold_us": 50.0})
    return Graph([recorder, ik], name="arm run"), Graph([player], name="arm run player")


def _ik_progress(collector) -> tuple[int, str]:
    """(samples solved, error message or "") from the IK node's latest diagnostics."""
    from arm_ik.stage import DIAGNOSTIC_NAME
    from diagnostic_msgs.msg import DiagnosticStatus

    for msg in reversed(collector.messages("/diagnostics")):
        for status in msg.status:
            if status.name == DIAGNOSTIC_NAME:
                values = {kv.key: kv.value for kv in status.values}
                error = status.message if status.level == DiagnosticStatus.ERROR else ""
                return int(values.get("samples_solved", 0)), error
    return 0, ""


def _wait_until_ready(collector, pipeline_run, timeout: float = 60.0) -> None:
    """Until the recorder subscribes to every stage output and the monitor is matched."""
    outputs = [t for t in RECORDED if t != INPUT_TOPIC]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pipeline_run.result is not None:
            return
        if collector.matched_publishers("/diagnostics") >= 1 and all(
                any(i.node_name == "arm_recorder" for i in collector.subscribers(t))
                for t in outputs):
            return
        time.sleep(0.05)
    raise RunError(f"the pipeline did not come up within {timeout:g} s (recorder and IK "
                   "subscriptions not discovered)")


def run(input_path: str | Path, output: str | Path | None = None, *, rate: float = 1.0,
        preset: str = "collective_pilot", cockpit: str = "collective",
        stall_timeout: float = 30.0, out=sys.stdout) -> RunSummary:
    """Run the live graph; returns the summary (``problems`` empty when nothing was lost)."""
    from arm_rostools.testing import Collector, collector_qos

    input_path = Path(input_path)
    src = read_collective(input_path)  # validates the input before any process starts
    n = len(src.messages)
    if output is None:
        output = Path("runs") / f"{input_path.stem}_{datetime.now():%Y%m%d-%H%M%S}"
    output = Path(output)
    if output.exists():
        raise RunError(f"{output}: output already exists (choose another name or remove it)")
    output.parent.mkdir(parents=True, exist_ok=True)
    span = (src.messages[-1][0].stamp_ns - src.messages[0][0].stamp_ns) * 1e-9 if n else 0.0
    pipeline, player_graph = build_graphs(input_path, output, rate, preset, cockpit)
    problems: list[str] = []
    with DomainLease() as lease:
        print(f"arm run: ROS_DOMAIN_ID={lease.domain_id}: player -> arm_ik -> recorder, "
              f"{n} samples at rate {rate:g}", file=out, flush=True)
        collector = Collector(lease.domain_id)
        graph_run = player_run = None
        try:
            # Progress from the IK's diagnostics (a few per second), not from its 1 kHz output:
            # a third subscriber to that would take a core's worth of rclpy callbacks.
            collector.subscribe("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                                qos=collector_qos(1000))
            start = time.monotonic()
            graph_run = pipeline.start(lease.domain_id)
            _wait_until_ready(collector, graph_run)
            player_run = player_graph.start(lease.domain_id)
            last, last_change = -1, time.monotonic()
            first_output = None
            while True:
                done, error = _ik_progress(collector)
                if error:
                    problems.append(f"arm_ik: {error}")
                    break
                if done and first_output is None:
                    first_output = time.monotonic()
                if done >= n:
                    break
                if graph_run.result is not None:
                    problems.append(f"node '{graph_run.result.failed_node}' stopped: "
                                    f"{graph_run.result.reason}")
                    break
                player_code = player_run.exit_code("player")
                if player_code not in (None, 0):
                    problems.append(f"player exited with code {player_code}")
                    break
                if done != last:
                    last, last_change = done, time.monotonic()
                elif time.monotonic() - last_change > stall_timeout:
                    problems.append(f"no progress for {stall_timeout:g} s at {done}/{n} "
                                    "samples solved by the IK")
                    break
                time.sleep(0.05)
            end = time.monotonic()
            wall = end - start
            # The player ends by itself once its last samples are acknowledged; stopping it
            # earlier would report a signal instead of its summary.
            deadline = time.monotonic() + 30.0
            while not problems and player_run.exit_code("player") is None \
                    and time.monotonic() < deadline:
                time.sleep(0.05)
            streaming = end - first_output if first_output is not None else float("nan")
        finally:
            results = [r.stop("run complete") for r in (player_run, graph_run) if r is not None]
            collector.close()
        for result in results:
            for name, code in result.exit_codes.items():
                if code not in (0, None):
                    problems.append(f"{name} exited with code {code}")
    counts = {}
    if (output / "metadata.yaml").exists():
        counts = {t.name: t.count for t in BagReader(output).topics}
    else:
        problems.append(f"{output}: no finished bag (recorder did not close it)")
    for topic in PER_SAMPLE:
        if counts.get(topic, 0) != n:
            problems.append(f"{topic}: {counts.get(topic, 0)} of {n} samples recorded")
    return RunSummary(output, lease.domain_id, n, counts, span, wall, streaming, problems)
