"""pinflex.reproduction: the folder a reproduction writes, cases not available or not converged.

The solver is replaced by a stand-in returning one quick solution (1 mode, tol 1e-3), and the
figures by a recorder, where the test is about the bookkeeping; a path case is solved for real on
one branch (1 mode, tol 1e-3); tests/test_cli.py runs a real reduced reproduction, and the slow
tests below a reduced path case through the command line and the full reproduction.
"""

from __future__ import annotations

import copy
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pinflex
import pinflex.paper.notes as notes
import pinflex.paper.reproduction as reproduction
from pinflex import InputError
from pinflex.app.cli import main
from pinflex.paper.reproduction import CASES, PAPER, reproduce, results_markdown
from pinflex.viz.plots import FIGURES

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

    def paper_case(k, arm=None, formulation="constrained"):
        asked.append(k)
        return real(k, arm=arm, formulation=formulation)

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

    def save_figures(motions, folder, labels=None, prefix="", tracking_limit=None, title=None):
        motions = motions if isinstance(motions, list) else [motions]
        calls.append({"motions": motions, "labels": labels, "prefix": prefix, "title": title})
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

    def paper_case(k, arm=None, formulation="constrained"):
        if k in missing:
            raise InputError(f"paper case {k} is the path problem (example 2), not implemented yet")
        return real(k, arm=arm, formulation=formulation)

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
    # the titles name the case and its weights (the plots add "not converged" themselves)
    assert drawn[0]["title"] == "Case 2: w_phi 1, w_tau 100, w_v 0.01"
    assert drawn[-1]["title"].startswith("Cases 3, 4")
    assert entry["converged"] is False and results["cases"][1]["converged"] is True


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


@pytest.mark.parametrize(("arguments", "named"), [
    ({"cases": [9]}, "9"),
    ({"cases": [True]}, "True"),
    ({"cases": []}, "case"),
    ({"tol": 0.0}, "tol"),
    ({"tol": "1e-3"}, "tol"),
    ({"magnification": -1.0}, "magnification"),
    ({"n_modes": 0}, "n_modes"),
    ({"formulation": "rigid"}, "'rigid'"),
])
def test_bad_arguments_write_nothing(tmp_path: Path, arguments: dict, named: str) -> None:
    """Each refused before any work, the error naming the argument (or the value) at fault."""
    out = tmp_path / "results"
    with pytest.raises(InputError) as info:
        reproduce(out, **arguments)
    assert named in str(info.value)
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


def test_the_deflection_is_measured_signed_averaged_and_by_its_first_peak(
        quick: pinflex.Solution) -> None:
    metrics = reproduction._metrics(quick)
    assert {k: v for k, v in metrics.items() if k in quick.metrics()} == quick.metrics()
    low, high = metrics["deflection_range_mm"]
    assert low == pytest.approx(1e3 * quick.delta.min()) and high == pytest.approx(1e3 * quick.delta.max())
    assert max(-low, high) == pytest.approx(metrics["max_deflection_mm"])
    assert 0 < metrics["mean_abs_deflection_mm"] < metrics["max_deflection_mm"]
    assert 0 < metrics["first_deflection_peak_s"] <= metrics["deflection_peak_times_s"][0]


def test_the_first_peak_skips_ripple_below_a_tenth_of_the_largest() -> None:
    t = np.linspace(0.0, 1.0, 11)
    values = np.array([0.0, 0.05, 0.0, -0.5, -1.0, -0.4, 0.3, 2.0, 1.0, 0.5, 0.0])
    assert reproduction.first_peak(t, values) == pytest.approx(0.4)       # |-1.0| at 0.4 s
    assert reproduction.first_peak(t, values, share=0.6) == pytest.approx(0.7)
    assert reproduction.first_peak(t, np.zeros(11)) is None
    assert reproduction.first_peak(t, t) is None                           # no peak inside


def synthetic(k: int, metrics: dict, formulation: str = "constrained") -> dict:
    return {"pinflex": "0", "seconds": 1.0, "overlays": {}, "complete": True,
            "settings": {"cases": [k], "n_modes": 1, "tol": 1e-3, "html": False,
                         "magnification": 10.0, "formulation": formulation},
            "cases": [{"case": k, "paper": PAPER[k], "status": "converged", "metrics": metrics,
                       "seconds": 1.0, "formulation": formulation}]}


def table_rows(markdown: str) -> dict[tuple[str, str], tuple[str, str]]:
    """{(case, measure): (pinflex, paper)} of the comparison table (case filled down)."""
    rows, case = {}, ""
    for line in markdown.split("## Figures")[1].splitlines():
        if line.startswith("| ") and not line.startswith("| case"):
            cells = [cell.strip() for cell in line.strip().strip("|").split(" | ")]
            case = cells[0] or case
            rows[(case, cells[1])] = (cells[2], cells[3])
    return rows


