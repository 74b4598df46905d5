"""The IK node: ``/inceptor/collective`` in; joint states, joint kinematics, markers and
diagnostics out (SPEC sections 6, 10). :class:`arm_ik.stage.IKStage` in the pipeline's node
base: its parameters are the fields of :class:`arm_ik.stage.IKConfig` plus ``queue_depth``.

On an unsolvable sample (unreachable grip, lever jump, Newton failure) it publishes
diagnostics ERROR with the reason, nothing else for that sample, and exits with status 1 so
a launcher stops the graph and names this node; bad parameters exit 2 with one line.
"""

from __future__ import annotations

import sys

from arm_pipeline.node import run_stage_node

from .stage import IKStage


def main(args: list[str] | None = None, exit_process: bool = False) -> int:
    return run_stage_node(IKStage, args, config_errors=IKStage.errors, exit_process=exit_process)


if __name__ == "__main__":
    sys.exit(main(exit_process=True))
