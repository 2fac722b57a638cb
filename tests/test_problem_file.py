"""Problem files (pinflex.problem_file): the schema, the example, and every kind of bad file."""

from __future__ import annotations

import inspect
import shutil
from pathlib import Path

import numpy as np
import pytest

import pinflex
from pinflex import InputError, Joints, ModelError, Tip
from pinflex.app.problem_file import parse_problem, read_problem
from pinflex.io.serialisation import problem_to_dict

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
    assert problem_to_dict(problem) == problem_to_dict(pinflex.paper_case(4))


def test_a_small_problem(tmp_path: Path) -> None:
    problem = read_problem(write(tmp_path, SMALL))
    assert problem.arm.n_modes == 1 and problem.duration == 2.0
    assert problem.start_target == Joints(0.0, 0.0, 0.0) and problem.goal_target == Tip(1.27, 0.1)
    assert problem.weights == pinflex.Weights(1.0, 2.0, 3.0)
    assert problem.torque_limit is None and problem.speed_limit is None


def test_the_joint_jerk_as_the_control(tmp_path: Path) -> None:
    """jerk_weight: u a state, its rate the control (pinflex.ocp.JointJerk); none by default."""
    problem = read_problem(write(tmp_path, SMALL.replace("duration = 2.0",
                                                        "duration = 2.0\njerk_weight = 1e-3")))
    assert problem.jerk.weight == 1e-3 and problem.n_state == problem.arm.nx + 3
    assert read_problem(write(tmp_path, SMALL)).jerk is None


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
    assert problem_to_dict(problem) == problem_to_dict(
        pinflex.paper_case(4, pinflex.load_paper_arm(n_modes=1)))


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
     "torque_limit, speed_limit, joint_limits, deflection_measure, jerk_weight)"),
    (("w_v = 3.0", "w_v = 3.0\nw_e = 1.0\nw_x = 2"),
     "unknown keys 'w_e', 'w_x' in [weights] (allowed: w_phi, w_tau, w_v)"),
    (("n_modes = 1", "n_modes = 1\nmodes = 2"),
     "unknown key 'modes' in [arm] (allowed: urdf, model, n_modes, damping_ratio, gravity, "
     "geometric_stiffening)"),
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
    (("duration = 2.0", "duration = 2.0\njerk_weight = -1.0"),
     "jerk weight must be a positive weight, got -1.0"),
    (("duration = 2.0", "duration = 2.0\njerk_weight = 'small'"),
     "'jerk_weight' must be a number, got 'small' (a string)"),
    (("duration = 2.0", "duration = 2.0\n[path]\npaper = true"),
     "unknown key 'path' (allowed: kind, arm, start, goal, duration, weights, goal_angles, "
     "torque_limit, speed_limit, joint_limits, deflection_measure, jerk_weight); a path problem "
     "needs kind "
     "= \"path\""),
    (("duration = 2.0", "kind = 'circle'\nduration = 2.0"),
     "unknown kind 'circle' (supported: point_to_point, path)"),
])
def test_bad_values_name_the_key(tmp_path: Path, change: tuple[str, str], message: str) -> None:
    assert_error_of_changed(tmp_path, SMALL, change, message)


@pytest.mark.parametrize(("line", "engage", "lower", "upper"), [
    ("", "when_reached", [-2 * np.pi] * 3, [2 * np.pi] * 3),          # the URDF's, by default
    ("joint_limits = 'urdf'\n", "when_reached", [-2 * np.pi] * 3, [2 * np.pi] * 3),
    ("joint_limits = {lower = -1.5, upper = [1.5, 1.5, 0.6]}\n", "always", [-1.5] * 3,
     [1.5, 1.5, 0.6]),
])
def test_joint_limits_from_the_urdf_or_the_file(tmp_path: Path, line: str, engage: str,
                                                lower: list[float], upper: list[float]) -> None:
    joints = read_problem(write(tmp_path, line + SMALL)).constraints.joints
    assert (joints.engage, joints.lower.tolist(), joints.upper.tolist()) == (engage, lower, upper)


