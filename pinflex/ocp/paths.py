r"""Desired tip paths sigma_d(t), with their first two time derivatives: Z = 2 coordinates in the
base XY plane for a planar arm, Z = 3 in the base frame for a spatial one (``arm.task_dimension``;
a path's own is :attr:`TipPath.dimension`, fixed by the points it is given).

A path problem (docs/model.md, section 6) needs sigma_d, d sigma_d/dt and d^2 sigma_d/dt^2 at any
instant of [0, T]. Four kinds:

- :class:`Line`: a straight segment run with the rest-to-rest timing law;
- :class:`CircularArc`: a circle's arc run with a rest-to-rest timing law (the paper's path); in
  space the circle's plane is given by its normal;
- :class:`SampledPath`: samples (t_k, p_k) through a quintic interpolating spline, so that the
  acceleration is continuous (C^4);
- :class:`FunctionPath`: user callables for the position and its two derivatives.

The timing law of the arc is the quintic :func:`quintic_timing`, s(tau) = 10 tau^3 - 15 tau^4
+ 6 tau^5 with tau = t / T, whose first and second derivatives vanish at both ends: the path
starts and ends at rest with zero acceleration. Beyond [0, T] a path holds its end points
(with zero rates), so that a solver's stray evaluation outside the interval stays harmless.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
from scipy.interpolate import make_interp_spline

from ..errors import InputError
from ..model.checks import number, positive

__all__ = [
    "CircularArc",
    "FunctionPath",
    "Line",
    "SampledPath",
    "TipPath",
    "path_from_dict",
    "quintic_timing",
]


def quintic_timing(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its first two derivatives in tau, tau
    clipped to [0, 1] (so s holds its end values, with zero rates, outside)."""
    tau = np.asarray(tau, dtype=float)
    inside = (tau >= 0.0) & (tau <= 1.0)
    c = np.clip(tau, 0.0, 1.0)
    s = c**3 * (10.0 - 15.0 * c + 6.0 * c**2)
    ds = np.where(inside, 30.0 * c**2 * (1.0 - c) ** 2, 0.0)
    dds = np.where(inside, 60.0 * c * (1.0 - c) * (1.0 - 2.0 * c), 0.0)
    return s, ds, dds


class TipPath(ABC):
    """sigma_d(t) over [0, duration] s, in m: Z = :attr:`dimension` coordinates (2 in the base
    XY plane, 3 in space)."""

    duration: float

    @abstractmethod
    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(sigma_d, d sigma_d / dt, d^2 sigma_d / dt^2) at times t (m,): each (m, Z), m,
        m/s, m/s^2."""

    @property
    def dimension(self) -> int:
        """Z, the number of the path's coordinates."""
        return int(self.start.size)

    def position(self, t: np.ndarray) -> np.ndarray:
        """sigma_d(t), (m, Z) m (a scalar t gives (Z,))."""
        return self._one(t, 0)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        return self._one(t, 1)

    def acceleration(self, t: np.ndarray) -> np.ndarray:
        return self._one(t, 2)

    @property
    def start(self) -> np.ndarray:
        return self.position(0.0)

    @property
    def end(self) -> np.ndarray:
        return self.position(self.duration)

    def length(self, samples: int = 2001) -> float:
        """Arc length of the path (m), by the polygon through ``samples`` instants."""
        points = self.position(np.linspace(0.0, self.duration, samples))
        return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))

    def to_dict(self) -> dict:
        """A plain description (JSON) that :func:`path_from_dict` rebuilds the path from."""
        raise InputError(f"a {type(self).__name__} cannot be written to a file; use a "
                         "Line, a CircularArc or a SampledPath")

    def _one(self, t: np.ndarray, which: int) -> np.ndarray:
        scalar = np.ndim(t) == 0
        values = self.evaluate(np.atleast_1d(np.asarray(t, dtype=float)))[which]
        return values[0] if scalar else values


def _positive_duration(duration: float) -> float:
    return positive(duration, "path duration", what="number of seconds")


