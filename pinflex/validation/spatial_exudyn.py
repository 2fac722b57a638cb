r"""A spatial arm's flexible link replayed on Exudyn's 3-D geometrically exact beam (issue 15).

The beam of ``arm``'s only flexible link (length L, EI_1 along e1, EI_2 along e2, GJ, rho A,
rho I_p) is cut into ``elements`` ``ObjectBeamGeometricallyExact`` elements (Simo-Reissner:
large rotations, torsion, two bending planes and shear, on 6-DOF ``NodeRigidBodyEP`` nodes:
position and Euler parameters). That element is chosen because it is the one in Exudyn 1.13
that has torsion and both bending planes with nodes that carry a frame: the clamp's pose and a
rigid body attach to a node as they are. ``ObjectANCFCable`` (3-D) has no torsion,
``ObjectALEANCFCable2D`` is planar, and ``ObjectANCFBeam`` brings cross-section deformation
and its penalty parameters, which pinflex's beam has nothing to match.

- **Section.** Exudyn's local x is the clamp's beam axis, y = e1, z = e2: stiffness
  diag(EA, GA, GA, GJ, EI_2, EI_1) (its curvature about local y bends the beam along e2) and
  inertia per length diag(rho I_p, rho I_p / 2, rho I_p / 2) (the round tube's section). The
  axial and shear stiffness, which pinflex's inextensible Euler-Bernoulli beam does not have,
  are EA = :data:`AXIAL_SLENDERNESS`^2 EI_1 / L^2 and GA = :data:`SHEAR_SLENDERNESS`^2 EI_1 / L^2
  (the Euler-Bernoulli limit, as far as Newton's round-off floor lets GA go).
- **Clamp.** The first node follows the clamp frame's pose from pinflex's rigid kinematics
  (:func:`~pinflex.validation.spatial_replay.clamp_trajectory`): its three displacements and
  three of its four Euler parameters are coordinate constraints with time-dependent offsets
  (the fourth, the one farthest from zero over the motion, follows from the node's unit-norm
  constraint).
- **Tip.** Everything beyond the tip (:func:`~pinflex.validation.spatial_replay.tip_body`, the
  wrists at their held angles) is one ``ObjectRigidBody`` on the last node: its mass, centre of
  mass and inertia about the node in the node's (clamp) axes.
- **Gravity** acts on every element and on the tip body.
- **Damping.** None: an arm with damping is refused. pinflex damps each mode by its ratio
  zeta; Exudyn's section offers stiffness-proportional damping only, which matches zeta on one
  mode and damps the wrists' rocking (89-101 Hz) four times more, so the two damped models
  would differ by the damping law rather than by the beam.

The run starts from Exudyn's own static equilibrium at the motion's start and integrates
with generalized-alpha (spectral radius :data:`SPECTRAL_RADIUS`) at a fixed step. The tip
deflections are the tip node's offset from the clamp along e1 and e2,
delta_i = e_i . (r_tip - p_c), and the twist is the rotation about x in
R_c^T R_tip = R_z(s_1) R_y(-s_2) R_x(twist) (pinflex's tip joints' order: the slopes, then the
twist about the tangent), twist = atan2(R[2, 1], R[2, 2]).

**What differs from pinflex's model, and by how much** (the UR5's forearm, 40/36 mm CFRP tube,
L = 0.392 m, a 3.69 kg tip body; figures of the study in :mod:`.spatial_study`):

- *Axial stiffness.* pinflex's beam is inextensible and keeps its tip at x = L (no
  foreshortening); Exudyn's stretches (EA = 2.9e8 N: strain ~1e-7 under the tip's ~30 N) and
  foreshortens by (1/2) int w'^2 ~ 4e-7 m. Neither projects on e1, e2: ~1e-6 of the deflection.
- *Geometric stiffening.* Exudyn's beam is geometrically exact, so the axial force (gravity's
  component along the tilted forearm, 26 N, and the motion's centrifugal share) stiffens it:
  the first mode rises by 1.7e-4 at the rest pose (Exudyn's eigenvalues with and without the
  static prestress). pinflex's spatial beam has no geometric stiffening yet. Undamped, that is a
  phase drift, 2 pi df t of the residual vibration: the difference grows from 0.23 % of the
  peak in the first 0.25 s to 0.83 % at 1 s, and falls to 0.18 % with gravity off.
- *Shear.* Exudyn's beam shears, with the compliance 3 EI / (GA L^2) = 3e-5 of the bending one
  at SHEAR_SLENDERNESS = 300 (the second mode, the wrists rocking, 6e-5 lower than in the
  Euler-Bernoulli limit; at GA = 1e4 EI/L^2 it was 5e-4, 0.7 % of the peak over the run). The
  real tube's shear (kappa G A = 3.2e6 N) would be 2.7 %: kept out on purpose.
- *Section rotary inertia.* Exudyn's section turns with rho I_p / 2 per bending plane
  (2.7e-5 kg m^2 over the tube against the wrists' 0.24-0.48 kg m^2 about the same axes): its
  modes are 1e-5 (first) to 3e-5 (second) lower. pinflex has rho I_p in torsion only.
- *The tip load's offset.* Both carry the wrists' centre of mass (c = (0, 4.8, 35.5) mm from
  the tip in the clamp axes) exactly: Exudyn as its rigid body's centerOfMass, pinflex through
  Pinocchio's tip bodies on the five tip joints. pinflex's mode shapes themselves see only the
  tip's mass and rotary inertia (a basis: the coupled frequencies agree to 3e-5 with 2 modes).
  Second order, the slopes' order in pinflex's tip chain and the lever's tilt: slope^2 c ~ 1e-7
  m (slope ~1.5e-3), 3e-4 of the peak.
- *Damping.* None on either side (``damping_ratio=0``), and none but generalized-alpha's own:
  its numerical damping ratio is of order (omega h)^3, 3e-5 for the 100 Hz modes at 5e-5 s.
- *Discretisation.* Exudyn's linear elements converge as (L/n)^2 (0.57 % of the peak at 32
  against 64 elements), generalized-alpha as h^2 (0.33 % at 1e-4 s against 5e-5 s): 64
  elements at 5e-5 s are 0.1 % from the Richardson extrapolation of both. Its Newton stops at a
  residual of 1e-4 m_t g_0 (3.6 mN, 2e-8 m of deflection).
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from ..errors import InputError, PinflexError
from ..model.arm import FlexibleArm
from .exudyn_replay import import_exudyn
from .spatial_replay import (
    ClampTrajectory,
    CosineMotion,
    SpatialResponse,
    TipBody,
    _spatial_link,
    clamp_trajectory,
    tip_body,
)

__all__ = ["AXIAL_SLENDERNESS", "SPECTRAL_RADIUS", "beam_section", "euler_parameters",
           "run_exudyn_spatial", "tip_response"]

#: L / r (r a radius of gyration) that sets EA = (L/r)^2 EI_1 / L^2 = 10^4 EI_1 / L^2 (pinflex's
#: beam is inextensible)
AXIAL_SLENDERNESS = 100.0
#: the same for the shear stiffness GA = 9e4 EI_1 / L^2: a shear compliance 3 EI / (GA L^2) =
#: 3e-5 of the bending one (pinflex's beam has none); a stiffer GA raises Newton's round-off
#: floor past its tolerance (the static solver's numerical Jacobian fails first, at 1000)
SHEAR_SLENDERNESS = 300.0
#: generalized-alpha's spectral radius at infinite frequency (1: no numerical damping)
SPECTRAL_RADIUS = 0.9
#: Newton's tolerances: relative, and absolute in units of the tip body's weight m_t g_0 (N,
#: g_0 = 9.80665 m/s^2 whatever the arm's gravity): above the residual's round-off floor, which
#: the penalty-like GA sets (4e-4 N at 64 elements), and 2e-8 m of tip deflection (3.6 mN over
#: the tip's 2.2e5 N/m)
NEWTON_RELATIVE = 1e-7
NEWTON_ABSOLUTE = 1e-4
STANDARD_GRAVITY = 9.80665
#: the static solver's relative tolerance (its Jacobian is a numerical one: 1e-7 is its floor)
STATIC_RELATIVE = 1e-6


def euler_parameters(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternions (m, 4) = (e0, e1, e2, e3) (Exudyn's order, scalar first) of the
    rotations (m, 3, 3), each sign chosen continuous with the one before (q and -q are one
    rotation; the constraints' offsets must not jump)."""
    quaternions = []
    for matrix in np.asarray(rotation, dtype=float).reshape(-1, 3, 3):
        q = pin.Quaternion(matrix).coeffs()            # (x, y, z, w)
        e = np.array([q[3], q[0], q[1], q[2]])
        if quaternions and e @ quaternions[-1] < 0.0:
            e = -e
        quaternions.append(e)
    return np.array(quaternions)


