"""pinflex: dynamics and optimal trajectories of flexible, redundant planar manipulators.

The rigid links come from a URDF through Pinocchio; the flexible last link is an assumed-mode
Euler-Bernoulli beam (:mod:`pinflex.beam`) coupled into B(q) ddq + h(q, dq) = [tau; 0]
(:mod:`pinflex.arm`). See ``MODEL.md`` of the project for the conventions.
"""

from . import paths
from .arm import (
    MODELS_DIR,
    AccelerationControlDerivatives,
    ArmData,
    FlexibleArm,
    bundled_model,
    load_paper_arm,
)
from .beam import EulerBernoulliBeam
from .collocation import DirectSolution, solve_direct
from .description import ArmParameters, write_urdf
from .errors import ConvergenceWarning, InputError, ModelError, PinflexError
from .path_problems import PathConstrained, PathTracking, PathWeights
from .paths import CircularArc, FunctionPath, SampledPath, TipPath
from .problem_file import read_problem
from .problems import Joints, PointToPoint, Tip, Weights, paper_case
from .simulation import Simulation, simulate
from .solution import Solution, load_solution
from .solver import solve
from .sweeps import SweepResult, sweep
from .visualisation import export_html

__all__ = [
    "MODELS_DIR",
    "AccelerationControlDerivatives",
    "ArmData",
    "ArmParameters",
    "CircularArc",
    "ConvergenceWarning",
    "DirectSolution",
    "EulerBernoulliBeam",
    "FlexibleArm",
    "FunctionPath",
    "InputError",
    "Joints",
    "ModelError",
    "PathConstrained",
    "PathTracking",
    "PathWeights",
    "PinflexError",
    "PointToPoint",
    "SampledPath",
    "Simulation",
    "Solution",
    "SweepResult",
    "Tip",
    "TipPath",
    "Weights",
    "bundled_model",
    "export_html",
    "load_paper_arm",
    "load_solution",
    "paper_case",
    "paths",
    "read_problem",
    "reproduce",
    "simulate",
    "solve",
    "solve_direct",
    "sweep",
    "write_urdf",
]

__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    """``pinflex.reproduce``, imported on first use: it draws, and matplotlib is not imported
    by ``import pinflex``."""
    if name == "reproduce":
        from .reproduction import reproduce

        return reproduce
    raise AttributeError(f"module 'pinflex' has no attribute {name!r}")
