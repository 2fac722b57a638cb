"""The module paths and problem methods of pinflex 0.1 still work for one release, each with a
DeprecationWarning naming the new place."""

from __future__ import annotations

import numpy as np
import pytest

import pinflex
from pinflex.methods.pontryagin import Pontryagin


@pytest.mark.parametrize("old, name, new", [
    ("pinflex.problems", "PAPER_WEIGHTS", "pinflex.paper.cases"),
    ("pinflex.problems", "PointToPoint", "pinflex.ocp"),
    ("pinflex.path_problems", "PathWeights", "pinflex.ocp"),
    ("pinflex.pmp", "CanonicalSystem", "pinflex.methods.pontryagin.canonical"),
    ("pinflex.solver", "solve", "pinflex.solvers.strategy"),
    ("pinflex.solver", "predicted_mesh", "pinflex.solvers.refinement"),
    ("pinflex.collocation", "HermiteSimpson", "pinflex.methods.direct"),
    ("pinflex.collocation", "DirectSolution", "pinflex.results.direct_solution"),
    ("pinflex.solution", "load_solution", "pinflex.results.solution"),
    ("pinflex.arm", "FlexibleArm", "pinflex.model.arm"),
])
def test_an_old_path_finds_the_name_where_it_moved(old, name, new):
    import importlib

    module = importlib.import_module(old)
    with pytest.warns(DeprecationWarning, match=new):
        found = getattr(module, name)
    assert found is getattr(importlib.import_module(new), name)
    with pytest.raises(AttributeError):
        module.no_such_name  # noqa: B018


def test_a_problems_old_methods_delegate_to_its_canonical_system(one_mode_arm):
    problem = pinflex.paper_case(4, one_mode_arm)
    x, costate = np.full((2, 8), 0.01), np.full((2, 8), 0.02)
    with pytest.warns(DeprecationWarning, match="Pontryagin"):
        old = problem.canonical(x, costate)
    for a, b in zip(old, Pontryagin(problem).canonical(x, costate)):
        np.testing.assert_array_equal(a, b)
    with pytest.warns(DeprecationWarning, match="problem_to_dict"):
        assert problem.to_dict()["kind"] == "point_to_point"
    with pytest.raises(AttributeError):
        problem.no_such_method  # noqa: B018


def test_the_old_paths_module_and_a_problems_old_helpers(one_mode_arm):
    import pinflex.paths

    with pytest.warns(DeprecationWarning, match="pinflex.paper.cases"):
        arc = pinflex.paths.paper_path()
    with pytest.warns(DeprecationWarning, match="pinflex.ocp.paths"):
        assert isinstance(arc, pinflex.paths.CircularArc)
    problem = pinflex.paper_case(4, one_mode_arm)
    with pytest.warns(DeprecationWarning, match="branch_candidates"):
        assert len(problem.branch_problems()) == 4
    with pytest.warns(DeprecationWarning, match="initial_guess"):
        assert problem.initial_guess(11)[1].shape == (16, 11)
    with pytest.warns(DeprecationWarning):
        description = problem.to_dict()
    with pytest.warns(DeprecationWarning, match="problem_from_dict"):
        assert pinflex.PointToPoint.from_dict(description).weights == problem.weights
    constrained = pinflex.paper_case(8, one_mode_arm)
    with pytest.warns(DeprecationWarning, match="Pontryagin"):
        assert constrained.epsilon == Pontryagin(constrained).minimiser.epsilon > 0.0
