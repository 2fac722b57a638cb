"""Refinement: from a coarse solution to the final tolerance on predicted meshes.

solve_bvp left to itself refines a mesh by halving the intervals that fail, one Newton solve
per round: from 1e-2 to 1e-6 that is five rounds on ever larger meshes. Instead, the mesh that
meets a tolerance is predicted from the last solve's residuals, which fall as h^3 for its
fourth-order collocation (Kierzenka and Shampine, ACM TOMS 27(3), 2001, section 3)
(:func:`predicted_mesh`): first for an intermediate 0.1 coarse_tol, whose residuals are in the
asymptotic regime, then for ``tol``; each solve then usually needs a single round.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..methods.pontryagin import BVPResult, Pontryagin, rate_scale
from .bvp import solve_from_close
from .records import stage_record

__all__ = ["predicted_mesh", "refine"]

Progress = Callable[[str], None]


def refine(canonical: Pontryagin, coarse: BVPResult, tol: float, coarse_tol: float,
           max_nodes: int, workers: int, say: Progress) -> tuple[BVPResult, list[dict]]:
    """From the coarse solution to ``tol`` in variables scaled by each component's size
    (:func:`pinflex.methods.pontryagin.rate_scale`): (the final result, a record per stage).
    Both solves start from a close guess, with the strided Jacobian
    (:func:`~.bvp.solve_from_close`)."""
    scale = rate_scale(canonical, coarse.t, coarse.y)
    current, stages = coarse, []
    middle = 0.1 * coarse_tol
    if tol < middle:
        current = _refined_solve(canonical, coarse, middle, max_nodes, scale, workers)
        stages.append(stage_record(current))
        say(f"  refinement at tol {middle:g}: {current.describe()}")
        if not current.success:
            current = coarse
    fine = _refined_solve(canonical, current, tol, max_nodes, scale, workers)
    stages.append(stage_record(fine))
    return fine, stages


def _refined_solve(canonical: Pontryagin, start: BVPResult, tol: float, max_nodes: int,
                   scale: np.ndarray, workers: int) -> BVPResult:
    """solve_bvp at ``tol`` from ``start`` on the mesh predicted from its residuals (on its
    own mesh where the prediction exceeds max_nodes)."""
    t = predicted_mesh(start.t, start.residuals, tol, max_nodes=max_nodes)
    t = start.t if t is None else t
    return solve_from_close(canonical, t, start.interpolant(t), start.parameters, tol, max_nodes,
                            scale, workers)


def predicted_mesh(t: np.ndarray, residuals: np.ndarray, tol: float, order: float = 3.0,
                   safety: float = 0.5, max_nodes: int | None = None) -> np.ndarray | None:
    """A mesh on which solve_bvp's residuals should fall below ``tol``: each interval of t
    (m,) with relative residual r_i (m - 1,) split evenly into ceil((r_i / (safety tol))^(1/
    order)) parts, the residual of its collocation falling as h^order. None where that mesh
    would exceed ``max_nodes`` (a tol far below what the residuals allow)."""
    with np.errstate(over="ignore"):
        parts = np.maximum(1.0, np.ceil((residuals / (safety * tol)) ** (1.0 / order)))
    if max_nodes is not None and not parts.sum() + 1 <= max_nodes:     # inf and nan too
        return None
    parts = parts.astype(int)
    pieces = [np.linspace(a, b, k + 1)[:-1] for a, b, k in zip(t[:-1], t[1:], parts)]
    return np.concatenate([*pieces, t[-1:]])
