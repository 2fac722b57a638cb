"""The flexible link replayed on Exudyn's geometrically exact ANCF cable (an independent model).

The beam of the same length L, bending stiffness EI and mass per length rho A as
``arm.beam`` is cut into ``n`` ANCF cable elements (``ObjectANCFCable2D``: Euler-Bernoulli, no
shear and no rotary inertia of the section, as in pinflex, but with the exact nonlinear
kinematics: large rotations, the axial force's stiffening, foreshortening), its nodes
``NodePoint2DSlope1`` holding (x, y, dx/ds, dy/ds). The clamp, frame N, moves rigidly with the
joints: the first node's position is frame N's origin p_N(t) and its slope the unit vector
(cos alpha_N, sin alpha_N), four coordinate constraints with time-dependent offsets (the
slope's length fixed to 1 adds no strain the inextensible Euler-Bernoulli beam has). The payload
is a point mass tied to the last node; gravity (the arm's in-plane part) acts on the beam and the
payload. The beam's axial stiffness, which pinflex's beam does not have (it is inextensible), is
``AXIAL_SLENDERNESS**2 * EI / L**2`` (10^4 EI/L^2: an axial strain below 1e-5 on the paper arm),
damping (``arm.beam.damping_ratio``, modal in pinflex) the cable's bending damping
``2 zeta EI / omega_1``: the first mode's ratio.

Exudyn's implicit generalized-alpha integrator (spectral radius :data:`SPECTRAL_RADIUS`) runs at
a fixed step h; the tip deflection it reports is the tip's offset at right angles to the
undeformed link, y of the tip in frame N: ``delta = R_N e_y . (r_tip - p_N)``, pinflex's delta.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.arm import FlexibleArm
from .motion import JointMotion, clamp_motion

__all__ = ["AXIAL_SLENDERNESS", "SPECTRAL_RADIUS", "ExudynRun", "import_exudyn", "run_exudyn"]

#: L / r (r the section's radius of gyration) that sets the cable's axial stiffness EA.
AXIAL_SLENDERNESS = 100.0
#: generalized-alpha's spectral radius at infinite frequency (1: no numerical damping).
SPECTRAL_RADIUS = 0.9
#: Newton's absolute tolerance on the residual forces, in units of EI / L^2 (N).
NEWTON_TOLERANCE = 1e-8
INSTALL_HINT = "pip install 'pinflex[validate]' (or pip install exudyn)"


@dataclass(frozen=True)
class ExudynRun:
    """One Exudyn replay: t (m,) s, delta (m,) m at every step; elements, step (s), wall (s);
    ``status`` "ok" or "failed" (then ``message`` says why and t, delta are empty)."""

    elements: int
    step: float
    t: np.ndarray
    delta: np.ndarray
    wall: float
    status: str = "ok"
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def import_exudyn():
    """Exudyn's module, or an :class:`InputError` saying how to install it."""
    try:
        import exudyn
    except ImportError:
        raise InputError(f"the validation needs Exudyn, which is not installed: "
                         f"{INSTALL_HINT}") from None
    return exudyn


