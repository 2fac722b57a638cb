"""Figures: what each plot shows (its curves carry the motion's values, in the stated units), the
limit lines, overlays, files, and the errors a caller can make."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from io import BytesIO
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.image import imread

import pinflex
from pinflex import InputError
from pinflex.viz import plots

PATH_CENTRE, PATH_RADIUS = np.array([1.3, 0.0]), 0.1


def _sine_torque(amplitude: float, shape: np.ndarray, frequency: float = 6.0):
    return lambda t, q, dq: amplitude * np.sin(frequency * t) * shape


@pytest.fixture(scope="module")
def paper_motion(paper_arm: pinflex.FlexibleArm) -> pinflex.Simulation:
    return pinflex.simulate(paper_arm, np.zeros(paper_arm.nq), np.zeros(paper_arm.nq), 0.5,
                            torque=_sine_torque(0.05, np.array([1.0, -0.5, 0.3])), n_samples=101)


@pytest.fixture(scope="module")
def other_paper_motion(paper_arm: pinflex.FlexibleArm) -> pinflex.Simulation:
    q0 = np.zeros(paper_arm.nq)
    q0[:3] = [0.2, -0.3, 0.4]
    return pinflex.simulate(paper_arm, q0, np.zeros(paper_arm.nq), 0.5,
                            torque=_sine_torque(0.03, np.array([-0.4, 1.0, 0.6]), 9.0), n_samples=81)


@pytest.fixture(scope="module")
def paper_solution(paper_arm: pinflex.FlexibleArm, paper_motion: pinflex.Simulation) -> pinflex.Solution:
    """A real Solution object (not an optimum: a simulated state and a random costate, so that
    tau = R2(x, u*) is not zero), cheap to build."""
    problem = pinflex.paper_case(4, paper_arm)
    costate = np.random.default_rng(7).normal(0.0, 1e-2, paper_motion.x.shape)
    return pinflex.Solution(problem, paper_motion.t, paper_motion.x, costate,
                            np.zeros(problem.n_parameters), converged=False)


@pytest.fixture(scope="module")
def four_link_motion() -> pinflex.Simulation:
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("four_link"))
    q0 = np.zeros(arm.nq)
    q0[:4] = [0.3, -0.2, 0.4, -0.3]
    return pinflex.simulate(arm, q0, np.zeros(arm.nq), 0.5,
                            torque=_sine_torque(0.08, np.array([1.0, -0.5, 0.3, 0.2])), n_samples=81)


def _desired_tip(t: np.ndarray) -> np.ndarray:
    """The paper's example-2 circle with a quintic timing law over 0.5 s."""
    s = np.clip(np.asarray(t) / 0.5, 0.0, 1.0)
    angle = (10 * s**3 - 15 * s**4 + 6 * s**5) * np.arctan2(0.1, -0.03)
    return PATH_CENTRE + PATH_RADIUS * np.column_stack([np.cos(angle), np.sin(angle)])


@pytest.fixture(scope="module")
def path_motion(paper_motion: pinflex.Simulation) -> SimpleNamespace:
    """A stand-in for a path problem's Solution: duck-typed, its problem has desired_tip(t)."""
    m = paper_motion
    problem = SimpleNamespace(arm=m.arm, desired_tip=_desired_tip)
    return SimpleNamespace(problem=problem, t=m.t, theta=m.q[:, :3], dtheta=m.dq[:, :3], tau=m.tau,
                           delta=m.delta, rigid_tip=m.rigid_tip, elastic_tip=m.elastic_tip)


def _data_lines(ax: Axes) -> list:
    return [line for line in ax.lines if line.get_gid() == "data"]


def _limit_values(ax: Axes) -> list[float]:
    return sorted(float(v) for line in ax.lines if line.get_gid() == "limit"
                  for v in set(line.get_ydata()))


def _png(figure: Figure, tmp_path, name: str) -> np.ndarray:
    path = tmp_path / f"{name}.png"
    figure.savefig(path, dpi=plots.DPI)
    assert path.stat().st_size > 10_000
    return imread(path)


# ---------------------------------------------------------------------------- images
@pytest.mark.parametrize("name", ["tip_path", "tip_deflection", "joint_angles", "joint_speeds",
                                  "joint_torques", "tracking_error", "overview"])
