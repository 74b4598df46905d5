"""The run report's stability table, from the run's ``arm study stability`` rows
(``<bag>/stability/stability.csv``): per instant the full lever stiffness, the lowest reduced
eigenvalue at the static optimisation's activation and at k_max, and the smallest torque-less
co-contraction that makes the full stiffness positive."""

from __future__ import annotations

from pathlib import Path

from ..results import grid_table, stability_csv, study_rows

#: The columns the table reads.
_KEYS = ("t [s]", "k_lever_full [N m/rad]", "lowest_stiffness_full [N m/rad]",
         "lowest_stiffness_full_at_k_max [N m/rad]", "k_max [-]", "stabilising_level_full [-]",
         "stabilising_activation_increase_full [-]")


def stability_rows(bag: Path) -> list[dict[str, str]]:
    """The rows of ``arm study stability`` for the run at ``bag``, or none.

    Raises:
        ReportError: The file exists but cannot be read, or lacks a column.
    """
    return study_rows(stability_csv(bag), "the stability study's results",
                      "the stability study's results lack", "arm study stability", _KEYS)


def _g(text: str, digits: int = 4) -> str:
    return f"{float(text):.{digits}g}" if text else ""


def stability_table(rows: list[dict[str, str]]) -> tuple[str, str]:
    """(the section's introduction as text, the HTML table) of :func:`stability_rows`."""
    body = []
    stable = reached = 0
    for r in rows:
        level = r["stabilising_level_full [-]"]
        if not level:
            verdict = "none up to k_max"
        elif float(level) == 0.0:
            verdict, stable = "0 (stable at a_min)", stable + 1
        else:
            verdict = (f"{float(level):.4f} of k_max (+{float(r[_KEYS[6]]):.4f} mean "
                       "activation)")
        reached += bool(level) and float(level) > 0.0
        body.append([_g(r["t [s]"]), _g(r[_KEYS[1]]), _g(r[_KEYS[2]]), _g(r[_KEYS[3]]),
                     _g(r[_KEYS[4]]), verdict])
    intro = (
        f"The full static stiffness K_θ + G + K_g is positive on the lever's free motions at "
        f"{stable} of {len(rows)} instants at the static optimisation's activation; a "
        f"torque-less co-contraction up to k_max makes {reached} of the other "
        f"{len(rows) - stable} stable. "
        "From <bag>/stability/stability.csv (arm study stability).")
    table = grid_table(["t [s]", "k_lever full [N m/rad]", "λ_min at a_min [N m/rad]",
                        "λ_min at k_max [N m/rad]", "k_max [-]", "stabilising level"], body,
                       "The smallest torque-less co-contraction that makes the full stiffness "
                       "positive on the lever")
    return intro, table