def beam_section(exu, arm: FlexibleArm):
    """Exudyn's ``BeamSection`` of the arm's beam (module docstring): stiffness, inertia per
    length and mass per length, no damping (an arm with damping is an InputError)."""
    beam = _spatial_link(arm).beam
    if beam.damping_ratio != 0.0 or beam.torsion.damping_ratio != 0.0:
        raise InputError(f"the 3-D replay compares undamped beams (their damping laws differ), "
                         f"and this arm's damping_ratio is {beam.damping_ratio!r}: load it with "
                         f"damping_ratio=0")
    length = beam.length
    ei_1, ei_2 = beam.bending_y.flexural_rigidity, beam.bending_z.flexural_rigidity
    axial = AXIAL_SLENDERNESS ** 2 * ei_1 / length ** 2
    shear = SHEAR_SLENDERNESS ** 2 * ei_1 / length ** 2
    polar = beam.torsion.polar_inertia_per_length
    section = exu.BeamSection()
    stiffness = np.diag([axial, shear, shear, beam.torsion.torsional_rigidity, ei_2, ei_1])
    section.stiffnessMatrix = stiffness
    section.massPerLength = beam.bending_y.mass_per_length
    section.inertia = np.diag([polar, polar / 2.0, polar / 2.0])
    return section


