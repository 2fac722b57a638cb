"""No write leaves a corrupt file, a corrupt file never stops a resume, and an unwritable or
full place is a clear error before the work (or after it, with the work kept somewhere said).

The sweeps here solve nothing: their points are the conftest's solution with each point's
weights (a Solution rebuilt on another problem costs milliseconds), in one thread of this
process, so that the monkeypatched faults reach them.
"""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import pinflex
import pinflex.app.cli
import pinflex.app.sweeps.execution
import pinflex.app.sweeps.files
import pinflex.io.atomic
import pinflex.paper.reproduction
import pinflex.results.solution
import pinflex.viz.plots
from pinflex import InputError, Weights
from pinflex.app.cli import main
from pinflex.app.sweeps import load_sweep
from pinflex.app.sweeps.files import _intact, _point_path
from pinflex.app.sweeps.lock import folder_lock
from pinflex.io.atomic import atomic_path, is_partial, write_text
from pinflex.results.solution import load_solution

EXECUTION = pinflex.app.sweeps.execution
WEIGHTS = [Weights(10.0, 1.0, 50.0), Weights(20.0, 1.0, 50.0), Weights(30.0, 1.0, 50.0)]
FULL = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.fixture
def solved(solution, monkeypatch) -> list[float]:
    """Each sweep point "solved" at once: the conftest's solution on the point's problem. The
    list collects the w_phi of each point solved."""
    calls: list[float] = []

    def instant(problem, tol, branches, guess):
        calls.append(problem.weights.w_phi)
        return dataclasses.replace(solution, problem=problem)

    monkeypatch.setattr(EXECUTION, "_solve_point", instant)
    return calls


def run_sweep(problem, out: Path, **kwargs) -> pinflex.SweepResult:
    with ThreadPoolExecutor(1) as pool:
        return pinflex.sweep(problem, WEIGHTS, out=out, executor=pool, tol=1e-3,
                             branches=False, chain_length=3, **kwargs)


def partials(folder: Path) -> list[Path]:
    return [p for p in folder.rglob(".*") if is_partial(p)]


# ---------------------------------------------------------------- class 3: no corrupt file


def test_a_failed_write_leaves_the_old_file_and_no_partial(tmp_path, monkeypatch):
    target = write_text(tmp_path / "a.txt", "old")
    with pytest.raises(OSError) as info, atomic_path(target) as partial:
        partial.write_text("new, half writ")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert info.value.errno == errno.ENOSPC
    assert target.read_text() == "old" and partials(tmp_path) == []


def test_a_read_only_place_keeps_the_first_error(tmp_path, monkeypatch):
    """EROFS: the rename fails, and so does the partial's removal; the error seen is the
    first, and export_html's is an InputError naming the page."""
    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(pinflex.io.atomic.os, "replace", read_only)
    monkeypatch.setattr(Path, "unlink", read_only)
    with pytest.raises(OSError) as info:
        write_text(tmp_path / "a.txt", "text")
    assert info.value.errno == errno.EROFS


def test_export_html_on_a_read_only_place_is_an_input_error(solution, tmp_path, monkeypatch):
    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(pinflex.io.atomic.os, "replace", read_only)
    monkeypatch.setattr(Path, "unlink", read_only)
    page = tmp_path / "page.html"
    with pytest.raises(InputError) as info:
        pinflex.export_html(solution, page)
    assert str(page) in str(info.value) and not page.exists()


def test_a_solution_save_that_fails_keeps_the_saved_pair(solution, tmp_path, monkeypatch):
    stem = tmp_path / "s"
    solution.save(stem)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def full(*args, **kwargs):
        raise FULL

    # the new npz written, then the disk is full for the JSON: each file is whole, and the
    # old JSON's digest tells that the pair is not (what a kill between the renames leaves)
    monkeypatch.setattr(pinflex.results.solution, "write_json", full)
    with pytest.raises(OSError):
        dataclasses.replace(solution, x=solution.x + 1e-9).save(stem)
    assert {p.name for p in tmp_path.iterdir()} == set(before) and partials(tmp_path) == []
    assert (tmp_path / "s.json").read_bytes() == before["s.json"]
    meta = json.loads(before["s.json"])
    assert meta["arrays_sha256"] != pinflex.results.solution.file_digest(tmp_path / "s.npz")
    assert not _intact(stem)


