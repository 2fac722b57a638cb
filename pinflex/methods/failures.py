"""What ends a method's stage as failed rather than as an error.

A stage (one solve_bvp run, one IPOPT run) is numerical work on iterates that nobody has
checked: on the way to a divergence, a mass matrix or Schur complement turns singular, a
square overflows, the model meets non-finite values and refuses them, a mesh grows beyond the
memory its Newton matrix needs, or the solve's time limit passes. Each of those is an answer
("this stage did not converge, and why"), not a crash, so the method catches exactly these and
returns a failed result with the reason. A programming error is none of them and still raises.
"""

from __future__ import annotations

import numpy as np

from ..errors import NonFiniteError
from .deadline import TimeLimitReached

__all__ = ["STAGE_FAILURES", "IterateDiverged", "judged_arithmetic"]


class IterateDiverged(ArithmeticError):
    """A solver's iterate left the finite numbers."""


#: ArithmeticError holds FloatingPointError, OverflowError, ZeroDivisionError and
#: :class:`IterateDiverged`. MemoryError: solve_bvp's sparse LU of its Newton matrix on a mesh
#: grown towards max_nodes (a refinement of the Panda's tip-to-tip motion under its joint-limit
#: barrier, 36 unknowns a node, ran out of memory there): that stage failed, the solve did not.
STAGE_FAILURES = (TimeLimitReached, ArithmeticError, np.linalg.LinAlgError, NonFiniteError,
                  MemoryError)


def judged_arithmetic() -> np.errstate:
    """numpy's overflow, invalid and division warnings off: inside a stage the iterates are
    judged (finite, converged) by the method itself, and the warnings on the way to a failed
    stage would only be noise."""
    return np.errstate(over="ignore", invalid="ignore", divide="ignore")