def _point(value: object, name: str, size: int | None = None) -> np.ndarray:
    """A point (2,) (x, y) or (3,) (x, y, z) m; ``size`` the one required, if any."""
    sizes = (2, 3) if size is None else (size,)
    what = " or ".join({2: "two numbers (x, y)", 3: "three numbers (x, y, z)"}[k] for k in sizes)
    try:
        point = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be {what} in m, got {value!r}") from None
    if point.ndim != 1 or point.size not in sizes or not np.all(np.isfinite(point)):
        raise InputError(f"{name} must be {what}, finite, in m, got {value!r}")
    return point


def plane_axes(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) (3,) each: orthonormal axes of the plane through the origin with unit ``normal``
    (3,), v = normal x u, u the base x axis projected onto the plane (the base y axis where the
    normal is within 45 deg of x, so that the projection is never short): the polar angles of
    a :class:`CircularArc` in space are measured from u towards v."""
    axis = np.eye(3)[0] if abs(normal[0]) < np.sqrt(0.5) else np.eye(3)[1]
    u = axis - (axis @ normal) * normal
    u = u / np.linalg.norm(u)
    return u, np.cross(normal, u)


def _unit_normal(normal: object) -> np.ndarray:
    vector = _point(normal, "arc normal", 3)
    length = float(np.linalg.norm(vector))
    if length == 0.0:
        raise InputError("arc normal (0, 0, 0) has no direction")
    return vector / length


class Line(TipPath):
    """sigma_d = a + (b - a) s(t / T): the straight segment from ``start`` a to ``end`` b (2,)
    or (3,) m, run with the rest-to-rest quintic timing s in ``duration`` T s."""

    def __init__(self, start: tuple[float, ...], end: tuple[float, ...],
                 duration: float) -> None:
        self.a = _point(start, "line start")
        self.b = _point(end, "line end", self.a.size)
        if np.array_equal(self.a, self.b):
            raise InputError(f"line start and end are the same point {tuple(self.a.tolist())}: "
                             "the path does not move")
        self.duration = _positive_duration(duration)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, ds, dds = quintic_timing(np.asarray(t, dtype=float) / self.duration)
        span = self.b - self.a
        return (self.a + s[..., None] * span, (ds / self.duration)[..., None] * span,
                (dds / self.duration**2)[..., None] * span)

    def to_dict(self) -> dict:
        return {"kind": "line", "start": self.a.tolist(), "end": self.b.tolist(),
                "duration": self.duration}

    def __repr__(self) -> str:
        return (f"Line({tuple(self.a.round(4).tolist())} -> {tuple(self.b.round(4).tolist())}, "
                f"{self.duration:g} s)")


class CircularArc(TipPath):
    """sigma_d = c + r (cos alpha u + sin alpha v), alpha = alpha_0 + (alpha_1 - alpha_0)
    s(t / T), with the rest-to-rest quintic timing s; counter-clockwise (about the normal) when
    alpha_1 > alpha_0.

    centre (2,) m in the base XY plane (u, v the base x and y axes), or (3,) m in space with the
    circle's ``normal`` (3,) (u, v from :func:`plane_axes`); radius m; start_angle, end_angle
    rad (polar angles about the centre); duration T s.
    """

    def __init__(self, centre: tuple[float, ...], radius: float, start_angle: float,
                 end_angle: float, duration: float,
                 normal: tuple[float, float, float] | None = None) -> None:
        self.centre = _point(centre, "arc centre")
        if self.centre.size == 2 and normal is not None:
            raise InputError(f"arc normal {normal!r} given with a planar centre: an arc in the "
                             "base XY plane has none")
        if self.centre.size == 3 and normal is None:
            raise InputError("arc normal is missing: an arc about a 3-D centre needs its plane's "
                             "normal")
        self.normal = None if normal is None else _unit_normal(normal)
        self.axes = np.eye(2) if normal is None else np.array(plane_axes(self.normal))
        positive(radius, "arc radius", "m", "length")
        for name, angle in (("start_angle", start_angle), ("end_angle", end_angle)):
            number(angle, f"arc {name}", "a finite angle in rad")
        if start_angle == end_angle:
            raise InputError("arc start_angle and end_angle are equal: the path does not move")
        self.radius = float(radius)
        self.start_angle, self.end_angle = float(start_angle), float(end_angle)
        self.duration = _positive_duration(duration)

    @classmethod
    def through(cls, centre: tuple[float, ...], start: tuple[float, ...],
                end: tuple[float, ...], duration: float, clockwise: bool = False,
                normal: tuple[float, float, float] | None = None) -> CircularArc:
        """The arc about ``centre`` from the point ``start`` (which fixes the radius) to the
        polar angle of ``end`` (which need not lie on the circle), counter-clockwise unless
        ``clockwise``. In space (3-D points) the circle's plane is the one through the three
        points, its normal (start - c) x (end - c) (counter-clockwise then runs the short way),
        or the given ``normal``, to which start - c must be perpendicular (end is projected)."""
        centre_ = _point(centre, "arc centre")
        start_, end_ = (_point(v, n, centre_.size) for v, n in ((start, "arc start"),
                                                                 (end, "arc end")))
        radius = float(np.linalg.norm(start_ - centre_))
        if radius == 0.0:
            raise InputError("arc start coincides with its centre")
        if centre_.size == 3:
            normal = _arc_normal(centre_, start_, end_, radius, normal)
        axes = np.eye(2) if normal is None else np.array(plane_axes(_unit_normal(normal)))
        a0, a1 = (float(np.arctan2(*(axes @ (point - centre_))[::-1])) for point in (start_, end_))
        sweep = (a1 - a0) % (2 * np.pi)
        if clockwise:
            sweep -= 2 * np.pi
        return cls(tuple(centre_), radius, a0, a0 + sweep, duration, normal=normal)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        span = self.end_angle - self.start_angle
        s, ds, dds = quintic_timing(t / self.duration)
        alpha = self.start_angle + span * s
        rate = span * ds / self.duration
        rate2 = span * dds / self.duration**2
        radial = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1) @ self.axes
        tangent = np.stack([-np.sin(alpha), np.cos(alpha)], axis=-1) @ self.axes
        position = self.centre + self.radius * radial
        velocity = self.radius * rate[..., None] * tangent
        acceleration = self.radius * (rate2[..., None] * tangent - (rate**2)[..., None] * radial)
        return position, velocity, acceleration

    def to_dict(self) -> dict:
        described = {"kind": "circular_arc", "centre": self.centre.tolist(),
                     "radius": self.radius, "start_angle": self.start_angle,
                     "end_angle": self.end_angle, "duration": self.duration}
        if self.normal is not None:
            described["normal"] = self.normal.tolist()
        return described

    def __repr__(self) -> str:
        return (f"CircularArc(centre={tuple(self.centre.round(4).tolist())}, radius={self.radius:g}, "
                f"angles {self.start_angle:.4f} -> {self.end_angle:.4f} rad, {self.duration:g} s)")


def _arc_normal(centre: np.ndarray, start: np.ndarray, end: np.ndarray, radius: float,
                normal: object) -> np.ndarray:
    """The normal (3,) of a spatial arc through ``start`` about ``centre``: the given one, with
    start - c perpendicular to it, or (start - c) x (end - c)."""
    if normal is None:
        cross = np.cross(start - centre, end - centre)
        if np.linalg.norm(cross) <= 1e-12 * radius * max(np.linalg.norm(end - centre), 1e-300):
            raise InputError("arc centre, start and end are collinear: give the arc's normal")
        return cross / np.linalg.norm(cross)
    unit = _unit_normal(normal)
    if abs(unit @ (start - centre)) > 1e-9 * radius:
        raise InputError(f"arc normal {tuple(unit.round(6).tolist())} is not perpendicular to "
                         "start - centre: the start is not on the circle's plane")
    return unit


class SampledPath(TipPath):
    """Samples t (k,) s from 0 to T and points (k, Z) m, Z = 2 or 3, k >= 6, through a quintic
    interpolating spline (scipy's make_interp_spline, k = 5): position, velocity and
    acceleration continuous. For a rest-to-rest motion the samples themselves must start and
    end at rest (e.g. be taken from a path with a rest-to-rest timing law)."""

    def __init__(self, t: np.ndarray, points: np.ndarray) -> None:
        try:
            t = np.asarray(t, dtype=float)
            points = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            raise InputError("path samples must be arrays of numbers") from None
        if t.ndim != 1 or points.ndim != 2 or points.shape[0] != t.size or \
                points.shape[1] not in (2, 3):
            raise InputError(f"path samples need t (k,) and points (k, 2) or (k, 3), got t "
                             f"{t.shape} and points {points.shape}")
        if t.size < 6:
            raise InputError(f"a sampled path needs at least 6 samples for its quintic spline, "
                             f"got {t.size}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(points))):
            raise InputError("path samples contain non-finite values")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0.0):
            raise InputError("path sample times must start at 0 and increase strictly")
        self.t, self.points = t.copy(), points.copy()
        self.duration = float(t[-1])
        self._spline = make_interp_spline(t, points, k=5)
        self._velocity = self._spline.derivative(1)
        self._acceleration = self._spline.derivative(2)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        inside = ((t >= 0.0) & (t <= self.duration))[..., None]
        clipped = np.clip(t, 0.0, self.duration)
        return (self._spline(clipped), np.where(inside, self._velocity(clipped), 0.0),
                np.where(inside, self._acceleration(clipped), 0.0))

    def to_dict(self) -> dict:
        return {"kind": "sampled", "t": self.t.tolist(), "points": self.points.tolist()}

    def __repr__(self) -> str:
        return f"SampledPath({self.t.size} samples, {self.duration:g} s)"


class FunctionPath(TipPath):
    """User callables position(t), velocity(t), acceleration(t), each mapping times (m,) to
    (m, Z), Z = 2 or 3 (fixed by position's first answer); checked once on a probe of 11
    instants (shapes, finiteness, and that velocity and
    acceleration are the derivatives of position to 1e-4 relative by central differences)."""

    def __init__(self, position: Callable[[np.ndarray], np.ndarray],
                 velocity: Callable[[np.ndarray], np.ndarray],
                 acceleration: Callable[[np.ndarray], np.ndarray], duration: float) -> None:
        self.duration = _positive_duration(duration)
        self._functions = (position, velocity, acceleration)
        for name, function in zip(("position", "velocity", "acceleration"), self._functions):
            if not callable(function):
                raise InputError(f"path {name} must be callable, got {function!r}")
        self._size = self._answer_size()
        probe = np.linspace(0.05, 0.95, 11) * self.duration
        values = self.evaluate(probe)
        h = 1e-5 * self.duration
        for order, name in ((1, "velocity"), (2, "acceleration")):
            hi, lo = self.evaluate(probe + h)[order - 1], self.evaluate(probe - h)[order - 1]
            numeric = (hi - lo) / (2.0 * h)
            scale = max(np.abs(numeric).max(), np.abs(values[order]).max(), 1e-12)
            if np.abs(numeric - values[order]).max() > 1e-4 * scale:
                raise InputError(f"path {name} is not the time derivative of its "
                                 f"{'position' if order == 1 else 'velocity'}")

    def _answer_size(self) -> int:
        """Z of the position's answer at t = 0 (2 or 3)."""
        t = np.zeros(1)
        try:
            value = np.asarray(self._functions[0](t), dtype=float)
        except Exception as exc:   # a user's function: say whose it is, keep the reason
            raise InputError(f"path position(t) failed: {exc}") from exc
        if value.ndim != 2 or value.shape[-1] not in (2, 3):
            raise InputError(f"path position(t) must return shape (m, 2) or (m, 3), got "
                             f"{value.shape}")
        return int(value.shape[-1])

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        values = []
        for name, function in zip(("position", "velocity", "acceleration"), self._functions):
            try:
                value = np.asarray(function(t), dtype=float)
            except Exception as exc:   # a user's function: say whose it is, keep the reason
                raise InputError(f"path {name}(t) failed: {exc}") from exc
            if value.shape != (*t.shape, self._size) or not np.all(np.isfinite(value)):
                raise InputError(f"path {name}(t) must return finite values of shape "
                                 f"{(*t.shape, self._size)}, got shape {value.shape}")
            values.append(value)
        return tuple(values)


def path_from_dict(description: dict) -> TipPath:
    """The path a :meth:`TipPath.to_dict` description stands for."""
    kind = description.get("kind")
    if kind == "circular_arc":
        return CircularArc(tuple(description["centre"]), description["radius"],
                           description["start_angle"], description["end_angle"],
                           description["duration"], normal=description.get("normal"))
    if kind == "line":
        return Line(tuple(description["start"]), tuple(description["end"]),
                    description["duration"])
    if kind == "sampled":
        return SampledPath(np.array(description["t"]), np.array(description["points"]))
    raise InputError(f"unknown path kind {kind!r}: expected 'circular_arc', 'line' or 'sampled'")
