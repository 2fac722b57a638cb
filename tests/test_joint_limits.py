"""Joint-angle limits (pinflex.ocp.constraints.JointLimit) in both methods: bounds in direct
collocation, barriers in Pontryagin's principle (in the running cost and at a free end), walked
in by the limit continuation. The URDF's position range is a problem's by default: on the
paper's case 4 (one mode) with the URDF's theta_3 in [-1, 0.6] rad, where the free optimum ends
at 0.75 rad; on the four-link arm with theta_4 in [-1, 1] rad, where a free direct solve reaches
1.31 rad."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

import pinflex
from pinflex import InputError, Joints, ModelError, PointToPoint, Tip, Weights
from pinflex.io.serialisation import problem_from_dict, problem_to_dict
from pinflex.methods.pontryagin import BVPResult, Pontryagin, Relaxation
from pinflex.methods.pontryagin.barrier import JointBarrier
from pinflex.ocp import JointLimit, joint_range_of
from pinflex.ocp.constraints.limits import REACH_MARGIN
from pinflex.solvers import strategy
from pinflex.solvers.continuation import _geometric
from pinflex.solvers.outcome import Settings

UPPER = 0.6
TWO_PI = 2.0 * np.pi


def edited_urdf(folder: Path, model: str, edit: Callable[[etree._Element], object]) -> Path:
    """The bundled ``model``'s URDF with ``edit`` applied to its ``<robot>``, in ``folder``."""
    root = etree.parse(str(pinflex.bundled_model(model))).getroot()
    edit(root)
    path = folder / f"{model}_edited.urdf"
    path.write_bytes(etree.tostring(root, xml_declaration=True, encoding="utf-8"))
    return path


def joint_range(joint: str, lower: str | None, upper: str | None) -> Callable:
    """An edit setting (or, for None, removing) ``joint``'s <limit lower upper>."""
    def edit(root: etree._Element) -> None:
        limit = root.find(f"joint[@name='{joint}']/limit")
        for key, value in (("lower", lower), ("upper", upper)):
            if value is None:
                limit.attrib.pop(key, None)
            else:
                limit.set(key, value)
    return edit


@pytest.fixture(scope="module")
def tight_arm(tmp_path_factory) -> pinflex.FlexibleArm:
    """The paper arm (one mode) whose URDF bounds theta_3 to [-1, 0.6] rad."""
    path = edited_urdf(tmp_path_factory.mktemp("tight"), "paper_arm",
                       joint_range("joint3", "-1", str(UPPER)))
    return pinflex.FlexibleArm.from_urdf(path, n_modes=1)


@pytest.fixture(scope="module")
def limited(tight_arm) -> pinflex.Problem:
    """Case 4 on it, the URDF's range kept by default."""
    return pinflex.paper_case(4, tight_arm)


@pytest.fixture(scope="module")
def direct(limited) -> pinflex.DirectSolution:
    return pinflex.solve_direct(limited, 200)


@pytest.fixture(scope="module")
def pontryagin(limited) -> pinflex.Solution:
    return pinflex.solve(limited, tol=1e-4, branches=False)


# ------------------------------------------------------------------ the URDF's range
def test_the_range_comes_from_the_urdf(tmp_path):
    def edit(root):
        joint_range("joint1", None, None)(root)           # urdfdom reads lower = upper = 0
        joint_range("joint2", "-1.25", "0.5")(root)
        root.find("joint[@name='joint3']").set("type", "continuous")
    arm = pinflex.FlexibleArm.from_urdf(edited_urdf(tmp_path, "paper_arm", edit))
    lower, upper = joint_range_of(arm)
    assert lower.tolist() == [-np.inf, -1.25, -np.inf] and upper.tolist() == [np.inf, 0.5, np.inf]
    joints = pinflex.paper_case(4, arm).constraints.joints
    assert joints.engage == "when_reached"
    assert joints.lower.tolist() == lower.tolist() and joints.upper.tolist() == upper.tolist()
    assert joints.centre.tolist() == [0.0, -0.375, 0.0]
    bundled = joint_range_of(pinflex.load_paper_arm())
    assert bundled[0].tolist() == [-TWO_PI] * 3 and bundled[1].tolist() == [TWO_PI] * 3