def test_joint_limits_none_in_every_kind(tmp_path: Path) -> None:
    assert read_problem(write(tmp_path, "joint_limits = 'none'\n" + SMALL)).constraints.joints \
        is None
    for formulation in ("constrained", "elastic"):
        top = f"formulation = '{formulation}'\njoint_limits = 'none'\n"
        assert read_problem(path_file(tmp_path, top=top)).constraints.joints is None
        assert read_problem(path_file(tmp_path, top=f"formulation = '{formulation}'\n")
                            ).constraints.joints.engage == "when_reached"


@pytest.mark.parametrize(("line", "message"), [
    ("joint_limits = 'off'", "'joint_limits' must be \"urdf\", \"none\" or a table { lower = .., "
                             "upper = .. } (rad), got 'off' (a string)"),
    ("joint_limits = {lower = -1.0}", "missing key 'joint_limits.upper'"),
    ("joint_limits = {lower = -1.0, upper = 1.0, middle = 0.0}",
     "unknown key 'middle' in [joint_limits] (allowed: lower, upper)"),
    ("joint_limits = {lower = -1.0, upper = [1.0, 1.0]}",
     "'joint_limits.upper' must be an array of 3 numbers (one per joint, rad), got [1.0, 1.0]"),
    ("joint_limits = {lower = [-1.0, 1.0, -1.0], upper = 0.5}",
     "the joint limits of joint 2 (theta_2) need lower < upper, got lower 1 and upper 0.5 rad"),
    ("joint_limits = {lower = -0.1, upper = 0.1}",
     "the start's joint angles [0.0, 0.2, 0.0] rad lie outside the joint limits: joint 2 at 0.2 "
     "rad, not in [-0.1, 0.1]"),
])
def test_bad_joint_limits_name_the_key(tmp_path: Path, line: str, message: str) -> None:
    start = SMALL.replace("[0.0, 0.0, 0.0]", "[0.0, 0.2, 0.0]")
    assert_error_of_changed(tmp_path, start, ("duration = 2.0", f"{line}\nduration = 2.0"),
                            message)


def assert_error_of_changed(tmp_path: Path, text: str, change: tuple[str, str],
                            message: str) -> None:
    """The file ``text`` with change = (old, new) made once is refused with ``message``."""
    old, new = change
    assert old in text
    path = write(tmp_path, text.replace(old, new, 1))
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



# ---------------------------------------------------------------------------------------------
# Path problems
# ---------------------------------------------------------------------------------------------

PATH = """\
kind = "path"
duration = 2.0

[path]
centre = [1.3, 0.0]
radius = 0.1
start_angle = 0.3
end_angle = 1.5

[arm]
model = "paper_arm"
n_modes = 1

[weights]
w_phi = 1.0
w_tau = 2.0
w_e = 3.0
"""
ARC = "centre = [1.3, 0.0]\nradius = 0.1\nstart_angle = 0.3\nend_angle = 1.5\n"


def path_file(folder: Path, path_table: str | None = None, top: str = "",
              text: str = PATH) -> Path:
    """PATH with its [path] table's body replaced by ``path_table`` and ``top`` put first."""
    if path_table is not None:
        text = text.replace(ARC, path_table)
    return write(folder, top + text)


@pytest.mark.parametrize(("name", "formulation"), [("case8.toml", "constrained"),
                                                   ("case8_elastic.toml", "elastic")])
def test_the_path_examples_are_the_papers_case_8(name: str, formulation: str) -> None:
    problem = read_problem(EXAMPLES / name)
    expected = pinflex.paper_case(8, formulation=formulation)
    assert type(problem) is type(expected)
    assert problem_to_dict(problem) == problem_to_dict(expected)


def test_an_arc_constrained_by_default(tmp_path: Path) -> None:
    problem = read_problem(path_file(tmp_path))
    assert type(problem) is pinflex.PathConstrained
    assert problem.weights == pinflex.PathWeights(1.0, 2.0, 3.0)
    assert problem.duration == 2.0 and problem.arm.n_modes == 1
    path = problem.path
    assert isinstance(path, pinflex.CircularArc)
    np.testing.assert_array_equal(path.centre, [1.3, 0.0])
    assert (path.radius, path.start_angle, path.end_angle) == (0.1, 0.3, 1.5)
    defaults = inspect.signature(pinflex.PathConstrained).parameters
    assert (problem.constraint_rate, problem.regularisation) == (
        defaults["constraint_rate"].default, defaults["regularisation"].default)


