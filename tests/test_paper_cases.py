"""The paper's example 1, cases 1-4, solved from the default guess at solve_bvp tol 1e-6.

Slow (a few minutes): marked ``slow``; CI runs it, ``pytest -m "not slow"`` skips it.
"""

from __future__ import annotations

import numpy as np
import pytest

import pinflex

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cases(paper_solutions) -> dict[int, pinflex.Solution]:
    return paper_solutions


def test_all_four_converge_from_the_default_guess(cases):
    for k, solution in cases.items():
        assert solution.converged, (k, solution.diagnostics)
        refinement = solution.diagnostics["refinement"]
        assert refinement["max_residual"] <= 1e-6 and refinement["bc_residual"] < 1e-8


def test_the_dominant_term_carries_most_of_the_cost(cases):
    for k, term in ((1, "deflection"), (2, "torque"), (3, "speed")):
        terms = cases[k].cost_terms
        assert terms[term] > 0.5 * cases[k].cost, (k, terms)


def test_case_1_has_the_smallest_peak_deflection(cases):
    peaks = {k: s.max_deflection for k, s in cases.items()}
    assert min(peaks, key=peaks.get) == 1


def test_case_2_uses_the_least_torque(cases):
    effort = {k: np.trapezoid(np.sum(s.tau**2, axis=1), s.t) for k, s in cases.items()}
    assert min(effort, key=effort.get) == 2


def test_case_3_is_the_slowest_with_nearly_constant_speeds(cases):
    travel = {k: np.trapezoid(np.sum(s.dtheta**2, axis=1), s.t) for k, s in cases.items()}
    assert min(travel, key=travel.get) == 3
    s = cases[3]
    middle = (s.t > 0.5) & (s.t < 2.5)
    speed = np.linalg.norm(s.dtheta[middle], axis=1)
    assert np.std(speed) < 0.1 * np.mean(speed)


def test_deflection_peaks_near_the_ends_whatever_the_weights(cases):
    for solution in cases.values():
        first, second = solution.deflection_peaks()
        assert 0.03 < first < 0.25 and 2.75 < second < 2.97


def test_hamiltonian_is_constant_on_case_4(cases):
    assert cases[4].hamiltonian_variation < 1e-4
