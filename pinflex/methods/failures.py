"""What ends a method's stage as failed rather than as an error.

A stage (one solve_bvp run, one IPOPT run) is numerical work on iterates that nobody has
checked: on the way to a divergence, a mass matrix or Schur complement turns singular, a
square overflows, the model meets non-finite values and refuses them, or the solve's time limit
passes. Each of those is an answer ("this stage did not converge, and why"), not a crash, so
the method catches exactly these and returns a failed result with the reason. A programming
error is none of them and still raises.
"""

from __future__ import annotations

import numpy as np

from ..errors import NonFiniteError
from .deadline import TimeLimitReached

__all__ = ["STAGE_FAILURES", "IterateDiverged", "judged_arithmetic"]


class IterateDiverged(ArithmeticError):
    """A solver's iterate left the finite numbers."""


#: ArithmeticError holds FloatingPointError, OverflowError, ZeroDivisionError and
#: :class:`IterateDiverged`.
STAGE_FAILURES = (TimeLimitReached, ArithmeticError, np.linalg.LinAlgError, NonFiniteError)


def judged_arithmetic() -> np.errstate:
    """numpy's overflow, invalid and division warnings off: inside a stage the iterates are
    judged (finite, converged) by the method itself, and the warnings on the way to a failed
    stage would only be noise."""
    return np.errstate(over="ignore", invalid="ignore", divide="ignore")
