"""Figures of motions, like the paper's figures 2-19, for one motion or an overlay of several.

A *motion* is a :class:`pinflex.Solution` or a :class:`pinflex.Simulation` (or anything shaped
like one: ``.problem.arm`` and ``.theta``/``.dtheta``, or ``.arm`` and ``.q``/``.dq``, with
``.t``, ``.tau``, ``.delta``, ``.rigid_tip``, ``.elastic_tip``). Every plot function takes one
motion or a sequence of them and returns a :class:`matplotlib.figure.Figure`.

How the figures read:

- **colour = motion** (matplotlib's tab10 cycle, in the order given), with a legend from
  ``labels`` (e.g. ``["case 1", "case 2"]``, one per motion; a plain string for one motion).
  Several motions without labels are "motion 1", "motion 2", ...; one gets no motion legend.
  Where overlaid curves coincide, the earlier motion's is drawn wider and shows as a rim, and
  a motion whose joint angles follow an earlier one's to 2 % of their span (the paper's cases 3
  and 4) is drawn dashed on top of it, its legend entry saying on which.
- **titles**: a motion that did not converge (``converged`` False) puts "not converged" in
  every panel's title and its legend entry; :func:`save_figures` puts its ``title`` (the case
  and its weights, say) above each figure.
- **torques**: where end layers carry spikes far above the rest (case 4's torques peak at
  1.2-1.8 N m in the first and last 10 ms, against 0.1 N m between), the panel is clipped to
  the interior's range (and at least the limit's), the clipped peaks noted in the panel.
- **legend**: in a figure of its own, a row above the panels, where it hides no curve and no
  limit line; inside the axes when drawing into a given ``ax``; in :func:`overview`, one legend
  in the tip path panel.
- **joints: one panel per joint**, stacked with a shared time axis. An overlay of the paper's
  four cases would otherwise put twelve curves and their limits in one panel; per panel, the
  cases compare at a glance and each joint's limit lines sit right on its curves. Passing a
  single Axes as ``ax`` draws all joints into it instead, joint i with line style i (solid,
  dashed, dash-dot, dotted), for a compact panel.
- **limits** are grey dashed horizontal lines: the arm's URDF limits (``arm.velocity_limit``,
  ``arm.effort_limit``; skipped where infinite) at +-limit, a tracking-error bound where one is
  given at +limit.
- **tip path**: the elastic tip solid, the rigid tip sigma(theta) dashed, the desired path (when
  the motion's problem has ``desired_tip(t) -> (m, 2)``) black dotted; start o, goal (the end
  of the motion) *. Axes x, y of the base frame, equal aspect.
- **units**: t in s, tip positions in m, angles in rad, speeds in rad/s, torques in N m; the
  tip deflection and the tracking error, millimetre quantities, in mm.

The figures are built with :class:`matplotlib.figure.Figure` and an Agg canvas directly, not
pyplot: no global state is touched (the calling program's pyplot backend included), no window
opens, no display is needed, and figures can be built in several threads at once. Write one with
``figure.savefig(path)``, or all of them with :func:`save_figures`.

Every artist a test or a caller may want to find carries a ``gid``: ``"data"`` for a curve of a
time plot, ``"limit"`` for a limit line, ``"elastic tip"``, ``"rigid tip"``, ``"desired path"``,
``"start"``, ``"goal"`` in the tip path.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure, SubFigure
from matplotlib.gridspec import SubplotSpec
from matplotlib.lines import Line2D

from ..errors import InputError
from ..io.atomic import atomic_path

__all__ = [
    "joint_angles",
    "joint_speeds",
    "joint_torques",
    "overview",
    "save_figures",
    "tip_deflection",
    "tip_path",
    "tracking_error",
]

DPI = 120
_COLOURS = colormaps["tab10"].colors
_JOINT_STYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))
_LIMIT_STYLE = {"color": "0.45", "linestyle": (0, (5, 3)), "linewidth": 1.0, "zorder": 1}
#: line styles of the tip deflections of the flexible links before the last
_EARLIER_LINKS = ("dotted", "dashdot", "dashed")
_GUIDE = "0.2"  # colour of the legend's style keys when several motions share one style

Motions = object  # one motion or a sequence of them (kept loose: duck-typed)
AxesArg = Axes | Sequence[Axes] | None


# ---------------------------------------------------------------------------- motions
@dataclass(frozen=True)
class _Motion:
    """One motion's histories, whatever it came from (arrays in SI units)."""

    arm: object
    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    tau: np.ndarray
    delta: np.ndarray
    rigid_tip: np.ndarray
    elastic_tip: np.ndarray
    desired_tip: Callable[[np.ndarray], np.ndarray] | None
    is_solution: bool
    label: str | None
    colour: tuple
    width: float  # line width, points
    converged: bool = True
    dashes: object = "-"  # line style of its curves: dashed where it lies on an earlier motion
    deflections: np.ndarray | None = None  # (n_t, F): every flexible link's, the last = delta

    @property
    def n_joints(self) -> int:
        return self.theta.shape[1]

    def desired(self) -> np.ndarray:
        """The desired tip positions at ``t``, (n_t, Z) m (Z the tip's, 2 or 3)."""
        name = f"{self.label or 'the motion'}"
        path = np.asarray(self.desired_tip(self.t), dtype=float)
        size = self.rigid_tip.shape[1]
        if path.shape != (self.t.size, size):
            raise InputError(f"desired_tip(t) of {name} returned shape {path.shape}, expected "
                             f"({self.t.size}, {size})")
        return path