def test_each_plot_writes_a_png_with_content(name, paper_motion, path_motion, tmp_path):
    motions = [path_motion] if name == "tracking_error" else [paper_motion, path_motion]
    figure = getattr(plots, name)(motions, labels=["case A", "case B"][: len(motions)])
    assert isinstance(figure, Figure)
    image = _png(figure, tmp_path, name)
    assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 500
    colours = np.unique(image[..., :3].reshape(-1, 3), axis=0)
    assert len(colours) > 50                               # curves, text, grid: not one colour
    # the motions' own colours are on the image (tab10 blue and orange), not only black on white
    for colour in plots._COLOURS[: len(motions)]:
        assert np.any(np.all(np.abs(image[..., :3] - np.array(colour)) < 0.02, axis=-1))


# ---------------------------------------------------------------------------- what is shown
def test_overlay_shows_each_motions_values_in_the_stated_units(paper_motion, other_paper_motion,
                                                              paper_solution):
    motions = [paper_motion, other_paper_motion, paper_solution]
    labels = ["case 1", "case 2", "case 3"]
    thetas = [paper_motion.q[:, :3], other_paper_motion.q[:, :3], paper_solution.theta]
    speeds = [paper_motion.dq[:, :3], other_paper_motion.dq[:, :3], paper_solution.dtheta]
    torques = [m.tau for m in motions]
    assert np.ptp(paper_solution.tau) > 0.0                 # a real check, not zeros on zeros

    def check(ax: Axes, expected: list[np.ndarray]) -> None:
        lines = _data_lines(ax)
        assert len(lines) == len(motions)                   # one curve per motion
        for line, motion, values, colour in zip(lines, motions, expected, plots._COLOURS):
            np.testing.assert_allclose(line.get_xdata(), motion.t)
            np.testing.assert_allclose(line.get_ydata(), values)
            np.testing.assert_allclose(line.get_color()[:3], colour)

    figure = plots.tip_deflection(motions, labels)
    check(figure.axes[0], [1e3 * m.delta for m in motions])           # mm
    assert "mm" in figure.axes[0].get_ylabel()
    legend = [text.get_text() for text in figure.legends[0].get_texts()]
    assert [text.split(" (")[0] for text in legend] == labels  # + "(not converged)", "(dashed: ...)"

    for function, values, unit in ((plots.joint_angles, thetas, "(rad)"),
                                   (plots.joint_speeds, speeds, "(rad/s)"),
                                   (plots.joint_torques, torques, "(N m)")):
        figure = function(motions, labels)
        assert len(figure.axes) == 3                                    # one panel per joint
        for i, ax in enumerate(figure.axes):
            check(ax, [v[:, i] for v in values])
            assert ax.get_ylabel().endswith(unit)
        assert figure.axes[-1].get_xlabel() == "t (s)"


def test_tip_path_shows_both_tips_the_ends_and_the_desired_path(paper_motion, path_motion):
    figure = plots.tip_path([paper_motion, path_motion], ["free", "path"])
    ax = figure.axes[0]
    for gid, attribute in (("elastic tip", "elastic_tip"), ("rigid tip", "rigid_tip")):
        lines = [line for line in ax.lines if line.get_gid() == gid]
        assert len(lines) == 2
        for line, motion in zip(lines, (paper_motion, path_motion)):
            np.testing.assert_allclose(np.column_stack(line.get_data()), getattr(motion, attribute))
    desired = [line for line in ax.lines if line.get_gid() == "desired path"]
    assert len(desired) == 1                                # only the path motion has one
    np.testing.assert_allclose(np.column_stack(desired[0].get_data()), _desired_tip(path_motion.t))
    starts = [np.column_stack(line.get_data())[0] for line in ax.lines if line.get_gid() == "start"]
    goals = [np.column_stack(line.get_data())[0] for line in ax.lines if line.get_gid() == "goal"]
    np.testing.assert_allclose(starts, [m.rigid_tip[0] for m in (paper_motion, path_motion)])
    np.testing.assert_allclose(goals, [m.rigid_tip[-1] for m in (paper_motion, path_motion)])
    assert ax.get_aspect() == 1.0
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")
    texts = [text.get_text() for text in ax.get_legend().get_texts()]
    assert texts[0] == "free" and texts[1].startswith("path")   # "(dashed: on free)": the same motion
    assert "desired path" in texts and "start" in texts


