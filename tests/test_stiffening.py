"""Geometric (centrifugal) stiffening: Kane, Ryan and Banerjee's spin-up beam.

Kane, Ryan and Banerjee (J. Guidance 10(2), 1987): a uniform beam, L = 10 m, EI = 1.4e4 N m^2,
rho A = 1.2 kg/m, clamped to a hub spun up to 6 rad/s in 15 s along
omega(t) = (6/15) (t - (15 / 2 pi) sin(2 pi t / 15)), then held. Its first clamped frequency,
3.8 rad/s, lies below the final spin rate: a model without the stiffening loses its first mode's
stiffness once omega > 3.8 rad/s and diverges; with it, the tip deflection stays bounded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pinflex
from pinflex.model.description import ArmParameters, LinkParameters

SPIN_RATE, SPIN_UP = 6.0, 15.0


def kane_beam(tmp_path: Path, modes: int, stiffening: bool) -> pinflex.FlexibleArm:
    link = LinkParameters(length=10.0, width=0.05, thickness=0.02, density=1.0, hub_mass=0.0,
                          hub_inertia=0.0, mass_per_length=1.2, flexible=True,
                          flexural_rigidity=1.4e4, modes=modes)
    path = pinflex.write_urdf(ArmParameters(name="kane_spin_up", links=(link,)),
                              tmp_path / f"kane_{modes}.urdf")
    return pinflex.FlexibleArm.from_urdf(path, geometric_stiffening=stiffening)


def spin_acceleration(t: float) -> np.ndarray:
    """d omega / dt of the spin-up (rad/s^2)."""
    if t >= SPIN_UP:
        return np.zeros(1)
    return np.array([SPIN_RATE / SPIN_UP * (1.0 - np.cos(2.0 * np.pi * t / SPIN_UP))])


def spin_up(arm: pinflex.FlexibleArm, duration: float = 20.0):
    """The prescribed hub motion (u = ddtheta) replayed on the arm, stopped if the tip deflection
    passes 20 m (twice the beam's length)."""
    data = arm.create_data()
    modes = slice(1, 1 + arm.n_modes)

    def diverged(t: float, x: np.ndarray) -> float:
        return 20.0 - abs(x[modes].sum())

    diverged.terminal = True
    solution = solve_ivp(lambda t, x: arm.state_derivative(x, spin_acceleration(t), data),
                         (0.0, duration), np.zeros(arm.nx), method="DOP853", rtol=1e-9,
                         atol=1e-12, max_step=0.05, events=diverged)
    return solution.t, solution.y[modes].sum(axis=0), solution.y[arm.nq]


def test_the_first_frequency_lies_below_the_spin_rate(tmp_path):
    arm = kane_beam(tmp_path, 2, stiffening=False)
    assert arm.natural_frequencies()[0] == pytest.approx(3.80, abs=0.005)
    assert arm.natural_frequencies()[0] < SPIN_RATE


def test_without_stiffening_the_spin_up_diverges(tmp_path):
    t, delta, omega = spin_up(kane_beam(tmp_path, 2, stiffening=False))
    assert t[-1] < SPIN_UP and abs(delta[-1]) >= 20.0 - 1e-9
    # it goes once the spin passes the first frequency, whose stiffness it has lost
    assert omega[-1] > kane_beam(tmp_path, 2, stiffening=False).natural_frequencies()[0]


def test_with_stiffening_the_spin_up_stays_bounded(tmp_path):
    t, delta, omega = spin_up(kane_beam(tmp_path, 2, stiffening=True))
    assert t[-1] == pytest.approx(20.0) and omega[-1] == pytest.approx(SPIN_RATE, rel=1e-9)
    peak = np.abs(delta).max()
    assert 0.3 < peak < 1.0                            # the beam lags behind the spin-up ...
    after = t >= SPIN_UP
    assert np.abs(delta[after]).max() < 0.02 * peak    # ... and hardly vibrates once at speed


@pytest.mark.slow
def test_the_spin_up_deflection_has_converged_in_the_modes(tmp_path):
    two = spin_up(kane_beam(tmp_path, 2, stiffening=True))
    four = spin_up(kane_beam(tmp_path, 4, stiffening=True))
    peaks = [np.min(delta) for _, delta, _ in (two, four)]
    assert peaks[0] == pytest.approx(peaks[1], rel=5e-3)
