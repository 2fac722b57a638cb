"""pinflex.validate: a solution's joint motion replayed on Exudyn's geometrically exact beam.

The replay itself against closed forms (a clamped beam with a tip mass under gravity: its static
deflection F L^3/3EI + q L^4/8EI, and its first natural frequency), the paper's case 4 within
1 % of the peak (slow), the CLI verb on a saved solution, and Exudyn missing.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

import pinflex
from pinflex.app import cli
from pinflex.validation.motion import JointMotion
from pinflex.validation.pinflex_replay import held_deflection, replay_deflection


def _gravity_arm(g: float, damping_ratio: float = 0.0, alpha: float = 0.0) -> pinflex.FlexibleArm:
    """The paper arm with an in-plane gravity of g m/s^2 along -y_N for frame N at the angle
    alpha (small: linear elasticity; none along the beam, whose axial force pinflex leaves out)."""
    gravity = (-g * -np.sin(alpha), -g * np.cos(alpha), 0.0)
    return pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("paper_arm"), gravity=gravity,
                                         damping_ratio=damping_ratio)


def _held(theta: np.ndarray) -> JointMotion:
    """The joints held at theta from t = 0 (the replay holds them after the last sample too)."""
    still = np.zeros((2, len(theta)))
    return JointMotion(np.array([0.0, 0.1]), np.vstack([theta, theta]), still, still)


def _cantilever(arm: pinflex.FlexibleArm, g_across: float) -> float:
    """The clamped beam's static tip deflection under the load g_across (m/s^2, along y_N) on its
    own mass and the payload's: (m_p L^3/3 + rho A L^4/8) g_across / EI."""
    beam = arm.beam
    return g_across * (beam.tip_mass * beam.length ** 3 / 3.0
                       + beam.mass_per_length * beam.length ** 4 / 8.0) / beam.flexural_rigidity


@pytest.fixture(scope="module")
def exudyn_replay():
    pytest.importorskip("exudyn")
    from pinflex.validation import exudyn_replay
    return exudyn_replay


def test_a_held_beam_settles_at_the_cantilever_deflection(exudyn_replay):
    # the clamp turned by alpha = 0.5 rad, gravity at right angles to the beam
    theta = np.array([0.3, -0.2, 0.4])
    arm = _gravity_arm(0.05, damping_ratio=0.3, alpha=theta.sum())
    run = exudyn_replay.run_exudyn(arm, _held(theta), 6.0, 8, 2e-3)
    assert run.ok, run.message
    expected = _cantilever(arm, -0.05)      # -1.34 mm
    assert run.delta[-1] == pytest.approx(expected, rel=1e-4)
    # pinflex's own held model: the same rest, to its two modes' static compliance (1e-5)
    x_end = np.zeros(arm.nx)
    x_end[:3] = theta
    assert held_deflection(arm, x_end, np.array([60.0]))[0] == pytest.approx(expected, rel=5e-5)


def test_a_released_beam_swings_at_its_first_natural_frequency(exudyn_replay):
    arm = _gravity_arm(0.05)
    run = exudyn_replay.run_exudyn(arm, _held(np.zeros(3)), 3.2, 8, 1e-3)
    assert run.ok, run.message
    static = _cantilever(arm, -0.05)
    # released undeformed under gravity: delta swings between 0 and twice the static deflection
    assert run.delta.min() == pytest.approx(2.0 * static, rel=1e-3)
    swing = run.delta - static
    up = np.flatnonzero((swing[:-1] < 0.0) & (swing[1:] >= 0.0))
    crossings = run.t[up] - swing[up] * (run.t[up + 1] - run.t[up]) / (swing[up + 1] - swing[up])
    period = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    assert len(crossings) >= 3
    assert 2.0 * np.pi / period == pytest.approx(arm.natural_frequencies()[0], rel=1e-4)


def test_the_clamp_follows_the_flexible_frame(paper_arm):
    from pinflex.validation.motion import clamp_motion

    t = np.linspace(0.0, 3.0, 7)
    theta = np.column_stack([0.2 * t, -0.1 * t ** 2, np.sin(t)])
    dtheta = np.column_stack([0.2 + 0 * t, -0.2 * t, np.cos(t)])
    ddtheta = np.column_stack([0 * t, -0.2 + 0 * t, -np.sin(t)])
    motion = JointMotion(t, theta, dtheta, ddtheta)
    times = np.linspace(0.0, 3.5, 15)
    clamp = clamp_motion(paper_arm, motion, times)
    held = times > 3.0
    angles = np.where(held, theta[-1].sum(), 0.2 * times - 0.1 * times ** 2 + np.sin(times))
    np.testing.assert_allclose(clamp.angle, angles, atol=1e-4)     # quintic between samples
    # frame N's origin: the rigid tip pulled back by L along frame N's x
    tip = np.array([paper_arm.rigid_tip(th) for th in motion(times)[0]])
    along = np.column_stack([np.cos(clamp.angle), np.sin(clamp.angle)])
    np.testing.assert_allclose(clamp.position + paper_arm.beam.length * along, tip, atol=1e-12)
    np.testing.assert_array_equal(clamp.velocity[held], 0.0)


