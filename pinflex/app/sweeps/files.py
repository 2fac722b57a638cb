"""A sweep's folder: the manifest ``sweep.json``, the records ``sweep.jsonl``, the solutions
saved under ``points/``, and what a resume takes from them (the records, and the solutions of
a chain that was interrupted before it returned)."""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from concurrent.futures import Future
from pathlib import Path

from ...errors import InputError, PinflexError
from ...io.atomic import is_partial, write_json, write_text
from ...model.checks import is_number
from ...results.solution import file_digest, json_value, load_solution, npz_path
from .grid import _key
from .records import OBJECTIVES, STATUSES, _failure, _record, point_metrics

FORMAT_VERSION = 1
MANIFEST, RECORDS, POINTS = "sweep.json", "sweep.jsonl", "points"
#: What reading a damaged solution can raise: pinflex's own error for it, and the low-level
#: ones of a truncated or garbled file (a torn zip, a bad deflate stream, bad JSON).
# RecursionError: json's answer to a file of nested brackets
DAMAGED = (PinflexError, OSError, ValueError, KeyError, TypeError, EOFError, RecursionError,
           zipfile.BadZipFile, zlib.error)


def _point_path(out: str | Path, index: int) -> Path:
    return Path(out) / POINTS / f"point-{index:04d}"


def _prepare(out: Path, description: dict, points: list[dict], tol: float,
             resume: bool) -> dict[int, dict]:
    """Create ``out``, check or write its manifest, and return the points already finished
    (from the records, and from solutions saved by a chain that never returned). A folder that
    cannot be written is an :class:`InputError` here, before any solve."""
    try:
        (out / POINTS).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder {out / POINTS}: {exc.strerror or exc}") from None
    manifest = {"format": FORMAT_VERSION, "problem": description, "tol": tol, "weights": points}
    manifest_path = out / MANIFEST
    try:
        _remove_partials(out)
        if resume and manifest_path.is_file():
            done = _resume(out, description, points, tol)
            # the grid may have changed: the manifest follows the current one, the records stay
            write_json(manifest_path, manifest, default=json_value, indent=1)
            return done
        write_json(manifest_path, manifest, default=json_value, indent=1)
        write_text(out / RECORDS, "")
        for stale in (out / POINTS).glob("point-*"):
            stale.unlink()
    except OSError as exc:
        raise InputError(f"cannot write the sweep's files in {out}: "
                         f"{exc.strerror or exc}") from None
    return {}


def _remove_partials(out: Path) -> None:
    """The partial files that a killed write left (:mod:`pinflex.io.atomic`), removed."""
    for folder in (out, out / POINTS):
        for path in folder.glob(".*"):
            if is_partial(path):
                path.unlink(missing_ok=True)


def _resume(out: Path, description: dict, points: list[dict], tol: float) -> dict[int, dict]:
    """The points already finished in ``out``, whose manifest must be of the same problem and
    tolerance; ``sweep.jsonl`` rewritten with the records read and those recovered. A record
    whose solution file is damaged or missing is dropped: that point is solved again."""
    manifest_path, records_path = out / MANIFEST, out / RECORDS
    old = _read_manifest(manifest_path)
    if old is not None and (_canonical(old.get("problem")) != _canonical(description)
                            or old.get("tol") != tol):
        raise InputError(f"{out} holds a sweep of another problem or tolerance; pass "
                         "resume=False (--restart) to replace it, or another folder")
    position = {_key(p): i for i, p in enumerate(points)}
    # a damaged manifest cannot vouch for the records: then only the points whose own files
    # hold this problem are kept (recovered below)
    records = _read_records(records_path) if old is not None else {}
    kept = [r for r in records.values() if _vouched(out, r)]
    done: dict[int, dict] = {}
    for record in kept:
        i = position.get(_key(record["weights"]))
        if i is not None:
            done[i] = dict(record, index=i, resumed=True)
    for i, weights in enumerate(points):
        if i not in done and (recovered := _recover(out, i, weights, description)) is not None:
            done[i] = recovered
            kept.append(recovered)
    # rewritten whole: a line torn by the interruption goes, and so do the records of damaged
    # points; appends start on a fresh line
    write_text(records_path, "".join(json.dumps(r, default=json_value) + "\n" for r in kept))
    return done


def _recover(out: Path, index: int, weights: dict, description: dict) -> dict | None:
    """The record of a point whose solution was saved but whose chain never returned; None if
    there is none, it is damaged, or it is of another problem (then the point is solved
    again)."""
    path = _point_path(out, index)
    if (meta := _saved_meta(path)) is None:
        return None
    try:
        if (_key(meta["problem"]["weights"]) != _key(weights)
                or _canonical(meta["problem"]) != _canonical(description)):
            return None
        solution = load_solution(path)
    except DAMAGED:
        return None
    status = "converged" if solution.converged else "failed"
    reason = None if solution.converged else _failure(solution)
    record = _record(index, weights, status, reason, point_metrics(solution),
                     float(solution.diagnostics.get("seconds", 0.0)), -1, False,
                     str(path.relative_to(out)))
    record["resumed"] = True
    return record


