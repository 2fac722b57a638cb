"""Issue 13, classes 6 and 7: bad input gets a pinflex error that names the problem.

Class 6, bad numbers in files: a URDF's inertials and limits, a mode count beyond double
precision, a damaged solution file. Class 7, wrong types at the API: every public entry refuses
a string, None, a bool or nan where it expects a number, and accepts numpy scalars. The tests
assert the exception's type and the element or argument its message names, not its prose.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

import pinflex
from pinflex import FlexibleArm, InputError, Joints, ModelError, PinflexError, Tip, bundled_model
from pinflex.methods.guesses import initial_guess
from pinflex.model.beam import MAX_MODES, EulerBernoulliBeam

PAPER = bundled_model("paper_arm")


# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------


def edited(tmp_path: Path, edit: Callable[[etree._Element], object]) -> Path:
    """The bundled paper arm with ``edit`` applied to its ``<robot>``, written to tmp_path."""
    root = etree.parse(str(PAPER)).getroot()
    edit(root)
    path = tmp_path / "arm.urdf"
    path.write_bytes(etree.tostring(root, xml_declaration=True, encoding="utf-8"))
    return path


def set_attributes(xpath: str, **values: str) -> Callable[[etree._Element], None]:
    def edit(root: etree._Element) -> None:
        element = root.find(xpath)
        assert element is not None, xpath
        for key, value in values.items():
            element.set(key, value)
    return edit


def inertia(link: str, **values: str) -> Callable[[etree._Element], None]:
    return set_attributes(f"link[@name='{link}']/inertial/inertia", **values)


def model_error(path: Path, **kwargs: object) -> str:
    with pytest.raises(ModelError) as info:
        FlexibleArm.from_urdf(path, **kwargs)
    assert str(path) in str(info.value)
    return str(info.value)


@pytest.fixture(scope="module")
def arm() -> FlexibleArm:
    return pinflex.load_paper_arm(n_modes=1)


@pytest.fixture(scope="module")
def problem(arm) -> pinflex.PointToPoint:
    return pinflex.PointToPoint(arm, Joints(0.0, 0.0, 0.0), Joints(0.5, 0.2, -0.1), 2.0)


# ---------------------------------------------------------------------------------------------
# Class 6: the URDF's inertials and limits
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("link, value", [("link1", "-0.12"), ("hub2", "nan"), ("link2", "inf")])
def test_a_bad_mass_names_its_link(tmp_path, link, value):
    path = edited(tmp_path, set_attributes(f"link[@name='{link}']/inertial/mass", value=value))
    message = model_error(path)
    assert f"'{link}'" in message and "<mass>" in message


@pytest.mark.parametrize("link, values", [
    ("link2", {"ixx": "-1"}),                       # a negative moment
    ("link1", {"ixy": "0.01"}),                     # a product too large: indefinite
    ("hub1", {"izz": "1"}),                         # I_zz > I_xx + I_yy
    ("hub3", {"iyy": "nan"}),
])
def test_an_impossible_inertia_names_its_link(tmp_path, link, values):
    message = model_error(edited(tmp_path, inertia(link, **values)))
    assert f"'{link}'" in message and "<inertia>" in message


@pytest.mark.parametrize("values", [
    {"ixx": "0", "iyy": "0", "izz": "0"},            # a point mass
    {"ixx": "0", "iyy": "0.02", "izz": "0.02"},      # a thin rod along x: the triangle's edge
])
def test_edge_inertias_are_physical(tmp_path, values):
    arm = FlexibleArm.from_urdf(edited(tmp_path, inertia("hub2", **values)))
    assert np.linalg.eigvalsh(arm.mass_matrix(np.zeros(arm.nq)))[0] > 0.0


def test_a_massless_body_is_legal(tmp_path):
    path = edited(tmp_path, lambda root: (
        set_attributes("link[@name='hub2']/inertial/mass", value="0")(root),
        inertia("hub2", ixx="0", iyy="0", izz="0")(root)))
    assert FlexibleArm.from_urdf(path).n_joints == 3


@pytest.mark.parametrize("values", [{"effort": "-1"}, {"velocity": "nan"},
                                    {"lower": "1", "upper": "-1"}, {"upper": "abc"}])
def test_a_bad_limit_names_its_joint(tmp_path, values):
    message = model_error(edited(tmp_path, set_attributes("joint[@name='joint2']/limit",
                                                          **values)))
    assert "'joint2'" in message and "<limit>" in message


# ---------------------------------------------------------------------------------------------
# Class 6: modes beyond double precision
# ---------------------------------------------------------------------------------------------


def test_the_mode_bound_is_where_cosh_overflows():
    s_max = (MAX_MODES + 1) * math.pi
    assert math.isfinite(math.cosh(s_max))
    with pytest.raises(OverflowError):
        math.cosh((MAX_MODES + 2) * math.pi)


def test_too_many_modes_are_refused_with_the_bound(tmp_path):
    with pytest.raises(InputError) as info:
        FlexibleArm.from_urdf(PAPER, n_modes=MAX_MODES + 1)
    assert str(MAX_MODES) in str(info.value)
    with pytest.raises(ModelError) as info:
        EulerBernoulliBeam(0.8, 1.85, 0.135, n_modes=300)
    assert str(MAX_MODES) in str(info.value)
    path = edited(tmp_path, set_attributes("pinflex/flexible_link", modes="226"))
    assert "<flexible_link link='link3'>" in model_error(path)


# ---------------------------------------------------------------------------------------------
# Class 6: damaged solution files
# ---------------------------------------------------------------------------------------------


@pytest.fixture
def saved(problem, tmp_path) -> Path:
    """A converged-flagged solution of the problem's initial guess (no solve), saved."""
    t, y, p = initial_guess(problem, 21)
    n = problem.n_state
    solution = pinflex.Solution(problem, t, y[:n].T, y[n:].T, p, converged=True)
    return solution.save(tmp_path / "motion")


