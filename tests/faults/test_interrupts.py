"""Interruptions stop promptly and leave nothing running: real processes and real signals.

``pinflex sweep`` (two workers, the one-mode arm, tol 1e-3) is started, and signalled once its
first point is recorded (a generous wait: the machine may be loaded); then the exit must come
within :data:`PROMPT` s, with status 130 for Ctrl-C, no worker left, and the finished points
whole.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import pinflex
from pinflex.app.interruption import INTERRUPTED, interruptible
from pinflex.app.sweeps import load_sweep
from pinflex.app.sweeps.lock import folder_lock
from pinflex.results.solution import load_solution

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="reads /proc for the processes left")

ROOT = Path(pinflex.__file__).resolve().parent.parent
PROMPT = 2.0  # s from the signal to the exit
FIRST = 180.0  # s allowed for the first point (a loaded machine)


def children(pid: int) -> set[int]:
    """The live processes whose parent is ``pid`` (from /proc; zombies do not count)."""
    found = set()
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        state, parent = stat.rsplit(")", 1)[1].split()[:2]
        if int(parent) == pid and state != "Z":
            found.add(int(entry))
    return found


def alive(pids: set[int]) -> set[int]:
    """Those of ``pids`` still running (gone or zombie: not)."""
    running = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            running.add(pid)
    return running


def start(argv: list[str], cwd: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, "-m", "pinflex", *argv], cwd=cwd, env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)


def wait_for(condition, process: subprocess.Popen, timeout: float = FIRST) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert process.poll() is None, process.stderr.read().decode()
        assert time.monotonic() < deadline, "the first point took too long"
        time.sleep(0.05)


def sweep_until_first_record(tmp_path: Path) -> tuple[subprocess.Popen, Path, set[int]]:
    """A sweep of 8 points on 2 workers of the problem in ``tmp_path / "p.toml"`` (the
    problem_file fixture), once its first point is in sweep.jsonl: (the process, its folder,
    its workers)."""
    out = tmp_path / "sweep"
    process = start(["sweep", "p.toml", "--grid", "w_phi=10,100", "--grid", "w_v=10,20,30,40",
                     "--tol", "1e-3", "--single-branch", "--workers", "2", "--out", str(out),
                     "-q"], tmp_path)
    records = out / "sweep.jsonl"
    wait_for(lambda: records.is_file() and records.read_text().count("\n") >= 1, process)
    workers = children(process.pid)
    assert len(workers) == 2
    return process, out, workers


def finished_points_are_whole(out: Path) -> int:
    """How many points are recorded; each recorded solution loads."""
    records = load_sweep(out).records
    for record in records:
        assert load_solution(out / record["solution"]).converged
    return len(records)


def test_ctrl_c_on_a_sweep_exits_130_at_once_and_keeps_the_points(tmp_path, problem_file):
    process, out, workers = sweep_until_first_record(tmp_path)
    signalled = time.monotonic()
    process.send_signal(signal.SIGINT)
    status = process.wait(timeout=30)
    took = time.monotonic() - signalled
    assert status == INTERRUPTED and took < PROMPT, (status, took)
    assert alive(workers) == set()
    assert finished_points_are_whole(out) >= 1
    with folder_lock(out):  # released
        pass


def test_sigkill_of_a_sweep_takes_its_workers_along(tmp_path, problem_file):
    process, out, workers = sweep_until_first_record(tmp_path)
    process.kill()
    process.wait(timeout=30)
    killed = time.monotonic()
    while alive(workers) and time.monotonic() - killed < PROMPT:
        time.sleep(0.05)
    assert alive(workers) == set(), f"workers alive {time.monotonic() - killed:.1f} s on"
    assert finished_points_are_whole(out) >= 1
    with folder_lock(out):  # the dead sweep's lock does not block the next
        pass


def test_ctrl_c_on_a_solve_exits_130_at_once_with_no_process_left(tmp_path, problem_file):
    process = start(["solve", "p.toml", "--tol", "1e-3", "--no-html", "--out", "o"], tmp_path)
    # its first progress line: the solve has begun (the seeds in their pool, or beyond)
    lines: list[bytes] = []
    reader = threading.Thread(target=lambda: lines.extend(process.stderr), daemon=True)
    reader.start()
    wait_for(lambda: bool(lines), process)
    workers = children(process.pid)
    signalled = time.monotonic()
    process.send_signal(signal.SIGINT)
    status = process.wait(timeout=30)
    took = time.monotonic() - signalled
    assert status in (INTERRUPTED, 0) and took < PROMPT, (status, took)
    if status == 0:  # it was done already: the signal came too late to test anything
        pytest.skip("the solve finished before the signal")
    assert alive(workers | children(process.pid)) == set()


SWALLOWING = """
import sys, time
from pinflex.app.interruption import interruptible
with interruptible("interrupted"):
    ready = False
    while True:  # as IPOPT does: the KeyboardInterrupt caught, the work going on
        try:
            if not ready:
                ready = print("ready", flush=True) or True
            time.sleep(10)
        except KeyboardInterrupt:
            pass
"""


def test_ctrl_c_swallowed_by_the_work_still_ends_the_process(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-c", SWALLOWING], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    assert process.stdout.readline() == b"ready\n"
    signalled = time.monotonic()
    process.send_signal(signal.SIGINT)
    status = process.wait(timeout=30)
    took = time.monotonic() - signalled
    assert status == INTERRUPTED and took < PROMPT, (status, took)


def test_ctrl_c_swallowed_in_a_block_that_then_ends_is_still_an_interruption():
    with pytest.raises(KeyboardInterrupt), interruptible("interrupted"):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass  # swallowed, and the block goes on to its end


EVALUATION_POOL = """
import sys, time
import numpy as np
import pinflex
from pinflex.methods.pontryagin import CanonicalSystem, Pontryagin
arm = pinflex.load_paper_arm(n_modes=1)
problem = pinflex.PointToPoint(arm, pinflex.Tip(1.4, 0.0), pinflex.Tip(1.27, 0.1), 3.0)
system = CanonicalSystem(Pontryagin(problem), workers=3)
assert system._start_pool()
system._pool.submit(time.sleep, 0.0).result()      # the workers are forked on demand
print(" ".join(str(p) for p in system._pool._processes), flush=True)
time.sleep(60)
"""


def test_sigkill_mid_refinement_takes_the_evaluation_workers_along(tmp_path):
    """The canonical system's own pool (large meshes' evaluations, forked by the final
    refinement) dies with its parent too (before: a worker orphaned for good)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-c", EVALUATION_POOL], cwd=tmp_path, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    workers = {int(pid) for pid in process.stdout.readline().split()}
    assert workers and alive(workers) == workers, process.stderr.read()
    process.kill()
    process.wait(timeout=10)
    deadline = time.monotonic() + PROMPT
    while alive(workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not alive(workers)
