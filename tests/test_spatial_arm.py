"""Spatial flexible links on revolute chains (issue 15): the rigid limit against Pinocchio's own
model of the robots' URDFs, the planar arms through the spatial code, the frequencies of a
spatial beam in each plane and in torsion against their closed forms, and the conservation of
energy in free motion under gravity."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROBOTS, random_state, robot_arm, urdf_rigid_model
from lxml import etree
from scipy.optimize import brentq

import pinflex


@pytest.mark.parametrize("name", ROBOTS)
def test_without_deformation_b_and_h_are_pinocchios_of_the_robots_urdf(name, rng):
    """At phi = 0, dphi = 0 the joint block of B is the URDF's CRBA and the joint rows of h its
    RNEA at zero acceleration, gravity included (the remainder split and the tip joints change
    nothing), to 1e-12 of their size."""
    arm = robot_arm(name)
    model, configuration = urdf_rigid_model(arm)
    data, nj = model.createData(), arm.n_joints
    for _ in range(4):
        q, dq = random_state(arm, rng)
        q[nj:], dq[nj:] = 0.0, 0.0
        crba = pin.crba(model, data, configuration(q[:nj]))
        crba = np.triu(crba) + np.triu(crba, 1).T
        rnea = pin.rnea(model, data, configuration(q[:nj]), dq[:nj], np.zeros(nj))
        np.testing.assert_allclose(arm.mass_matrix(q)[:nj, :nj], crba, rtol=0,
                                   atol=1e-12 * np.abs(crba).max())
        np.testing.assert_allclose(arm.nonlinear_effects(q, dq)[:nj], rnea, rtol=0,
                                   atol=1e-12 * np.abs(rnea).max())


def as_version_2(source: Path, target: Path) -> Path:
    """The planar arm of ``source`` with its <pinflex> in version 2: the same beams along x,
    deflecting along y, without the out-of-plane family and torsion."""
    root = etree.parse(str(source)).getroot()
    extension = root.find("pinflex")
    extension.set("version", "2")
    for flexible in extension.findall("flexible_link"):
        flexible.set("axis", "x")
        flexible.set("deflection", "y")
        flexible.set("modes_2", "0")
    etree.ElementTree(root).write(str(target))
    return target


@pytest.mark.parametrize("name", ["paper_arm", "deluca_two_link", "three_link_two_flexible",
                                  "two_link_vertical"])
def test_a_planar_arm_through_the_spatial_code_is_todays(name, rng, tmp_path):
    """Loaded as version 2 (SpatialBeam, its G and C with the out-of-plane terms), a planar arm
    has the version-1 arm's (EulerBernoulliBeam's planar tensors) B, h and derivatives."""
    planar = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name))
    spatial = pinflex.FlexibleArm.from_urdf(as_version_2(pinflex.bundled_model(name),
                                                         tmp_path / f"{name}.urdf"))
    assert all(type(link.beam).__name__ == "SpatialBeam" for link in spatial.flexible_links)
    np.testing.assert_allclose(spatial.natural_frequencies(), planar.natural_frequencies(),
                               rtol=1e-14)
    for _ in range(3):
        q, dq = random_state(planar, rng)
        u = rng.normal(size=planar.n_joints)
        x = np.concatenate([q, dq])
        for method, args in (("mass_matrix", (q,)), ("nonlinear_effects", (q, dq))):
            expected = getattr(planar, method)(*args)
            np.testing.assert_allclose(getattr(spatial, method)(*args), expected, rtol=0,
                                       atol=1e-12 * np.abs(expected).max())
        ours = spatial.acceleration_control_derivatives(x, u)
        theirs = planar.acceleration_control_derivatives(x, u)
        for field in ("ddphi", "tau", "ddphi_dx", "ddphi_du", "tau_dx", "tau_du"):
            expected = getattr(theirs, field)
            np.testing.assert_allclose(getattr(ours, field), expected, rtol=0,
                                       atol=1e-12 * max(1.0, np.abs(expected).max()))


# --------------------------------------------------------------------------- closed forms
LENGTH, EI_1, EI_2, GJ, RHO_A, RHO_IP = 0.8, 319.49, 182.0, 241.12, 0.30536, 2.504e-5
PAYLOAD, INERTIA = 0.5, (2.25e-4, 2.2e-3, 2.0e-3)        # kg; about the beam axis, e1, e2


def one_spatial_link(path: Path) -> Path:
    """A beam along x on one joint about z, bending along y (EI_1) and z (EI_2) and twisting,
    a centred payload with a different rotary inertia about each axis at its tip."""
    mass = RHO_A * LENGTH
    path.write_text(f"""<robot name="one_spatial_link">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="beam"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <link name="beam">
    <inertial><origin xyz="{LENGTH / 2!r} 0 0"/><mass value="{mass!r}"/>
      <inertia ixx="{RHO_IP * LENGTH!r}" iyy="{mass * LENGTH**2 / 12!r}"
               izz="{mass * LENGTH**2 / 12!r}" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="mount" type="fixed">
    <parent link="beam"/><child link="payload"/><origin xyz="{LENGTH!r} 0 0"/>
  </joint>
  <link name="payload">
    <inertial><mass value="{PAYLOAD!r}"/>
      <inertia ixx="{INERTIA[0]!r}" iyy="{INERTIA[1]!r}" izz="{INERTIA[2]!r}" ixy="0" ixz="0"
               iyz="0"/></inertial>
  </link>
  <pinflex version="2">
    <flexible_link link="beam" length="{LENGTH!r}" axis="x" deflection="y" modes="3"
                   modes_2="3" torsion_modes="2">
      <section flexural_rigidity="{EI_1!r}" flexural_rigidity_2="{EI_2!r}"
               torsional_rigidity="{GJ!r}" mass_per_length="{RHO_A!r}"
               polar_inertia_per_length="{RHO_IP!r}"/>
      <payload link="payload"/>
    </flexible_link>
    <gravity xyz="0 0 -9.81"/>
  </pinflex>
