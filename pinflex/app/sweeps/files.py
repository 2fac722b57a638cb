"""A sweep's folder: the manifest ``sweep.json``, the records ``sweep.jsonl``, the solutions
saved under ``points/``, and what a resume takes from them (the records, and the solutions of
a chain that was interrupted before it returned)."""

from __future__ import annotations

import json
import os
from concurrent.futures import Future
from pathlib import Path

from ...errors import InputError, PinflexError
from ...results.solution import json_value, load_solution
from .grid import _key
from .records import _failure, _record, point_metrics

FORMAT_VERSION = 1
MANIFEST, RECORDS, POINTS = "sweep.json", "sweep.jsonl", "points"


def _point_path(out: str | Path, index: int) -> Path:
    return Path(out) / POINTS / f"point-{index:04d}"


def _prepare(out: Path, description: dict, points: list[dict], tol: float,
             resume: bool) -> dict[int, dict]:
    """Create ``out``, check or write its manifest, and return the points already finished
    (from the records, and from solutions saved by a chain that never returned)."""
    try:
        (out / POINTS).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder {out}: {exc.strerror or exc}") from None
    manifest = {"format": FORMAT_VERSION, "problem": description, "tol": tol, "weights": points}
    manifest_path = out / MANIFEST
    if resume and manifest_path.is_file():
        done = _resume(out, description, points, tol)
        # the grid may have changed: the manifest follows the current one, the records stay
        manifest_path.write_text(json.dumps(manifest, indent=1, default=json_value))
        return done
    manifest_path.write_text(json.dumps(manifest, indent=1, default=json_value))
    (out / RECORDS).write_text("")
    for stale in (out / POINTS).glob("point-*"):
        stale.unlink()
    return {}


def _resume(out: Path, description: dict, points: list[dict], tol: float) -> dict[int, dict]:
    """The points already finished in ``out``, whose manifest must be of the same problem and
    tolerance; ``sweep.jsonl`` rewritten with the records read and those recovered."""
    manifest_path, records_path = out / MANIFEST, out / RECORDS
    try:
        old = json.loads(manifest_path.read_text())
    except ValueError as exc:
        raise InputError(f"{manifest_path} is unreadable ({exc}); pass resume=False "
                         "to start afresh") from None
    if _canonical(old.get("problem")) != _canonical(description) or old.get("tol") != tol:
        raise InputError(f"{out} holds a sweep of another problem or tolerance; pass "
                         "resume=False (--restart) to replace it, or another folder")
    position = {_key(p): i for i, p in enumerate(points)}
    previous = _read_records(records_path)
    # rewritten whole: a line torn by the interruption goes, appends start on a fresh line
    records_path.write_text("".join(json.dumps(r, default=json_value) + "\n"
                                    for r in previous.values()))
    done: dict[int, dict] = {}
    for record in previous.values():
        i = position.get(_key(record["weights"]))
        if i is not None:
            done[i] = dict(record, index=i, resumed=True)
    for i, weights in enumerate(points):
        if i in done:
            continue
        recovered = _recover(out, i, weights)
        if recovered is not None:
            done[i] = recovered
            _append(records_path, recovered)
    return done


def _recover(out: Path, index: int, weights: dict) -> dict | None:
    """The record of a point whose solution was saved but whose chain never returned."""
    path = _point_path(out, index)
    if not (path.with_suffix(".json").is_file() and path.with_suffix(".npz").is_file()):
        return None
    try:
        meta = json.loads(path.with_suffix(".json").read_text())
        if _key(meta["problem"]["weights"]) != _key(weights):
            return None
        solution = load_solution(path)
    except (PinflexError, KeyError, ValueError, OSError):
        return None
    status = "converged" if solution.converged else "failed"
    reason = None if solution.converged else _failure(solution)
    record = _record(index, weights, status, reason, point_metrics(solution),
                     float(solution.diagnostics.get("seconds", 0.0)), -1, False,
                     str(path.relative_to(out)))
    record["resumed"] = True
    return record


def _read_records(path: Path) -> dict[tuple, dict]:
    """The records of ``sweep.jsonl`` by weight set (the last one wins); a torn last line (an
    interrupted write) is skipped."""
    records: dict[tuple, dict] = {}
    if not path.is_file():
        return records
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            records[_key(record["weights"])] = record
        except (ValueError, KeyError, TypeError):
            continue
    return records


def _append(path: Path, record: dict) -> None:
    with path.open("a") as stream:
        stream.write(json.dumps(record, default=json_value) + "\n")
        stream.flush()
        os.fsync(stream.fileno())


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
