r"""The collective-bounce loop: the hover rotorcraft and a passive pilot closed through the
collective gearing.

The cockpit's vertical acceleration :math:`a_z = \dot w` (rotorcraft output) drives the pilot,
whose lever rotation φ sets the collective pitch :math:`\delta\theta = G\varphi`, G the gearing
ratio [rad of blade pitch per rad of lever] (positive: raising the lever raises the collective).
With the vehicle :math:`\dot x_r = A_r x_r + B_r\delta\theta`, :math:`a_z = C_a x_r +
D_a\delta\theta` and the pilot :math:`\dot x_p = A_p x_p + B_p a_z`, :math:`\varphi = C_p x_p`
(strictly proper, so no algebraic loop), the closed loop is

.. math::
    \dot x = \begin{bmatrix} A_r & G B_r C_p \\ B_p C_a & A_p + G B_p D_a C_p \end{bmatrix} x,
    \qquad x = [w, \beta, \dot\beta, x_p],

and its characteristic equation is :math:`1 - G\,P(s)H(s) = 0` with :math:`P = a_z/\delta\theta`
and :math:`H = \varphi/a_z`: the loop is a positive feedback through G, and it loses stability
at the smallest G where a root crosses the imaginary axis, i.e. where :math:`\angle P H = 0`
and :math:`G = 1/|P H|` (checked against the eigenvalues in ``tests/test_coupling.py``).

The *bounce mode* is the closed-loop root that crosses: followed by continuity along the root
locus from the critical gearing down to the nominal one, where its frequency and damping ratio
are reported. Without a crossing up to the largest gearing searched, it is the least-damped
oscillatory root at the nominal gearing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .elements import ForwardPath
from .errors import CouplingError, GearingError
from .pilots import PassivePilot
from .rotorcraft import HoverRotorcraft

#: Largest gearing searched for a crossing by default [rad/rad]: far above a real collective's
#: (below 1: a lever travel of 30-40° for 15-20° of blade collective), so that the margin of a
#: pilot far from bounce is still a number.
MAX_GEARING = 100.0
#: Gearing samples of the search and of the root-locus tracking.
SEARCH_POINTS = 400
#: The forward path of the thesis-era loop: no delay, no actuator.
NO_ELEMENTS = ForwardPath()


def _gearing(value: float, what: str = "gearing") -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise GearingError(f"{what} must be a positive finite number [rad/rad], got {value!r}")
    return float(value)


@dataclass(frozen=True)
class BounceLoop:
    r"""The closed loop of one rotorcraft and one pilot (the gearing is an argument); the
    vehicle's inflow quasi-steady or dynamic (:meth:`HoverRotorcraft.state_space`), and the
    forward path's delay and actuator (:mod:`arm_coupling.elements`; none by default).

    With the forward path :math:`\dot x_f = A_f x_f + B_f G\varphi`,
    :math:`\delta\theta = C_f x_f + D_f G\varphi` (A_f empty and D_f = 1 without elements),
    the states are x = [x_r, x_f, x_p] and the loop closes on
    :math:`1 - G\,P(s)F(s)H(s) = 0`.
    """

    rotorcraft: HoverRotorcraft
    pilot: PassivePilot
    inflow: str = "quasi-steady"
    path: ForwardPath = NO_ELEMENTS

    def __post_init__(self) -> None:
        a_r, b_r, c_r, d_r = self.rotorcraft.state_space(inflow=self.inflow)
        a_p, b_p, c_p = self.pilot.state_space()
        object.__setattr__(self, "_parts", (a_r, b_r, c_r[:1], d_r[:1], a_p, b_p, c_p,
                                            *self.path.state_space()))

    @property
    def size(self) -> int:
        """Number of closed-loop states (the vehicle's 3, or 4 with dynamic inflow, the
        forward path's and the pilot's order)."""
        return (self._parts[0].shape[0] + self._parts[7].shape[0]
                + len(self.pilot.denominator) - 1)

    def matrix(self, gearing: float) -> NDArray[np.float64]:
        """The closed-loop state matrix at gearing G [rad/rad], (n, n) (class docstring)."""
        a_r, b_r, c_a, d_a, a_p, b_p, c_p, a_f, b_f, c_f, d_f = self._parts
        g = float(gearing)
        n_r, n_f, n_p = a_r.shape[0], a_f.shape[0], a_p.shape[0]
        # δθ = C_f x_f + D_f G C_p x_p, and a_z = C_a x_r + D_a δθ
        theta = np.hstack([np.zeros((1, n_r)), c_f, g * d_f @ c_p])
        out = np.zeros((n_r + n_f + n_p, n_r + n_f + n_p))
        out[:n_r, :n_r] = a_r
        out[:n_r] += b_r @ theta
        out[n_r:n_r + n_f, n_r:n_r + n_f] = a_f
        out[n_r:n_r + n_f, n_r + n_f:] = g * b_f @ c_p
        out[n_r + n_f:, n_r + n_f:] = a_p
        out[n_r + n_f:, :n_r] += b_p @ c_a
        out[n_r + n_f:] += b_p @ d_a @ theta
        return out

    def eigenvalues(self, gearing: float) -> NDArray[np.complex128]:
        """Closed-loop roots [1/s] at gearing G, sorted by real part (descending)."""
        roots = np.linalg.eigvals(self.matrix(gearing))
        return roots[np.argsort(-roots.real)]

    def spectral_abscissa(self, gearing: float) -> float:
        """max Re(root) [1/s]: negative while the loop is stable."""
        return float(np.linalg.eigvals(self.matrix(gearing)).real.max())

    def loop_response(self, frequency_hz: ArrayLike) -> NDArray[np.complex128]:
        """P(jω) H(jω) [rad of collective per rad of lever, per unit gearing]: the open loop
        without G (the loop closes on 1 − G P H = 0)."""
        return self.rotorcraft.acceleration_response(frequency_hz, self.inflow) \
            * self.path.response(frequency_hz) * self.pilot.response(frequency_hz)

    def critical_gearing(self, max_gearing: float = MAX_GEARING) -> float | None:
        """The smallest G in (0, max_gearing] at which a root reaches the imaginary axis
        [rad/rad], or None when the loop stays stable up to ``max_gearing``.

        A log-spaced scan from max_gearing·1e-4 brackets the first sign change of the spectral
        abscissa, refined by Brent's method to 1e-12 relative.
        """
        top = _gearing(max_gearing, "max_gearing")
        grid = np.geomspace(top * 1e-4, top, SEARCH_POINTS)
        # the matrix is affine in G: every grid point's roots in one stacked call
        base = self.matrix(0.0)
        slope = self.matrix(1.0) - base
        values = np.linalg.eigvals(base + grid[:, None, None] * slope).real.max(axis=1)
        if values[0] >= 0.0:
            raise CouplingError(f"the loop is unstable already at G = {grid[0]:.3g}, the lowest "
                                "gearing searched: the vehicle or the pilot is unstable on its "
                                "own, or the pilot's gain is extreme")
        cross = np.flatnonzero(values >= 0.0)
        if cross.size == 0:
            return None
        i = int(cross[0])
        return float(brentq(self.spectral_abscissa, grid[i - 1], grid[i], xtol=1e-14,
                            rtol=1e-12))

    def track(self, root: complex, gearings: ArrayLike) -> NDArray[np.complex128]:
        """Follow one root along the locus: starting from ``root`` (a root at gearings[0]),
        the nearest root at each next gearing (the steps must be small against the roots'
        separation; :data:`SEARCH_POINTS` steps are)."""
        out = []
        current = complex(root)
        for g in np.asarray(gearings, dtype=float):
            roots = np.linalg.eigvals(self.matrix(g))
            current = complex(roots[np.argmin(np.abs(roots - current))])
            out.append(current)
        return np.array(out)

    def root_locus(self, gearings: ArrayLike) -> NDArray[np.complex128]:
        """Every closed-loop root at each gearing, (len(gearings), n), each row sorted by real
        part (descending)."""
        return np.array([self.eigenvalues(g) for g in np.asarray(gearings, dtype=float)])

    def simulate(self, gearing: float, x0: ArrayLike, t_end: float, samples: int = 4001
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The free response from x0 (n,), by an 8th-order Runge-Kutta integration of
        ẋ = A x (independent of the eigen-decomposition): (t (samples,), x (samples, n))."""
        a = self.matrix(gearing)
        t = np.linspace(0.0, float(t_end), samples)
        sol = solve_ivp(lambda _t, x: a @ x, (0.0, float(t_end)), np.asarray(x0, dtype=float),
                        method="DOP853", t_eval=t, rtol=1e-11, atol=1e-14)
        if not sol.success:  # pragma: no cover - a linear system integrates
            raise RuntimeError(sol.message)
        return sol.t, sol.y.T


