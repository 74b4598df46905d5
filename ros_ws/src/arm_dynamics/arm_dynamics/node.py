"""The dynamics node: ``/arm/joint_kinematics`` in; joint torques, muscle activations and
forces, reserve torques, activation-coloured markers and diagnostics out (SPEC sections 7,
10). :class:`arm_dynamics.stage.DynamicsStage` in the pipeline's node base: its parameters are
the fields of :class:`arm_dynamics.stage.DynamicsConfig` plus ``queue_depth``.

A sample with wrong joint names or count, values that are not finite or a stamp going
backwards gets diagnostics ERROR naming the problem and nothing else, and the node exits with
status 1 so a launcher stops the graph and names it; a QP failure publishes the reserve
solution with a WARN and goes on. Bad parameters exit 2 with one line.
"""

from __future__ import annotations

import sys

from arm_pipeline.node import run_stage_node

from .stage import DynamicsStage


def main(args: list[str] | None = None, exit_process: bool = False) -> int:
    return run_stage_node(DynamicsStage, args, config_errors=DynamicsStage.errors,
                          exit_process=exit_process)


if __name__ == "__main__":
    sys.exit(main(exit_process=True))
