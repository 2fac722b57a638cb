"""3-D tasks on the spatial arms (issue 15, item 3): tips with z, their ends and inverse
kinematics within the joint limits, paths in space with (m, Z) shapes, and the refusals (fast)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import central_difference
from test_collocation import dense_jacobian

import pinflex
from pinflex import CircularArc, FunctionPath, InputError, Joints, Line, SampledPath, Tip
from pinflex.app.problem_file import parse_problem
from pinflex.io.serialisation import _end_from_dict, _end_to_dict
from pinflex.methods.direct.hermite_simpson import HermiteSimpson
from pinflex.ocp.costs import TipTracking
from pinflex.ocp.ends import TipEnd, resolve_end
from pinflex.ocp.evaluation import Evaluation
from pinflex.ocp.kinematics import default_reference, inverse_kinematics, joint_bounds
from pinflex.ocp.paths import path_from_dict
from pinflex.ocp.statics import gravity_loads_beam, rest_state, static_rest


@pytest.fixture(scope="module")
def ur5() -> pinflex.FlexibleArm:
    return pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("ur5_flexible_forearm"), n_modes=1)


@pytest.fixture(scope="module")
def panda() -> pinflex.FlexibleArm:
    return pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("panda_flexible_tool"), n_modes=1)


@pytest.fixture(scope="module")
def paper() -> pinflex.FlexibleArm:
    return pinflex.load_paper_arm(n_modes=1)


UR5_TIP, PANDA_TIP = Tip(0.30, -0.40, 0.45), Tip(0.50, -0.30, 0.50)


def within_limits(arm: pinflex.FlexibleArm, theta: np.ndarray) -> bool:
    lower, upper = joint_bounds(arm)
    return bool(np.all(theta >= lower) and np.all(theta <= upper))


# ----------------------------------------------------------------------------- tips and ends
def test_a_tip_has_z_coordinates_only_where_given():
    assert Tip(1.0, 2.0).position.shape == (2,)
    np.testing.assert_array_equal(Tip(1.0, 2.0, 3.0).position, [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="Tip z"):
        Tip(1.0, 2.0, float("nan"))


def test_a_planar_arm_refuses_z_and_a_spatial_one_requires_it(paper, ur5):
    with pytest.raises(InputError, match="z"):
        resolve_end(paper, Tip(1.3, 0.1, 0.0), "goal")
    with pytest.raises(InputError, match="z"):
        resolve_end(ur5, Tip(0.3, -0.4), "goal")


def test_a_tip_with_z_survives_its_plain_description():
    for tip in (Tip(0.3, -0.4, 0.45), Tip(1.3, 0.1)):
        assert _end_from_dict(_end_to_dict(tip)) == tip


@pytest.mark.parametrize("arm_name, tip", [("ur5", UR5_TIP), ("panda", PANDA_TIP)])
def test_a_spatial_tip_end_holds_the_tip_with_three_multipliers(request, arm_name, tip):
    """The redundant 6- and 7-joint arms: a tip end frees the angles on a manifold of dimension
    N - 3, held by Z = 3 conditions with 3 multipliers, its IK within the joint limits."""
    arm = request.getfixturevalue(arm_name)
    end = resolve_end(arm, tip, "goal")
    assert isinstance(end, TipEnd) and end.n_multipliers == 3 and end.angles_free
    np.testing.assert_allclose(arm.rigid_tip(end.theta), tip.position, atol=1e-10)
    assert within_limits(arm, end.theta)


def test_the_transversality_of_a_spatial_tip_end_has_three_multipliers(ur5):
    """lambda_theta + S^T lambda_phi = zeta^T nu with nu (3,): the residual vanishes for a
    costate built so, and not where lambda_theta has a part off zeta's row space."""
    end = resolve_end(ur5, UR5_TIP, "goal")
    data, rng = ur5.create_data(), np.random.default_rng(3)
    nj, nq = ur5.n_joints, ur5.nq
    x = rest_state(ur5, end.theta)
    nu, costate = rng.standard_normal(3), rng.standard_normal(ur5.nx)
    slope = static_rest(ur5, end.theta).slope[0]
    zeta = ur5.tip_jacobian(end.theta)
    costate[:nj] = zeta.T @ nu - slope.T @ costate[nj:nq]
    residual = end.conditions(ur5, data, x, costate, nu)
    assert residual.shape == (ur5.nx + 3,) and np.max(np.abs(residual)) < 1e-12
    null = np.eye(nj) - np.linalg.pinv(zeta) @ zeta
    costate[:nj] += null @ rng.standard_normal(nj)
    assert np.max(np.abs(end.conditions(ur5, data, x, costate, nu))) > 1e-3


