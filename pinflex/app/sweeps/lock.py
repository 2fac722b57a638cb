"""One sweep at a time in a folder: ``sweep.lock``, held for the sweep's lifetime.

The lock is :func:`fcntl.flock` on the file (which holds the holder's pid, for the message):
the kernel releases it when its holder dies, however it dies, so a killed sweep's lock never
blocks the next. A process forked while the lock is held (a pool's worker) closes its copy at
once, so that a pool that outlives the sweep does not keep the folder locked. Where ``fcntl``
is missing (Windows), there is no lock.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from ...errors import InputError

try:
    import fcntl
except ImportError:  # pragma: no cover - not on POSIX
    fcntl = None

LOCK = "sweep.lock"

#: The descriptors of the locks this process holds.
_HELD: set[int] = set()


def _close_in_child() -> None:
    # the child's copy only: the lock stays with the parent's descriptor
    for fd in _HELD:
        with contextlib.suppress(OSError):
            os.close(fd)
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_in_child)


@contextlib.contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold ``out``'s lock while the block runs; :class:`InputError` naming the folder and the
    holder's pid if another sweep holds it, or if the folder cannot be written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise InputError(f"cannot write in the folder {out}: {exc.strerror or exc}") from None
    try:
        _take(fd, out)
        _HELD.add(fd)
        yield
    finally:
        _HELD.discard(fd)
        os.close(fd)  # releases the lock


def _take(fd: int, out: Path) -> None:
    """The lock taken without waiting, and this process's pid written in it."""
    if fcntl is None:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
        raise InputError(f"another sweep (pid {holder}) is writing in the folder {out}; wait "
                         "for it to end, or give another folder") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
