"""The first solves on the spatial arms (issue 15, item 3): a point-to-point motion of the UR5 and
of the Panda in space, gravity on, rest to rest, one mode per bending direction, by both methods.
Pontryagin's solve (warm-started from the direct solution, as its default direct seed would be)
converges, meets the transversality of its free tip ends with Z = 3 multipliers, and its J agrees
with direct collocation's to 0.5 %. The problems are :data:`SPATIAL_CASES`'s, which
scripts/benchmark_spatial.py times.

The choices (the UR5's modes are 21-100 Hz, the Panda tool's 9 and 124 Hz, so a mesh must resolve
a few ms; one mode per bending direction keeps the state at 2n = 18):

- weights: the paper's case 1 shape (deflection first, then torque, then speed), rescaled to the
  robots' sizes: their deflection beyond the static sag is 0.1-2 mm (the paper arm's ~ cm) and
  their torque mostly the holding torque against gravity (10-30 N m), so w_phi = 1e8 (UR5) or
  1e6 (Panda) 1/m^2, w_tau = 1e-2 1/(N m)^2 and w_v = 1 s^2/rad^2 make each term a visible
  share of J (UR5: 0.16, 4.6, 2.2);
- a 1.5 s motion, both ends at rest under gravity: on the UR5 between tips 0.67 m apart; on the
  Panda from its ready pose (joint angles) to a tip 0.83 m away. The Panda's tip to tip motion
  is not the test's: its last joint does not move the tip (zeta's column 7 is zero), so with
  both ends free its angle is set only by the weak pull of the hand's off-axis mass (the
  holding torque's |tau_s|^2 varies by 0.2-2 % over the joint's range), and the optimum
  turns it beyond its stops, +-2.8973 rad (from Tip(0.6, 0.25, 0.3) the direct solution rests
  on the lower stop; from Tip(0.55, 0.2, 0.6) the free one passes it by 0.11 rad).
  Pontryagin's solve then needs the joint-limit continuation, which did not converge (the
  direct fallback took over, > 10 min, and the refinement's mesh outgrew memory). A joint
  start fixes that angle;
- direct collocation on 100 intervals (Pontryagin's default seed; 40 intervals give J 0.36 %
  above Pontryagin's on the UR5, 100 give 0.1 %).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from conftest import robots_installed as pinflex_robots

import pinflex
from pinflex import Joints, Tip, Weights
from pinflex.methods.pontryagin import Pontryagin, solve_canonical
from pinflex.methods.pontryagin import canonical as canonical_module
from pinflex.methods.pontryagin.canonical import STATUS_NUMERICAL_FAILURE
from pinflex.ocp.statics import static_rest

#: The Panda's usual "ready" pose (rad), its tool pointing down.
PANDA_READY = (0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4)


@dataclass(frozen=True)
class SpatialCase:
    """A point-to-point motion of a bundled spatial arm with one mode per direction."""

    model: str
    start: Tip | Joints
    goal: Tip | Joints
    duration: float
    weights: Weights
    mesh: int = 100


#: The first spatial solves, by robot.
SPATIAL_CASES = {
    "ur5": SpatialCase("ur5_flexible_forearm", Tip(0.45, 0.25, 0.35), Tip(0.30, -0.40, 0.45),
                       1.5, Weights(1e8, 1e-2, 1.0)),
    "panda": SpatialCase("panda_flexible_tool", Joints(*PANDA_READY), Tip(0.50, -0.30, 0.50),
                         1.5, Weights(1e6, 1e-2, 1.0)),
}


def spatial_case(robot: str) -> pinflex.PointToPoint:
    """The :data:`SPATIAL_CASES` problem of ``robot``."""
    case = SPATIAL_CASES[robot]
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(case.model), n_modes=1)
    return pinflex.PointToPoint(arm, case.start, case.goal, case.duration, case.weights)


def assert_transversality(solution: pinflex.Solution, end: object, row: int) -> None:
    """lambda_theta + S^T lambda_phi in the row space of zeta (3 rows) at a free tip end: its
    part in zeta's null space (dimension N - 3) vanishes relative to the costate."""
    arm = solution.problem.arm
    nj, nq = arm.n_joints, arm.nq
    theta, costate = solution.x[row, :nj], solution.costate[row]
    angles = costate[:nj] + static_rest(arm, theta).slope[0].T @ costate[nj:nq]
    zeta = arm.tip_jacobian(theta)
    null = np.eye(nj) - np.linalg.pinv(zeta) @ zeta
    assert end.n_multipliers == 3
    assert np.linalg.norm(null @ angles) < 1e-6 * np.linalg.norm(angles)