def test_a_bad_urdf_range_names_its_joint(tmp_path):
    with pytest.raises(ModelError, match=r"joint 'joint2'.*exceeds"):          # on loading
        pinflex.FlexibleArm.from_urdf(edited_urdf(tmp_path, "paper_arm",
                                                  joint_range("joint2", "1", "-1")))
    arm = pinflex.load_paper_arm(n_modes=1)
    arm.lower_position_limit[1], arm.upper_position_limit[1] = 1.0, -1.0
    with pytest.raises(ModelError, match=r"joint 'joint2'.*lower exceeds upper"):
        joint_range_of(arm)
    arm.lower_position_limit[1] = arm.upper_position_limit[1] = 0.5
    with pytest.raises(ModelError, match=r"joint 'joint2'.*zero width"):
        pinflex.paper_case(4, arm)
    arm.lower_position_limit[1], arm.upper_position_limit[1] = -1e10, 1.0
    with pytest.raises(ModelError, match=r"joint 'joint2'.*one side only.*joint_limits=None"):
        pinflex.paper_case(1, arm)
    free = PointToPoint(arm, Tip(1.4, 0.0), Tip(1.27, 0.1), joint_limits=None)
    assert free.constraints.joints is None


def test_the_paper_arms_range_is_kept_but_not_engaged_while_not_reached():
    """+-2 pi on every joint, which no paper case reaches: Pontryagin's canonical system is the
    free one (no barrier perturbs J), until a motion reaches the range."""
    problem = pinflex.paper_case(4)
    assert problem.limited and problem.constraints.joints.engage == "when_reached"
    assert "joint_barrier" not in Pontryagin(problem).running.weights
    assert Relaxation.of(problem).joints is None
    inside = np.full((2, 3), TWO_PI * (1.0 - 1.01 * REACH_MARGIN))
    assert Relaxation.of(problem, inside).joints is None
    reached = Relaxation.of(problem, inside + 0.01 * REACH_MARGIN * TWO_PI).joints
    assert reached is problem.constraints.joints
    tight = problem.with_joint_limits(-np.pi, np.pi)                          # a user's: always
    assert tight.constraints.joints.engage == "always"
    assert Relaxation.of(tight).joints is tight.constraints.joints
    assert problem.with_joint_limits(None).with_joint_limits("urdf").constraints.joints.engage \
        == "when_reached"


def test_an_end_outside_the_urdfs_range_is_refused(tight_arm):
    with pytest.raises(InputError, match=r"URDF's range.*joint 3 at 0\.9 rad, not in \[-1, 0\.6\]"):
        PointToPoint(tight_arm, Joints(0.0, 0.0, 0.0), Joints(0.5, 0.2, 0.9), 2.0)
    free = PointToPoint(tight_arm, Joints(0.0, 0.0, 0.0), Joints(0.5, 0.2, 0.9), 2.0,
                        joint_limits=None)
    assert not free.limited


# ------------------------------------------------------------------ both methods keep it
def test_the_free_optimum_breaks_the_limit(p2p_solution):
    assert p2p_solution.theta[:, 2].max() > UPPER + 0.1


def test_direct_collocation_holds_the_limits_as_bounds(direct, p2p_solution):
    assert direct.converged
    assert direct.x[:, 2].max() <= UPPER + 1e-7
    assert direct.x[-1, 2] == pytest.approx(UPPER, abs=1e-6)          # it binds at the goal
    assert direct.cost > p2p_solution.cost
    assert np.all(direct.limit_violations()["joints"] < 1e-7)


