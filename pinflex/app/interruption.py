"""Ctrl-C ends a command within :data:`GRACE` s, with exit status 130, whatever it is doing.

The first SIGINT raises :class:`KeyboardInterrupt` as Python's own handler does, so that the
command unwinds: pools are stopped (:func:`pinflex.methods.pool.stop_pool`), locks released,
and what was finished stays (every file is written atomically). But a solve inside IPOPT
catches that exception itself (CasADi turns it into a failed solve) and the command would go
on; so the same SIGINT also starts a watchdog that ends the process with status 130 if it is
still alive :data:`GRACE` s later. Then its pool workers die with it (they ask the kernel for
that, :func:`pinflex.methods.pool.worker_pool`).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["GRACE", "INTERRUPTED", "interruptible", "said"]

#: s from Ctrl-C to the end of the process at the latest.
GRACE = 1.5
#: The exit status of an interrupted command (128 + SIGINT, as the shells have it).
INTERRUPTED = 130

_state: dict = {"said": False, "watching": False, "unwound": threading.Event()}


def said(line: str) -> None:
    """``line`` on stderr, once per interruption (by the unwinding command or the watchdog,
    whichever comes first)."""
    if not _state["said"]:
        _state["said"] = True
        # straight to the descriptor: the watchdog must not wait for a stream's lock that the
        # interrupted thread may hold
        try:
            sys.stderr.flush()
        except (OSError, ValueError):
            pass
        os.write(2, (line + "\n").encode("utf-8", "replace"))


@contextmanager
def interruptible(line: str) -> Iterator[None]:
    """Run the block under the handler above (in the main thread only: signals go there);
    ``line`` is what the watchdog says if it has to end the process."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _state.update(said=False, watching=False, unwound=threading.Event())
    previous = signal.signal(signal.SIGINT, lambda signum, frame: _interrupt(line))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        # the command has unwound: a caller in the same process (a test) is not ended
        _state["unwound"].set()
    if _state["watching"]:
        # the interruption was swallowed on the way (by IPOPT) and the command went on: it
        # still stops as asked
        raise KeyboardInterrupt


def _interrupt(line: str) -> None:
    if not _state["watching"]:
        _state["watching"] = True
        threading.Thread(target=_watchdog, args=(line, _state["unwound"]), daemon=True,
                         name="pinflex-interrupt").start()
    raise KeyboardInterrupt


def _watchdog(line: str, unwound: threading.Event) -> None:
    if unwound.wait(GRACE):
        return
    if not _state["said"]:
        _state["said"] = True
        os.write(2, (line + "\n").encode("utf-8", "replace"))
    os._exit(INTERRUPTED)