@pytest.mark.slow
@pytest.mark.parametrize("robot", sorted(SPATIAL_CASES))
def test_both_methods_solve_a_spatial_point_to_point_and_agree(robot):
    problem = spatial_case(robot)
    direct = pinflex.solve_direct(problem, mesh=SPATIAL_CASES[robot].mesh)
    assert direct.converged, direct.summary()
    solution = pinflex.solve(problem, guess=direct, fallback=False)
    assert solution.converged and solution.method == "pontryagin", solution.diagnostics
    assert solution.cost == pytest.approx(direct.cost, rel=5e-3)
    assert solution.hamiltonian_variation < 1e-4
    for end, row in ((problem.start, 0), (problem.goal, -1)):
        if end.angles_free:
            assert_transversality(solution, end, row)


def test_a_mesh_beyond_memory_is_a_failed_stage(one_mode_arm, monkeypatch):
    """solve_bvp's LU running out of memory (as the Panda's tip-to-tip refinement did, on a mesh
    grown towards max_nodes) ends the stage with its status and reason, not the solve."""
    def out_of_memory(*args, **options):
        raise MemoryError("Not enough memory to perform factorization.")

    monkeypatch.setattr(canonical_module, "solve_bvp", out_of_memory)
    problem = pinflex.PointToPoint(one_mode_arm, Tip(1.4, 0.0), Tip(1.27, 0.1), 3.0)
    canonical = Pontryagin(problem)
    t = np.linspace(0.0, 3.0, 11)
    result = solve_canonical(canonical, t, np.zeros((2 * canonical.n_state, t.size)),
                             np.zeros(canonical.n_parameters), tol=1e-3)
    assert not result.success and result.status == STATUS_NUMERICAL_FAILURE
    assert "MemoryError" in result.message


def test_a_spatial_solution_saves_and_loads(tmp_path):
    """The arm is rebuilt with each family's modes (the beam's modes_argument), so the loaded
    solution has the saved state, tip in 3-D and deflection along e1."""
    if not pinflex_robots():
        pytest.skip("example-robot-data is not installed (pip install 'pinflex[robots]')")
    problem = spatial_case("ur5")
    with pytest.warns(pinflex.ConvergenceWarning):
        direct = pinflex.solve_direct(problem, 10, max_iterations=3)
    solution = pinflex.Solution.from_direct(direct)
    loaded = pinflex.load_solution(solution.save(tmp_path / "ur5"))
    assert loaded.problem.arm.n_modes == problem.arm.n_modes == 3
    np.testing.assert_array_equal(loaded.x, solution.x)
    np.testing.assert_allclose(loaded.elastic_tip, solution.elastic_tip, rtol=0, atol=1e-15)
    assert loaded.elastic_tip.shape[1] == 3
    np.testing.assert_array_equal(loaded.delta, solution.x[:, 6])    # phi_y's one mode


def test_the_example_problem_file_is_the_ur5_case(robots):
    """examples/ur5_tip_to_tip.toml states the UR5 case of this file."""
    from pinflex.app.problem_file import read_problem

    example = Path(__file__).resolve().parents[1] / "examples" / "ur5_tip_to_tip.toml"
    problem, case = read_problem(example), spatial_case("ur5")
    assert problem.describe() == case.describe()
    assert problem.arm.n_modes == case.arm.n_modes and problem.duration == case.duration