def test_tracking_error_is_the_elastic_tips_distance_in_mm_with_the_limit(path_motion):
    figure = plots.tracking_error(path_motion, limit=0.016)
    ax = figure.axes[0]
    (line,) = _data_lines(ax)
    expected = 1e3 * np.linalg.norm(path_motion.elastic_tip - _desired_tip(path_motion.t), axis=1)
    np.testing.assert_allclose(line.get_ydata(), expected)
    assert _limit_values(ax) == [16.0]                      # the paper's 16 mm, in mm
    assert _limit_values(plots.tracking_error(path_motion, limit=0.01).axes[0]) == [10.0]
    assert _limit_values(plots.tracking_error(path_motion).axes[0]) == []    # none by default


# ---------------------------------------------------------------------------- limits
@pytest.mark.parametrize("fixture, speed, torque", [("paper_motion", 0.5, 0.06),
                                                    ("four_link_motion", 0.8, 0.1)])
def test_limit_lines_sit_at_the_arms_urdf_limits(fixture, speed, torque, request):
    motion = request.getfixturevalue(fixture)
    np.testing.assert_allclose(motion.arm.velocity_limit, speed)   # the bundled URDFs' values
    np.testing.assert_allclose(motion.arm.effort_limit, torque)
    for function, limit in ((plots.joint_speeds, speed), (plots.joint_torques, torque)):
        figure = function(motion)
        assert len(figure.axes) == motion.arm.n_joints
        for ax in figure.axes:
            np.testing.assert_allclose(_limit_values(ax), [-limit, limit])
    assert all(_limit_values(ax) == [] for ax in plots.joint_angles(motion).axes)


def test_infinite_limits_are_not_drawn(paper_motion):
    arm = SimpleNamespace(n_joints=3, velocity_limit=np.full(3, np.inf),
                          effort_limit=np.array([0.06, np.inf, 0.02]))
    motion = dataclasses.replace(paper_motion, arm=arm)
    assert all(_limit_values(ax) == [] for ax in plots.joint_speeds(motion).axes)
    torques = plots.joint_torques(motion).axes
    assert [_limit_values(ax) for ax in torques] == [[-0.06, 0.06], [], [-0.02, 0.02]]


# ---------------------------------------------------------------------------- ax argument
def test_plots_draw_into_given_axes(paper_motion, other_paper_motion):
    figure = Figure()
    ax = figure.add_subplot()
    assert plots.tip_deflection(paper_motion, ax=ax) is figure
    assert len(_data_lines(ax)) == 1

    # one Axes for all joints: the joints told apart by line style
    figure = Figure()
    ax = figure.add_subplot()
    assert plots.joint_speeds([paper_motion, other_paper_motion], ax=ax) is figure
    lines = _data_lines(ax)
    assert len(lines) == 6
    assert len({line.get_linestyle() for line in lines}) == 3
    assert _limit_values(ax) == [-0.5, 0.5]

    # one Axes per joint, in a subfigure: the returned figure is the one to save
    figure = Figure()
    axes = figure.subfigures(1, 2)[1].subplots(3, 1)
    assert plots.joint_torques(paper_motion, ax=list(axes)) is figure
    for i, ax in enumerate(axes):
        np.testing.assert_allclose(_data_lines(ax)[0].get_ydata(), paper_motion.tau[:, i])
    with pytest.raises(InputError, match="2 Axes for 3 joints"):
        plots.joint_angles(paper_motion, ax=list(axes[:2]))
    with pytest.raises(InputError, match="ax must be"):
        plots.tip_path(paper_motion, ax="axes")


