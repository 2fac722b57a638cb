"""The ``pinflex`` command line: each verb, its output and its user errors.

The verbs that solve run on the paper arm with one mode at tol 1e-3 (a few seconds each).
"""

from __future__ import annotations

import contextlib
import copy
import io
import itertools
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pinflex
import pinflex.app.cli as cli
from pinflex import FlexibleArm, bundled_model
from pinflex.app.cli import main
from pinflex.io.serialisation import problem_to_dict
from pinflex.solvers.records import Stage
from pinflex.viz.plots import FIGURES

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"
EXAMPLE = ROOT / "examples" / "case4.toml"
FIGURE_NAMES = [name for name in FIGURES if name != "tracking_error"]
PAPER_TABLE = MODELS / "paper_arm.toml"
# a row of the modes table: index, beta L, omega, f, a_j, b_j, Mphi_jj
MODE_ROW = re.compile(r"^\s+(\d+)\s+(\d+\.\d{6})\s+(\d+\.\d{4})\s+\d+\.\d{4}(\s+-?\d+\.\d{5}){3}$",
                      re.MULTILINE)


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def user_error(capsys: pytest.CaptureFixture[str], command: str, *argv: str) -> str:
    """Run a failing command: status 2, nothing on stdout, one line on stderr; return it."""
    status, out, err = run(capsys, command, *argv)
    assert status == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"pinflex {command}: error: ")
    return lines[0]


def user_error_allowing_output(capsys: pytest.CaptureFixture[str], command: str, *argv: str) -> str:
    """As :func:`user_error`, for a failure after the command has printed what it read."""
    status = main([command, *argv])
    _, err = capsys.readouterr()
    assert status == 2
    lines = err.splitlines()
    assert len(lines) == 1, err
    return lines[0]


def mode_rows(out: str) -> list[tuple[int, float]]:
    return [(int(m.group(1)), float(m.group(3))) for m in MODE_ROW.finditer(out)]


def run_module(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pinflex", *argv], capture_output=True,
                          text=True, timeout=60)


# ---------------------------------------------------------------------------------------------
# pinflex model
# ---------------------------------------------------------------------------------------------


def test_model_default_is_the_paper_arm(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "model")
    assert (status, err) == (0, "")
    assert "arm 'paper_arm' from " in out and str(bundled_model("paper_arm")) in out
    assert "3 revolute joints, flexible link 'link3', 2 modes" in out
    assert "6.2695" in out and "91.2261" in out
    assert mode_rows(out) == [(1, 6.2695), (2, 91.2261)]
    assert "stretched tip sigma(0) = [1.4 0. ] m" in out


def test_model_of_a_given_file(capsys: pytest.CaptureFixture[str]) -> None:
    path = bundled_model("four_link")
    status, out, err = run(capsys, "model", str(path))
    assert (status, err) == (0, "")
    assert f"arm 'four_link' from {path}" in out
    assert "4 revolute joints, flexible link 'link4', 2 modes" in out
    for name in ("joint1", "joint2", "joint3", "joint4"):
        assert re.search(rf"^\s+{name}\s", out, re.MULTILINE), name
    omega = FlexibleArm.from_urdf(path).natural_frequencies()
    assert [row[1] for row in mode_rows(out)] == [round(w, 4) for w in omega]


def test_model_shows_the_urdfs_position_range(capsys: pytest.CaptureFixture[str],
                                              tmp_path: Path) -> None:
    text = bundled_model("paper_arm").read_text()
    text = text.replace('lower="-6.283185307179586" upper="6.283185307179586"',
                        'lower="-1" upper="0.6"', 1)
    path = tmp_path / "arm.urdf"
    path.write_text(text.replace('<joint name="joint3" type="revolute">',
                                 '<joint name="joint3" type="continuous">'))
    status, out, err = run(capsys, "model", str(path))
    assert (status, err) == (0, "")
    rows = [line.split() for line in out.splitlines() if re.match(r"^\s+joint\d\s", line)]
    assert [row[-1] for row in rows] == ["-1.000..0.600", "-6.283..6.283", "none"]