def rewrite(path: Path, **changes: np.ndarray) -> None:
    """The npz with ``changes``, its digest in the JSON updated: a pair saved whole, with the
    defect in it."""
    with np.load(path) as archive:
        arrays = {name: archive[name] for name in archive.files}
    arrays.update(changes)
    np.savez(path, **arrays)
    meta = json.loads(path.with_suffix(".json").read_text())
    meta["arrays_sha256"] = pinflex.results.solution.file_digest(path)
    path.with_suffix(".json").write_text(json.dumps(meta))


def test_a_sound_file_loads(saved):
    assert pinflex.load_solution(saved).converged


@pytest.mark.parametrize("defect, named", [
    (lambda path: rewrite(path, t=np.load(path)["t"][::-1].copy()), "t"),
    (lambda path: rewrite(path, x=np.load(path)["x"][:-1]), "x"),
    (lambda path: rewrite(path, costate=np.full_like(np.load(path)["costate"], np.nan)),
     "costate"),
    (lambda path: path.write_bytes(path.read_bytes()[:200]), ".npz"),
    (lambda path: path.with_suffix(".json").write_text("{\"format\": 2, "), ".json"),
    (lambda path: path.with_suffix(".json").write_text(json.dumps({"format": 2})), "problem"),
])
def test_a_damaged_file_is_refused_by_name(saved, defect, named):
    defect(saved)
    with pytest.raises(PinflexError) as info:
        pinflex.load_solution(saved)
    message = str(info.value)
    assert saved.stem in message and named in message


# ---------------------------------------------------------------------------------------------
# Class 7: wrong types at the API
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("keywords, named", [
    ({"tol": "1e-3"}, "tol"), ({"coarse_tol": None}, "coarse_tol"),
    ({"max_nodes": 1000.5}, "max_nodes"), ({"workers": True}, "workers"),
    ({"branches": "yes"}, "branches"), ({"progress": 3}, "progress"),
])
def test_solve_refuses_wrong_keywords_before_any_work(problem, keywords, named):
    with pytest.raises(InputError) as info:
        pinflex.solve(problem, **keywords)
    assert named in str(info.value)


@pytest.mark.parametrize("keywords, named", [
    ({"tol": "1e-3"}, "tol"), ({"mesh": "100"}, "mesh"), ({"max_iterations": 2.0},
                                                          "max_iterations"),
    ({"verbose": 1}, "verbose"),
])
def test_solve_direct_refuses_wrong_keywords(problem, keywords, named):
    with pytest.raises(InputError) as info:
        pinflex.solve_direct(problem, **keywords)
    assert named in str(info.value)