def test_overview_has_every_plot(paper_motion, path_motion, four_link_motion):
    figure = plots.overview([paper_motion, path_motion], ["free", "path"])
    titles = [ax.get_title() for ax in figure.axes]
    assert titles.count("Tip path") == 1 and "Tracking error of the elastic tip" in titles
    assert len(figure.axes) == 3 + 3 * 3                    # top row, then 3 quantities x 3 joints
    figure = plots.overview(four_link_motion)
    assert "Tracking error of the elastic tip" not in [ax.get_title() for ax in figure.axes]
    assert len(figure.axes) == 2 + 3 * 4


# ---------------------------------------------------------------------------- files
def test_save_figures_writes_the_pngs_into_a_new_folder(paper_motion, path_motion, tmp_path):
    folder = tmp_path / "figures" / "case"
    paths = plots.save_figures([paper_motion, path_motion], folder, ["free", "path"], prefix="c4_")
    assert [p.name for p in paths] == [f"c4_{name}.png" for name in plots.FIGURES]
    for path in paths:
        assert path.parent == folder and path.stat().st_size > 10_000
        assert imread(path).shape[2] in (3, 4)
    # without a desired path there is no tracking-error figure
    names = [p.name for p in plots.save_figures(paper_motion, tmp_path / "free")]
    assert "tracking_error.png" not in names and len(names) == len(plots.FIGURES) - 1


def test_save_figures_writes_nothing_on_bad_input(paper_motion, four_link_motion, tmp_path):
    with pytest.raises(InputError, match="same number of joints"):
        plots.save_figures([paper_motion, four_link_motion], tmp_path / "out")
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------------------- errors
def test_bad_input_raises_input_error_naming_the_problem(paper_motion, four_link_motion, path_motion):
    with pytest.raises(InputError, match="empty"):
        plots.tip_deflection([])
    with pytest.raises(InputError, match="3 labels for 2 motions"):
        plots.tip_path([paper_motion, paper_motion], labels=["a", "b", "c"])
    with pytest.raises(InputError, match="1 labels for 2 motions"):
        plots.tip_deflection([paper_motion, paper_motion], labels="case 1")
    with pytest.raises(InputError, match="motion 1 has 3, motion 2 has 4"):
        plots.joint_speeds([paper_motion, four_link_motion])
    with pytest.raises(InputError, match="same number of joints"):
        plots.overview([paper_motion, four_link_motion])
    with pytest.raises(InputError, match=r"motion 2 is a int, not a pinflex\.Solution"):
        plots.joint_angles([paper_motion, 3])
    with pytest.raises(InputError, match="expected a motion"):
        plots.tip_path(42)
    with pytest.raises(InputError, match="expected a motion"):
        plots.tip_path("case4.npz")
    with pytest.raises(InputError, match="motion 1: delta has shape"):
        plots.tip_deflection(dataclasses.replace(paper_motion, delta=paper_motion.delta[:-1]))
    with pytest.raises(InputError, match=r"motion\(s\) \[1\] have none"):
        plots.tracking_error([paper_motion, path_motion])
    with pytest.raises(InputError, match="positive distance"):
        plots.tracking_error(path_motion, limit=-1.0)
    with pytest.raises(InputError, match="prefix"):
        plots.save_figures(paper_motion, "unused", prefix=3)
    # different arms with the same joint count, or in a plot without joints, are fine
    assert len(_data_lines(plots.tip_deflection([paper_motion, four_link_motion]).axes[0])) == 2


