"""The bounce study's input: the runs at a path, what each run's bag recorded at its frozen
instants, and published pilot models (YAML files)."""

from __future__ import annotations

from pathlib import Path

import yaml

from arm_coupling.errors import CouplingError
from arm_coupling.pilots import PassivePilot
from arm_pipeline import topics as T
from arm_pipeline.codecs import wire
from arm_rostools.bags import BagReader

from ...logs.formats import is_log_file
from ..errors import BounceStudyError
from ..results import is_run


def find_runs(path: str | Path) -> list[Path]:
    """The run at ``path``, or every run directly inside it (a sweep's output), sorted.

    Raises:
        BounceStudyError: Neither.
    """
    p = Path(path)
    if is_run(p):
        return [p]
    if p.is_dir():
        runs = sorted(c for c in p.iterdir() if is_run(c))
        if runs:
            return runs
    raise BounceStudyError(f"{p}: not a run (a bag directory of arm run / arm process), a "
                           "folder of runs, or a log")


def _is_input_bag(path: Path) -> bool:
    """A bag whose only pipeline messages are the input's (an imported log)."""
    counts = {t.name: t.count for t in BagReader(path).topics}
    used = {name for name, count in counts.items() if count and name != T.DIAGNOSTICS}
    return used == {T.COLLECTIVE}



def needs_processing(path: str | Path) -> bool:
    """Whether the input at ``path`` is a log or an input bag (an imported log), which
    ``arm process`` must turn into runs before the study, rather than runs.

    Raises:
        BounceStudyError: No such file or directory.
    """
    p = Path(path)
    if not p.exists():
        raise BounceStudyError(f"{p}: no such file or directory")
    return is_log_file(p) or (is_run(p) and _is_input_bag(p))


def recorded_instants(path: Path) -> tuple[dict[str, str], list[tuple[int, bytes, bytes, bytes]]]:
    """The run's metadata and, per recorded lever instant in time order, (stamp, kinematics,
    activations, lever) payloads."""
    reader = BagReader(path)
    counts = {t.name: t.count for t in reader.topics}
    if not counts.get(T.IMPEDANCE_LEVER):
        raise BounceStudyError(f"{path}: no {T.IMPEDANCE_LEVER} messages: not a run with the "
                               "impedance stage (or shorter than its first frozen instant)")
    for topic in (T.JOINT_KINEMATICS, T.MUSCLE_ACTIVATIONS):
        if not counts.get(topic):
            raise BounceStudyError(f"{path}: no {topic} messages: the impedance cannot be "
                                   "rebuilt")
    meta = reader.custom_metadata
    if "preset" not in meta or "cockpit" not in meta:
        raise BounceStudyError(f"{path}: the bag records no preset and cockpit (custom "
                               "metadata): record it again with arm run or arm process")
    levers: dict[int, bytes] = {}
    for m in reader.messages([T.IMPEDANCE_LEVER], ordered=False):
        stamp = wire.header_stamp(m.data)
        if stamp is None:
            raise BounceStudyError(f"{path}: {T.IMPEDANCE_LEVER}: a message that is not "
                                   "plain little-endian CDR")
        levers[stamp] = m.data
    parts: dict[str, dict[int, bytes]] = {T.JOINT_KINEMATICS: {}, T.MUSCLE_ACTIVATIONS: {}}
    for m in reader.messages(list(parts), ordered=False):
        stamp = wire.header_stamp(m.data)
        if stamp in levers:
            parts[m.topic][stamp] = m.data
    out = []
    for stamp in sorted(levers):
        missing = [t for t, by in parts.items() if stamp not in by]
        if missing:
            raise BounceStudyError(f"{path}: the instant at {stamp * 1e-9:.6f} s has no "
                                   f"{' or '.join(missing)} message")
        out.append((stamp, parts[T.JOINT_KINEMATICS][stamp], parts[T.MUSCLE_ACTIVATIONS][stamp],
                    levers[stamp]))
    return meta, out


def tlam_level(path: Path, meta: dict[str, str]) -> float:
    """The run's TLAM level from its metadata (0 when it records none).

    Raises:
        BounceStudyError: Not a number.
    """
    text = meta.get("tlam_level", "0")
    try:
        level = float(text)
    except ValueError:
        raise BounceStudyError(f"{path}: tlam_level {text!r} in its metadata is not a "
                               "number") from None
    return level


def load_pilot_model(path: str | Path) -> PassivePilot:
    """A pilot model file: YAML with ``name``, ``numerator`` and ``denominator`` (lists,
    highest power of s first, lever rotation [rad] per cockpit vertical acceleration [m/s²],
    lever up and acceleration up positive) and ``source``.

    Raises:
        BounceStudyError: Unreadable, not such a mapping, or an unusable transfer function.
    """
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BounceStudyError(f"{p}: cannot read the pilot model: {first}") from None
    keys = {"name", "numerator", "denominator", "source"}
    if not isinstance(doc, dict) or not {"numerator", "denominator"} <= set(doc) \
            or set(doc) - keys:
        raise BounceStudyError(f"{p}: a pilot model is a mapping of {sorted(keys)} "
                               "(numerator and denominator required)")
    try:
        return PassivePilot(str(doc.get("name", p.stem)), tuple(doc["numerator"]),
                            tuple(doc["denominator"]), str(doc.get("source", str(p))))
    except (TypeError, ValueError) as exc:
        raise BounceStudyError(f"{p}: numerator and denominator must be lists of numbers "
                               f"({exc})") from None
    except CouplingError as exc:
        raise BounceStudyError(f"{p}: {exc}") from None

