"""Weight sweeps (pinflex.sweep): chains, warm starts, executors, resume, failures, Pareto set.

The solves run on the paper arm with one mode at tol 1e-3 from the goal's own branch (1-3 s
each): a 2 x 2 grid, chains along w_v.
"""

from __future__ import annotations

import json
import shutil
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import pinflex
import pinflex.app.sweeps
import pinflex.app.sweeps.execution
import pinflex.paper.cases
from pinflex import InputError, PathWeights, PointToPoint, Tip, Weights
from pinflex.app.cli import main
from pinflex.app.sweeps import SweepResult, load_sweep, pareto_front, weight_points

SWEEP = pinflex.app.sweeps
EXECUTION = pinflex.app.sweeps.execution  # where the chains look up _solve_point
GRID = {"w_phi": [10.0, 100.0], "w_v": [10.0, 50.0]}
TOL = 1e-3


@pytest.fixture(scope="module")
def problem() -> PointToPoint:
    arm = pinflex.load_paper_arm(n_modes=1)
    return PointToPoint(arm, Tip(1.4, 0.0), Tip(1.27, 0.1), 3.0, Weights(50.0, 1.0, 50.0))


@pytest.fixture(scope="module")
def pooled(problem, tmp_path_factory) -> SweepResult:
    """The 2 x 2 grid on a 2-process pool, written to a folder."""
    out = tmp_path_factory.mktemp("sweep") / "grid"
    lines: list[str] = []
    with ProcessPoolExecutor(2) as pool:
        result = pinflex.sweep(problem, GRID, out=out, executor=pool, tol=TOL, branches=False,
                               progress=lines.append)
    result.extra["progress"] = lines
    return result


def metrics_of(result: SweepResult, name: str) -> np.ndarray:
    return np.array([r["metrics"][name] for r in result.records])


def test_grid_points_and_chains_follow_the_last_axis(problem):
    points, chains = weight_points(problem, GRID)
    assert points == [{"w_phi": a, "w_tau": 1.0, "w_v": b} for a in (10.0, 100.0) for b in (10.0, 50.0)]
    assert chains == [[0, 1], [2, 3]]


def test_a_list_is_chained_by_nearest_neighbours(problem):
    weights = [Weights(1, 1, 1), Weights(100, 1, 1), Weights(2, 1, 1), Weights(90, 1, 1),
               Weights(1.5, 1, 1)]
    _, chains = weight_points(problem, weights, chain_length=3)
    assert chains == [[0, 4, 2], [3, 1]]
    _, whole = weight_points(problem, weights, chain_length=5)
    assert whole == [[0, 4, 2, 3, 1]]


def test_the_pooled_sweep_solves_every_point_warm_starting_along_its_chain(pooled):
    assert pooled.converged and len(pooled.records) == 4
    assert [r["index"] for r in pooled.records] == [0, 1, 2, 3]
    assert [r["warm_start"] for r in pooled.records] == [False, True, False, True]
    assert {r["chain"] for r in pooled.records[:2]} != {r["chain"] for r in pooled.records[2:]}
    for record in pooled.records:
        m = record["metrics"]
        assert m["converged"] and m["peak_deflection_mm"] > 0 and m["torque_energy"] > 0
        assert m["peak_speed_rad_s"] > 0 and m["peak_torque_Nm"] > 0 and m["cost"] > 0
        assert m["violates_limits"] == (m["torque_violation_Nm"] > 0 or m["speed_violation_rad_s"] > 0)
    # a larger speed weight, slower joints
    speed = metrics_of(pooled, "peak_speed_rad_s")
    assert speed[1] < speed[0] and speed[3] < speed[2]
    assert pooled.extra["progress"][-1].startswith("4/4 done, 0 failed, ")


def test_the_files_hold_one_line_and_one_solution_per_point(pooled, problem):
    out = pooled.out
    lines = (out / "sweep.jsonl").read_text().splitlines()
    assert sorted(json.loads(line)["index"] for line in lines) == [0, 1, 2, 3]
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["tol"] == TOL and len(manifest["weights"]) == 4
    record = pooled.records[3]
    solution = pinflex.load_solution(out / record["solution"])
    assert solution.converged and vars(solution.problem.weights) == record["weights"]
    # the torque energy is int |tau|^2 dt: the torque term of J over w_tau = 1
    assert record["metrics"]["torque_energy"] == pytest.approx(solution.cost_terms["torque"], rel=1e-9)
    again = load_sweep(out)
    assert [r["index"] for r in again.records] == [0, 1, 2, 3] and again.pareto == pooled.pareto


