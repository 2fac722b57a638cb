"""Shared fixtures and a finite-difference helper."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import pinflex

BUNDLED = ("paper_arm", "two_link_vertical", "four_link", "deluca_two_link",
           "three_link_two_flexible")
#: The bundled overlays on example-robot-data's robots (the extra pinflex[robots])
ROBOTS = ("ur5_flexible_forearm", "panda_flexible_tool")


def robots_installed() -> bool:
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        distribution("example-robot-data")
    except PackageNotFoundError:
        return False
    return True


@pytest.fixture
def robots() -> None:
    """Skips the test where example-robot-data is genuinely not installed (CI installs it with
    the test extra)."""
    if not robots_installed():
        pytest.skip("example-robot-data is not installed (pip install 'pinflex[robots]')")


def robot_arm(name: str, **options: object) -> pinflex.FlexibleArm:
    """A bundled robot overlay's arm (``options`` those of from_urdf), the test skipped where
    example-robot-data is missing."""
    if not robots_installed():
        pytest.skip("example-robot-data is not installed (pip install 'pinflex[robots]')")
    return pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name), **options)


@pytest.fixture(scope="session")
def paper_arm() -> pinflex.FlexibleArm:
    return pinflex.load_paper_arm()


@pytest.fixture(scope="session")
def one_link_arm(tmp_path_factory: pytest.TempPathFactory) -> pinflex.FlexibleArm:
    """The paper's flexible link alone on one joint, hub included: the smallest chain (N = 1)."""
    paper = pinflex.ArmParameters.from_toml(pinflex.MODELS_DIR / "paper_arm.toml")
    params = pinflex.ArmParameters(
        name="one_link", links=paper.links[-1:], youngs_modulus=paper.youngs_modulus, modes=3,
        payload_mass=paper.payload_mass)
    return pinflex.FlexibleArm.from_urdf(
        pinflex.write_urdf(params, tmp_path_factory.mktemp("one_link") / "one_link.urdf"))


@pytest.fixture(scope="session", params=(*BUNDLED, *ROBOTS, "one_link", "middle_flexible"))
def any_arm(request: pytest.FixtureRequest) -> pinflex.FlexibleArm:
    """Each bundled arm, the spatial robots, a one-joint arm (Pinocchio returns its one-column
    matrices as vectors) and an arm whose only flexible link is in the middle of the chain."""
    if request.param in ("one_link", "middle_flexible"):
        return request.getfixturevalue(f"{request.param}_arm")
    if request.param in ROBOTS:
        return robot_arm(request.param)
    return pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(request.param))


@pytest.fixture(scope="session")
def paper_solutions() -> dict[int, pinflex.Solution]:
    """The paper's cases 1-4 solved from the default guess (slow: for the slow tests only)."""
    return {k: pinflex.solve(pinflex.paper_case(k)) for k in (1, 2, 3, 4)}


def urdf_rigid_model(arm: pinflex.FlexibleArm) -> tuple:
    """Pinocchio's own model of the arm's URDF file (no pinflex in between; an overlay's the
    robot it stands for), and a function giving its configuration for joint angles theta (a
    continuous joint is (cos, sin) there)."""
    import pinocchio as pin
    from lxml import etree

    from pinflex.model.overlay import resolve_overlay

    root, _ = resolve_overlay(etree.parse(arm.source).getroot(), arm.source)
    model = pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))
    model.gravity = pin.Motion(arm.gravity, np.zeros(3))

    def configuration(theta: np.ndarray) -> np.ndarray:
        parts = [[np.cos(t), np.sin(t)] if model.joints[j + 1].nq == 2 else [t]
                 for j, t in enumerate(theta)]
        return np.concatenate(parts)

    return model, configuration


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20171230)


def random_state(arm: pinflex.FlexibleArm, rng: np.random.Generator,
                 deflection: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """(q, dq): joint angles of order 1 rad, deflections of order ``deflection`` m, speeds of
    order 1 rad/s and 0.1 m/s."""
    q = np.concatenate([rng.uniform(-1.5, 1.5, arm.n_joints),
                        rng.normal(0.0, deflection, arm.n_modes)])
    dq = np.concatenate([rng.normal(0.0, 1.0, arm.n_joints), rng.normal(0.0, 0.1, arm.n_modes)])
    return q, dq


def central_difference(function: Callable[[np.ndarray], np.ndarray], z: np.ndarray,
                       step: float = 1e-6) -> np.ndarray:
    """d function / d z by central differences, shape (len(f), len(z))."""
    z = np.asarray(z, dtype=float)
    columns = []
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = step
        columns.append((np.atleast_1d(function(z + dz)) - np.atleast_1d(function(z - dz)))
                       / (2.0 * step))
    return np.array(columns).T


@pytest.fixture(scope="session")
def one_mode_arm() -> pinflex.FlexibleArm:
    return pinflex.load_paper_arm(n_modes=1)


@pytest.fixture(scope="session")
def p2p_problem(one_mode_arm) -> pinflex.PointToPoint:
    """The paper's case 4 on the one-mode arm."""
    return pinflex.PointToPoint(one_mode_arm, pinflex.Tip(1.4, 0.0), pinflex.Tip(1.27, 0.1), 3.0,
                                pinflex.Weights(50.0, 1.0, 50.0))


@pytest.fixture(scope="session")
def p2p_solution(p2p_problem) -> pinflex.Solution:
    return pinflex.solve(p2p_problem, tol=1e-4, branches=False)


@pytest.fixture
def problem(p2p_problem) -> pinflex.PointToPoint:
    """:func:`p2p_problem`, for the modules that do not define a ``problem`` of their own."""
    return p2p_problem


@pytest.fixture
def solution(p2p_solution) -> pinflex.Solution:
    """:func:`p2p_solution`, likewise."""
    return p2p_solution


#: The paper's case 4 on the one-mode arm, as a problem file: cheap to solve, long enough to
#: interrupt.
CASE_4_ONE_MODE = """\
duration = 3.0
start = {tip = [1.4, 0.0]}
goal = {tip = [1.27, 0.1]}
[arm]
model = "paper_arm"
n_modes = 1
[weights]
w_phi = 50.0
w_tau = 1.0
w_v = 50.0
"""


@pytest.fixture
def problem_file(tmp_path: Path) -> Path:
    """``tmp_path / "p.toml"``: case 4 on the one-mode arm."""
    path = tmp_path / "p.toml"
    path.write_text(CASE_4_ONE_MODE)
    return path


@pytest.fixture(scope="session")
def middle_flexible_arm(tmp_path_factory: pytest.TempPathFactory) -> pinflex.FlexibleArm:
    """The paper arm with its middle link flexible (an aluminium strip) and its last link rigid,
    the tip given by <pinflex><tip>: a deflection inside the chain only."""
    paper = pinflex.ArmParameters.from_toml(pinflex.MODELS_DIR / "paper_arm.toml")
    middle = dataclasses.replace(paper.links[1], length=0.5, width=0.02, thickness=0.004,
                                 flexible=True)
    params = dataclasses.replace(paper, name="middle_flexible",
                                 links=(paper.links[0], middle, paper.links[0]))
    return pinflex.FlexibleArm.from_urdf(
        pinflex.write_urdf(params, tmp_path_factory.mktemp("middle") / "middle_flexible.urdf"))