def test_pontryagin_holds_them_and_agrees_with_direct(pontryagin, direct, limited):
    assert pontryagin.converged, pontryagin.diagnostics
    violation = pontryagin.metrics()["joint_violation_rad"]
    assert max(violation) < 1e-5 and violation == pontryagin.limit_violations()["joints"].tolist()
    assert pontryagin.theta[-1, 2] == pytest.approx(UPPER, abs=1e-4)
    assert pontryagin.cost == pytest.approx(direct.cost, rel=5e-3)
    assert pontryagin.hamiltonian_variation < 1e-4
    joints = pontryagin.relaxation.joints                             # at the problem's limits
    np.testing.assert_allclose(joints.upper, limited.constraints.joints.upper, rtol=1e-12)
    assert pontryagin.diagnostics["limit_continuation"]              # engaged: it was reached
    np.testing.assert_allclose(pontryagin.rigid_tip[-1], [1.27, 0.1], atol=1e-8)


def test_a_limited_solution_and_problem_survive_save_and_load(pontryagin, tmp_path):
    description = problem_to_dict(pontryagin.problem)
    json.dumps(description, allow_nan=False)                           # plain JSON
    rebuilt = problem_from_dict(description).constraints.joints
    assert rebuilt.upper[2] == UPPER and rebuilt.engage == "when_reached"
    loaded = pinflex.load_solution(pontryagin.save(tmp_path / "limited"))
    assert loaded.cost == pytest.approx(pontryagin.cost, rel=1e-12)
    assert loaded.relaxation.joints.barrier == pontryagin.relaxation.joints.barrier
    free = problem_from_dict(problem_to_dict(pontryagin.problem.with_joint_limits(None)))
    assert free.constraints.joints is None                    # not the URDF's range again
    own = pontryagin.problem.with_joint_limits([-np.inf, -1.0, -1.0], [np.inf, 1.0, 1.0])
    again = problem_from_dict(json.loads(json.dumps(problem_to_dict(own), allow_nan=False)))
    assert again.constraints.joints.lower.tolist() == [-np.inf, -1.0, -1.0]
    assert again.constraints.joints.engage == "always"


# ------------------------------------------------------------------ the four-link arm, directly
@pytest.fixture(scope="module")
def four_link(tmp_path_factory) -> pinflex.FlexibleArm:
    path = edited_urdf(tmp_path_factory.mktemp("four"), "four_link",
                       joint_range("joint4", "-1", "1"))
    return pinflex.FlexibleArm.from_urdf(path)


def test_a_direct_solve_on_the_four_link_arm_keeps_the_urdfs_range(four_link):
    kept = PointToPoint(four_link, Tip(1.4, 0.0), Tip(0.5, 0.5), 3.0, Weights(50.0, 1.0, 50.0))
    inside = pinflex.solve_direct(kept, 60)
    free = pinflex.solve_direct(kept.with_joint_limits(None), 60)
    assert inside.converged and free.converged
    assert inside.theta[:, 3].max() <= 1.0 + 1e-7 and free.theta[:, 3].max() > 1.2
    assert np.all(inside.limit_violations()["joints"] < 1e-7)      # IPOPT relaxes bounds 1e-8
    assert "joint range" not in inside.limit_notice() + inside.summary()
    excess, when = free.joint_range_excess()                 # reported, though not enforced
    peak = int(np.argmax(free.theta[:, 3]))
    assert excess[3] == free.theta[peak, 3] - 1.0 and when[3] == free.t[peak]
    assert excess[:3].tolist() == [0.0] * 3 and np.isnan(when[:3]).all()
    assert f"joint 4 by {excess[3]:.3g} rad at {when[3]:.3g} s" in free.limit_notice()
    assert "beyond the joint range on joint 4" in free.summary()
    assert inside.cost > free.cost


# ------------------------------------------------------------------ the parts
def test_a_joint_without_limits_has_no_barrier_and_walks_nowhere(rng):
    limit = JointLimit.between([-np.inf, -1.0], [np.inf, 0.5], 2, barrier=0.01)
    barrier = JointBarrier(limit)
    z = np.column_stack([rng.uniform(-50.0, 50.0, 7), rng.uniform(-0.9, 0.4, 7)])
    value, slope = barrier.per_joint(z)
    assert np.all(value[:, 0] == 0.0) and np.all(slope[:, 0] == 0.0)
    s = (z[:, 1] + 0.25) / 0.75
    np.testing.assert_allclose(value[:, 1], -0.01 * np.log(1.0 - s**2), rtol=1e-12)
    np.testing.assert_allclose(slope[:, 1], 0.01 * 2.0 * s / (1.0 - s**2) / 0.75, rtol=1e-12)
    walked = _geometric(np.array([np.inf, 2.0]), limit.half_range, 0.5)
    assert walked.tolist() == [np.inf, pytest.approx(np.sqrt(2.0 * 0.75))]


