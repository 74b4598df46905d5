"""Node output: the sink every line goes to, and the loop that reads the nodes' pipes.

One I/O thread per graph reads every node's stdout and stderr with a selector, splits the
bytes into lines (a partial last line waits for its newline, or for end of file), keeps them
per node for :meth:`~.runner.GraphRun.output` and hands each one to the sink. The sink runs
on that thread, so a slow sink delays output but never the supervision of the nodes.
"""

from __future__ import annotations

import os
import selectors
import sys
import threading
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .runner import _Proc

OutputSink = Callable[[str, str, str], None]
"""``sink(node_name, stream, line)``; ``stream`` is ``"stdout"`` or ``"stderr"``; ``line`` has no
newline. Events of the launcher itself come with node name ``"launch"`` on ``"stderr"``."""

_print_lock = threading.Lock()


def default_sink(name: str, stream: str, line: str) -> None:
    """Print ``[name] line`` on our stdout or stderr (looked up at each call)."""
    out = sys.stdout if stream == "stdout" else sys.stderr
    with _print_lock:
        try:
            out.write(f"[{name}] {line}\n")
            out.flush()
        except (ValueError, OSError):  # closed stream (interpreter exit, pytest teardown)
            pass


def pump_output(procs: Iterable[_Proc], sink: OutputSink) -> None:
    """Forward every line of ``procs``' stdout/stderr to ``sink`` until all pipes close."""
    sel = selectors.DefaultSelector()
    partial: dict[int, bytes] = {}
    for p in procs:
        for stream, pipe in (("stdout", p.popen.stdout), ("stderr", p.popen.stderr)):
            os.set_blocking(pipe.fileno(), False)
            sel.register(pipe, selectors.EVENT_READ, (p, stream))
            partial[pipe.fileno()] = b""
    while sel.get_map():
        for key, _ in sel.select(timeout=0.5):
            proc, stream = key.data
            fd = key.fd
            try:
                chunk = os.read(fd, 65536)
            except BlockingIOError:
                continue
            except OSError:
                chunk = b""
            if chunk:
                data = partial[fd] + chunk
                *lines, partial[fd] = data.split(b"\n")
            else:
                lines = [partial[fd]] if partial[fd] else []
                sel.unregister(key.fileobj)
                key.fileobj.close()
            for raw in lines:
                line = raw.decode("utf-8", "replace").rstrip("\r")
                proc.output.append((stream, line))
                sink(proc.spec.name, stream, line)
    sel.close()
