"""Checks of the API's arguments, shared by every public entry: numbers, counts, flags, arrays.

Each checker returns the value in the type pinflex computes with (float, int, bool, float array)
or raises an :class:`~pinflex.errors.InputError` naming the argument, its value and what is
expected. A number is a Python or numpy int or float (``np.float32``, ``np.int64``), never a
bool, a string or None; nan and inf are refused unless a checker says otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from numbers import Integral, Real

import numpy as np

from ..errors import InputError

__all__ = ["callable_or_none", "count", "flag", "fraction", "is_number", "non_negative", "number",
           "positive", "real_array"]


def is_number(value: object) -> bool:
    """A Python or numpy int or float, not a bool (nan and inf included)."""
    return isinstance(value, Real) and not isinstance(value, bool | np.bool_)


def number(value: object, name: str, expected: str = "a finite number") -> float:
    """``value`` as a finite float."""
    if not (is_number(value) and math.isfinite(value)):
        raise InputError(f"{name} must be {expected}, got {value!r}")
    return float(value)


def positive(value: object, name: str, unit: str = "", what: str = "number") -> float:
    """``value`` > 0 as a float; ``what`` and ``unit`` name it in the message ('a positive
    distance in m')."""
    expected = f"a positive {what}" + (f" in {unit}" if unit else "")
    value_ = number(value, name, expected)
    if value_ <= 0.0:
        raise InputError(f"{name} must be {expected}, got {value!r}")
    return value_


def non_negative(value: object, name: str, minimum: float = 0.0, finite: str = "") -> float:
    """``value`` >= ``minimum`` (default 0) as a float (always finite; ``finite`` = "finite "
    says so in the message)."""
    expected = f"a {finite}number >= {minimum:g}"
    value_ = number(value, name, expected)
    if value_ < minimum:
        raise InputError(f"{name} must be {expected}, got {value!r}")
    return value_


def fraction(value: object, name: str) -> float:
    """``value`` in the open interval (0, 1) as a float: a relative tolerance."""
    value_ = number(value, name, "a number in (0, 1)")
    if not 0.0 < value_ < 1.0:
        raise InputError(f"{name} must be a number in (0, 1), got {value!r}")
    return value_


def count(value: object, name: str, minimum: int = 1) -> int:
    """``value`` an integer >= ``minimum`` (Python or numpy), as an int."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, Integral) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def flag(value: object, name: str) -> bool:
    """``value`` True or False (Python or numpy), as a bool."""
    if not isinstance(value, bool | np.bool_):
        raise InputError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def callable_or_none(value: object, name: str, signature: str) -> Callable | None:
    """``value`` a callable (of ``signature``, for the message) or None."""
    if value is not None and not callable(value):
        raise InputError(f"{name} must be a callable {signature} or None, got {value!r}")
    return value


def real_array(value: object, name: str) -> np.ndarray:
    """``value`` as a float array: numbers, or (nested) sequences of them; not bools, strings
    or complex numbers (the shape is the caller's to check)."""
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return value                                  # the common case, kept cheap
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):                   # ragged sequences
        raise InputError(f"{name} must be an array of numbers, got {value!r}") from None
    if array.dtype.kind == "c":
        raise InputError(f"{name} must be real, got a complex array")
    if array.dtype.kind not in "iuf":
        raise InputError(f"{name} must be an array of numbers, got {value!r}")
    return array.astype(float, copy=False)
