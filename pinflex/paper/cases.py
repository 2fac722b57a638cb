"""The paper's eight cases and its bounds: the only place the paper's numbers live.

Cases 1-4 are point to point (example 1), 5-8 the path (example 2), in two formulations
(docs/model.md, sections 5, 6 and 9).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model.arm import FlexibleArm, load_paper_arm
from ..ocp.ends import Tip
from ..ocp.path_constrained import PathConstrained
from ..ocp.path_tracking import PathTracking
from ..ocp.paths import CircularArc
from ..ocp.point_to_point import PointToPoint
from ..ocp.problem import Problem
from ..ocp.weights import PathWeights, Weights

__all__ = ["CASES", "FORMULATIONS", "PAPER_DURATION", "PAPER_GIVES_WEIGHTS", "PAPER_GOAL",
           "PAPER_PATH_WEIGHTS",
           "PAPER_START", "PAPER_START_NUDGE", "PAPER_WEIGHTS", "TRACKING_LIMIT_MM", "paper_case",
           "paper_path"]

#: The paper's cases.
CASES = (1, 2, 3, 4, 5, 6, 7, 8)

#: Weights of the paper's cases 1-4 (docs/model.md, section 5). The paper gives numbers only
#: for case 4; for 1-3 the dominant term is chosen to carry most of J (see docs/results.md).
PAPER_WEIGHTS = {
    1: Weights(w_phi=1e3, w_tau=1.0, w_v=1e-3),
    2: Weights(w_phi=1.0, w_tau=100.0, w_v=0.01),
    3: Weights(w_phi=1.0, w_tau=1.0, w_v=100.0),
    4: Weights(w_phi=50.0, w_tau=1.0, w_v=50.0),
}

#: Weights of the paper's cases 5-8 (docs/model.md, section 6). The paper gives numbers only
#: for case 8; for 5-7 the dominant weight is 100 times the others (see docs/results.md).
PAPER_PATH_WEIGHTS = {
    5: PathWeights(w_phi=1.0, w_tau=1.0, w_e=100.0),
    6: PathWeights(w_phi=100.0, w_tau=1.0, w_e=1.0),
    7: PathWeights(w_phi=1.0, w_tau=100.0, w_e=1.0),
    8: PathWeights(w_phi=1.0, w_tau=14.0, w_e=40.0),
}

#: The cases whose weights the paper gives (the others' are pinflex's choice).
PAPER_GIVES_WEIGHTS = (4, 8)

PAPER_START, PAPER_GOAL, PAPER_DURATION = Tip(1.4, 0.0), Tip(1.27, 0.1), 3.0

FORMULATIONS = ("constrained", "elastic")

#: Where the constrained formulation starts the paper's arc (rad about its centre; 5 mm along
#: it): its own start is the stretched, singular pose (see pinflex.PathConstrained).
PAPER_START_NUDGE = 0.05

#: The paper's bound on the path problem's tracking error (docs/model.md, section 6), mm.
TRACKING_LIMIT_MM = 16.0


def paper_path(duration: float = 3.0, start_angle: float = 0.0) -> CircularArc:
    """The paper's example 2 (docs/model.md, section 6): the circle of radius 0.1 m about (1.3, 0),
    from (1.4, 0) counter-clockwise to the polar angle of (1.27, 0.1), atan2(0.1, -0.03) (the
    paper's end point lies 4 mm off its own circle; the arc ends on the circle).

    ``start_angle`` (rad, about the circle's centre) starts the arc later along the circle: the
    paper's start is the arm's stretched, singular pose, which the constrained formulation
    cannot start from (see :class:`pinflex.PathConstrained`)."""
    end_angle = float(np.arctan2(0.1, -0.03))
    if not (isinstance(start_angle, int | float) and 0.0 <= start_angle < end_angle):
        raise InputError(f"start_angle must lie in [0, {end_angle:.4f}) rad, got {start_angle!r}")
    return CircularArc((1.3, 0.0), 0.1, float(start_angle), end_angle, duration)


def paper_case(k: int, arm: FlexibleArm | None = None,
               formulation: str = "constrained") -> Problem:
    """The paper's problem for case k: 1-4 point to point, 5-8 the path problem, in the
    paper's ``formulation`` (``"constrained"``: the rigid tip held on the path) or
    ``"elastic"`` (the elastic tip tracked in the cost, no constraint)."""
    if k not in range(1, 9):
        raise InputError(f"the paper has cases 1 to 8, got {k!r}")
    if formulation not in FORMULATIONS:
        raise InputError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
    arm = arm or load_paper_arm()
    if k in PAPER_WEIGHTS:
        return PointToPoint(arm, PAPER_START, PAPER_GOAL, PAPER_DURATION, PAPER_WEIGHTS[k])
    if formulation == "elastic":
        return PathTracking(arm, paper_path(PAPER_DURATION), PAPER_PATH_WEIGHTS[k])
    return PathConstrained(arm, paper_path(PAPER_DURATION, start_angle=PAPER_START_NUDGE),
                           PAPER_PATH_WEIGHTS[k])
