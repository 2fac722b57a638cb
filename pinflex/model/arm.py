r"""A planar serial arm with a flexible last link: Pinocchio for the rigid chain, the beam for the rest.

Generalised coordinates q = [theta_1..theta_N, phi_1..phi_M] (relative joint angles, then modal
coordinates), state x = [theta, phi, dtheta, dphi] (docs/model.md, section 1.1). The equations of motion

.. math::  B(q)\,\ddot q + h(q, \dot q) = [\tau; 0]

are assembled from two parts:

- the rigid arm of the URDF (links, hubs, payload at the undeformed tip) through Pinocchio:
  CRBA, RNEA, frame velocities and accelerations, and their analytic derivatives;
- the deformation of link N (:mod:`pinflex.model.beam`), which needs only frame N's velocity and
  acceleration. It enters the joint rows as an external wrench on joint N, handed to Pinocchio's
  RNEA, and supplies the modal rows itself.

Under joint-acceleration control u = ddtheta (the paper's Eq. 17-19) the modal accelerations and
the joint torques are explicit: ddphi = R1(x, u), tau = R2(x, u). :meth:`FlexibleArm.acceleration_control`
evaluates them, :meth:`FlexibleArm.acceleration_control_derivatives` adds their analytic
Jacobians, and :meth:`FlexibleArm.acceleration_control_batch` runs over many states at once.

Like Pinocchio's Model/Data, a :class:`FlexibleArm` holds constants only; per-evaluation buffers
live in an :class:`ArmData` (``arm.create_data()``). Every method takes an optional ``data``; without
one it uses the arm's own, so the arm is not thread-safe unless each thread brings its data.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import InputError, ModelError, NonFiniteError
from .beam import AX, AY, MAX_MODES, EulerBernoulliBeam, modes_beyond_precision
from .checks import count, non_negative, real_array
from .description import FlexibleLinkDescription, parse_urdf_file, read_flexible_link
from .urdf_checks import check_rigid_part

__all__ = [
    "MODELS_DIR",
    "AccelerationControlDerivatives",
    "ArmData",
    "FlexibleArm",
    "bundled_model",
    "load_paper_arm",
]

# Rows of a 6D Pinocchio motion or force (linear xyz, angular xyz) that live in the plane, and
# the same rows of a velocity and an acceleration stacked into 12.
_PLANAR = [0, 1, 5]
_PLANAR_MOTION = np.array([0, 1, 5, 6, 7, 11])
_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


def _models_dir() -> Path:
    package = Path(__file__).resolve().parent.parent
    # An installed wheel carries the models inside the package; a source checkout beside it.
    for candidate in (package / "models", package.parent / "models"):
        if (candidate / "paper_arm.urdf").is_file():
            return candidate
    return package.parent / "models"


MODELS_DIR = _models_dir()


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
    velocity and acceleration (m, 6) in LOCAL axes; the derivatives d v / d theta, d a / d
    theta, d a / d dtheta and the Jacobian (m, 6, N); the placement (m, 3), (m, 3, 3)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jacobian: np.ndarray | None = None
    v_dq: np.ndarray | None = None
    a_dq: np.ndarray | None = None
    a_dv: np.ndarray | None = None
    origin: np.ndarray | None = None
    rotation: np.ndarray | None = None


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
    """A planar chain of revolute joints about parallel axes whose last link is a flexible beam.

    Build one with :meth:`from_urdf` or :func:`load_paper_arm`. Attributes:

    model : pinocchio.Model      the rigid arm (payload at the undeformed tip)
    beam : EulerBernoulliBeam    the flexible link's modes and shape integrals
    n_joints (N), n_modes (M), nq = N + M, nx = 2 nq
    gravity : (3,) m/s^2         in the base frame
    joint_names : list[str]
    effort_limit, velocity_limit : (N,) from the URDF's <limit> (inf where absent)
    continuous : (N,) bool       the URDF's continuous joints (reported wrapped: wrap_angles)
    """

    def __init__(self, model: pin.Model, beam: EulerBernoulliBeam, flexible_link: str,
                 source: str = "<model>", source_sha256: str | None = None) -> None:
        self.model = model
        self.beam = beam
        self.source = source
        #: the SHA-256 of the URDF's bytes as loaded: a file description of the arm names the
        #: file, and this tells whether it is still the same arm
        self.source_sha256 = source_sha256
        self.flexible_link = flexible_link
        self.n_joints = model.nv
        self.n_modes = beam.n_modes
        self.nq = self.n_joints + self.n_modes
        self.nx = 2 * self.nq
        self.joint_names = list(model.names)[1:]
        self.gravity = np.array(model.gravity.linear)
        # Every axis is parallel to base z, so frame N only turns about z and a gravity along z
        # has no in-plane component in any pose.
        self._in_plane_gravity = bool(np.any(self.gravity[:2] != 0.0))
        self._frame_coupling = beam.frame_coupling
        self._inverse_modal_mass = np.linalg.inv(beam.modal_mass)
        self._lower = np.tril_indices(model.nv, -1)
        self._zero_q = np.zeros(beam.n_modes + model.nv)
        self.flexible_frame = model.getFrameId(flexible_link, pin.BODY)
        self.flexible_joint = model.frames[self.flexible_frame].parentJoint
        self.tip_frame = model.addFrame(pin.Frame(
            "pinflex_tip", self.flexible_joint, self.flexible_frame,
            pin.SE3(np.eye(3), np.array([beam.length, 0.0, 0.0])), pin.FrameType.OP_FRAME))
        self.effort_limit = np.where(model.effortLimit > 0, model.effortLimit, np.inf)
        self.velocity_limit = np.where(model.velocityLimit > 0, model.velocityLimit, np.inf)
        # a continuous joint reaches Pinocchio as a revolute one bounded by +-_UNBOUNDED
        self.continuous = ((model.lowerPositionLimit <= -_UNBOUNDED)
                           & (model.upperPositionLimit >= _UNBOUNDED))
        self._data = self.create_data()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf(cls, path: str | Path, n_modes: int | None = None,
                  damping_ratio: float | None = None,
                  gravity: tuple[float, float, float] | None = None) -> FlexibleArm:
        """Load an arm from a URDF carrying a ``<pinflex>`` element (see :mod:`pinflex.model.description`).

        ``n_modes``, ``damping_ratio`` and ``gravity`` override the file's values. Anything that
        is not a planar chain of revolute joints ending in the flexible link is a ModelError.
        """
        if not isinstance(path, str | os.PathLike):
            raise InputError(f"path must be a file path, got {path!r}")
        if n_modes is not None and count(n_modes, "n_modes") > MAX_MODES:
            raise InputError(modes_beyond_precision(n_modes))
        if damping_ratio is not None:
            damping_ratio = non_negative(damping_ratio, "damping_ratio")
        if gravity is not None:
            try:
                g = np.asarray(gravity, dtype=float)
            except (TypeError, ValueError):
                g = None
            if g is None or g.shape != (3,) or not np.isfinite(g).all():
                raise InputError(f"gravity must be 3 finite numbers (m/s^2), got {gravity!r}")
        path = Path(path)
        tree = parse_urdf_file(path)
        root = tree.getroot()
        description = read_flexible_link(root, source=str(path))
        check_rigid_part(root, str(path))
        beam = description.beam(n_modes=n_modes, damping_ratio=damping_ratio)
        _continuous_as_revolute(root)
        with _captured_stderr() as messages:
            try:
                model = pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))
            except Exception:  # Pinocchio's parser raises plain RuntimeError/ValueError
                model = None
        if model is None:
            # urdfdom explains itself on stderr only: bring its words into the message.
            detail = " ".join(line.strip() for line in messages() if line.startswith("Error:"))
            raise ModelError(f"Pinocchio cannot build a model from {path}: "
                             f"{detail.replace('Error: ', '') or 'invalid URDF'}")
        model.gravity = pin.Motion(np.asarray(gravity if gravity is not None
                                              else description.gravity, dtype=float), np.zeros(3))
        _check_planar_chain(model, description, str(path))
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        return cls(model, beam, description.link, source=str(path), source_sha256=digest)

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
        """omega_j (rad/s, ascending) of the flexible link, clamped at its hub, payload at the tip."""
        return self.beam.natural_frequencies.copy()

    # ------------------------------------------------------------------ kinematics
    def rigid_tip(self, theta: np.ndarray, data: ArmData | None = None) -> np.ndarray:
        """sigma(theta): the undeformed link N's end in the base XY plane, (2,) m."""
        theta = self._vector(theta, self.n_joints, "theta")
        d = self._buffers(data).pin
        pin.forwardKinematics(self.model, d, theta)
        return pin.updateFramePlacement(self.model, d, self.tip_frame).translation[:2].copy()

    def elastic_tip(self, q: np.ndarray, data: ArmData | None = None) -> np.ndarray:
        """p_N + R_N (L_N, delta): the deformed tip in the base XY plane, (2,) m."""
        q = self._vector(q, self.nq, "q")
        d = self._buffers(data).pin
        pin.forwardKinematics(self.model, d, q[: self.n_joints])
        tip = pin.updateFramePlacement(self.model, d, self.tip_frame)
        return (tip.translation + tip.rotation[:, 1] * np.sum(q[self.n_joints:]))[:2].copy()

    def elastic_tip_batch(self, q: np.ndarray, data: ArmData | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
        """The deformed tip p_e = p_N + R_N (L_N, delta) at m configurations q (m, n): (m, 2) m,
        and its Jacobian d p_e / d q (m, 2, n).

        d p_e / d theta = zeta - R_N e_x delta (d alpha_N / d theta), alpha_N frame N's angle
        about z; d p_e / d phi_j = R_N e_y (psi_j(L_N) = 1).
        """
        q = self._matrix(q, self.nq, "q")
        d = self._buffers(data).pin
        m, nj = len(q), self.n_joints
        theta, delta = q[:, :nj], q[:, nj:].sum(axis=1)
        origin, rotation = np.empty((m, 3)), np.empty((m, 3, 3))
        frame_jacobian = np.empty((m, 6, nj))
        for k in range(m):
            frame_jacobian[k] = pin.computeFrameJacobian(
                self.model, d, theta[k], self.tip_frame, pin.LOCAL_WORLD_ALIGNED).reshape(6, nj)
            placement = d.oMf[self.tip_frame]      # updated by computeFrameJacobian
            origin[k], rotation[k] = placement.translation, placement.rotation
        position = origin[:, :2] + rotation[:, :2, 1] * delta[:, None]
        jacobian = np.empty((m, 2, self.nq))
        jacobian[:, :, :nj] = (frame_jacobian[:, :2]
                               - (rotation[:, :2, 0] * delta[:, None])[:, :, None]
                               * frame_jacobian[:, 5][:, None, :])
        jacobian[:, :, nj:] = rotation[:, :2, 1][:, :, None]
        return position, jacobian

    def rigid_tip_motion_batch(self, theta: np.ndarray, dtheta: np.ndarray, ddtheta: np.ndarray,
                               data: ArmData | None = None, derivatives: bool = False
                               ) -> dict[str, np.ndarray]:
        """The rigid tip's position, velocity and (classical) acceleration at m joint states.

        theta, dtheta, ddtheta (m, N). Returns, in the base XY plane, 'position' sigma (m, 2)
        m, 'jacobian' zeta (m, 2, N), 'velocity' zeta dtheta (m, 2) m/s, 'acceleration'
        zeta ddtheta + dzeta/dt dtheta (m, 2) m/s^2; with ``derivatives`` also
        'velocity_dtheta', 'acceleration_dtheta' and 'acceleration_ddtheta' (each (m, 2, N);
        d acceleration / d ddtheta = zeta).

        Pinocchio gives the tip frame's spatial motion and its derivatives in the LOCAL frame;
        the classical acceleration adds omega x v there, and the rotation R(alpha) to the base,
        alpha the frame's angle about z, adds dR/dalpha x (d alpha / d theta) to each derivative.
        """
        theta, dtheta, ddtheta = self._batch(self.n_joints, theta=theta, dtheta=dtheta,
                                             ddtheta=ddtheta)
        raw = self._local_frame_motion(self._buffers(data), self.tip_frame, theta, dtheta,
                                       ddtheta, derivatives, jacobian=True, placement=True)
        origin, rotation, velocity, acceleration = (raw.origin, raw.rotation, raw.velocity,
                                                    raw.acceleration)
        jacobian, v_dq, a_dq, a_dv = raw.jacobian, raw.v_dq, raw.a_dq, raw.a_dv
        planar = rotation[:, :2, :2]                  # R(alpha) in the plane
        v, omega = velocity[:, :2], velocity[:, 5:6]
        classical = acceleration[:, :2] + omega * _perpendicular(v)       # a + omega x v
        motion = {"position": origin[:, :2],
                  "jacobian": planar @ jacobian[:, :2],
                  "velocity": np.einsum("kij,kj->ki", planar, v),
                  "acceleration": np.einsum("kij,kj->ki", planar, classical)}
        if not derivatives:
            return motion
        turn = jacobian[:, 5:6]                       # d alpha / d theta, (m, 1, N)

        def classical_partial(d_acceleration: np.ndarray, d_velocity: np.ndarray) -> np.ndarray:
            d_omega, d_v = d_velocity[:, 5:6], d_velocity[:, :2]
            return (d_acceleration[:, :2] + d_omega * _perpendicular(v)[..., None]
                    + omega[..., None] * _perpendicular(d_v))

        motion["velocity_dtheta"] = planar @ (v_dq[:, :2] + _perpendicular(v)[..., None] * turn)
        motion["acceleration_dtheta"] = planar @ (classical_partial(a_dq, v_dq)
                                                  + _perpendicular(classical)[..., None] * turn)
        motion["acceleration_ddtheta"] = planar @ classical_partial(a_dv, jacobian)
        return motion

    def tip_deflection(self, q: np.ndarray) -> float:
        """delta = w(L_N) = sum_j phi_j (m), since psi_j(L_N) = 1."""
        q = self._vector(q, self.nq, "q")
        return float(np.sum(q[self.n_joints:]))

    def tip_jacobian(self, theta: np.ndarray, data: ArmData | None = None) -> np.ndarray:
        """zeta = d sigma / d theta, (2, N)."""
        theta = self._vector(theta, self.n_joints, "theta")
        d = self._buffers(data).pin
        jacobian = pin.computeFrameJacobian(self.model, d, theta, self.tip_frame,
                                            pin.LOCAL_WORLD_ALIGNED)
        return _columns(jacobian, self.n_joints)[:2].copy()

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: np.ndarray, data: ArmData | None = None) -> np.ndarray:
        """B(q), (n, n), symmetric positive definite, kg and kg m^2.

        B_tt = CRBA(theta) + J^T G(phi) J,  B_tp = J^T C,  B_pp = Mphi,
        with J the (3, N) planar LOCAL Jacobian of frame N and G, C from
        :meth:`EulerBernoulliBeam.frame_inertia`.
        """
        q = self._vector(q, self.nq, "q")
        d = self._buffers(data).pin
        nj = self.n_joints
        theta, phi = q[:nj], q[nj:]
        mass = np.empty((self.nq, self.nq))
        rigid = mass[:nj, :nj]
        rigid[:] = pin.crba(self.model, d, theta)
        rigid[self._lower] = rigid.T[self._lower]      # Pinocchio fills the upper triangle only
        jacobian = _columns(pin.computeFrameJacobian(self.model, d, theta, self.flexible_frame,
                                                     pin.LOCAL), nj)[_PLANAR]
        deformation = jacobian.T @ self.beam.frame_inertia(phi) @ jacobian
        rigid += 0.5 * (deformation + deformation.T)  # symmetric to the last bit
        mass[:nj, nj:] = jacobian.T @ self._frame_coupling
        mass[nj:, :nj] = mass[:nj, nj:].T
        mass[nj:, nj:] = self.beam.modal_mass
        return mass

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                         data: ArmData | None = None) -> np.ndarray:
        """B(q) ddq + h(q, dq), (n,): the joint torques (N m), then the modal residuals (N)."""
        q = self._vector(q, self.nq, "q")
        dq = self._vector(dq, self.nq, "dq")
        ddq = self._vector(ddq, self.nq, "ddq")
        return self._inverse_dynamics(self._buffers(data), q, dq, ddq)

    def nonlinear_effects(self, q: np.ndarray, dq: np.ndarray,
                          data: ArmData | None = None) -> np.ndarray:
        """h(q, dq) = C(q, dq) dq + K phi + D dphi + g(q), (n,)."""
        q = self._vector(q, self.nq, "q")
        dq = self._vector(dq, self.nq, "dq")
        return self._inverse_dynamics(self._buffers(data), q, dq, self._zero_q)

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
        nj = self.n_joints
        d = self._buffers(data).pin
        theta, dtheta, phi, dphi = q[:nj], dq[:nj], q[nj:], dq[nj:]
        kinetic = pin.computeKineticEnergy(self.model, d, theta, dtheta)
        potential = pin.computePotentialEnergy(self.model, d, theta)
        velocity = pin.getFrameVelocity(self.model, d, self.flexible_frame, pin.LOCAL)
        gravity_local = self._frame_rotation(d).T @ self.gravity
        kinetic += self.beam.deformation_kinetic_energy(
            np.array([velocity.linear[0], velocity.linear[1], velocity.angular[2]]), phi, dphi)
        potential += self.beam.deformation_potential_energy(gravity_local, phi)
        return float(kinetic), float(potential)

    # ------------------------------------------------------------------ acceleration control
    def acceleration_control(self, x: np.ndarray, u: np.ndarray,
                             data: ArmData | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(ddphi, tau) = (R1(x, u), R2(x, u)) for the joint accelerations u = ddtheta.

        R1 = -Bpp^-1 (Btp^T u + h_phi) (M,), m/s^2; R2 = Btt u + Btp ddphi + h_theta (N,), N m.
        """
        x = self._vector(x, self.nx, "x")
        u = self._vector(u, self.n_joints, "u")
        data = self._buffers(data)
        theta, phi, dtheta, dphi = self._split_state(x)
        motion = self._frame_motion(data, theta, dtheta, u)
        ddphi = self.beam.modal_acceleration(motion, phi, dphi)
        wrench = self.beam.frame_wrench(motion, phi, dphi, ddphi)
        return ddphi, self._rnea(data, theta, dtheta, u, wrench)

    def acceleration_control_derivatives(self, x: np.ndarray, u: np.ndarray,
                                         data: ArmData | None = None
                                         ) -> AccelerationControlDerivatives:
        """R1, R2 and their analytic first derivatives with respect to x and u at one state.

        Pinocchio supplies frame N's velocity and acceleration derivatives and the RNEA
        derivatives with the beam's wrench held in the joint frame; the beam supplies the
        partials of its terms; the chain rule joins them (see
        :meth:`acceleration_control_derivatives_batch`, which this evaluates for one state).
        """
        x = self._vector(x, self.nx, "x")
        u = self._vector(u, self.n_joints, "u")
        batch = self._derivatives(self._buffers(data), x[None], u[None])
        return AccelerationControlDerivatives(*(getattr(batch, f.name)[0] for f in fields(batch)))

    def acceleration_control_derivatives_batch(self, x: np.ndarray, u: np.ndarray,
                                               data: ArmData | None = None
                                               ) -> AccelerationControlDerivatives:
        """R1, R2 and their derivatives at many states: x (m, 2n), u (m, N).

        The fields carry a leading axis of length m: ddphi (m, M), tau (m, N), ddphi_dx
        (m, M, 2n), ddphi_du (m, M, N), tau_dx (m, N, 2n), tau_du (m, N, N).
        """
        x = self._batch(self.nx, x=x)
        u = self._batch(self.n_joints, ("x", len(x)), u=u)
        return self._derivatives(self._buffers(data), x, u)

    def _derivatives(self, data: ArmData, x: np.ndarray, u: np.ndarray
                     ) -> AccelerationControlDerivatives:
        m, nj, nq = len(x), self.n_joints, self.nq
        theta, phi, dtheta, dphi = x[:, :nj], x[:, nj:nq], x[:, nq:nq + nj], x[:, nq + nj:]

        # Pinocchio, state by state: frame N's motion and its derivatives (LOCAL, planar rows).
        motion, motion_dtheta, motion_ddtheta, jacobian = self._kinematics_batch(
            data, theta, dtheta, u, derivatives=True)

        # The beam, over the whole batch.
        ddphi, p_motion, p_phi, p_dphi = self.beam.modal_acceleration_derivatives(
            motion, phi, dphi)
        wrench, w_motion, w_phi, w_dphi, w_ddphi = self.beam.frame_wrench_derivatives(
            motion, phi, dphi, ddphi)
        w_motion = w_motion + w_ddphi @ p_motion      # the wrench through ddphi = R1
        w_phi = w_phi + w_ddphi @ p_phi
        w_dphi = w_dphi + w_ddphi @ p_dphi

        # Pinocchio again: RNEA and its derivatives with the beam's wrench on joint N.
        tau, dtau_dq, dtau_dv, dtau_da = self._rnea_batch(data, theta, dtheta, u, wrench,
                                                          derivatives=True)

        jt = np.swapaxes(jacobian, -1, -2)            # tau += J^T wrench
        nm = self.n_modes
        ddphi_dx = np.empty((m, nm, self.nx))
        ddphi_dx[..., :nj] = p_motion @ motion_dtheta
        ddphi_dx[..., nj:nq] = p_phi
        ddphi_dx[..., nq:nq + nj] = p_motion @ motion_ddtheta
        ddphi_dx[..., nq + nj:] = p_dphi
        ddphi_du = p_motion[..., 3:] @ jacobian
        tau_dx = np.empty((m, nj, self.nx))
        tau_dx[..., :nj] = dtau_dq + jt @ (w_motion @ motion_dtheta)
        tau_dx[..., nj:nq] = jt @ w_phi
        tau_dx[..., nq:nq + nj] = dtau_dv + jt @ (w_motion @ motion_ddtheta)
        tau_dx[..., nq + nj:] = jt @ w_dphi
        tau_du = dtau_da + jt @ (w_motion[..., 3:] @ jacobian)
        return AccelerationControlDerivatives(ddphi, tau, ddphi_dx, ddphi_du, tau_dx, tau_du)

    def acceleration_control_batch(self, x: np.ndarray, u: np.ndarray,
                                   data: ArmData | None = None) -> tuple[np.ndarray, np.ndarray]:
        """R1 and R2 at many states: x (m, 2n), u (m, N) -> ddphi (m, M), tau (m, N).

        Pinocchio runs state by state (two passes, kinematics then RNEA); the beam's terms run
        over the whole batch at once.
        """
        x = self._batch(self.nx, x=x)
        u = self._batch(self.n_joints, ("x", len(x)), u=u)
        data = self._buffers(data)
        nj, nq = self.n_joints, self.nq
        theta, phi, dtheta, dphi = x[:, :nj], x[:, nj:nq], x[:, nq:nq + nj], x[:, nq + nj:]
        motion = self._kinematics_batch(data, theta, dtheta, u)
        ddphi = self.beam.modal_acceleration(motion, phi, dphi)
        wrench = self.beam.frame_wrench(motion, phi, dphi, ddphi)
        return ddphi, self._rnea_batch(data, theta, dtheta, u, wrench)

    def acceleration_control_affine_batch(self, x: np.ndarray, data: ArmData | None = None
                                          ) -> tuple[np.ndarray, ...]:
        """R1 and R2 as affine maps of u at many states: R1 = ddphi0 + A u, R2 = tau0 + B_u u.

        x (m, 2n) -> ddphi0 (m, M), tau0 (m, N), A = dR1/du (m, M, N), B_u = dR2/du (m, N, N),
        with A = -Mphi^-1 B_tp^T and B_u = B_tt + B_tp A the Schur complement of B in its joint
        block. Cheaper than the derivatives when only the dependence on u is needed.
        """
        x = self._matrix(x, self.nx, "x")
        data = self._buffers(data)
        model, d = self.model, data.pin
        m, nj, nq = len(x), self.n_joints, self.nq
        theta, phi, dtheta, dphi = x[:, :nj], x[:, nj:nq], x[:, nq:nq + nj], x[:, nq + nj:]
        zero = np.zeros((m, nj))
        rigid = np.empty((m, nj, nj))
        frame_jacobian = np.empty((m, 6, nj))
        shape, frame, local = (6, nj), self.flexible_frame, pin.LOCAL
        for k in range(m):
            rigid[k] = pin.crba(model, d, theta[k])
            frame_jacobian[k] = pin.computeFrameJacobian(model, d, theta[k], frame,
                                                         local).reshape(shape)
        jacobian = frame_jacobian[:, _PLANAR]
        motion = self._kinematics_batch(data, theta, dtheta, zero)
        ddphi = self.beam.modal_acceleration(motion, phi, dphi)
        wrench = self.beam.frame_wrench(motion, phi, dphi, ddphi)
        tau = self._rnea_batch(data, theta, dtheta, zero, wrench)
        lower, upper = self._lower, self._lower[::-1]
        rigid[:, lower[0], lower[1]] = rigid[:, upper[0], upper[1]]
        jt = np.swapaxes(jacobian, 1, 2)
        inertia = self.beam.frame_inertia_batch(phi)                     # (m, 3, 3)
        coupling = jt @ self.beam.frame_coupling                          # B_tp (m, N, M)
        slope_phi = -self._inverse_modal_mass @ np.swapaxes(coupling, 1, 2)   # (m, M, N)
        slope_tau = rigid + jt @ inertia @ jacobian + coupling @ slope_phi
        return ddphi, tau, slope_phi, 0.5 * (slope_tau + np.swapaxes(slope_tau, 1, 2))

    def state_derivative(self, x: np.ndarray, u: np.ndarray,
                         data: ArmData | None = None) -> np.ndarray:
        """f(x, u) = [dtheta, dphi, u, R1(x, u)] (paper Eq. 18), (2n,)."""
        ddphi, _ = self.acceleration_control(x, u, data)
        x = np.asarray(x, dtype=float)
        return np.concatenate([x[self.nq:], np.asarray(u, dtype=float), ddphi])

    # ------------------------------------------------------------------ internals
    def _split_state(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        nj, nq = self.n_joints, self.nq
        return x[:nj], x[nj:nq], x[nq:nq + nj], x[nq + nj:]

    def _inverse_dynamics(self, data: ArmData, q: np.ndarray, dq: np.ndarray,
                          ddq: np.ndarray) -> np.ndarray:
        nj = self.n_joints
        theta, dtheta, ddtheta = q[:nj], dq[:nj], ddq[:nj]
        phi, dphi, ddphi = q[nj:], dq[nj:], ddq[nj:]
        motion = self._frame_motion(data, theta, dtheta, ddtheta)
        wrench = self.beam.frame_wrench(motion, phi, dphi, ddphi)
        tau = self._rnea(data, theta, dtheta, ddtheta, wrench)
        return np.concatenate([tau, self.beam.modal_residual(motion, phi, dphi, ddphi)])

    def _frame_rotation(self, d: pin.Data) -> np.ndarray:
        return d.oMi[self.flexible_joint].rotation

    def _kinematics_batch(self, data: ArmData, theta: np.ndarray, dtheta: np.ndarray,
                          ddtheta: np.ndarray, derivatives: bool = False):
        """Frame N's motion [v_x, v_y, omega, a_x, a_y, domega] (LOCAL, gravity folded into
        a_x, a_y) at m joint states (m, N each): (m, 6); with ``derivatives`` also d motion /
        d theta and d motion / d dtheta (m, 6, N) and the planar Jacobian J (m, 3, N).

        The loop only calls Pinocchio and stores its raw output: the planar rows and the
        gravity are taken afterwards over the whole batch, where numpy does them at once.
        """
        raw = self._local_frame_motion(data, self.flexible_frame, theta, dtheta, ddtheta,
                                       derivatives, placement=self._in_plane_gravity)
        velocity, acceleration, rotation = raw.velocity, raw.acceleration, raw.rotation
        motion = np.concatenate((velocity, acceleration), axis=1)[:, _PLANAR_MOTION]
        if rotation is not None:
            gravity_local = np.einsum("kji,j->ki", rotation, self.gravity)[:, :2]   # R^T g
            motion[:, 3:5] -= gravity_local
        if not derivatives:
            return motion
        jacobian = raw.jacobian[:, _PLANAR]           # d nu / d dtheta = d dnu / d u
        motion_dtheta = np.concatenate((raw.v_dq[:, _PLANAR], raw.a_dq[:, _PLANAR]), axis=1)
        motion_ddtheta = np.concatenate((jacobian, raw.a_dv[:, _PLANAR]), axis=1)
        if rotation is not None:
            # d(R^T g)/d angle = (g_y, -g_x) in frame N, and the accelerations carry -R^T g.
            rotation_rate = jacobian[:, 2]            # d(angle of frame N) / d theta
            motion_dtheta[:, AX] -= gravity_local[:, 1:2] * rotation_rate
            motion_dtheta[:, AY] += gravity_local[:, 0:1] * rotation_rate
        return motion, motion_dtheta, motion_ddtheta, jacobian

    def _local_frame_motion(self, data: ArmData, frame: int, theta: np.ndarray,
                            dtheta: np.ndarray, ddtheta: np.ndarray, derivatives: bool,
                            jacobian: bool = False, placement: bool = False) -> _FrameMotion:
        """Pinocchio's spatial motion of ``frame`` in its LOCAL axes at m joint states, one
        pass per state that only calls Pinocchio and stores its raw output (what is made of it
        is done over the whole batch, where numpy does it at once). The Jacobian comes with
        the derivatives, or on its own with ``jacobian``; the placement with ``placement``."""
        model, d = self.model, data.pin
        m, nj = len(theta), self.n_joints
        local, shape = pin.LOCAL, (6, nj)
        raw = _FrameMotion(np.empty((m, 6)), np.empty((m, 6)))
        if derivatives or jacobian:
            raw.jacobian = np.empty((m, 6, nj))
        if derivatives:
            raw.v_dq, raw.a_dq, raw.a_dv = (np.empty((m, 6, nj)) for _ in range(3))
        if placement:
            raw.origin, raw.rotation = np.empty((m, 3)), np.empty((m, 3, 3))
        for k in range(m):
            if derivatives:
                pin.computeForwardKinematicsDerivatives(model, d, theta[k], dtheta[k], ddtheta[k])
                parts = pin.getFrameAccelerationDerivatives(model, d, frame, local)
                raw.v_dq[k] = parts[0].reshape(shape)
                raw.a_dq[k] = parts[1].reshape(shape)
                raw.a_dv[k] = parts[2].reshape(shape)
                raw.jacobian[k] = parts[3].reshape(shape)
            else:
                if jacobian:
                    raw.jacobian[k] = pin.computeFrameJacobian(model, d, theta[k], frame,
                                                               local).reshape(shape)
                pin.forwardKinematics(model, d, theta[k], dtheta[k], ddtheta[k])
            raw.velocity[k] = pin.getFrameVelocity(model, d, frame, local).vector
            raw.acceleration[k] = pin.getFrameAcceleration(model, d, frame, local).vector
            if placement:
                pose = pin.updateFramePlacement(model, d, frame)
                raw.origin[k], raw.rotation[k] = pose.translation, pose.rotation
        return raw

    def _rnea_batch(self, data: ArmData, theta: np.ndarray, dtheta: np.ndarray,
                    ddtheta: np.ndarray, wrench: np.ndarray, derivatives: bool = False):
        """Joint torques (m, N) of Pinocchio's RNEA with the beam's planar wrench (m, 3) on
        joint N; with ``derivatives`` also d tau / d theta, d dtheta, d ddtheta (m, N, N)
        at fixed wrench (the lower triangle of the last filled in)."""
        model, d = self.model, data.pin
        m, nj = len(theta), self.n_joints
        # The beam's deformation pushes back on frame N with -wrench.
        linear, angular = np.zeros((m, 3)), np.zeros((m, 3))
        linear[:, :2], angular[:, 2] = -wrench[:, :2], -wrench[:, 2]
        force = data.fext[self.flexible_joint]        # a reference into Pinocchio's vector
        tau = np.empty((m, nj))
        if not derivatives:
            for k in range(m):
                force.linear, force.angular = linear[k], angular[k]
                tau[k] = pin.rnea(model, d, theta[k], dtheta[k], ddtheta[k], data.fext)
            return tau
        dtau_dq, dtau_dv, dtau_da = (np.empty((m, nj, nj)) for _ in range(3))
        for k in range(m):
            force.linear, force.angular = linear[k], angular[k]
            dtau_dq[k], dtau_dv[k], dtau_da[k] = pin.computeRNEADerivatives(
                model, d, theta[k], dtheta[k], ddtheta[k], data.fext)
            tau[k] = d.tau
        lower, upper = self._lower, self._lower[::-1]
        dtau_da[:, lower[0], lower[1]] = dtau_da[:, upper[0], upper[1]]  # Pinocchio fills the upper
        return tau, dtau_dq, dtau_dv, dtau_da

    # One state: the same as the batches with m = 1, without their bookkeeping (a single
    # state's B and h are evaluated often enough, in simulations, for it to count).
    def _frame_motion(self, data: ArmData, theta: np.ndarray, dtheta: np.ndarray,
                      ddtheta: np.ndarray) -> np.ndarray:
        model, d, frame = self.model, data.pin, self.flexible_frame
        pin.forwardKinematics(model, d, theta, dtheta, ddtheta)
        motion = np.concatenate((pin.getFrameVelocity(model, d, frame, pin.LOCAL).vector,
                                 pin.getFrameAcceleration(model, d, frame, pin.LOCAL).vector)
                                )[_PLANAR_MOTION]
        if self._in_plane_gravity:
            rotation = pin.updateFramePlacement(model, d, frame).rotation
            motion[3:5] -= (rotation.T @ self.gravity)[:2]
        return motion

    def _rnea(self, data: ArmData, theta: np.ndarray, dtheta: np.ndarray, ddtheta: np.ndarray,
              wrench: np.ndarray) -> np.ndarray:
        force = data.fext[self.flexible_joint]
        force.linear = np.array([-wrench[0], -wrench[1], 0.0])
        force.angular = np.array([0.0, 0.0, -wrench[2]])
        return pin.rnea(self.model, data.pin, theta, dtheta, ddtheta, data.fext).copy()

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
        return (f"FlexibleArm({self.model.name!r}, {self.n_joints} joints, {self.n_modes} modes, "
                f"flexible link {self.flexible_link!r})")


def _perpendicular(vector: np.ndarray) -> np.ndarray:
    """e_z x v for planar vectors v (..., 2, ...) with the components on axis 1: (-v_y, v_x)."""
    return np.stack([-vector[:, 1], vector[:, 0]], axis=1)


# ---------------------------------------------------------------------------------------------
# Loading checks
# ---------------------------------------------------------------------------------------------


def _columns(matrix: np.ndarray, n_columns: int) -> np.ndarray:
    """Pinocchio's matrices with one column come back as vectors: restore the column."""
    return matrix.reshape(-1, n_columns)