def test_solve_direct_takes_numpy_scalars(problem):
    solution = pinflex.solve_direct(problem, mesh=np.int64(10), tol=np.float32(1e-6),
                                    max_iterations=np.int64(200))
    assert solution.diagnostics["intervals"] == 10


@pytest.mark.parametrize("keywords, named", [
    ({"duration": None}, "duration"), ({"duration": "1"}, "duration"),
    ({"duration": 0.1, "n_samples": 2.5}, "n_samples"),
    ({"duration": 0.1, "torque": 3.0}, "torque"),
    ({"duration": 0.1, "torque": lambda t, q, dq: "abc"}, "torque"),
    ({"duration": 0.1, "torque": lambda t, q, dq: [np.nan, 0.0, 0.0]}, "torque"),
])
def test_simulate_refuses_wrong_arguments(arm, keywords, named):
    with pytest.raises(InputError) as info:
        pinflex.simulate(arm, np.zeros(arm.nq), np.zeros(arm.nq), **keywords)
    assert named in str(info.value)


def test_simulate_takes_numpy_scalars(arm):
    motion = pinflex.simulate(arm, np.zeros(arm.nq), np.zeros(arm.nq), np.float32(0.02),
                              n_samples=np.int64(3))
    assert motion.t.shape == (3,)


@pytest.mark.parametrize("make, named", [
    (lambda: Tip("a", 0), "Tip x"), (lambda: Tip(1.0, None), "Tip y"),
    (lambda: Tip(np.nan, 0.0), "Tip x"), (lambda: Joints(0.1, "b", 0.0), "angle 2"),
    (lambda: Joints(True, 0.0, 0.0), "angle 1"),
])
def test_ends_refuse_what_is_not_a_number(make, named):
    with pytest.raises(InputError) as info:
        make()
    assert named in str(info.value)


def test_ends_take_numpy_scalars():
    assert Tip(np.float32(1.25), np.int64(0)).position.tolist() == [1.25, 0.0]
    assert Joints(np.float32(0.5), np.int64(1), 0).angles == (0.5, 1.0, 0.0)


@pytest.mark.parametrize("make, named", [
    (lambda arm: pinflex.PointToPoint(arm, Joints(0, 0, 0), Joints(1, 0, 0),
                                      torque_limit=[1.0, 2.0]), "torque_limit"),
    (lambda arm: pinflex.PointToPoint(arm, Joints(0, 0, 0), Joints(1, 0, 0),
                                      speed_limit=True), "speed_limit"),
    (lambda arm: pinflex.PointToPoint(arm, Joints(0, 0, 0), Joints(1, 0, 0), duration=True),
     "duration"),
    (lambda arm: pinflex.PointToPoint(arm, Joints(0, 0, 0), Joints(1, 0, 0),
                                      torque_limit=1.0, torque_smoothing="0.1"),
     "torque_smoothing"),
    (lambda arm: pinflex.Weights("1", 1.0, 1.0), "w_phi"),
])
def test_problems_refuse_wrong_arguments(arm, make, named):
    with pytest.raises(InputError) as info:
        make(arm)
    assert named in str(info.value)


def test_problem_variations_refuse_wrong_arguments(problem):
    for vary, named in ((lambda: problem.with_torque_limit([1.0, 2.0]), "torque_limit"),
                        (lambda: problem.with_joint_limits("low", 1.0), "lower joint limit"),
                        (lambda: problem.with_weights({"torque": "2"}), "torque"),
                        (lambda: problem.with_speed_limit(1.0, barrier=None), "speed_barrier")):
        with pytest.raises(InputError) as info:
            vary()
        assert named in str(info.value)


def test_problems_take_numpy_scalars(arm):
    problem = pinflex.PointToPoint(
        arm, Joints(0, 0, 0), Joints(np.float32(1.0), 0, 0), duration=np.float32(2.0),
        weights=pinflex.Weights(np.float32(1.0), np.int64(1), 1.0), torque_limit=np.float64(1.0),
        torque_smoothing=np.float32(0.1))
    assert problem.duration == 2.0 and problem.torque_smoothing == pytest.approx(0.1)
    assert problem.with_weights({"torque": np.float32(2.0)}).weights.w_tau == 2.0


