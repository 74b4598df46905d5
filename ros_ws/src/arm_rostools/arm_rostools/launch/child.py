"""The node-process side of the launcher: ``python -m arm_rostools.launch --run-node KIND
TARGET [ARGS...]``.

The launcher starts every module, function and script node through this entry so that each
one (a) restores default SIGINT/SIGTERM handling, whatever its parent ignored, and (b)
watches the read end of a pipe whose write end only the launcher holds: when the launcher
dies, even by SIGKILL, the pipe closes and the node interrupts its own process group
(SIGINT, then SIGTERM, then SIGKILL) instead of living on.
"""

from __future__ import annotations

import os
import runpy
import signal
import sys
import threading
import time

from ..objects import load_object

#: The module ``python -m`` runs for a node (its ``__main__`` dispatches to :func:`run_node`).
CHILD_MODULE = "arm_rostools.launch"
#: First argument that selects the node entry instead of ``launch GRAPH.yaml``.
RUN_NODE_FLAG = "--run-node"
#: Environment variable carrying the read end of the launcher's watch pipe into a node.
PARENT_FD_ENV = "ARM_LAUNCH_PARENT_FD"


def watch_parent(fd: int) -> None:
    """Block until the launcher's end of the watch pipe closes, then interrupt ourselves."""
    try:
        while os.read(fd, 1):
            pass
    except OSError:
        pass
    # Our process group: this node and anything it started (the launcher made us its leader).
    for sig, pause in ((signal.SIGINT, 10.0), (signal.SIGTERM, 5.0), (signal.SIGKILL, 0.0)):
        try:
            os.killpg(os.getpgid(0), sig)
        except OSError:
            os.kill(os.getpid(), sig)
        time.sleep(pause)
    os._exit(1)


def run_node(argv: list[str]) -> int:
    """Run the node ``KIND TARGET [--argv0 NAME] [ARGS...]`` in this process; return its exit
    status (a function's return value: None/int is the status, anything else is printed and
    means 1, as ``sys.exit`` would do)."""
    if len(argv) < 2:
        print("usage: python -m arm_rostools.launch --run-node KIND TARGET [ARGS...]",
              file=sys.stderr)
        return 2
    kind, target, *args = argv
    argv0 = target
    if args[:1] == ["--argv0"] and len(args) >= 2:
        argv0, args = args[1], args[2:]
    fd = os.environ.pop(PARENT_FD_ENV, None)
    if fd is not None and fd.isdigit():
        threading.Thread(target=watch_parent, args=(int(fd),), name="launch-parent-watch",
                         daemon=True).start()
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if kind == "module":
        sys.argv = [target, *args]
        runpy.run_module(target, run_name="__main__", alter_sys=True)
        return 0
    if kind == "script":
        path = os.path.abspath(target)
        sys.argv = [path, *args]
        sys.path[0] = os.path.dirname(path)
        runpy.run_path(path, run_name="__main__")
        return 0
    if kind == "function":
        obj = load_object(target)
        sys.argv = [argv0, *args]
        rv = obj()
        if rv is None or isinstance(rv, int):
            return int(rv or 0)
        print(rv, file=sys.stderr)
        return 1
    print(f"{CHILD_MODULE}: unknown node kind '{kind}'", file=sys.stderr)
    return 2