def run_exudyn_spatial(arm: FlexibleArm, motion: CosineMotion, end: float, elements: int,
                       step: float) -> SpatialResponse:
    """Replay ``motion`` on ``elements`` beam elements from 0 to ``end`` s at the fixed step
    ``step`` s: the tip's deflections (m, 2) m along e1, e2 and its twist (m,) rad at every
    step (t = 0, step, ..., end), from the static rest at motion(0)."""
    exu = import_exudyn()
    if not (isinstance(elements, int | np.integer) and elements >= 1):
        raise InputError(f"the beam needs a positive whole number of elements, got {elements!r}")
    n_steps = int(np.ceil(end / step - 1e-9)) if step > 0.0 else 0
    if n_steps < 1:
        raise InputError(f"the replay needs a positive end and step, got end {end!r} s, step "
                         f"{step!r} s")
    begin = time.perf_counter()
    mbs = exu.SystemContainer().AddSystem()
    grid = step * np.arange(n_steps + 1)
    tip, still, weight = _build(exu, mbs, arm, motion, elements, grid)
    sensors = [mbs.AddSensor(exu.itemInterface.SensorNode(
        nodeNumber=tip, storeInternal=True, writeToFile=False, outputVariableType=kind))
        for kind in (exu.OutputVariableType.Position, exu.OutputVariableType.RotationMatrix)]
    mbs.Assemble()
    settings = _settings(exu, n_steps * step, n_steps, NEWTON_ABSOLUTE * weight)
    try:
        exu.SolveStatic(mbs, settings, updateInitialValues=True, showHints=False)
        still[0] = False                                # the clamp moves from here on
        exu.SolveDynamic(mbs, settings, showHints=False)
    except (exu.SolverError, RuntimeError, ValueError) as exc:   # Newton gave up
        raise PinflexError(f"Exudyn's solver failed ({elements} elements, step {step:g} s): "
                           f"{' '.join(str(exc).split())}") from None
    position, rotation = (mbs.GetSensorStoredData(s) for s in sensors)
    t = position[:, 0]
    deflection, twist = tip_response(clamp_trajectory(arm, motion(t)[0]), position[:, 1:4],
                                     rotation[:, 1:10].reshape(-1, 3, 3))
    return SpatialResponse(t, deflection, twist, time.perf_counter() - begin,
                           f"exudyn, {elements} elements, step {step:g} s")