def test_the_table_of_a_path_case_gives_example_2s_figures(quick: pinflex.Solution) -> None:
    """The rows of a path case, the paper's signed deflections and its bounds (stand-in metrics:
    the real ones are the test below)."""
    metrics = {**reproduction._metrics(quick), "max_tracking_error_mm": 17.5,
               "max_path_deviation_mm": 2e-6, "tracking_violation_mm": 1.5,
               "speed_violation_rad_s": [0.0, 0.506, 0.0179]}           # case 8's, constrained
    rows = table_rows(results_markdown(synthetic(5, metrics)))
    assert rows[("5", "delta min, max mm")][1] == "-12.46, –"
    assert rows[("5", "max tracking error mm (elastic tip)")] == ("17.50", "12.7")
    assert rows[("5", "max path deviation mm (rigid tip)")] == ("2.0e-06", "0 (held on the path)")
    assert rows[("5", "max \\|tau_i\\| N m")][1] == "0.088 (max over the joints)"
    torque = ", ".join(f"{v:.3g}" for v in metrics["torque_violation_Nm"])
    # the paper's 0.088 N m breaks 0.06 N m; its 12.7 mm keeps within 16 mm
    assert rows[("5", "limit violations (0.06 N m, 16 mm)")] == (
        f"torque {torque} N m; tracking 1.5 mm", "torque 0.028 N m")
    assert ("5", "rigid-tip path cm") not in rows and ("5", "limit violations") not in rows
    assert rows[("5", "beyond the URDF's speed limit")] == ("speed 0, 0.506, 0.0179 rad/s",
                                                            "– (no speed bound in example 2)")
    rows = table_rows(results_markdown(synthetic(6, metrics, "elastic")))
    assert rows[("6", "delta min, max mm")][1] == "-2.7, 4.1"
    assert rows[("6", "mean \\|delta\\| mm")] == (f"{metrics['mean_abs_deflection_mm']:.3f}", "1.44")
    assert rows[("6", "max path deviation mm (rigid tip)")] == ("2.0e-06", "–")
    assert rows[("6", "limit violations (0.06 N m, 16 mm)")][1] == "–"
    rows = table_rows(results_markdown(synthetic(8, metrics)))
    assert rows[("8", "J")][1] == "1.29"
    assert rows[("8", "limit violations (0.06 N m, 16 mm)")][1] == "none"
    assert rows[("8", "first deflection peak (overshoot) s")][1] == "0.12"