def _adapt(motion: object, number: int, label: str | None, colour: tuple,
           width: float) -> _Motion:
    """A :class:`_Motion` from a Solution-like or Simulation-like object (``number`` from 1,
    for the messages)."""
    name = f"motion {number}"
    problem = getattr(motion, "problem", None)
    try:
        if problem is not None and hasattr(problem, "arm"):        # a Solution
            arm, theta, dtheta = problem.arm, motion.theta, motion.dtheta
            desired = getattr(problem, "desired_tip", None)
            is_solution = True
        elif hasattr(motion, "arm") and hasattr(motion, "q"):       # a Simulation
            arm = motion.arm
            n = int(arm.n_joints)
            theta, dtheta = np.asarray(motion.q)[:, :n], np.asarray(motion.dq)[:, :n]
            desired, is_solution = None, False
        else:
            raise InputError(f"{name} is a {type(motion).__name__}, not a pinflex.Solution or "
                             f"pinflex.Simulation")
        arrays = {"t": motion.t, "theta": theta, "dtheta": dtheta, "tau": motion.tau,
                  "delta": motion.delta, "rigid_tip": motion.rigid_tip,
                  "elastic_tip": motion.elastic_tip,
                  "deflections": getattr(motion, "deflections", None)}
        n_joints = int(arm.n_joints)
    except AttributeError as exc:
        raise InputError(f"{name} ({type(motion).__name__}) lacks what a motion has: {exc}") from None
    try:
        arrays = {key: np.asarray(value, dtype=float) for key, value in arrays.items()}
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: its histories are not numeric arrays ({exc})") from None
    n_t = arrays["t"].size
    # a spatial arm's tips have z too: (n_t, 3); the tip-path plot shows their XY projection
    size = 3 if arrays["rigid_tip"].ndim == 2 and arrays["rigid_tip"].shape[1] == 3 else 2
    if arrays["deflections"] is None or arrays["deflections"].ndim == 0:
        arrays["deflections"] = arrays["delta"][:, None]   # a motion that has only delta
    expected = {"t": (n_t,), "theta": (n_t, n_joints), "dtheta": (n_t, n_joints),
                "tau": (n_t, n_joints), "delta": (n_t,), "rigid_tip": (n_t, size),
                "elastic_tip": (n_t, size), "deflections": (n_t, arrays["deflections"].shape[-1])}
    if arrays["t"].ndim != 1 or n_t < 2:
        raise InputError(f"{name}: t must be a 1-D array of at least 2 times, got shape "
                         f"{arrays['t'].shape}")
    for key, shape in expected.items():
        if arrays[key].shape != shape:
            raise InputError(f"{name}: {key} has shape {arrays[key].shape}, expected {shape}")
    if desired is not None and not callable(desired):
        desired = None
    converged = getattr(motion, "converged", True) is not False
    if not converged and label is not None:
        label = f"{label} (not converged)"
    return _Motion(arm=arm, desired_tip=desired, is_solution=is_solution, label=label,
                   colour=colour, width=width, converged=converged, **arrays)