</robot>""")
    return path


def bending_roots(rigidity: float, tip_inertia: float, count: int) -> np.ndarray:
    """omega (rad/s) of the clamped beam with a tip mass and rotary inertia: the roots of the
    determinant of its moment and shear conditions for psi = C1 (cosh - cos) + C2 (sinh - sin),
    EI psi''(L) = J omega^2 psi'(L) and EI psi'''(L) = -m omega^2 psi(L)."""
    def determinant(s: float) -> float:
        beta = s / LENGTH
        w2 = beta**4 * rigidity / RHO_A
        ch, sh, c, sn = math.cosh(s), math.sinh(s), math.cos(s), math.sin(s)
        psi, slope = (ch - c, sh - sn), (beta * (sh + sn), beta * (ch - c))
        curvature, shear = (beta**2 * (ch + c), beta**2 * (sh + sn)), (beta**3 * (sh - sn),
                                                                      beta**3 * (ch + c))
        moment = [rigidity * curvature[i] - tip_inertia * w2 * slope[i] for i in (0, 1)]
        force = [rigidity * shear[i] + PAYLOAD * w2 * psi[i] for i in (0, 1)]
        return (moment[0] * force[1] - moment[1] * force[0]) / math.cosh(s) ** 2
    return _roots(determinant, count, lambda s: (s / LENGTH) ** 2 * math.sqrt(rigidity / RHO_A))


def torsion_roots(count: int) -> np.ndarray:
    """omega (rad/s) of the clamped shaft with a tip rotary inertia: lambda tan lambda =
    rho I_p L / J, omega = (lambda / L) sqrt(GJ / rho I_p)."""
    ratio = RHO_IP * LENGTH / INERTIA[0]
    return _roots(lambda lam: lam * math.sin(lam) - ratio * math.cos(lam), count,
                  lambda lam: lam / LENGTH * math.sqrt(GJ / RHO_IP))


def _roots(function, count: int, frequency) -> np.ndarray:
    grid = np.linspace(1e-6, 4.0 * count + 4.0, 4000)
    values = [function(s) for s in grid]
    roots = [brentq(function, a, b, xtol=1e-14) for a, b, fa, fb
             in zip(grid[:-1], grid[1:], values[:-1], values[1:]) if fa * fb < 0.0]
    return np.array([frequency(s) for s in roots[:count]])


def test_the_frequencies_in_each_plane_and_in_torsion_are_the_closed_forms(tmp_path):
    """Each family is loaded by the payload's mass and its own rotary inertia: bending along e1
    turns about e2 (J_zz), along e2 about e1 (J_yy), torsion about the axis (J_xx)."""
    arm = pinflex.FlexibleArm.from_urdf(one_spatial_link(tmp_path / "link.urdf"))
    expected = np.concatenate([bending_roots(EI_1, INERTIA[2], 3), bending_roots(EI_2, INERTIA[1], 3),
                               torsion_roots(2)])
    np.testing.assert_allclose(arm.natural_frequencies(), expected, rtol=1e-6)
    # the families differ, so each really took its own inertia
    assert abs(arm.natural_frequencies()[0] / arm.natural_frequencies()[3] - 1.0) > 0.05


@pytest.mark.parametrize("name", ROBOTS)
def test_free_motion_under_gravity_conserves_energy(name):
    """Without damping and torque, a deflected robot falling under gravity keeps its energy
    (relative to its largest kinetic energy, 1e-8), while gravity does real work."""
    arm = robot_arm(name, damping_ratio=0.0, n_modes=1)
    q0, dq0 = np.zeros(arm.nq), np.zeros(arm.nq)
    lower, upper = arm.lower_position_limit, arm.upper_position_limit
    q0[:arm.n_joints] = np.where(np.isfinite(lower) & np.isfinite(upper) & (upper - lower < 10),
                                 0.5 * (lower + upper), 0.3)
    q0[arm.n_joints:] = 2e-3
    dq0[:arm.n_joints] = 0.5
    motion = pinflex.simulate(arm, q0, dq0, 0.2, rtol=1e-11, atol=1e-13)
    energy = motion.total_energy
    assert np.max(np.abs(energy - energy[0])) / motion.kinetic.max() < 1e-8
    assert np.ptp(motion.potential) > 0.1 * motion.kinetic.max()


@pytest.mark.parametrize("modes, expected", [
    (1, (1, 1, 1)),
    ({"modes": 3, "torsion_modes": 0}, (3, 2, 0)),
    ({"modes_2": 0}, (2, 0, 1)),
])
def test_the_mode_counts_of_each_family_are_overridden(modes, expected):
    """An int sets every bending direction with modes; a mapping the families it names; the
    beam's modes_argument rebuilds the same arm (how a saved solution reloads it)."""
    arm = robot_arm("ur5_flexible_forearm", n_modes=modes)
    beam = arm.flexible_links[0].beam
    torsion = 0 if beam.torsion is None else beam.torsion.n_modes
    assert (beam.n_y, beam.n_z, torsion) == expected
    assert arm.n_modes == sum(expected) and arm.model.nv == 6 + 2 + 2 * (expected[1] > 0) + (
        expected[2] > 0)
    again = pinflex.FlexibleArm.from_urdf(arm.source, n_modes=beam.modes_argument)
    np.testing.assert_array_equal(again.natural_frequencies(), arm.natural_frequencies())


@pytest.mark.parametrize("modes, error", [
    ({"twist": 1}, pinflex.InputError),
    ({"modes": 0}, pinflex.InputError),
    (True, pinflex.InputError),
])
def test_bad_mode_counts_are_refused(modes, error):
    with pytest.raises(error, match="n_modes"):
        robot_arm("ur5_flexible_forearm", n_modes=modes)


def test_a_planar_link_takes_its_modes_only():
    with pytest.raises(pinflex.InputError, match="modes_2"):
        pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("paper_arm"),
                                      n_modes={"modes_2": 1})
