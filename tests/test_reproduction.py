"""pinflex.reproduction: the folder a reproduction writes, cases not available or not converged.

The solver is replaced by a stand-in returning one quick solution (1 mode, tol 1e-3), and the
figures by a recorder, where the test is about the bookkeeping; tests/test_cli.py runs a real
reduced reproduction, and the slow test below the full one.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import pinflex
import pinflex.reproduction as reproduction
from pinflex import InputError
from pinflex.cli import main
from pinflex.plots import FIGURES
from pinflex.reproduction import CASES, PAPER, reproduce, results_markdown

FIGURE_NAMES = [name for name in FIGURES if name != "tracking_error"]


@pytest.fixture(scope="module")
def quick() -> pinflex.Solution:
    """Case 4 on the 1-mode arm at tol 1e-3, one branch: about a second."""
    problem = pinflex.paper_case(4, pinflex.load_paper_arm(n_modes=1))
    return pinflex.solve(problem, tol=1e-3, branches=False)


def failed(solution: pinflex.Solution, reason: str = "test: forced failure") -> pinflex.Solution:
    other = copy.copy(solution)
    other.converged = False
    other.diagnostics = {**solution.diagnostics, "failure": reason}
    return other


@pytest.fixture
def stand_in(monkeypatch: pytest.MonkeyPatch, quick: pinflex.Solution) -> dict[int, str]:
    """Replace solve by the quick solution; the cases put in the returned dict (case -> reason)
    come back not converged. The case solved is the one whose problem was asked for last."""
    failures: dict[int, str] = {}
    asked: list[int] = []
    real = reproduction.paper_case

    def paper_case(k, arm=None):
        asked.append(k)
        return real(k, arm=arm)

    def solve(problem, tol, workers=None, progress=None):
        progress("stand-in solve")
        k = asked[-1]
        return failed(quick, failures[k]) if k in failures else quick

    monkeypatch.setattr(reproduction, "paper_case", paper_case)
    monkeypatch.setattr(reproduction, "solve", solve)
    return failures


@pytest.fixture
def drawn(monkeypatch: pytest.MonkeyPatch) -> list[dict]:
    """Replace save_figures (tested in test_plots.py; a second per figure set) by a recorder
    that writes empty files under the names it would write."""
    calls: list[dict] = []

    def save_figures(motions, folder, labels=None, prefix=""):
        motions = motions if isinstance(motions, list) else [motions]
        calls.append({"motions": motions, "labels": labels, "prefix": prefix})
        Path(folder).mkdir(parents=True, exist_ok=True)
        paths = [Path(folder) / f"{prefix}{name}.png" for name in FIGURE_NAMES]
        for path in paths:
            path.write_bytes(b"")
        return paths

    monkeypatch.setattr(reproduction, "save_figures", save_figures)
    return calls


def unavailable(monkeypatch: pytest.MonkeyPatch, missing: set[int]) -> None:
    """Make paper_case raise, as the path problem's cases do until they are implemented."""
    real = reproduction.paper_case

    def paper_case(k, arm=None):
        if k in missing:
            raise InputError(f"paper case {k} is the path problem (example 2), not implemented yet")
        return real(k, arm=arm)

    monkeypatch.setattr(reproduction, "paper_case", paper_case)


def test_cases_not_available_are_recorded_and_skipped(monkeypatch: pytest.MonkeyPatch,
                                                      tmp_path: Path) -> None:
    unavailable(monkeypatch, {5, 7})
    lines: list[str] = []
    results = reproduce(tmp_path, cases=[7, 5], progress=lines.append, n_modes=1)
    assert [e["case"] for e in results["cases"]] == [7, 5]
    for entry in results["cases"]:
        assert entry["status"] == "not available"
        assert entry["reason"].endswith("not implemented yet")
        assert "metrics" not in entry and "files" not in entry
        assert entry["paper"] == PAPER[entry["case"]]
    assert results["not_available"] == [7, 5] and results["not_converged"] == []
    assert results["converged"] is True          # nothing failed: nothing was tried
    assert results["complete"] is True
    assert json.loads((tmp_path / "results.json").read_text()) == results
    markdown = (tmp_path / "results.md").read_text()
    assert "| 5 | not available | | | | |" in markdown
    assert "- case 7 not available: paper case 7 is the path problem" in markdown
    assert "max tracking error mm 12.7" in markdown      # the paper's figures, all the same
    assert not list(tmp_path.glob("case*"))
    assert any(line.startswith("case 5 [") and "not available" in line for line in lines)


