"""Rest under gravity (issue 14, item 1): the static deflection phi_s(theta), its slope and the
holding torque (pinflex.ocp.statics), the ends that sit there, the deflection cost's two
measures, and the guesses and files that carry them. The solves are in test_rest.py."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import central_difference

import pinflex
from pinflex import InputError, Joints, ModelError, PointToPoint, Tip, Weights
from pinflex.app.problem_file import read_problem
from pinflex.io.serialisation import problem_from_dict, problem_to_dict
from pinflex.methods.direct import HermiteSimpson
from pinflex.methods.guesses import initial_guess
from pinflex.ocp import Evaluation, TipDeflection
from pinflex.ocp.statics import holding_torque, rest_state, static_deflection, static_rest

VERTICAL = pinflex.bundled_model("two_link_vertical")
THREE_LINK = (Path(__file__).parents[1] / "examples" / "three_link_vertical.toml").read_text()


def three_link_vertical(folder: Path, n_modes: int | None = None) -> pinflex.FlexibleArm:
    """A 3-link arm of our own in a vertical plane (gravity along -y), a steel forearm (two
    modes, or ``n_modes``)."""
    table = folder / "three_link_vertical.toml"
    table.write_text(THREE_LINK)
    urdf = pinflex.write_urdf(pinflex.ArmParameters.from_toml(table), folder / "arm.urdf")
    return pinflex.FlexibleArm.from_urdf(urdf, n_modes=n_modes)


@pytest.fixture(scope="module")
def vertical() -> pinflex.FlexibleArm:
    return pinflex.FlexibleArm.from_urdf(VERTICAL)


@pytest.fixture(scope="module")
def three_link(tmp_path_factory: pytest.TempPathFactory) -> pinflex.FlexibleArm:
    return three_link_vertical(tmp_path_factory.mktemp("three_link"))


# ------------------------------------------------------------------ phi_s, S and tau_s
@pytest.mark.parametrize("theta", [(-0.5, 0.3), (0.2, 0.6), (1.3, -2.9)])
def test_static_deflection_is_the_closed_form_of_one_flexible_link(vertical, theta):
    """K phi_s = a (R_N^T g)_y (docs/model.md, section 3), R_N the last link's rotation by the
    sum of the angles."""
    theta = np.array(theta)
    alpha = theta.sum()
    g = vertical.gravity
    along_y = -np.sin(alpha) * g[0] + np.cos(alpha) * g[1]
    expected = np.linalg.solve(vertical.beam.stiffness, vertical.beam.a * along_y)
    assert np.max(np.abs(static_deflection(vertical, theta) - expected)) < 1e-12 * np.max(
        np.abs(expected))


def test_the_slope_of_the_static_deflection_matches_differences(three_link, rng):
    theta = rng.uniform(-1.5, 1.5, (4, 3))
    rest = static_rest(three_link, theta)
    for k in range(len(theta)):
        numeric = central_difference(lambda q: static_deflection(three_link, q), theta[k], 1e-6)
        assert np.max(np.abs(rest.slope[k] - numeric)) < 1e-7 * np.max(np.abs(numeric))
        assert np.allclose(rest.phi[k], static_deflection(three_link, theta[k]), rtol=0,
                           atol=1e-18)


def test_the_rest_state_is_an_equilibrium_under_the_holding_torque(three_link, rng):
    """h_phi = 0 there: with tau_s every acceleration vanishes (forward dynamics), and tau_s is
    the joint rows' remainder (R2 at u = 0, the modal accelerations R1 zero)."""
    for theta in rng.uniform(-2.0, 2.0, (3, 3)):
        x = rest_state(three_link, theta)
        tau = holding_torque(three_link, theta)
        ddq = three_link.forward_dynamics(x[:three_link.nq], np.zeros(three_link.nq), tau)
        assert np.max(np.abs(ddq)) < 1e-10
        ddphi, _ = three_link.acceleration_control(x, np.zeros(3))
        assert np.max(np.abs(ddphi)) < 1e-9
        assert np.max(np.abs(tau)) > 1.0                # gravity needs holding


def test_undeformed_rest_is_not_an_equilibrium_under_gravity(vertical):
    """What the ends used to fix: at phi = 0 the modal accelerations are of the order of g."""
    x = np.zeros(vertical.nx)
    x[:2] = (0.2, 0.6)
    assert np.max(np.abs(vertical.acceleration_control(x, np.zeros(2))[0])) > 1.0


def test_no_gravity_in_the_plane_no_static_deflection(paper_arm):
    rest = static_rest(paper_arm, np.array([[0.3, -0.4, 0.9]]))
    assert not rest.phi.any() and not rest.slope.any()
    assert np.max(np.abs(holding_torque(paper_arm, np.array([0.3, -0.4, 0.9])))) < 1e-15


