"""The impedance node: ``/arm/joint_kinematics`` and ``/arm/muscle_activations`` in (paired by
stamp); at the frozen instants ``/arm/impedance/lever``, ``/arm/impedance/stiffness``,
``/arm/impedance/damping`` and ``/diagnostics`` out (SPEC sections 8, 10).
:class:`arm_impedance.stage.ImpedanceStage` in the pipeline's node base: its parameters are
the fields of :class:`arm_impedance.stage.ImpedanceConfig` plus ``queue_depth``.

A sample it cannot use (wrong names, values that are not finite, a stamp going backwards, an
instant whose impedance does not exist) gets diagnostics ERROR naming the problem, and the
node exits with status 1 so a launcher stops the graph and names it. Bad parameters exit 2
with one line.
"""

from __future__ import annotations

import sys

from arm_pipeline.node import run_stage_node

from .stage import ImpedanceStage


def main(args: list[str] | None = None, exit_process: bool = False) -> int:
    return run_stage_node(ImpedanceStage, args, config_errors=ImpedanceStage.errors,
                          exit_process=exit_process)


if __name__ == "__main__":
    sys.exit(main(exit_process=True))
