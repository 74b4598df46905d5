"""The shipped synthetic collective log (``bags/liverpool_collective_sample.csv``).

Here, next to the format it is written in, because the shipped file must stay exactly what this
generator makes (a test compares them byte for byte): the file is reproducible, not data.

The real ARISTOTEL / University of Liverpool logs used by the thesis (section 4.3.1, Fig. 38) are
not public. :func:`synthesize_collective_log` makes a SYNTHETIC stand-in, deterministically from a
seed, shaped like Fig. 38: 60 s; the collective in percent of travel around the 50 % reference,
small pilot corrections (under about +-1 %) for the first 25 s, then an altitude-change manoeuvre
(up to about +5 % and down to about -6 %, i.e. +1.75 ... -2.1 deg) with a short 2.3 Hz
oscillation during the descent; sampled at 100 Hz like a simulator log with a little white
measurement noise (0.03 % of travel, 1 mm). The airframe vertical displacement comes from a
first-order heave model driven by the collective and a slow vertical disturbance.

Nothing here is data: the numbers only have the right orders of magnitude and shape.

Regenerate the shipped file (byte-identical for the pinned numpy)::

    python -m arm_bringup.logs.sample -o bags/liverpool_collective_sample.csv

See ``docs/log_format.md`` ("The shipped sample").
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arm_rostools.atomic import write_text_atomic

#: Seed of the shipped sample (Fig. 38).
SAMPLE_SEED = 38
SAMPLE_DURATION_S = 60.0
SAMPLE_RATE_HZ = 100.0
SAMPLE_FILE_NAME = "liverpool_collective_sample.csv"

#: Heave model of the synthetic airframe: dw/dt = -HEAVE_DAMPING w + HEAVE_GAIN p + d(t).
HEAVE_DAMPING = 0.5          # 1/s
HEAVE_GAIN = 0.25            # m/s^2 per percent of travel
NOISE_PERCENT = 0.03         # white measurement noise on the collective, % of travel (1 sigma)
NOISE_Z_M = 0.001            # white measurement noise on the displacement, m (1 sigma)


@dataclass(frozen=True)
class SyntheticLog:
    """Columns of the synthetic log: time [s], collective [% of travel around 50 %], z [m]."""

    t: np.ndarray
    collective_percent: np.ndarray
    airframe_z_m: np.ndarray
    seed: int


def _bump(t: np.ndarray, start: float, end: float) -> np.ndarray:
    """Smooth pulse: sin^2 rising from 0 at ``start`` to 1 mid-way and back to 0 at ``end``."""
    x = np.clip((t - start) / (end - start), 0.0, 1.0)
    return np.sin(np.pi * x) ** 2


def synthesize_collective_log(seed: int = SAMPLE_SEED, duration_s: float = SAMPLE_DURATION_S,
                              rate_hz: float = SAMPLE_RATE_HZ) -> SyntheticLog:
    """Deterministic synthetic log shaped like thesis Fig. 38 (see the module docstring)."""
    rng = np.random.default_rng(seed)
    n = int(round(duration_s * rate_hz)) + 1
    t = np.arange(n) / rate_hz

    # Pilot corrections: a few random low-frequency sinusoids (0.1-1.2 Hz), about +-1 %.
    freqs = rng.uniform(0.1, 1.2, size=6)
    phases = rng.uniform(0.0, 2.0 * np.pi, size=6)
    amps = rng.uniform(0.12, 0.3, size=6)
    corrections = (amps[:, None] * np.sin(2 * np.pi * freqs[:, None] * t + phases[:, None])).sum(0)
    # Larger after the manoeuvre starts (the pilot is busier), with a smooth transition.
    corrections *= 1.0 + 0.5 * np.clip((t - 25.0) / 2.0, 0.0, 1.0)

    # Manoeuvre after 25 s: climb, descend, then settle back towards the reference.
    manoeuvre = (4.6 * _bump(t, 25.5, 30.5) - 5.3 * _bump(t, 32.0, 38.5)
                 + 2.8 * _bump(t, 40.0, 44.0) - 1.8 * _bump(t, 45.5, 49.0)
                 + 0.9 * _bump(t, 51.0, 54.0))
    # A short pilot-vehicle oscillation at 2.3 Hz during the descent.
    oscillation = 0.45 * _bump(t, 34.0, 39.0) * np.sin(2 * np.pi * 2.3 * (t - 34.0))
    percent_true = corrections + manoeuvre + oscillation

    # Airframe heave, integrated at 10x the log rate (semi-implicit Euler), disturbance
    # d(t) = slow vertical force [m/s^2].
    d_amp = rng.uniform(0.05, 0.12, size=2)
    d_freq = rng.uniform(0.03, 0.1, size=2)
    d_phase = rng.uniform(0.0, 2.0 * np.pi, size=2)
    sub = 10
    h = 1.0 / (rate_hz * sub)
    tf = np.arange((n - 1) * sub + 1) * h
    p_fine = np.interp(tf, t, percent_true)
    dist = (d_amp[:, None] * np.sin(2 * np.pi * d_freq[:, None] * tf + d_phase[:, None])).sum(0)
    acc = HEAVE_GAIN * p_fine + dist
    w = 0.0
    z = 0.0
    z_fine = np.empty_like(tf)
    for i in range(len(tf)):
        z_fine[i] = z
        w += h * (acc[i] - HEAVE_DAMPING * w)
        z += h * w
    z_true = z_fine[::sub]

    percent = percent_true + NOISE_PERCENT * rng.standard_normal(n)
    z_meas = z_true + NOISE_Z_M * rng.standard_normal(n)
    return SyntheticLog(t=t, collective_percent=np.round(percent, 4),
                        airframe_z_m=np.round(z_meas, 4), seed=seed)


def _time_decimals(rate_hz: float) -> int:
    """Fewest decimals that print every time step of ``rate_hz`` [Hz] exactly (at most 9)."""
    for d in range(10):
        steps = 10.0 ** d / rate_hz
        if abs(steps - round(steps)) < 1e-9 and round(steps) >= 1:
            return d
    return 9


def sample_csv_text(seed: int = SAMPLE_SEED, duration_s: float = SAMPLE_DURATION_S,
                    rate_hz: float = SAMPLE_RATE_HZ) -> str:
    """The CSV text of the synthetic log, with its provenance header.

    ``duration_s`` [s], ``rate_hz`` [Hz]; the collective in % of travel around the 50 %
    reference and the displacement in m, 4 decimals each. The header's module path is the one
    the shipped file was made with (see the module docstring), kept so the bytes do not change.
    """
    log = synthesize_collective_log(seed, duration_s, rate_hz)
    dec = _time_decimals(rate_hz)
    header = [
        "SYNTHETIC DATA - NOT A RECORDING. The real ARISTOTEL / University of Liverpool collective",
        "logs used by the thesis (section 4.3.1, Fig. 38) are not public; this file only imitates",
        "their shape (60 s, about -6 % .. +5 % of travel, pilot corrections for 25 s, then a",
        "manoeuvre).",
        f"Made by arm_bringup.logs.sample.synthesize_collective_log(seed={seed}, "
        f"duration_s={duration_s:g}, rate_hz={rate_hz:g})",
        "(sum of smooth pulses and random low-frequency sinusoids, first-order heave model, white",
        f"measurement noise {NOISE_PERCENT:g} % and {NOISE_Z_M * 1000:g} mm, numpy default_rng"
        f" seed {seed}); regenerate with",
        "  python -m arm_bringup.logs.sample -o bags/liverpool_collective_sample.csv",
        "Columns:",
        "  time               [s]",
        "  collective_percent [% of the 35 deg total lever travel, relative to the 50 % reference",
        "                      position; angle above horizontal = 17.5 deg + p/100 * 35 deg]",
        "  airframe_z_m       [m] airframe vertical displacement, up positive",
    ]
    out = [f"# {line}".rstrip() for line in header]
    out.append("time,collective_percent,airframe_z_m")
    for k in range(len(log.t)):
        out.append(f"{log.t[k]:.{dec}f},{log.collective_percent[k]:.4f},"
                   f"{log.airframe_z_m[k]:.4f}")
    return "\n".join(out) + "\n"


def write_sample_csv(path: str | Path, seed: int = SAMPLE_SEED,
                     duration_s: float = SAMPLE_DURATION_S,
                     rate_hz: float = SAMPLE_RATE_HZ) -> Path:
    """Write :func:`sample_csv_text` to ``path`` atomically; returns the path."""
    path = Path(path)
    write_text_atomic(path, sample_csv_text(seed, duration_s, rate_hz))
    return path


def main(argv: list[str] | None = None) -> int:
    """``python -m arm_bringup.logs.sample``: write the sample; 0 on success, 2 on bad input."""
    parser = argparse.ArgumentParser(prog="python -m arm_bringup.logs.sample",
                                     description="Write the SYNTHETIC sample collective log.")
    parser.add_argument("-o", "--output", type=Path, default=Path("bags") / SAMPLE_FILE_NAME,
                        help=f"output CSV (default: bags/{SAMPLE_FILE_NAME})")
    parser.add_argument("--seed", type=int, default=SAMPLE_SEED)
    parser.add_argument("--duration", type=float, default=SAMPLE_DURATION_S, help="seconds")
    parser.add_argument("--rate", type=float, default=SAMPLE_RATE_HZ, help="Hz")
    args = parser.parse_args(argv)
    if not (args.duration > 0 and args.rate > 0 and math.isfinite(args.duration * args.rate)):
        print(f"{parser.prog}: error: duration and rate must be positive", file=sys.stderr)
        return 2
    write_sample_csv(args.output, args.seed, args.duration, args.rate)
    print(f"wrote {args.output} (SYNTHETIC, seed {args.seed})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