class SpringArm:
    """A stand-in for an arm with one joint and one mode whose modal rows at rest are nonlinear,
    R1 = -(phi + c phi^3 - sin theta) (c = 1: a hardening spring, one root; c = None: R1 =
    -(1 + phi^2), no root), as a chain with a joint on the deformed tip has them."""

    n_joints, n_modes, nq, nx = 1, 1, 2, 4
    is_planar = True
    gravity = np.array([0.0, -9.81, 0.0])
    deflection_matrix = np.ones((1, 1))

    def __init__(self, c: float | None) -> None:
        self.c = c

    def acceleration_control_derivatives_batch(self, x, u, data=None):
        theta, phi = x[:, 0], x[:, 1]
        dx = np.zeros((len(x), 1, 4))
        if self.c is None:
            ddphi = -(1.0 + phi**2)
            dx[:, 0, 1] = -2.0 * phi
        else:
            ddphi = -(phi + self.c * phi**3 - np.sin(theta))
            dx[:, 0, 0] = np.cos(theta)
            dx[:, 0, 1] = -(1.0 + 3.0 * self.c * phi**2)
        return SimpleNamespace(ddphi=ddphi[:, None], ddphi_dx=dx)


def test_newton_takes_nonlinear_modal_rows():
    arm = SpringArm(1.0)
    theta = np.array([[0.4], [1.2], [-2.0]])
    rest = static_rest(arm, theta)
    phi = rest.phi[:, 0]
    assert np.max(np.abs(phi + phi**3 - np.sin(theta[:, 0]))) < 1e-15
    for k in range(3):
        numeric = central_difference(lambda q: static_deflection(arm, q), theta[k], 1e-6)
        assert abs(rest.slope[k, 0, 0] - numeric[0, 0]) < 1e-8


def test_a_static_deflection_that_does_not_converge_is_refused():
    with pytest.raises(ModelError, match=r"static deflection.*did not converge in 30 Newton"):
        static_deflection(SpringArm(None), np.array([0.1]))


# ------------------------------------------------------------------ the ends
def tip_goal_problem(arm: pinflex.FlexibleArm, **options) -> PointToPoint:
    goal = np.array([-0.3, 0.5, 0.7])
    return PointToPoint(arm, Joints(-1.0, 0.6, 0.4), Tip(*arm.rigid_tip(goal)), 2.0,
                        goal_angles=goal, **options)


def test_the_ends_conditions_hold_at_the_rest_state_only(three_link, rng):
    """A joint end's 2n residuals vanish at [theta, phi_s, 0, 0] and not at the undeformed
    state; a tip end's transversality is lambda_theta + S^T lambda_phi = zeta^T nu."""
    problem = tip_goal_problem(three_link)
    data = three_link.create_data()
    start, goal = problem.start, problem.goal
    x = rest_state(three_link, start.theta)
    assert np.max(np.abs(start.conditions(three_link, data, x, np.zeros(10), np.zeros(0)))) < 1e-15
    undeformed = x.copy()
    undeformed[3:5] = 0.0
    assert np.max(np.abs(start.conditions(three_link, data, undeformed, np.zeros(10),
                                          np.zeros(0)))) > 1e-4
    x = rest_state(three_link, goal.theta)
    nu = rng.standard_normal(2)
    costate = rng.standard_normal(10)
    slope = static_rest(three_link, goal.theta).slope[0]
    costate[:3] = three_link.tip_jacobian(goal.theta).T @ nu - slope.T @ costate[3:5]
    residual = goal.conditions(three_link, data, x, costate, nu)
    assert residual.shape == (12,) and np.max(np.abs(residual)) < 1e-12
    costate[:3] += slope.T @ costate[3:5]           # the paper's lambda_theta = zeta^T nu
    assert np.max(np.abs(goal.conditions(three_link, data, x, costate, nu))) > 1e-6


def test_the_guess_starts_and_ends_at_rest(three_link):
    """The quintic guess carries the beam quasi-statically, phi = phi_s(theta(t)), so both ends
    of the guess meet the ends' conditions."""
    problem = tip_goal_problem(three_link)
    t, y, _ = initial_guess(problem, 801)
    data = three_link.create_data()
    for end, k in ((problem.start, 0), (problem.goal, -1)):
        x = y[:10, k]
        assert np.max(np.abs(x[3:5] - static_deflection(three_link, x[:3]))) < 1e-15
        assert np.max(np.abs(end.conditions(three_link, data, x, np.zeros(10), np.zeros(
            end.n_multipliers))[:7])) < 1e-12
    # phi' = S theta' along the guess, by differences
    numeric = np.gradient(y[3:5], t, axis=1)
    assert np.max(np.abs(y[8:10, 1:-1] - numeric[:, 1:-1])) < 1e-4 * np.max(np.abs(y[8:10]))