def _is_motion(value: object) -> bool:
    return hasattr(value, "t") and (hasattr(value, "problem") or hasattr(value, "arm"))


def _prepare(motions: Motions, labels: Sequence[str] | str | None) -> list[_Motion]:
    """Validated motions with their labels and colours."""
    if _is_motion(motions):
        items = [motions]
    elif isinstance(motions, Sequence) and not isinstance(motions, str | bytes):
        items = list(motions)
    else:
        raise InputError(f"expected a motion (pinflex.Solution or pinflex.Simulation) or a "
                         f"sequence of them, got {type(motions).__name__}")
    if not items:
        raise InputError("no motions to plot: the sequence is empty")
    if labels is None:
        names: list[str | None] = [None] if len(items) == 1 else [
            f"motion {k + 1}" for k in range(len(items))]
    else:
        if isinstance(labels, str):
            labels = [labels]
        elif not isinstance(labels, Sequence):
            raise InputError(f"labels must be a sequence of strings, got {type(labels).__name__}")
        if len(labels) != len(items):
            raise InputError(f"got {len(labels)} labels for {len(items)} motions")
        names = [str(label) for label in labels]
    # Overlaid motions often coincide (the paper's cases 3 and 4 nearly do): the earlier ones
    # are drawn wider, so that one hidden under a later one still shows as a rim.
    step = 0.0 if len(items) == 1 else min(0.3, 1.0 / (len(items) - 1))
    prepared = [_adapt(item, k + 1, names[k], _COLOURS[k % len(_COLOURS)],
                       1.6 + step * (len(items) - 1 - k)) for k, item in enumerate(items)]
    return _mark_coincident(prepared)


def _mark_coincident(motions: list[_Motion], share: float = 0.02) -> list[_Motion]:
    """The motions, each one whose joint angles lie within ``share`` of their span of an earlier
    motion's (on a common grid of 200 instants) dashed, its label saying on which: a rim alone
    does not show a curve hidden under another (the paper's case 3 under case 4)."""
    marked: list[_Motion] = []
    for k, m in enumerate(motions):
        for earlier in motions[:k]:
            if earlier.n_joints == m.n_joints and _coincide(earlier, m, share):
                label = m.label if m.label is None else f"{m.label} (dashed: on {earlier.label})"
                m = dataclasses.replace(m, dashes=(0, (3, 2)), label=label)
                break
        marked.append(m)
    return marked


def _coincide(a: _Motion, b: _Motion, share: float) -> bool:
    """Whether the joint angles of ``a`` and ``b`` (rad) differ by less than ``share`` of their
    span over the common time interval."""
    start, end = max(a.t[0], b.t[0]), min(a.t[-1], b.t[-1])
    if end <= start:
        return False
    grid = np.linspace(start, end, 200)
    theta_a = np.column_stack([np.interp(grid, a.t, column) for column in a.theta.T])
    theta_b = np.column_stack([np.interp(grid, b.t, column) for column in b.theta.T])
    span = max(float(np.ptp(np.vstack([theta_a, theta_b]), axis=0).max()), 1e-12)
    return float(np.abs(theta_a - theta_b).max()) < share * span


def _same_joints(motions: list[_Motion]) -> int:
    counts = [m.n_joints for m in motions]
    if len(set(counts)) > 1:
        listing = ", ".join(f"motion {k + 1} has {n}" for k, n in enumerate(counts))
        raise InputError(f"a joint plot needs arms with the same number of joints: {listing}")
    return counts[0]


def _with_desired(motions: list[_Motion]) -> list[_Motion]:
    missing = [k + 1 for k, m in enumerate(motions) if m.desired_tip is None]
    if missing:
        raise InputError(f"tracking_error needs a desired path: motion(s) {missing} have none "
                         f"(their problem has no desired_tip(t))")
    return motions


# ---------------------------------------------------------------------------- figures
def _figure(width: float, height: float) -> Figure:
    figure = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)  # Agg, whatever pyplot's backend is: PNGs, never a window
    return figure