def test_a_case_that_does_not_converge_is_written_and_reported(
        stand_in: dict[int, str], drawn: list[dict], quick: pinflex.Solution,
        tmp_path: Path) -> None:
    stand_in[2] = "the refinement to tol did not converge: test"
    lines: list[str] = []
    results = reproduce(tmp_path, cases=(2, 3, 4), html=False, progress=lines.append, n_modes=1)
    status = {e["case"]: e["status"] for e in results["cases"]}
    assert status == {2: "not converged", 3: "converged", 4: "converged"}
    entry = results["cases"][0]
    assert entry["reason"] == "the refinement to tol did not converge: test"
    assert entry["metrics"]["converged"] is False
    assert results["converged"] is False and results["not_converged"] == [2]
    # the failed case's files are written, and its solution says so
    assert json.loads((tmp_path / "case2.json").read_text())["converged"] is False
    assert (tmp_path / "figures" / "case2_overview.png").is_file()
    assert not list(tmp_path.glob("*.html"))
    # the overlay holds the converged cases only
    assert results["overlays"] == {"cases1-4": {
        "cases": [3, 4], "figures": [f"figures/cases1-4_{name}.png" for name in FIGURE_NAMES]}}
    assert all((tmp_path / f).is_file() for f in results["overlays"]["cases1-4"]["figures"])
    markdown = (tmp_path / "results.md").read_text()
    assert "| 2 | not converged |" in markdown
    assert "- case 2 not converged: the refinement to tol did not converge: test" in markdown
    assert "- cases 3, 4 overlaid: `figures/cases1-4_*.png`" in markdown
    assert any("NOT CONVERGED" in line for line in lines)
    # each case's figures, then the overlay of the converged ones, labelled
    assert [(len(c["motions"]), c["labels"], c["prefix"]) for c in drawn] == [
        (1, None, "case2_"), (1, None, "case3_"), (1, None, "case4_"),
        (2, ["case 3", "case 4"], "cases1-4_")]
    assert drawn[-1]["motions"] == [quick, quick]


def test_an_interrupted_run_keeps_the_cases_it_finished(stand_in: dict[int, str], drawn: list[dict],
                                                        monkeypatch: pytest.MonkeyPatch,
                                                        tmp_path: Path) -> None:
    finished = reproduction.solve

    def solve(problem, tol, workers=None, progress=None):
        if drawn:                               # the first case is drawn: stop in the second
            raise KeyboardInterrupt
        return finished(problem, tol, workers, progress)

    monkeypatch.setattr(reproduction, "solve", solve)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path, cases=(3, 4), html=False, n_modes=1)
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["complete"] is False
    assert [(e["case"], e["status"]) for e in results["cases"]] == [(3, "converged")]
    assert "**Incomplete: the run was interrupted, or is still going.**" in (
        tmp_path / "results.md").read_text()