def test_constrained_options(tmp_path: Path) -> None:
    top = "formulation = 'constrained'\nconstraint_rate = 2\nregularisation = 1e-8\n"
    problem = read_problem(path_file(tmp_path, top=top))
    assert (problem.constraint_rate, problem.regularisation) == (2.0, 1e-8)


def test_elastic_with_limits_and_goal_angles(tmp_path: Path) -> None:
    top = ("formulation = 'elastic'\ntorque_limit = 0.06\nspeed_limit = [0.5, 0.4, 0.3]\n"
           "goal_angles = [-0.5, 0.3, 0.6]\n")
    problem = read_problem(path_file(tmp_path, top=top))
    assert type(problem) is pinflex.PathTracking
    np.testing.assert_array_equal(problem.torque_limit, [0.06] * 3)
    np.testing.assert_array_equal(problem.speed_limit, [0.5, 0.4, 0.3])
    np.testing.assert_allclose(problem.path.position(2.0), problem.goal.position, atol=1e-9)


def test_an_arc_through_points(tmp_path: Path) -> None:
    table = "centre = [1.3, 0.0]\nstart = [1.3, 0.1]\nend = [1.2, 0.0]\nclockwise = true\n"
    path = read_problem(path_file(tmp_path, table)).path
    expected = pinflex.CircularArc.through((1.3, 0.0), (1.3, 0.1), (1.2, 0.0), 2.0, clockwise=True)
    assert path.to_dict() == expected.to_dict()
    assert path.end_angle < path.start_angle                     # clockwise: 3/4 of a turn
    counter = read_problem(path_file(tmp_path, table.replace("clockwise = true\n", ""))).path
    assert counter.end_angle - counter.start_angle == pytest.approx(np.pi / 2)


@pytest.mark.parametrize(("formulation", "start_angle"), [("constrained", 0.05), ("elastic", 0.0)])
def test_the_papers_path_starts_as_paper_case_does(tmp_path: Path, formulation: str,
                                                   start_angle: float) -> None:
    problem = read_problem(path_file(tmp_path, "paper = true\n",
                                     top=f"formulation = '{formulation}'\n"))
    assert problem.path.to_dict() == pinflex.paper.cases.paper_path(2.0, start_angle).to_dict()
    chosen = read_problem(path_file(tmp_path, "paper = true\nstart_angle = 0.2\n",
                                    top=f"formulation = '{formulation}'\n"))
    assert chosen.path.start_angle == 0.2


def write_samples(folder: Path, duration: float = 1.5, rows: int = 31) -> tuple[np.ndarray, ...]:
    t = np.linspace(0.0, duration, rows)
    arc = pinflex.CircularArc((1.3, 0.0), 0.1, 0.3, 1.0, duration)
    points = arc.position(t)
    lines = ["t,x,y", *(f"{a!r},{b!r},{c!r}" for a, (b, c) in zip(t.tolist(), points.tolist()))]
    (folder / "data").mkdir(exist_ok=True)
    (folder / "data" / "path.csv").write_text("\n".join(lines) + "\n")
    return t, points


@pytest.mark.parametrize("duration", ["", "duration = 1.5\n"])
def test_samples_relative_to_the_file(tmp_path: Path, duration: str) -> None:
    t, points = write_samples(tmp_path)
    (tmp_path / "problems").mkdir()
    text = PATH.replace(ARC, 'samples = "../data/path.csv"\n').replace("duration = 2.0\n", duration)
    problem = read_problem(write(tmp_path / "problems", text))
    assert isinstance(problem.path, pinflex.SampledPath)
    assert problem.duration == 1.5
    np.testing.assert_array_equal(problem.path.t, t)
    np.testing.assert_array_equal(problem.path.points, points)