def run_exudyn(arm: FlexibleArm, motion: JointMotion, end: float, elements: int,
               step: float) -> ExudynRun:
    """Replay ``motion`` on ``elements`` ANCF cable elements from motion.start to ``end`` s at the
    fixed step ``step`` s. A solver that fails gives a run with status "failed", not an error."""
    exu = import_exudyn()
    begin = time.perf_counter()
    n_steps = int(np.ceil((end - motion.start) / step - 1e-9))
    if n_steps < 1:
        raise InputError(f"the replay ends at {end:g} s, before its start {motion.start:g} s")
    system = exu.SystemContainer()
    mbs = system.AddSystem()
    grid = motion.start + step * np.arange(n_steps + 1)
    tip, reference = _build(exu, mbs, arm, motion, elements, grid)
    sensor = mbs.AddSensor(exu.itemInterface.SensorNode(
        nodeNumber=tip, storeInternal=True, outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    settings = _settings(exu, motion.start, motion.start + n_steps * step, n_steps,
                         NEWTON_TOLERANCE * reference)
    try:
        exu.SolveDynamic(mbs, settings, showHints=False)
    except (exu.SolverError, RuntimeError, ValueError) as exc:   # Newton gave up
        return ExudynRun(elements, step, np.empty(0), np.empty(0), time.perf_counter() - begin,
                         "failed", f"Exudyn's solver failed ({elements} elements, step "
                                   f"{step:g} s): {' '.join(str(exc).split())}")
    stored = mbs.GetSensorStoredData(sensor)
    t, tip_position = stored[:, 0], stored[:, 1:3]
    clamp = clamp_motion(arm, motion, t)
    normal = np.stack([-np.sin(clamp.angle), np.cos(clamp.angle)], axis=1)
    delta = np.einsum("ki,ki->k", normal, tip_position - clamp.position)
    return ExudynRun(elements, step, t, delta, time.perf_counter() - begin)


def _build(exu, mbs, arm: FlexibleArm, motion: JointMotion, elements: int,
           grid: np.ndarray) -> tuple[int, float]:
    """The cable, its clamp (its pose computed at the steps ``grid``), the payload and gravity in
    ``mbs``; (the payload's node, EI/L^2)."""
    items = exu.itemInterface
    beam = arm.beam
    length, ei, rho_a = beam.length, beam.flexural_rigidity, beam.mass_per_length
    start = clamp_motion(arm, motion, np.array([motion.start]))
    p0, v0 = start.position[0], start.velocity[0]
    alpha, omega = start.angle[0], start.angular_velocity[0]
    along, across = np.array([np.cos(alpha), np.sin(alpha)]), np.array([-np.sin(alpha), np.cos(alpha)])
    nodes = []
    for s in np.linspace(0.0, length, elements + 1):   # straight along frame N, moving rigidly
        nodes.append(mbs.AddNode(items.NodePoint2DSlope1(
            referenceCoordinates=[*(p0 + s * along), *along],
            initialVelocities=[*(v0 + omega * s * across), *(omega * across)])))
    axial = AXIAL_SLENDERNESS ** 2 * ei / length ** 2
    damping = 2.0 * beam.damping_ratio * ei / float(arm.natural_frequencies()[0])
    cables = [mbs.AddObject(items.ObjectANCFCable2D(
        nodeNumbers=[nodes[i], nodes[i + 1]], length=length / elements, massPerLength=rho_a,
        bendingStiffness=ei, axialStiffness=axial, bendingDamping=damping))
        for i in range(elements)]
    _clamp(exu, mbs, arm, motion, nodes[0], [*p0, *along], grid)
    gravity = [float(arm.gravity[0]), float(arm.gravity[1]), 0.0]
    payload = mbs.AddNode(items.NodePoint2D(
        referenceCoordinates=list(p0 + length * along),
        initialVelocities=list(v0 + omega * length * across)))
    if beam.tip_mass > 0.0:
        mbs.AddObject(items.ObjectMassPoint2D(nodeNumber=payload, mass=beam.tip_mass))
        mbs.AddLoad(items.LoadForceVector(
            markerNumber=mbs.AddMarker(items.MarkerNodePosition(nodeNumber=payload)),
            loadVector=[beam.tip_mass * g for g in gravity]))
    for k in range(2):   # the payload's node is the last cable node's position
        mbs.AddObject(items.ObjectConnectorCoordinate(markerNumbers=[
            mbs.AddMarker(items.MarkerNodeCoordinate(nodeNumber=nodes[-1], coordinate=k)),
            mbs.AddMarker(items.MarkerNodeCoordinate(nodeNumber=payload, coordinate=k))]))
    for cable in cables:
        mbs.AddLoad(items.LoadMassProportional(
            markerNumber=mbs.AddMarker(items.MarkerBodyMass(bodyNumber=cable)), loadVector=gravity))
    return payload, ei / length ** 2


def _clamp(exu, mbs, arm: FlexibleArm, motion: JointMotion, node: int,
           reference: list[float], grid: np.ndarray) -> None:
    """The first node's four coordinates follow frame N: (p_N(t), cos alpha_N, sin alpha_N),
    each a constraint q - offset(t) = 0 on its displacement from ``reference``. The offsets are
    computed once at the steps ``grid`` (the integrator asks at those instants) and otherwise
    when asked."""
    items = exu.itemInterface
    ground = mbs.AddMarker(items.MarkerNodeCoordinate(
        nodeNumber=mbs.AddNode(items.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0])),
        coordinate=0))

    def poses(t: np.ndarray) -> np.ndarray:
        clamp = clamp_motion(arm, motion, t)
        return (np.column_stack([clamp.position, np.cos(clamp.angle), np.sin(clamp.angle)])
                - np.asarray(reference))

    table = poses(grid).tolist()   # Python floats: a user function is called ~25 times a step
    start, step = float(grid[0]), float(grid[-1] - grid[0]) / max(len(grid) - 1, 1)

    def offset(t: float, k: int) -> float:
        index = int((t - start) / step + 0.5)
        if 0 <= index < len(table) and abs(start + index * step - t) <= 1e-9 * step:
            return table[index][k]
        return float(poses(np.array([t]))[0, k])

    for k in range(4):
        mbs.AddObject(items.ObjectConnectorCoordinate(
            markerNumbers=[ground, mbs.AddMarker(items.MarkerNodeCoordinate(
                nodeNumber=node, coordinate=k))],
            offsetUserFunction=lambda mbs, t, item, value, k=k: offset(t, k)))


def _settings(exu, start: float, end: float, n_steps: int, tolerance: float):
    """Generalized-alpha at a fixed step, modified Newton, results kept in memory only."""
    settings = exu.SimulationSettings()
    integration = settings.timeIntegration
    integration.startTime, integration.endTime = start, end
    integration.numberOfSteps = n_steps
    integration.adaptiveStep = False
    integration.verboseMode = 0
    integration.generalizedAlpha.spectralRadius = SPECTRAL_RADIUS
    integration.newton.useModifiedNewton = True
    integration.newton.absoluteTolerance = tolerance
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = (end - start) / n_steps
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return settings