def test_the_command_line_exits_1_naming_the_case(stand_in: dict[int, str], drawn: list[dict],
                                                  tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    stand_in[4] = "no branch converged at the coarse tolerance: test"
    status = main(["reproduce", "--out", str(tmp_path), "--cases", "4", "--modes", "1",
                   "--no-html", "--quiet"])
    out, err = capsys.readouterr()
    assert status == 1
    assert err.splitlines() == ["pinflex reproduce: case 4 did not converge: no branch converged at "
                                "the coarse tolerance: test"]
    assert out.startswith("case 4: not converged, J = ")


@pytest.mark.parametrize(("arguments", "message"), [
    ({"cases": [9]}, "the paper has cases 1 to 8, got 9"),
    ({"cases": [True]}, "the paper has cases 1 to 8, got True"),
    ({"cases": []}, "no case selected"),
    ({"tol": 0.0}, "tol must lie in (0, 1), got 0.0"),
    ({"magnification": -1.0}, "magnification must be a positive number, got -1.0"),
    ({"n_modes": 0}, "n_modes must be an integer >= 1, got 0"),
])
def test_bad_arguments_write_nothing(tmp_path: Path, arguments: dict, message: str) -> None:
    out = tmp_path / "results"
    with pytest.raises(InputError) as info:
        reproduce(out, **arguments)
    assert str(info.value) == message
    assert not out.exists()


def test_the_table_sets_the_papers_figures_beside_ours(quick: pinflex.Solution) -> None:
    metrics = quick.metrics()
    results = {"pinflex": "0", "seconds": 1.0, "overlays": {},
               "settings": {"n_modes": 1, "tol": 1e-3, "html": True, "magnification": 10.0},
               "cases": [{"case": k, "paper": PAPER[k], "status": "converged", "metrics": metrics,
                          "seconds": 1.0} for k in (1, 4)]}
    markdown = results_markdown(results)
    assert "| case | measure | pinflex | paper |" in markdown
    rows = {tuple(cell.strip() for cell in line.strip("|").split(" | "))
            for line in markdown.splitlines() if line.startswith("| ")}
    speeds = ", ".join(f"{v:.3f}" for v in metrics["max_speed_rad_s"])
    assert ("1", "J", f"{metrics['cost']:.6g}", "–") in rows
    assert ("", "max \\|delta\\| mm", f"{metrics['max_deflection_mm']:.3f}", "1.37") in rows
    assert ("", "rigid-tip path cm", f"{100 * metrics['path_length_m']:.1f}", "33") in rows
    assert ("", "max \\|dtheta_i\\| rad/s", speeds, "0.82, 1.6, 0.79") in rows
    assert ("", "max \\|tau_i\\| N m", ", ".join(f"{v:.4g}" for v in metrics["max_torque_Nm"]),
            "0.055, 0.02, 0.046") in rows
    peaks = ", ".join(f"{v:.3f}" for v in metrics["deflection_peak_times_s"])
    assert ("", "deflection peaks s (1st, 2nd half)", peaks, "0.09, 2.88") in rows
    # the paper's own speeds in case 1 break its 0.5 rad/s bound; in case 4 nothing does
    violations = [row for row in rows if row[1] == "limit violations"]
    assert {row[3] for row in violations} == {"speed 0.32, 1.1, 0.29 rad/s", "none"}
    torque = ", ".join(f"{v:.3g}" for v in metrics["torque_violation_Nm"])
    assert all(row[2] == f"torque {torque} N m" for row in violations)
    assert "- the animations draw the beam's deflection magnified 10 times" in markdown


def test_the_tracking_error_of_a_path_problem_is_measured() -> None:
    """For a problem with a desired path the table gets our largest tracking error (the paper
    gives 12.7 mm for case 5), from the problem's own tracking_error."""
    t = np.linspace(0.0, 1.0, 5)
    error = np.zeros((5, 2))
    error[3] = [0.003, 0.004]
    problem = SimpleNamespace(tracking_error=lambda x, times: (error, None))
    solution = SimpleNamespace(problem=problem, x=np.zeros((5, 2)), t=t,
                               metrics=lambda: {"cost": 1.0})
    assert reproduction._metrics(solution) == {"cost": 1.0, "max_tracking_error_mm": 5.0}
    given = SimpleNamespace(problem=problem, metrics=lambda: {"max_tracking_error_mm": 2.0})
    assert reproduction._metrics(given) == {"max_tracking_error_mm": 2.0}


@pytest.mark.slow
def test_full_reproduction(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Every case at the default tolerance, 2 modes, through the command line."""
    status = main(["reproduce", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert status == 0, err
    results = json.loads((tmp_path / "results.json").read_text())
    assert [e["case"] for e in results["cases"]] == list(CASES)
    assert results["settings"]["tol"] == 1e-6 and results["settings"]["n_modes"] == 2
    for entry in results["cases"]:
        k = entry["case"]
        assert entry["status"] in ("converged", "not available"), entry
        if k <= 4:
            assert entry["status"] == "converged"
        if entry["status"] == "converged":
            assert entry["metrics"]["hamiltonian_variation"] < 1e-6
            for name in (f"case{k}.npz", f"case{k}.json", f"case{k}.html",
                         f"figures/case{k}_overview.png"):
                assert (tmp_path / name).is_file(), name
        assert f"case {k}:" in out
    assert results["overlays"]["cases1-4"]["cases"] == [1, 2, 3, 4]
    # the paper's figures as docs/results.md reports them (2 modes, tol 1e-6)
    deflection = {e["case"]: e["metrics"]["max_deflection_mm"] for e in results["cases"][:4]}
    assert deflection == pytest.approx({1: 2.25, 2: 4.22, 3: 9.00, 4: 9.51}, abs=0.01)
    assert "case 4 [" in err and "refining to tol 1e-06" in err