def _root(ax: Axes) -> Figure:
    figure = ax.figure
    while isinstance(figure, SubFigure):  # the Figure that savefig writes, not a panel of it
        figure = figure.figure
    return figure


def _axes_for(ax: AxesArg, width: float, height: float) -> tuple[Figure, Axes, bool]:
    """(figure, axes, whether the figure is ours to lay out)."""
    if ax is None:
        figure = _figure(width, height)
        return figure, figure.add_subplot(), True
    if not isinstance(ax, Axes):
        raise InputError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")
    return _root(ax), ax, False


def _legend(ax: Axes, handles: list, own: bool) -> None:
    """The legend: a row above the panels of a figure of our own (it then hides no curve and no
    limit line), inside ``ax`` where it fits best otherwise."""
    if not handles:
        return
    if own:
        _root(ax).legend(handles=handles, loc="outside upper center", ncols=min(len(handles), 6),
                         fontsize="small", frameon=False)
    else:
        ax.legend(handles=handles, loc="best", fontsize="small", framealpha=0.9)


def _style(ax: Axes) -> None:
    ax.grid(True, color="0.88", linewidth=0.7)
    ax.set_axisbelow(True)
    ax.margins(x=0.0)


def _time_limits(ax: Axes, motions: list[_Motion]) -> None:
    ax.set_xlim(min(m.t[0] for m in motions), max(m.t[-1] for m in motions))


def _zorder(m: _Motion, base: float = 2.0) -> float:
    """A dashed motion (one on an earlier motion's curve) above the others."""
    return base if m.dashes == "-" else base + 0.5


def _title(ax: Axes, text: str, motions: list[_Motion]) -> None:
    """The panel's title, saying "not converged" when a motion did not."""
    failed = [m for m in motions if not m.converged]
    ax.set_title(text if not failed else f"{text} (not converged)")


def _clip_spikes(ax: Axes, motions: list[_Motion], quantity: _Quantity, joints: slice,
                 limits: list[float], share: float = 0.95) -> None:
    """Clip ``ax`` to 1.3 times the ``share`` quantile of |values| in time (on a uniform grid:
    the solver's mesh crowds into the end layers), and at least 1.5 times the largest limit,
    when the peaks reach beyond 1.5 times that: end-layer spikes (case 4's torques, 1.2-1.8 N m
    for 10 ms) would otherwise flatten the rest and the 0.06 N m limit to a line. The clipped
    peak is noted in the panel."""
    quantiles, peak = [], 0.0
    for m in motions:
        values = np.abs(getattr(m, quantity.attribute)[:, joints])
        grid = np.linspace(m.t[0], m.t[-1], 1000)
        uniform = np.column_stack([np.interp(grid, m.t, column) for column in values.T])
        quantiles.append(float(np.quantile(uniform, share)))
        peak = max(peak, float(values.max()))
    bound = max(1.3 * max(quantiles), 1.5 * max(limits, default=0.0))
    if bound <= 0.0 or peak <= 1.5 * bound:
        return
    ax.set_ylim(-bound, bound)
    ax.text(0.5, 0.96, f"clipped: peaks reach ±{peak:.3g} {quantity.unit} at the ends",
            transform=ax.transAxes, ha="center", va="top", fontsize="small", color="0.25",
            gid="clipped", bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8})


def _motion_handles(motions: list[_Motion]) -> list[Line2D]:
    if all(m.label is None for m in motions):
        return []
    return [Line2D([], [], color=m.colour, linewidth=2.0, linestyle=m.dashes, label=m.label)
            for m in motions]


def _limit_handle(values: list[float], unit: str, scale: float = 1.0, signed: bool = True) -> Line2D:
    sign = "±" if signed else ""
    text = (f"limit {sign}{values[0] * scale:.3g} {unit}" if len(values) == 1 else "limits")
    return Line2D([], [], label=text, **_LIMIT_STYLE)


def _draw_limits(ax: Axes, values: list[float], scale: float = 1.0, signed: bool = True) -> None:
    for value in values:
        for y in ((value, -value) if signed else (value,)):
            ax.axhline(y * scale, gid="limit", label="_limit", **_LIMIT_STYLE)