@pytest.mark.parametrize(("body", "message"), [
    (None, ": not found"),
    ("", ": empty (expected a header line t,x,y and rows of numbers)"),
    ("time,x,y\n0,1.4,0\n", ", line 1: the header must name the columns t,x,y (s, m, m), got "
                            "'time,x,y'"),
    ("# a comment\nt, x, y\n0,1.4,0\n\n0.1,1.4\n", ", line 5: expected three numbers t, x, y "
                                                  "(s, m, m), got '0.1,1.4'"),
    ("t,x,y\n0,1.4,zero\n", ", line 2: expected three numbers t, x, y (s, m, m), got '0,1.4,zero'"),
    ("t,x,y\n0,1.4,nan\n", ", line 2: expected three numbers t, x, y (s, m, m), got '0,1.4,nan'"),
    ("t,x,y\n0,1.4,0\n1,1.3,0.1\n", ": a sampled path needs at least 6 samples for its quintic "
                                    "spline, got 2"),
    ("t,x,y\n" + "".join(f"{1 - k / 10},1.4,0\n" for k in range(6)),
     ": path sample times must start at 0 and increase strictly"),
])
def test_bad_samples_name_the_csv_and_the_line(tmp_path: Path, body: str | None,
                                               message: str) -> None:
    csv = tmp_path / "path.csv"
    if body is not None:
        csv.write_text(body)
    path = path_file(tmp_path, 'samples = "path.csv"\n')
    assert error_of(path) == f"{path}: path samples {csv}{message}"


def test_samples_duration_must_be_the_last_time(tmp_path: Path) -> None:
    write_samples(tmp_path)
    path = path_file(tmp_path, 'samples = "data/path.csv"\n')
    assert error_of(path) == (f"{path}: 'duration' = 2 s differs from the last sample time 1.5 s "
                              f"of {tmp_path / 'data' / 'path.csv'}: leave it out, or make them "
                              "equal")


