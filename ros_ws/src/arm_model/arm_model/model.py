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

from . import kernels, muscle_law
from .anthropometry import ArmParameters, build_parameters
from .data import load_geometry, load_joints, load_muscles, load_presets
from .errors import ArmModelError, UnknownPresetError, UnknownSideError
from .kernels import batch as kbatch
from .kernels import dynamics as kdyn
from .kernels import kinematics as kkin
from .kernels import muscles as kmus
from .kernels.kinematics import Frames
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
    arr = np.ascontiguousarray(value, dtype=float)
    if arr.shape != (size,):
        raise ArmModelError(f"{what} must have shape ({size},), got {arr.shape}")
    return arr


def _as_postures(value: ArrayLike, rows: int | None = None, what: str = "q"
                 ) -> NDArray[np.float64]:
    """Joint values (7,) or a stack (N, 7) (exactly ``rows`` rows if given), contiguous."""
    arr = np.ascontiguousarray(value, dtype=float)
    if arr.shape == (7,) and rows is None:
        return arr
    if arr.ndim != 2 or arr.shape[1] != 7 or (rows is not None and arr.shape[0] != rows):
        want = "(7,) or (N, 7)" if rows is None else f"({rows}, 7)"
        raise ArmModelError(f"{what} must have shape {want}, got {arr.shape}")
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
        self._gravity_r = self._s @ self.gravity
        #: The compiled kernels' view of this arm (internal right-arm world).
        self.data = kernels.pack(params, self._s @ self.shoulder,
                                 self._s @ self.trunk_rotation @ self._s, self._gravity_r)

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

    @property
    def reach(self) -> float:
        """Farthest the grip can be from the shoulder centre [m]: the straight arm, humerus plus
        the elbow-to-wrist distance along the offset forearm axis plus wrist to grip."""
        p = self.params
        wrist_to_grip = float(np.linalg.norm(p.grip - np.array([0.0, -p.axis_offset, 0.0])))
        return float(p.humerus_length + np.hypot(p.forearm_length, 2 * p.axis_offset)
                     + wrist_to_grip)

    # ----------------------------------------------------------------- kinematics
    # Every method accepts one posture q (7,); those marked "(N, 7)" also take a stack of
    # postures and loop over it in compiled code (kernels.batch).

    def frames(self, q: ArrayLike) -> Frames:
        """Body poses and joint axes in the *internal right-arm* world (mirrored for the left)."""
        return kkin.forward(self.data, _as_vector(q, 7, "q"))

    def _world_pose(self, position, rotation):
        return self._s @ position, self._s @ rotation @ self._s

    def body_poses(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World frame origins (5, 3) [m] and orientations (5, 3, 3) of trunk, humerus, ulna,
        radius and hand."""
        f = self.frames(q)
        return f.origin @ self._s.T, self._s @ f.rotation @ self._s

    def skeleton(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joint centres (3, 3) [m] (shoulder, elbow, wrist) and the bone chain (4, 3) [m]
        (shoulder, elbow, wrist, grip), world frame: what a visualiser draws."""
        origins, rotations = self.body_poses(q)
        grip, _ = self.hand_pose(q)
        p = self.params
        # the wrist in the forearm's frame of the right-arm model, mirrored like the frames
        # (a left arm's world rotations are S R S: the offset needs its S too)
        wrist = origins[3] + rotations[3] @ (self._s @ np.array([p.forearm_length,
                                                                 -p.axis_offset, 0.0]))
        chain = np.array([origins[1], origins[2], wrist, grip])
        return chain[:3], chain

    def hand_pose(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Grip point position [m] (3,) and hand frame orientation (3, 3), world frame.
        (N, 7): positions (N, 3) and orientations (N, 3, 3)."""
        q = _as_postures(q)
        if q.ndim == 2:
            points, rotations = kbatch.hand_poses(self.data, q)
            return points @ self._s.T, self._s @ rotations @ self._s
        f = kkin.forward(self.data, q)
        return self._world_pose(kkin.grip_point(self.data, f), f.rotation[4])

    def hand_jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """Hand Jacobian [v; w] at the grip point, world frame, shape (6, 7)."""
        return self._s6 @ kkin.hand_jacobian(self.data, self.frames(q))

    def hand_bias(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """The J-dot q-dot term of the hand [m/s^2; rad/s^2], shape (6,): hand acceleration
        is ``J @ qdd + hand_bias(q, qd)``."""
        return self._s6 @ kkin.hand_bias(self.data, self.frames(q), _as_vector(qd, 7, "qd"))

    def hand_jacobian_derivative(self, q: ArrayLike) -> NDArray[np.float64]:
        """dJ/dq of the hand Jacobian: D[k, i, j] = d J[k, i] / d q_j, shape (6, 7, 7).

        ``D @ qd`` is J-dot. The linear rows are the grip point's Hessian (symmetric in i, j);
        the angular rows are not symmetric (angular velocity is not the derivative of a
        coordinate).
        """
        d = kkin.hand_jacobian_derivative(self.data, self.frames(q))
        return np.einsum("kl,lij->kij", self._s6, d)

    # ----------------------------------------------------------------- muscles
    def muscle_points(self, q: ArrayLike) -> NDArray[np.float64]:
        """World positions of origin and insertion of every muscle [m], shape (25, 2, 3)."""
        p1, p2 = kmus.muscle_points(self.data, self.frames(q))
        return np.stack([p1, p2], axis=1) @ self._s.T

    def muscle_lengths(self, q: ArrayLike) -> NDArray[np.float64]:
        """Musculotendon lengths l [m] (straight lines origin-insertion), shape (25,);
        (N, 7): (N, 25)."""
        q = _as_postures(q)
        if q.ndim == 2:
            return kbatch.muscle_jacobians(self.data, q)[0]
        return kmus.muscle_lengths(self.data, kkin.forward(self.data, q))

    def muscle_geometry(self, q: ArrayLike, hessian: bool = True) -> MuscleGeometry:
        r"""Lengths, length Jacobian and (optionally) length Hessians (see
        :mod:`arm_model.kernels.muscles` for the formulas)."""
        f = self.frames(q)
        if hessian:
            return MuscleGeometry(*kmus.muscle_hessians(self.data, f))
        return MuscleGeometry(*kmus.muscle_jacobian(self.data, f), None)

    def muscle_length_jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """L = dl/dq [m/rad], shape (25, 7); (N, 7): (N, 25, 7)."""
        q = _as_postures(q)
        if q.ndim == 2:
            return kbatch.muscle_jacobians(self.data, q)[1]
        return kmus.muscle_jacobian(self.data, kkin.forward(self.data, q))[1]

    def muscle_length_hessian(self, q: ArrayLike) -> NDArray[np.float64]:
        """d2l/dq2 [m/rad^2], shape (25, 7, 7)."""
        return self.muscle_geometry(q).hessian

    def weighted_length_hessian(self, q: ArrayLike, weights: ArrayLike) -> NDArray[np.float64]:
        r""":math:`\sum_i w_i\,\partial^2 l_i/\partial q^2` (7, 7) for weights (25,) (forces [N]
        give [N m/rad]: the geometric stiffness of the muscle paths)."""
        w = np.ascontiguousarray(np.broadcast_to(np.asarray(weights, dtype=float), (25,)))
        return kmus.weighted_hessian(self.data, self.frames(q), w)[2]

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
        """M(q) [kg m^2], shape (7, 7); (N, 7): (N, 7, 7)."""
        q = _as_postures(q)
        if q.ndim == 2:
            return kbatch.mass_matrices(self.data, q)
        return kdyn.mass_matrix(self.data, kkin.forward(self.data, q))

    def gravity_torque(self, q: ArrayLike, base_acceleration: ArrayLike | None = None
                       ) -> NDArray[np.float64]:
        """g(q) [N m], shape (7,): the torque that holds the arm still against gravity
        (and against an optional world-frame cockpit acceleration [m/s^2] (3,));
        (N, 7): (N, 7)."""
        q = _as_postures(q)
        field = self._field(base_acceleration)
        if q.ndim == 2:
            return kbatch.gravity_torques(self.data, q, field)
        return kdyn.gravity_torque(self.data, kkin.forward(self.data, q), field)

    def bias_torque(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """Coriolis and centrifugal torques h(q, qd) [N m], shape (7,)."""
        return self.inverse_dynamics_terms(q, qd, np.zeros(7))[2]

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                         base_acceleration: ArrayLike | None = None) -> NDArray[np.float64]:
        """Joint torques tau = M qdd + h + g [N m], shape (7,), gravity included.

        (N, 7) q, qd, qdd: (N, 7) torques; ``base_acceleration`` then (3,) or (N, 3)."""
        q = _as_postures(q)
        if q.ndim == 2:
            n = q.shape[0]
            qd, qdd = _as_postures(qd, n, "qd"), _as_postures(qdd, n, "qdd")
            field = self._fields(base_acceleration, n)
            return kbatch.inverse_dynamics_many(self.data, q, qd, qdd, field)
        return self.inverse_dynamics_terms(q, qd, qdd, base_acceleration)[0]

    def inverse_dynamics_terms(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                               base_acceleration: ArrayLike | None = None):
        """(tau, M, h, g) at once, sharing the kinematics."""
        return kdyn.inverse_dynamics(self.data, self.frames(q), _as_vector(qd, 7, "qd"),
                                     _as_vector(qdd, 7, "qdd"), self._field(base_acceleration))

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float:
        """Kinetic energy [J]."""
        return float(kdyn.kinetic_energy(self.data, self.frames(q), _as_vector(qd, 7, "qd")))

    def potential_energy(self, q: ArrayLike) -> float:
        """Gravitational potential energy [J] (zero at the world origin)."""
        return float(kdyn.potential_energy(self.data, self.frames(q), self._gravity_r))

    def inertial_field(self, base_acceleration: ArrayLike | None = None, rows: int | None = None
                       ) -> NDArray[np.float64]:
        """The inertial field g - a_base [m/s^2] (3,) in the frame of :attr:`data` (the
        internal right-arm world), for a world-frame cockpit acceleration [m/s^2] (3,) or
        none: what the compiled dynamics kernels take as ``field``. With ``rows``: one field
        per sample, (rows, 3), for an acceleration (3,) or (rows, 3) (contiguous)."""
        if rows is not None:
            return self._fields(base_acceleration, rows)
        return self._field(base_acceleration)

    def _field(self, base_acceleration) -> NDArray[np.float64]:
        """The inertial field g - a_base [m/s^2] in the internal frame, (3,)."""
        if base_acceleration is None:
            return self._gravity_r
        return self._gravity_r - self._s @ _as_vector(base_acceleration, 3, "base_acceleration")

    def _fields(self, base_acceleration, n: int) -> NDArray[np.float64]:
        """The field per sample, (n, 3)."""
        if base_acceleration is None:
            return np.ascontiguousarray(np.broadcast_to(self._gravity_r, (n, 3)))
        a = np.asarray(base_acceleration, dtype=float)
        if a.shape not in ((3,), (n, 3)):
            raise ArmModelError(f"base_acceleration must have shape (3,) or ({n}, 3), "
                                f"got {a.shape}")
        return np.ascontiguousarray(self._gravity_r - np.broadcast_to(a, (n, 3)) @ self._s.T)

    # ----------------------------------------------------------------- export
    def to_urdf(self) -> str:
        """URDF of the rigid-body part (see :mod:`arm_model.urdf`)."""
        from .urdf import to_urdf

        return to_urdf(self)
