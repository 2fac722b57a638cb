"""The generic indirect layer on problems with a closed-form answer."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pinflex import InputError, paper_case
from pinflex.methods.pontryagin import Pontryagin
from pinflex.methods.pontryagin.canonical import CanonicalSystem, OptimalControlProblem, solve_canonical
from pinflex.solvers.refinement import predicted_mesh


class DoubleIntegrator(OptimalControlProblem):
    """min int u^2 dt, s'' = u, rest to rest from s = 0 to s = distance in time T."""

    n_state, n_control = 2, 1

    def __init__(self, distance: float = 1.0, duration: float = 1.0) -> None:
        self.distance, self.duration = distance, duration

    def canonical(self, x, costate, t=None):
        u = -0.5 * costate[:, 1:2]                     # dH/du = 2 u + lambda_v = 0
        f = np.column_stack([x[:, 1], u[:, 0]])
        h_x = np.column_stack([np.zeros(len(x)), costate[:, 0]])
        return u, f, h_x, u[:, 0] ** 2

    def boundary_residual(self, x0, costate0, x1, costate1, parameters):
        return np.array([x0[0], x0[1], x1[0] - self.distance, x1[1]])


class ScalarLQ(OptimalControlProblem):
    """min int q x^2 + r u^2, x' = a x + b u, x(0) = x0, x(T) free (lambda(T) = 0)."""

    n_state, n_control = 1, 1

    def __init__(self, a=0.5, b=1.0, q=2.0, r=0.5, x0=1.0, duration=2.0):
        self.a, self.b, self.q, self.r, self.x0, self.duration = a, b, q, r, x0, duration

    def canonical(self, x, costate, t=None):
        u = -self.b * costate / (2.0 * self.r)
        f = self.a * x + self.b * u
        return u, f, 2.0 * self.q * x + self.a * costate, (self.q * x**2 + self.r * u**2)[:, 0]

    def boundary_residual(self, x0, costate0, x1, costate1, parameters):
        return np.array([x0[0] - self.x0, costate1[0]])


class FreeEndDoubleIntegrator(DoubleIntegrator):
    """The goal position on a line s = c + p (p free): its multiplier is an unknown parameter."""

    n_parameters = 1

    def boundary_residual(self, x0, costate0, x1, costate1, parameters):
        # end constraint s(T) - distance = 0 written through a multiplier: lambda_s(T) = nu,
        # plus the constraint itself and the rest condition; one equation more than n.
        return np.array([x0[0], x0[1], x1[0] - self.distance, x1[1],
                         costate1[0] - parameters[0]])


def test_minimum_effort_rest_to_rest_is_a_cubic():
    problem = DoubleIntegrator(distance=1.0, duration=1.0)
    t = np.linspace(0.0, 1.0, 11)
    result = solve_canonical(problem, t, np.zeros((4, t.size)), tol=1e-8)
    assert result.success, result.describe()
    tt = np.linspace(0, 1, 101)
    y = result.interpolant(tt)
    np.testing.assert_allclose(y[0], 3 * tt**2 - 2 * tt**3, atol=1e-9)
    u = problem.optimal_control(y[:2].T, y[2:].T)[:, 0]
    np.testing.assert_allclose(u, 6 - 12 * tt, atol=1e-8)          # linear control
    np.testing.assert_allclose(problem.hamiltonian(y[:2].T, y[2:].T), -36.0, rtol=1e-8)


def test_unknown_parameter_of_the_boundary_conditions():
    problem = FreeEndDoubleIntegrator(distance=2.0, duration=1.0)
    t = np.linspace(0.0, 1.0, 11)
    result = solve_canonical(problem, t, np.zeros((4, t.size)), parameters=np.zeros(1), tol=1e-8)
    assert result.success, result.describe()
    # lambda_s is constant = -24 d / T^3 for the cubic of distance d
    assert result.parameters[0] == pytest.approx(-48.0, rel=1e-8)


