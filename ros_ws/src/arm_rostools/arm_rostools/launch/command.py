"""A node's command line: executable resolution, the child wrapper, remappings, params files.

Every node except a plain executable file starts as ``python -m arm_rostools.launch
--run-node KIND TARGET`` (:mod:`.child`), so modules, functions and scripts get the same
parent-death watch and signal set-up; ``--ros-args`` carry the node name, namespace,
remappings and one ``--params-file`` per parameter entry (inline mappings are written as
``/**: ros__parameters:`` files, as ``launch_ros`` does).
"""

from __future__ import annotations

import importlib.metadata
import os
import re
import shutil
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from ..errors import LaunchError
from .child import CHILD_MODULE, RUN_NODE_FLAG

if TYPE_CHECKING:
    from .graph import NodeSpec


def resolve_executable(name: str, package: str | None) -> tuple[str, str] | None:
    """``("function", "mod:func")`` for a console script, ``("path", file)`` for a file."""
    def norm(s: str) -> str:
        return re.sub(r"[-_.]+", "_", s).lower()

    try:
        eps = importlib.metadata.entry_points(group="console_scripts", name=name)
    except Exception:  # broken metadata of some distribution: fall back to files
        eps = []
    for ep in eps:
        dist = getattr(ep, "dist", None)
        if package is None or (dist is not None and norm(dist.name) == norm(package)) \
                or ep.value.split(".")[0].split(":")[0] == package:
            return ("function", ep.value.replace(" ", ""))
    candidates = []
    if package:
        candidates.append(Path(sys.prefix) / "lib" / package / name)
    which = shutil.which(name)
    if which and not package:
        candidates.append(Path(which))
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return ("path", str(path))
    return None


def node_command(node: NodeSpec, params_dir: Path) -> list[str]:
    """The argv that starts a validated ``node``; inline parameters are written to params
    files in ``params_dir`` (the caller owns and removes that directory)."""
    kind = node.kind
    target = getattr(node, kind)
    if kind == "executable":
        resolved = resolve_executable(target, node.package)
        if resolved is None:
            raise LaunchError(f"node '{node.name}': executable '{target}' not found")
        how, value = resolved
        if how == "path":
            cmd = [value]
        else:
            cmd = _wrapper("function", value, display=target)
    elif kind == "script":
        cmd = _wrapper("script", str(target))
    else:
        cmd = _wrapper(kind, target)
    cmd += list(node.args)
    ros: list[str] = []
    if node.rename:
        ros += ["-r", f"__node:={node.name}"]
    if node.namespace is not None:
        ros += ["-r", f"__ns:={node.namespace}"]
    for src, dst in node.remappings:
        ros += ["-r", f"{src}:={dst}"]
    for i, item in enumerate(node.parameters):
        if isinstance(item, Path):
            ros += ["--params-file", str(item)]
        else:
            path = params_dir / f"{node.name}_{i}.params.yaml"
            path.write_text(yaml.safe_dump({"/**": {"ros__parameters": item}},
                                           default_flow_style=False, sort_keys=False),
                            encoding="utf-8")
            ros += ["--params-file", str(path)]
    if ros:
        cmd += ["--ros-args", *ros]
    return cmd


def _wrapper(kind: str, target: str, display: str | None = None) -> list[str]:
    """``python -m arm_rostools.launch --run-node KIND TARGET`` (``--argv0`` names a console
    script in the node's ``sys.argv[0]``, as the real script would)."""
    cmd = [sys.executable, "-m", CHILD_MODULE, RUN_NODE_FLAG, kind, target]
    if display:
        cmd += ["--argv0", display]
    return cmd

