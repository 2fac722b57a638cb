"""The layers of docs/architecture.md hold: no layer imports one above it, the methods never
ask which kind of problem they have, problems travel as they are."""

from __future__ import annotations

import ast
import importlib.util
import pickle
from pathlib import Path

import numpy as np
import pytest

import pinflex
from pinflex.methods.pontryagin import Pontryagin

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("import_graph", ROOT / "scripts" / "import_graph.py")
import_graph = importlib.util.module_from_spec(spec)
spec.loader.exec_module(import_graph)

#: The problem kinds: names the methods must not test for or import.
KINDS = {"PointToPoint", "PathTracking", "PathConstrained"}
KIND_MODULES = {"pinflex.ocp.point_to_point", "pinflex.ocp.path_tracking",
                "pinflex.ocp.path_constrained"}


def test_no_layer_imports_one_above_it():
    edges = import_graph.graph()
    assert set(map(import_graph.layer, edges)) <= set(import_graph.LAYERS) | set(
        import_graph.OUTSIDE)
    assert import_graph.violations(edges) == []


@pytest.mark.parametrize("layer", ["methods", "solvers"])
def test_the_methods_never_test_or_import_a_problem_kind(layer):
    for path in sorted((ROOT / "pinflex" / layer).rglob("*.py")):
        tree = ast.parse(path.read_text())
        names = {node.id for node in ast.walk(tree) if isinstance(node, ast.Name)}
        names |= {alias.name for node in ast.walk(tree)
                  if isinstance(node, ast.ImportFrom) for alias in node.names}
        assert not names & KINDS, path
        assert not import_graph.module_imports(path) & KIND_MODULES, path


def test_a_problem_pickles_and_holds_no_buffers(one_mode_arm):
    problem = pinflex.paper_case(8, one_mode_arm).with_cost("speed", 0.5, pinflex.ocp.JointSpeed())
    assert not any(isinstance(value, pinflex.ArmData) for value in vars(problem).values())
    copy = pickle.loads(pickle.dumps(problem))
    rng = np.random.default_rng(1)
    x, costate = rng.normal(0.0, 0.1, (4, 8)), rng.normal(0.0, 0.05, (4, 8))
    t = np.linspace(0.5, 2.5, 4)
    for a, b in zip(Pontryagin(problem).canonical(x, costate, t),
                    Pontryagin(copy).canonical(x, costate, t)):
        np.testing.assert_array_equal(a, b)
