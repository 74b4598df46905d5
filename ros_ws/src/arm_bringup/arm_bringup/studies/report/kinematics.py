"""The run report's inverse-kinematics figure: the seven joint angles."""

from __future__ import annotations

import numpy as np

from ..results import FigureEntry, rendered
from .csv_text import columns_csv
from .plots import series_grid
from .run_data import RunData


def joint_angles_figure(run: RunData) -> FigureEntry:
    """The 7 joint angles q [deg] of the IK, one panel per joint."""
    js = run.joints
    assert js is not None
    fig = series_grid(js.t, js.names, np.degrees(js.values), "angle [deg]",
                       "Joint angles of the IK (coordinates of docs/interfaces.md)", run,
                       "tab:blue")
    png, size = rendered(fig)
    text = columns_csv(["t [s]", *[f"{n} [rad]" for n in js.names]],
                       [js.t, *js.values.T])
    return FigureEntry(
        "joint_angles", "Joint angles",
        f"The seven joint angles q of the inverse kinematics ({run.joints_topic}) in degrees, "
        "positive in the direction the joint's name states (docs/interfaces.md, Joints); "
        "dotted lines: the frozen instants. CSV: every sample, in rad.", png, size,
        {"joint_angles": text})