def test_the_pareto_set_and_the_plot(pooled, tmp_path):
    values = np.column_stack([metrics_of(pooled, name) for name in pooled.objectives])
    assert pooled.pareto == list(np.flatnonzero(pareto_front(values)))
    figure = pooled.plot()
    ax = figure.axes[0]
    assert ax.get_xlabel().startswith("max |delta|") and "tau" in ax.get_ylabel()
    assert any(c.get_gid() == "pareto" for c in ax.collections)
    png = pooled.save_plot(tmp_path / "tradeoff.png", x="cost", y="peak_torque_Nm")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "*" in pooled.table().splitlines()[1]
    with pytest.raises(InputError, match="unknown measure"):
        pooled.plot(x="speed")


def test_a_dask_cluster_gives_the_same_results_as_the_process_pool(pooled, problem):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        result = pinflex.sweep(problem, GRID, executor=client.get_executor(), tol=TOL,
                               branches=False)
    assert result.converged and result.pareto == pooled.pareto
    for name in ("cost", "peak_deflection_mm", "torque_energy", "peak_speed_rad_s"):
        np.testing.assert_allclose(metrics_of(result, name), metrics_of(pooled, name), rtol=1e-9)


def test_an_interrupted_sweep_resumes_without_redoing_finished_points(pooled, problem, tmp_path,
                                                                     monkeypatch):
    out = tmp_path / "grid"
    shutil.copytree(pooled.out, out)
    # interrupted: chain [2, 3] never returned, after point 2 was solved and saved
    lines = [line for line in (out / "sweep.jsonl").read_text().splitlines()
             if json.loads(line)["index"] in (0, 1)]
    (out / "sweep.jsonl").write_text("\n".join(lines) + "\n" + '{"index": 2, "wei')  # torn line
    for path in (out / "points").glob("point-0003.*"):
        path.unlink()
    solved: list[dict] = []
    real = SWEEP._solve_point

    def counting(point_problem, tol, branches, guess):
        solved.append({"weights": vars(point_problem.weights), "guess": guess is not None})
        return real(point_problem, tol, branches, guess)

    monkeypatch.setattr(EXECUTION, "_solve_point", counting)
    with ThreadPoolExecutor(1) as pool:  # in this process, so that the count sees the solves
        result = pinflex.sweep(problem, GRID, out=out, executor=pool, tol=TOL, branches=False)
    assert solved == [{"weights": {"w_phi": 100.0, "w_tau": 1.0, "w_v": 50.0}, "guess": True}]
    assert [r["resumed"] for r in result.records] == [True, True, True, False]
    assert result.records[3]["warm_start"]
    np.testing.assert_allclose(metrics_of(result, "cost"), metrics_of(pooled, "cost"), rtol=1e-6)
    assert sorted(r["index"] for r in load_sweep(out).records) == [0, 1, 2, 3]
    # all done: nothing to solve
    solved.clear()
    pinflex.sweep(problem, GRID, out=out, tol=TOL, branches=False)
    assert solved == []
    with pytest.raises(InputError, match="another problem or tolerance"):
        pinflex.sweep(problem, GRID, out=out, tol=1e-4)


