"""The run report's table of the airframe's motion, from the run's ``arm study airframe`` rows
(``<bag>/airframe/airframe.csv``): per frozen instant the cockpit's vertical acceleration and
the lever's k, the activations and the full variant's lowest stiffness with it and with the
cockpit standing still (:mod:`arm_bringup.studies.airframe`)."""

from __future__ import annotations

from pathlib import Path

from ..airframe import COLUMNS
from ..results import airframe_csv, grid_table, study_rows


def airframe_rows(bag: Path) -> list[dict[str, str]]:
    """The rows of ``arm study airframe`` for the run at ``bag``, or none.

    Raises:
        ReportError: The file exists but cannot be read, or lacks a column.
    """
    return study_rows(airframe_csv(bag), "the airframe comparison",
                      "the airframe comparison lacks", "arm study airframe", COLUMNS)


def _g(text: str, digits: int = 4) -> str:
    return f"{float(text):.{digits}g}"


def airframe_table(rows: list[dict[str, str]]) -> tuple[str, str]:
    """(the section's introduction as text, the HTML table) of :func:`airframe_rows`."""
    body = [[_g(r["t_s"]), _g(r["airframe_acceleration_mps2"]),
             f"{_g(r['k_lever_with_Nm_per_rad'], 6)} / {_g(r['k_lever_without_Nm_per_rad'], 6)}",
             f"{100 * float(r['k_lever_change']):+.3g} %",
             f"{_g(r['activation_sum_with'])} / {_g(r['activation_sum_without'])}",
             f"{_g(r['full_lowest_stiffness_with_Nm_per_rad'])} / "
             f"{_g(r['full_lowest_stiffness_without_Nm_per_rad'])}"] for r in rows]
    worst = max(rows, key=lambda r: abs(float(r["k_lever_change"])))
    intro = (
        "This run's dynamics and impedance stages read the airframe's vertical acceleration "
        "(/airframe/acceleration): every sample's activations were solved in the inertial field "
        "g − a, and gravity's stiffness taken in it. Beside each frozen instant, the same "
        "instant with the cockpit standing still (the static optimisation and the impedance "
        "rebuilt without it). The largest change of the lever's k is "
        f"{100 * float(worst['k_lever_change']):+.3g} % at {_g(worst['t_s'])} s. "
        "From <bag>/airframe/airframe.csv (arm study airframe).")
    table = grid_table(["t [s]", "a_z [m/s²]", "k_lever with / without [N m/rad]", "change",
                        "Σ activations with / without", "λ_min full with / without [N m/rad]"],
                       body, "The frozen instants with the airframe's motion and without it")
    return intro, table