@pytest.mark.parametrize("name", ["ur5_flexible_forearm", "panda_flexible_tool"])
def test_model_of_a_spatial_arm_gives_each_familys_frequencies(
        capsys: pytest.CaptureFixture[str], name: str) -> None:
    from conftest import robot_arm

    arm = robot_arm(name)
    status, out, err = run(capsys, "model", str(bundled_model(name)))
    assert (status, err) == (0, "")
    [beam] = [link.beam for link in arm.flexible_links]
    sections = re.split(r"\n\s*\n", out)
    families = [("bending along y", beam.bending_y), ("bending along z", beam.bending_z),
                ("torsion about x", beam.torsion)]
    numbers = []
    for label, family in families:
        [section] = [part for part in sections if part.strip().startswith(label)]
        # mode, eigenvalue, omega rad/s, f Hz, then the family's modal integrals
        rows = [line.split() for line in section.splitlines()[2:]]
        if family is None:
            assert "rigid" in section and not rows
            continue
        omega = family.natural_frequencies
        assert [float(row[2]) for row in rows] == [round(w, 4) for w in omega]
        assert [float(row[3]) for row in rows] == [round(w / (2.0 * np.pi), 4) for w in omega]
        numbers += [int(row[0]) for row in rows]
    # numbered as the link's modal coordinates [phi_y, phi_z, theta]
    assert numbers == list(range(1, beam.n_modes + 1))


def test_model_modes_option(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "model", "--modes", "4")
    assert (status, err) == (0, "")
    assert "4 modes: q = [theta_1..3, phi_1..4]" in out
    rows = mode_rows(out)
    assert [index for index, _ in rows] == [1, 2, 3, 4]
    assert rows[:2] == [(1, 6.2695), (2, 91.2261)]
    assert all(a < b for (_, a), (_, b) in itertools.pairwise(rows))


def test_model_missing_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "absent.urdf"
    line = user_error(capsys, "model", str(path))
    assert line == f"pinflex model: error: URDF file not found: {path}"


