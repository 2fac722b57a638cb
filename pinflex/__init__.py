"""pinflex: dynamics and optimal trajectories of flexible, redundant planar manipulators.

The rigid links come from a URDF through Pinocchio; the flexible last link is an assumed-mode
Euler-Bernoulli beam (:mod:`pinflex.beam`) coupled into B(q) ddq + h(q, dq) = [tau; 0]
(:mod:`pinflex.arm`). See ``MODEL.md`` of the project for the conventions.
"""

from .arm import (
    MODELS_DIR,
    AccelerationControlDerivatives,
    ArmData,
    FlexibleArm,
    bundled_model,
    load_paper_arm,
)
from .beam import EulerBernoulliBeam
from .description import ArmParameters, write_urdf
from .errors import InputError, ModelError, PinflexError
from .simulation import Simulation, simulate

__all__ = [
    "MODELS_DIR",
    "AccelerationControlDerivatives",
    "ArmData",
    "ArmParameters",
    "EulerBernoulliBeam",
    "FlexibleArm",
    "InputError",
    "ModelError",
    "PinflexError",
    "Simulation",
    "bundled_model",
    "load_paper_arm",
    "simulate",
    "write_urdf",
]

__version__ = "0.1.0"
