r"""The collective-bounce loop with the nonlinear arm (issue 21 item 5): the forward-dynamics arm
on the lever (:mod:`arm_dynamics.forward`, frozen activations, gravity, the lever's hardware)
closed with the hover rotorcraft through the forward path and the gearing, integrated in time.

States: the arm's x_a (16: q, φ, q̇, φ̇), the vehicle's x_r (3, or 4 with dynamic inflow) and the
forward path's x_f (the delay's Padé states and the actuator's). The lever angle φ (from the
instant's position) commands :math:`G\varphi`; the path gives the blade pitch δθ; the vehicle
gives the cockpit's vertical acceleration :math:`a_z = C_a x_r + D_a\,\delta\theta`, which is the
arm's inertial load (its field is gravity − a_z e_z):

.. math::

    \dot x_a = f(x_a, a_z), \quad \dot x_f = A_f x_f + B_f G\varphi, \quad
    \delta\theta = C_f x_f + D_f G\varphi, \quad \dot x_r = A_r x_r + B_r\,\delta\theta.

Its linear counterpart closes the same vehicle and path with the arm's linearisation with both
free motions and the full stiffness (:class:`arm_impedance.constrained.ConstrainedLever`, the
model the nonlinear arm reproduces at small amplitude), as a transfer function
(:func:`constrained_pilot`). From rest after a small heave gust both must agree.

In the study (:func:`nonlinear_coupled`, ``nonlinear.csv``, ``nonlinear_modes.csv``,
``nonlinear.png``) both run at 0.9 and 1.1 times the linear loop's G_crit, at the first run's
reference instant, or the instant nearest it in time whose arm is stable on the lever with the
full stiffness: with frozen activations an arm whose full stiffness is negative on the lever
falls away from its posture, with or without the vehicle (the pilot at the lever,
``docs/pilot-at-the-lever.md``). The nonlinear arm has no short-range stiffness and no reflex:
its linear counterpart is the full stiffness alone, whatever the run's SRS γ.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_coupling.elements import ForwardPath
from arm_coupling.errors import PilotModelError
from arm_coupling.loop import NO_ELEMENTS, BounceLoop, measured_oscillation
from arm_coupling.pilots import PassivePilot
from arm_coupling.rotorcraft import HoverRotorcraft
from arm_dynamics.forward import ATOL, RTOL, LeverHold, hold
from arm_impedance.constrained import ConstrainedLever, constrained_lever
from arm_impedance.linearisation import linearise
from arm_impedance.variants import variants

from ..errors import StudyError
from ..instants import impedance_stage, instant_posture, recorded_instants, srs_gamma, tlam_level
from .compute import Study, reference_instant


@dataclass(frozen=True)
class CoupledHistory:
    """A coupled run: times t [s] (n,), heave velocity w [m/s] (n,), lever angle φ [rad] (n,)
    and blade pitch δθ [rad] (n,); ``evaluations`` of the right-hand side."""

    t: NDArray[np.float64]
    heave_velocity: NDArray[np.float64]
    lever_angle: NDArray[np.float64]
    pitch: NDArray[np.float64]
    evaluations: int


def simulate_nonlinear(arm: LeverHold, rotorcraft: HoverRotorcraft, gearing: float,
                       duration: float, gust: float = 0.01, *, inflow: str = "quasi-steady",
                       path: ForwardPath = NO_ELEMENTS, step: float = 2e-3) -> CoupledHistory:
    """The nonlinear arm and the vehicle from rest after a heave gust w(0) = ``gust`` [m/s]
    (module docstring), DOP853 at the forward simulation's tolerances, states every ``step``.

    Raises:
        StudyError: An integration that fails.
    """
    from scipy.integrate import solve_ivp

    a_r, b_r, c_r, d_r = rotorcraft.state_space(inflow=inflow)
    a_f, b_f, c_f, d_f = path.state_space()
    n_r, n_f = a_r.shape[0], a_f.shape[0]
    model = arm.model
    base = model.inertial_field(None)
    per_unit = model.inertial_field(np.array([0.0, 0.0, 1.0])) - base
    from arm_dynamics.kernels import forward as _k

    fixed = (arm.bias, arm.pivot, arm.axis, arm.offset, arm.rotation0, arm.hardware,
             arm.baumgarte)
    g = float(gearing)

    def parts(x):
        xa, xr, xf = x[:16], x[16:16 + n_r], x[16 + n_r:]
        command = g * xa[7]
        theta = float(c_f[0] @ xf) + float(d_f[0, 0]) * command
        a_z = float(c_r[0] @ xr) + float(d_r[0, 0]) * theta
        return xa, xr, xf, command, theta, a_z

    def rhs(_t, x):
        xa, xr, xf, command, theta, a_z = parts(x)
        out = np.empty_like(x)
        out[:16] = _k.derivative(model.data, np.ascontiguousarray(xa), arm.activation,
                                 base + a_z * per_unit, *fixed)
        out[16:16 + n_r] = a_r @ xr + b_r[:, 0] * theta
        out[16 + n_r:] = a_f @ xf + b_f[:, 0] * command
        return out

    x0 = np.concatenate([arm.initial_state, np.zeros(n_r + n_f)])
    x0[16] = float(gust)
    t_eval = np.arange(0.0, duration + 0.5 * step, step)
    sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), x0, method="DOP853", t_eval=t_eval,
                    rtol=RTOL, atol=ATOL)
    if not sol.success:
        raise StudyError(f"the coupled simulation failed at t = {sol.t[-1]:.4f} s: "
                         f"{sol.message}")
    pitch = np.array([parts(x)[4] for x in sol.y.T])
    return CoupledHistory(sol.t, sol.y[16], sol.y[7], pitch, int(sol.nfev))


def constrained_pilot(linear: ConstrainedLever, name: str = "arm, both free motions"
                      ) -> PassivePilot:
    """The linear model with both free motions as a pilot transfer function a_z → φ (its state
    space, :meth:`ConstrainedLever.state_space`, through ``scipy.signal.ss2tf``).

    Raises:
        PilotModelError: Not stable (the full stiffness negative on the lever).
    """
    from scipy.signal import ss2tf

    a, b, c = linear.state_space()
    num, den = ss2tf(a, b[:, None], c[None, :], np.zeros((1, 1)))
    return PassivePilot(name, tuple(np.trim_zeros(num[0], "f")), tuple(den))


def simulate_linear(pilot: PassivePilot, rotorcraft: HoverRotorcraft, gearing: float,
                    duration: float, gust: float = 0.01, *, inflow: str = "quasi-steady",
                    path: ForwardPath = NO_ELEMENTS, step: float = 2e-3
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(t, w, φ) of the linear loop with ``pilot`` from the same rest and gust."""
    loop = BounceLoop(rotorcraft, pilot, inflow, path)
    x0 = np.zeros(loop.size)
    x0[0] = float(gust)
    samples = int(round(duration / step)) + 1
    t, x = loop.simulate(gearing, x0, duration, samples)
    c_p = pilot.state_space()[2][0]
    return t, x[:, 0], x[:, -len(c_p):] @ c_p