# ----------------------------------------------------------------------------- kinematics
def test_the_default_reference_is_feasible_mid_range(panda, ur5, paper):
    """Mid-range of each finite range (never q = 0 for the Panda, whose joint 4 range excludes
    it), 0 on a planar arm."""
    for arm in (panda, ur5):
        reference = default_reference(arm)
        lower, upper = joint_bounds(arm)
        np.testing.assert_allclose(reference, 0.5 * (lower + upper), atol=1e-15)
        assert within_limits(arm, reference)
    assert default_reference(panda)[3] < -0.07
    np.testing.assert_array_equal(default_reference(paper), 0.0)


def test_the_inverse_kinematics_is_the_closest_solution_to_the_reference(panda):
    """The necessary condition of min |theta - reference|^2 on sigma(theta) = p: the gap to the
    reference lies in zeta's row space, (I - zeta^+ zeta)(reference - theta) = 0."""
    reference = default_reference(panda) + np.array([0.1, 0.2, -0.1, 0.3, 0.2, -0.2, 0.4])
    theta = inverse_kinematics(panda, PANDA_TIP.position, reference)
    zeta = panda.tip_jacobian(theta)
    null = np.eye(7) - np.linalg.pinv(zeta) @ zeta
    assert np.linalg.norm(null @ (reference - theta)) < 1e-9
    np.testing.assert_allclose(panda.rigid_tip(theta), PANDA_TIP.position, atol=1e-10)


def test_the_inverse_kinematics_keeps_the_joint_limits(panda):
    """From q = 0 (outside the Panda's joint 4 range) the solution lies within the range, the
    tip of q = 0 itself is reached with joint 4 at its stop, and a target out of reach is
    refused (no reach test in space: the inverse kinematics is it)."""
    theta = inverse_kinematics(panda, PANDA_TIP.position, np.zeros(7))
    assert theta is not None and within_limits(panda, theta)
    folded = panda.rigid_tip(np.zeros(7))       # joint 4 at 0: outside its range
    theta = inverse_kinematics(panda, folded, np.zeros(7))
    assert within_limits(panda, theta) and theta[3] == pytest.approx(-0.0698, abs=1e-5)
    np.testing.assert_allclose(panda.rigid_tip(theta), folded, atol=1e-10)
    with pytest.raises(InputError, match="not reachable"):
        resolve_end(panda, Tip(2.5, 0.0, 0.5), "goal")


def test_inverse_kinematics_refuses_a_position_of_the_wrong_size(ur5):
    with pytest.raises(InputError, match="3 coordinates"):
        inverse_kinematics(ur5, np.zeros(2), default_reference(ur5))


def test_gravity_loads_a_spatial_arms_beam_under_any_gravity(ur5, paper):
    assert gravity_loads_beam(ur5) and not gravity_loads_beam(paper)
    weightless = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("ur5_flexible_forearm"),
                                               n_modes=1, gravity=(0.0, 0.0, 0.0))
    assert not gravity_loads_beam(weightless)
    theta = resolve_end(ur5, UR5_TIP, "goal").theta
    assert np.abs(static_rest(ur5, theta).delta).max() > 1e-5       # m: the forearm sags
    np.testing.assert_array_equal(static_rest(weightless, theta).phi, 0.0)


# ----------------------------------------------------------------------------- paths
A, B, C = np.array([0.3, -0.4, 0.45]), np.array([0.45, 0.25, 0.35]), np.array([0.4, 0.0, 0.4])