@pytest.mark.parametrize(("change", "message"), [
    (("duration = 2.0", "duration = 2.0\nstart = {tip = [1.4, 0.0]}"),
     "unknown key 'start' (allowed: kind, arm, path, duration, formulation, weights, goal_angles, "
     "torque_limit, speed_limit, joint_limits, constraint_rate, regularisation, "
     "deflection_measure, jerk_weight); a path problem starts and ends where its [path] does"),
    (("duration = 2.0", "duration = 2.0\ntorque_limit = 0.06"),
     "'torque_limit' is for formulation = \"elastic\" only: the constrained formulation (the rigid "
     "tip held on the path) takes no torque or speed limits"),
    (("duration = 2.0", "duration = 2.0\nformulation = 'constrained'\nspeed_limit = 0.5"),
     "'speed_limit' is for formulation = \"elastic\" only"),
    (("duration = 2.0", "duration = 2.0\nformulation = 'elastic'\nconstraint_rate = 1.0"),
     "'constraint_rate' is for formulation = \"constrained\" only: it stabilises the rigid tip's "
     "path constraint, which the elastic formulation does not have"),
    (("duration = 2.0", "duration = 2.0\nformulation = 'elastic'\nregularisation = 1e-9"),
     "'regularisation' is for formulation = \"constrained\" only"),
    (("duration = 2.0", "duration = 2.0\nformulation = 'rigid'"),
     "'formulation' must be 'constrained' (the paper's: the rigid tip held on the path "
     "(PathConstrained)) or 'elastic' (the elastic tip tracked in the cost, no constraint "
     "(PathTracking)), got 'rigid'"),
    (("duration = 2.0", "duration = 2.0\nformulation = 1"),
     "'formulation' must be a string, got 1 (an integer)"),
    (("duration = 2.0", "duration = 2.0\nconstraint_rate = 'fast'"),
     "'constraint_rate' must be a number, got 'fast' (a string)"),
    (("duration = 2.0", "duration = 2.0\nconstraint_rate = -1"),
     "constraint_rate must be a number >= 0, got -1.0"),
    (("duration = 2.0\n", ""), "missing key 'duration'"),
    (("w_e = 3.0", "w_v = 3.0"), "unknown key 'w_v' in [weights] (allowed: w_phi, w_tau, w_e)"),
    (("w_e = 3.0\n", ""), "missing key 'weights.w_e'"),
    (("radius = 0.1", "radius = 0.1\ncenter = [1, 0]"),
     "unknown key 'center' in [path] (allowed: centre, radius, start_angle, end_angle, normal, start, "
     "end, clockwise, paper, samples)"),
    (("radius = 0.1", "radius = 0.1\npaper = true"),
     "[path] mixes an arc (radius, end_angle) and the paper's path (paper): [path] needs exactly "
     "one of: an arc (centre, radius, start_angle, end_angle), an arc through points (centre, "
     "start, end, optional clockwise), the paper's (paper = true, optional start_angle) or "
     "samples (samples = \"path.csv\")"),
    ((ARC, "centre = [1.3, 0.0]\n"), "[path] needs exactly one of: an arc"),
    ((ARC, ""), "[path] needs exactly one of: an arc"),
    ((ARC, "paper = true\ncentre = [1.3, 0.0]\n"),
     "'path.centre' does not belong to the paper's path (which takes paper, start_angle)"),
    ((ARC, "centre = [1.3, 0.0]\nstart = [1.4, 0.0]\nend = [1.3, 0.1]\nstart_angle = 0.1\n"),
     "'path.start_angle' does not belong to an arc through points (which takes centre, start, "
     "end, clockwise, normal)"),
    (("end_angle = 1.5\n", ""), "missing key 'path.end_angle'"),
    ((ARC, "centre = [1.3, 0.0]\nend = [1.3, 0.1]\n"), "missing key 'path.start'"),
    ((ARC, "paper = false\n"),
     "'path.paper' = false describes no path: set it true for the paper's arc, or describe "
     "another one"),
    ((ARC, "paper = 'yes'\n"), "'path.paper' must be a boolean (true or false), got 'yes' (a string)"),
    ((ARC, "centre = [1.3, 0.0]\nstart = [1.3, 0.1]\nend = [1.2, 0.0]\nclockwise = 1\n"),
     "'path.clockwise' must be a boolean (true or false), got 1 (an integer)"),
    (("centre = [1.3, 0.0]", "centre = [1.3]"),
     "'path.centre' must be an array of 2 numbers [x, y] (m), got [1.3] (an array)"),
    (("radius = 0.1", "radius = '10 cm'"), "'path.radius' must be a number (m), got '10 cm' (a string)"),
    (("radius = 0.1", "radius = -0.1"),
     "[path]: arc radius must be a positive length in m, got -0.1"),
    (("end_angle = 1.5", "end_angle = 0.3"),
     "[path]: arc start_angle and end_angle are equal: the path does not move"),
    ((ARC, "paper = true\nstart_angle = 2.0\n"), "[path]: start_angle must lie in [0, 1.8623) rad, got 2.0"),
    ((ARC, "samples = 3\n"), "'path.samples' must be a string, got 3 (an integer)"),
    (("[path]\n" + ARC, "path = 1\n"), "'path' must be a table, got 1 (an integer)"),
    (("w_tau = 2.0", "w_tau = 0.0"), "w_tau must be > 0"),
    (("duration = 2.0", "duration = 2.0\njerk_weight = -1.0"),
     "jerk weight must be a positive weight, got -1.0"),
    (("duration = 2.0", "duration = 2.0\njerk_weight = 'small'"),
     "'jerk_weight' must be a number, got 'small' (a string)"),
])
def test_bad_path_files_name_the_key(tmp_path: Path, change: tuple[str, str], message: str) -> None:
    assert_error_of_changed(tmp_path, PATH, change, message)


def test_a_singular_start_says_what_to_write(tmp_path: Path) -> None:
    path = path_file(tmp_path, "paper = true\nstart_angle = 0.0\n")
    message = error_of(path)
    assert message.startswith(f"{path}: the path starts at (")
    assert "a singular pose of the arm" in message
    assert message.endswith("; in this file: [path] start_angle = 0.05 (as pinflex.paper_case starts "
                            "the paper's arc), or formulation = \"elastic\"")
    arc = path_file(tmp_path, ARC.replace("start_angle = 0.3", "start_angle = 0.0"))
    assert "a singular pose of the arm" in error_of(arc) and "in this file: " in error_of(arc)
    # the elastic formulation starts there
    assert read_problem(path_file(tmp_path, "paper = true\nstart_angle = 0.0\n",
                                  top="formulation = 'elastic'\n")).start.theta.tolist() == [0, 0, 0]
