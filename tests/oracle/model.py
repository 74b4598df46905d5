r"""The public model API: :class:`ArmModel`.

One :class:`ArmModel` is one subject's arm (a preset, a side) placed in the cockpit (world)
frame by a shoulder position and a trunk orientation. Joint coordinates, torques and muscle
quantities are the same for both sides (the same q means the same anatomical posture);
world-frame quantities of the left arm are the mirror images, through the sagittal plane
y = 0, of a right arm placed in the mirrored cockpit (SPEC section 4):

* points: :math:`p_L = S p_R`, rotations: :math:`R_L = S R_R S`, :math:`S = \mathrm{diag}(1,-1,1)`
  (the left body frames keep x along the bone and z up; their y points laterally);
* twists and 6x6 matrices: :math:`\Sigma = \mathrm{diag}(1,-1,1,-1,1,-1)`, :math:`J_L = \Sigma J_R`,
  :math:`K_L = \Sigma K_R \Sigma`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_model.anthropometry import HAND, ArmParameters, build_parameters
from arm_model.data import load_geometry, load_joints, load_muscles, load_presets
from arm_model.errors import ArmModelError, UnknownPresetError, UnknownSideError

from . import dynamics, muscle_law
from .kinematics import (
    ChainGeometry,
    Frames,
    angular_bias,
    angular_jacobian,
    angular_jacobian_derivative,
    forward,
    point_bias,
    point_hessians,
    point_jacobians,
    projected_point_hessians,
)
from .rotations import nearest_rotation

#: Standard gravity [m/s^2], world -z.
GRAVITY = np.array([0.0, 0.0, -9.80665])
#: Sagittal mirror of points.
MIRROR = np.diag([1.0, -1.0, 1.0])
#: Sagittal mirror of 6-vectors [x y z thx thy thz] (twists, wrenches).
MIRROR6 = np.diag([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
SIDES = ("left", "right")
BODY_NAMES = ("trunk", "humerus", "ulna", "radius", "hand")


DATA_FILES = ("segments.yaml", "geometry.yaml", "muscles.yaml", "joints.yaml")


@lru_cache(maxsize=4)
def _model_data(data_dir: str | None = None):
    """(presets, geometry, muscles, joints) from the shipped data, or from ``data_dir``
    (a folder with the four files of :data:`DATA_FILES`, e.g. an edited copy of the shipped
    ones; a file missing there is taken from the shipped data)."""
    from pathlib import Path

    def path(name):
        if data_dir is None:
            return None
        candidate = Path(data_dir) / name
        return candidate if candidate.exists() else None

    return (load_presets(path("segments.yaml")), load_geometry(path("geometry.yaml")),
            load_muscles(path("muscles.yaml")), load_joints(path("joints.yaml")))


def _shipped_data():
    return _model_data(None)


def preset_names() -> list[str]:
    """Names of the shipped presets."""
    return list(_shipped_data()[0])


@dataclass(frozen=True)
class MuscleGeometry:
    """Muscle path quantities at one posture.

    Attributes:
        lengths: l [m], shape (25,).
        jacobian: L = dl/dq [m/rad], shape (25, 7).
        hessian: d2l/dq2 [m/rad^2], shape (25, 7, 7), or None if not requested.
    """

    lengths: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    hessian: NDArray[np.float64] | None


def _as_vector(value: ArrayLike, size: int, what: str) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ArmModelError(f"{what} must have shape ({size},), got {arr.shape}")
    return arr


class ArmModel:
    """A subject's arm: kinematics, muscles and rigid-body dynamics in minimal coordinates.

    Create one with :meth:`preset`. All inputs and outputs are SI: q [rad], qd [rad/s],
    qdd [rad/s^2], lengths [m], forces [N], torques [N m]; world frame = cockpit frame.
    """

    def __init__(self, params: ArmParameters, side: str = "right",
                 shoulder: ArrayLike = (0.0, 0.0, 0.0),
                 trunk_rotation: ArrayLike | None = None,
                 gravity: ArrayLike = GRAVITY) -> None:
        if side not in SIDES:
            raise UnknownSideError(side)
        self.params = params
        self.side = side
        self.shoulder = _as_vector(shoulder, 3, "shoulder")
        rt = np.eye(3) if trunk_rotation is None else np.asarray(trunk_rotation, dtype=float)
        if rt.shape != (3, 3) or not np.allclose(rt @ rt.T, np.eye(3), atol=1e-9) \
                or np.linalg.det(rt) < 0:
            raise ArmModelError("trunk_rotation must be a 3x3 rotation matrix")
        # Exactly orthonormal, so that exports (URDF rpy) describe the same frame to rounding.
        self.trunk_rotation = nearest_rotation(rt)
        self.gravity = _as_vector(gravity, 3, "gravity")
        left = side == "left"
        # Internally always a right arm; the left arm lives in the mirrored cockpit.
        self._s = MIRROR if left else np.eye(3)
        self._s6 = MIRROR6 if left else np.eye(6)
        self._chain = ChainGeometry.from_parameters(
            params, self._s @ self.shoulder, self._s @ self.trunk_rotation @ self._s)
        self._gravity_r = self._s @ self.gravity
        self._inertial = dynamics.InertialParameters(params.mass, params.inertia, params.com)
        self._frames_cache: dict[bytes, Frames] = {}

    # ----------------------------------------------------------------- construction
    @classmethod
    def preset(cls, name: str, side: str = "right", data_dir: str | None = None,
               **placement) -> ArmModel:
        """Build a shipped preset (``thesis_reference``, ``collective_pilot``, ``ectomorph``,
        ``endomorph``) for ``side`` (``"left"`` or ``"right"``).

        Keyword arguments (``shoulder``, ``trunk_rotation``, ``gravity``) place the arm in the
        cockpit; defaults: shoulder at the origin, trunk aligned with the world, standard gravity.
        ``data_dir`` reads the model data from a folder of edited copies of the shipped YAML
        files instead (any of ``segments.yaml``, ``geometry.yaml``, ``muscles.yaml``,
        ``joints.yaml``; the others stay the shipped ones).
        """
        presets, geometry, muscles, joints = _model_data(
            None if data_dir is None else str(data_dir))
        if name not in presets:
            raise UnknownPresetError(name, list(presets))
        if side not in SIDES:
            raise UnknownSideError(side)
        return cls(build_parameters(presets[name], geometry, muscles, joints), side, **placement)

    def placed(self, shoulder: ArrayLike, trunk_rotation: ArrayLike) -> ArmModel:
        """The same subject and side with another shoulder position and trunk orientation."""
        return ArmModel(self.params, self.side, shoulder, trunk_rotation, self.gravity)

    # ----------------------------------------------------------------- description
    @property
    def name(self) -> str:
        return self.params.preset.name

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.params.joints.names

    @property
    def joint_limits(self) -> NDArray[np.float64]:
        """Ranges of motion [rad], shape (7, 2) (lower, upper)."""
        return self.params.joints.ranges.copy()

    @property
    def muscle_names(self) -> tuple[str, ...]:
        return self.params.muscles.names

    @property
    def optimal_lengths(self) -> NDArray[np.float64]:
        """L0 [m], shape (25,)."""
        return self.params.optimal_length.copy()

    @property
    def peak_forces(self) -> NDArray[np.float64]:
        """F0 [N], shape (25,)."""
        return self.params.peak_force.copy()

    @property
    def body_names(self) -> tuple[str, ...]:
        return BODY_NAMES

    # ----------------------------------------------------------------- kinematics
    def frames(self, q: ArrayLike) -> Frames:
        """Body poses and joint axes in the *internal right-arm* world (mirrored for the left).

        The last few results are memoised by the exact bytes of q: the solvers evaluate pose,
        Jacobians, muscles and mass matrix at the same q in turn, and Frames is immutable.
        """
        q = _as_vector(q, 7, "q")
        key = q.tobytes()
        cached = self._frames_cache.get(key)
        if cached is None:
            cached = forward(self._chain, q)
            if len(self._frames_cache) >= 8:
                self._frames_cache.pop(next(iter(self._frames_cache)))
            self._frames_cache[key] = cached
        return cached

    def _world_pose(self, position, rotation):
        return self._s @ position, self._s @ rotation @ self._s

    def body_poses(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World frame origins (5, 3) [m] and orientations (5, 3, 3) of trunk, humerus, ulna,
        radius and hand."""
        f = self.frames(q)
        return f.origin @ self._s.T, self._s @ f.rotation @ self._s

    def hand_pose(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Grip point position (3,) [m] and hand frame orientation (3, 3), world frame."""
        f = self.frames(q)
        grip = f.origin[HAND] + f.rotation[HAND] @ self.params.grip
        return self._world_pose(grip, f.rotation[HAND])

    def _grip_terms(self, f: Frames):
        grip = (f.origin[HAND] + f.rotation[HAND] @ self.params.grip)[None, :]
        return grip, np.array([HAND])

    def hand_jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """Hand Jacobian [v; w] at the grip point, world frame, shape (6, 7)."""
        f = self.frames(q)
        grip, body = self._grip_terms(f)
        j = np.vstack([point_jacobians(f, body, grip)[0], angular_jacobian(f, HAND)])
        return self._s6 @ j

    def hand_bias(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """The J-dot q-dot term of the hand [m/s^2; rad/s^2], shape (6,): hand acceleration
        is ``J @ qdd + hand_bias(q, qd)``."""
        f = self.frames(q)
        qd = _as_vector(qd, 7, "qd")
        grip, body = self._grip_terms(f)
        lin = point_bias(point_hessians(f, body, grip), qd)[0]
        return self._s6 @ np.concatenate([lin, angular_bias(f, HAND, qd)])

    def hand_jacobian_derivative(self, q: ArrayLike) -> NDArray[np.float64]:
        """dJ/dq of the hand Jacobian: D[k, i, j] = d J[k, i] / d q_j, shape (6, 7, 7).

        ``D @ qd`` is J-dot. The linear rows are the grip point's Hessian (symmetric in i, j);
        the angular rows are not symmetric (angular velocity is not the derivative of a
        coordinate).
        """
        f = self.frames(q)
        grip, body = self._grip_terms(f)
        d = np.concatenate([point_hessians(f, body, grip)[0],
                            angular_jacobian_derivative(f, HAND)])
        return np.einsum("kl,lij->kij", self._s6, d)

    # ----------------------------------------------------------------- muscles
    def _attachment_points(self, f: Frames):
        p = self.params
        return f.points(p.muscle_origin, p.p1), f.points(p.muscle_insertion, p.p2)

    def muscle_points(self, q: ArrayLike) -> NDArray[np.float64]:
        """World positions of origin and insertion of every muscle [m], shape (25, 2, 3)."""
        p1, p2 = self._attachment_points(self.frames(q))
        return np.stack([p1, p2], axis=1) @ self._s.T

    def muscle_lengths(self, q: ArrayLike) -> NDArray[np.float64]:
        """Musculotendon lengths l [m] (straight lines origin-insertion), shape (25,)."""
        p1, p2 = self._attachment_points(self.frames(q))
        return np.linalg.norm(p2 - p1, axis=1)

    def muscle_geometry(self, q: ArrayLike, hessian: bool = True) -> MuscleGeometry:
        r"""Lengths, length Jacobian and (optionally) length Hessians.

        With :math:`d = P_2 - P_1`, :math:`l = |d|`, :math:`e = d/l`,
        :math:`D = \partial d/\partial q`:
        :math:`\partial l/\partial q = e^T D` and
        :math:`\partial^2 l/\partial q^2 = D^T (I - e e^T) D / l
        + \sum_k e_k \partial^2 d_k/\partial q^2`.
        """
        f = self.frames(q)
        p = self.params
        p1, p2 = self._attachment_points(f)
        d = p2 - p1
        length = np.linalg.norm(d, axis=1)
        e = d / length[:, None]
        dd = point_jacobians(f, p.muscle_insertion, p2) - point_jacobians(f, p.muscle_origin, p1)
        jac = np.einsum("nk,nki->ni", e, dd)
        hess = None
        if hessian:
            # D^T (I - e e^T) D / l  +  e . d2d/dq2
            de = np.einsum("nk,nki->ni", e, dd)
            hess = (np.einsum("nki,nkj->nij", dd, dd) - de[:, :, None] * de[:, None, :]) \
                / length[:, None, None]
            hess += projected_point_hessians(f, p.muscle_insertion, p2, e)
            hess -= projected_point_hessians(f, p.muscle_origin, p1, e)
        return MuscleGeometry(length, jac, hess)

    def muscle_length_jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """L = dl/dq [m/rad], shape (25, 7)."""
        return self.muscle_geometry(q, hessian=False).jacobian

    def muscle_length_hessian(self, q: ArrayLike) -> NDArray[np.float64]:
        """d2l/dq2 [m/rad^2], shape (25, 7, 7)."""
        return self.muscle_geometry(q).hessian

    def muscle_velocities(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """Lengthening velocities dl/dt = L qd [m/s], shape (25,)."""
        return self.muscle_length_jacobian(q) @ _as_vector(qd, 7, "qd")

    def _muscles(self, q: ArrayLike, qd: ArrayLike, a: ArrayLike
                 ) -> tuple[MuscleGeometry, muscle_law.MuscleState]:
        """Length geometry (no Hessians) and muscle-law state at one posture and velocity."""
        geo = self.muscle_geometry(q, hessian=False)
        state = muscle_law.evaluate(geo.lengths, geo.jacobian @ _as_vector(qd, 7, "qd"),
                                    np.broadcast_to(np.asarray(a, dtype=float), (25,)),
                                    self.params.optimal_length, self.params.peak_force)
        return geo, state

    def muscle_state(self, q: ArrayLike, qd: ArrayLike, a: ArrayLike) -> muscle_law.MuscleState:
        """Muscle forces and their derivatives for activations ``a`` (25,) (or a scalar)."""
        return self._muscles(q, qd, a)[1]

    def muscle_forces(self, q: ArrayLike, qd: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """Muscle tensions F [N], shape (25,)."""
        return self.muscle_state(q, qd, a).force

    def muscle_torques(self, q: ArrayLike, qd: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        r"""Joint torques produced by the muscles, :math:`\tau_m = -L^T F` [N m], shape (7,).

        A tension shortens its muscle, so it does positive work on joint motions with
        :math:`\dot l < 0`; hence the minus sign.
        """
        geo, state = self._muscles(q, qd, a)
        return -geo.jacobian.T @ state.force

    # ----------------------------------------------------------------- dynamics
    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """M(q) [kg m^2], shape (7, 7)."""
        return dynamics.mass_matrix(self.frames(q), self._inertial)

    def gravity_torque(self, q: ArrayLike, base_acceleration: ArrayLike | None = None
                       ) -> NDArray[np.float64]:
        """g(q) [N m], shape (7,): the torque that holds the arm still against gravity
        (and against an optional world-frame cockpit acceleration [m/s^2])."""
        return dynamics.gravity_torque(self.frames(q), self._inertial, self._gravity_r,
                                       self._mirror_base(base_acceleration))

    def bias_torque(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """Coriolis and centrifugal torques h(q, qd) [N m], shape (7,)."""
        return self.inverse_dynamics_terms(q, qd, np.zeros(7))[2]

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                         base_acceleration: ArrayLike | None = None) -> NDArray[np.float64]:
        """Joint torques tau = M qdd + h + g [N m], shape (7,), gravity included."""
        return self.inverse_dynamics_terms(q, qd, qdd, base_acceleration)[0]

    def inverse_dynamics_terms(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                               base_acceleration: ArrayLike | None = None):
        """(tau, M, h, g) at once, sharing the kinematics."""
        return dynamics.inverse_dynamics(
            self.frames(q), self._inertial, _as_vector(qd, 7, "qd"), _as_vector(qdd, 7, "qdd"),
            self._gravity_r, self._mirror_base(base_acceleration))

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float:
        """Kinetic energy [J]."""
        return dynamics.kinetic_energy(self.frames(q), self._inertial, _as_vector(qd, 7, "qd"))

    def potential_energy(self, q: ArrayLike) -> float:
        """Gravitational potential energy [J] (zero at the world origin)."""
        return dynamics.potential_energy(self.frames(q), self._inertial, self._gravity_r)

    def _mirror_base(self, base_acceleration):
        if base_acceleration is None:
            return None
        return self._s @ _as_vector(base_acceleration, 3, "base_acceleration")
