"""``python -m arm_rostools.launch GRAPH.yaml [options]`` (what ``arm launch`` does), and
``python -m arm_rostools.launch --run-node KIND TARGET [ARGS...]``, the entry every launched
node process starts with (:mod:`.child`): one module so the launcher needs no script on PATH.
"""

from __future__ import annotations

import sys

from .child import RUN_NODE_FLAG, run_node


def main(argv: list[str]) -> int:
    """Dispatch to the node entry or to the command-line launcher."""
    if argv[:1] == [RUN_NODE_FLAG]:
        return run_node(argv[1:])
    from ..cli.launch import main as cli_main

    return cli_main(argv, prog="python -m arm_rostools.launch")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
