"""pinflex: dynamics and optimal trajectories of flexible, redundant manipulators.

The rigid links come from a URDF through Pinocchio; a flexible link is an assumed-mode
Euler-Bernoulli beam coupled into B(q) ddq + h(q, dq) = [tau; 0] (:mod:`pinflex.model`). A
problem says what is solved, composed of ends, weighted cost terms and constraints
(:mod:`pinflex.ocp`); Pontryagin's principle and direct collocation say how
(:mod:`pinflex.methods`), and :func:`solve` composes them (:mod:`pinflex.solvers`). See
``docs/model.md`` for the physics and ``docs/architecture.md`` for the layers.
"""

from . import _compat
from .errors import (
    ConvergenceWarning,
    InputError,
    MethodUnavailableError,
    ModelError,
    NonFiniteError,
    PinflexError,
    SingularPoseError,
)
from .model.arm import (
    MODELS_DIR,
    AccelerationControlDerivatives,
    ArmData,
    FlexibleArm,
    bundled_model,
    load_paper_arm,
)
from .model.beam import EulerBernoulliBeam
from .model.description import ArmParameters, write_urdf
from .model.simulation import Simulation, simulate
from .ocp import (
    CircularArc,
    CostSum,
    CostTerm,
    Evaluation,
    FunctionPath,
    Joints,
    Line,
    PathConstrained,
    PathTracking,
    PathWeights,
    PointToPoint,
    Problem,
    SampledPath,
    TermDerivatives,
    Tip,
    TipPath,
    Weights,
)
from .paper.cases import paper_case
from .results.direct_solution import DirectSolution
from .results.solution import Solution, load_solution
from .solvers import solve
from .solvers.direct import solve_direct

_compat.install()

__all__ = [
    "MODELS_DIR",
    "AccelerationControlDerivatives",
    "ArmData",
    "ArmParameters",
    "CircularArc",
    "ConvergenceWarning",
    "CostSum",
    "CostTerm",
    "DirectSolution",
    "EulerBernoulliBeam",
    "Evaluation",
    "FlexibleArm",
    "FunctionPath",
    "InputError",
    "Joints",
    "Line",
    "MethodUnavailableError",
    "ModelError",
    "NonFiniteError",
    "PathConstrained",
    "PathTracking",
    "PathWeights",
    "PinflexError",
    "PointToPoint",
    "Problem",
    "SampledPath",
    "Simulation",
    "SingularPoseError",
    "Solution",
    "SweepResult",
    "TermDerivatives",
    "Tip",
    "TipPath",
    "Validation",
    "Weights",
    "bundled_model",
    "export_html",
    "load_paper_arm",
    "load_solution",
    "paper_case",
    "read_problem",
    "reproduce",
    "simulate",
    "solve",
    "solve_direct",
    "sweep",
    "validate",
    "write_urdf",
]

__version__ = "0.1.0"

#: Imported on first use, so that ``import pinflex`` imports neither matplotlib nor meshcat (nor
#: the validation, whose Exudyn is an optional extra).
_LAZY = {"reproduce": "pinflex.paper.reproduction", "sweep": "pinflex.app.sweeps",
         "SweepResult": "pinflex.app.sweeps", "export_html": "pinflex.viz.visualisation",
         "read_problem": "pinflex.app.problem_file", "validate": "pinflex.validation",
         "Validation": "pinflex.validation"}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    if name in _compat.MOVED:
        import sys

        return sys.modules[f"pinflex.{name}"]
    raise AttributeError(f"module 'pinflex' has no attribute {name!r}")
