"""Desired tip paths: the paper's arc, samples and callables, and their time derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from pinflex import InputError
from pinflex.ocp.paths import (
    CircularArc,
    FunctionPath,
    SampledPath,
    path_from_dict,
    quintic_timing,
)
from pinflex.paper.cases import paper_path


def time_derivative(path, t: np.ndarray, which: int, h: float = 1e-5) -> np.ndarray:
    """Central difference in time of the position (which = 0) or velocity (which = 1)."""
    return (path.evaluate(t + h)[which] - path.evaluate(t - h)[which]) / (2 * h)


def test_quintic_timing_is_rest_to_rest():
    s, ds, dds = quintic_timing(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(s, [0.0, 1.0])
    np.testing.assert_array_equal(ds, [0.0, 0.0])
    np.testing.assert_array_equal(dds, [0.0, 0.0])
    tau = np.linspace(0.01, 0.99, 50)
    h = 1e-6
    np.testing.assert_allclose(quintic_timing(tau)[1],
                               (quintic_timing(tau + h)[0] - quintic_timing(tau - h)[0]) / (2 * h),
                               atol=1e-8)
    np.testing.assert_allclose(quintic_timing(tau)[2],
                               (quintic_timing(tau + h)[1] - quintic_timing(tau - h)[1]) / (2 * h),
                               atol=1e-6)
    assert quintic_timing(0.5)[0] == pytest.approx(0.5)          # symmetric about the middle


def test_paper_path_runs_counter_clockwise_on_its_circle_from_the_stretched_pose():
    path = paper_path()
    t = np.linspace(0.0, 3.0, 301)
    position = path.position(t)
    np.testing.assert_allclose(np.linalg.norm(position - [1.3, 0.0], axis=1), 0.1, rtol=1e-14)
    np.testing.assert_allclose(path.start, [1.4, 0.0], atol=1e-15)
    end_angle = np.arctan2(0.1, -0.03)
    np.testing.assert_allclose(path.end, [1.3 + 0.1 * np.cos(end_angle), 0.1 * np.sin(end_angle)],
                               atol=1e-15)
    # the paper's end point (1.27, 0.1) is 4 mm off the circle, along the same polar angle
    assert np.linalg.norm(path.end - [1.27, 0.1]) == pytest.approx(0.1044 - 0.1, abs=1e-4)
    assert np.all(np.diff(np.unwrap(np.arctan2(position[:, 1], position[:, 0] - 1.3))) >= 0)
    assert path.length() == pytest.approx(0.1 * end_angle, rel=1e-6)
    for which in (1, 2):
        np.testing.assert_array_equal(path.evaluate(np.array([0.0, 3.0]))[which], 0.0)


@pytest.mark.parametrize("make", [
    paper_path,
    lambda: CircularArc((0.5, -0.2), 0.3, 2.0, -1.0, 1.5),                # clockwise
    lambda: CircularArc.through((1.0, 0.0), (1.2, 0.0), (0.8, 0.0), 2.0, clockwise=True),
])
def test_arc_velocity_and_acceleration_are_the_time_derivatives(make):
    path = make()
    t = np.linspace(0.02, 0.98, 41) * path.duration
    np.testing.assert_allclose(path.velocity(t), time_derivative(path, t, 0), atol=1e-9)
    np.testing.assert_allclose(path.acceleration(t), time_derivative(path, t, 1), atol=1e-8)


def test_a_path_holds_its_ends_outside_its_interval():
    path = paper_path()
    position, velocity, acceleration = path.evaluate(np.array([-0.5, 3.5]))
    np.testing.assert_allclose(position, [path.start, path.end], atol=1e-15)
    assert not velocity.any() and not acceleration.any()


def test_sampled_path_interpolates_and_differentiates_its_samples():
    arc = paper_path()
    t = np.linspace(0.0, 3.0, 121)
    sampled = SampledPath(t, arc.position(t))
    np.testing.assert_allclose(sampled.position(t), arc.position(t), atol=1e-15)
    inner = np.linspace(0.05, 2.95, 59)
    np.testing.assert_allclose(sampled.velocity(inner), time_derivative(sampled, inner, 0),
                               atol=1e-9)
    np.testing.assert_allclose(sampled.acceleration(inner), time_derivative(sampled, inner, 1),
                               atol=1e-7)
    # and it converges to the arc it samples
    np.testing.assert_allclose(sampled.velocity(inner), arc.velocity(inner), atol=1e-7)
    np.testing.assert_allclose(sampled.acceleration(inner), arc.acceleration(inner), atol=1e-5)


def test_function_path_checks_its_derivatives():
    def position(t):
        return np.stack([np.cos(t), np.sin(t)], axis=-1)

    def velocity(t):
        return np.stack([-np.sin(t), np.cos(t)], axis=-1)

    def acceleration(t):
        return -position(t)

    path = FunctionPath(position, velocity, acceleration, 2.0)
    np.testing.assert_allclose(path.acceleration(1.0), -position(1.0))
    with pytest.raises(InputError, match="velocity is not the time derivative of its position"):
        FunctionPath(position, position, acceleration, 2.0)
    with pytest.raises(InputError, match="acceleration is not the time derivative"):
        FunctionPath(position, velocity, velocity, 2.0)
    with pytest.raises(InputError, match=r"must return finite values of shape \(11, 2\)"):
        FunctionPath(position, velocity, lambda t: np.zeros(3), 2.0)
    with pytest.raises(InputError, match="position\\(t\\) failed: boom"):
        FunctionPath(lambda t: (_ for _ in ()).throw(ValueError("boom")), velocity,
                     acceleration, 2.0)
    with pytest.raises(InputError, match="cannot be written to a file"):
        path.to_dict()


@pytest.mark.parametrize("path", [paper_path(), SampledPath(np.linspace(0, 1, 8),
                                                            np.random.default_rng(0).normal(
                                                                size=(8, 2)))])
def test_paths_survive_their_plain_description(path):
    again = path_from_dict(path.to_dict())
    t = np.linspace(0.0, path.duration, 17)
    for a, b in zip(path.evaluate(t), again.evaluate(t)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("make, match", [
    (lambda: CircularArc((0, 0), -1.0, 0.0, 1.0, 1.0), "radius must be a positive"),
    (lambda: CircularArc((0, 0), 1.0, 0.0, 0.0, 1.0), "does not move"),
    (lambda: CircularArc((0, 0, 0, 0), 1.0, 0.0, 1.0, 1.0), "centre must be two numbers"),
    (lambda: CircularArc((0, 0), 1.0, 0.0, 1.0, 0.0), "duration must be a positive"),
    (lambda: CircularArc.through((0, 0), (0, 0), (1, 0), 1.0), "coincides with its centre"),
    (lambda: SampledPath(np.arange(5.0), np.zeros((5, 2))), "at least 6 samples"),
    (lambda: SampledPath(np.arange(1.0, 7.0), np.zeros((6, 2))), "start at 0"),
    (lambda: SampledPath(np.arange(6.0), np.zeros((6, 4))), r"points \(k, 2\)"),
    (lambda: SampledPath(np.arange(6.0), np.full((6, 2), np.nan)), "non-finite"),
    (lambda: path_from_dict({"kind": "spiral"}), "unknown path kind 'spiral'"),
])
def test_bad_paths_are_refused(make, match):
    with pytest.raises(InputError, match=match):
        make()