def assert_derivatives(path, scale: float) -> None:
    """velocity and acceleration are the time derivatives of position (central differences)."""
    t = np.linspace(0.05, 0.95, 13) * path.duration
    h = 1e-5 * path.duration
    for order in (1, 2):
        numeric = (path.evaluate(t + h)[order - 1] - path.evaluate(t - h)[order - 1]) / (2 * h)
        assert np.max(np.abs(numeric - path.evaluate(t)[order])) < 1e-6 * scale


def test_a_line_in_space_runs_rest_to_rest_between_its_points():
    line = Line(A, B, 1.5)
    assert line.dimension == 3 and line.position(np.linspace(0, 1.5, 7)).shape == (7, 3)
    np.testing.assert_allclose(line.start, A, atol=1e-15)
    np.testing.assert_allclose(line.end, B, atol=1e-15)
    np.testing.assert_allclose(line.velocity(np.array([0.0, 1.5])), 0.0, atol=1e-15)
    middle = line.position(0.75)
    np.testing.assert_allclose(middle, 0.5 * (A + B), atol=1e-15)   # s(1/2) = 1/2
    assert_derivatives(line, np.linalg.norm(B - A))
    assert line.length() == pytest.approx(np.linalg.norm(B - A), rel=1e-9)


def test_an_arc_in_space_lies_on_its_circle_in_the_normals_plane():
    normal = np.array([0.2, -0.3, 1.0])
    arc = CircularArc(C, 0.1, 0.2, 2.0, 1.5, normal=normal)
    points = arc.position(np.linspace(0.0, 1.5, 41)) - C
    unit = normal / np.linalg.norm(normal)
    np.testing.assert_allclose(np.linalg.norm(points, axis=1), 0.1, rtol=1e-14)
    np.testing.assert_allclose(points @ unit, 0.0, atol=1e-15)
    assert arc.length() == pytest.approx(0.1 * 1.8, rel=1e-5)
    assert_derivatives(arc, 0.1)
    # counter-clockwise about the normal: r x v along +n
    assert np.cross(points[10], arc.velocity(0.375)) @ unit > 0.0


def test_an_arc_through_points_in_space_starts_at_its_start():
    start = C + np.array([0.1, 0.0, 0.0])
    end = C + np.array([0.0, 0.05, 0.05])
    arc = CircularArc.through(C, start, end, 1.0)
    np.testing.assert_allclose(arc.start, start, atol=1e-14)
    direction = (arc.end - C) / np.linalg.norm(arc.end - C)
    np.testing.assert_allclose(direction, (end - C) / np.linalg.norm(end - C), atol=1e-12)
    assert arc.end_angle - arc.start_angle == pytest.approx(np.pi / 2, rel=1e-12)


@pytest.mark.parametrize("path", [
    Line(A, B, 1.5),
    CircularArc(C, 0.1, 0.2, 2.0, 1.5, normal=(0.0, 1.0, 1.0)),
    SampledPath(np.linspace(0.0, 1.0, 8), np.random.default_rng(1).uniform(size=(8, 3))),
])
def test_spatial_paths_survive_their_plain_description(path):
    again = path_from_dict(path.to_dict())
    t = np.linspace(0.0, path.duration, 17)
    for a, b in zip(path.evaluate(t), again.evaluate(t)):
        np.testing.assert_allclose(a, b, rtol=1e-15, atol=1e-15)


def test_sampled_and_function_paths_take_three_coordinates():
    sampled = Line(A, B, 1.0)
    t = np.linspace(0.0, 1.0, 11)
    path = SampledPath(t, sampled.position(t))
    assert path.dimension == 3 and path.evaluate(t)[2].shape == (11, 3)
    function = FunctionPath(sampled.position, sampled.velocity, sampled.acceleration, 1.0)
    assert function.dimension == 3
    np.testing.assert_array_equal(function.position(t), sampled.position(t))


