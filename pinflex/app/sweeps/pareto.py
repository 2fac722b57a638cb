"""The Pareto set: the points that no other point beats in every objective (all minimised)."""

from __future__ import annotations

import numpy as np

from ...errors import InputError


def pareto_front(values: np.ndarray) -> np.ndarray:
    """Which rows of ``values`` (n, k) are non-dominated, all k objectives minimised: row i is
    dominated if some row is <= in every objective and < in one. Rows with a NaN are never in
    the front (and dominate nothing). Returns a boolean mask (n,); equal rows are all kept."""
    values = np.asarray(values, dtype=float)
    if values.ndim != 2:
        raise InputError(f"pareto_front takes an (n, k) array, got shape {values.shape}")
    finite = np.all(np.isfinite(values), axis=1)
    front = finite.copy()
    for i in np.flatnonzero(finite):
        others = values[finite]
        dominated = np.any(np.all(others <= values[i], axis=1) & np.any(others < values[i], axis=1))
        front[i] = not dominated
    return front


def _pareto(records: list[dict], objectives: tuple[str, ...]) -> list[int]:
    """The Pareto set of the converged records, as their ``index``."""
    values = np.array([[r["metrics"].get(name, np.nan) if r["status"] == "converged" else np.nan
                        for name in objectives] for r in records], dtype=float).reshape(
        len(records), len(objectives))
    mask = pareto_front(values) if records else np.zeros(0, dtype=bool)
    return [records[k]["index"] for k in np.flatnonzero(mask)]