def test_another_arms_data_is_refused(arm):
    other = pinflex.load_paper_arm(n_modes=1)           # the same file, another arm
    with pytest.raises(InputError) as info:
        arm.mass_matrix(np.zeros(arm.nq), data=other.create_data())
    assert "data" in str(info.value)
    with pytest.raises(InputError):
        arm.rigid_tip(np.zeros(arm.n_joints), data="buffers")
    np.testing.assert_array_equal(arm.mass_matrix(np.zeros(arm.nq), data=arm.create_data()),
                                  arm.mass_matrix(np.zeros(arm.nq)))


@pytest.mark.parametrize("evaluate, named", [
    (lambda arm: arm.acceleration_control_batch(np.zeros(arm.nx), np.zeros(arm.n_joints)), "x"),
    (lambda arm: arm.acceleration_control_derivatives_batch(np.zeros((2, arm.nx)),
                                                            np.zeros(arm.n_joints)), "u"),
    (lambda arm: arm.elastic_tip_batch(np.zeros(arm.nq)), "q"),
    (lambda arm: arm.rigid_tip_motion_batch(np.zeros(3), np.zeros(3), np.zeros(3)), "theta"),
    (lambda arm: arm.rigid_tip_motion_batch(np.zeros((2, 3)), np.zeros((1, 3)),
                                            np.zeros((2, 3))), "dtheta"),
])
def test_a_one_dimensional_batch_is_refused_with_the_shape(arm, evaluate, named):
    with pytest.raises(InputError) as info:
        evaluate(arm)
    assert named in str(info.value).split()


def test_from_urdf_arguments(tmp_path):
    for keywords, named in (({"n_modes": 2.0}, "n_modes"), ({"n_modes": True}, "n_modes"),
                            ({"damping_ratio": "0.1"}, "damping_ratio"),
                            ({"damping_ratio": math.inf}, "damping_ratio")):
        with pytest.raises(InputError) as info:
            FlexibleArm.from_urdf(PAPER, **keywords)
        assert named in str(info.value)
    arm = FlexibleArm.from_urdf(PAPER, n_modes=np.int64(1), damping_ratio=np.float32(0.01))
    assert arm.n_modes == 1 and arm.beam.damping_ratio == pytest.approx(0.01)


def test_parameter_tables_refuse_what_is_not_a_number():
    paper = pinflex.ArmParameters.from_toml(pinflex.MODELS_DIR / "paper_arm.toml")
    first = paper.links[0]
    for change, named in (({"links": (dataclasses.replace(first, length="a"), *paper.links[1:])},
                           "link 1 length"),
                          ({"payload_mass": None}, "payload mass"),
                          ({"gravity": "down"}, "gravity"),
                          ({"effort_limit": -1.0}, "effort_limit")):
        with pytest.raises(ModelError) as info:
            dataclasses.replace(paper, **change)
        assert named in str(info.value)
    scaled = dataclasses.replace(first, length=np.float32(0.3))
    assert dataclasses.replace(paper, links=(scaled, *paper.links[1:])).links[0].mass > 0.0


def test_a_damaged_archive_member_is_refused(saved):
    data = bytearray(saved.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)
    saved.write_bytes(bytes(data))
    with pytest.raises(PinflexError) as info:
        pinflex.load_solution(saved)
    assert saved.name in str(info.value)


# ---------------------------------------------------------------------------------------------
# Found by trying to break the above (the closing note lists them)
# ---------------------------------------------------------------------------------------------


def test_a_joint_without_an_axis_is_refused(tmp_path):
    """<axis xyz="0 0 0">: a joint that moves nothing makes B singular."""
    message = model_error(edited(tmp_path, set_attributes("joint[@name='joint2']/axis",
                                                          xyz="0 0 0")))
    assert "'joint2'" in message and "axis" in message


def test_a_half_replaced_solution_pair_is_refused(problem, saved, tmp_path):
    """A kill between the two renames of a save leaves another run's npz beside this JSON:
    the digest in the JSON tells, and the pair is refused rather than loaded as converged."""
    other = pinflex.Solution.from_direct(pinflex.solve_direct(problem, 10, max_iterations=3))
    other_npz = other.save(tmp_path / "other")
    saved.with_suffix(".npz").write_bytes(other_npz.read_bytes())
    with pytest.raises(InputError) as info:
        pinflex.load_solution(saved)
    assert "SHA-256" in str(info.value) and str(saved.with_suffix(".npz")) in str(info.value)


