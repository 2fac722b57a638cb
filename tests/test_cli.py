"""The ``pinflex`` command line: ``model`` and ``urdf``, their output and their user errors."""

from __future__ import annotations

import itertools
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pinflex import FlexibleArm, bundled_model
from pinflex.cli import main

MODELS = Path(__file__).resolve().parent.parent / "models"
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


def mode_rows(out: str) -> list[tuple[int, float]]:
    return [(int(m.group(1)), float(m.group(3))) for m in MODE_ROW.finditer(out)]


def run_module(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pinflex.cli", *argv], capture_output=True,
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
    assert f"{path} <flexible_link>: attribute 'length' = 'x' is not a number" in line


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
# argparse and the module entry point
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("argv", [["frobnicate"], [], ["model", "--modes", "many"],
                                  ["urdf"], ["model", "--colour"]])
def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    out, err = capsys.readouterr()
    assert out == "" and "usage: pinflex" in err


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
