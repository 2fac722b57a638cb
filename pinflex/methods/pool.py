"""Process pools that never outlive their work: forked workers that die with their parent, and
stop at once when the parent is interrupted.

Two facts make :class:`concurrent.futures.ProcessPoolExecutor` alone unfit: a worker whose
parent is killed (SIGKILL, an out-of-memory kill) waits for its next task forever, or solves on
for minutes; and a worker inside IPOPT does not see Ctrl-C (IPOPT holds SIGINT while it
iterates), so shutting the pool down waits for every running task. Hence :func:`worker_pool`
(each worker asks the kernel to kill it when its parent goes, with a watching thread where the
kernel cannot) and :func:`stop_pool` (the parent kills its workers itself).
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

__all__ = ["stop_pool", "worker_pool"]

#: Linux's prctl option: a signal sent to this process when its parent exits.
_PR_SET_PDEATHSIG = 1
#: s between a watching thread's looks at the parent (where prctl is not available).
_WATCH = 0.5
#: s a stopped worker is given to end on SIGTERM before it is killed.
_GRACE = 0.5


def worker_pool(workers: int, initializer: Callable | None = None,
                initargs: tuple = ()) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes forked from this one (fork must be available), each of
    which dies when this process does, then runs ``initializer(*initargs)``."""
    return ProcessPoolExecutor(workers, multiprocessing.get_context("fork"),
                               initializer=_start_worker,
                               initargs=(os.getpid(), initializer, initargs))


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` now: its pending tasks cancelled, its workers terminated (SIGTERM, then
    SIGKILL after :data:`_GRACE` s), not waited for beyond that. What a task saved stays; what it
    was writing is a partial file that an atomic write never renames."""
    # the pool's own table of its processes (Python 3.14 adds terminate_workers() for this)
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()
    deadline = time.monotonic() + _GRACE
    for process in processes:
        with contextlib.suppress(Exception):
            process.join(max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()
                process.join(_GRACE)


def _start_worker(parent: int, initializer: Callable | None, initargs: tuple) -> None:
    """A new worker's set-up: die with ``parent``, ignore the terminal's Ctrl-C (the parent
    decides what an interruption stops), then the caller's own initializer."""
    _die_with(parent)
    # Ctrl-C reaches the whole process group; a worker that raised KeyboardInterrupt in the
    # middle of a write or a report would only muddle what the parent stops cleanly
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if initializer is not None:
        initializer(*initargs)


def _die_with(parent: int) -> None:
    """This process ends when ``parent`` does: the kernel's parent-death signal on Linux, else a
    daemon thread that watches for the parent's change."""
    if sys.platform.startswith("linux") and _parent_death_signal():
        # the parent may have died before prctl took effect
        if os.getppid() != parent:
            os._exit(1)
        return
    threading.Thread(target=_watch, args=(parent,), daemon=True, name="pinflex-parent").start()


def _parent_death_signal() -> bool:
    """Ask Linux for SIGKILL when the parent exits; whether it was granted."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(_WATCH)
    os._exit(1)