@dataclass(frozen=True)
class BounceResult:
    """What :func:`analyse` finds for one pilot on one rotorcraft.

    Attributes:
        pilot: The pilot's name.
        nominal_gearing: G_nom [rad/rad].
        critical_gearing: G_crit [rad/rad], or None (stable up to max_gearing).
        crossing_frequency_hz: The bounce mode's frequency at G_crit [Hz] (None likewise).
        bounce_root: The bounce mode's root at G_nom [1/s].
        bounce_frequency_hz: |Im| / 2π of that root [Hz].
        bounce_damping_ratio: −Re/|root| of that root.
        margin: G_crit / G_nom (None likewise): how much the gearing can grow.
        roots: Every closed-loop root at G_nom [1/s].
    """

    pilot: str
    nominal_gearing: float
    critical_gearing: float | None
    crossing_frequency_hz: float | None
    bounce_root: complex
    bounce_frequency_hz: float
    bounce_damping_ratio: float
    margin: float | None
    roots: NDArray[np.complex128]


def analyse(rotorcraft: HoverRotorcraft, pilot: PassivePilot, nominal_gearing: float,
            max_gearing: float = MAX_GEARING, inflow: str = "quasi-steady",
            path: ForwardPath = NO_ELEMENTS) -> BounceResult:
    """The critical gearing, and the bounce mode at the nominal gearing (module docstring),
    with the vehicle's ``inflow`` quasi-steady or dynamic and the forward ``path``'s elements."""
    nominal = _gearing(nominal_gearing, "nominal gearing")
    loop = BounceLoop(rotorcraft, pilot, inflow, path)
    critical = loop.critical_gearing(max_gearing)
    roots = loop.eigenvalues(nominal)
    if critical is not None:
        at_crossing = loop.eigenvalues(critical)
        start = at_crossing[0]  # the root on the axis (largest real part)
        crossing_hz = abs(start.imag) / (2.0 * np.pi)
        path = np.geomspace(critical, nominal, SEARCH_POINTS) if critical != nominal else [nominal]
        root = complex(loop.track(start, path)[-1])
    else:
        crossing_hz = None
        oscillatory = roots[np.abs(roots.imag) > 1e-9]
        pool = oscillatory if oscillatory.size else roots
        root = complex(pool[np.argmax(pool.real / np.abs(pool))])
    # report the upper half-plane twin
    root = complex(root.real, abs(root.imag))
    return BounceResult(pilot.name, nominal, critical, crossing_hz, root,
                        abs(root.imag) / (2.0 * np.pi), -root.real / abs(root),
                        None if critical is None else critical / nominal, roots)