def _finite_limits(motions: list[_Motion], attribute: str, joint: int | None) -> list[float]:
    """The distinct finite limits of the motions' arms for one joint (all joints for None)."""
    values: set[float] = set()
    for m in motions:
        limits = np.atleast_1d(np.asarray(getattr(m.arm, attribute, np.inf), dtype=float))
        chosen = limits if joint is None else limits[joint:joint + 1]
        values.update(float(v) for v in chosen if np.isfinite(v) and v > 0)
    return sorted(values)


# ---------------------------------------------------------------------------- tip path
def tip_path(motions: Motions, labels: Sequence[str] | None = None, ax: Axes | None = None) -> Figure:
    """Rigid (sigma(theta), dashed) and elastic (solid) tip paths in the base XY plane, m (for
    a spatial arm their projection on it).

    Start (o) and goal, the motion's last instant (*), are marked; a motion whose problem has
    ``desired_tip(t) -> (m, 2)`` (a path problem) also shows its desired path (black dotted).
    Equal aspect, so that a deflection looks as large as it is.
    """
    return _tip_path(_prepare(motions, labels), ax)


def _tip_path(motions: list[_Motion], ax: Axes | None, legend: bool = True) -> Figure:
    figure, ax, _ = _axes_for(ax, 6.4, 5.4)
    has_desired = False
    for m in motions:
        if m.desired_tip is not None:
            path = m.desired()
            ax.plot(path[:, 0], path[:, 1], color="black", linestyle=":", linewidth=1.6,
                    gid="desired path", zorder=2)
            has_desired = True
        ax.plot(m.rigid_tip[:, 0], m.rigid_tip[:, 1], color=m.colour, linestyle="--",
                linewidth=0.7 * m.width, alpha=0.8, gid="rigid tip", zorder=3)
        ax.plot(m.elastic_tip[:, 0], m.elastic_tip[:, 1], color=m.colour, linewidth=m.width,
                linestyle=m.dashes, gid="elastic tip", zorder=_zorder(m, 4))
        ax.plot(*m.rigid_tip[0, :2], marker="o", markersize=8, markerfacecolor="white",
                markeredgecolor=m.colour, markeredgewidth=1.8, linestyle="none", gid="start",
                zorder=5)
        ax.plot(*m.rigid_tip[-1, :2], marker="*", markersize=12, color=m.colour,
                markeredgecolor="white", markeredgewidth=0.6, linestyle="none", gid="goal", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    _title(ax, "Tip path", motions)
    ax.grid(True, color="0.88", linewidth=0.7)
    ax.set_axisbelow(True)
    if legend:
        key = motions[0].colour if len(motions) == 1 else _GUIDE
        kinds = {m.is_solution for m in motions}
        end = "goal" if kinds == {True} else "end" if kinds == {False} else "goal / end"
        handles = [*_motion_handles(motions),
                   Line2D([], [], color=key, linewidth=1.8, label="elastic tip"),
                   Line2D([], [], color=key, linewidth=1.2, linestyle="--", label="rigid tip")]
        if has_desired:
            handles.append(Line2D([], [], color="black", linestyle=":", linewidth=1.6,
                                  label="desired path"))
        handles += [Line2D([], [], marker="o", markersize=7, markerfacecolor="white",
                           markeredgecolor=key, markeredgewidth=1.6, linestyle="none", label="start"),
                    Line2D([], [], marker="*", markersize=11, color=key, linestyle="none", label=end)]
        ax.legend(handles=handles, loc="best", fontsize="small", framealpha=0.9)
    return figure


# ---------------------------------------------------------------------------- time plots
def tip_deflection(motions: Motions, labels: Sequence[str] | None = None,
                   ax: Axes | None = None) -> Figure:
    """Tip deflection delta(t) = sum_j phi_j, in mm, against t in s."""
    return _tip_deflection(_prepare(motions, labels), ax)


def _tip_deflection(motions: list[_Motion], ax: Axes | None, legend: bool = True) -> Figure:
    figure, ax, own = _axes_for(ax, 7.5, 3.8)
    ax.axhline(0.0, color="0.6", linewidth=0.8, gid="zero", label="_zero", zorder=1)
    for m in motions:
        ax.plot(m.t, 1e3 * m.delta, color=m.colour, linewidth=m.width, linestyle=m.dashes,
                zorder=_zorder(m), gid="data", label="_data")
        # the links before the last, thinner, each in its own dash pattern
        for f, style in zip(range(m.deflections.shape[1] - 1), _EARLIER_LINKS):
            ax.plot(m.t, 1e3 * m.deflections[:, f], color=m.colour, linewidth=0.6 * m.width,
                    linestyle=style, zorder=_zorder(m), gid="data", label="_earlier_link")
    _style(ax)
    _time_limits(ax, motions)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"tip deflection $\delta$ (mm)")
    if max(m.deflections.shape[1] for m in motions) > 1:
        names = [link.name for link in motions[0].arm.flexible_links]
        ax.text(0.01, 0.98, "solid: " + names[-1] + "".join(
            f", {style}: {name}" for style, name in zip(_EARLIER_LINKS, names[:-1])),
            transform=ax.transAxes, va="top", fontsize="small", gid="links")
    _title(ax, "Tip deflection", motions)
    if legend:
        _legend(ax, _motion_handles(motions), own)
    return figure