# ---------------------------------------------------------------------------- no global state
def test_figures_build_in_threads_without_pyplot(paper_motion, other_paper_motion):
    def render(k: int) -> bytes:
        buffer = BytesIO()
        plots.joint_speeds([paper_motion, other_paper_motion][k % 2]).savefig(buffer, format="png")
        return buffer.getvalue()

    with ThreadPoolExecutor(4) as pool:
        images = list(pool.map(render, range(8)))
    assert images[0] == images[2] == images[4] and images[1] == images[3] and images[0] != images[1]
    # pyplot (its global figure manager and backend choice) is never imported
    code = ("import io, sys, numpy as np, pinflex, pinflex.viz.plots as p; a = pinflex.load_paper_arm(); "
            "m = pinflex.simulate(a, np.zeros(a.nq), np.zeros(a.nq), 0.1, n_samples=11); "
            "p.overview(m).savefig(io.BytesIO(), format='png'); "
            "print('matplotlib.pyplot' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


# ---------------------------------------------------------------------------- titles, overlays, clipping
def test_a_failed_solve_says_not_converged_in_every_title_and_its_label(paper_solution, paper_motion,
                                                                         tmp_path):
    assert not paper_solution.converged
    figure = plots.joint_torques([paper_motion, paper_solution], ["motion", "failed"])
    assert "not converged" in figure.axes[0].get_title()
    legend = [text.get_text() for text in figure.legends[0].get_texts()]
    assert "not converged" in legend[1] and "not converged" not in legend[0]
    assert "not converged" not in plots.joint_torques(paper_motion).axes[0].get_title()
    for function in (plots.tip_path, plots.tip_deflection, plots.joint_angles, plots.joint_speeds):
        assert "not converged" in function(paper_solution).axes[0].get_title()


def test_save_figures_puts_the_title_on_every_figure(paper_motion, path_motion, tmp_path):
    paths = plots.save_figures([paper_motion], tmp_path, title="Case 4: w_phi 50")
    assert len(paths) == 6
    figure = plots.tip_deflection(paper_motion)
    plots._head(figure, "Case 4: w_phi 50")
    assert figure.axes[0].get_title().startswith("Case 4: w_phi 50")
    overview = plots.overview(paper_motion)
    plots._head(overview, "Case 4")
    assert overview.get_suptitle() == "Case 4"
    with pytest.raises(InputError, match="title"):
        plots.save_figures(paper_motion, tmp_path, title=4)


def test_a_motion_on_an_earlier_one_is_dashed_on_top(paper_motion, other_paper_motion):
    twin = dataclasses.replace(paper_motion)                           # the same motion again
    figure = plots.joint_speeds([paper_motion, other_paper_motion, twin], ["a", "b", "c"])
    lines = _data_lines(figure.axes[0])
    assert [line.get_linestyle() for line in lines] == ["-", "-", "--"]
    assert lines[2].get_zorder() > lines[0].get_zorder()
    legend = [text.get_text() for text in figure.legends[0].get_texts()]
    assert legend[2] == "c (dashed: on a)" and legend[1] == "b"


def test_torque_spikes_at_the_ends_are_clipped_and_noted(paper_motion):
    spiked = SimpleNamespace(**{name: getattr(paper_motion, name) for name in
                                ("arm", "t", "q", "dq", "delta", "rigid_tip", "elastic_tip")})
    tau = np.array(paper_motion.tau)
    tau[:2] = 40.0 * np.abs(tau).max()                                  # a 5 ms spike at t = 0
    spiked.tau = tau
    figure = plots.joint_torques(spiked)
    for i, ax in enumerate(figure.axes):
        bottom, top = ax.get_ylim()
        assert bottom == -top
        assert top < 0.5 * tau[:2, i].max()                             # the spike is cut off
        assert top >= 1.5 * paper_motion.arm.effort_limit[i]            # the limit stays in view
        notes = [text for text in ax.texts if text.get_gid() == "clipped"]
        assert len(notes) == 1 and f"{tau[:2, i].max():.3g}" in notes[0].get_text()
    assert not [t for ax in plots.joint_torques(paper_motion).axes for t in ax.texts]


def test_tip_deflection_draws_every_flexible_link():
    """On an arm with two flexible links the figure has both links' tip deflections (mm), the
    last solid as delta, the first dotted."""
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("deluca_two_link"))
    q0 = np.concatenate([[0.2, -0.3], [3e-3, -1e-3, 2e-3, 1e-4]])
    motion = pinflex.simulate(arm, q0, np.zeros(arm.nq), 0.3, n_samples=31)
    ax = plots.tip_deflection(motion).axes[0]
    lines = _data_lines(ax)
    assert len(lines) == 2
    np.testing.assert_allclose(lines[0].get_ydata(), 1e3 * motion.deflections[:, 1], rtol=1e-12)
    np.testing.assert_allclose(lines[1].get_ydata(), 1e3 * motion.deflections[:, 0], rtol=1e-12)
    assert lines[1].get_linestyle() == ":"
    assert [t.get_text() for t in ax.texts if t.get_gid() == "links"] == [
        "solid: link2, dotted: link1"]