def test_the_direct_rest_rows_and_their_derivatives(three_link, rng):
    """A free end under gravity gets M rows phi - phi_s(theta); the NLP's Jacobian, gradient and
    Hessian with them match differences (the dynamic deflection cost's gradient in theta too)."""
    from test_collocation import dense_jacobian

    nlp = HermiteSimpson(tip_goal_problem(three_link, weights=Weights(1e3, 1.0, 1.0)), 3)
    assert [type(g).__name__ for g in nlp.groups] == ["Defects", "TipEndRows", "RestRows"]
    z = nlp.initial_guess() + 0.01 * rng.standard_normal(nlp.n_variables)
    assert np.max(np.abs(nlp.objective_gradient(z) - central_difference(
        nlp.objective, z, 1e-6)[0])) < 1e-7 * np.max(np.abs(nlp.objective_gradient(z)))
    jacobian = dense_jacobian(nlp, z)
    numeric = central_difference(nlp.constraints, z, 1e-6)
    assert np.max(np.abs(jacobian - numeric)) < 1e-7 * np.max(np.abs(jacobian))
    multipliers = rng.standard_normal(nlp.n_constraints)
    upper = sp.coo_matrix((nlp.lagrangian_hessian(z, 0.7, multipliers),
                           (nlp.hessian_rows, nlp.hessian_cols)), shape=(nlp.n_variables,) * 2)
    hessian = upper.toarray() + np.triu(upper.toarray(), 1).T
    numeric = central_difference(lambda w: 0.7 * nlp.objective_gradient(w)
                                 + dense_jacobian(nlp, w).T @ multipliers, z, 1e-5)
    assert np.max(np.abs(hessian - numeric)) < 1e-6 * np.max(np.abs(numeric))
    rows = nlp.groups[-1]
    goal = z.reshape(nlp.n_points, nlp.width)[-1]
    assert np.allclose(nlp.constraints(z)[rows.row0:], goal[3:5] - static_deflection(
        three_link, goal[:3]), rtol=0, atol=1e-15)


# ------------------------------------------------------------------ the deflection cost
@pytest.mark.parametrize("measure", ["dynamic", "total"])
def test_the_deflection_measures_and_their_gradients(three_link, rng, measure):
    x = np.zeros((5, three_link.nx))
    x[:, :3] = rng.uniform(-1.5, 1.5, (5, 3))
    x[:, 3:5] = rng.normal(0.0, 0.01, (5, 2))
    x[:, 5:] = rng.normal(0.0, 0.5, (5, 5))
    term = TipDeflection(measure)
    data = three_link.create_data()

    def value(state: np.ndarray) -> np.ndarray:
        return term.calc(Evaluation(three_link, data, state[None], None, None))

    derivatives = term.calc_diff(Evaluation(three_link, data, x, None, None))
    for k in range(5):
        delta = x[k, 3:5].sum()
        static = static_deflection(three_link, x[k, :3]).sum() if measure == "dynamic" else 0.0
        assert abs(derivatives.value[k] - (delta - static) ** 2) < 1e-15
        numeric = central_difference(value, x[k], 1e-7)[0]
        assert np.max(np.abs(derivatives.state[k] - numeric)) < 1e-7 * np.max(np.abs(numeric))
    at_rest = np.array([rest_state(three_link, q) for q in x[:, :3]])
    rest_values = term.calc(Evaluation(three_link, data, at_rest, None, None))
    assert (np.max(rest_values) < 1e-30) == (measure == "dynamic")


def test_the_two_measures_are_one_without_in_plane_gravity(paper_arm, rng):
    x = np.zeros((4, paper_arm.nx))
    x[:, :3] = rng.uniform(-1.0, 1.0, (4, 3))
    x[:, 3:5] = rng.normal(0.0, 0.01, (4, 2))
    points = Evaluation(paper_arm, paper_arm.create_data(), x, None, None)
    dynamic, total = TipDeflection("dynamic").calc_diff(points), TipDeflection("total").calc_diff(
        points)
    assert np.array_equal(dynamic.value, total.value)
    assert np.array_equal(dynamic.state, total.state)


def test_the_measure_is_a_keyword_a_file_key_and_travels(vertical, tmp_path):
    problem = PointToPoint(vertical, Joints(-0.5, 0.3), Joints(0.2, 0.6), 2.0)
    assert problem.deflection_measure == "dynamic"
    total = PointToPoint(vertical, Joints(-0.5, 0.3), Joints(0.2, 0.6), 2.0,
                         deflection_measure="total")
    assert problem_from_dict(problem_to_dict(total)).deflection_measure == "total"
    assert problem_from_dict(problem_to_dict(problem)).deflection_measure == "dynamic"
    body = ('duration = 2.0\nstart = { joints = [-0.5, 0.3] }\ngoal = { joints = [0.2, 0.6] }\n'
            'deflection_measure = "{}"\n[arm]\nmodel = "two_link_vertical"\n'
            '[weights]\nw_phi = 1.0\nw_tau = 1.0\nw_v = 1.0\n')
    path = tmp_path / "p.toml"
    path.write_text(body.replace("{}", "total"))
    assert read_problem(path).deflection_measure == "total"
    path.write_text(body.replace("{}", "static"))
    with pytest.raises(InputError, match="'deflection_measure' must be one of"):
        read_problem(path)
    with pytest.raises(InputError, match="deflection measure must be one of"):
        TipDeflection("undeformed")
