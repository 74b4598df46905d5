"""The `arm` command-line tool: one command over the pipeline's verbs (this package, one
module per verb) and the generic tooling's (``arm_rostools.cli``).

Every verb module has a `register(subparsers)` function and imports its library (rclpy, the
numeric stack, matplotlib, mcap) in its handler, so that building the parser (`arm --help`,
and the start of every `arm` process) stays light; `tests/test_architecture.py` lists what it
must not import.
Errors caused by bad input (model data, logs, bags, graphs) are exceptions of the projects'
error types; they end as one line `arm: error: ...` on stderr and exit code 2, no traceback.
"""

from __future__ import annotations

import argparse
import sys

from arm_rostools.cli import bag as cli_bag
from arm_rostools.cli import daemon as cli_daemon
from arm_rostools.cli import foxglove as cli_foxglove
from arm_rostools.cli import interface as cli_interface
from arm_rostools.cli import launch as cli_launch
from arm_rostools.cli import node as cli_node
from arm_rostools.cli import param as cli_param
from arm_rostools.cli import play as cli_play
from arm_rostools.cli import record as cli_record
from arm_rostools.cli import service as cli_service
from arm_rostools.cli import topic as cli_topic

from . import model as cli_model
from . import process as cli_process
from . import report as cli_report
from . import run as cli_run
from . import study as cli_study
from . import vehicle_loop as cli_vehicle_loop

#: Exit code for bad input (as argparse uses for bad arguments).
EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors (exit 2), like the rest of the tool."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (try '{self.prog} --help')\n")


def _input_errors() -> tuple[type[BaseException], ...]:
    from ..stages import input_errors

    return input_errors()


def _pipeline_topics() -> list[tuple[str, str]]:
    """Every pipeline topic and its type: what ``arm foxglove`` serves by default."""
    from ..stages import PIPELINE

    return [(t, PIPELINE.type_name(t)) for t in PIPELINE.topics()]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="arm", description="Pilot-arm impedance pipeline: model, bags, graph.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                parser_class=_Parser)
    cli_model.register(sub)
    cli_study.register(sub)
    cli_vehicle_loop.register(sub)
    cli_process.register(sub)
    cli_report.register(sub)
    cli_record.register(sub)
    cli_bag.register(sub)
    cli_play.register(sub)
    cli_run.register(sub)
    cli_launch.register(sub)
    cli_topic.register(sub)
    cli_node.register(sub)
    cli_service.register(sub)
    cli_param.register(sub)
    cli_interface.register(sub)
    cli_daemon.register(sub)
    cli_foxglove.register(sub, default_topics=_pipeline_topics,
                          default_name="every pipeline topic")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except _input_errors() as exc:
        print(f"arm: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # Output piped into e.g. `head`: not an error of ours.
        return 0