def _vouched(out: Path, record: dict) -> bool:
    """Whether a record's solution, if it names one, is a whole pair in ``out``'s points folder
    saved for the record's own weights (a record edited to point elsewhere is not)."""
    if not record["solution"]:
        return True
    path = out / record["solution"]
    if path.resolve().parent != (out / POINTS).resolve() or (meta := _saved_meta(path)) is None:
        return False
    try:
        return _key(meta["problem"]["weights"]) == _key(record["weights"])
    except DAMAGED:
        return False


def _intact(path: Path) -> bool:
    """Whether the solution saved at ``path`` (no suffix) is a whole pair (:func:`_saved_meta`)."""
    return _saved_meta(path) is not None


def _saved_meta(path: Path) -> dict | None:
    """The JSON of the solution saved at ``path`` (no suffix) if the pair is whole: both files
    there, the JSON a readable mapping and, if it holds the npz's digest (:meth:`Solution.save`),
    the npz's bytes that digest (else the npz's zip members pass their checksums); None for a
    kill between the two renames, a truncated or garbled file."""
    npz = npz_path(path)
    try:
        meta = json.loads(npz.with_suffix(".json").read_text())
        if not isinstance(meta, dict):
            return None
        digest = meta.get("arrays_sha256")
        if digest is not None:
            return meta if file_digest(npz) == digest else None
        with zipfile.ZipFile(npz) as archive:
            return meta if archive.testzip() is None else None
    except DAMAGED:
        return None


def _read_records(path: Path) -> dict[tuple, dict]:
    """The records of ``sweep.jsonl`` by weight set (the last one wins); a torn last line (an
    interrupted write) is skipped."""
    records: dict[tuple, dict] = {}
    if not path.is_file():
        return records
    for line in path.read_bytes().splitlines():
        try:
            record = json.loads(line)
        except (ValueError, RecursionError):        # torn, garbled or not UTF-8
            continue
        if _well_formed(record):
            records[_key(record["weights"])] = record
    return records


#: A record's fields and the types a resume relies on (a record edited by hand or garbled
#: otherwise is skipped, and its point solved again).
_RECORD_FIELDS = {"weights": dict, "status": str, "metrics": dict, "solution": (str, type(None))}


#: The measures every converged record holds (those of sweeps before joint limits lack
#: joint_violation_rad).
_MEASURED = OBJECTIVES.keys() - {"joint_violation_rad"}


def _well_formed(record: object) -> bool:
    """A record a resume can use: its fields of their types, its weights and measures numbers
    (all the objectives, for a converged point)."""
    if not (isinstance(record, dict)
            and all(isinstance(record.get(name), kind) for name, kind in _RECORD_FIELDS.items())
            and record["status"] in STATUSES and all(map(is_number, record["weights"].values()))):
        return False
    metrics = record["metrics"]
    if record["status"] == "converged" and not _MEASURED <= metrics.keys():
        return False
    return all(is_number(metrics[name]) for name in OBJECTIVES.keys() & metrics.keys())



def _read_manifest(path: Path) -> dict | None:
    """The sweep's manifest, or None where it is unreadable or not a mapping."""
    try:
        manifest = json.loads(path.read_bytes())
    except (OSError, ValueError, RecursionError):
        return None
    return manifest if isinstance(manifest, dict) else None


def _append(path: Path, record: dict) -> None:
    """``record`` appended to ``sweep.jsonl`` as one line, in one write (so that the workers'
    lines do not interleave), on the disk before this returns. A kill midway tears at most
    this last line, which :func:`_read_records` skips."""
    line = (json.dumps(record, default=json_value) + "\n").encode("utf-8")
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        os.write(fd, line)
        os.fsync(fd)
    finally:
        os.close(fd)


def _saved_since(out: Path, records: dict[int, dict], pending: set[Future],
                 futures: dict[Future, list[int]]) -> int:
    """How many points of the chains still running have saved their solutions."""
    running = {i for future in pending for i in futures[future]} - records.keys()
    return sum(_point_path(out, i).with_suffix(".json").is_file() for i in running)


def _canonical(description: object) -> str:
    """A problem description without its weights, as comparable text."""
    if not isinstance(description, dict):
        return ""
    return json.dumps({k: v for k, v in description.items() if k != "weights"}, sort_keys=True,
                      default=json_value)
