"""The weight sets of a sweep and their chains of neighbours: a grid's rows along its last axis,
or a list's nearest-neighbour tour in log-weight space cut into pieces."""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence

import numpy as np

from ...errors import InputError
from ...model.checks import is_number
from ...ocp.problem import Problem


def weight_points(problem: Problem, weights: Sequence | Mapping[str, Sequence[float]],
                  chain_length: int = 5) -> tuple[list[dict], list[list[int]]]:
    """The weight sets as dicts and their chains (lists of indices, neighbours in order)."""
    kind = problem.weights_type
    # dataclasses.fields: the weights themselves, not a ClassVar such as Weights.TERMS
    names = ([f.name for f in dataclasses.fields(kind)] if kind is not None
             else list(problem.costs.weights))
    base = dict(vars(problem.weights) if kind is not None else problem.weights)
    if isinstance(weights, Mapping):
        kind_name = kind.__name__ if kind is not None else "the problem"
        points, chains = _grid_points(weights, names, base, kind_name)
    elif isinstance(weights, Sequence) and not isinstance(weights, str):
        points = _listed_points(problem, weights, base)
        chains = _list_chains(points, chain_length)
    else:
        raise InputError("weights must be a list of weight sets or a dict of weight name "
                         f"to values, got {type(weights).__name__}")
    points = [{name: float(value) if isinstance(value, int | float) else value
               for name, value in point.items()} for point in points]
    for point in points:  # checks each value (InputError naming the weight)
        _with_weights(problem, point)
    keys = [tuple(p.values()) for p in points]
    if len(set(keys)) != len(keys):
        raise InputError("the same weight set is given more than once")
    return points, chains


def _grid_points(weights: Mapping[str, Sequence[float]], names: list[str], base: dict,
                 kind_name: str) -> tuple[list[dict], list[list[int]]]:
    """A grid's points in ``itertools.product`` order (the last name fastest) and its rows."""
    if not weights:
        raise InputError("the weight grid is empty")
    axes = {}
    for name, values in weights.items():
        if name not in names:
            raise InputError(f"{kind_name} has no weight {name!r}; its weights are "
                             f"{', '.join(names)}")
        if isinstance(values, np.ndarray):
            values = values.ravel().tolist()
        flat = values if isinstance(values, Sequence) and not isinstance(values, str) else [values]
        if not all(map(is_number, flat)):
            raise InputError(f"the values of {name} must be a list of numbers, got {values!r}")
        values = [float(v) for v in flat]
        if not values:
            raise InputError(f"no values given for {name}")
        axes[name] = [float(v) for v in values]
    points = [dict(base, **dict(zip(axes, combination)))
              for combination in itertools.product(*axes.values())]
    row = len(list(axes.values())[-1])
    chains = [list(range(k, k + row)) for k in range(0, len(points), row)]
    return points, chains


def _listed_points(problem: Problem, weights: Sequence, base: dict) -> list[dict]:
    """A list's weight sets as dicts: the problem's weight set type, or (a problem without
    one) ``{term: weight}`` dicts over the problem's own weights."""
    if not weights:
        raise InputError("the list of weight sets is empty")
    kind = problem.weights_type
    points = []
    for w in weights:
        if kind is None and isinstance(w, Mapping):
            points.append(dict(base, **w))
            continue
        if kind is None or not isinstance(w, kind):
            expected = "{term: weight} dicts" if kind is None else f"pinflex.{kind.__name__}"
            raise InputError(f"this {type(problem).__name__} problem takes {expected} "
                             f"weights, got {w!r}")
        points.append(dict(vars(w)))
    return points


def _list_chains(points: list[dict], chain_length: int) -> list[list[int]]:
    """A greedy nearest-neighbour tour of the points in log-weight space (log(w + 1e-12)), from
    the first, cut into chains of at most ``chain_length``."""
    z = np.log(np.array([list(p.values()) for p in points]) + 1e-12)
    left = list(range(1, len(points)))
    tour = [0]
    while left:
        d = np.linalg.norm(z[left] - z[tour[-1]], axis=1)
        tour.append(left.pop(int(np.argmin(d))))
    n_chains = math.ceil(len(tour) / chain_length)
    size = math.ceil(len(tour) / n_chains)
    return [tour[k:k + size] for k in range(0, len(tour), size)]


def chains_of(chains: list[list[int]], index: int) -> int:
    """The number of the chain holding point ``index``."""
    return next(k for k, chain in enumerate(chains) if index in chain)


def _with_weights(problem: Problem, weights: dict) -> Problem:
    """``problem`` with the weights of a point: by the names of its weight set, or of its
    terms."""
    kind = problem.weights_type
    return problem.with_weights(kind(**weights) if kind is not None else weights)


def _key(weights: dict) -> tuple:
    return tuple(sorted((name, float(value)) for name, value in weights.items()))