def test_scalar_lq_costate_is_the_riccati_solution():
    problem = ScalarLQ()
    a, b, q, r, duration = problem.a, problem.b, problem.q, problem.r, problem.duration
    riccati = solve_ivp(lambda t, p: -2 * a * p - q + b**2 / r * p**2, (duration, 0.0), [0.0],
                        dense_output=True, rtol=1e-12, atol=1e-14)
    t = np.linspace(0.0, duration, 21)
    result = solve_canonical(problem, t, np.zeros((2, t.size)), tol=1e-9)
    assert result.success, result.describe()
    tt = np.linspace(0.0, duration, 4001)
    x, costate = result.interpolant(tt)
    p = riccati.sol(tt)[0]
    np.testing.assert_allclose(costate, 2.0 * p * x, atol=1e-7)
    # optimal cost P(0) x0^2 against the trapezoid of the running cost
    u = problem.optimal_control(x[:, None], costate[:, None])[:, 0]
    cost = np.trapezoid(q * x**2 + r * u**2, tt)
    assert cost == pytest.approx(p[0] * problem.x0**2, rel=1e-6)


def test_vectorised_jacobian_matches_a_column_by_column_difference():
    problem = ScalarLQ()
    system = CanonicalSystem(problem)
    rng = np.random.default_rng(1)
    y = rng.normal(size=(2, 7))
    jacobian = system.fun_jac(None, y)
    analytic = np.array([[problem.a, -problem.b**2 / (2 * problem.r)],
                         [-2 * problem.q, -problem.a]])
    np.testing.assert_allclose(jacobian, np.repeat(analytic[:, :, None], 7, axis=2), atol=1e-6)


def test_failure_is_reported_with_diagnostics():
    problem = ScalarLQ(duration=6.0)
    t = np.linspace(0.0, 6.0, 3)
    result = solve_canonical(problem, t, np.zeros((2, t.size)), tol=1e-12, max_nodes=5)
    assert not result.success and result.status == 1          # solve_bvp: too many nodes
    assert result.n_nodes >= 3 and result.max_residual > 1e-12


def test_evaluations_shared_among_processes_equal_the_serial_ones(paper_arm):
    problem = Pontryagin(paper_case(4, paper_arm))
    rng = np.random.default_rng(3)
    m = 2 * CanonicalSystem.PARALLEL_EVALUATIONS + 3
    y = 0.2 * rng.normal(size=(2 * problem.n_state, m))
    serial, shared = CanonicalSystem(problem), CanonicalSystem(problem, workers=2)
    try:
        assert shared._start_pool(), "fork is available on Linux"
        rhs = serial.fun(None, y)
        np.testing.assert_allclose(shared.fun(None, y), rhs, rtol=1e-13, atol=1e-13)
        jacobian = shared.fun_jac(None, y)[0]
    finally:
        shared.close()
    expected = serial.fun_jac(None, y)[0]
    nx = problem.n_state
    np.testing.assert_allclose(jacobian[:, nx:], expected[:, nx:], rtol=1e-12, atol=1e-12)
    # the differenced state columns agree to their rounding noise, eps |rhs| / step
    noise = 10 * np.finfo(float).eps * np.abs(rhs).max() / serial.relative_step
    assert np.abs(jacobian[:, :nx] - expected[:, :nx]).max() < noise


def test_predicted_mesh_meets_the_tolerance_in_one_round():
    problem = ScalarLQ(a=3.0, duration=3.0)               # a boundary layer at the end
    t = np.linspace(0.0, problem.duration, 11)
    loose = solve_canonical(problem, t, np.zeros((2, t.size)), tol=1e-3)
    assert loose.success, loose.describe()
    mesh = predicted_mesh(loose.t, loose.residuals, 1e-7)
    assert mesh[0] == 0.0 and mesh[-1] == problem.duration and np.all(np.diff(mesh) > 0)
    tight = solve_canonical(problem, mesh, loose.interpolant(mesh), tol=1e-7)
    assert tight.success and tight.niter == 1, tight.describe()
    assert tight.n_nodes == mesh.size                     # nothing left to refine
    # and it is no finer than what solve_bvp's own halving finds
    halving = solve_canonical(problem, loose.t, loose.y, tol=1e-7)
    assert mesh.size < 2 * halving.n_nodes