def tip_response(clamp: ClampTrajectory, position: np.ndarray,
                 rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The tip's deflections (m, 2) m, delta_i = e_i . (r_tip - p_c), and twist (m,) rad,
    atan2(R[2, 1], R[2, 2]) of R = R_c^T R_tip, from the clamp's poses and the tip's positions
    (m, 3) m and rotations (m, 3, 3)."""
    offset = np.asarray(position, dtype=float) - clamp.position
    deflection = np.einsum("kij,ki->kj", clamp.rotation[:, :, 1:], offset)
    relative = np.einsum("kji,kjl->kil", clamp.rotation, np.asarray(rotation, dtype=float))
    return deflection, np.arctan2(relative[:, 2, 1], relative[:, 2, 2])


def _build(exu, mbs, arm: FlexibleArm, motion: CosineMotion, elements: int,
           grid: np.ndarray) -> tuple[int, list[bool], float]:
    """The beam on the clamp, the tip body and gravity in ``mbs``; (the tip node, the flag
    that holds the clamp at its start while True, the tip body's weight m_t g_0 in N)."""
    items = exu.itemInterface
    length = _spatial_link(arm).beam.length
    start = clamp_trajectory(arm, motion(np.array([0.0]))[0])
    origin, axes = start.position[0], start.rotation[0]
    reference = euler_parameters(axes[None])[0]
    nodes = [mbs.AddNode(items.NodeRigidBodyEP(
        referenceCoordinates=[*(origin + s * axes[:, 0]), *reference]))
        for s in np.linspace(0.0, length, elements + 1)]
    section, gravity = beam_section(exu, arm), [float(g) for g in arm.gravity]
    bodies = [mbs.AddObject(items.ObjectBeamGeometricallyExact(
        nodeNumbers=[nodes[i], nodes[i + 1]], length=length / elements, sectionData=section))
        for i in range(elements)]
    load = tip_body(arm, motion(np.array([0.0]))[0][0])
    bodies.append(_tip_rigid_body(items, mbs, nodes[-1], load))
    for body in bodies:
        mbs.AddLoad(items.LoadMassProportional(
            markerNumber=mbs.AddMarker(items.MarkerBodyMass(bodyNumber=body)),
            loadVector=gravity))
    still = [True]
    _clamp(exu, mbs, arm, motion, nodes[0], grid, still)
    return nodes[-1], still, load.mass * STANDARD_GRAVITY


def _tip_rigid_body(items, mbs, node: int, load: TipBody) -> int:
    """The tip body on the beam's last node: inertia about the node, [Jxx, Jyy, Jzz, Jyz, Jxz,
    Jxy] in the node's axes (the clamp's), and its centre of mass there."""
    j = load.inertia
    return mbs.AddObject(items.ObjectRigidBody(
        nodeNumber=node, mass=load.mass, centerOfMass=[float(c) for c in load.center],
        inertia=[j[0, 0], j[1, 1], j[2, 2], j[1, 2], j[0, 2], j[0, 1]]))


def _clamp(exu, mbs, arm: FlexibleArm, motion: CosineMotion, node: int, grid: np.ndarray,
           still: list[bool]) -> None:
    """The first node's displacement and three Euler parameters follow the clamp frame, each
    q_k - offset_k(t) = 0 with offset_k the clamp's coordinate less the node's reference. The
    offsets are computed once at the steps ``grid`` (where the integrator asks) and otherwise
    when asked; while ``still[0]`` (the static solve) they are the start's, 0."""
    items = exu.itemInterface
    clamp = clamp_trajectory(arm, motion(grid)[0])
    parameters = euler_parameters(clamp.rotation)
    table = np.column_stack([clamp.position, parameters])
    base = table[0].copy()
    table = (table - base).tolist()                     # Python floats: called each iteration
    free = int(np.argmax(np.min(np.abs(parameters), axis=0)))
    step = float(grid[1] - grid[0]) if len(grid) > 1 else 1.0

    def offset(t: float, k: int) -> float:
        if still[0]:
            return 0.0
        index = int(t / step + 0.5)
        if 0 <= index < len(table) and abs(index * step - t) <= 1e-9 * step:
            return table[index][k]
        near = min(max(index, 0), len(table) - 1)       # the sign of the nearest step's
        pose = clamp_trajectory(arm, motion(np.array([t]))[0])
        e = euler_parameters(pose.rotation)[0]
        e = e if e @ parameters[near] >= 0.0 else -e
        return float(np.concatenate([pose.position[0], e])[k] - base[k])

    ground = mbs.AddMarker(items.MarkerNodeCoordinate(
        nodeNumber=mbs.AddNode(items.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0])),
        coordinate=0))
    for k in [0, 1, 2] + [3 + i for i in range(4) if i != free]:
        mbs.AddObject(items.ObjectConnectorCoordinate(
            markerNumbers=[ground, mbs.AddMarker(items.MarkerNodeCoordinate(
                nodeNumber=node, coordinate=k))],
            offsetUserFunction=lambda mbs, t, item, value, k=k: offset(t, k)))


def _settings(exu, end: float, n_steps: int, absolute: float):
    """Generalized-alpha at a fixed step, modified Newton, the sensors kept in memory only."""
    settings = exu.SimulationSettings()
    integration = settings.timeIntegration
    integration.startTime, integration.endTime = 0.0, end
    integration.numberOfSteps = n_steps
    integration.adaptiveStep = False
    integration.verboseMode = 0
    integration.generalizedAlpha.spectralRadius = SPECTRAL_RADIUS
    integration.newton.useModifiedNewton = True
    integration.newton.relativeTolerance = NEWTON_RELATIVE
    integration.newton.absoluteTolerance = absolute
    settings.staticSolver.verboseMode = 0
    settings.staticSolver.newton.relativeTolerance = STATIC_RELATIVE
    settings.staticSolver.newton.absoluteTolerance = absolute
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = end / n_steps
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return settings
