"""The strategy that turns a problem into a converged solution: seeds, continuation, direct
fallback and refinement (:func:`solve`)."""

from .strategy import solve

__all__ = ["solve"]