def test_a_failed_point_is_recorded_and_the_sweep_goes_on(problem, tmp_path, monkeypatch):
    real = SWEEP._solve_point

    def flaky(point_problem, tol, branches, guess):
        w = point_problem.weights.w_phi
        if w == 20.0:
            raise RuntimeError("injected failure")
        solution = real(point_problem, tol, branches, guess)
        if w == 30.0:
            solution.converged = False
            solution.diagnostics["failure"] = "injected: not converged"
        return solution

    monkeypatch.setattr(EXECUTION, "_solve_point", flaky)
    weights = [Weights(10.0, 1.0, 50.0), Weights(20.0, 1.0, 50.0), Weights(30.0, 1.0, 50.0)]
    lines: list[str] = []
    with ThreadPoolExecutor(1) as pool:
        result = pinflex.sweep(problem, weights, out=tmp_path, executor=pool, tol=TOL,
                               branches=False, progress=lines.append)
    status = [(r["status"], r["reason"]) for r in result.records]
    assert status[0] == ("converged", None)
    assert status[1][0] == "failed" and status[1][1].startswith("RuntimeError: injected failure")
    assert status[2] == ("failed", "injected: not converged")
    assert [r["converged"] for r in result.records] == [True, False, False]  # explicit, even raised
    assert result.records[2]["warm_start"] and result.records[2]["metrics"]["converged"] is False
    assert not result.converged and [r["index"] for r in result.failed] == [1, 2]
    assert result.pareto == [0]  # only converged points compete
    assert lines[-1].startswith("3/3 done, 2 failed")
    assert len((tmp_path / "sweep.jsonl").read_text().splitlines()) == 3


def test_pareto_front_on_hand_made_measures():
    values = np.array([[1.0, 5.0, 1.0],    # front: best first
                       [2.0, 2.0, 2.0],    # front
                       [3.0, 3.0, 3.0],    # dominated by row 1
                       [2.0, 2.0, 2.0],    # equal to row 1: kept
                       [5.0, 1.0, 9.0],    # front: best second
                       [1.0, 5.0, 1.5],    # dominated by row 0 (equal in two, worse in one)
                       [0.5, np.nan, 0.0]])  # missing: never in the front
    np.testing.assert_array_equal(pareto_front(values),
                                  [True, True, False, True, True, False, False])
    np.testing.assert_array_equal(pareto_front(values[:, [0]]), [False] * 6 + [True])
    assert pareto_front(np.zeros((0, 2))).size == 0
    with pytest.raises(InputError):
        pareto_front(np.zeros(3))


@pytest.mark.parametrize("weights, message", [
    ({}, "empty"),
    ([], "empty"),
    ({"w_e": [1.0]}, "has no weight 'w_e'"),
    ({"w_phi": []}, "no values"),
    ({"w_phi": ["a"]}, "w_phi"),
    ({"w_phi": [True]}, "w_phi"),
    ({"w_tau": [0.0, 1.0]}, "w_tau must be > 0"),
    ({"w_phi": [-1.0]}, "w_phi must be a finite number"),
    ([PathWeights(1, 1, 1)], "takes pinflex.Weights"),
    ([Weights(1, 1, 1), Weights(1, 1, 1)], "more than once"),
    ("w_phi", "must be a list"),
])
def test_bad_weights_are_input_errors(problem, weights, message):
    with pytest.raises(InputError, match=message):
        pinflex.sweep(problem, weights)


def test_bad_arguments_are_input_errors(problem):
    with pytest.raises(InputError, match="pinflex problem"):
        pinflex.sweep("case4", GRID)
    with pytest.raises(InputError, match="tol"):
        pinflex.sweep(problem, GRID, tol=2.0)
    with pytest.raises(InputError, match="unknown objectives"):
        pinflex.sweep(problem, GRID, objectives=("deflection",))


def test_cli_sweep_writes_the_results_and_resumes(tmp_path, capsys):
    out = tmp_path / "s"
    argv = ["sweep", "--case", "4", "--modes", "1", "--grid", "w_phi=10,100", "--tol", "1e-3",
            "--single-branch", "--workers", "1", "--out", str(out)]
    assert main(argv) == 0
    stdout, stderr = capsys.readouterr()
    assert "2/2 done, 0 failed" in stderr
    assert "Pareto set (peak_deflection_mm, torque_energy, peak_speed_rad_s): points" in stdout
    assert (out / "tradeoff.png").is_file() and len(list((out / "points").glob("*.npz"))) == 2
    assert main([*argv, "-q"]) == 0
    stdout, stderr = capsys.readouterr()
    assert stderr == "" and "converged" in stdout