@contextmanager
def _captured_stderr():
    """Collect what C++ code writes to file descriptor 2 (urdfdom's error lines) meanwhile."""
    lines: list[str] = []
    with tempfile.TemporaryFile(mode="w+") as sink:
        saved = os.dup(2)
        try:
            os.dup2(sink.fileno(), 2)
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            lines.extend(sink.read().splitlines())


#: The position bounds a continuous joint is given as a revolute one (rad): none in effect.
_UNBOUNDED = 1e10


def _continuous_as_revolute(root: etree._Element) -> None:
    """Pinocchio models a continuous joint by (cos, sin); pinflex uses the angle itself."""
    for joint in root.findall("joint"):
        if joint.get("type") == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = etree.SubElement(joint, "limit", effort="0", velocity="0")
            limit.set("lower", f"{-_UNBOUNDED:g}")
            limit.set("upper", f"{_UNBOUNDED:g}")


def _check_planar_chain(model: pin.Model, description: FlexibleLinkDescription,
                        source: str) -> None:
    """A serial chain of revolute joints about axes parallel to the base z, ending in the beam."""
    names = list(model.names)
    if model.njoints < 2:
        raise ModelError(f"{source}: no movable joint")
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind in _PRISMATIC:
            raise ModelError(f"{source}: joint '{names[j]}' is prismatic; pinflex supports "
                             "revolute joints only")
        if kind not in _REVOLUTE:
            raise ModelError(f"{source}: joint '{names[j]}' is of kind {kind}; pinflex supports "
                             "revolute joints only")
    for j in range(model.njoints):
        children = [names[k] for k in range(1, model.njoints) if model.parents[k] == j]
        if len(children) > 1:
            carrier = "the base" if j == 0 else f"joint '{names[j]}'"
            raise ModelError(f"{source}: {carrier} carries {len(children)} joints "
                             f"({', '.join(children)}): pinflex needs a serial chain, not a "
                             "branching tree")
    frame_id = model.getFrameId(description.link, pin.BODY)
    frame = model.frames[frame_id]
    if frame.parentJoint != model.njoints - 1:
        raise ModelError(f"{source}: flexible link '{description.link}' is carried by joint "
                         f"'{names[frame.parentJoint]}', but it must be the last link of the "
                         f"chain (after joint '{names[-1]}')")
    if not frame.placement.isIdentity(1e-12):
        raise ModelError(f"{source}: flexible link '{description.link}' is not the child link of "
                         "a movable joint")
    data = model.createData()
    q0 = np.zeros(model.nq)
    pin.computeJointJacobians(model, data, q0)
    axes = _columns(data.J, model.nv)[3:]            # world angular part, one column per joint
    for j in range(model.nv):
        axis = axes[:, j]
        if abs(axis[0]) > 1e-9 or abs(axis[1]) > 1e-9:
            raise ModelError(f"{source}: joint '{names[j + 1]}' turns about "
                             f"{np.round(axis, 6).tolist()} in the base frame; pinflex needs every "
                             "axis parallel to the base z axis (a planar arm)")
        if abs(abs(axis[2]) - 1.0) > 1e-9:
            raise ModelError(f"{source}: joint '{names[j + 1]}' has the axis "
                             f"{np.round(axis, 6).tolist()}; a revolute joint's <axis xyz> must "
                             "be a unit vector (here along the base z axis)")
    beam_z = data.oMi[model.njoints - 1].rotation[:, 2]
    if abs(abs(beam_z[2]) - 1.0) > 1e-9:
        raise ModelError(f"{source}: the frame of flexible link '{description.link}' is tilted "
                         "out of the plane")


# ---------------------------------------------------------------------------------------------
# Bundled models
# ---------------------------------------------------------------------------------------------


def bundled_model(name: str) -> Path:
    """Path of a bundled URDF: 'paper_arm', 'two_link_vertical' or 'four_link'."""
    path = MODELS_DIR / f"{name}.urdf"
    if not path.is_file():
        available = sorted(p.stem for p in MODELS_DIR.glob("*.urdf"))
        raise ModelError(f"no bundled model '{name}' (available: {', '.join(available)})")
    return path


def load_paper_arm(n_modes: int | None = None, damping_ratio: float | None = None) -> FlexibleArm:
    """The paper's 3-link arm (docs/model.md, section 1.4), from the bundled ``models/paper_arm.urdf``."""
    return FlexibleArm.from_urdf(bundled_model("paper_arm"), n_modes=n_modes,
                                 damping_ratio=damping_ratio)
