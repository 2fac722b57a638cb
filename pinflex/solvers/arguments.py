"""The keyword arguments of :func:`pinflex.solve` and :func:`pinflex.solve_direct`, checked
before any work: each a number, count or flag of the right kind (numpy scalars accepted),
returned as the Python int or float the solvers compute with, or an
:class:`~pinflex.errors.InputError` naming it. (What they mean is checked where they are used:
the problem by the transcriptions, the mesh's node times by the collocation.)"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model.checks import callable_or_none, count, flag, fraction, positive, real_array

__all__ = ["SMALLEST_TOL", "direct_keywords", "solve_keywords"]

#: solve_bvp raises a smaller tol to this itself (with a warning): 100 machine epsilons.
SMALLEST_TOL = 100 * float(np.finfo(float).eps)


def solve_keywords(tol: object, coarse_tol: object, max_nodes: object, coarse_max_nodes: object,
                   workers: object, branches: object, fallback: object, progress: object,
                   seed: object, time_limit: object
                   ) -> tuple[float, float, int, int, int | None, str, float | None]:
    """(tol, coarse_tol, max_nodes, coarse_max_nodes, workers, seed, time_limit) of
    :func:`pinflex.solve`: tolerances in (0, 1), mesh sizes of at least 2 nodes, workers >= 1
    or None, seed "direct" (None) or "branches", time_limit > 0 s or None; ``branches`` and
    ``fallback`` True or False, ``progress`` a callable or None."""
    flag(branches, "branches")
    flag(fallback, "fallback")
    callable_or_none(progress, "progress", "(message: str) -> None")
    seed = "direct" if seed is None else seed
    if seed not in ("branches", "direct"):
        raise InputError(f"seed must be 'branches' or 'direct', got {seed!r}")
    tol = fraction(tol, "tol")
    if tol < SMALLEST_TOL:
        raise InputError(f"tol = {tol:g} is below what solve_bvp resolves in double precision "
                         f"(100 machine epsilons, {SMALLEST_TOL:.3g})")
    return (tol, fraction(coarse_tol, "coarse_tol"),
            count(max_nodes, "max_nodes", 2), count(coarse_max_nodes, "coarse_max_nodes", 2),
            None if workers is None else count(workers, "workers"), seed,
            None if time_limit is None else positive(time_limit, "time_limit", "s", "time"))


def direct_keywords(mesh: object, tol: object, max_iterations: object, tracking_limit: object,
                    verbose: object) -> tuple[int | np.ndarray, float, int, float | None]:
    """(mesh, tol, max_iterations, tracking_limit) of :func:`pinflex.solve_direct`: ``mesh``
    a number of intervals (>= 2) or an array of node times (s), ``tol`` in (0, 1),
    ``max_iterations`` >= 1, ``tracking_limit`` a positive distance (m) or None; ``verbose``
    True or False."""
    flag(verbose, "verbose")
    if np.ndim(mesh) == 0:
        mesh = count(mesh, "mesh (the number of intervals)", 2)
    else:
        mesh = real_array(mesh, "mesh (the node times, s)")
    return (mesh, fraction(tol, "tol"), count(max_iterations, "max_iterations"),
            None if tracking_limit is None else positive(tracking_limit, "tracking_limit", "m",
                                                         "distance"))