#: The study's coupled runs: the gearings over G_crit, the flight time [s], the heave gust
#: [m/s] (small: the nonlinear arm's response is compared with its linearisation's) and the
#: time from which the growth or decay and the frequency are measured [s].
FACTORS = (0.9, 1.1)
DURATION_S = 10.0
GUST_MPS = 0.01
MEASURED_FROM_S = 4.0


@dataclass(frozen=True)
class NonlinearRun:
    """The nonlinear arm and its linearisation in the loop at one gearing.

    Attributes:
        factor: G over the linear loop's G_crit.
        gearing: G [rad/rad].
        nonlinear: The nonlinear arm's history.
        linear_heave_velocity: w(t) [m/s] of the linear loop (n,), at ``nonlinear.t``.
        linear_lever_angle: φ(t) [rad] of the linear loop (n,).
        root: The linear loop's bounce root [1/s] (its least-damped oscillatory root).
        measured_nonlinear: (σ [1/s], ω [rad/s]) measured on the nonlinear lever angle from
            :data:`MEASURED_FROM_S` on, the slow heave subsidence taken out by a moving
            average over one bounce period (:func:`arm_coupling.loop.measured_oscillation`).
        measured_linear: The same, measured on the linear lever angle: the root itself, to
            the measurement's accuracy.
    """

    factor: float
    gearing: float
    nonlinear: CoupledHistory
    linear_heave_velocity: NDArray[np.float64]
    linear_lever_angle: NDArray[np.float64]
    root: complex
    measured_nonlinear: tuple[float, float]
    measured_linear: tuple[float, float]

    @property
    def deviation(self) -> float:
        """max |φ_nonlinear − φ_linear| / max |φ_linear| over the run."""
        phi = self.linear_lever_angle
        return float(np.abs(self.nonlinear.lever_angle - phi).max() / np.abs(phi).max())