def test_model_malformed_xml(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "broken.urdf"
    path.write_text(bundled_model("paper_arm").read_text().replace("</robot>", "</robo>"))
    line = user_error(capsys, "model", str(path))
    assert f"malformed XML in {path}" in line


def test_model_zero_modes(capsys: pytest.CaptureFixture[str]) -> None:
    line = user_error(capsys, "model", "--modes", "0")
    assert "n_modes must be an integer >= 1, got 0" in line


def test_model_bad_pinflex_element(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(bundled_model("paper_arm").read_text().replace('length="0.8"', 'length="x"'))
    line = user_error(capsys, "model", str(path))
    assert f"{path} <flexible_link link='link3'>: attribute 'length' = 'x' is not a number" in line


def test_model_pinocchio_failure_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "orphan.urdf"
    text = bundled_model("paper_arm").read_text()
    path.write_text(text.replace('<parent link="link1"/>\n    <child link="link2"/>',
                                 '<parent link="link0"/>\n    <child link="link2"/>'))
    result = run_module("model", str(path))
    assert result.returncode == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1
    # urdfdom's own explanation, which it prints on stderr, is carried into the one line
    assert lines[0].startswith(f"pinflex model: error: Pinocchio cannot build a model from {path}: "
                               "Failed to build tree: parent link [link0] of joint [joint2] not found")


# ---------------------------------------------------------------------------------------------
# pinflex urdf
# ---------------------------------------------------------------------------------------------


def test_urdf_writes_a_loadable_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out_path = tmp_path / "arms" / "paper.urdf"
    status, out, err = run(capsys, "urdf", str(PAPER_TABLE), "-o", str(out_path))
    assert (status, err) == (0, "")
    assert out == f"wrote {out_path} (3 links, flexible 'link3')\n"
    arm = FlexibleArm.from_urdf(out_path)
    reference = FlexibleArm.from_urdf(bundled_model("paper_arm"))
    q = np.array([0.3, -0.7, 1.1, 0.01, -0.002])
    np.testing.assert_allclose(arm.mass_matrix(q), reference.mass_matrix(q), rtol=1e-13)


def test_urdf_default_output_is_beside_the_table(capsys: pytest.CaptureFixture[str],
                                                 tmp_path: Path) -> None:
    table = tmp_path / "two_link_vertical.toml"
    table.write_text((MODELS / "two_link_vertical.toml").read_text())
    status, out, _ = run(capsys, "urdf", str(table))
    assert status == 0
    written = tmp_path / "two_link_vertical.urdf"
    assert out.startswith(f"wrote {written} (2 links")
    assert written.read_text() == (MODELS / "two_link_vertical.urdf").read_text()


def test_urdf_unknown_key(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    table = tmp_path / "arm.toml"
    table.write_text("colour = 'red'\n" + PAPER_TABLE.read_text())
    out_path = tmp_path / "arm.urdf"
    line = user_error(capsys, "urdf", str(table), "-o", str(out_path))
    assert f"{table}: unknown key(s) colour" in line
    assert not out_path.exists()


def test_urdf_missing_table(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    line = user_error(capsys, "urdf", str(tmp_path / "absent.toml"))
    assert line.endswith(f"parameter file not found: {tmp_path / 'absent.toml'}")


# ---------------------------------------------------------------------------------------------
# pinflex reproduce
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str, str]:
    """``pinflex reproduce --cases 4 --tol 1e-3 --modes 1``, run once: (folder, status, out, err)
    (capsys is per test: the output is captured by hand)."""
    folder = tmp_path_factory.mktemp("reproduce") / "results"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["reproduce", "--out", str(folder), "--cases", "4", "--tol", "1e-3",
                       "--modes", "1"])
    return folder, status, out.getvalue(), err.getvalue()


def test_reproduce_writes_the_folder(reproduced: tuple[Path, int, str, str]) -> None:
    folder, status, out, _ = reproduced
    assert status == 0
    for name in ("case4.npz", "case4.json", "case4.html", "results.json", "results.md",
                 *(f"figures/case4_{figure}.png" for figure in FIGURE_NAMES)):
        assert (folder / name).is_file(), name
    assert not (folder / "figures" / "cases1-4_overview.png").exists()   # one case: no overlay
    lines = out.splitlines()
    assert re.fullmatch(r"case 4: converged, J = 14\.6\d*, max \|delta\| 9\.5\d\d mm, branch \+\+ "
                        r"\(\d+\.\d s\)", lines[0]), lines[0]
    assert lines[1].startswith(f"wrote {folder / 'results.md'} and {folder / 'results.json'} (")


def test_reproduce_results_json_has_the_metrics(reproduced: tuple[Path, int, str, str]) -> None:
    folder = reproduced[0]
    results = json.loads((folder / "results.json").read_text())
    assert results["settings"] == {"cases": [4], "tol": 1e-3, "n_modes": 1,
                                   "formulation": "constrained", "html": True,
                                   "magnification": 10.0,
                                   "arm": str(bundled_model("paper_arm")), "validate": False}
    (entry,) = results["cases"]
    assert entry["case"] == 4 and entry["status"] == "converged"
    assert entry["weights"] == {"w_phi": 50.0, "w_tau": 1.0, "w_v": 50.0}
    saved = pinflex.load_solution(folder / "case4")
    extra = ("deflection_range_mm", "mean_abs_deflection_mm", "first_deflection_peak_s",
             "duration_s", "torque_peak_times_s", "max_torque_between_ends_Nm")
    assert {k: v for k, v in entry["metrics"].items() if k not in extra} == json.loads(
        json.dumps(saved.metrics()))
    assert max(np.abs(entry["metrics"]["deflection_range_mm"])) == pytest.approx(
        entry["metrics"]["max_deflection_mm"])
    assert "formulation" not in entry             # a point-to-point case
    assert entry["paper"]["max_torque_Nm"] == [0.055, 0.020, 0.046]
    assert entry["files"]["html"] == "case4.html"
    assert results["converged"] is True and results["not_converged"] == []
    assert entry["seconds"] >= entry["seconds_solve"] > 0


def test_reproduce_results_md_has_the_table(reproduced: tuple[Path, int, str, str]) -> None:
    folder = reproduced[0]
    markdown = (folder / "results.md").read_text()
    metrics = json.loads((folder / "results.json").read_text())["cases"][0]["metrics"]
    assert "with 1 mode, solve_bvp tol 0.001" in markdown
    assert "| case | measure | pinflex | paper |" in markdown
    speeds = ", ".join(f"{v:.3f}" for v in metrics["max_speed_rad_s"])
    assert f"| 4 | J | {metrics['cost']:.6g} | – |" in markdown
    assert f"|  | max \\|dtheta_i\\| rad/s | {speeds} | 0.15, 0.4, 0.38 |" in markdown
    assert "|  | max \\|tau_i\\| N m | " in markdown and " | 0.055, 0.02, 0.046 |" in markdown
    assert "animation `case4.html`" in markdown and "magnified 10 times" in markdown


def test_reproduce_progress_names_the_case_the_step_and_the_time(
        reproduced: tuple[Path, int, str, str]) -> None:
    err = reproduced[3]
    lines = err.splitlines()
    assert all(line.startswith("case 4 [") or line.startswith("all done in ") for line in lines), err
    assert any("seed from branch" in line and "direct collocation" in line for line in lines)
    assert any("refining to tol 0.001" in line for line in lines)
    assert re.search(r"^case 4 \[ *\d+\.\d s\] converged; solve \d+\.\d s, files \d+\.\d s$", err,
                     re.MULTILINE)


def test_reproduce_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for option in ("--out DIR", "--cases LIST", "--tol TOL", "--modes M", "--no-html",
                   "pinflex-results", "not available", "--formulation {constrained,elastic}"):
        assert option in out, option


def test_reproduce_bad_modes(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    line = user_error(capsys, "reproduce", "--modes", "0", "--out", str(tmp_path / "r"))
    assert line == "pinflex reproduce: error: n_modes must be an integer >= 1, got 0"
    assert not (tmp_path / "r").exists()


def test_reproduce_bad_tol(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    line = user_error(capsys, "reproduce", "--tol", "0", "--out", str(tmp_path / "r"))
    assert line == "pinflex reproduce: error: --tol must lie in (0, 1), got 0"


def test_reproduce_unwritable_folder(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    (tmp_path / "file").write_text("")
    line = user_error(capsys, "reproduce", "--out", str(tmp_path / "file" / "r"), "--cases", "4")
    assert line.startswith(f"pinflex reproduce: error: cannot create the folder {tmp_path / 'file' / 'r'}")


# ---------------------------------------------------------------------------------------------
# pinflex solve
# ---------------------------------------------------------------------------------------------

SMALL_PROBLEM = EXAMPLE.read_text().replace("n_modes = 2 ", "n_modes = 1 ")


def small_problem(folder: Path, text: str = SMALL_PROBLEM, name: str = "small.toml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


def solve_captured(path: Path) -> tuple[int, str, str]:
    """``pinflex solve PATH --tol 1e-3 --single-branch`` in a module-scoped fixture (where
    capsys is not available): (status, out, err)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["solve", str(path), "--tol", "1e-3", "--single-branch"])
    return status, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def solved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str, str]:
    """``pinflex solve small.toml --tol 1e-3 --single-branch``, the case-4 file on a 1-mode arm,
    with the default output folder: (folder, status, out, err)."""
    path = small_problem(tmp_path_factory.mktemp("solve"))
    return (path.parent / "small", *solve_captured(path))


def test_solve_writes_solution_figures_and_animation(solved: tuple[Path, int, str, str]) -> None:
    folder, status, out, err = solved
    assert status == 0, err
    names = ["small.npz", "small.json", *(f"{f}.png" for f in FIGURE_NAMES), "small.html"]
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)
    lines = out.splitlines()
    assert lines[0].startswith(f"{folder.parent / 'small.toml'}: point to point in 3 s, weights "
                               "w_phi=50, w_tau=1, w_v=50")
    assert lines[1].startswith("converged, branch ++: J = 14.6")
    assert lines[2] == f"wrote {len(names)} files to {folder}: " + ", ".join(names)
    saved = pinflex.load_solution(folder / "small")
    assert saved.converged and saved.problem.arm.n_modes == 1
    assert "seed from branch ++" in err and "branch +-" not in err   # one branch


def test_solve_not_converged_exits_1_and_writes_the_files(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
        solved: tuple[Path, int, str, str]) -> None:
    good = pinflex.load_solution(solved[0] / "small")

    def solve(problem, tol, branches, progress, guess, time_limit):
        bad = copy.copy(good)
        bad.converged = False
        bad.diagnostics = {"failure": "the refinement to tol did not converge: test"}
        return bad

    monkeypatch.setattr(cli, "solve", solve)
    path = small_problem(tmp_path)
    status = main(["solve", str(path), "--out", str(tmp_path / "out"), "--no-html"])
    out, err = capsys.readouterr()
    assert status == 1
    assert err.splitlines() == ["pinflex solve: not converged (the files say so): the refinement "
                                "to tol did not converge: test"]
    assert "NOT CONVERGED" in out
    assert json.loads((tmp_path / "out" / "small.json").read_text())["converged"] is False
    assert (tmp_path / "out" / "overview.png").is_file()
    assert not (tmp_path / "out" / "small.html").exists()


def test_solve_direct_starts_from_a_direct_solution(capsys: pytest.CaptureFixture[str],
                                                    tmp_path: Path) -> None:
    path = small_problem(tmp_path)
    status = main(["solve", str(path), "--tol", "1e-3", "--single-branch", "--direct",
                   "--no-html", "-q"])
    _, err = capsys.readouterr()
    assert status == 0, err
    saved = pinflex.load_solution(tmp_path / "small" / "small")
    assert saved.converged and saved.branch == "++"
    assert saved.cost == pytest.approx(14.68, rel=1e-3)     # the paper's case 4 on this arm
    assert [t["stage"] for t in saved.diagnostics["branches"]] == [Stage.WARM_START]


def test_solve_direct_takes_what_pontryagin_cannot(capsys: pytest.CaptureFixture[str],
                                                   tmp_path: Path) -> None:
    """The joint jerk with a torque limit: Pontryagin's minimiser cannot take it. Without
    --direct that is a user error naming the way out; with it the direct solution is the
    result, written and labelled so."""
    text = SMALL_PROBLEM.replace("duration = 3.0", "duration = 3.0\njerk_weight = 1e-2\n"
                                                   "torque_limit = 0.1")
    path = small_problem(tmp_path, text)
    line = user_error_allowing_output(capsys, "solve", str(path), "--no-html", "-q")
    assert line.startswith("pinflex solve: error: ") and line.endswith("(pinflex solve --direct)")
    status = main(["solve", str(path), "--direct", "--no-html", "-q"])
    _, err = capsys.readouterr()
    assert status == 0, err
    assert "Pontryagin's principle cannot take this problem" in err
    saved = pinflex.load_solution(tmp_path / "small" / "small")
    assert saved.converged and saved.method == "direct" and saved.jerk is not None
    assert saved.diagnostics["pontryagin_failure"]["kind"] == "unavailable"
    assert np.max(np.abs(saved.tau)) <= 0.1 * (1 + 1e-6)


def test_solve_the_example_is_the_papers_case_4(capsys: pytest.CaptureFixture[str],
                                                 monkeypatch: pytest.MonkeyPatch,
                                                 tmp_path: Path) -> None:
    """``pinflex solve examples/case4.toml`` solves paper_case(4) (the solve itself is stopped)."""
    seen = []

    def solve(problem, tol, branches, progress, guess, time_limit):
        seen.append((problem, tol, branches))
        raise pinflex.InputError("stopped by the test")

    monkeypatch.setattr(cli, "solve", solve)
    line = user_error_allowing_output(capsys, "solve", str(EXAMPLE), "--out", str(tmp_path))
    assert line == "pinflex solve: error: stopped by the test"
    ((problem, tol, branches),) = seen
    assert problem_to_dict(problem) == problem_to_dict(pinflex.paper_case(4))
    assert (tol, branches) == (1e-6, True)


def test_solve_check_only_reads_the_file(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "solve", str(EXAMPLE), "--check")
    assert (status, err) == (0, "")
    assert out == f"{EXAMPLE}: {pinflex.paper_case(4).describe()}\n"


def test_solve_without_the_joint_range(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "solve", str(EXAMPLE), "--check", "--no-joint-limits")
    assert (status, err) == (0, "")
    free = pinflex.paper_case(4).with_joint_limits(None)
    assert out == f"{EXAMPLE}: {free.describe()}\n" and "URDF's range" not in out
    assert "URDF's range" in pinflex.paper_case(4).describe()


def test_solve_missing_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    line = user_error(capsys, "solve", str(tmp_path / "absent.toml"))
    assert line == f"pinflex solve: error: problem file not found: {tmp_path / 'absent.toml'}"
    assert not (tmp_path / "absent").exists()


def test_solve_malformed_toml(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = small_problem(tmp_path, SMALL_PROBLEM.replace("w_tau = 1.0", "w_tau 1.0"))
    line = user_error(capsys, "solve", str(path))
    line_number = SMALL_PROBLEM.splitlines().index(
        next(row for row in SMALL_PROBLEM.splitlines() if row.startswith("w_tau"))) + 1
    assert line == (f"pinflex solve: error: {path}: malformed TOML: Expected '=' after a key in a "
                    f"key/value pair (at line {line_number}, column 7)")


def test_solve_unknown_key(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = small_problem(tmp_path, SMALL_PROBLEM.replace("[weights]", "[weights]\nw_e = 40.0"))
    line = user_error(capsys, "solve", str(path))
    assert line == (f"pinflex solve: error: {path}: unknown key 'w_e' in [weights] (allowed: "
                    "w_phi, w_tau, w_v)")
    assert not (tmp_path / "small").exists()


def test_solve_wrong_type(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = small_problem(tmp_path, SMALL_PROBLEM.replace("n_modes = 1", "n_modes = 'one'"))
    line = user_error(capsys, "solve", str(path))
    assert line == f"pinflex solve: error: {path}: 'arm.n_modes' must be an integer, got 'one' (a string)"


def test_solve_unreachable_goal(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = small_problem(tmp_path, SMALL_PROBLEM.replace("[1.27, 0.1]", "[1.27, 0.7]"))
    line = user_error(capsys, "solve", str(path))
    assert line.startswith(f"pinflex solve: error: {path}: goal tip position ")
    assert "is out of reach: 1.45 m from the base, the arm reaches 1.4 m" in line


PATH_EXAMPLE = ROOT / "examples" / "case8.toml"


@pytest.fixture(scope="module")
def solved_path(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str, str]:
    """``pinflex solve path.toml --tol 1e-3 --single-branch``, the case-8 file on a 1-mode arm
    (a few seconds): (folder, status, out, err)."""
    path = small_problem(tmp_path_factory.mktemp("solve_path"),
                         PATH_EXAMPLE.read_text().replace("n_modes = 2", "n_modes = 1"), "path.toml")
    return (path.parent / "path", *solve_captured(path))


def test_solve_a_path_problem(solved_path: tuple[Path, int, str, str]) -> None:
    folder, status, out, err = solved_path
    assert status == 0, err
    names = ["path.npz", "path.json", *(f"{f}.png" for f in FIGURES), "path.html"]
    assert "tracking_error" in FIGURES
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)
    lines = out.splitlines()
    assert lines[0].startswith(f"{folder.parent / 'path.toml'}: rigid tip held on CircularArc(")
    assert lines[1].startswith("converged, branch ")
    saved = pinflex.load_solution(folder / "path")
    assert type(saved.problem) is pinflex.PathConstrained and saved.converged
    expected = problem_to_dict(pinflex.paper_case(8, pinflex.load_paper_arm(n_modes=1)))
    description = problem_to_dict(saved.problem)
    assert description.pop("goal_angles") == pytest.approx(expected.pop("goal_angles"), abs=1e-12)
    assert description == expected
    assert saved.metrics()["max_path_deviation_mm"] < 1e-3


@pytest.mark.parametrize(("name", "formulation"), [("case8.toml", "constrained"),
                                                   ("case8_elastic.toml", "elastic")])
def test_solve_check_a_path_example(capsys: pytest.CaptureFixture[str], name: str,
                                    formulation: str) -> None:
    path = ROOT / "examples" / name
    status, out, err = run(capsys, "solve", str(path), "--check")
    assert (status, err) == (0, "")
    assert out == f"{path}: {pinflex.paper_case(8, formulation=formulation).describe()}\n"


def test_solve_path_file_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    text = PATH_EXAMPLE.read_text().replace('[path]', 'torque_limit = 0.06\n[path]')
    line = user_error(capsys, "solve", str(small_problem(tmp_path, text, "path.toml")))
    assert line == (f"pinflex solve: error: {tmp_path / 'path.toml'}: 'torque_limit' is for "
                    "formulation = \"elastic\" only: the constrained formulation (the rigid tip "
                    "held on the path) takes no torque or speed limits")
    assert not (tmp_path / "path").exists()


def test_solve_help_shows_the_file_format(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["solve", "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for text in ("PROBLEM.toml", "--out DIR", "--tol TOL", "--no-html", "start = {tip = [1.4, 0.0]}",
                 "[weights]", "torque_limit", 'model = "paper_arm"', 'kind = "path"', "[path]",
                 'formulation = "constrained"', "paper = true", 'samples = "path.csv"', "w_e = 40.0",
                 "examples/case8.toml"):
        assert text in out, text


# ---------------------------------------------------------------------------------------------
# pinflex animate
# ---------------------------------------------------------------------------------------------


def test_animate_a_saved_solution(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                  solved: tuple[Path, int, str, str]) -> None:
    page = tmp_path / "pages" / "motion.html"
    status, out, err = run(capsys, "animate", str(solved[0] / "small.json"), "-o", str(page),
                           "--magnification", "5", "--fps", "10")
    assert (status, err) == (0, "")
    assert out == f"wrote {page} (3 s at 10 fps, deflection magnified 5 times)\n"
    text = page.read_text()
    assert re.search(r"<title>pinflex: [^<]*, 3 s, deflection x5</title>", text)
    manifest = json.loads(re.search(r'id="pinflex-scene">(.*?)</script>', text, re.S).group(1))
    assert manifest["magnification"] == 5.0


def test_animate_light_leaves_a_planar_page_as_it_is(capsys: pytest.CaptureFixture[str],
                                                    tmp_path: Path,
                                                    solved: tuple[Path, int, str, str]) -> None:
    pages = []
    for option in ([], ["--light"]):
        page = tmp_path / f"motion{len(option)}.html"
        status, _, err = run(capsys, "animate", str(solved[0] / "small.json"), "-o", str(page),
                             "--fps", "10", *option)
        assert (status, err) == (0, "")
        text = page.read_text()
        pages.append(json.loads(re.search(r'id="pinflex-scene">(.*?)</script>', text,
                                          re.S).group(1)))
    assert pages[0] == pages[1] and "light" not in pages[1]


def test_animate_default_output_is_beside_the_solution(capsys: pytest.CaptureFixture[str],
                                                       tmp_path: Path,
                                                       solved: tuple[Path, int, str, str]) -> None:
    for suffix in (".npz", ".json"):
        (tmp_path / f"motion{suffix}").write_bytes((solved[0] / f"small{suffix}").read_bytes())
    status, out, _ = run(capsys, "animate", str(tmp_path / "motion.npz"))
    assert status == 0
    assert out == f"wrote {tmp_path / 'motion.html'} (3 s at 30 fps, deflection magnified 10 times)\n"


def test_animate_missing_solution(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    line = user_error(capsys, "animate", str(tmp_path / "absent.npz"))
    assert line == (f"pinflex animate: error: no saved solution at {tmp_path / 'absent.npz'} "
                    "(needs absent.npz and absent.json)")


def test_animate_not_a_solution(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                solved: tuple[Path, int, str, str]) -> None:
    (tmp_path / "other.npz").write_bytes((solved[0] / "small.npz").read_bytes())
    (tmp_path / "other.json").write_text(json.dumps({"format": 1, "problem": {}}))
    line = user_error(capsys, "animate", str(tmp_path / "other.json"))
    assert line.startswith(f"pinflex animate: error: {tmp_path / 'other.json'} is not a pinflex "
                           "solution")


def test_animate_bad_fps(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                         solved: tuple[Path, int, str, str]) -> None:
    line = user_error(capsys, "animate", str(solved[0] / "small.npz"), "-o",
                      str(tmp_path / "x.html"), "--fps", "0")
    assert "fps" in line and not (tmp_path / "x.html").exists()


# ---------------------------------------------------------------------------------------------
# argparse and the module entry point
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("argv", [["frobnicate"], [], ["model", "--modes", "many"],
                                  ["urdf"], ["model", "--colour"], ["solve"], ["animate"],
                                  ["reproduce", "--cases", "9"], ["reproduce", "--cases", "1,x"],
                                  ["reproduce", "--tol", "fine"], ["solve", "a.toml", "--colour"]])
def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    out, err = capsys.readouterr()
    # one line, naming the command (argparse's own print the whole usage first)
    assert out == "" and len(err.splitlines()) == 1 and err.startswith("pinflex")


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.startswith("pinflex 0.1.0 (pinocchio ")


def test_module_entry_point() -> None:
    result = run_module("model")
    assert result.returncode == 0, result.stderr
    assert "6.2695" in result.stdout and "91.2261" in result.stdout
    assert result.stderr == ""


def test_module_entry_point_user_error(tmp_path: Path) -> None:
    path = tmp_path / "absent.urdf"
    result = run_module("model", str(path))
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.splitlines() == [f"pinflex model: error: URDF file not found: {path}"]


def test_solve_notes_the_limits_the_motion_exceeds(capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                   solved: tuple[Path, int, str, str]) -> None:
    good = pinflex.load_solution(solved[0] / "small")               # case 4: torques beyond 0.06
    monkeypatch.setattr(cli, "solve", lambda problem, tol, branches, progress, guess, time_limit: good)
    status = main(["solve", str(small_problem(tmp_path)), "--out", str(tmp_path / "out"),
                   "--no-html"])
    out, _ = capsys.readouterr()
    assert status == 0
    assert good.limit_violations()["torque"].max() > 0.0
    assert f"note: the motion {good.limit_notice()}" in out.splitlines()