def tracking_error(motions: Motions, labels: Sequence[str] | None = None, ax: Axes | None = None,
                   limit: float | None = None) -> Figure:
    """Tracking error |p_elastic(t) - p_d(t)| in mm against t in s, for motions whose problem has
    a desired path ``desired_tip(t) -> (m, 2)`` (m); a bound ``limit`` (m; the reproduction
    passes the paper's 16 mm) is drawn as a line, None (the default) for none. A motion without
    a desired path raises InputError."""
    if limit is not None:
        try:
            value = float(limit)
        except (TypeError, ValueError):
            value = np.nan
        if not (np.isfinite(value) and value > 0.0):
            raise InputError(f"limit must be a positive distance in m (or None), got {limit!r}")
        limit = value
    return _tracking_error(_with_desired(_prepare(motions, labels)), ax, limit)


def _tracking_error(motions: list[_Motion], ax: Axes | None, limit: float | None,
                    legend: bool = True) -> Figure:
    figure, ax, own = _axes_for(ax, 7.5, 3.8)
    for m in motions:
        error = np.linalg.norm(m.elastic_tip - m.desired(), axis=1)
        ax.plot(m.t, 1e3 * error, color=m.colour, linewidth=m.width, linestyle=m.dashes,
                zorder=_zorder(m), gid="data", label="_data")
    handles = _motion_handles(motions)
    if limit is not None:
        _draw_limits(ax, [float(limit)], scale=1e3, signed=False)
        handles.append(_limit_handle([float(limit)], "mm", scale=1e3, signed=False))
    _style(ax)
    _time_limits(ax, motions)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"tracking error $|p - p_d|$ (mm)")
    _title(ax, "Tracking error of the elastic tip", motions)
    if legend:
        _legend(ax, handles, own)
    return figure


@dataclass(frozen=True)
class _Quantity:
    attribute: str
    symbol: str      # mathtext, with {i} for the joint number
    unit: str
    title: str
    limit: str | None  # the arm's attribute holding the limit
    clip: bool = False  # clip end-layer spikes (the torques') to the interior's range


_ANGLES = _Quantity("theta", r"$\theta_{{{i}}}$", "rad", "Joint angles", None)
_SPEEDS = _Quantity("dtheta", r"$\dot\theta_{{{i}}}$", "rad/s", "Joint speeds", "velocity_limit")
_TORQUES = _Quantity("tau", r"$\tau_{{{i}}}$", "N m", "Joint torques", "effort_limit", clip=True)


def joint_angles(motions: Motions, labels: Sequence[str] | None = None, ax: AxesArg = None) -> Figure:
    """Joint angles theta_i(t) in rad against t in s, one panel per joint.

    ``ax``: None for a new figure; a sequence of N Axes (joint i into ``ax[i]``); or one Axes
    for all joints, told apart by line style. The same holds for the other joint plots.
    """
    return _joint_plot(_prepare(motions, labels), ax, _ANGLES)