def test_an_edited_urdf_is_another_arm(tmp_path):
    """A solution of an arm whose URDF was edited since is refused, naming the file: its
    trajectory recomputed on the new arm would be wrong without a word."""
    urdf = edited(tmp_path, lambda root: None)
    arm = FlexibleArm.from_urdf(urdf, n_modes=1)
    problem = pinflex.PointToPoint(arm, Joints(0.0, 0.0, 0.0), Joints(0.5, 0.2, -0.1), 2.0)
    direct = pinflex.solve_direct(problem, 10, max_iterations=3)
    path = pinflex.Solution.from_direct(direct).save(tmp_path / "run")
    assert pinflex.load_solution(path).problem.arm.source_sha256 == arm.source_sha256
    urdf.write_bytes(urdf.read_bytes().replace(b'<mass value="0.25"/>', b'<mass value="0.5"/>'))
    with pytest.raises(InputError) as info:
        pinflex.load_solution(path)
    assert str(urdf) in str(info.value)


def test_a_classvar_is_no_weight(problem, tmp_path):
    with pytest.raises(InputError) as info:
        pinflex.sweep(problem, {"TERMS": [1.0]}, out=tmp_path / "s")
    assert "'TERMS'" in str(info.value)


@pytest.mark.parametrize("torque", [1e10, 1e200])
def test_a_simulation_that_diverges_says_so(arm, torque):
    """Torques that throw the arm to where B is singular or the numbers overflow: a
    PinflexError, not LinAlgError or IndexError from inside."""
    with pytest.raises(PinflexError) as info:
        pinflex.simulate(arm, np.zeros(arm.nq), np.zeros(arm.nq), duration=0.5,
                         torque=lambda t, q, dq: np.full(arm.n_joints, torque))
    assert "simulation failed" in str(info.value)


@pytest.mark.parametrize("path", [None, 3, ["a"]])
def test_load_solution_takes_a_path(path):
    with pytest.raises(InputError) as info:
        pinflex.load_solution(path)
    assert type(path).__name__ in str(info.value)


def test_a_tolerance_below_double_precision_is_refused(problem):
    """tol = 1e-300 (before: an integer overflow in the predicted mesh, a traceback)."""
    with pytest.raises(InputError) as info:
        pinflex.solve(problem, tol=1e-300)
    assert "tol" in str(info.value)


def test_a_json_of_nested_brackets_is_refused(saved):
    saved.with_suffix(".json").write_text("[" * 100000 + "]" * 100000)
    with pytest.raises(InputError) as info:
        pinflex.load_solution(saved)
    assert saved.with_suffix(".json").name in str(info.value)


@pytest.mark.parametrize("path", [None, 5, b"/tmp/x", "", "."])
def test_a_solution_is_saved_to_a_file_path_only(saved, path):
    solution = pinflex.load_solution(saved)
    with pytest.raises(InputError):
        solution.save(path)


def test_a_long_file_name_is_written_atomically(saved, tmp_path):
    """The partial file's name is longer than the target's: still under 255 bytes."""
    solution = pinflex.load_solution(saved)
    target = tmp_path / ("x" * 240)
    loaded = pinflex.load_solution(solution.save(target))
    assert loaded.cost == solution.cost


@pytest.mark.parametrize("keywords, named", [
    ({"out": ""}, "out"), ({"out": 5}, "out"), ({"executor": object()}, "executor"),
    ({"progress": 5}, "progress"), ({"max_workers": 0}, "max_workers"),
    ({"chain_length": 0}, "chain_length"),
])
def test_sweep_refuses_wrong_arguments_before_any_work(problem, tmp_path, monkeypatch,
                                                       keywords, named):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError) as info:
        pinflex.sweep(problem, {"w_phi": [1.0, 2.0]}, **keywords)
    assert named in str(info.value)
    assert list(tmp_path.iterdir()) == []                 # nothing written, not even here


def test_a_magnification_beyond_the_page_is_refused(saved, tmp_path):
    from pinflex.viz.visualisation import export_html

    with pytest.raises(InputError) as info:
        export_html(pinflex.load_solution(saved), tmp_path / "a.html", magnification=1e300)
    assert "magnification" in str(info.value)
