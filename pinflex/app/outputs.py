"""Where the command line writes: a place checked before the work (a one-line error, not an
``OSError`` after minutes of solving), and the work kept somewhere said when a write fails
after it all the same (the disk filled up meanwhile)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from ..errors import InputError

__all__ = ["kept_elsewhere", "writable_file", "writable_folder"]


def writable_folder(folder: Path) -> Path:
    """``folder`` once a probe file could be written in it and removed (:class:`InputError`
    naming it otherwise: read-only, full, a file in the way). The folders it had to create for
    that are removed again, so that a command stopped by bad input afterwards leaves none."""
    missing = [p for p in (folder, *folder.parents) if not p.exists()]
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder {folder}: {exc.strerror or exc}") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".pinflex-probe-", dir=folder)
        try:
            os.write(fd, b"probe")  # a full disk refuses the bytes, not the name
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise InputError(f"cannot write in the folder {folder}: {exc.strerror or exc}") from None
    finally:
        for created in missing:  # deepest first
            with contextlib.suppress(OSError):
                created.rmdir()
    return folder


def writable_file(path: Path) -> Path:
    """``path``, once its folder passed :func:`writable_folder` and it is no folder itself."""
    if path.is_dir():
        raise InputError(f"{path} is a folder: give a file's name")
    writable_folder(path.parent)
    return path


def kept_elsewhere(solution: object, stem: str, out: Path, error: Exception) -> InputError:
    """The error to raise when ``solution``'s files could not be written in ``out``: the
    solution saved in a new temporary folder instead, which the message names."""
    reason = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
    try:
        kept = solution.save(Path(tempfile.mkdtemp(prefix=f"pinflex-{stem}-")) / stem)
    except OSError as again:
        return InputError(f"cannot write in {out} ({reason}), nor keep the solution in a "
                          f"temporary folder ({again.strerror or again})")
    return InputError(f"cannot write in {out} ({reason}); the solution is kept in "
                      f"{kept.parent} ({kept.name} and {kept.with_suffix('.json').name})")