@pytest.mark.slow
def test_paper_case_4_is_within_one_percent_of_the_peak(exudyn_replay, paper_solutions):
    """The 2-mode solution within 1 % of the exact beam's peak; what it leaves out is the
    geometric stiffening: the same joint motion replayed with it (and 3 modes) agrees to 0.1 %,
    and its residual vibration after T with Exudyn's to 10 %."""
    validation = pinflex.validate(paper_solutions[4], label="case 4", stiffened=(3,))
    assert validation.status == "ok", validation.message
    column, stiffened = validation.columns
    assert column.n_modes == 2
    assert column.relative < 0.01
    assert stiffened.geometric_stiffening and stiffened.n_modes == 3
    assert stiffened.relative < 1e-3 < column.relative
    exact = validation.reference
    after = exact.t > validation.duration + 1e-9
    assert stiffened.residual == pytest.approx(0.5 * np.ptp(exact.delta[after]), rel=0.1)
    assert validation.refinement[-1]["change"] < 1e-3     # the reference settled first
    numbers = validation.to_json()
    assert numbers["models"][0]["max_difference_percent_of_peak"] == pytest.approx(
        100 * column.relative)


def test_the_validate_verb_writes_its_numbers_and_figure(exudyn_replay, solution, tmp_path,
                                                         capsys):
    saved = solution.save(tmp_path / "p2p")
    status = cli.main(["validate", str(saved), "--out", str(tmp_path / "out"), "--elements",
                       "4,8", "--step", "4e-3", "--tolerance", "0.05", "--window", "1"])
    printed = capsys.readouterr().out
    assert status == 0
    found = json.loads((tmp_path / "out" / "p2p_validation.json").read_text())
    assert (tmp_path / "out" / "p2p_validation.png").stat().st_size > 10_000
    assert found["status"] == "ok" and found["reference"]["elements"] in (4, 8)
    (model,) = found["models"]
    assert model["n_modes"] == 1 and not model["geometric_stiffening"]
    assert model["peak_mm"] == pytest.approx(1e3 * solution.max_deflection, rel=1e-9)
    assert f"{model['peak_mm']:9.4f}" in printed
    assert [r["elements"] for r in found["refinement"]][:2] == [4, 8]


def test_without_exudyn_the_validation_says_how_to_install_it(solution, monkeypatch, tmp_path,
                                                              capsys):
    monkeypatch.setitem(sys.modules, "exudyn", None)     # import exudyn raises ImportError
    with pytest.raises(pinflex.InputError, match=r"pip install 'pinflex\[validate\]'"):
        pinflex.validate(solution)
    status = cli.main(["validate", str(tmp_path / "none.npz")])
    error = capsys.readouterr().err
    assert status == 2 and len(error.splitlines()) == 1 and "pinflex[validate]" in error


@pytest.mark.parametrize("option", [["--step", "-1"], ["--window", "nan"], ["--elements", "0"]])
def test_the_validate_verb_refuses_bad_options(exudyn_replay, option, tmp_path, capsys):
    try:
        status = cli.main(["validate", str(tmp_path / "none.npz"), *option])
    except SystemExit as exc:    # argparse's own refusal
        status = exc.code
    assert status == 2 and len(capsys.readouterr().err.splitlines()) == 1


def test_a_solver_that_fails_is_a_result_not_an_error(exudyn_replay, solution, monkeypatch):
    real = exudyn_replay._settings

    def impossible(*args):     # a Newton tolerance no iteration meets
        settings = real(*args)
        settings.timeIntegration.newton.relativeTolerance = 1e-300
        settings.timeIntegration.newton.absoluteTolerance = 1e-300
        return settings

    monkeypatch.setattr(exudyn_replay, "_settings", impossible)
    validation = pinflex.validate(solution, elements=(4,), step=4e-3, window=1.0)
    assert validation.status == "failed"
    assert validation.message.startswith("Exudyn's solver failed (4 elements, step 0.004 s)")
    assert validation.columns == [] and validation.to_json()["reference"] == {}
    assert validation.refinement == [{"elements": 4, "step_s": 4e-3, "status": "failed",
                                      "wall_s": validation.refinement[0]["wall_s"]}]


def test_replaying_the_joint_motion_on_pinflex_gives_the_solutions_deflection(solution):
    # the quintic joint motion and the modal rows integrated under it: the solution's own delta
    motion = JointMotion(solution.t, solution.theta, solution.dtheta, solution.u)
    delta = replay_deflection(solution.problem.arm, motion, solution.t)
    assert np.max(np.abs(delta - solution.delta)) < 1e-5 * solution.max_deflection


def test_an_arm_with_several_flexible_links_is_refused(exudyn_replay):
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("deluca_two_link"))
    problem = pinflex.PointToPoint(arm, pinflex.Joints(0.0, 0.0), pinflex.Joints(0.3, 0.2), 1.0,
                                   pinflex.Weights(1.0, 1.0, 1.0))
    solution = pinflex.Solution.from_direct(pinflex.solve_direct(problem, 20))
    with pytest.raises(pinflex.InputError, match=r"only flexible link is the last one"):
        pinflex.validate(solution)