def nyquist_critical_gearing(loop: BounceLoop, max_gearing: float = MAX_GEARING,
                             max_frequency_hz: float = 50.0, points: int = 4000
                             ) -> tuple[float, float] | None:
    """(G_crit [rad/rad], f [Hz]) from the frequency response, the delay exact: the smallest
    G = 1/L(jω) over the frequencies where the open loop L = P F H is real and positive (the
    loop closes on 1 - G L = 0; vehicle and pilot are stable, so the first crossing of +1/G
    is the loss of stability). None when no such G is at most ``max_gearing``.

    The phase crossings are bracketed on ``points`` log-spaced frequencies from 0.01 Hz to
    ``max_frequency_hz`` and refined by Brent's method on Im L.
    """
    top = _gearing(max_gearing, "max_gearing")
    f = np.geomspace(0.01, max_frequency_hz, points)
    big_l = loop.loop_response(f)
    best = None
    for i in np.flatnonzero(np.sign(big_l.imag[:-1]) != np.sign(big_l.imag[1:])):
        root = brentq(lambda x: float(loop.loop_response(x).imag), f[i], f[i + 1],
                      xtol=1e-14, rtol=1e-13)
        value = complex(loop.loop_response(root))
        if value.real > 0.0:
            g = 1.0 / value.real
            if g <= top and (best is None or g < best[0]):
                best = (g, float(root))
    return best