@pytest.mark.parametrize("make, match", [
    (lambda: CircularArc(C, 0.1, 0.0, 1.0, 1.0), "normal"),
    (lambda: CircularArc((0.0, 0.0), 0.1, 0.0, 1.0, 1.0, normal=(0, 0, 1)), "normal"),
    (lambda: CircularArc(C, 0.1, 0.0, 1.0, 1.0, normal=(0, 0, 0)), "normal"),
    (lambda: CircularArc.through(C, C + np.array([0.1, 0, 0]), C + np.array([0.2, 0, 0]), 1.0),
     "normal"),
    (lambda: CircularArc.through(C, C + np.array([0.1, 0, 0]), C + np.array([0, 0.1, 0]), 1.0,
                                 normal=(1, 0, 0)), "normal"),
    (lambda: Line(A, A, 1.0), "does not move"),
    (lambda: Line(A, B[:2], 1.0), "line end"),
])
def test_bad_spatial_paths_are_refused(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_a_path_of_the_wrong_dimension_is_refused(ur5, paper):
    with pytest.raises(InputError, match="dimension"):
        pinflex.PathTracking(ur5, CircularArc((1.3, 0.0), 0.1, 0.0, 1.0, 2.0))
    with pytest.raises(InputError, match="dimension"):
        pinflex.PathTracking(paper, Line(A, B, 2.0))


def test_the_tracking_cost_has_z_rows_and_its_gradient(ur5):
    """e (m, 3) and dl/dq = 2 e^T dp_e/dq against central differences."""
    path = Line(A, B, 1.5)
    rng = np.random.default_rng(2)
    theta = resolve_end(ur5, Tip(*A), "start").theta
    x = np.tile(rest_state(ur5, theta), (4, 1)) + 1e-3 * rng.standard_normal((4, ur5.nx))
    t = np.array([0.1, 0.5, 0.9, 1.3])
    term = TipTracking(path)
    data = ur5.create_data()
    points = Evaluation(ur5, data, x, None, t)
    assert term.error(points).shape == (4, 3)
    gradient = term.calc_diff(points).state
    h = 1e-6
    for k in range(ur5.nq):
        step = np.zeros(ur5.nx)
        step[k] = h
        plus = term.calc(Evaluation(ur5, data, x + step, None, t))
        minus = term.calc(Evaluation(ur5, data, x - step, None, t))
        np.testing.assert_allclose(gradient[:, k], (plus - minus) / (2 * h), rtol=1e-5,
                                   atol=1e-9)


def test_the_direct_rows_of_a_spatial_tip_end_are_three(ur5):
    """A tip-to-tip problem's NLP has Z = 3 tip rows at each end, sigma(theta) - p there, and
    its constraint Jacobian (the rest rows' -S included) matches central differences."""
    problem = pinflex.PointToPoint(ur5, Tip(*B), UR5_TIP, 1.5, pinflex.Weights(1e8, 1e-2, 1.0))
    nlp = HermiteSimpson(problem, 2)
    rows = [g for g in nlp.groups if type(g).__name__ == "TipEndRows"]
    assert [g.n_rows for g in rows] == [3, 3]
    z = nlp.initial_guess() + 1e-3 * np.random.default_rng(4).standard_normal(nlp.n_variables)
    x, _ = nlp.split(z)
    values = nlp.constraints(z)
    for group, end, row in zip(rows, (problem.start, problem.goal), (0, -1)):
        np.testing.assert_allclose(values[group.row0:group.row0 + 3],
                                   ur5.rigid_tip(x[row, :ur5.n_joints]) - end.position,
                                   atol=1e-15)
    jacobian = dense_jacobian(nlp, z)
    numeric = central_difference(nlp.constraints, z, 1e-6)
    assert np.max(np.abs(jacobian - numeric)) < 1e-6 * np.max(np.abs(jacobian))


def test_a_joint_start_and_tip_goal_resolve_on_the_panda(panda):
    problem = pinflex.PointToPoint(panda, Joints(*default_reference(panda)), PANDA_TIP, 1.5)
    assert problem.goal.n_multipliers == 3 and within_limits(panda, problem.goal.theta)


# ----------------------------------------------------------------------------- problem files
def spatial_document(**changes: object) -> dict:
    document = {"kind": "point_to_point", "duration": 1.5,
                "arm": {"model": "ur5_flexible_forearm", "n_modes": 1},
                "start": {"tip": [0.45, 0.25, 0.35]}, "goal": {"tip": [0.30, -0.40, 0.45]},
                "weights": {"w_phi": 1e8, "w_tau": 1e-2, "w_v": 1.0}}
    document.update(changes)
    return document


def test_a_problem_file_gives_a_spatial_arm_3d_tips():
    problem = parse_problem(spatial_document())
    np.testing.assert_allclose(problem.goal.position, [0.30, -0.40, 0.45], atol=1e-10)
    assert problem.goal.n_multipliers == 3
    with pytest.raises(InputError, match=r"start\.tip"):
        parse_problem(spatial_document(start={"tip": [0.45, 0.25]}))


def test_a_problem_file_gives_a_spatial_path_3d_points_and_a_normal(tmp_path):
    document = {"kind": "path", "formulation": "elastic", "duration": 1.5,
                "arm": {"model": "ur5_flexible_forearm", "n_modes": 1},
                "path": {"centre": C.tolist(), "radius": 0.1, "start_angle": 0.0,
                         "end_angle": 1.0, "normal": [0.0, 0.0, 1.0]},
                "weights": {"w_phi": 1.0, "w_tau": 1e-2, "w_e": 1e3}}
    problem = parse_problem(document)
    assert problem.path.dimension == 3
    np.testing.assert_allclose(problem.path.normal, [0.0, 0.0, 1.0])
    csv = tmp_path / "path.csv"
    t = np.linspace(0.0, 1.0, 8)
    points = Line(A, B, 1.0).position(t)
    csv.write_text("t,x,y,z\n" + "\n".join(",".join(f"{v:.17g}" for v in (tk, *p))
                                          for tk, p in zip(t, points)))
    document["path"] = {"samples": "path.csv"}
    del document["duration"]
    problem = parse_problem(document, folder=tmp_path)
    np.testing.assert_allclose(problem.path.points, points, rtol=1e-15)
    csv.write_text("t,x,y\n" + "\n".join(f"{tk},0,0" for tk in t))
    with pytest.raises(InputError, match="t,x,y,z"):
        parse_problem(document, folder=tmp_path)


def test_a_spatial_arm_seeds_only_its_own_branch(ur5):
    """The signs of theta_2..theta_N are a planar arm's elbow branches, not a spatial arm's:
    its seeds are the problem's own (``goal_angles`` picks another)."""
    from pinflex.solvers.seeds import branch_candidates

    problem = pinflex.PointToPoint(ur5, Tip(*B), UR5_TIP, 1.5)
    assert problem.goal.angles_free and branch_candidates(problem) == [problem]


def test_a_path_constraint_in_space_has_z_rows(ur5):
    """The rigid tip held on a 3-D line: the goal frees N - Z = 3 joints, the NLP holds Z = 3
    rows at each point after the first, sigma(theta_j) - sigma_d(t_j), with their Jacobian."""
    problem = pinflex.PathConstrained(ur5, Line(B, UR5_TIP.position, 1.5),
                                      pinflex.PathWeights(1e8, 1e-2, 1.0))
    assert problem.goal.free_joints.size == 3
    nlp = HermiteSimpson(problem, 2)
    rows = next(g for g in nlp.groups if type(g).__name__ == "PathRows")
    assert rows.n_rows == 3 * (nlp.n_points - 1)
    z = nlp.initial_guess() + 1e-3 * np.random.default_rng(5).standard_normal(nlp.n_variables)
    x, _ = nlp.split(z)
    expected = np.array([ur5.rigid_tip(theta) for theta in x[1:, :ur5.n_joints]]) \
        - problem.path.position(nlp.times[1:])
    np.testing.assert_allclose(nlp.constraints(z)[rows.row0:rows.row0 + rows.n_rows],
                               expected.ravel(), atol=1e-14)
    jacobian = dense_jacobian(nlp, z)
    numeric = central_difference(nlp.constraints, z, 1e-6)
    assert np.max(np.abs(jacobian - numeric)) < 1e-6 * np.max(np.abs(jacobian))