@pytest.fixture(scope="module")
def path_case(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """reproduce(cases=(8,), tol=1e-3, n_modes=1), the paper's constrained case 8 solved for
    real on its own branch only (a few seconds; every branch takes about 20 s), no HTML."""
    folder = tmp_path_factory.mktemp("path_case")
    real = reproduction.solve

    def one_branch(problem, tol, workers=None, progress=None):
        return real(problem, tol=tol, workers=workers, progress=progress, branches=False)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(reproduction, "solve", one_branch)
        results = reproduce(folder, cases=(8,), tol=1e-3, n_modes=1, html=False)
    return folder, results


def test_a_path_case_is_reproduced_with_its_rows(path_case: tuple[Path, dict]) -> None:
    folder, results = path_case
    assert results["settings"]["formulation"] == "constrained"
    (entry,) = results["cases"]
    assert entry["status"] == "converged" and entry["formulation"] == "constrained"
    assert entry["weights"] == {"w_phi": 1.0, "w_tau": 14.0, "w_e": 40.0}
    m = entry["metrics"]
    saved = pinflex.load_solution(folder / "case8")
    assert type(saved.problem) is pinflex.PathConstrained
    again = json.loads(json.dumps(saved.metrics()))
    assert m["cost_terms"] == pytest.approx(again.pop("cost_terms"), rel=1e-12)
    assert {k: m[k] for k in again} == again
    # the rigid tip is held on the path, so the elastic tip's error is the deflection
    assert m["max_path_deviation_mm"] < 1e-3
    assert m["max_tracking_error_mm"] == pytest.approx(m["max_deflection_mm"], rel=1e-3)
    assert m["deflection_range_mm"][0] < 0 < m["deflection_range_mm"][1]
    assert (folder / "figures" / "case8_tracking_error.png").is_file()
    markdown = (folder / "results.md").read_text()
    assert "Cases 5-8 in the **constrained** formulation, the paper's" in markdown
    rows = table_rows(markdown)
    low, high = m["deflection_range_mm"]
    assert rows[("8", "delta min, max mm")] == (f"{low:.2f}, {high:.2f}", "–")
    assert rows[("8", "max tracking error mm (elastic tip)")] == (f"{m['max_tracking_error_mm']:.2f}",
                                                                  "–")
    assert rows[("8", "max path deviation mm (rigid tip)")][1] == "0 (held on the path)"
    assert rows[("8", "J")] == (f"{m['cost']:.6g}", "1.29")
    over = [v for v in m["torque_violation_Nm"] if v > 0]
    assert rows[("8", "limit violations (0.06 N m, 16 mm)")] == (
        "none" if not over and m["tracking_violation_mm"] == 0 else rows[("8", "limit violations "
                                                                      "(0.06 N m, 16 mm)")][0],
        "none")
    assert m["tracking_violation_mm"] == 0.0                       # 1 mode: about 4 mm of 16
    for measure in ("max \\|delta\\| mm", "mean \\|delta\\| mm", "first deflection peak (overshoot) s",
                    "max \\|dtheta_i\\| rad/s", "max \\|tau_i\\| N m", "the paper's remark"):
        assert ("8", measure) in rows, measure


def test_the_elastic_formulation_is_recorded(stand_in: dict[int, str], drawn: list[dict],
                                             monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    asked = []
    real = reproduction.paper_case

    def paper_case(k, arm=None, formulation="constrained"):
        asked.append((k, formulation))
        return real(k, arm=arm, formulation=formulation)

    monkeypatch.setattr(reproduction, "paper_case", paper_case)
    results = reproduce(tmp_path, cases=(4, 5), html=False, n_modes=1, formulation="elastic")
    assert asked == [(4, "elastic"), (5, "elastic")]
    assert results["settings"]["formulation"] == "elastic"
    assert "formulation" not in results["cases"][0] and results["cases"][1]["formulation"] == "elastic"
    assert "Cases 5-8 in the **elastic** formulation" in (tmp_path / "results.md").read_text()
    results = reproduce(tmp_path, cases=(4,), html=False, n_modes=1)
    assert "formulation" not in (tmp_path / "results.md").read_text()


def test_the_command_line_passes_the_formulation(stand_in: dict[int, str], drawn: list[dict],
                                                 tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["reproduce", "--out", str(tmp_path), "--cases", "5", "--modes", "1",
                   "--formulation", "elastic", "--no-html", "--quiet"])
    assert status == 0
    assert json.loads((tmp_path / "results.json").read_text())["settings"]["formulation"] == "elastic"
    with pytest.raises(SystemExit):
        main(["reproduce", "--formulation", "rigid"])
    assert "argument --formulation: invalid choice: 'rigid'" in capsys.readouterr().err


@pytest.mark.slow
def test_a_reduced_path_case_through_the_command_line(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """``pinflex reproduce --cases 8 --tol 1e-3 --modes 1``: every branch, about 20-40 s."""
    status = main(["reproduce", "--out", str(tmp_path), "--cases", "8", "--tol", "1e-3",
                   "--modes", "1", "--no-html", "--quiet"])
    out, _ = capsys.readouterr()
    assert status == 0
    assert re.fullmatch(r"case 8: converged, J = [\d.e-]+, max \|delta\| \d+\.\d{3} mm, max tracking "
                        r"error \d+\.\d\d mm, branch [+-]{2} \(\d+\.\d s\)", out.splitlines()[0])
    rows = table_rows((tmp_path / "results.md").read_text())
    for measure in ("delta min, max mm", "max tracking error mm (elastic tip)",
                    "max path deviation mm (rigid tip)", "limit violations (0.06 N m, 16 mm)"):
        assert ("8", measure) in rows, measure
    metrics = json.loads((tmp_path / "results.json").read_text())["cases"][0]["metrics"]
    assert metrics["max_path_deviation_mm"] < 1e-3 and metrics["tracking_violation_mm"] == 0.0


@pytest.mark.slow
def test_full_reproduction(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Every case at the default tolerance, 2 modes, through the command line."""
    status = main(["reproduce", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert status == 0, err
    results = json.loads((tmp_path / "results.json").read_text())
    assert [e["case"] for e in results["cases"]] == list(CASES)
    assert results["settings"]["tol"] == 1e-6 and results["settings"]["n_modes"] == 2
    assert results["settings"]["formulation"] == "constrained"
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


def test_reproduce_and_read_problem_are_exported_without_importing_matplotlib() -> None:
    assert pinflex.reproduce is reproduce
    assert pinflex.read_problem is pinflex.app.problem_file.read_problem
    script = ("import sys, pinflex; assert 'matplotlib' not in sys.modules; pinflex.reproduce; "
              "assert 'matplotlib' in sys.modules")
    subprocess.run([sys.executable, "-c", script], check=True, timeout=60)


def test_the_end_layers_are_measured() -> None:
    t = np.linspace(0.0, 3.0, 3001)
    tau = np.column_stack([np.where(t < 0.01, 2.0, 0.1 * np.sin(t)), 0.05 * np.cos(t)])
    measures = notes.end_layer_measures(t, tau)
    assert measures["duration_s"] == 3.0
    assert measures["torque_peak_times_s"] == [0.0, 0.0]
    inside = (t >= notes.END_SHARE * 3.0) & (t <= 3.0 - notes.END_SHARE * 3.0)
    np.testing.assert_allclose(measures["max_torque_between_ends_Nm"],
                               np.abs(tau[inside]).max(axis=0))


def _entry(k: int, weights: dict, **metrics: object) -> dict:
    base = {"cost": 1.0, "max_deflection_mm": 4.0, "torque_violation_Nm": [0.0, 0.0, 0.0],
            "max_torque_Nm": [0.01] * 3, "first_deflection_peak_s": 0.1}
    return {"case": k, "status": "converged", "weights": weights, "paper": PAPER[k],
            "metrics": {**base, **metrics}}


def test_results_md_explains_end_layers_and_one_problem_from_the_runs_figures() -> None:
    layers = {"duration_s": 3.0, "torque_peak_times_s": [0.0, 3.0, 0.001],
              "max_torque_between_ends_Nm": [0.1, 0.1, 0.1]}
    cases = [_entry(4, {"w_phi": 50, "w_tau": 1, "w_v": 50}, **layers,
                    torque_violation_Nm=[1.2, 0.4, 1.7]),
             _entry(1, {"w_phi": 1e3, "w_tau": 1, "w_v": 1e-3}, **layers,   # not speed-dominated
                    torque_violation_Nm=[0.0, 0.0, 0.01]),
             _entry(5, {"w_phi": 1, "w_tau": 1, "w_e": 100}, first_deflection_peak_s=0.65),
             _entry(6, {"w_phi": 100, "w_tau": 1, "w_e": 1}, first_deflection_peak_s=0.65),
             _entry(7, {"w_phi": 1, "w_tau": 100, "w_e": 1}, first_deflection_peak_s=0.65)]
    results = {"settings": {"formulation": "constrained"}, "cases": cases}
    found = notes.notes(results)
    layer_notes = [n for n in found if "end layers" in n]
    assert len(layer_notes) == 1 and layer_notes[0].startswith("Case 4")
    same = [n for n in found if n.startswith("Cases ")]
    assert len(same) == 1 and same[0].startswith("Cases 5 and 6")      # 7 differs in w_tau
    assert any("0.65" in n for n in found)                             # the late first peak
    elastic = notes.notes({**results, "settings": {"formulation": "elastic"}})
    assert not [n for n in elastic if n.startswith("Cases ")]          # separated there
    assert len(elastic) == len(found) - 2
    for entry in cases:
        entry["status"] = "not converged"
    assert notes.notes(results) == []                                  # nothing to explain


def test_reproduce_validate_replays_the_validated_cases_on_exudyn(
        stand_in: dict[int, str], drawn: list[dict], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("exudyn")
    real = reproduction.validate_solution

    def coarse(solution, label="", modes=(), stiffened=()):   # coarse: a second, not ten
        assert (modes, stiffened) == (reproduction.VALIDATION_MODES,
                                      reproduction.VALIDATION_STIFFENED)
        return real(solution, elements=(4, 8), step=4e-3, tolerance=0.05, window=1.0, label=label,
                    stiffened=(1,))

    monkeypatch.setattr(reproduction, "validate_solution", coarse)
    status = main(["reproduce", "--out", str(tmp_path), "--cases", "1,4", "--modes", "1",
                   "--no-html", "--quiet", "--validate"])
    out = capsys.readouterr().out
    assert status == 0
    found = json.loads((tmp_path / "results.json").read_text())["validation"]
    assert list(found) == ["4"]                     # case 1 is not one of VALIDATED
    assert found["4"]["files"] == ["validation/case4_validation.json",
                                   "validation/case4_validation.png"]
    assert (tmp_path / "validation" / "case4_validation.png").stat().st_size > 0
    peak = found["4"]["models"][0]["peak_mm"]
    assert f"pinflex solution, 1 modes {peak:.4f} mm" in out
    assert [m["geometric_stiffening"] for m in found["4"]["models"]] == [False, True]
    assert "## Validation: the joint motion replayed" in (tmp_path / "results.md").read_text()