def test_strided_jacobian_is_exact_at_its_nodes_and_linear_between(paper_arm):
    """jacobian_stride s: the exact Jacobian at every s-th node and the last, linear in t
    between, and at the midpoints of that mesh (solve_bvp's next call) the mean of each
    interval's two nodes; any other call is evaluated in full."""
    problem = Pontryagin(paper_case(4, paper_arm))
    rng = np.random.default_rng(5)
    t = np.sort(rng.uniform(0.0, 3.0, 11))
    y = 0.2 * rng.normal(size=(2 * problem.n_state, t.size))
    exact = CanonicalSystem(problem).fun_jac(t, y)[0]
    # the differenced columns carry rounding noise eps |rhs| / step that depends on the batch
    noise = 1e-8 * np.abs(exact).max()
    strided = CanonicalSystem(problem, jacobian_stride=4)
    jacobian = strided.fun_jac(t, y)[0]
    np.testing.assert_allclose(jacobian[..., [0, 4, 8, 10]], exact[..., [0, 4, 8, 10]], rtol=0,
                               atol=noise)
    weight = (t[5] - t[4]) / (t[8] - t[4])
    np.testing.assert_allclose(jacobian[..., 5], (1 - weight) * jacobian[..., 4]
                               + weight * jacobian[..., 8], rtol=1e-12, atol=1e-12)
    assert strided.counts.jacobian_nodes == 4 * (problem.n_state + 1)
    middle = t[:-1] + 0.5 * np.diff(t)
    at_middle = strided.fun_jac(middle, 0.5 * (y[:, :-1] + y[:, 1:]))[0]
    np.testing.assert_array_equal(at_middle, 0.5 * (jacobian[..., :-1] + jacobian[..., 1:]))
    assert strided.counts.jacobian_nodes == 4 * (problem.n_state + 1)     # nothing evaluated
    again = strided.fun_jac(middle, y[:, :-1])[0]           # not right after its nodes: in full
    assert strided.counts.jacobian_nodes == 8 * (problem.n_state + 1)
    full = CanonicalSystem(problem).fun_jac(middle, y[:, :-1])[0]
    np.testing.assert_allclose(again[..., [0, 4, 8, 9]], full[..., [0, 4, 8, 9]], rtol=0,
                               atol=noise)


@pytest.mark.parametrize("stride", [0, -2, 1.5, "4", True])
def test_a_bad_jacobian_stride_is_refused(stride):
    with pytest.raises(InputError, match="jacobian_stride must be a positive integer"):
        CanonicalSystem(ScalarLQ(), jacobian_stride=stride)


def test_the_strided_jacobian_changes_newton_not_the_solution():
    """solve_bvp tests the true residuals, so a solve with the strided Jacobian meets the
    same tolerance and lands on the same solution as one with the full Jacobian."""
    problem = ScalarLQ(a=3.0, duration=3.0)
    t = np.linspace(0.0, problem.duration, 41)
    full = solve_canonical(problem, t, np.zeros((2, t.size)), tol=1e-8)
    strided = solve_canonical(problem, t, np.zeros((2, t.size)), tol=1e-8, jacobian_stride=4)
    assert full.success and strided.success, strided.describe()
    assert strided.max_residual < 1e-8
    assert strided.counts.jacobian_nodes < 0.5 * full.counts.jacobian_nodes
    grid = np.linspace(0.0, problem.duration, 301)
    np.testing.assert_allclose(strided.interpolant(grid), full.interpolant(grid), rtol=0,
                               atol=1e-7 * np.abs(full.y).max())
