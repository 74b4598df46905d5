r"""A helicopter in hover on the heave axis: the airframe's vertical motion and the rotor's coning,
driven by collective pitch (the vehicle side of collective bounce).

The model (SI, z up, small perturbations about hover, every blade alike so only the collective
flap mode, the coning β, takes part):

* **airframe heave**, the whole aircraft of mass M with its N blades of first flap moment
  :math:`S_\beta` (kg m) about the hinge: :math:`M\dot w + N S_\beta \ddot\beta = \delta T`,
  w the vertical velocity [m/s];
* **blade flap** about a hinge at the rotor axis, flap inertia :math:`I_\beta` [kg m²], the
  rotating flap frequency :math:`\lambda_\beta\Omega` (centrifugal stiffness
  :math:`I_\beta\Omega^2` and, for a hingeless rotor, the equivalent spring of Padfield's
  centre-spring model: :math:`\lambda_\beta^2 = 1 + K_\beta/(I_\beta\Omega^2)`):
  :math:`S_\beta\dot w + I_\beta(\ddot\beta + \lambda_\beta^2\Omega^2\beta) = \delta M_\beta`
  (the hub's vertical acceleration loads the blade through its first moment);
* **blade-element aerodynamics**, lift slope a, chord c, radius R, rotor speed Ω, air density
  ρ, the air crossing the disc at :math:`v_i + w + r\dot\beta` (induced velocity, climb, flap
  rate) against the blade's :math:`\Omega r`:
  :math:`\delta T = N\tfrac{\rho c a}{2}[\tfrac{\Omega^2R^3}{3}\delta\theta
  - \tfrac{\Omega R^2}{2}(\delta v_i + w) - \tfrac{\Omega R^3}{3}\dot\beta]`,
  :math:`\delta M_\beta = \tfrac{\rho c a}{2}[\tfrac{\Omega^2R^4}{4}\delta\theta
  - \tfrac{\Omega R^3}{3}(\delta v_i + w) - \tfrac{\Omega R^4}{4}\dot\beta]`;
* **quasi-steady momentum inflow** (T = 2ρA v_i (v_i + w), A = πR²), linearised at the hover
  induced velocity :math:`v_{i0} = \sqrt{Mg/(2\rho A)}`:
  :math:`\delta T = 4\rho A v_{i0}\,\delta v_i + 2\rho A v_{i0}\,w`, solved with the thrust
  above for :math:`\delta v_i` (no inflow state: the default);
* or, with ``inflow="dynamic"``, **one-state dynamic inflow in hover** (Pitt & Peters, Vertica
  5:21-34, 1981, uniform mode; Carpenter & Fridovich, NACA TN 3044, 1953): the momentum balance
  with the apparent mass of the air :math:`m_a = \tfrac{8}{3}\rho R^3` (Pitt-Peters' 8/(3π)
  times ρπR³, equal to Carpenter & Fridovich's 63.7 % of the air sphere of radius R),
  :math:`m_a\,\delta\dot v_i + 4\rho A v_{i0}\,\delta v_i + 2\rho A v_{i0}\,w = \delta T`.
  Its time constant on a clamped rotor at fixed pitch is :math:`\tau_\lambda = m_a / (4\rho
  A v_{i0} + t_\lambda)`, t_λ the blade-element thrust per unit inflow
  (:meth:`HoverRotorcraft.inflow_time_constant`); without the blade-element term it is
  Padfield's :math:`0.849 / (4\lambda_0\Omega)`.

States x = [w, β, β̇] [m/s, rad, rad/s] (and δv_i [m/s] with dynamic inflow); input the
collective pitch δθ [rad]; outputs the cockpit's vertical acceleration :math:`\dot w` [m/s²]
(the cockpit moves with the airframe: no fuselage flexibility, no pitch) and w. The hover
heave derivatives of Padfield's Helisim tables (2007, Appendix 4B: Bo105 Z_w = −0.3220 1/s,
Z_θ0 = −92.96 m/s² per rad, z down; Lynx −0.3108 and −93.92) are reproduced within 1 %
(``tests/test_coupling.py``), and two closed forms check it: the hover heave damping of the
quasi-static theory,
:math:`Z_w = -\frac{2 a A_b \rho\,\Omega R\,\lambda_0}{(16\lambda_0 + a s) M}` (Padfield,
*Helicopter Flight Dynamics*, 2nd ed., 2007, chapter 4), A_b = N c R the blade area, s the
solidity, :math:`\lambda_0 = v_{i0}/\Omega R`, which the slow root approaches; and the coning
roots of a blade on a clamped hub with frozen inflow, :math:`s/\Omega = -\gamma/16 \pm
i\sqrt{\lambda_\beta^2 - (\gamma/16)^2}` (Lock number γ = ρ a c R⁴ / I_β; Johnson,
*Helicopter Theory*, 1980; Padfield 2007, chapter 3), the heavily damped mode whose phase lag
drives collective bounce.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, fields
from importlib import resources
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import NDArray

from .errors import RotorcraftParameterError

#: Standard gravity [m/s²] (the hover thrust is M g).
GRAVITY = 9.80665
#: Parameter sets shipped in ``arm_coupling/data/<name>.yaml``.
SHIPPED = ("bo105", "lynx")


@dataclass(frozen=True)
class HoverRotorcraft:
    """A helicopter's heave-axis parameters, SI.

    Attributes:
        name: Label for tables and plots.
        mass: All-up mass M [kg] (blades included).
        rotor_radius: R [m].
        rotor_speed: Ω [rad/s].
        blades: N.
        chord: Blade chord c [m].
        lift_slope: Blade section lift-curve slope a [1/rad].
        flap_inertia: One blade's flap inertia about the hinge I_β [kg m²].
        flap_frequency_ratio: λ_β, the rotating flap frequency over Ω (1 for a centrally hinged
            blade; above 1 for an offset hinge or a hingeless rotor's equivalent spring).
        blade_first_moment: One blade's first flap moment S_β [kg m]; None: a uniform blade's
            3 I_β / (2 R).
        air_density: ρ [kg/m³].
        source: Where the numbers come from.
    """

    name: str
    mass: float
    rotor_radius: float
    rotor_speed: float
    blades: int
    chord: float
    lift_slope: float
    flap_inertia: float
    flap_frequency_ratio: float
    blade_first_moment: float | None = None
    air_density: float = 1.225
    source: str = ""

    def __post_init__(self) -> None:
        positive = ("mass", "rotor_radius", "rotor_speed", "chord", "lift_slope", "flap_inertia",
                    "flap_frequency_ratio", "air_density")
        for key in positive:
            value = getattr(self, key)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
                raise RotorcraftParameterError(f"{self.name}: {key} must be a positive finite "
                                               f"number, got {value!r}")
        if not isinstance(self.blades, int) or self.blades < 1:
            raise RotorcraftParameterError(f"{self.name}: blades must be a positive integer, "
                                           f"got {self.blades!r}")
        if self.flap_frequency_ratio < 1.0:
            raise RotorcraftParameterError(
                f"{self.name}: flap_frequency_ratio must be >= 1 (centrifugal stiffness alone "
                f"gives 1), got {self.flap_frequency_ratio}")
        s = self.blade_first_moment
        if s is not None and (not isinstance(s, (int, float)) or not math.isfinite(s) or s <= 0):
            raise RotorcraftParameterError(f"{self.name}: blade_first_moment must be a positive "
                                           f"finite number, got {s!r}")
        if self.solidity >= 1.0:
            raise RotorcraftParameterError(f"{self.name}: the blades cover more than the disc "
                                           f"(solidity {self.solidity:.3g})")
        # the blades' share of the weight: N S_β ≤ M R would need blades heavier than the craft
        if self.blades * self.first_moment > self.mass * self.rotor_radius:
            raise RotorcraftParameterError(f"{self.name}: the blades' first flap moment exceeds "
                                           "the aircraft's M R")
        # blades of mass m_b each, with I_β ≥ m_b x_G² and M ≥ N m_b: N S_β² ≤ M I_β, and the
        # heave-flap mass matrix is positive definite
        if self.blades * self.first_moment ** 2 >= self.mass * self.flap_inertia:
            raise RotorcraftParameterError(
                f"{self.name}: N S_beta^2 = {self.blades * self.first_moment ** 2:.4g} must be "
                f"below M I_beta = {self.mass * self.flap_inertia:.4g} kg^2 m^2 (no blades "
                "have this first moment and inertia)")
        for inflow in ("quasi-steady", "dynamic"):
            worst = self.eigenvalues(inflow=inflow)[-1]
            if not worst.real < 0.0:
                raise RotorcraftParameterError(
                    f"{self.name}: the vehicle alone is unstable with {inflow} inflow (root "
                    f"{worst.real:.4g}{worst.imag:+.4g}j 1/s)")

    # -- derived quantities -----------------------------------------------------------------
    @property
    def first_moment(self) -> float:
        """S_β [kg m] of one blade."""
        if self.blade_first_moment is not None:
            return float(self.blade_first_moment)
        return 1.5 * self.flap_inertia / self.rotor_radius

    @property
    def disc_area(self) -> float:
        """A = πR² [m²]."""
        return math.pi * self.rotor_radius ** 2

    @property
    def solidity(self) -> float:
        """s = N c / (π R)."""
        return self.blades * self.chord / (math.pi * self.rotor_radius)

    @property
    def lock_number(self) -> float:
        """γ = ρ a c R⁴ / I_β."""
        return (self.air_density * self.lift_slope * self.chord * self.rotor_radius ** 4
                / self.flap_inertia)

    @property
    def tip_speed(self) -> float:
        """ΩR [m/s]."""
        return self.rotor_speed * self.rotor_radius

    @property
    def induced_velocity(self) -> float:
        """Hover induced velocity v_i0 = sqrt(M g / (2 ρ A)) [m/s]."""
        return math.sqrt(self.mass * GRAVITY / (2.0 * self.air_density * self.disc_area))

    @property
    def inflow_ratio(self) -> float:
        """λ0 = v_i0 / ΩR."""
        return self.induced_velocity / self.tip_speed

    @property
    def thrust_coefficient(self) -> float:
        """C_T = M g / (ρ A (ΩR)²) (= 2 λ0²)."""
        return self.mass * GRAVITY / (self.air_density * self.disc_area * self.tip_speed ** 2)

    def heave_damping_quasi_static(self) -> float:
        """Padfield's hover heave damping Z_w [1/s] (negative: damped), the flap taken as
        quasi-static: −2 a A_b ρ ΩR λ0 / ((16 λ0 + a s) M)."""
        lam, a = self.inflow_ratio, self.lift_slope
        blade_area = self.blades * self.chord * self.rotor_radius
        return -(2.0 * a * blade_area * self.air_density * self.tip_speed * lam
                 / ((16.0 * lam + a * self.solidity) * self.mass))

    def coning_roots_clamped(self) -> NDArray[np.complex128]:
        """Coning roots [1/s] of a blade on a clamped hub with frozen inflow,
        Ω(−γ/16 ± i sqrt(λ_β² − (γ/16)²)) (complex (2,), negative imaginary part first)."""
        zeta_omega = self.lock_number / 16.0
        disc = complex(self.flap_frequency_ratio ** 2 - zeta_omega ** 2)
        root = self.rotor_speed * (-zeta_omega + 1j * np.sqrt(disc))
        return np.array([root.conjugate(), root])

    # -- the linear model -------------------------------------------------------------------
    def _blade_element(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """δT and δM_β of the blade elements per [δθ, δv_i + w, β̇], (3,) each."""
        rho, c, a, r, om, n = (self.air_density, self.chord, self.lift_slope, self.rotor_radius,
                               self.rotor_speed, self.blades)
        q = 0.5 * rho * c * a
        thrust = np.array([n * q * om ** 2 * r ** 3 / 3.0, -n * q * om * r ** 2 / 2.0,
                           -n * q * om * r ** 3 / 3.0])
        moment = np.array([q * om ** 2 * r ** 4 / 4.0, -q * om * r ** 3 / 3.0,
                           -q * om * r ** 4 / 4.0])
        return thrust, moment

    @property
    def momentum_stiffness(self) -> float:
        """4 ρ A v_i0 [kg/s]: the momentum thrust per unit induced velocity in hover."""
        return 4.0 * self.air_density * self.disc_area * self.induced_velocity

    @property
    def apparent_mass(self) -> float:
        """m_a = (8/3) ρ R³ [kg], the air the dynamic inflow accelerates (module docstring)."""
        return 8.0 / 3.0 * self.air_density * self.rotor_radius ** 3

    def inflow_time_constant(self) -> float:
        """τ_λ = m_a / (4 ρ A v_i0 + t_λ) [s]: the dynamic inflow's time constant on a clamped
        rotor at fixed pitch (module docstring)."""
        thrust, _ = self._blade_element()
        return self.apparent_mass / (self.momentum_stiffness - thrust[1])

    def _aero(self, inflow_feedback: bool) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """δT and δM_β as linear maps of [δθ, w, β̇] after the inflow is solved, (3,) each."""
        (t_theta, t_lam, t_rate), (m_theta, m_lam, m_rate) = (
            np.array([1.0, -1.0, -1.0]) * v for v in self._blade_element())
        if not inflow_feedback:
            return (np.array([t_theta, -t_lam, -t_rate]), np.array([m_theta, -m_lam, -m_rate]))
        # momentum: δT = C δv_i + (C/2) w with C = 4 ρ A v_i0; with the blade element thrust
        # δT = t_θ δθ - t_λ (δv_i + w) - t_r β̇ this gives δT and then δv_i
        big_c = self.momentum_stiffness
        kappa = 1.0 / (1.0 + t_lam / big_c)
        thrust = kappa * np.array([t_theta, -0.5 * t_lam, -t_rate])
        inflow = (thrust - np.array([0.0, 0.5 * big_c, 0.0])) / big_c  # δv_i per [δθ, w, β̇]
        moment = np.array([m_theta, -m_lam, -m_rate]) - m_lam * inflow
        return thrust, moment

    def state_space(self, inflow_feedback: bool = True, clamped: bool = False,
                    inflow: str = "quasi-steady"
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                               NDArray[np.float64]]:
        """The linear model ẋ = A x + B δθ, y = C x + D δθ.

        Args:
            inflow_feedback: Solve the momentum inflow (default); False: the inflow frozen.
            clamped: The airframe held (w = 0, no heave): the coning alone.
            inflow: ``"quasi-steady"`` (default) or ``"dynamic"`` (one inflow state, module
                docstring; with ``inflow_feedback``).

        Returns:
            (A (n, n), B (n, 1), C (2, n), D (2, 1)) with x = [w, β, β̇] [m/s, rad, rad/s]
            (n = 3), or [w, β, β̇, δv_i] (n = 4) with dynamic inflow, and y = [ẇ, w]: the
            cockpit's vertical acceleration [m/s²] and velocity [m/s].

        Raises:
            RotorcraftParameterError: An unknown ``inflow``.
        """
        if inflow not in ("quasi-steady", "dynamic"):
            raise RotorcraftParameterError(f"inflow must be 'quasi-steady' or 'dynamic', got "
                                           f"{inflow!r}")
        n, s_b, i_b = self.blades, self.first_moment, self.flap_inertia
        spring = i_b * (self.flap_frequency_ratio * self.rotor_speed) ** 2
        mass = np.array([[self.mass, n * s_b], [s_b, i_b]])
        if inflow == "dynamic" and inflow_feedback:
            thrust, moment = self._blade_element()  # per [δθ, δv_i + w, β̇]
            # generalised forces on [w, β] per [δθ, w, β, β̇, δv_i]
            forces = np.array([[thrust[0], thrust[1], 0.0, thrust[2], thrust[1]],
                               [moment[0], moment[1], -spring, moment[2], moment[1]]])
        else:
            thrust, moment = self._aero(inflow_feedback)
            forces = np.array([[thrust[0], thrust[1], 0.0, thrust[2]],
                               [moment[0], moment[1], -spring, moment[2]]])
        if clamped:
            mass[0, :] = (1.0, 0.0)
            mass[1, 0] = 0.0
            forces[0, :] = 0.0
        acc = np.linalg.solve(mass, forces)  # [ẇ, β̈] per [δθ, w, β, β̇(, δv_i)]
        size = forces.shape[1] - 1
        a_mat = np.zeros((size, size))
        a_mat[0, :] = acc[0, 1:]
        a_mat[1, 2] = 1.0
        a_mat[2, :] = acc[1, 1:]
        b_mat = np.zeros((size, 1))
        b_mat[0, 0], b_mat[2, 0] = acc[0, 0], acc[1, 0]
        if size == 4:
            # m_a δv̇_i = δT - 4ρA v_i0 δv_i - 2ρA v_i0 w, δT the blade elements'
            big_c = self.momentum_stiffness
            row = np.array([thrust[1] - 0.5 * big_c, 0.0, thrust[2], thrust[1] - big_c])
            a_mat[3, :] = row / self.apparent_mass
            b_mat[3, 0] = thrust[0] / self.apparent_mass
        c_mat = np.vstack([a_mat[0], np.eye(size)[0]])
        d_mat = np.array([[b_mat[0, 0]], [0.0]])
        return a_mat, b_mat, c_mat, d_mat

    def eigenvalues(self, inflow_feedback: bool = True, clamped: bool = False,
                    inflow: str = "quasi-steady") -> NDArray[np.complex128]:
        """Roots of the open-loop vehicle [1/s] (3,; 4, with dynamic inflow), sorted by real
        part."""
        roots = np.linalg.eigvals(self.state_space(inflow_feedback, clamped, inflow)[0])
        return roots[np.argsort(roots.real)]

    def heave_root(self) -> float:
        """The slow real root [1/s]: the heave subsidence (the model's Z_w)."""
        roots = self.eigenvalues()
        real = roots[np.abs(roots.imag) < 1e-9 * np.abs(roots).max()]
        return float(real.real.max())

    def quasi_static_derivatives(self) -> tuple[float, float]:
        """The model's hover heave derivatives with the coning residualised (β̈ = β̇ = 0 solved
        for β): ẇ = Z_w w + Z_θ δθ, (Z_w [1/s], Z_θ [m/s² per rad]), z up: what a flight-
        mechanics table lists (with z down, Padfield's Z_θ0 has the opposite sign)."""
        a_mat, b_mat, _, _ = self.state_space()
        fast = np.linalg.solve(a_mat[1:, 1:], np.hstack([a_mat[1:, :1], b_mat[1:]]))
        z_w = a_mat[0, 0] - a_mat[0, 1:] @ fast[:, 0]
        z_theta = b_mat[0, 0] - a_mat[0, 1:] @ fast[:, 1]
        return float(z_w), float(z_theta)

    def coning_roots(self) -> NDArray[np.complex128]:
        """The coupled coning roots [1/s] (complex (2,)), airframe free, inflow solved."""
        roots = self.eigenvalues()
        return np.sort_complex(roots[np.abs(roots.imag) > 1e-9 * np.abs(roots).max()])

    def acceleration_response(self, frequency_hz, inflow: str = "quasi-steady"
                              ) -> NDArray[np.complex128]:
        """P(jω) = ẇ/δθ [m/s² per rad] at the given frequencies [Hz], the inflow quasi-steady
        or dynamic."""
        a_mat, b_mat, c_mat, d_mat = self.state_space(inflow=inflow)
        return _response(a_mat, b_mat, c_mat[:1], d_mat[:1], frequency_hz)


def _response(a_mat, b_mat, c_mat, d_mat, frequency_hz) -> NDArray[np.complex128]:
    """C (sI − A)⁻¹ B + D at s = 2πi f, SISO, for f [Hz] (any shape)."""
    f = np.asarray(frequency_hz, dtype=float)
    out = np.empty(f.shape, dtype=complex)
    eye = np.eye(a_mat.shape[0])
    for idx, fi in np.ndenumerate(f):
        s = 2j * np.pi * fi
        out[idx] = (c_mat @ np.linalg.solve(s * eye - a_mat, b_mat))[0, 0] + d_mat[0, 0]
    return out


_KEYS = {f.name for f in fields(HoverRotorcraft)}


def load_rotorcraft(name_or_path: str) -> HoverRotorcraft:
    """A shipped parameter set by name (:data:`SHIPPED`) or a YAML file of
    :class:`HoverRotorcraft`'s fields (SI).

    Raises:
        RotorcraftParameterError: An unknown name, an unreadable file, a missing or unknown
            key, or a value that is not physical.
    """
    if name_or_path in SHIPPED:
        text = resources.files("arm_coupling").joinpath(f"data/{name_or_path}.yaml").read_text()
        where = f"arm_coupling/data/{name_or_path}.yaml"
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise RotorcraftParameterError(
                f"{name_or_path}: no such rotorcraft file (shipped: {', '.join(SHIPPED)})")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise RotorcraftParameterError(f"{path}: cannot read: {exc}") from None
        where = str(path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise RotorcraftParameterError(f"{where}: not YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise RotorcraftParameterError(f"{where}: expected a mapping of parameters")
    unknown = set(data) - _KEYS
    if unknown:
        raise RotorcraftParameterError(f"{where}: unknown keys {sorted(unknown)}")
    required = {f.name for f in fields(HoverRotorcraft) if f.default is MISSING}
    missing = required - set(data)
    if missing:
        raise RotorcraftParameterError(f"{where}: missing keys {sorted(missing)}")
    try:
        return HoverRotorcraft(**data)
    except RotorcraftParameterError as exc:
        raise RotorcraftParameterError(f"{where}: {exc}") from None
