"""The module paths of pinflex 0.1 (``pinflex.problems``, ``pinflex.solver``, ...), kept for
one release: each is a stand-in that finds a name in the modules it moved to and says where,
with a :class:`DeprecationWarning`. New code imports from ``pinflex`` or the new layout
(docs/architecture.md)."""

from __future__ import annotations

import importlib
import sys
import types
import warnings

#: Old module -> the modules its names moved to, searched in order.
MOVED = {
    "arm": ("pinflex.model.arm",),
    "beam": ("pinflex.model.beam",),
    "description": ("pinflex.model.description",),
    "simulation": ("pinflex.model.simulation",),
    "paths": ("pinflex.ocp.paths", "pinflex.paper.cases"),
    "pmp": ("pinflex.methods.pontryagin.canonical",),
    "problems": ("pinflex.ocp", "pinflex.ocp.weights", "pinflex.paper.cases",
                 "pinflex.io.serialisation", "pinflex.ocp.kinematics"),
    "path_problems": ("pinflex.ocp", "pinflex.paper.cases"),
    "collocation": ("pinflex.methods.direct", "pinflex.results.direct_solution",
                    "pinflex.solvers.direct"),
    "solver": ("pinflex.solvers.strategy", "pinflex.solvers.refinement", "pinflex.solvers.seeds",
               "pinflex.solvers.bvp"),
    "solution": ("pinflex.results.solution", "pinflex.results.measures", "pinflex.paper.cases"),
    "sweeps": ("pinflex.app.sweeps",),
    "cli": ("pinflex.app.cli",),
    "problem_file": ("pinflex.app.problem_file",),
    "plots": ("pinflex.viz.plots",),
    "visualisation": ("pinflex.viz.visualisation",),
    "reproduction": ("pinflex.paper.reproduction",),
}


class MovedModule(types.ModuleType):
    """``pinflex.<old>``: its names from the modules they moved to."""

    def __init__(self, name: str, targets: tuple[str, ...]) -> None:
        super().__init__(f"pinflex.{name}")
        self.__dict__["_targets"] = targets

    def __getattr__(self, attribute: str) -> object:
        if attribute.startswith("__"):
            raise AttributeError(attribute)
        for target in self.__dict__["_targets"]:
            module = importlib.import_module(target)
            if hasattr(module, attribute):
                warnings.warn(f"{self.__name__}.{attribute} moved to {target}.{attribute}; the old "
                              "path goes in the next release", DeprecationWarning, stacklevel=2)
                return getattr(module, attribute)
        raise AttributeError(f"module {self.__name__!r} has no attribute {attribute!r}")

    def __dir__(self) -> list[str]:
        names = set()
        for target in self.__dict__["_targets"]:
            names.update(getattr(importlib.import_module(target), "__all__", ()))
        return sorted(names)


def install() -> None:
    """Register the stand-ins, so that ``import pinflex.problems`` and ``from pinflex.solver
    import solve`` keep working."""
    for name, targets in MOVED.items():
        sys.modules.setdefault(f"pinflex.{name}", MovedModule(name, targets))
