"""Loading and validating the model data files (YAML), with the one unit conversion to SI.

The data ship as package data (``arm_model/data/*.yaml``) so that they are found both from a
pip editable install and from a colcon build. Every field is checked on load; a missing or
non-numeric field raises :class:`~arm_model.errors.ModelDataError` naming file and field.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .errors import ModelDataError

MM = 1e-3  #: metres per millimetre
KGMM2 = 1e-6  #: kg m^2 per kg mm^2

SEGMENTS = ("humerus", "radius", "ulna", "hand")
BODIES = ("trunk", "humerus", "ulna", "radius", "hand")
#: Readings of the origin of thesis Tables 5-6's attachment coordinates (geometry.yaml).
MUSCLE_POINT_ORIGINS = ("proximal_condyle", "body_frame")


def data_path(name: str) -> Path:
    """Path of a shipped data file, e.g. ``data_path("muscles.yaml")``."""
    return Path(str(resources.files("arm_model") / "data" / name))


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; a missing, unreadable or malformed file is a ModelDataError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ModelDataError(str(path), "<file>", f"cannot read: {exc.strerror}") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<file>"
        raise ModelDataError(str(path), where, "not valid YAML") from None
    if not isinstance(doc, dict):
        raise ModelDataError(str(path), "<file>", "expected a mapping at top level")
    return doc


class FieldReader:
    """Typed accessors of a YAML data file that name the file and the dotted field on every
    failure (public: cockpit and other configuration readers use it too)."""

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)

    def get(self, node: Any, key: str, where: str) -> Any:
        if not isinstance(node, dict):
            raise ModelDataError(self.path, where, "expected a mapping")
        if key not in node:
            raise ModelDataError(self.path, f"{where}.{key}".lstrip("."), "missing")
        return node[key]

    def number(self, node: Any, key: str, where: str, positive: bool = False) -> float:
        value = self.get(node, key, where)
        field = f"{where}.{key}".lstrip(".")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ModelDataError(self.path, field, f"expected a number, got {value!r}")
        if not np.isfinite(value):
            raise ModelDataError(self.path, field, f"expected a finite number, got {value!r}")
        if positive and value <= 0:
            raise ModelDataError(self.path, field, f"expected a positive number, got {value!r}")
        return float(value)

    def vector(self, node: Any, key: str, where: str, size: int) -> np.ndarray:
        value = self.get(node, key, where)
        field = f"{where}.{key}".lstrip(".")
        if not isinstance(value, list) or len(value) != size:
            raise ModelDataError(self.path, field, f"expected a list of {size} numbers")
        for i, item in enumerate(value):
            if (isinstance(item, bool) or not isinstance(item, (int, float))
                    or not np.isfinite(item)):
                raise ModelDataError(self.path, f"{field}[{i}]", f"expected a number, got {item!r}")
        return np.array(value, dtype=float)

    def text(self, node: Any, key: str, where: str, choices: tuple[str, ...] | None = None) -> str:
        value = self.get(node, key, where)
        field = f"{where}.{key}".lstrip(".")
        if not isinstance(value, str):
            raise ModelDataError(self.path, field, f"expected text, got {value!r}")
        if choices is not None and value not in choices:
            raise ModelDataError(self.path, field, f"{value!r} is not one of {', '.join(choices)}")
        return value


@dataclass(frozen=True)
class Segment:
    """One rigid segment in SI: length [m], mass [kg], principal inertia about the CoM [kg m^2]."""

    length: float
    mass: float
    inertia: np.ndarray  # (3,)


@dataclass(frozen=True)
class Preset:
    """A subject: stature [m], body mass [kg] and the four segments."""

    name: str
    source: str
    description: str
    stature: float
    body_mass: float
    segments: dict[str, Segment]


@dataclass(frozen=True)
class Geometry:
    """Reference body-frame geometry of thesis Table 4, in metres."""

    reference_lengths: dict[str, float]  # humerus, forearm, hand
    forearm_axis_offset: float
    #: Where thesis Tables 5-6 measure muscle attachment points from: "proximal_condyle" (the
    #: bone's proximal condyle centre, thesis 2.2; ulna (0, +d, 0), radius and hand (0, -d, 0)
    #: in the Table 4 frames) or "body_frame" (the Table 4 frame origins themselves).
    muscle_points_from: str
    centre_of_mass: dict[str, np.ndarray]  # segment -> (3,)
    grip_point: np.ndarray  # (3,) in the hand frame


@dataclass(frozen=True)
class MuscleData:
    """Reference (unscaled) muscle table in SI; arrays of shape (25,) or (25, 3)."""

    numbers: tuple[int, ...]
    names: tuple[str, ...]
    labels: tuple[str, ...]
    origin: tuple[str, ...]
    insertion: tuple[str, ...]
    optimal_length: np.ndarray
    peak_force: np.ndarray
    pennation: np.ndarray  # rad, informational
    p1: np.ndarray  # (25, 3) in the origin body frame
    p2: np.ndarray  # (25, 3) in the insertion body frame


@dataclass(frozen=True)
class JointData:
    """Joint names and ranges of motion [rad], shape (7, 2), each range with its source."""

    names: tuple[str, ...]
    descriptions: tuple[str, ...]
    axes: tuple[str, ...]
    positive: tuple[str, ...]
    ranges: np.ndarray
    range_sources: tuple[str, ...]


def load_presets(path: str | Path | None = None) -> dict[str, Preset]:
    """Load every preset of ``segments.yaml`` (or of ``path``), converting to SI."""
    path = path or data_path("segments.yaml")
    f = FieldReader(path)
    doc = read_yaml(path)
    presets = f.get(doc, "presets", "")
    if not isinstance(presets, dict) or not presets:
        raise ModelDataError(str(path), "presets", "expected a non-empty mapping")
    out: dict[str, Preset] = {}
    for name, node in presets.items():
        where = f"presets.{name}"
        segs_node = f.get(node, "segments", where)
        segments = {}
        for seg in SEGMENTS:
            s_where = f"{where}.segments.{seg}"
            s_node = f.get(segs_node, seg, f"{where}.segments")
            segments[seg] = Segment(
                length=f.number(s_node, "length_mm", s_where, positive=True) * MM,
                mass=f.number(s_node, "mass_kg", s_where, positive=True),
                inertia=f.vector(s_node, "inertia_kgmm2", s_where, 3) * KGMM2,
            )
            if np.any(segments[seg].inertia <= 0):
                raise ModelDataError(str(path), f"{s_where}.inertia_kgmm2",
                                     "moments must be positive")
        if abs(segments["radius"].length - segments["ulna"].length) > 1e-12:
            raise ModelDataError(str(path), f"{where}.segments", "radius and ulna lengths differ")
        out[name] = Preset(
            name=name,
            source=f.text(node, "source", where),
            description=f.text(node, "description", where),
            stature=f.number(node, "stature_cm", where, positive=True) * 1e-2,
            body_mass=f.number(node, "body_mass_kg", where, positive=True),
            segments=segments,
        )
    return out


def load_geometry(path: str | Path | None = None) -> Geometry:
    """Load ``geometry.yaml`` (thesis Table 4), converting to SI."""
    path = path or data_path("geometry.yaml")
    f = FieldReader(path)
    doc = read_yaml(path)
    ref = f.get(doc, "reference_lengths_mm", "")
    com = f.get(doc, "centre_of_mass_mm", "")
    return Geometry(
        reference_lengths={k: f.number(ref, k, "reference_lengths_mm", positive=True) * MM
                           for k in ("humerus", "forearm", "hand")},
        forearm_axis_offset=f.number(doc, "forearm_axis_offset_mm", "", positive=True) * MM,
        muscle_points_from=f.text(doc, "muscle_points_from", "", MUSCLE_POINT_ORIGINS),
        centre_of_mass={k: f.vector(com, k, "centre_of_mass_mm", 3) * MM for k in SEGMENTS},
        grip_point=f.vector(doc, "grip_point_mm", "", 3) * MM,
    )


def load_muscles(path: str | Path | None = None) -> MuscleData:
    """Load ``muscles.yaml`` (thesis Tables 5-6), converting to SI and checking the order."""
    path = path or data_path("muscles.yaml")
    f = FieldReader(path)
    doc = read_yaml(path)
    items = f.get(doc, "muscles", "")
    if not isinstance(items, list) or len(items) != 25:
        raise ModelDataError(str(path), "muscles", "expected a list of the 25 thesis muscles")
    cols: dict[str, list] = {k: [] for k in ("number", "name", "label", "origin", "insertion",
                                             "L0", "F0", "pen", "p1", "p2")}
    for i, node in enumerate(items):
        where = f"muscles[{i}]"
        number = f.number(node, "number", where)
        if number != i + 1:
            raise ModelDataError(str(path), f"{where}.number",
                                 f"expected {i + 1} (thesis order), got {number:g}")
        cols["number"].append(i + 1)
        cols["name"].append(f.text(node, "name", where))
        cols["label"].append(f.text(node, "label", where))
        cols["origin"].append(f.text(node, "origin", where, BODIES))
        cols["insertion"].append(f.text(node, "insertion", where, BODIES))
        cols["L0"].append(f.number(node, "L0_mm", where, positive=True) * MM)
        cols["F0"].append(f.number(node, "F0_N", where, positive=True))
        cols["pen"].append(np.radians(f.number(node, "pennation_deg", where)))
        cols["p1"].append(f.vector(node, "P1_mm", where, 3) * MM)
        cols["p2"].append(f.vector(node, "P2_mm", where, 3) * MM)
    return MuscleData(
        numbers=tuple(cols["number"]), names=tuple(cols["name"]), labels=tuple(cols["label"]),
        origin=tuple(cols["origin"]), insertion=tuple(cols["insertion"]),
        optimal_length=np.array(cols["L0"]), peak_force=np.array(cols["F0"]),
        pennation=np.array(cols["pen"]), p1=np.array(cols["p1"]), p2=np.array(cols["p2"]),
    )


def load_joints(path: str | Path | None = None) -> JointData:
    """Load ``joints.yaml``: the 7 joint names (thesis order) and ranges of motion in rad."""
    path = path or data_path("joints.yaml")
    f = FieldReader(path)
    doc = read_yaml(path)
    items = f.get(doc, "joints", "")
    if not isinstance(items, list) or len(items) != 7:
        raise ModelDataError(str(path), "joints", "expected a list of the 7 joints")
    names, descriptions, axes, positive, ranges, sources = [], [], [], [], [], []
    for i, node in enumerate(items):
        where = f"joints[{i}]"
        names.append(f.text(node, "name", where))
        descriptions.append(f.text(node, "thesis", where))
        axes.append(f.text(node, "axis", where))
        positive.append(f.text(node, "positive", where))
        lo, hi = f.vector(node, "range_deg", where, 2)
        if not lo < hi:
            raise ModelDataError(str(path), f"{where}.range_deg", "lower limit must be below upper")
        ranges.append(np.radians([lo, hi]))
        sources.append(f.text(node, "range_source", where))
    return JointData(names=tuple(names), descriptions=tuple(descriptions), axes=tuple(axes),
                     positive=tuple(positive), ranges=np.array(ranges),
                     range_sources=tuple(sources))
