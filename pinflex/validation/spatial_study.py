"""The UR5's forearm replay: pinflex's modal model against Exudyn's 3-D beam (issue 15).

:data:`UR5_MOTION` moves the shoulder pan, shoulder lift and elbow together with the wrists
still: the forearm starts 45 degrees below the horizontal, so the pan's turn reaches the tube
as bending along e2 and torsion about its axis, the lift and elbow as bending along e1, and the
wrists' centre of mass, off the axis, couples the three. :func:`agreement` is the largest
difference over the run as a fraction of the peak. ``python -m pinflex.validation.spatial_study``
prints the study: pinflex with 1, 2, 3 modes per plane against the finest Exudyn run, and
Exudyn's own convergence in elements and in step.

What it printed (2026-12-22, undamped, gravity on; % of the peak: |d| 0.382 mm, e1 0.191 mm,
e2 0.363 mm, twist 0.882 mrad; against 64 elements at 5e-5 s):

====================  ======  ======  ======  ======  ========
run                     |d|      e1      e2   twist   wall (s)
====================  ======  ======  ======  ======  ========
pinflex, 1 mode        8.48    7.51    8.11    2.19       3
pinflex, 2 modes       0.71    0.31    0.74    0.33      11
pinflex, 3 modes       0.71    0.31    0.74    0.33     100
exudyn 8 el.          10.89    2.85   11.43    1.35       5
exudyn 16 el.          3.04    0.96    3.18    0.34       8
exudyn 32 el.          0.55    0.20    0.57    0.07      16
exudyn 4e-4 s          4.25    3.33    4.45    2.63       5
exudyn 2e-4 s          1.43    0.91    1.51    0.66       9
exudyn 1e-4 s          0.31    0.18    0.33    0.13      17
====================  ======  ======  ======  ======  ========

(the 64-element reference: 32 s.) Against the Richardson extrapolation of the elements and the
step, pinflex's 2 modes are 0.80 % (e1 0.32, e2 0.83, twist 0.35); with gravity off 0.18 %: the
rest is the geometric stiffening that the tilted forearm's axial load gives Exudyn's beam and
pinflex's spatial beam does not have (:mod:`.spatial_exudyn`). The third mode per plane is the
tube between the clamp and the wrists' 0.24-0.48 kg m^2, at 2.5 kHz: it changes nothing.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.arm import FlexibleArm, bundled_model
from .spatial_replay import CosineMotion, SpatialResponse, replay_spatial

__all__ = ["UR5_END", "UR5_MOTION", "Agreement", "agreement", "ur5_arm"]

#: the joints' start (rad): the forearm 45 degrees below the horizontal, the wrists at 0
_START = np.array([0.0, -np.pi / 4, np.pi / 2, 0.0, 0.0, 0.0])
#: pan 0.6 rad, lift 0.4 rad, elbow -0.5 rad in 0.5 s, then held
UR5_MOTION = CosineMotion(_START, np.array([0.6, 0.4, -0.5, 0.0, 0.0, 0.0]), 0.5)
#: the replay's end (s): 0.5 s of residual vibration after the motion
UR5_END = 1.0


@dataclass(frozen=True)
class Agreement:
    """The largest differences of a response from a reference over their common instants, each
    as a fraction of the reference's peak: ``deflection`` max_t |d - d_ref| / max_t |d_ref|
    (|.| the lateral vector's length, e1 and e2 together), ``e1``, ``e2`` per direction (over
    that direction's own peak), ``twist``; and the reference's peaks (m, m, m, rad)."""

    deflection: float
    e1: float
    e2: float
    twist: float
    peaks: tuple[float, float, float, float]

    @property
    def worst(self) -> float:
        """The largest of the four fractions."""
        return max(self.deflection, self.e1, self.e2, self.twist)


def agreement(response: SpatialResponse, reference: SpatialResponse) -> Agreement:
    """How far ``response`` is from ``reference`` at the reference's instants (linear
    interpolation of the response between its own, which must span them)."""
    t = reference.t
    if response.t[0] > t[0] + 1e-12 or response.t[-1] < t[-1] - 1e-12:
        raise InputError(f"the response spans {response.t[0]:g}..{response.t[-1]:g} s, not the "
                         f"reference's {t[0]:g}..{t[-1]:g} s")
    deflection = np.column_stack([np.interp(t, response.t, response.deflection[:, i])
                                  for i in range(2)])
    twist = np.interp(t, response.t, response.twist)
    ref_d, ref_t = reference.deflection, reference.twist
    peaks = (float(np.linalg.norm(ref_d, axis=1).max()), float(np.abs(ref_d[:, 0]).max()),
             float(np.abs(ref_d[:, 1]).max()), float(np.abs(ref_t).max()))
    if min(peaks) <= 0.0:
        raise InputError("the reference does not move: no peak to compare with")
    error = deflection - ref_d
    return Agreement(float(np.linalg.norm(error, axis=1).max()) / peaks[0],
                     float(np.abs(error[:, 0]).max()) / peaks[1],
                     float(np.abs(error[:, 1]).max()) / peaks[2],
                     float(np.abs(twist - ref_t).max()) / peaks[3], peaks)


def ur5_arm(n_modes: int | None = None) -> FlexibleArm:
    """The bundled UR5 with the flexible forearm, undamped (the two models damp differently:
    modal in pinflex, stiffness-proportional in Exudyn), ``n_modes`` per bending plane."""
    return FlexibleArm.from_urdf(bundled_model("ur5_flexible_forearm"), n_modes=n_modes,
                                 damping_ratio=0.0)


def main(argv: list[str] | None = None) -> int:
    """The study (slow: minutes). Arguments: the finest elements and step, then the test's,
    e.g. ``64 5e-5 32 1e-4``."""
    from .spatial_exudyn import run_exudyn_spatial

    argv = sys.argv[1:] if argv is None else argv
    values = [float(v) for v in argv] if argv else [64, 5e-5, 32, 1e-4]
    elements, step, test_elements, test_step = int(values[0]), values[1], int(values[2]), values[3]
    arm = ur5_arm(2)
    finest = run_exudyn_spatial(arm, UR5_MOTION, UR5_END, elements, step)
    peaks = agreement(finest, finest).peaks
    print(f"reference {finest.source}: peaks |d| {peaks[0]:.4e} m, e1 {peaks[1]:.4e} m, "
          f"e2 {peaks[2]:.4e} m, twist {peaks[3]:.4e} rad; wall {finest.wall:.1f} s")
    print(f"{'% of the peak':<40} {'|d|':>8} {'e1':>8} {'e2':>8} {'twist':>8} {'wall (s)':>9}")
    pinflex_runs = {}
    for modes in (1, 2, 3):
        # 3 modes reach 2.5 kHz (the beam between a clamp and the heavy wrists): DOP853 is
        # stability-bound there, and its error control at 1e-7 is still 1e-6 of the peak
        pinflex_runs[modes] = replay_spatial(ur5_arm(modes), UR5_MOTION, finest.t,
                                             rtol=1e-9 if modes < 3 else 1e-7,
                                             atol=1e-12 if modes < 3 else 1e-10)
        _report(pinflex_runs[modes], finest)
    for n in sorted({elements // 8, elements // 4, elements // 2} - {0}):
        _report(run_exudyn_spatial(arm, UR5_MOTION, UR5_END, n, step), finest)
    for factor in (8, 4, 2):
        _report(run_exudyn_spatial(arm, UR5_MOTION, UR5_END, elements, factor * step), finest)
    test = run_exudyn_spatial(arm, UR5_MOTION, UR5_END, test_elements, test_step)
    _report(test, finest)
    _report(pinflex_runs[2], test, f"pinflex 2 modes vs {test_elements} el., {test_step:g} s")
    return 0


def _report(run: SpatialResponse, reference: SpatialResponse, name: str | None = None) -> None:
    found = agreement(run, reference)
    print(f"{name or run.source:<40} {100 * found.deflection:8.3f} {100 * found.e1:8.3f} "
          f"{100 * found.e2:8.3f} {100 * found.twist:8.3f} {run.wall:9.1f}", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