@dataclass(frozen=True)
class NonlinearStudy:
    """The study's coupled runs with the nonlinear arm (:func:`nonlinear_coupled`).

    Attributes:
        run: The run's name.
        t: The instant [s], or None when no instant's arm is stable with the full stiffness
            (then ``runs`` is empty and ``note`` says why).
        critical_gearing: The linear loop's G_crit [rad/rad] (None: stable at every gearing
            searched, or no instant).
        runs: One :class:`NonlinearRun` per factor.
        note: Why there are no runs ("" when there are).
    """

    run: str
    t: float | None
    critical_gearing: float | None
    runs: list[NonlinearRun]
    note: str = ""


def least_damped_oscillatory(roots: NDArray[np.complex128]) -> complex:
    """The oscillatory root (Im > 0) of largest real part [1/s]."""
    oscillatory = roots[roots.imag > 1e-6]
    return complex(oscillatory[np.argmax(oscillatory.real)])


def nonlinear_coupled(study: Study, factors: Sequence[float] = FACTORS,
                      duration: float = DURATION_S) -> NonlinearStudy:
    """The first run's reference instant (or the stable instant nearest it, module
    docstring): the nonlinear arm and its linearisation with both free motions, each closed
    with the study's vehicle and loop elements at ``factors`` × the linear loop's G_crit, from
    rest after a :data:`GUST_MPS` heave gust, for ``duration`` seconds.

    Raises:
        StudyError: An integration that fails.
    """
    run, ref = reference_instant(study)
    meta, recorded = recorded_instants(run.path)
    stage = impedance_stage(meta, tlam_level(run.path, meta), srs_gamma(run.path, meta))
    model, hw, config = stage.model, stage.hardware, stage.config
    order = sorted(range(len(recorded)), key=lambda j: abs(recorded[j][0] * 1e-9 - ref.t))
    for j in order:
        stamp, kin, act = recorded[j][:3]
        q, a = instant_posture(stage, kin, act)
        rest = linearise(model, q, np.zeros(7), a, stage.lever_twist(q))
        full = variants(rest, hw.stiffness, hw.inertia).joint_stiffness[3]
        try:
            pilot = constrained_pilot(constrained_lever(model, rest, full, hardware=hw))
        except PilotModelError:
            continue
        t = stamp * 1e-9
        loop = BounceLoop(study.rotorcraft, pilot, study.inflow, study.path)
        g_crit = loop.critical_gearing(study.max_gearing)
        if g_crit is None:
            return NonlinearStudy(run.path.name, t, None, [], "the loop with the arm's "
                                  f"linearisation at {t:.1f} s stays stable up to G = "
                                  f"{study.max_gearing:g}")
        arm = hold(model, q, a, config.lever_pivot_m, config.lever_axis,
                   (hw.inertia, hw.damping, hw.stiffness))
        runs = []
        for factor in factors:
            g = float(factor) * g_crit
            nl = simulate_nonlinear(arm, study.rotorcraft, g, duration, GUST_MPS,
                                    inflow=study.inflow, path=study.path)
            _, w, phi = simulate_linear(pilot, study.rotorcraft, g, duration, GUST_MPS,
                                        inflow=study.inflow, path=study.path)
            late = nl.t >= MEASURED_FROM_S
            root = least_damped_oscillatory(loop.eigenvalues(g))
            period = 2 * np.pi / root.imag
            runs.append(NonlinearRun(
                float(factor), g, nl, w, phi, root,
                measured_oscillation(nl.t[late], nl.lever_angle[late], period),
                measured_oscillation(nl.t[late], phi[late], period)))
        return NonlinearStudy(run.path.name, t, g_crit, runs)
    return NonlinearStudy(run.path.name, None, None, [], f"no instant of {run.path.name} has "
                          "an arm stable on the lever with the full stiffness: with frozen "
                          "activations it falls away from its posture")
