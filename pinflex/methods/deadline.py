"""A solve's time limit, as the methods' inner loops see it.

``pinflex.solve`` promises an answer within its ``time_limit``; a stage that runs into the limit
must stop where it is and say so, however deep inside solve_bvp's Newton iterations or IPOPT's
it is. The limit is set once, around the whole solve, by :func:`time_limit`, and read by the one
place of each method that is called on every iteration (the canonical system's right-hand side
and Jacobian; IPOPT's own ``max_wall_time``), so that no stage between has to pass it on.

It is held per thread (two threads may solve at once, each with its own limit) and on the
monotonic clock, which the seeds' forked workers share with the process that forked them: a
worker forked inside a solve inherits the limit of the thread that forked it.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["TimeLimitReached", "check", "remaining", "time_limit"]

_local = threading.local()


class TimeLimitReached(Exception):
    """The solve's time limit passed during a stage; the stage ends as failed."""


@contextmanager
def time_limit(seconds: float | None) -> Iterator[None]:
    """Limit everything inside to ``seconds`` of wall time from now (None: no limit). A limit
    inside another ends no later than the outer one."""
    outer = getattr(_local, "deadline", math.inf)
    _local.deadline = min(outer, math.inf if seconds is None else time.monotonic() + seconds)
    try:
        yield
    finally:
        _local.deadline = outer


def remaining() -> float:
    """Seconds left before the limit (inf without one; negative once it has passed)."""
    return getattr(_local, "deadline", math.inf) - time.monotonic()


def check() -> None:
    """Raise :class:`TimeLimitReached` once the limit has passed."""
    if remaining() <= 0.0:
        raise TimeLimitReached("the solve's time limit was reached")