@pytest.mark.parametrize("damage", ["truncated npz", "garbled npz", "no json", "old json"])
def test_a_damaged_point_is_solved_again_on_resume(problem, solution, solved, tmp_path, damage):
    out = tmp_path / "sweep"
    run_sweep(problem, out)
    assert solved == [10.0, 20.0, 30.0]
    npz, meta = _point_path(out, 1).with_suffix(".npz"), _point_path(out, 1).with_suffix(".json")
    if damage == "truncated npz":
        npz.write_bytes(npz.read_bytes()[:100])
    elif damage == "garbled npz":
        data = bytearray(npz.read_bytes())
        data[len(data) // 2] ^= 0xFF
        npz.write_bytes(bytes(data))
    elif damage == "no json":  # killed between the two renames of a first save
        meta.unlink()
    else:  # killed between the renames of a second save: a new npz beside the old JSON
        other = dataclasses.replace(solution, x=solution.x + 1e-9).save(tmp_path / "other")
        npz.write_bytes(other.read_bytes())
    solved.clear()
    result = run_sweep(problem, out)
    assert solved == [20.0]
    assert [r["resumed"] for r in result.records] == [True, False, True]
    assert result.records[1]["warm_start"]  # from point 0, intact
    assert load_solution(_point_path(out, 1)).problem.weights.w_phi == 20.0
    assert sorted(r["index"] for r in load_sweep(out).records) == [0, 1, 2]


def _edit_record(out: Path, index: int, **fields: object) -> None:
    path = out / "sweep.jsonl"
    records = [json.loads(line) for line in path.read_text().splitlines()]
    for record in records:
        if record["index"] == index:
            record.update(fields)
            for name in [k for k, v in fields.items() if v is _GONE]:
                del record[name]
    path.write_text("".join(json.dumps(r) + "\n" for r in records))


_GONE = object()


@pytest.mark.parametrize(("damage", "solved_again"), [
    ("record status 42", []),        # the record skipped, the point recovered from its files
    ("record without status", []),
    ("record metrics null", []),
    ("record weights a list", []),
    ("point json a list", [20.0]),   # the files damaged: solved again
    ("bytes not UTF-8", []),
    ("manifest a list", []),         # the records untrusted, the points recovered from files
])
def test_hand_edited_sweep_files_do_not_stop_the_resume(problem, solved, tmp_path, damage,
                                                        solved_again):
    """A file edited by hand or garbled is damage like any other: what it no longer vouches
    for is solved again, and the resume goes on (before: AttributeError, KeyError,
    UnicodeDecodeError, ValueError, on every rerun)."""
    out = tmp_path / "sweep"
    run_sweep(problem, out)
    if damage == "record status 42":
        _edit_record(out, 1, status=42)
    elif damage == "record without status":
        _edit_record(out, 1, status=_GONE)
    elif damage == "record metrics null":
        _edit_record(out, 1, metrics=None)
    elif damage == "record weights a list":
        _edit_record(out, 1, weights=[20.0, 1.0, 50.0])
    elif damage == "point json a list":
        _point_path(out, 1).with_suffix(".json").write_text("[]")
    elif damage == "bytes not UTF-8":
        with open(out / "sweep.jsonl", "ab") as records:
            records.write(b"\xff\xfe{not json\n")
    else:
        (out / "sweep.json").write_text("[]")
    solved.clear()
    result = run_sweep(problem, out)
    assert solved == solved_again
    assert result.converged and sorted(r["index"] for r in result.records) == [0, 1, 2]
    assert all(r["status"] == "converged" for r in load_sweep(out).records)


def test_a_corrupt_point_of_an_unrecorded_chain_does_not_stop_the_resume(problem, solved,
                                                                         tmp_path):
    out = tmp_path / "sweep"
    run_sweep(problem, out)
    (out / "sweep.jsonl").write_text("")  # as if the chain never returned
    npz = _point_path(out, 0).with_suffix(".npz")
    npz.write_bytes(npz.read_bytes()[:100])
    solved.clear()
    result = run_sweep(problem, out)
    assert solved == [10.0] and result.converged


def test_records_are_appended_point_by_point(problem, solution, tmp_path, monkeypatch):
    out = tmp_path / "sweep"
    lines_seen: list[int] = []

    def instant(point_problem, tol, branches, guess):
        lines_seen.append(len((out / "sweep.jsonl").read_text().splitlines()))
        return dataclasses.replace(solution, problem=point_problem)

    monkeypatch.setattr(EXECUTION, "_solve_point", instant)
    run_sweep(problem, out)
    assert lines_seen == [0, 1, 2]  # one chain, each point recorded before the next starts
    # a kill tearing the last line: the resume ignores it
    with (out / "sweep.jsonl").open("a") as stream:
        stream.write('{"index": 7, "wei')
    lines_seen.clear()
    result = run_sweep(problem, out)
    assert lines_seen == [] and all(r["resumed"] for r in result.records)


def test_a_second_sweep_into_a_folder_is_refused(problem, solved, tmp_path):
    out = tmp_path / "sweep"
    with folder_lock(out):  # another sweep holds the folder
        with pytest.raises(InputError) as info:
            run_sweep(problem, out)
    assert str(out) in str(info.value) and str(os.getpid()) in str(info.value)
    assert solved == [] and not (out / "sweep.json").exists()
    run_sweep(problem, out)  # free again
    assert solved == [10.0, 20.0, 30.0]


# ----------------------------------------------------- class 5: unwritable or full places


def test_a_full_disk_during_a_sweep_fails_the_point_with_its_reason(problem, solved, tmp_path,
                                                                   monkeypatch):
    out = tmp_path / "sweep"
    real = pinflex.results.solution.write_json

    def full_for_point_1(path, *args, **kwargs):
        if Path(path).name == "point-0001.json":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(pinflex.results.solution, "write_json", full_for_point_1)
    result = run_sweep(problem, out)
    assert [r["status"] for r in result.records] == ["converged", "failed", "converged"]
    assert os.strerror(errno.ENOSPC) in result.records[1]["reason"]
    assert result.records[2]["warm_start"] and partials(out) == []
    # its npz, renamed into place before the JSON failed, is gone too: no half pair
    assert not _point_path(out, 1).with_suffix(".npz").exists()
    monkeypatch.setattr(pinflex.results.solution, "write_json", real)  # room again
    solved.clear()
    assert run_sweep(problem, out).converged and solved == [20.0]  # the point lacking its file


def test_a_sweep_into_a_full_place_is_an_input_error_before_any_solve(problem, solved,
                                                                      tmp_path, monkeypatch):
    def full(*args, **kwargs):
        raise FULL

    monkeypatch.setattr(pinflex.app.sweeps.files, "write_json", full)
    with pytest.raises(InputError) as info:
        run_sweep(problem, tmp_path / "sweep")
    assert str(tmp_path / "sweep") in str(info.value) and solved == []


def unwritable_places(tmp_path: Path) -> list[Path]:
    """Places no one can write in: a folder under a regular file; and, unless this runs as
    root (whom permissions do not stop), a read-only folder."""
    (tmp_path / "file").write_text("")
    places = [tmp_path / "file" / "out"]
    if os.geteuid() != 0:
        read_only = tmp_path / "read-only"
        read_only.mkdir(mode=0o500)
        places.append(read_only / "out")
    return places


@pytest.mark.parametrize("verb", ["solve", "sweep", "reproduce"])
def test_an_unwritable_out_is_one_line_before_the_work(verb, tmp_path, capsys, monkeypatch,
                                                      problem_file):
    def no_work(*args, **kwargs):
        raise AssertionError("the work started")

    monkeypatch.setattr(pinflex.app.cli, "solve", no_work)
    monkeypatch.setattr(pinflex.app.sweeps, "sweep", no_work)
    monkeypatch.setattr(pinflex.paper.reproduction, "reproduce", no_work)
    argv = {"solve": ["solve", str(problem_file)],
            "sweep": ["sweep", str(problem_file), "--grid", "w_phi=1,10"],
            "reproduce": ["reproduce", "--cases", "4"]}[verb]
    for place in unwritable_places(tmp_path):
        assert main([*argv, "--out", str(place)]) == 2
        _, err = capsys.readouterr()
        assert len(err.splitlines()) == 1 and str(place) in err


def test_a_write_failing_after_the_solve_keeps_the_solution(solution, tmp_path, capsys,
                                                           monkeypatch, problem_file):
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(pinflex.app.cli, "solve", lambda *args, **kwargs: solution)
    monkeypatch.setattr(pinflex.viz.plots, "save_figures", full)
    kept_in = tmp_path / "temporary"
    kept_in.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(kept_in))
    assert main(["solve", str(problem_file), "--out", str(tmp_path / "out"), "-q"]) == 2
    _, err = capsys.readouterr()
    (kept,) = kept_in.iterdir()
    assert len(err.splitlines()) == 1 and str(kept) in err
    np.testing.assert_array_equal(load_solution(kept / "p").x, solution.x)