@dataclass(frozen=True)
class Margins:
    """The loop's margins at the nominal gearing, as analysts read them.

    Attributes:
        gain_margin: G_crit / G_nom (None: stable up to the largest gearing searched).
        gain_margin_db: 20 log10 of it [dB].
        phase_margin_deg: |∠(G_nom L)| [deg] at the gain crossover |G_nom L(jω)| = 1 nearest
            to instability (the loop's critical point is +1), the delay exact; None when
            |G_nom L| stays below 1.
        crossover_hz: That crossover's frequency [Hz] (None likewise).
        heave_root_open, heave_root_closed: The heave subsidence [1/s] of the vehicle alone
            and of the loop at G_nom (the closed-loop real root nearest it).
        heave_damping_change: (σ_closed − σ_open) / σ_open: below 0, the pilot removes heave
            damping.
    """

    gain_margin: float | None
    gain_margin_db: float | None
    phase_margin_deg: float | None
    crossover_hz: float | None
    heave_root_open: float
    heave_root_closed: float
    heave_damping_change: float


def margins(loop: BounceLoop, nominal_gearing: float, critical_gearing: float | None,
            max_frequency_hz: float = 50.0, points: int = 4000) -> Margins:
    """The :class:`Margins` of ``loop`` at ``nominal_gearing`` with its ``critical_gearing``
    (from :meth:`BounceLoop.critical_gearing` or :func:`nyquist_critical_gearing`)."""
    nominal = _gearing(nominal_gearing, "nominal gearing")
    f = np.geomspace(0.01, max_frequency_hz, points)
    magnitude = np.log(nominal * np.abs(loop.loop_response(f)))
    phase_margin = crossover = None
    for i in np.flatnonzero(np.sign(magnitude[:-1]) != np.sign(magnitude[1:])):
        root = brentq(lambda x: float(np.log(nominal * abs(loop.loop_response(x)))),
                      f[i], f[i + 1], xtol=1e-14, rtol=1e-13)
        pm = abs(math.degrees(float(np.angle(loop.loop_response(root)))))
        if phase_margin is None or pm < phase_margin:
            phase_margin, crossover = pm, float(root)
    vehicle = loop.rotorcraft.eigenvalues(inflow=loop.inflow)
    real = vehicle[np.abs(vehicle.imag) < 1e-9 * np.abs(vehicle).max()]
    heave = float(real.real.max())
    roots = loop.eigenvalues(nominal)
    closed = float(roots[np.argmin(np.abs(roots - heave))].real)
    gm = None if critical_gearing is None else critical_gearing / nominal
    return Margins(gm, None if gm is None else 20.0 * math.log10(gm), phase_margin, crossover,
                   heave, closed, (closed - heave) / heave)


def measured_oscillation(t: ArrayLike, y: ArrayLike, period: float | None = None
                         ) -> tuple[float, float]:
    """(σ [1/s], ω [rad/s]) of a decaying or growing oscillation y(t), measured as an analyst
    would from a time history: σ the slope of a least-squares line through the log of its
    successive peaks (each refined by a parabola through three samples), ω from their mean
    spacing.

    With ``period`` [s] (about the oscillation's), a centred moving average over one period
    is taken out first, and half a period at each end dropped: a slow mode beside the
    oscillation (a heave subsidence) then no longer lifts its peaks. Without it, such a mode
    colours σ.

    Args:
        t: Uniform times [s] (n,).
        y: The history (n,), any unit.
        period: The averaging window [s], or None.

    Raises:
        CouplingError: Fewer than four positive peaks.
    """
    t_arr, y_arr = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if period is not None:
        half = max(1, int(round(0.5 * period / (t_arr[1] - t_arr[0]))))
        trend = np.convolve(y_arr, np.full(2 * half + 1, 1.0 / (2 * half + 1)), mode="valid")
        t_arr, y_arr = t_arr[half:-half], y_arr[half:-half] - trend
    i = np.flatnonzero((y_arr[1:-1] > y_arr[:-2]) & (y_arr[1:-1] >= y_arr[2:])) + 1
    y0, y1, y2 = y_arr[i - 1], y_arr[i], y_arr[i + 1]
    shift = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    tp = t_arr[i] + shift * (t_arr[1] - t_arr[0])
    yp = y1 - 0.25 * (y0 - y2) * shift
    keep = yp > 0
    tp, yp = tp[keep], yp[keep]
    if tp.size < 4:
        raise CouplingError(f"too few peaks to measure an oscillation ({tp.size})")
    return float(np.polyfit(tp, np.log(yp), 1)[0]), float(2 * np.pi / np.mean(np.diff(tp)))