def joint_speeds(motions: Motions, labels: Sequence[str] | None = None, ax: AxesArg = None) -> Figure:
    """Joint speeds dtheta_i(t) in rad/s against t in s, one panel per joint, with the arm's
    speed limit (``arm.velocity_limit``, from the URDF) at +-limit where finite."""
    return _joint_plot(_prepare(motions, labels), ax, _SPEEDS)


def joint_torques(motions: Motions, labels: Sequence[str] | None = None, ax: AxesArg = None) -> Figure:
    """Joint torques tau_i(t) in N m against t in s, one panel per joint, with the arm's torque
    limit (``arm.effort_limit``, from the URDF) at +-limit where finite."""
    return _joint_plot(_prepare(motions, labels), ax, _TORQUES)


def _joint_axes(ax: AxesArg, n_joints: int,
                quantity: _Quantity) -> tuple[Figure, list[Axes], bool, bool]:
    """(figure, one Axes per joint, whether all joints share one Axes, whether the figure is
    ours to lay out)."""
    if ax is None:
        figure = _figure(7.5, 1.2 + 1.75 * n_joints)
        axes = list(figure.subplots(n_joints, 1, sharex=True, squeeze=False)[:, 0])
        return figure, axes, False, True
    if isinstance(ax, Axes):
        return _root(ax), [ax] * n_joints, n_joints > 1, False
    if isinstance(ax, Sequence) and ax and all(isinstance(a, Axes) for a in ax):
        if len(ax) != n_joints:
            raise InputError(f"{quantity.title.lower()}: got {len(ax)} Axes for {n_joints} joints")
        return _root(ax[0]), list(ax), False, False
    raise InputError(f"ax must be a matplotlib Axes or a sequence of one per joint, got "
                     f"{type(ax).__name__}")


def _joint_plot(motions: list[_Motion], ax: AxesArg, quantity: _Quantity, legend: bool = True) -> Figure:
    n_joints = _same_joints(motions)
    figure, axes, shared, own = _joint_axes(ax, n_joints, quantity)
    for i, axis in enumerate(axes):
        for m in motions:
            style = _JOINT_STYLES[i % len(_JOINT_STYLES)] if shared else m.dashes
            axis.plot(m.t, getattr(m, quantity.attribute)[:, i], color=m.colour, linestyle=style,
                      linewidth=m.width, zorder=_zorder(m), gid="data", label="_data")
        limits = [] if quantity.limit is None else _finite_limits(
            motions, quantity.limit, None if shared else i)
        if quantity.limit is not None and not (shared and i > 0):
            _draw_limits(axis, limits)
        if quantity.clip and not (shared and i < n_joints - 1):
            _clip_spikes(axis, motions, quantity, slice(None) if shared else slice(i, i + 1), limits)
        _style(axis)
        _time_limits(axis, motions)
        if not shared:
            axis.set_ylabel(f"{quantity.symbol.format(i=i + 1)} ({quantity.unit})")
    if shared:
        axes[0].set_ylabel(f"{quantity.symbol.format(i='i')} ({quantity.unit})")
    for axis in axes[:-1]:
        if axis is not axes[-1] and axis.get_shared_x_axes().joined(axis, axes[-1]):
            axis.tick_params(labelbottom=False)  # stacked panels: one time axis, at the bottom
    axes[-1].set_xlabel("t (s)")
    _title(axes[0], quantity.title, motions)
    if legend:
        handles = _motion_handles(motions)
        if shared:
            key = motions[0].colour if len(motions) == 1 else _GUIDE
            handles += [Line2D([], [], color=key, linestyle=_JOINT_STYLES[i % len(_JOINT_STYLES)],
                               linewidth=1.5, label=f"joint {i + 1}") for i in range(n_joints)]
        if quantity.limit is not None:
            values = _finite_limits(motions, quantity.limit, None)
            if values:
                handles.append(_limit_handle(values, quantity.unit))
        _legend(axes[0], handles, own)
    return figure


# ---------------------------------------------------------------------------- overview
def overview(motions: Motions, labels: Sequence[str] | None = None,
             tracking_limit: float | None = None) -> Figure:
    """One figure with all the plots: tip path, tip deflection (mm), tracking error (mm, when a
    motion has a desired path) on top; joint angles (rad), speeds (rad/s) and torques (N m),
    one panel per joint, below. The legend (motions, line kinds) is the tip path's.
    ``tracking_limit`` (m) draws a bound on the tracking error."""
    return _overview(_prepare(motions, labels), tracking_limit)


