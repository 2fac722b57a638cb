r"""A serial arm whose links may be flexible: Pinocchio for the chain, the beams for the rest.

Generalised coordinates q = [theta_1..theta_N, phi] (relative joint angles, then the modal
coordinates of the flexible links in chain order, each link's M_f modes together), state
x = [theta, phi, dtheta, dphi] (docs/model.md, section 1.1). The equations of motion

.. math::  B(q)\,\ddot q + h(q, \dot q) = [\tau; 0]

come from one inverse dynamics, ID(q, dq, ddq) = B ddq + h, assembled from two parts:

- the rigid bodies through Pinocchio, on the URDF's chain extended by each flexible link's tip
  joints (:mod:`pinflex.model.chain`): q_p = S q, so the bodies' share of ID is
  S^T RNEA(S q, S dq, S ddq), and of B it is S^T CRBA(S q) S;
- the line mass of each flexible link f (:mod:`pinflex.model.line_mass`), which needs only its
  clamp frame's 6-D velocity and acceleration (its joint's, by the constant X_f = link.clamp):
  a wrench W_f handed to the RNEA as the external force -X_f^T W_f on the link's joint, and the
  modal rows of its own coordinates (docs/model.md, sections 3 and 3.3).

Under joint-acceleration control u = ddtheta (the paper's Eq. 17-19), ID's modal rows fix the
modal accelerations, ddphi = R1(x, u) = -B_pp^-1 (B_pt u + h_p), and its joint rows the torques,
tau = R2(x, u) = B_tt u + B_tp ddphi + h_t. Their derivatives follow from those of ID: with
P = d ID / d x at ddq = [u; R1], dR1/dx = -B_pp^-1 P_p and dR2/dx = P_t + B_tp dR1/dx.

Like Pinocchio's Model/Data, a :class:`FlexibleArm` holds constants only; per-evaluation buffers
live in an :class:`ArmData` (``arm.create_data()``). Every method takes an optional ``data``; without
one it uses the arm's own, so the arm is not thread-safe unless each thread brings its data.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InputError, ModelError, NonFiniteError
from .beam import EulerBernoulliBeam
from .checks import real_array
from .line_mass import LineMass
from .spatial_beam import SpatialBeam

__all__ = [
    "MODELS_DIR",
    "AccelerationControlDerivatives",
    "ArmData",
    "FlexibleArm",
    "FlexibleLink",
    "bundled_model",
    "load_paper_arm",
]

def _models_dir() -> Path:
    package = Path(__file__).resolve().parent.parent
    # An installed wheel carries the models inside the package; a source checkout beside it.
    for candidate in (package / "models", package.parent / "models"):
        if (candidate / "paper_arm.urdf").is_file():
            return candidate
    return package.parent / "models"


MODELS_DIR = _models_dir()


@dataclass(frozen=True, eq=False)
class FlexibleLink:
    """One flexible link of an arm: its beam and where it sits.

    name: the URDF link; beam: an EulerBernoulliBeam (bending in the link's xy plane) or a
    SpatialBeam; joint: the index in theta of the joint that turns it; modes: the slice of phi
    holding its modal coordinates; frame, pin_joint: its frame and joint in the extended
    Pinocchio model; deflection_joint: the Pinocchio joint of its first tip joint; clamp (6, 6):
    X = Ad(c^M_j), which takes the joint's LOCAL motion to the clamp frame's (the beam along
    its x axis), and clamp_rotation (3, 3) the clamp frame's axes in the joint's; line: the
    beam's :class:`~pinflex.model.line_mass.LineMass`.
    """

    name: str
    beam: EulerBernoulliBeam | SpatialBeam
    joint: int
    modes: slice
    frame: int
    pin_joint: int
    deflection_joint: int
    clamp: np.ndarray = field(default_factory=lambda: np.eye(6))
    clamp_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    line: LineMass | None = None

    def __post_init__(self) -> None:
        if self.line is None:
            object.__setattr__(self, "line", self.beam.line_mass())


class ArmData:
    """Per-evaluation buffers of a :class:`FlexibleArm` (Pinocchio's Data and the external
    forces); ``arm`` the arm that made them, the only one that may use them."""

    def __init__(self, arm: FlexibleArm) -> None:
        self.arm = arm
        self.pin = arm.model.createData()
        self.fext = pin.StdVec_Force()
        for _ in range(arm.model.njoints):
            self.fext.append(pin.Force.Zero())


@dataclass
class _FrameMotion:
    """A frame's raw motion at m states (:meth:`FlexibleArm._local_frame_motion`): spatial
    velocity and acceleration (m, 6) in LOCAL axes; the derivatives d v / d q_p, d a / d q_p,
    d a / d v_p and the Jacobian (m, 6, nv_p); the placement (m, 3), (m, 3, 3)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jacobian: np.ndarray | None = None
    v_dq: np.ndarray | None = None
    a_dq: np.ndarray | None = None
    a_dv: np.ndarray | None = None
    origin: np.ndarray | None = None
    rotation: np.ndarray | None = None


@dataclass
class _BeamFrame:
    """A flexible link's clamp frame motion [nu, alpha] (LOCAL, gravity folded into alpha's
    linear part, alpha_V - R^T g) at m states, (m, 12); with derivatives also d motion / d q and
    d motion / d dq (m, 12, n) and the clamp frame's Jacobian J (m, 6, n), all in the arm's q."""

    motion: np.ndarray
    d_q: np.ndarray | None = None
    d_dq: np.ndarray | None = None
    jacobian: np.ndarray | None = None


@dataclass
class _Evaluation:
    """B (m, n, n) at m states (:meth:`FlexibleArm._evaluate`); with the velocities also h =
    ID(q, dq, 0) (m, n) and each flexible link's frame at zero acceleration (motion and J)."""

    mass: np.ndarray
    bias: np.ndarray | None
    frames: list[_BeamFrame]


@dataclass(frozen=True)
class AccelerationControlDerivatives:
    """R1, R2 and their first derivatives (shapes for N joints, M modes, n = N + M).

    ddphi (M,), tau (N,); ddphi_dx (M, 2n), ddphi_du (M, N); tau_dx (N, 2n), tau_du (N, N);
    from the batch form, each with a leading axis of length m. Both are affine in u, so
    ddphi_du and tau_du do not depend on u.
    """

    ddphi: np.ndarray
    tau: np.ndarray
    ddphi_dx: np.ndarray
    ddphi_du: np.ndarray
    tau_dx: np.ndarray
    tau_du: np.ndarray


class FlexibleArm:
    """A serial chain of revolute joints (planar or spatial), any of whose links may be flexible.

    Build one with :meth:`from_urdf` or :func:`load_paper_arm`. Attributes:

    model : pinocchio.Model      the URDF's chain with each flexible link's tip joints
    flexible_links : tuple[FlexibleLink, ...]   in chain order
    coordinate_map : (nv_p, n)   S, with q_p = S q the extended model's coordinates
    deflection_matrix : (F, M)   the links' tip deflections delta = D phi (psi(L) = 1), a row
                                 per bending direction with modes
    n_joints (N), n_modes (M, all links), nq = N + M, nx = 2 nq
    gravity : (3,) m/s^2         in the base frame
    joint_names : list[str]      the N joints
    effort_limit, velocity_limit : (N,) from the URDF's <limit> (inf where absent)
    continuous : (N,) bool       the URDF's continuous joints (reported wrapped: wrap_angles)
    """

    def __init__(self, model: pin.Model, flexible_links: tuple[FlexibleLink, ...],
                 joint_ids: list[int], tip_frame: int, source: str = "<model>",
                 source_sha256: str | None = None, urdf: str | None = None,
                 package_dirs: tuple[str, ...] = ()) -> None:
        self.model = model
        #: the extended chain's URDF text (the tip joints added; an overlay resolved) and the
        #: folders its package:// meshes resolve in: Pinocchio's geometry of the arm is
        #: ``pin.buildGeomFromUrdfString(arm.model, arm.urdf, pin.VISUAL, arm.package_dirs)``
        self.urdf = urdf
        self.package_dirs = tuple(package_dirs)
        self.flexible_links = tuple(flexible_links)
        self.source = source
        #: the SHA-256 of the URDF's bytes as loaded: a file description of the arm names the
        #: file, and this tells whether it is still the same arm
        self.source_sha256 = source_sha256
        self.n_joints = len(joint_ids)
        self.n_modes = sum(link.beam.n_modes for link in self.flexible_links)
        self.nq = self.n_joints + self.n_modes
        self.nx = 2 * self.nq
        self.joint_names = [model.names[j] for j in joint_ids]
        #: the Pinocchio joints of theta_1..theta_N in the extended model
        self.pin_joints = list(joint_ids)
        self.gravity = np.array(model.gravity.linear)
        #: every joint of the extended model turns about the base z axis (the planar arms)
        self.is_planar = _turns_about_z_only(model)
        # A gravity along the axis of every joint keeps its direction in every link frame, so
        # the links' frames need no orientation for it (the planar arms under gravity along z).
        self._gravity_turns = bool(np.any(self.gravity != 0.0)) and not (
            self.is_planar and not np.any(self.gravity[:2] != 0.0))
        self._theta_v = np.array([model.joints[j].idx_v for j in joint_ids])
        self.coordinate_map = self._coordinate_map()
        self.coordinate_map.setflags(write=False)
        self.deflection_matrix = self._deflection_matrix()
        self.deflection_matrix.setflags(write=False)
        #: the row of deflection_matrix that is delta, the last flexible link's tip deflection
        #: along its e1 (its y: in the plane of a planar arm)
        self.tip_deflection_row = len(self.deflection_matrix) - len(
            self.flexible_links[-1].beam.deflection_rows)
        self.tip_frame = tip_frame
        self._lower = np.tril_indices(model.nv, -1)
        limits = self._theta_v
        self.effort_limit = np.where(model.effortLimit[limits] > 0,
                                     model.effortLimit[limits], np.inf)
        self.velocity_limit = np.where(model.velocityLimit[limits] > 0,
                                       model.velocityLimit[limits], np.inf)
        #: the URDF's <limit lower upper> of each joint (N,) rad, as Pinocchio read them
        #: (pinflex.ocp.joint_range_of says what they mean)
        self.lower_position_limit = np.array(model.lowerPositionLimit[limits])
        self.upper_position_limit = np.array(model.upperPositionLimit[limits])
        # a continuous joint reaches Pinocchio as a revolute one bounded by +-_UNBOUNDED
        self.continuous = ((self.lower_position_limit <= -_UNBOUNDED)
                           & (self.upper_position_limit >= _UNBOUNDED))
        self._data = self.create_data()

    def _coordinate_map(self) -> np.ndarray:
        """S (nv_p, n): theta_i at its joint; each tip joint its beam's row
        (:meth:`EulerBernoulliBeam.tip_coordinates`: a deflection sum_j phi_j, a slope
        sum_j psi_j'(L) phi_j, a twist sum_k theta_k)."""
        s = np.zeros((self.model.nv, self.nq))
        s[self._theta_v, np.arange(self.n_joints)] = 1.0
        for link in self.flexible_links:
            columns = np.arange(self.nq)[self.n_joints:][link.modes]
            for kind, row in link.beam.tip_coordinates().items():
                joint = self.model.getJointId(f"{link.name}__tip_{kind}")
                s[self.model.joints[joint].idx_v, columns] = row
        return s

    def _deflection_matrix(self) -> np.ndarray:
        """D (F, M): the tip deflections, each link's in its bending directions with modes
        (its y, then its z), in chain order: delta = D phi."""
        rows = []
        for link in self.flexible_links:
            row = np.zeros((len(link.beam.deflection_rows), self.n_modes))
            row[:, link.modes] = link.beam.deflection_rows
            rows.append(row)
        return np.concatenate(rows)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf(cls, path: str | Path, n_modes: int | dict | None = None,
                  damping_ratio: float | None = None,
                  gravity: tuple[float, float, float] | None = None,
                  geometric_stiffening: bool | None = None) -> FlexibleArm:
        """Load an arm from a URDF carrying a ``<pinflex>`` element (see :mod:`pinflex.model.description`).

        ``n_modes``, ``damping_ratio``, ``gravity`` and ``geometric_stiffening`` override the
        file's values (all but gravity a value for every flexible link, or one per flexible
        link in chain order). ``n_modes`` is a count (for a spatial link, of each bending
        direction that has modes) or a mapping of the ``<flexible_link>`` attributes "modes",
        "modes_2", "torsion_modes" to counts (``link.beam.modes_argument`` rebuilds a beam).
        Anything that is not a serial chain of revolute joints (planar about z for a version-1
        ``<pinflex>``), its last link flexible or its tip given, is a ModelError.
        """
        from .loading import load_arm  # the loader builds arms: it imports this module

        return load_arm(cls, path, n_modes=n_modes, damping_ratio=damping_ratio,
                        gravity=gravity, geometric_stiffening=geometric_stiffening)

    @property
    def beam(self) -> EulerBernoulliBeam:
        """The beam of the arm's only flexible link (an arm with several: ``flexible_links``)."""
        return self._only_link().beam

    @property
    def flexible_link(self) -> str:
        """The name of the arm's only flexible link (an arm with several: ``flexible_links``)."""
        return self._only_link().name

    @property
    def flexible_frame(self) -> int:
        """The Pinocchio frame of the arm's only flexible link."""
        return self._only_link().frame

    def _only_link(self) -> FlexibleLink:
        if len(self.flexible_links) != 1:
            names = ", ".join(link.name for link in self.flexible_links)
            raise ModelError(f"{self!r} has {len(self.flexible_links)} flexible links ({names}): "
                             "use arm.flexible_links")
        return self.flexible_links[0]

    def wrap_angles(self, theta: np.ndarray) -> np.ndarray:
        """Joint angles (..., N) rad with those of the continuous joints wrapped into (-pi, pi]
        (for reports: a turn more or less is the same pose there), the others as they are."""
        theta = np.array(theta, dtype=float)
        wrapped = np.pi - np.mod(np.pi - theta, 2.0 * np.pi)
        return np.where(self.continuous, wrapped, theta)

    def create_data(self) -> ArmData:
        """Fresh buffers for evaluations (one per thread)."""
        return ArmData(self)

    def natural_frequencies(self) -> np.ndarray:
        """omega (rad/s): each flexible link's clamped-loaded frequencies (clamped at its joint,
        loaded at its tip, docs/model.md section 2), links in chain order, modes ascending, (M,)."""
        return np.concatenate([link.beam.natural_frequencies for link in self.flexible_links])

    # ------------------------------------------------------------------ kinematics
    def _rigid_configuration(self, theta: np.ndarray) -> np.ndarray:
        """q_p of the undeformed arm, (..., nv_p)."""
        qp = np.zeros((*np.shape(theta)[:-1], self.model.nv))
        qp[..., self._theta_v] = theta
        return qp

    @property
    def task_dimension(self) -> int:
        """Z, the number of the tip's coordinates a task gives: 2 (x, y) for a planar arm, 3
        (x, y, z) for a spatial one."""
        return 2 if self.is_planar else 3

    def rigid_tip(self, theta: np.ndarray, data: ArmData | None = None) -> np.ndarray:
        """sigma(theta): the undeformed arm's tip in the base frame, (Z,) m (x, y for a planar
        arm: :attr:`task_dimension`)."""
        theta = self._vector(theta, self.n_joints, "theta")
        d = self._buffers(data).pin
        pin.forwardKinematics(self.model, d, self._rigid_configuration(theta))
        tip = pin.updateFramePlacement(self.model, d, self.tip_frame).translation
        return tip[:self.task_dimension].copy()

    def elastic_tip(self, q: np.ndarray, data: ArmData | None = None) -> np.ndarray:
        """The deformed arm's tip in the base frame, (Z,) m: p_N + R_N (L_N, delta_N) for a
        flexible last link, on a chain whose every flexible link is deformed."""
        q = self._vector(q, self.nq, "q")
        d = self._buffers(data).pin
        pin.forwardKinematics(self.model, d, self.coordinate_map @ q)
        tip = pin.updateFramePlacement(self.model, d, self.tip_frame).translation
        return tip[:self.task_dimension].copy()

    def elastic_tip_batch(self, q: np.ndarray, data: ArmData | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
        """The deformed tip p_e(q) at m configurations q (m, n): (m, Z) m, and its Jacobian
        d p_e / d q = J_tip(S q) S (m, Z, n), J_tip the tip frame's (world-aligned) Jacobian."""
        q = self._matrix(q, self.nq, "q")
        d = self._buffers(data).pin
        qp = q @ self.coordinate_map.T
        m, nv, z = len(q), self.model.nv, self.task_dimension
        position, frame_jacobian = np.empty((m, z)), np.empty((m, z, nv))
        for k in range(m):
            frame_jacobian[k] = pin.computeFrameJacobian(
                self.model, d, qp[k], self.tip_frame,
                pin.LOCAL_WORLD_ALIGNED).reshape(6, nv)[:z]
            position[k] = d.oMf[self.tip_frame].translation[:z]   # updated by the Jacobian
        return position, frame_jacobian @ self.coordinate_map

    def rigid_tip_motion_batch(self, theta: np.ndarray, dtheta: np.ndarray, ddtheta: np.ndarray,
                               data: ArmData | None = None, derivatives: bool = False
                               ) -> dict[str, np.ndarray]:
        """The rigid tip's position, velocity and (classical) acceleration at m joint states.

        theta, dtheta, ddtheta (m, N). Returns, in the base frame (Z = :attr:`task_dimension`
        rows), 'position' sigma (m, Z) m, 'jacobian' zeta (m, Z, N), 'velocity' zeta dtheta
        (m, Z) m/s, 'acceleration' zeta ddtheta + dzeta/dt dtheta (m, Z) m/s^2; with
        ``derivatives`` also 'velocity_dtheta', 'acceleration_dtheta' and 'acceleration_ddtheta'
        (each (m, Z, N): d velocity / d theta, d acceleration / d theta and d acceleration /
        d dtheta; d acceleration / d ddtheta = zeta).

        Pinocchio gives the tip frame's spatial motion and its derivatives in the LOCAL frame;
        the classical acceleration adds omega x v there, and the rotation R to the base adds
        j_k x (.) to each derivative by theta_k (dR/dtheta_k = R [j_k]x, j_k the LOCAL angular
        Jacobian's column).
        """
        theta, dtheta, ddtheta = self._batch(self.n_joints, theta=theta, dtheta=dtheta,
                                             ddtheta=ddtheta)
        raw = self._local_frame_motion(
            self._buffers(data), self.tip_frame, self._rigid_configuration(theta),
            self._rigid_configuration(dtheta), self._rigid_configuration(ddtheta), derivatives,
            jacobian=True, placement=True)
        joints, z, rotation = self._theta_v, self.task_dimension, raw.rotation
        jacobian = raw.jacobian[..., joints]
        v, omega = raw.velocity[:, :3], raw.velocity[:, 3:]
        classical = raw.acceleration[:, :3] + np.cross(omega, v)           # a + omega x v

        def world(local: np.ndarray) -> np.ndarray:
            return (rotation @ local)[:, :z]

        motion = {"position": raw.origin[:, :z], "jacobian": world(jacobian[:, :3]),
                  "velocity": world(v[..., None])[..., 0],
                  "acceleration": world(classical[..., None])[..., 0]}
        if not derivatives:
            return motion
        v_dq, a_dq, a_dv = (raw.v_dq[..., joints], raw.a_dq[..., joints], raw.a_dv[..., joints])
        turn = jacobian[:, 3:]                         # j_k, (m, 3, N)

        def classical_partial(d_acceleration: np.ndarray, d_velocity: np.ndarray) -> np.ndarray:
            return (d_acceleration[:, :3] + np.cross(d_velocity[:, 3:], v[..., None], axis=1)
                    + np.cross(omega[..., None], d_velocity[:, :3], axis=1))

        def turned(vector: np.ndarray) -> np.ndarray:
            return np.cross(turn, vector[..., None], axis=1)              # j_k x vector

        motion["velocity_dtheta"] = world(v_dq[:, :3] + turned(v))
        motion["acceleration_dtheta"] = world(classical_partial(a_dq, v_dq) + turned(classical))
        motion["acceleration_ddtheta"] = world(classical_partial(a_dv, jacobian))
        return motion

    def tip_deflection(self, q: np.ndarray) -> float:
        """delta = w(L) of the last flexible link along its e1 (its y) = the sum of its phi_j
        (m), since psi_j(L) = 1 (row :attr:`tip_deflection_row` of :meth:`deflections`)."""
        return float(self.deflections(q)[self.tip_deflection_row])

    def deflections(self, q: np.ndarray) -> np.ndarray:
        """Each flexible link's tip deflection w_f(L_f) (F,) m, in chain order."""
        q = self._vector(q, self.nq, "q")
        return self.deflection_matrix @ q[self.n_joints:]

    def tip_jacobian(self, theta: np.ndarray, data: ArmData | None = None) -> np.ndarray:
        """zeta = d sigma / d theta, (Z, N)."""
        theta = self._vector(theta, self.n_joints, "theta")
        d = self._buffers(data).pin
        jacobian = pin.computeFrameJacobian(self.model, d, self._rigid_configuration(theta),
                                            self.tip_frame, pin.LOCAL_WORLD_ALIGNED)
        return jacobian.reshape(6, self.model.nv)[:self.task_dimension, self._theta_v].copy()

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: np.ndarray, data: ArmData | None = None) -> np.ndarray:
        """B(q), (n, n), symmetric positive definite, kg and kg m^2.

        B = S^T CRBA(S q) S + sum_f [J_f^T G_f J_f, J_f^T C_f; C_f^T J_f, Mphi_f] (the last on
        link f's modal rows and columns), J_f the (6, n) LOCAL Jacobian of link f's clamp frame
        and G_f, C_f its line mass's (:class:`~pinflex.model.line_mass.LineMass`).
        """
        q = self._vector(q, self.nq, "q")
        return self._mass_matrix_batch(self._buffers(data), q[None])[0]

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                         data: ArmData | None = None) -> np.ndarray:
        """B(q) ddq + h(q, dq), (n,): the joint torques (N m), then the modal residuals (N)."""
        q = self._vector(q, self.nq, "q")
        dq = self._vector(dq, self.nq, "dq")
        ddq = self._vector(ddq, self.nq, "ddq")
        return self._inverse_dynamics_batch(self._buffers(data), q[None], dq[None], ddq[None])[0]

    def nonlinear_effects(self, q: np.ndarray, dq: np.ndarray,
                          data: ArmData | None = None) -> np.ndarray:
        """h(q, dq) = C(q, dq) dq + K phi + D dphi + g(q), (n,)."""
        q = self._vector(q, self.nq, "q")
        dq = self._vector(dq, self.nq, "dq")
        return self._inverse_dynamics_batch(self._buffers(data), q[None], dq[None],
                                            np.zeros((1, self.nq)))[0]

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray,
                         data: ArmData | None = None) -> np.ndarray:
        """ddq solving B(q) ddq + h(q, dq) = [tau; 0], (n,)."""
        tau = self._vector(tau, self.n_joints, "tau")
        rhs = -self.nonlinear_effects(q, dq, data)
        rhs[: self.n_joints] += tau
        return np.linalg.solve(self.mass_matrix(q, data), rhs)

    def energy(self, q: np.ndarray, dq: np.ndarray,
               data: ArmData | None = None) -> tuple[float, float]:
        """(kinetic, potential) energy in J; potential = elastic + gravity (Pinocchio's reference)."""
        q = self._vector(q, self.nq, "q")
        dq = self._vector(dq, self.nq, "dq")
        model, d, nj = self.model, self._buffers(data).pin, self.n_joints
        qp, vp = self.coordinate_map @ q, self.coordinate_map @ dq
        kinetic = pin.computeKineticEnergy(model, d, qp, vp)
        potential = pin.computePotentialEnergy(model, d, qp)
        for link in self.flexible_links:
            phi, dphi = q[nj:][link.modes][None], dq[nj:][link.modes][None]
            velocity = link.clamp @ d.v[link.pin_joint].vector          # the clamp frame's
            gravity_local = (d.oMi[link.pin_joint].rotation @ link.clamp_rotation).T @ self.gravity
            kinetic += link.line.kinetic_energy(velocity[None], phi, dphi)[0]
            potential += link.line.potential_energy(gravity_local[None], phi)[0]
        return float(kinetic), float(potential)

    # ------------------------------------------------------------------ acceleration control
    def acceleration_control(self, x: np.ndarray, u: np.ndarray,
                             data: ArmData | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(ddphi, tau) = (R1(x, u), R2(x, u)) for the joint accelerations u = ddtheta.

        R1 = -Bpp^-1 (Btp^T u + h_phi) (M,), m/s^2; R2 = Btt u + Btp ddphi + h_theta (N,), N m.
        """
        x = self._vector(x, self.nx, "x")
        u = self._vector(u, self.n_joints, "u")
        ddphi, tau = self._acceleration_control(self._buffers(data), x[None], u[None])
        return ddphi[0], tau[0]

    def acceleration_control_batch(self, x: np.ndarray, u: np.ndarray,
                                   data: ArmData | None = None) -> tuple[np.ndarray, np.ndarray]:
        """R1 and R2 at many states: x (m, 2n), u (m, N) -> ddphi (m, M), tau (m, N)."""
        x = self._batch(self.nx, x=x)
        u = self._batch(self.n_joints, ("x", len(x)), u=u)
        return self._acceleration_control(self._buffers(data), x, u)

    def _acceleration_control(self, data: ArmData, x: np.ndarray, u: np.ndarray
                              ) -> tuple[np.ndarray, np.ndarray]:
        ddphi0, tau0, slope_phi, slope_tau = self._affine(data, x)
        return (ddphi0 + np.einsum("kij,kj->ki", slope_phi, u),
                tau0 + np.einsum("kij,kj->ki", slope_tau, u))

    def acceleration_control_affine_batch(self, x: np.ndarray, data: ArmData | None = None
                                          ) -> tuple[np.ndarray, ...]:
        """R1 and R2 as affine maps of u at many states: R1 = ddphi0 + A u, R2 = tau0 + B_u u.

        x (m, 2n) -> ddphi0 (m, M), tau0 (m, N), A = dR1/du (m, M, N), B_u = dR2/du (m, N, N),
        with A = -B_pp^-1 B_pt and B_u = B_tt + B_tp A the Schur complement of B in its joint
        block.
        """
        x = self._matrix(x, self.nx, "x")
        return self._affine(self._buffers(data), x)

    def _affine(self, data: ArmData, x: np.ndarray) -> tuple[np.ndarray, ...]:
        evaluation = self._evaluate(data, x[:, :self.nq], x[:, self.nq:])
        return _schur(evaluation.mass, evaluation.bias, self.n_joints)

    def acceleration_control_derivatives(self, x: np.ndarray, u: np.ndarray,
                                         data: ArmData | None = None
                                         ) -> AccelerationControlDerivatives:
        """R1, R2 and their analytic first derivatives with respect to x and u at one state
        (:meth:`acceleration_control_derivatives_batch` for one state)."""
        x = self._vector(x, self.nx, "x")
        u = self._vector(u, self.n_joints, "u")
        batch = self._derivatives(self._buffers(data), x[None], u[None])
        return AccelerationControlDerivatives(*(getattr(batch, f.name)[0] for f in fields(batch)))

    def acceleration_control_derivatives_batch(self, x: np.ndarray, u: np.ndarray,
                                               data: ArmData | None = None
                                               ) -> AccelerationControlDerivatives:
        """R1, R2 and their derivatives at many states: x (m, 2n), u (m, N).

        The fields carry a leading axis of length m: ddphi (m, M), tau (m, N), ddphi_dx
        (m, M, 2n), ddphi_du (m, M, N), tau_dx (m, N, 2n), tau_du (m, N, N). With P = d ID /
        d(q, dq) at ddq = [u; R1]: dR1/dx = -B_pp^-1 P_phi, dR2/dx = P_theta + B_tp dR1/dx.
        """
        x = self._batch(self.nx, x=x)
        u = self._batch(self.n_joints, ("x", len(x)), u=u)
        return self._derivatives(self._buffers(data), x, u)

    def _derivatives(self, data: ArmData, x: np.ndarray, u: np.ndarray
                     ) -> AccelerationControlDerivatives:
        """B and h from one pass (:meth:`_evaluate`), d ID / d(q, dq) at ddq = [u; R1] from a
        second (:meth:`_inverse_dynamics_derivatives`); B serves both."""
        nj, nq = self.n_joints, self.nq
        q, dq = x[:, :nq], x[:, nq:]
        evaluation = self._evaluate(data, q, dq)
        mass = evaluation.mass
        ddphi0, tau0, slope_phi, slope_tau = _schur(mass, evaluation.bias, nj)
        ddphi = ddphi0 + np.einsum("kij,kj->ki", slope_phi, u)
        tau = tau0 + np.einsum("kij,kj->ki", slope_tau, u)
        partial = self._inverse_dynamics_derivatives(
            data, q, dq, np.concatenate((u, ddphi), axis=1), evaluation.frames)
        ddphi_dx = -np.linalg.solve(mass[:, nj:, nj:], partial[:, nj:])
        tau_dx = partial[:, :nj] + mass[:, :nj, nj:] @ ddphi_dx
        return AccelerationControlDerivatives(ddphi, tau, ddphi_dx, slope_phi, tau_dx, slope_tau)

    def state_derivative(self, x: np.ndarray, u: np.ndarray,
                         data: ArmData | None = None) -> np.ndarray:
        """f(x, u) = [dtheta, dphi, u, R1(x, u)] (paper Eq. 18), (2n,)."""
        ddphi, _ = self.acceleration_control(x, u, data)
        x = np.asarray(x, dtype=float)
        return np.concatenate([x[self.nq:], np.asarray(u, dtype=float), ddphi])

    # ------------------------------------------------------------------ the inverse dynamics
    def _inverse_dynamics_batch(self, data: ArmData, q: np.ndarray, dq: np.ndarray,
                                ddq: np.ndarray) -> np.ndarray:
        """ID(q, dq, ddq) = S^T RNEA(S q, S dq, S ddq; -W) + the links' modal rows, (m, n)."""
        nj, smap = self.n_joints, self.coordinate_map
        qp, vp, ap = q @ smap.T, dq @ smap.T, ddq @ smap.T
        frames = self._beam_frames(data, qp, vp, ap)
        wrenches, out_modal = [], np.zeros((len(q), self.n_modes))
        for link, frame in zip(self.flexible_links, frames):
            phi, dphi, ddphi = (z[:, nj:][:, link.modes] for z in (q, dq, ddq))
            wrenches.append(link.line.wrench(frame.motion, phi, dphi, ddphi))
            out_modal[:, link.modes] = link.line.modal_residual(frame.motion, phi, dphi, ddphi)
        result = self._rnea_batch(data, qp, vp, ap, wrenches) @ smap
        result[:, nj:] += out_modal
        return result

    def _mass_matrix_batch(self, data: ArmData, q: np.ndarray) -> np.ndarray:
        """B at m configurations (m, n, n) (:meth:`mass_matrix`)."""
        return self._evaluate(data, q).mass

    def _evaluate(self, data: ArmData, q: np.ndarray, dq: np.ndarray | None = None
                  ) -> _Evaluation:
        """B at m states and, with dq, h = ID(q, dq, 0) and the links' frames at zero
        acceleration, from one Pinocchio pass per state (:meth:`_rigid_pass`).

        The RNEA is linear in its external forces, so h is Pinocchio's RNEA without the links'
        wrenches W_f plus their J_f^T W_f (the force -W_f on link f's joint), and the modal rows.
        """
        nj, smap = self.n_joints, self.coordinate_map
        rigid, tau, raws = self._rigid_pass(data, q @ smap.T, None if dq is None else dq @ smap.T)
        mass, frames = smap.T @ rigid @ smap, []
        bias = None if dq is None else tau @ smap
        for link, raw in zip(self.flexible_links, raws):
            rows = np.arange(nj, self.nq)[link.modes]
            jacobian, phi = link.clamp @ raw.jacobian @ smap, q[:, rows]
            self._add_line_inertia(mass, link, jacobian, phi)
            if dq is None:
                continue
            motion = np.concatenate((np.einsum("kij,kj->ki", jacobian, dq),       # v = J dq
                                     raw.acceleration @ link.clamp.T), axis=1)
            dphi, rest = dq[:, rows], np.zeros_like(phi)
            wrench = link.line.wrench(motion, phi, dphi, rest)
            bias += np.einsum("kji,kj->ki", jacobian, wrench)                    # J^T W
            bias[:, rows] += link.line.modal_residual(motion, phi, dphi, rest)
            frames.append(_BeamFrame(motion, jacobian=jacobian))
        return _Evaluation(0.5 * (mass + np.swapaxes(mass, 1, 2)), bias, frames)

    def _rigid_pass(self, data: ArmData, qp: np.ndarray, vp: np.ndarray | None
                    ) -> tuple[np.ndarray, np.ndarray | None, list[_FrameMotion]]:
        """One Pinocchio pass per state of the extended model: the CRBA (m, nv_p, nv_p) and each
        flexible link's joint's LOCAL Jacobian (m, 6, nv_p); with vp also the RNEA at zero
        acceleration without external forces (m, nv_p) and each link's joint's LOCAL acceleration
        there (m, 6), gravity folded in as in the RNEA (a - R^T g); its velocity is J v_p."""
        model, d = self.model, data.pin
        m, nv = len(qp), model.nv
        rigid, tau = np.empty((m, nv, nv)), None
        raws = [_blank_motion(m, nv, True, False, False) for _ in self.flexible_links]
        world, local = pin.Convention.WORLD, pin.LOCAL
        if vp is not None:
            tau, accelerations = np.empty((m, nv)), d.a_gf
        for k in range(m):
            rigid[k] = pin.crba(model, d, qp[k], world)    # WORLD: the joint Jacobians too
            if vp is not None:
                # the RNEA at zero acceleration; leaves the CRBA's placements and Jacobians
                tau[k] = pin.nonLinearEffects(model, d, qp[k], vp[k])
            for link, raw in zip(self.flexible_links, raws):
                raw.jacobian[k] = pin.getJointJacobian(model, d, link.pin_joint, local)
                if vp is not None:
                    raw.acceleration[k] = accelerations[link.pin_joint].vector
        lower, upper = self._lower, self._lower[::-1]
        rigid[:, lower[0], lower[1]] = rigid[:, upper[0], upper[1]]   # Pinocchio fills the upper
        return rigid, tau, raws

    def _add_line_inertia(self, mass: np.ndarray, link: FlexibleLink, jacobian: np.ndarray,
                          phi: np.ndarray) -> None:
        """B += [J^T G J, J^T C; C^T J, Mphi] of link f's line mass, J (m, 6, n) the clamp
        frame's LOCAL Jacobian in q."""
        line, rows = link.line, np.arange(self.n_joints, self.nq)[link.modes]
        jt = np.swapaxes(jacobian, 1, 2)
        mass += jt @ line.inertia(phi) @ jacobian
        coupling = jt @ line.coupling(phi)                            # (m, n, M_f)
        mass[:, :, rows] += coupling
        mass[:, rows, :] += np.swapaxes(coupling, 1, 2)
        mass[:, rows[:, None], rows] += line.modal_mass

    def _inverse_dynamics_derivatives(self, data: ArmData, q: np.ndarray, dq: np.ndarray,
                                      ddq: np.ndarray, frames: list[_BeamFrame]) -> np.ndarray:
        """d ID / d(q, dq) (m, n, 2n) at (q, dq, ddq), given the links' frames at (q, dq, 0)
        (:meth:`_evaluate`).

        A frame's acceleration is affine in ddq with slope its Jacobian, so the links' wrenches
        at ddq come before the one Pinocchio pass per state (:meth:`_rnea_derivatives_batch`),
        which differentiates the RNEA at fixed link wrenches and the links' frame motions; the
        beams differentiate their wrenches and modal rows; the chain rule joins them.
        """
        smap, motions, lines = self.coordinate_map, [], []
        for link, frame in zip(self.flexible_links, frames):
            motion = frame.motion.copy()
            motion[:, 6:] += np.einsum("kij,kj->ki", frame.jacobian, ddq)
            motions.append(motion)
            lines.append(self._line_derivatives(link, motion, q, dq, ddq))
        dtau_dq, dtau_dv, raws = self._rnea_derivatives_batch(
            data, q @ smap.T, dq @ smap.T, ddq @ smap.T, [line[0] for line in lines])
        partial = np.concatenate((smap.T @ dtau_dq @ smap, smap.T @ dtau_dv @ smap), axis=2)
        for link, raw, motion, line in zip(self.flexible_links, raws, motions, lines):
            self._add_line_partials(partial, link, self._frame_derivatives(link, raw, motion),
                                    line)
        return partial

    def _line_derivatives(self, link: FlexibleLink, motion: np.ndarray, q: np.ndarray,
                          dq: np.ndarray, ddq: np.ndarray) -> tuple:
        """Link f's wrench (m, 6) at its clamp frame's ``motion`` (m, 12), with the partials of
        the wrench and of its modal rows by (motion, phi, dphi) (:mod:`pinflex.model.line_mass`)."""
        rows = np.arange(self.n_joints, self.nq)[link.modes]
        phi, dphi, ddphi = q[:, rows], dq[:, rows], ddq[:, rows]
        wrench, w_motion, w_phi, w_dphi, _ = link.line.wrench_derivatives(
            motion, phi, dphi, ddphi)
        r_motion, r_phi, r_dphi, _ = link.line.modal_residual_derivatives(motion, phi, dphi)
        return wrench, (w_motion, w_phi, w_dphi), (r_motion, r_phi, r_dphi)

    def _add_line_partials(self, partial: np.ndarray, link: FlexibleLink, frame: _BeamFrame,
                           line: tuple) -> None:
        """Add link f's share of d ID / d(q, dq) through its wrench (the joint rows, J^T W)
        and its modal rows, from :meth:`_line_derivatives` and the frame's derivatives."""
        rows = np.arange(self.n_joints, self.nq)[link.modes]
        d_wrench, d_modal = (self._chain(frame, partials, rows) for partials in line[1:])
        partial += np.swapaxes(frame.jacobian, 1, 2) @ d_wrench       # tau += J^T W
        partial[:, rows] += d_modal

    def _chain(self, frame: _BeamFrame, partials: tuple, rows: np.ndarray) -> np.ndarray:
        """d/d(q, dq) (m, r, 2n) of r rows with partials by (motion, phi, dphi) of one link."""
        d_motion, d_phi, d_dphi = partials
        total = np.concatenate((d_motion @ frame.d_q, d_motion @ frame.d_dq), axis=2)
        total[:, :, rows] += d_phi
        total[:, :, self.nq + rows] += d_dphi
        return total

    def _frame_derivatives(self, link: FlexibleLink, raw: _FrameMotion,
                           motion: np.ndarray) -> _BeamFrame:
        """A link's clamp frame at its ``motion`` with the derivatives in the arm's q from
        Pinocchio's raw ones of its joint (taken to the clamp frame by X = link.clamp), gravity
        folded in as in the RNEA: d(R^T g)/dq_k = (R^T g) x j_k, j_k the LOCAL angular Jacobian's
        column (dR/dq_k = R [j_k]x)."""
        smap, clamp = self.coordinate_map, link.clamp
        jacobian = clamp @ raw.jacobian @ smap              # d nu / d dq = d alpha / d ddq
        d_q = np.concatenate((clamp @ raw.v_dq, clamp @ raw.a_dq), axis=1) @ smap
        d_dq = np.concatenate((jacobian, clamp @ raw.a_dv @ smap), axis=1)
        if raw.rotation is not None:
            gravity_local = self._clamp_gravity(link, raw.rotation)
            d_q[:, 6:9] -= np.cross(gravity_local[:, :, None], jacobian[:, 3:], axis=1)
        return _BeamFrame(motion, d_q, d_dq, jacobian)

    def _clamp_gravity(self, link: FlexibleLink, rotation: np.ndarray) -> np.ndarray:
        """R_c^T g (m, 3): gravity in the clamp frame's axes, from its joint's rotations
        (m, 3, 3)."""
        return np.einsum("ji,klj,l->ki", link.clamp_rotation, rotation, self.gravity)

    def _beam_frames(self, data: ArmData, qp: np.ndarray, vp: np.ndarray,
                     ap: np.ndarray) -> list[_BeamFrame]:
        """Each flexible link's clamp frame motion at m states of the extended model, gravity
        folded in as in the RNEA, alpha_V -= R_c^T g."""
        frames = []
        for link, raw in zip(self.flexible_links, self._frame_motions(data, qp, vp, ap)):
            motion = np.concatenate((raw.velocity, raw.acceleration), axis=1)
            motion = np.concatenate((motion[:, :6] @ link.clamp.T, motion[:, 6:] @ link.clamp.T),
                                    axis=1)
            if raw.rotation is not None:
                motion[:, 6:9] -= self._clamp_gravity(link, raw.rotation)
            frames.append(_BeamFrame(motion))
        return frames

    def _frame_motions(self, data: ArmData, qp: np.ndarray, vp: np.ndarray,
                       ap: np.ndarray) -> list[_FrameMotion]:
        """Pinocchio's spatial motion of every flexible link's joint in its LOCAL axes at m
        states, one pass per state that only calls Pinocchio and stores its raw output."""
        model, d = self.model, data.pin
        m, nv = len(qp), model.nv
        raws = [_blank_motion(m, nv, False, False, self._gravity_turns)
                for _ in self.flexible_links]
        for k in range(m):
            pin.forwardKinematics(model, d, qp[k], vp[k], ap[k])
            # the joint's LOCAL motion; the link's clamp frame is fixed on its body
            for link, raw in zip(self.flexible_links, raws):
                raw.velocity[k] = d.v[link.pin_joint].vector
                raw.acceleration[k] = d.a[link.pin_joint].vector
                if raw.rotation is not None:
                    raw.rotation[k] = d.oMi[link.pin_joint].rotation
        return raws

    def _local_frame_motion(self, data: ArmData, frame: int, qp: np.ndarray, vp: np.ndarray,
                            ap: np.ndarray, derivatives: bool, jacobian: bool = False,
                            placement: bool = False) -> _FrameMotion:
        """Pinocchio's spatial motion of ``frame`` in its LOCAL axes at m states of the
        extended model (the Jacobian with the derivatives or with ``jacobian``, the placement
        with ``placement``)."""
        model, d = self.model, data.pin
        m, nv, local = len(qp), model.nv, pin.LOCAL
        raw = _blank_motion(m, nv, derivatives or jacobian, derivatives, placement)
        for k in range(m):
            if derivatives:
                pin.computeForwardKinematicsDerivatives(model, d, qp[k], vp[k], ap[k])
                parts = pin.getFrameAccelerationDerivatives(model, d, frame, local)
                raw.v_dq[k], raw.a_dq[k], raw.a_dv[k], raw.jacobian[k] = (
                    part.reshape(6, nv) for part in parts)
            else:
                if jacobian:
                    raw.jacobian[k] = pin.computeFrameJacobian(model, d, qp[k], frame,
                                                               local).reshape(6, nv)
                pin.forwardKinematics(model, d, qp[k], vp[k], ap[k])
            raw.velocity[k] = pin.getFrameVelocity(model, d, frame, local).vector
            raw.acceleration[k] = pin.getFrameAcceleration(model, d, frame, local).vector
            if placement:
                pose = pin.updateFramePlacement(model, d, frame)
                raw.origin[k], raw.rotation[k] = pose.translation, pose.rotation
        return raw

    def _external_forces(self, data: ArmData, wrenches: list[np.ndarray]) -> list[tuple]:
        """Each link's wrench W (m, 6) on its clamp frame as the force pushing back on its
        joint, -X^T W in the joint's axes: the joint's entry of data.fext with its linear and
        angular parts (m, 3) per state."""
        forces = []
        for link, wrench in zip(self.flexible_links, wrenches):
            force = -wrench @ link.clamp
            forces.append((data.fext[link.pin_joint], force[:, :3].copy(), force[:, 3:].copy()))
        return forces

    def _rnea_batch(self, data: ArmData, qp: np.ndarray, vp: np.ndarray, ap: np.ndarray,
                    wrenches: list[np.ndarray]) -> np.ndarray:
        """Pinocchio's RNEA of the extended model (m, nv_p) with each link's wrench
        (m, 6) pushing back on its joint."""
        model, d = self.model, data.pin
        forces = self._external_forces(data, wrenches)
        tau = np.empty((len(qp), model.nv))
        for k in range(len(qp)):
            for force, linear, angular in forces:
                force.linear, force.angular = linear[k], angular[k]
            tau[k] = pin.rnea(model, d, qp[k], vp[k], ap[k], data.fext)
        return tau

    def _rnea_derivatives_batch(self, data: ArmData, qp: np.ndarray, vp: np.ndarray,
                                ap: np.ndarray, wrenches: list[np.ndarray]
                                ) -> tuple[np.ndarray, np.ndarray, list[_FrameMotion]]:
        """d tau / d q_p and d tau / d v_p (m, nv_p, nv_p) of the RNEA (:meth:`_rnea_batch`) at
        fixed wrenches, and each flexible link's LOCAL frame derivatives (d v / d q_p, d a / d
        q_p, d a / d v_p, the Jacobian, and the rotation where gravity turns in the links), from one
        Pinocchio pass per state (the RNEA's d tau / d a_p is B's rigid part, left out)."""
        model, d = self.model, data.pin
        m, nv, local = len(qp), model.nv, pin.LOCAL
        forces = self._external_forces(data, wrenches)
        raws = [_blank_motion(m, nv, True, True, self._gravity_turns)
                for _ in self.flexible_links]
        dtau_dq, dtau_dv, placements = np.empty((m, nv, nv)), np.empty((m, nv, nv)), d.oMi
        for k in range(m):
            for force, linear, angular in forces:
                force.linear, force.angular = linear[k], angular[k]
            dtau_dq[k], dtau_dv[k], _ = pin.computeRNEADerivatives(
                model, d, qp[k], vp[k], ap[k], data.fext)
            # its forward pass leaves the kinematics computeForwardKinematicsDerivatives would
            for link, raw in zip(self.flexible_links, raws):
                # (6, nv_p) matrices: nv_p >= 3 (a joint and a tip's two), never a vector
                (raw.v_dq[k], raw.a_dq[k], raw.a_dv[k], raw.jacobian[k]) = (
                    pin.getJointAccelerationDerivatives(model, d, link.pin_joint, local))
                if raw.rotation is not None:
                    raw.rotation[k] = placements[link.pin_joint].rotation
        return dtau_dq, dtau_dv, raws

    # ------------------------------------------------------------------ checks
    def _buffers(self, data: object) -> ArmData:
        """``data``, buffers of this arm's own (refused if another arm made them), or the arm's."""
        if data is None:
            return self._data
        if not isinstance(data, ArmData) or data.arm is not self:
            made = (f"buffers of another arm ({data.arm!r})" if isinstance(data, ArmData)
                    else repr(data))
            raise InputError(f"data must be an ArmData of this arm ({self!r}, from its "
                             f"create_data()), got {made}")
        return data

    def _vector(self, value: object, size: int, name: str) -> np.ndarray:
        array = real_array(value, name)
        if array.shape != (size,):
            raise InputError(f"{name} must have shape ({size},) for this arm "
                             f"({self.n_joints} joints, {self.n_modes} modes), got "
                             f"shape {array.shape}")
        if not np.isfinite(array).all():
            raise NonFiniteError(name, f": {array}")
        return array

    def _batch(self, columns: int, reference: tuple[str, int] | None = None,
               **arrays: object) -> np.ndarray | tuple[np.ndarray, ...]:
        """The named arrays checked as batches of one shape (m, ``columns``): a single array,
        or a tuple of them. ``reference`` (name, m): the batch they belong to (by default the
        first of them)."""
        checked = []
        for name, value in arrays.items():
            array = self._matrix(value, columns, name)
            reference = reference or (name, len(array))
            if len(array) != reference[1]:
                raise InputError(f"{reference[0]} has {reference[1]} states but {name} has "
                                 f"{len(array)} rows")
            checked.append(array)
        return checked[0] if len(checked) == 1 else tuple(checked)

    def _matrix(self, value: object, columns: int, name: str) -> np.ndarray:
        array = real_array(value, name)
        if array.ndim != 2 or array.shape[1] != columns:
            single = (f" (one state is a batch of one: {name}[None])"
                      if array.shape == (columns,) else "")
            raise InputError(f"{name} must have shape (m, {columns}), got shape "
                             f"{array.shape}{single}")
        if not np.all(np.isfinite(array)):
            raise NonFiniteError(name)
        return array

    def __repr__(self) -> str:
        links = ", ".join(f"{link.name!r} ({link.beam.n_modes})" for link in self.flexible_links)
        return (f"FlexibleArm({self.model.name!r}, {self.n_joints} joints, {self.n_modes} modes, "
                f"flexible link{'s' if len(self.flexible_links) > 1 else ''} {links})")


def _schur(mass: np.ndarray, bias: np.ndarray, nj: int) -> tuple[np.ndarray, ...]:
    """R1 = ddphi0 + A u, R2 = tau0 + B_u u from B (m, n, n) and h (m, n): A = -B_pp^-1 B_pt,
    ddphi0 = -B_pp^-1 h_p, tau0 = h_t + B_tp ddphi0, B_u = B_tt + B_tp A (symmetric)."""
    modal, coupling = mass[:, nj:, nj:], mass[:, nj:, :nj]
    solved = np.linalg.solve(modal, np.concatenate((bias[:, nj:, None], coupling), axis=2))
    ddphi0, slope_phi = -solved[:, :, 0], -solved[:, :, 1:]
    coupling_t = np.swapaxes(coupling, 1, 2)
    tau0 = bias[:, :nj] + np.einsum("kij,kj->ki", coupling_t, ddphi0)
    slope_tau = mass[:, :nj, :nj] + coupling_t @ slope_phi
    return ddphi0, tau0, slope_phi, 0.5 * (slope_tau + np.swapaxes(slope_tau, 1, 2))


def _blank_motion(m: int, nv: int, jacobian: bool, derivatives: bool,
                  placement: bool) -> _FrameMotion:
    raw = _FrameMotion(np.empty((m, 6)), np.empty((m, 6)))
    if jacobian:
        raw.jacobian = np.empty((m, 6, nv))
    if derivatives:
        raw.v_dq, raw.a_dq, raw.a_dv = (np.empty((m, 6, nv)) for _ in range(3))
    if placement:
        raw.origin, raw.rotation = np.empty((m, 3)), np.empty((m, 3, 3))
    return raw


def _turns_about_z_only(model: pin.Model) -> bool:
    """Whether every joint of ``model`` turns about the base z axis (or slides) at q = 0, so
    that its links only ever turn about z: the planar arms."""
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    axes = data.J.reshape(6, model.nv)[3:5]              # world angular x, y of each column
    return bool(np.all(np.abs(axes) < 1e-12))


#: The position bounds a continuous joint is given as a revolute one (rad): none in effect.
_UNBOUNDED = 1e10


# ---------------------------------------------------------------------------------------------
# Bundled models
# ---------------------------------------------------------------------------------------------


def bundled_model(name: str) -> Path:
    """Path of a bundled URDF by name (``models/<name>.urdf``: 'paper_arm', 'deluca_two_link', ...)."""
    path = MODELS_DIR / f"{name}.urdf"
    if not path.is_file():
        available = sorted(p.stem for p in MODELS_DIR.glob("*.urdf"))
        raise ModelError(f"no bundled model '{name}' (available: {', '.join(available)})")
    return path


def load_paper_arm(n_modes: int | None = None, damping_ratio: float | None = None,
                   geometric_stiffening: bool | None = None) -> FlexibleArm:
    """The paper's 3-link arm (docs/model.md, section 1.4), from the bundled ``models/paper_arm.urdf``
    (without geometric stiffening, as in the paper, unless asked for)."""
    return FlexibleArm.from_urdf(bundled_model("paper_arm"), n_modes=n_modes,
                                 damping_ratio=damping_ratio,
                                 geometric_stiffening=geometric_stiffening)
