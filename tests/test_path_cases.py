"""The paper's example 2, cases 5-8, in both formulations, solved from the default guess at
solve_bvp tol 1e-6.

Slow (several minutes): marked ``slow``; CI runs it, ``pytest -m "not slow"`` skips it.
"""

from __future__ import annotations

import numpy as np
import pytest

import pinflex

pytestmark = pytest.mark.slow

CASES = (5, 6, 7, 8)


@pytest.fixture(scope="module", params=["constrained", "elastic"])
def cases(request) -> dict[int, pinflex.Solution]:
    return {k: pinflex.solve(pinflex.paper_case(k, formulation=request.param)) for k in CASES}


def effort(solution: pinflex.Solution) -> float:
    return float(np.trapezoid(np.sum(solution.tau**2, axis=1), solution.t))


def test_all_four_converge_from_the_default_guess(cases):
    for k, solution in cases.items():
        assert solution.converged, (k, solution.diagnostics)
        refinement = solution.diagnostics["refinement"]
        assert refinement["max_residual"] <= 1e-6 and refinement["bc_residual"] < 1e-8
        assert solution.hamiltonian_variation < 1e-4, k      # dH/dt = dH/dt|explicit


def test_the_constrained_rigid_tip_stays_on_the_path(cases):
    for k, solution in cases.items():
        if isinstance(solution.problem, pinflex.PathConstrained):
            deviation = solution.problem.path_deviation(solution.x, solution.t)
            assert deviation.max() < 1e-8, k


def test_case_7_uses_the_least_torque(cases):
    """In the elastic formulation of all four. In the constrained one of 5-7, and no more than
    case 8 to 1e-6: with the rigid tip on the path one degree of freedom is left, and cases 7
    and 8 reach the same optimum family, whose torque efforts agree to 4e-7 (docs/results.md)."""
    efforts = {k: effort(s) for k, s in cases.items()}
    if isinstance(cases[7].problem, pinflex.PathConstrained):
        assert efforts[7] <= efforts[8] * (1.0 + 1e-6)
        del efforts[8]
    assert min(efforts, key=efforts.get) == 7


def test_cases_5_and_6_have_the_smallest_error_and_deflection(cases):
    """Case 5 (w_e dominant) tracks best and case 6 (w_phi dominant) deflects least. Holding the
    rigid tip on the path makes the elastic error |delta| itself, so in the constrained
    formulation the two weights act as one and cases 5 and 6 tie (within 5 %: their local
    optima differ); the elastic formulation separates them."""
    error = {k: s.metrics()["max_tracking_error_mm"] for k, s in cases.items()}
    deflection = {k: s.max_deflection for k, s in cases.items()}
    if isinstance(cases[5].problem, pinflex.PathConstrained):
        assert max(error[5], error[6]) < 1.05 * min(error[k] for k in (7, 8))
        assert max(deflection[5], deflection[6]) < 1.05 * min(deflection[k] for k in (7, 8))
    else:
        assert min(error, key=error.get) == 5
        assert min(deflection, key=deflection.get) == 6


def test_case_8_stays_within_the_papers_bounds(cases):
    """The paper claims case 8 keeps |tau_i| < 0.06 N m and |e| < 16 mm: both formulations
    confirm it on the converged mesh."""
    metrics = cases[8].metrics()
    assert max(metrics["max_torque_Nm"]) < 0.06
    assert metrics["max_tracking_error_mm"] < 16.0
