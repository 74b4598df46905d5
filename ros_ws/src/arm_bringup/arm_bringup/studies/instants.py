"""What a run recorded at its frozen instants, read back for the studies that rebuild them
(the bounce study, the stability study): the kinematics, activations and lever messages of
each instant, the run's settings from its metadata, and the impedance stage built with them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from arm_impedance.stage import ImpedanceStage
from arm_pipeline import topics as T
from arm_pipeline.codecs import dynamics as joint_state
from arm_pipeline.codecs import kinematics, wire
from arm_rostools.bags import BagReader

from ..stages import PIPELINE, settings
from .errors import RunInputError
from .results import is_run


def find_runs(path: str | Path) -> list[Path]:
    """The run at ``path``, or every run directly inside it (a sweep's output), sorted.

    Raises:
        RunInputError: Neither.
    """
    p = Path(path)
    if is_run(p):
        return [p]
    if p.is_dir():
        runs = sorted(c for c in p.iterdir() if is_run(c))
        if runs:
            return runs
    raise RunInputError(f"{p}: not a run (a bag directory of arm run / arm process) or a "
                        "folder of runs")


def recorded_instants(path: Path) -> tuple[dict[str, str], list[tuple[int, bytes, bytes, bytes]]]:
    """The run's metadata and, per recorded lever instant in time order, (stamp, kinematics,
    activations, lever) payloads; for a run with the airframe's acceleration on
    (:func:`airframe_on`), (stamp, kinematics, activations, lever, airframe)."""
    reader = BagReader(path)
    counts = {t.name: t.count for t in reader.topics}
    if not counts.get(T.IMPEDANCE_LEVER):
        raise RunInputError(f"{path}: no {T.IMPEDANCE_LEVER} messages: not a run with the "
                            "impedance stage (or shorter than its first frozen instant)")
    for topic in (T.JOINT_KINEMATICS, T.MUSCLE_ACTIVATIONS):
        if not counts.get(topic):
            raise RunInputError(f"{path}: no {topic} messages: the impedance cannot be "
                                "rebuilt")
    meta = reader.custom_metadata
    if "preset" not in meta or "cockpit" not in meta:
        raise RunInputError(f"{path}: the bag records no preset and cockpit (custom "
                            "metadata): record it again with arm run or arm process")
    levers: dict[int, bytes] = {}
    for m in reader.messages([T.IMPEDANCE_LEVER], ordered=False):
        stamp = wire.header_stamp(m.data)
        if stamp is None:
            raise RunInputError(f"{path}: {T.IMPEDANCE_LEVER}: a message that is not "
                                "plain little-endian CDR")
        levers[stamp] = m.data
    parts: dict[str, dict[int, bytes]] = {T.JOINT_KINEMATICS: {}, T.MUSCLE_ACTIVATIONS: {}}
    if airframe_on(path, meta):
        if not counts.get(T.AIRFRAME_ACCELERATION):
            raise RunInputError(f"{path}: the run used the airframe's acceleration but the "
                                f"bag has no {T.AIRFRAME_ACCELERATION} messages")
        parts[T.AIRFRAME_ACCELERATION] = {}
    for m in reader.messages(list(parts), ordered=False):
        stamp = wire.header_stamp(m.data)
        if stamp in levers:
            parts[m.topic][stamp] = m.data
    out = []
    for stamp in sorted(levers):
        missing = [t for t, by in parts.items() if stamp not in by]
        if missing:
            raise RunInputError(f"{path}: the instant at {stamp * 1e-9:.6f} s has no "
                                f"{' or '.join(missing)} message")
        extra = (parts[T.AIRFRAME_ACCELERATION][stamp],) if T.AIRFRAME_ACCELERATION in parts \
            else ()
        out.append((stamp, parts[T.JOINT_KINEMATICS][stamp], parts[T.MUSCLE_ACTIVATIONS][stamp],
                    levers[stamp], *extra))
    return meta, out


def airframe_on(path: Path, meta: dict[str, str]) -> bool:
    """Whether the run's stages read the airframe's acceleration (its metadata's
    ``airframe_acceleration``; False when it records none, as runs before it did).

    Raises:
        RunInputError: Neither True nor False.
    """
    text = meta.get("airframe_acceleration", "False")
    if text not in ("True", "False"):
        raise RunInputError(f"{path}: airframe_acceleration {text!r} in its metadata is not "
                            "True or False")
    return text == "True"


def offer_instant(stage: ImpedanceStage, instant: tuple) -> list[tuple[str, bytes]]:
    """The stage's outputs for one recorded instant (:func:`recorded_instants`): its
    kinematics, activations and, when recorded, airframe message offered in turn."""
    out = stage.offer(T.JOINT_KINEMATICS, instant[1]) + stage.offer(T.MUSCLE_ACTIVATIONS,
                                                                    instant[2])
    if len(instant) > 4:
        out += stage.offer(T.AIRFRAME_ACCELERATION, instant[4])
    return out


def tlam_level(path: Path, meta: dict[str, str]) -> float:
    """The run's TLAM level from its metadata (0 when it records none).

    Raises:
        RunInputError: Not a number.
    """
    text = meta.get("tlam_level", "0")
    try:
        level = float(text)
    except ValueError:
        raise RunInputError(f"{path}: tlam_level {text!r} in its metadata is not a "
                            "number") from None
    return level


def srs_gamma(path: Path, meta: dict[str, str]) -> float:
    """The run's short-range stiffness γ from its metadata (0, off, when it records none).

    Raises:
        RunInputError: Not a number >= 0.
    """
    text = meta.get("srs_gamma", "0")
    try:
        gamma = float(text)
    except ValueError:
        raise RunInputError(f"{path}: srs_gamma {text!r} in its metadata is not a "
                            "number") from None
    if not gamma >= 0.0:
        raise RunInputError(f"{path}: srs_gamma {text!r} in its metadata is not >= 0")
    return gamma


def impedance_stage(meta: dict[str, str], level: float,
                    short_range: float = 0.0, airframe: bool | None = None) -> ImpedanceStage:
    """The pipeline's impedance stage built with a run's settings (its metadata's preset and
    cockpit, TLAM ``level``, the short-range stiffness's γ ``short_range``, the airframe's
    acceleration on or off: ``airframe``, None: as the metadata says), fed only the recorded
    instants (:func:`offer_instant`)."""
    if airframe is None:
        airframe = meta.get("airframe_acceleration") == "True"
    entry = next(e for e in PIPELINE.entries if e.stage_type is ImpedanceStage)
    # every sample it is fed is an instant: it is fed only the recorded instants, whatever
    # schedule (frozen or every-N) recorded them; the lever bytes do not depend on it
    run_settings = settings(meta["preset"], meta["cockpit"], tlam_level=level, every_samples=1,
                            srs_gamma=short_range, airframe_acceleration=airframe)
    return entry.build(run_settings)


def instant_posture(stage: ImpedanceStage, kinematics_msg: bytes, activations_msg: bytes
                    ) -> tuple[np.ndarray, np.ndarray]:
    """An instant's joint angles q [rad] (7,) and activations a [-] (25,), decoded from its
    recorded kinematics and activations payloads (:func:`recorded_instants`)."""
    q = kinematics.decode_arm(kinematics_msg, stage.joints).q
    return q, joint_state.decode(activations_msg, T.MUSCLE_ACTIVATIONS).position