@pytest.mark.parametrize("damage", ["a metric a string", "a metric null", "a metric a list",
                                    "nested brackets", "the solution another point's"])
def test_records_that_lie_do_not_stop_the_resume(problem, solved, tmp_path, damage):
    """A record whose measures are not numbers, a file of nested brackets, a record naming
    another point's solution: skipped, the point taken from its own files (before: format and
    Pareto errors, RecursionError, another point's solution kept for this one)."""
    out = tmp_path / "sweep"
    run_sweep(problem, out)
    metrics = json.loads((out / "sweep.jsonl").read_text().splitlines()[1])["metrics"]
    if damage == "a metric a string":
        _edit_record(out, 1, metrics=dict(metrics, cost="abc"))
    elif damage == "a metric null":
        _edit_record(out, 1, metrics=dict(metrics, cost=None))
    elif damage == "a metric a list":
        _edit_record(out, 1, metrics=dict(metrics, peak_deflection_mm=[1.0]))
    elif damage == "nested brackets":
        _point_path(out, 2).with_suffix(".json").write_text("[" * 100000 + "]" * 100000)
    else:
        _edit_record(out, 1, solution=str(_point_path(out, 2)))
    solved.clear()
    result = run_sweep(problem, out)
    assert solved == ([30.0] if damage == "nested brackets" else [])
    assert result.converged
    by_index = {r["index"]: r for r in load_sweep(out).records}
    assert by_index[1]["solution"] == str(_point_path(out, 1).relative_to(out))
    assert load_solution(out / by_index[1]["solution"]).problem.weights.w_phi == 20.0
