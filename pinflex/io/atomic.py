"""Writes that leave either the old file or the whole new one, never a part.

Every file pinflex writes goes through :func:`atomic_path` (or :func:`write_text` /
:func:`write_json`): the content is written to a hidden partial file beside the target (same
folder, so same file system), flushed to the disk, and renamed over the target with
:func:`os.replace`, which POSIX makes atomic. A failure or a kill midway leaves the target as it
was; the partial is removed on failure (a kill may leave one: its name starts with ``.`` and
ends with :data:`PARTIAL` plus the target's suffix, so readers that glob for targets skip it).
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = ["PARTIAL", "atomic_path", "is_partial", "write_json", "write_text"]

#: What a partial file's name holds before the target's suffix.
PARTIAL = ".part"


def _partial_name(target: Path) -> Path:
    """A fresh hidden name beside ``target`` that ends with its suffix (numpy's ``savez`` adds
    .npz to a name without it, matplotlib picks the format from it)."""
    tag = f"{os.getpid()}-{secrets.token_hex(4)}{PARTIAL}{target.suffix}"
    # the partial's name is the target's and some 30 bytes more: shorten the target's part so
    # that a name the file system takes (255 bytes) still gets a partial
    stem = target.name.encode()[:_NAME_MAX - len(tag.encode()) - 2].decode(errors="ignore")
    return target.with_name(f".{stem}.{tag}")


#: The longest file name (bytes) of the file systems pinflex writes to.
_NAME_MAX = 255


def is_partial(path: Path) -> bool:
    """Whether ``path`` is a partial file left by an interrupted :func:`atomic_path`."""
    return path.name.startswith(".") and f"{PARTIAL}." in path.name


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike) -> Iterator[Path]:
    """A temporary path to write ``target``'s whole content to; on leaving the block without an
    error it is flushed to the disk and renamed over ``target``. On an error the partial file is
    removed (if it can be: on a read-only file system it may not exist, and that removal's own
    failure is not allowed to hide the first error) and the error propagates unchanged."""
    target = Path(target)
    partial = _partial_name(target)
    try:
        yield partial
        _sync(partial)
        os.replace(partial, target)
    except BaseException:
        with contextlib.suppress(OSError):
            partial.unlink(missing_ok=True)
        raise
    _sync_folder(target.parent)


def write_text(target: str | os.PathLike, text: str) -> Path:
    """``target`` holds ``text`` (UTF-8), written atomically; returns it as a Path."""
    return _write(target, lambda stream: stream.write(text.encode("utf-8")))


def write_json(target: str | os.PathLike, value: object, default: Callable | None = None,
               indent: int | None = 2) -> Path:
    """``target`` holds ``value`` as JSON (a final newline), written atomically. The text is
    made before the file is touched, so a value that does not serialise writes nothing."""
    return write_text(target, json.dumps(value, indent=indent, default=default) + "\n")


def _write(target: str | os.PathLike, fill: Callable) -> Path:
    target = Path(target)
    with atomic_path(target) as partial, open(partial, "xb") as stream:
        fill(stream)
    return target


def _sync(path: Path) -> None:
    """The file's content on the disk before it is renamed (else a power cut can leave the new
    name on an empty file)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _sync_folder(folder: Path) -> None:
    """The rename itself on the disk; best effort (not every system opens folders)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