def test_cli_sweep_reads_a_points_file(tmp_path, capsys, monkeypatch):
    calls: list[object] = []

    def stop(problem, weights, **options):
        calls.append(weights)
        raise pinflex.PinflexError("stopped before solving")

    monkeypatch.setattr(SWEEP, "sweep", stop)
    grid = tmp_path / "grid.toml"
    grid.write_text("[grid]\nw_phi = [1, 10]\nw_v = [5]\n")
    points = tmp_path / "points.toml"
    points.write_text("[[points]]\nw_phi = 1.0\n[[points]]\nw_phi = 2.0\nw_v = 3.0\n")
    for path in (grid, points):
        assert main(["sweep", "--case", "4", "--points", str(path), "--out", str(tmp_path / "o")]) == 2
    capsys.readouterr()
    assert calls[0] == {"w_phi": [1, 10], "w_v": [5]}
    assert calls[1] == [Weights(1.0, 1.0, 50.0), Weights(2.0, 1.0, 3.0)]


@pytest.mark.parametrize("argv, message", [
    (["--case", "4"], "no weights to sweep"),
    (["--grid", "w_phi=1,2"], "give a problem file or --case"),
    (["--case", "9", "--grid", "w_phi=1"], "cases 1 to 8"),
    (["--case", "4", "--grid", "w_e=1,2"], "has no weight 'w_e'"),
    (["--case", "4", "--grid", "w_phi=1", "--grid", "w_phi=2"], "given twice"),
    (["--case", "4", "--grid", "w_phi=1", "--tol", "3"], "--tol"),
    (["--case", "4", "--grid", "w_phi=1", "--objectives", "speed"], "unknown measure"),
    (["--case", "4", "--points", "missing.toml"], "cannot read"),
])
def test_cli_sweep_user_errors_are_one_line(capsys, argv, message, tmp_path):
    status = main(["sweep", *argv, "--out", str(tmp_path / "o")])
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("pinflex sweep: error: ") and message in lines[0]


def test_a_bad_grid_option_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", "--case", "4", "--grid", "w_phi"])
    assert exit_info.value.code == 2
    assert "not a weight and its values" in capsys.readouterr().err


def test_results_are_plain_json(pooled):
    text = json.dumps(pooled.to_dict())
    assert Path(pooled.out).is_dir() and "peak_deflection_mm" in text


def test_a_problem_with_a_users_callable_path_is_swept(one_mode_arm):
    """The pool's workers are forked with the problem, so a problem that does not pickle (its
    path a lambda) is swept as it is."""
    arc = pinflex.paper.cases.paper_path()
    path = pinflex.FunctionPath(lambda t: arc.position(t), lambda t: arc.velocity(t),
                                lambda t: arc.acceleration(t), arc.duration)
    problem = pinflex.PathTracking(one_mode_arm, path, pinflex.PathWeights(1.0, 14.0, 40.0))
    result = pinflex.sweep(problem, {"w_e": [20.0, 40.0]}, tol=1e-3, branches=False,
                           max_workers=2)
    assert [record["status"] for record in result.records] == ["converged", "converged"]
    tracking = [record["metrics"]["max_tracking_error_mm"] for record in result.records]
    assert tracking[1] < tracking[0]                 # a heavier w_e tracks closer


@pytest.mark.slow
def test_a_sweep_on_an_arm_of_several_flexible_links(tmp_path):
    """Two weight points on De Luca and Siciliano's arm (a mode per link, for time), written and
    read back: the measures of
    an arm whose two links bend (max_deflection the larger of their tip deflections)."""
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("deluca_two_link"), n_modes=1)
    problem = pinflex.PointToPoint(arm, pinflex.Joints(0.0, 0.0), pinflex.Joints(0.5, 0.3), 2.0,
                                   pinflex.Weights(1e3, 1.0, 1.0))
    result = pinflex.sweep(problem, {"w_phi": [1e2, 1e4]}, out=tmp_path / "sweep", max_workers=1)
    assert [record["status"] for record in result.records] == ["converged", "converged"]
    solutions = [pinflex.load_solution(tmp_path / "sweep" / record["solution"])
                 for record in result.records]
    # more weight on the deflection, less of it at the optimum (the two costs' exchange)
    terms = [s.cost_terms["deflection"] / w for s, w in zip(solutions, (1e2, 1e4))]
    assert terms[1] < terms[0]
    for record, solution in zip(result.records, solutions):
        assert solution.deflections.shape[1] == 2
        assert record["metrics"]["peak_deflection_mm"] == pytest.approx(
            1e3 * np.abs(solution.deflections).max(), rel=1e-9)