def _overview(motions: list[_Motion], tracking_limit: float | None = None) -> Figure:
    n_joints = _same_joints(motions)
    tracked = [m for m in motions if m.desired_tip is not None]
    figure = _figure(16.0, 4.8 + 1.45 * n_joints)
    grid = figure.add_gridspec(2, 1, height_ratios=[4.0, 1.45 * n_joints])
    top = grid[0].subgridspec(1, 3, width_ratios=[1.0, 1.3, 1.3])
    _tip_path(motions, figure.add_subplot(top[0]))
    if tracked:
        _tip_deflection(motions, figure.add_subplot(top[1]), legend=False)
        _tracking_error(tracked, figure.add_subplot(top[2]), tracking_limit, legend=False)
    else:
        _tip_deflection(motions, figure.add_subplot(top[1:]), legend=False)
    bottom = grid[1].subgridspec(1, 3)
    for spec, quantity in zip(bottom, (_ANGLES, _SPEEDS, _TORQUES)):
        _joint_plot(motions, _stacked(figure, spec, n_joints), quantity, legend=False)
    return figure


def _stacked(figure: Figure | SubFigure, spec: SubplotSpec, n: int) -> list[Axes]:
    cells = spec.subgridspec(n, 1, hspace=0.0)
    first = figure.add_subplot(cells[0])
    return [first, *(figure.add_subplot(cells[i], sharex=first) for i in range(1, n))]


# ---------------------------------------------------------------------------- files
def _head(figure: Figure, title: str) -> None:
    """Put ``title`` before the panel's own title in a figure with one titled panel (its
    legend sits above, where a figure title would collide with it), above the panels in one
    with several (the overview, whose legend is inside a panel)."""
    titled = [ax for ax in figure.axes if ax.get_title()]
    if len(titled) == 1:
        own = titled[0].get_title()
        titled[0].set_title(f"{title}: {own[:1].lower()}{own[1:]}")
    else:
        figure.suptitle(title)


FIGURES = ("tip_path", "tip_deflection", "tracking_error", "joint_angles", "joint_speeds",
           "joint_torques", "overview")


def save_figures(motions: Motions, folder: str | Path, labels: Sequence[str] | None = None,
                 prefix: str = "", tracking_limit: float | None = None,
                 title: str | None = None) -> list[Path]:
    """Write every figure of ``motions`` as ``folder/<prefix><name>.png`` (dpi 120) and return
    the paths, in the order of :data:`FIGURES` (``tracking_error`` only when some motion has a
    desired path, and then for those motions, with the bound ``tracking_limit`` (m) drawn where
    given). ``title`` (e.g. the case and its weights) heads every figure. ``folder`` is created
    if missing. All figures are built before the first is written, so bad input writes
    nothing."""
    if not isinstance(prefix, str):
        raise InputError(f"prefix must be a string, got {type(prefix).__name__}")
    if title is not None and not isinstance(title, str):
        raise InputError(f"title must be a string, got {type(title).__name__}")
    prepared = _prepare(motions, labels)
    tracked = [m for m in prepared if m.desired_tip is not None]
    figures: dict[str, Figure] = {
        "tip_path": _tip_path(prepared, None),
        "tip_deflection": _tip_deflection(prepared, None),
    }
    if tracked:
        figures["tracking_error"] = _tracking_error(tracked, None, tracking_limit)
    figures["joint_angles"] = _joint_plot(prepared, None, _ANGLES)
    figures["joint_speeds"] = _joint_plot(prepared, None, _SPEEDS)
    figures["joint_torques"] = _joint_plot(prepared, None, _TORQUES)
    figures["overview"] = _overview(prepared, tracking_limit)
    if title:
        for figure in figures.values():
            _head(figure, title)
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder {folder}: {exc}") from None
    paths = []
    for name, figure in figures.items():
        path = folder / f"{prefix}{name}.png"
        try:
            with atomic_path(path) as partial:  # a failed write leaves no half image
                figure.savefig(partial, dpi=DPI)
        except OSError as exc:
            raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
        paths.append(path)
    return paths
