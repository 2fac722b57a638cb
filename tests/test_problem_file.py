"""Problem files (pinflex.problem_file): the schema, the example, and every kind of bad file."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import pinflex
from pinflex import InputError, Joints, ModelError, Tip
from pinflex.problem_file import parse_problem, read_problem

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

SMALL = """\
duration = 2.0
start = {joints = [0.0, 0.0, 0.0]}
goal = {tip = [1.27, 0.1]}

[arm]
model = "paper_arm"
n_modes = 1

[weights]
w_phi = 1.0
w_tau = 2.0
w_v = 3.0
"""


def write(folder: Path, text: str, name: str = "problem.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def error_of(path: Path) -> str:
    with pytest.raises(InputError) as info:
        read_problem(path)
    return str(info.value)


def test_the_example_is_the_papers_case_4() -> None:
    problem = read_problem(EXAMPLES / "case4.toml")
    assert problem.to_dict() == pinflex.paper_case(4).to_dict()


def test_a_small_problem(tmp_path: Path) -> None:
    problem = read_problem(write(tmp_path, SMALL))
    assert problem.arm.n_modes == 1 and problem.duration == 2.0
    assert problem.start_target == Joints(0.0, 0.0, 0.0) and problem.goal_target == Tip(1.27, 0.1)
    assert problem.weights == pinflex.Weights(1.0, 2.0, 3.0)
    assert problem.torque_limit is None and problem.speed_limit is None


def test_a_relative_urdf_overrides_and_limits(tmp_path: Path) -> None:
    (tmp_path / "arms").mkdir()
    shutil.copy(pinflex.bundled_model("paper_arm"), tmp_path / "arms" / "mine.urdf")
    text = SMALL.replace('model = "paper_arm"', 'urdf = "../arms/mine.urdf"\ndamping_ratio = 0.01\n'
                                                'gravity = [0, -9.81, 0]')
    text = "torque_limit = 0.06\nspeed_limit = [0.5, 0.4, 0.3]\ngoal_angles = [-0.52, 0.21, 0.75]\n" + text
    (tmp_path / "problems").mkdir()
    problem = read_problem(write(tmp_path / "problems", text))
    arm = problem.arm
    assert Path(arm.source).resolve() == (tmp_path / "arms" / "mine.urdf").resolve()
    assert arm.beam.damping_ratio == 0.01
    np.testing.assert_array_equal(arm.gravity, [0.0, -9.81, 0.0])
    np.testing.assert_array_equal(problem.torque_limit, [0.06] * 3)
    np.testing.assert_array_equal(problem.speed_limit, [0.5, 0.4, 0.3])
    np.testing.assert_allclose(problem.goal.theta, [-0.52, 0.21, 0.75], atol=0.01)


def test_parse_problem_takes_a_document(tmp_path: Path) -> None:
    document = {"arm": {"model": "paper_arm", "n_modes": 1}, "start": {"tip": [1.4, 0]},
                "goal": {"tip": [1.27, 0.1]}, "duration": 3, "weights": {"w_phi": 50, "w_tau": 1,
                                                                          "w_v": 50}}
    problem = parse_problem(document)
    assert problem.to_dict() == pinflex.paper_case(4, pinflex.load_paper_arm(n_modes=1)).to_dict()


# ---------------------------------------------------------------------------------------------
# Bad files: one message naming the file and what is wrong
# ---------------------------------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    assert error_of(tmp_path / "absent.toml") == f"problem file not found: {tmp_path / 'absent.toml'}"
    assert error_of(tmp_path) == f"problem file is not a file: {tmp_path}"


def test_malformed_toml_gives_line_and_column(tmp_path: Path) -> None:
    path = write(tmp_path, SMALL.replace("w_tau = 2.0", "w_tau = = 2.0"))
    assert error_of(path) == f"{path}: malformed TOML: Invalid value (at line 11, column 9)"


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "problem.toml"
    path.write_bytes(b"duration = 3.0 # \xff\n")
    assert error_of(path).startswith(f"{path}: malformed TOML: not UTF-8 text")


@pytest.mark.parametrize(("change", "message"), [
    (("duration = 2.0", "duration = 2.0\ncolour = 'red'"),
     "unknown key 'colour' (allowed: kind, arm, start, goal, duration, weights, goal_angles, "
     "torque_limit, speed_limit)"),
    (("w_v = 3.0", "w_v = 3.0\nw_e = 1.0\nw_x = 2"),
     "unknown keys 'w_e', 'w_x' in [weights] (allowed: w_phi, w_tau, w_v)"),
    (("n_modes = 1", "n_modes = 1\nmodes = 2"),
     "unknown key 'modes' in [arm] (allowed: urdf, model, n_modes, damping_ratio, gravity)"),
    (("start = {joints", "start = {angles"), "unknown key 'angles' in [start] (allowed: tip, joints)"),
    (("duration = 2.0\n", ""), "missing key 'duration'"),
    (("w_tau = 2.0\n", ""), "missing key 'weights.w_tau'"),
    (("duration = 2.0", "duration = '2 s'"), "'duration' must be a number (s), got '2 s' (a string)"),
    (("n_modes = 1", "n_modes = 1.0"), "'arm.n_modes' must be an integer, got 1.0 (a float)"),
    (("w_phi = 1.0", "w_phi = true"), "'weights.w_phi' must be a number, got True (a boolean)"),
    (("[1.27, 0.1]", "[1.27, 0.1, 0.0]"),
     "'goal.tip' must be an array of 2 numbers [x, y] (m), got [1.27, 0.1, 0.0] (an array)"),
    (("[0.0, 0.0, 0.0]", "[0.0, 0.0]"),
     "'start.joints' must be an array of 3 numbers (rad, one per joint), got [0.0, 0.0] (an array)"),
    (("duration = 2.0", "duration = 2.0\ntorque_limit = [0.06, 0.06]"),
     "'torque_limit' must be an array of 3 numbers (one per joint, N m), got [0.06, 0.06] (an array)"),
    (("duration = 2.0", "duration = 2.0\nspeed_limit = 'fast'"),
     "'speed_limit' must be a number (rad/s) or an array of 3 (one per joint), got 'fast' (a string)"),
    (("start = {joints = [0.0, 0.0, 0.0]}", "start = [0.0, 0.0]"),
     "'start' must be a table, got [0.0, 0.0] (an array)"),
    (("model = \"paper_arm\"", "model = \"paper_arm\"\nurdf = \"arm.urdf\""),
     "[arm] needs exactly one of 'urdf' (a file, relative to this one) or 'model'"),
    (("start = {joints = [0.0, 0.0, 0.0]}", "start = {joints = [0.0, 0.0, 0.0], tip = [1.4, 0.0]}"),
     "'start' needs exactly one of 'tip' = [x, y] (m) or 'joints' = [3 angles] (rad)"),
    (("[1.27, 0.1]", "[1.5, 0.1]"),
     "goal tip position"),
    (("w_tau = 2.0", "w_tau = 0.0"), "w_tau must be > 0"),
    (("duration = 2.0", "kind = 'path'\nduration = 2.0"),
     "kind 'path' (the path problem, with a [path] table) is not supported yet (supported: "
     "point_to_point)"),
    (("duration = 2.0", "kind = 'circle'\nduration = 2.0"),
     "unknown kind 'circle' (supported: point_to_point)"),
])
def test_bad_values_name_the_key(tmp_path: Path, change: tuple[str, str], message: str) -> None:
    old, new = change
    assert old in SMALL
    path = write(tmp_path, SMALL.replace(old, new, 1))
    assert error_of(path).startswith(f"{path}: {message}")


def test_unreachable_goal(tmp_path: Path) -> None:
    path = write(tmp_path, SMALL.replace("[1.27, 0.1]", "[1.5, 0.1]"))
    message = error_of(path)
    assert "is out of reach" in message and "the arm reaches 1.4 m" in message


def test_a_urdf_is_looked_for_beside_the_file(tmp_path: Path) -> None:
    path = write(tmp_path, SMALL.replace('model = "paper_arm"', 'urdf = "absent.urdf"'))
    with pytest.raises(ModelError) as info:
        read_problem(path)
    assert str(info.value) == f"{path}: URDF file not found: {tmp_path / 'absent.urdf'}"


def test_an_unknown_bundled_model(tmp_path: Path) -> None:
    path = write(tmp_path, SMALL.replace('"paper_arm"', '"six_link"'))
    with pytest.raises(ModelError) as info:
        read_problem(path)
    assert str(info.value).startswith(f"{path}: no bundled model 'six_link' (available: ")