def test_bad_joint_limits_are_refused(one_mode_arm):
    goal = Tip(1.27, 0.1)
    with pytest.raises(InputError, match="lower < upper"):
        pinflex.paper_case(4, one_mode_arm).with_joint_limits(0.5, 0.5)
    with pytest.raises(InputError, match=r"joint 2 \(theta_2\) need lower < upper, got lower 1"):
        pinflex.paper_case(4, one_mode_arm).with_joint_limits([0.0, 1.0, 0.0], [1.0, -1.0, 1.0])
    with pytest.raises(InputError, match=r"joint 1 \(theta_1\) need both bounds finite"):
        pinflex.paper_case(4, one_mode_arm).with_joint_limits(-np.inf, 1.0)
    with pytest.raises(InputError, match="3 of them"):
        pinflex.paper_case(4, one_mode_arm).with_joint_limits([0.0, 0.1], 1.0)
    with pytest.raises(InputError, match="outside the joint limits"):
        PointToPoint(one_mode_arm, Joints(0.0, 0.0, 0.0), Joints(0.5, 0.2, 0.9), 2.0,
                     Weights(1.0, 1.0, 1.0), joint_limits=(-1.0, 0.8))
    with pytest.raises(InputError, match=r"\(lower, upper\)"):
        PointToPoint(one_mode_arm, Tip(1.4, 0.0), goal, 3.0, joint_limits=0.5)
    with pytest.raises(InputError, match=r"\(lower, upper\)"):
        PointToPoint(one_mode_arm, Tip(1.4, 0.0), goal, 3.0, joint_limits="URDF")


def test_a_range_reached_only_under_the_other_limits_joins_a_second_walk(monkeypatch):
    """The free optimum keeps the URDF's range, the torque-limited one leaves it: the limits
    are walked again from the free optimum, the range with them (the walks stubbed: this is
    the strategy's bookkeeping, not the numbers)."""
    problem = pinflex.paper_case(4).with_torque_limit(0.06)
    free = Pontryagin(problem, Relaxation.of(problem).free())

    def result(angle: float) -> BVPResult:
        t = np.linspace(0.0, 3.0, 5)
        y = np.zeros((2 * problem.n_state, t.size))
        y[2] = angle
        return BVPResult(True, 0, "", t, y, np.zeros(problem.n_parameters), None, 1, t.size,
                         0.0, 0.0, 0.0, 1e-2, 0.0)

    targets = []

    def walk(canonical, target, start, tol, max_nodes, say):
        targets.append((canonical, target, start))
        reached = result(7.0 if len(targets) == 1 else 1.0)     # the first walk leaves +-2 pi
        return canonical.relaxed(target), reached, [{"walk": len(targets)}]

    monkeypatch.setattr(strategy, "limit_continuation", walk)
    run = Settings(1e-6, 1e-2, 1000, 1000, 1, lambda line: None, 0.0)
    diagnostics = {}
    candidate, coarse, kind, reason, _ = strategy._limits(problem, free, result(1.0), run,
                                                          diagnostics)
    (first, before, start1), (second, after, start2) = targets
    assert before.joints is None and after.joints is problem.constraints.joints
    assert before.torque is after.torque is problem.constraints.torque
    assert first is second is free and start1 is start2                # both from the free one
    assert (kind, reason) == ("", "") and coarse.y[2, 0] == 1.0
    assert candidate.relaxation.joints is problem.constraints.joints
    assert diagnostics["limit_continuation"] == [{"walk": 1}, {"walk": 2}]
