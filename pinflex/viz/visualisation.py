"""Replays of a motion as one self-contained HTML page: meshcat's viewer with the scene inlined.

:func:`export_html` draws the arm of a :class:`pinflex.Solution` or :class:`pinflex.Simulation` in
meshcat's three.js viewer and animates it: the rigid links (boxes from joint to joint), the hubs
(cylinders on the joint axes), the flexible link drawn deformed, w(x, t) = sum_j psi_j(x) phi_j(t)
along frame N's y axis, as a chain of short boxes (one per chord of the deformed centreline), the
payload (a sphere at the elastic tip), the elastic tip's trace and, when there is one, the desired
tip path. Every length is in metres in the base frame of the arm (the viewer's world frame).

The page is built offline, with no meshcat server: the scene and the animation are meshcat's own
command objects (``meshcat.commands``), lowered and packed with msgpack exactly as meshcat-python
sends them over its websocket, then base64-encoded into the page, whose script hands each one to
the viewer's ``handle_command_bytearray`` in order, as a websocket message would. The viewer's
JavaScript bundle, shipped inside the installed ``meshcat`` package, is inlined too, so opening the
file needs neither a server nor the network.

A spatial arm (``arm.is_planar`` False) is drawn by :class:`pinflex.viz.spatial_replay.SpatialScene`
instead: its URDF's own meshes, its flexible links as tubes along their deformed 3-D centrelines
and a camera fitting the motion's 3-D hull; its commands are gzipped in the page, which the
browser inflates (DecompressionStream). A planar arm's page is as it was.
"""

from __future__ import annotations

import base64
import functools
import html
import json
import math
import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from numbers import Integral, Real
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicHermiteSpline
from scipy.spatial.transform import Rotation

from ..errors import InputError, PinflexError
from ..io.atomic import write_text
from ..model.arm import FlexibleArm

__all__ = ["export_html"]

MIN_SEGMENTS = 20
MAX_SEGMENTS = 1000
MAX_FRAMES = 100_000          # 55 minutes at 30 fps: beyond that the page is too big to open

# Sizes of the drawn parts, as fractions of the arm's reach (the sum of its link lengths), so
# that any arm is drawn in proportion; they are for the eye, not the arm's true sections.
_LINK_IN_PLANE, _LINK_OUT_OF_PLANE = 0.022, 0.012
_BEAM_IN_PLANE, _BEAM_OUT_OF_PLANE = 0.012, 0.02
_HUB_RADIUS, _HUB_HEIGHT = 0.03, 0.035
_PAYLOAD_RADIUS, _MARKER_RADIUS = 0.024, 0.014
_LINE_LIFT = 0.002            # lines sit this far above the arm's plane, clear of the viewer's grid
_VIEW_ANGLE = math.radians(75.0 / 2.0)   # half the vertical field of view of meshcat's camera

_COLOURS = {"link": 0xB8C2D1, "hub": 0x2B2D36, "beam": 0xE8772E, "payload": 0xC0392B,
            "trace": 0xFFD23F, "true_trace": 0xFFFFFF, "desired": 0x2ECC71}


def _meshcat():
    """The meshcat package, imported on first use: it loads zmq, tornado and IPython, which
    ``import pinflex`` need not pay for, and its server module warns about a pyzmq API that
    this offline use never touches."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"meshcat\.")
        import meshcat
        import meshcat.animation
        import meshcat.commands
        import meshcat.geometry
        import meshcat.path
    return meshcat


def export_html(motion: object, path: str | os.PathLike, *, magnification: float = 1.0,
                fps: float = 30.0, segments: int = 24,
                desired_path: np.ndarray | None = None, light: bool = False) -> Path:
    """Write an animated replay of ``motion`` to the HTML file ``path`` and return its path.

    Parameters
    ----------
    motion
        A :class:`pinflex.Solution` (``.problem.arm``, ``.t``, ``.x``) or a :class:`pinflex.Simulation`
        (``.arm``, ``.t``, ``.q``, ``.dq``); any object with ``t`` (n_t,) s, strictly increasing,
        and either ``x`` (n_t, 2n) states [theta, phi, dtheta, dphi] or ``q`` (n_t, n) (with an
        optional ``dq``), plus ``arm`` or ``problem.arm``. If ``motion.problem`` has a method
        ``desired_tip(t)`` giving the desired tip positions (m, 2) in metres at m times (s),
        its path is drawn and a marker follows it in time.
    path
        The HTML file to write (its folder is created); an existing file is replaced.
    magnification
        Factor > 0 on the beam's deflection w(x, t) in the drawing, and on the drawn tip's trace
        (the true elastic tip's trace is drawn as well when it is not 1). The page's title and
        its label state it.
    fps
        Keyframes per second of motion time; the animation plays in real time, so the clip lasts
        t[-1] - t[0] seconds. There are floor(duration * fps) + 1 keyframes, k / fps after t[0],
        plus one at the end when duration * fps is not whole. Between the motion's samples the
        state is interpolated (cubic Hermite when velocities are given, else linear). Vibration
        above fps / 2 Hz is not resolved: raise fps to see it.
    segments
        Number of boxes (>= 20) that draw the deformed flexible link, each along one chord of
        its centreline between x = L k / segments and L (k + 1) / segments.
    desired_path
        (k, Z) tip positions (m) in the base frame (Z = ``arm.task_dimension``: the XY plane of
        a planar arm, 3-D for a spatial one), drawn as a line; it takes the place of the path
        of ``problem.desired_tip``.
    light
        For a spatial arm (``arm.is_planar`` False), whose page draws its URDF's meshes
        (:mod:`pinflex.viz.spatial_replay`): the collision meshes instead of the visual ones,
        a page of about 1.1 MB instead of 3.5 MB (the UR5) or 6.1 MB (the Panda). No effect on
        a planar arm, drawn with boxes and cylinders.

    Raises :class:`pinflex.InputError` for a motion it cannot read, bad options or a path it
    cannot write. The file holds meshcat's viewer (from the installed ``meshcat`` package) and
    the scene; it fetches nothing when opened.
    """
    options = _options(magnification, fps, segments, light)
    read = _read_motion(motion)
    line = (None if desired_path is None
            else _desired_path(desired_path, read.arm.task_dimension))
    target = _output_path(path)
    if read.arm.is_planar:
        scene = _Scene(read, options, line)
    else:
        from .spatial_replay import SpatialScene

        scene = SpatialScene(read, options, line)
    page = _page(scene)
    _write(target, page)
    return target


def _options(magnification: object, fps: object, segments: object, light: object) -> _Options:
    """export_html's drawing options, checked."""
    magnification = _positive(magnification, "magnification")
    if magnification > MAX_MAGNIFICATION:
        raise InputError(f"magnification must be at most {MAX_MAGNIFICATION:g} (a micrometre "
                         f"drawn as a metre), got {magnification:g}")
    if not isinstance(light, bool):
        raise InputError(f"light must be True or False, got {light!r}")
    return _Options(magnification=magnification, fps=_positive(fps, "fps"),
                    segments=_segment_count(segments), light=light)


# ---------------------------------------------------------------------------------------------
# Reading and checking the input
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Options:
    magnification: float
    fps: float
    segments: int
    light: bool = False          # a spatial arm's collision meshes instead of its visual ones


@dataclass(frozen=True)
class _Motion:
    """What is drawn: the arm, samples t (n_t,) s, q (n_t, n), dq (n_t, n) or None."""

    arm: FlexibleArm
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray | None
    desired_tip: Callable[[np.ndarray], np.ndarray] | None
    converged: bool = True      # False for a failed solve: the page's title says so


#: Beyond this the drawn deflection leaves the page's float32 geometry.
MAX_MAGNIFICATION = 1e6


def _positive(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) \
            or value <= 0.0:
        raise InputError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def _segment_count(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) \
            or not MIN_SEGMENTS <= value <= MAX_SEGMENTS:
        raise InputError(f"segments must be an integer from {MIN_SEGMENTS} to {MAX_SEGMENTS} "
                         f"(boxes along the flexible link), got {value!r}")
    return int(value)


def _real_array(value: object, name: str) -> np.ndarray:
    try:
        array = np.asarray(value)
        if array.dtype.kind in "biuf":
            return array.astype(float)
    except (TypeError, ValueError):
        pass
    raise InputError(f"{name} must be an array of real numbers, got {type(value).__name__}")


def _require_finite(array: np.ndarray, name: str) -> None:
    bad = ~np.isfinite(array)
    if bad.any():
        first = np.argwhere(bad)[0]
        raise InputError(f"{name} contains non-finite values (first at index {tuple(first.tolist())})")


def _read_motion(motion: object) -> _Motion:
    problem = getattr(motion, "problem", None)
    arm = getattr(motion, "arm", None)
    if arm is None:
        arm = getattr(problem, "arm", None)
    if not isinstance(arm, FlexibleArm) or not hasattr(motion, "t") \
            or not (hasattr(motion, "x") or hasattr(motion, "q")):
        raise InputError(
            "motion must be a pinflex.Solution or pinflex.Simulation: an object with t, x (or q) "
            f"and arm (or problem.arm, a pinflex.FlexibleArm), got {type(motion).__name__}")
    t = _real_array(motion.t, "motion.t")
    if t.ndim != 1 or len(t) < 2:
        raise InputError(f"motion.t must hold at least 2 sample times, got shape {t.shape}")
    _require_finite(t, "motion.t")
    if not np.all(np.diff(t) > 0.0):
        k = int(np.argmin(np.diff(t) > 0.0))
        raise InputError(f"motion.t must be strictly increasing, but t[{k + 1}] = {t[k + 1]!r} "
                         f"follows t[{k}] = {t[k]!r}")
    n_t, nq = len(t), arm.nq
    x = getattr(motion, "x", None)
    if x is not None:
        x = _real_array(x, "motion.x")
        if x.shape != (n_t, arm.nx):
            raise InputError(f"motion.x must have shape (n_t, 2n) = ({n_t}, {arm.nx}) for this arm "
                             f"({arm.n_joints} joints, {arm.n_modes} modes), got {x.shape}")
        _require_finite(x, "motion.x")
        q, dq = x[:, :nq], x[:, nq:]
    else:
        q = _real_array(motion.q, "motion.q")
        if q.shape != (n_t, nq):
            raise InputError(f"motion.q must have shape (n_t, n) = ({n_t}, {nq}) for this arm, "
                             f"got {q.shape}")
        _require_finite(q, "motion.q")
        dq = getattr(motion, "dq", None)
        if dq is not None:
            dq = _real_array(dq, "motion.dq")
            if dq.shape != q.shape:
                raise InputError(f"motion.dq must have the shape of motion.q, {q.shape}, got "
                                 f"{dq.shape}")
            _require_finite(dq, "motion.dq")
    desired = getattr(problem, "desired_tip", None)
    return _Motion(arm, t, q, dq, desired if callable(desired) else None,
                   getattr(motion, "converged", True) is not False)


def _desired_path(value: object, dimension: int = 2) -> np.ndarray:
    line = _real_array(value, "desired_path")
    if line.ndim != 2 or line.shape[1] != dimension or len(line) < 2:
        raise InputError(f"desired_path must have shape (k, {dimension}), k >= 2 tip positions "
                         f"(m), got shape {line.shape}")
    _require_finite(line, "desired_path")
    return line


def _output_path(path: object) -> Path:
    if not isinstance(path, str | os.PathLike) or not os.fspath(path):
        raise InputError(f"path must be a file path, got {path!r}")
    target = Path(path)
    if target.is_dir():
        raise InputError(f"path {target} is a folder: give the HTML file's name")
    return target


def _write(target: Path, page: str) -> None:
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder {target.parent} for {target.name}: "
                         f"{exc.strerror or exc}") from None
    # Written beside the target and renamed, so that a failed write leaves no half page (and
    # the partial's own removal, which fails too on a read-only place, hides nothing).
    try:
        write_text(target, page)
    except OSError as exc:
        raise InputError(f"cannot write {target}: {exc.strerror or exc}") from None


# ---------------------------------------------------------------------------------------------
# Geometry of the drawing, frame by frame
# ---------------------------------------------------------------------------------------------


def _frame_keys(duration: float, fps: float) -> np.ndarray:
    """Keyframe times in frames (k = 0, 1, ..., plus duration * fps when that is not whole)."""
    whole = math.floor(duration * fps + 1e-9)
    if whole + 1 > MAX_FRAMES:
        raise InputError(f"{duration:g} s at {fps:g} fps makes {whole + 1} frames, more than "
                         f"{MAX_FRAMES}: lower fps")
    keys = np.arange(whole + 1, dtype=float)
    if duration * fps - whole > 1e-6:
        keys = np.append(keys, duration * fps)
    return keys


def _states_at(motion: _Motion, times: np.ndarray) -> np.ndarray:
    """q at ``times`` (m,) s -> (m, n); exact at the motion's own samples."""
    if motion.dq is not None:
        return CubicHermiteSpline(motion.t, motion.q, motion.dq, axis=0)(times)
    return np.stack([np.interp(times, motion.t, column) for column in motion.q.T], axis=1)


def _placements(arm: FlexibleArm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World placements (4x4) at configurations q (m, n) of the joint frames (m, N, 4, 4) and
    of each flexible link's frame (m, F, 4, 4): every joint rides the deformed links before it."""
    model, data = arm.model, arm.create_data().pin
    joints = np.empty((len(q), arm.n_joints, 4, 4))
    links = np.empty((len(q), len(arm.flexible_links), 4, 4))
    for k, configuration in enumerate(q @ arm.coordinate_map.T):
        pin.forwardKinematics(model, data, configuration)
        for j, joint in enumerate(arm.pin_joints):
            joints[k, j] = data.oMi[joint].homogeneous
        for f, link in enumerate(arm.flexible_links):
            links[k, f] = pin.updateFramePlacement(model, data, link.frame).homogeneous
    return joints, links


def _drawn(arm: FlexibleArm, q: np.ndarray, magnification: float) -> np.ndarray:
    """q with the modal coordinates magnified: the configuration drawn."""
    drawn = np.array(q, dtype=float)
    drawn[:, arm.n_joints:] *= magnification
    return drawn


def _last_length(arm: FlexibleArm) -> float:
    """The last link's length (m): its beam's, or its joint to the tip."""
    last = arm.flexible_links[-1]
    if last.joint == arm.n_joints - 1:
        return last.beam.length
    return float(np.linalg.norm(arm.model.frames[arm.tip_frame].placement.translation))


def _link_lengths(arm: FlexibleArm) -> list[float]:
    """Joint i to joint i + 1 (m), i = 1..N-1: a flexible link's beam length, else the offset
    of the next joint in the URDF."""
    beams = {link.joint: link.beam.length for link in arm.flexible_links}
    return [beams.get(i, float(np.linalg.norm(arm.model.jointPlacements[joint].translation)))
            for i, joint in enumerate(arm.pin_joints[1:])]


def _quaternions(rotations: np.ndarray) -> np.ndarray:
    """three.js quaternions [x, y, z, w] of rotations (m, 3, 3), signs kept continuous in m."""
    quat = Rotation.from_matrix(rotations).as_quat()
    # q and -q are one rotation: keep neighbours in one hemisphere so the viewer's slerp between
    # keyframes takes the short way for certain.
    flips = np.concatenate([[1.0], np.sign(np.sum(quat[1:] * quat[:-1], axis=1) + 1e-300)])
    return quat * np.cumprod(flips)[:, None]


def _turned_about_z(quat: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """quat (m, 4) composed with a turn by ``angle`` (m, S) about the local z axis -> (m, S, 4)."""
    c, s = np.cos(0.5 * angle), np.sin(0.5 * angle)
    x, y, z, w = (quat[:, i, None] for i in range(4))
    return np.stack([c * x + s * y, c * y - s * x, c * z + s * w, c * w - s * z], axis=-1)


def _link_names(arm: FlexibleArm) -> list[str]:
    """The name of each joint's child link (its first body frame), by joint."""
    names = []
    for j in range(1, arm.n_joints + 1):
        bodies = [f.name for f in arm.model.frames
                  if f.parentJoint == arm.pin_joints[j - 1] and f.type == pin.FrameType.BODY]
        names.append(bodies[0] if bodies else arm.joint_names[j - 1])
    for link in arm.flexible_links:
        names[link.joint] = link.name
    return [_path_element(name) for name in names]


def _path_element(name: str) -> str:
    # meshcat splits paths at "/": a name must be one element.
    return name.replace("/", "_") or "_"


def _box_in_joint_frame(offset: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Placement (4x4) in joint i's frame of a box from its origin to ``offset`` (the next joint):
    x along the link, z as near the joint axis ``axis`` as that allows."""
    length = np.linalg.norm(offset)
    along = offset / length
    normal = axis - (axis @ along) * along
    if np.linalg.norm(normal) < 1e-9:            # a link along the joint axis: any normal will do
        normal = np.eye(3)[np.argmin(np.abs(along))]
        normal -= (normal @ along) * along
    normal /= np.linalg.norm(normal)
    placement = np.eye(4)
    placement[:3, :3] = np.column_stack([along, np.cross(normal, along), normal])
    placement[:3, 3] = 0.5 * offset
    return placement


def _translated(matrix: np.ndarray, position: np.ndarray) -> np.ndarray:
    """A copy of the 4x4 ``matrix`` moved to ``position`` (3,)."""
    moved = matrix.copy()
    moved[:3, 3] = position
    return moved


@dataclass
class _Track:
    """An animated node: its path, its frame-0 transform (4x4) and its keyframe values."""

    path: str
    matrix: np.ndarray
    position: np.ndarray                      # (m, 3)
    quaternion: np.ndarray | None = None      # (m, 4)
    scale: np.ndarray | None = None           # (m, 3)


class _Scene:
    """The drawing of one motion: meshcat objects by path, and the tracks of the moving ones.

    Every pose is computed here, in the base frame (m), at the keyframe times; the page only
    replays them.
    """

    def __init__(self, motion: _Motion, options: _Options, desired_path: np.ndarray | None):
        self._start(motion, options)
        arm = motion.arm
        self.joints, self.link_frames = _placements(
            arm, _drawn(arm, self.q, options.magnification))
        self.link_lengths = _link_lengths(arm)
        self.reach = sum(self.link_lengths) + _last_length(arm)
        self.link_names = _link_names(arm)

        self._rigid_links()
        self._hubs()
        self.segment_paths: list[str] = []
        beam_points = self._flexible_links()
        tip = beam_points[:, -1]
        self.plane_z = float(np.mean(tip[:, 2]))
        self._payload(tip)
        self._traces()
        desired = self._desired(desired_path)
        self.desired_drawn = desired is not None

        # What the camera must see: every joint, the whole drawn beam, the desired path.
        drawn_tip = arm.elastic_tip_batch(_drawn(arm, self.q, options.magnification))[0]
        extent = [self.joints[:, :, :2, 3].reshape(-1, 2), beam_points[..., :2].reshape(-1, 2),
                  drawn_tip]
        if desired is not None:
            extent.append(desired)
        points = np.concatenate(extent)
        low, high = points.min(axis=0), points.max(axis=0)
        self.centre = np.array([*(0.5 * (low + high)), self.plane_z])
        self.half_size = max(0.5 * float(np.max(high - low)), 0.1 * self.reach) * 1.15
        # The box the page fits to its window, per axis (x, y of the base), m: the joints' and
        # the beam's reach over the motion, widened by the drawn hubs and payload; and how far
        # the hubs' tops stand above the plane, nearer the camera and so drawn larger.
        drawn = max(_HUB_RADIUS, _PAYLOAD_RADIUS) * self.reach
        self.half_extent = (np.maximum(0.5 * (high - low), 0.05 * self.reach) + drawn) * 1.04
        self.lift = 0.5 * _HUB_HEIGHT * self.reach

    # ------------------------------------------------------------------ the parts
    def _rigid_links(self) -> None:
        """The rigid links: a box from joint i to joint i+1 (the last link, if rigid, to the
        tip), fixed in joint i's frame."""
        arm, reach = self.motion.arm, self.reach
        flexible = {link.joint for link in arm.flexible_links}
        offsets = [np.array(arm.model.jointPlacements[joint].translation)
                   for joint in arm.pin_joints[1:]]
        offsets.append(np.array(arm.model.frames[arm.tip_frame].placement.translation))
        for j, offset in enumerate(offsets, start=1):
            length = float(np.linalg.norm(offset))
            if length < 1e-9 or j - 1 in flexible:
                continue                          # coincident joints, or a beam: drawn apart
            axis = self.joints[0, j - 1, :3, :3].T @ np.array([0.0, 0.0, 1.0])
            world = self.joints[:, j - 1] @ _box_in_joint_frame(offset, axis)
            path = f"{self.root}/links/{self.link_names[j - 1]}"
            self._mesh(path, self.g.Box([length, _LINK_IN_PLANE * reach, _LINK_OUT_OF_PLANE * reach]),
                       "link")
            self.tracks.append(_Track(path, world[0], world[:, :3, 3],
                                      _quaternions(world[:, :3, :3])))

    def _hubs(self) -> None:
        """A cylinder (three.js: axis y) turned onto the base z axis at every joint."""
        upright = np.eye(4)
        upright[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
        for j, joint_name in enumerate(self.motion.arm.joint_names):
            path = f"{self.root}/hubs/{_path_element(joint_name)}"
            self._mesh(path, self.g.Cylinder(_HUB_HEIGHT * self.reach, _HUB_RADIUS * self.reach),
                       "hub")
            position = self.joints[:, j, :3, 3].copy()
            self.tracks.append(_Track(path, _translated(upright, position[0]), position))

    def _flexible_links(self) -> np.ndarray:
        """Every flexible link drawn deformed (:meth:`_beam`); returns their centrelines'
        points (m, F (S + 1), 3) in the base frame, the last link's tip last."""
        arm = self.motion.arm
        return np.concatenate([self._beam(f, link) for f, link in enumerate(arm.flexible_links)],
                              axis=1)

    def _beam(self, f: int, link) -> np.ndarray:
        """Flexible link f as boxes along the chords of its deformed centreline (x_s, m w(x_s, t))
        in its frame, x_s = L s / S. Returns the centreline's points (m, S + 1, 3) in the base."""
        options, nj = self.options, self.motion.arm.n_joints
        beam, n_seg = link.beam, options.segments
        x = np.linspace(0.0, beam.length, n_seg + 1)
        dx = beam.length / n_seg
        phi = self.q[:, nj:][:, link.modes]
        w = options.magnification * beam.deflection(x, phi.T).T               # (m, S + 1)
        frame = self.link_frames[:, f]
        rotation, origin = frame[:, :3, :3], frame[:, :3, 3]
        local = np.stack([np.broadcast_to(x, w.shape), w, np.zeros_like(w)], axis=-1)
        points = origin[:, None, :] + np.einsum("mij,msj->msi", rotation, local)
        rise = np.diff(w, axis=1)                                            # (m, S)
        # A box of length dx, stretched along its own x to the chord's length (the chord is
        # longer than dx where the beam bends), centred on the chord and turned along it.
        stretch = np.hypot(dx, rise) / dx
        centre = 0.5 * (points[:, :-1] + points[:, 1:])
        quat = _turned_about_z(_quaternions(rotation), np.arctan2(rise, dx))
        box = self.g.Box([dx, _BEAM_IN_PLANE * self.reach, _BEAM_OUT_OF_PLANE * self.reach])
        for s in range(n_seg):
            path = f"{self.root}/links/{self.link_names[link.joint]}/segment_{s:03d}"
            self.segment_paths.append(path)
            self._mesh(path, box, "beam")
            scale = np.ones((len(w), 3))
            scale[:, 0] = stretch[:, s]
            matrix = _translated(np.eye(4), centre[0, s])
            matrix[:3, :3] = Rotation.from_quat(quat[0, s]).as_matrix() * scale[0]
            self.tracks.append(_Track(path, matrix, centre[:, s], quat[:, s], scale))
        return points

    def _payload(self, tip: np.ndarray) -> None:
        """A sphere at the drawn (magnified) tip, tip (m, 3), if the arm carries a payload."""
        arm = self.motion.arm
        last = arm.flexible_links[-1]
        if last.joint == arm.n_joints - 1 and last.beam.tip_mass > 0.0:
            path = f"{self.root}/payload"
            self._mesh(path, self.g.Sphere(_PAYLOAD_RADIUS * self.reach), "payload")
            self.tracks.append(_Track(path, _translated(np.eye(4), tip[0]), tip))

    def _traces(self) -> None:
        """Lines through the tip at the motion's own samples (exact, not interpolated): the
        elastic tip p_e(q) and, if magnified, the drawn tip p_e(theta, m phi)."""
        arm, magnification = self.motion.arm, self.options.magnification
        lift = np.array([0.0, 0.0, _LINE_LIFT * self.reach])
        traces = [("elastic_tip_trace", 1.0, "trace" if magnification == 1.0 else "true_trace")]
        if magnification != 1.0:
            traces.append(("magnified_tip_trace", magnification, "trace"))
        for name, factor, colour in traces:
            tip = arm.elastic_tip_batch(_drawn(arm, self.motion.q, factor))[0]
            points = np.column_stack([tip, np.full(len(tip), self.plane_z)]) + lift
            self._line(f"{self.root}/{name}", points, colour)

    def _desired(self, desired_path: np.ndarray | None) -> np.ndarray | None:
        """The desired path (k, 2) as a line, and a marker that follows ``problem.desired_tip``
        in time when the problem has one. Returns the path drawn, or None."""
        desired, lift = desired_path, _LINE_LIFT * self.reach
        if self.motion.desired_tip is not None:
            t0, t1 = self.motion.t[0], self.motion.t[-1]
            along = self._desired_tip(np.linspace(t0, t1, max(len(self.times), 301)))
            marker = np.column_stack([self._desired_tip(self.times),
                                      np.full(len(self.times), self.plane_z + lift)])
            path = f"{self.root}/desired_tip"
            self._mesh(path, self.g.Sphere(_MARKER_RADIUS * self.reach), "desired")
            self.tracks.append(_Track(path, _translated(np.eye(4), marker[0]), marker))
            if desired is None:
                desired = along
        if desired is not None:
            self._line(f"{self.root}/desired_path",
                       np.column_stack([desired, np.full(len(desired), self.plane_z + lift)]),
                       "desired")
        return desired

    def _mesh(self, path: str, geometry: object, colour: str) -> None:
        material = self.g.MeshLambertMaterial(color=_COLOURS[colour])
        self.objects.append((path, self.g.Mesh(geometry, material)))

    def _line(self, path: str, points: np.ndarray, colour: str) -> None:
        """A polyline through points (k, 3) m (float32 in the page, as meshcat packs vertices)."""
        obj = self.g.Line(self.g.PointsGeometry(points.T.astype(np.float32)),
                          self.g.LineBasicMaterial(color=_COLOURS[colour], linewidth=2.0))
        self.objects.append((path, obj))

    def _desired_tip(self, times: np.ndarray) -> np.ndarray:
        try:
            value = self.motion.desired_tip(times)
        except PinflexError:
            raise
        except Exception as exc:
            raise InputError(f"motion.problem.desired_tip(t) failed: {exc}") from None
        value = _real_array(value, "motion.problem.desired_tip(t)")
        z = self.motion.arm.task_dimension
        if value.shape != (len(times), z):
            raise InputError(f"motion.problem.desired_tip(t) must return shape (m, {z}) = "
                             f"({len(times)}, {z}) for m times, got {value.shape}")
        _require_finite(value, "motion.problem.desired_tip(t)")
        return value

    # ------------------------------------------------------------------ meshcat commands
    def commands(self) -> list[bytes]:
        """The scene as packed meshcat commands, in the order the viewer must apply them."""
        import umsgpack

        meshcat = _meshcat()
        anim, cmd, MeshcatPath = meshcat.animation, meshcat.commands, meshcat.path.Path

        def at(path: str) -> MeshcatPath:
            return MeshcatPath(tuple(path.strip("/").split("/")))

        lowered = []
        for path, obj in self.objects:
            if isinstance(obj, dict):        # lowered already (a mesh file object: spatial_replay)
                lowered.append({"type": "set_object", "object": obj, "path": at(path).lower()})
            else:
                lowered.append(cmd.SetObject(obj, path=at(path)).lower())
        for track in self.tracks:
            lowered.append(cmd.SetTransform(track.matrix, at(track.path)).lower())
        # The camera looks down on the arm's plane from above the middle of the motion, tilted a
        # hair off the vertical so that the orbit controls keep an azimuth (screen up is then +y
        # of the base). With the "/Cameras/default" node left at the origin, the camera's own
        # coordinates are three.js world ones (y up), which the page's script also uses to aim
        # the orbit controls at the same point (this meshcat has no command for the target).
        lowered.append(cmd.SetProperty("position", self.camera()["position"],
                                       at("/Cameras/default/rotated/<object>")).lower())

        animation = anim.Animation(default_framerate=self.options.fps)
        frames = self.keys.tolist()
        for track in self.tracks:
            tracks = {"position": anim.AnimationTrack("position", "vector3", frames,
                                                      track.position.tolist())}
            if track.quaternion is not None:
                tracks["quaternion"] = anim.AnimationTrack("quaternion", "quaternion", frames,
                                                           track.quaternion.tolist())
            if track.scale is not None:
                tracks["scale"] = anim.AnimationTrack("scale", "vector3", frames,
                                                      track.scale.tolist())
            animation.clips[at(track.path)] = anim.AnimationClip(tracks, fps=self.options.fps)
        lowered.append(cmd.SetAnimation(animation, play=True, repetitions=1).lower())
        return [umsgpack.packb(command) for command in lowered]

    #: the page's script that frames the scene in the window (:data:`_BOOT`)
    boot = None

    @staticmethod
    def packed(commands: list[bytes]) -> str:
        """The page's commands block: a JSON list of the packed commands, each base64."""
        return json.dumps([base64.b64encode(c).decode("ascii") for c in commands])

    def legend(self) -> str:
        """The label's key to the colours."""
        return ("links grey, flexible link orange, payload red; tip trace yellow"
                + ("" if self.options.magnification == 1.0
                   else " (magnified), true elastic tip white")
                + ("; desired path green" if self.desired_drawn else ""))

    def camera(self) -> dict[str, list[float]]:
        """The camera's position and the point it looks at, in three.js world coordinates (m):
        base (x, y, z) is three.js (x, z, -y), as meshcat's scene is turned to make z up."""
        distance = self.half_size / math.tan(_VIEW_ANGLE)
        x, y, z = self.centre.tolist()
        return {"target": [x, z, -y], "position": [x, z + distance, -y + 1e-3 * distance]}

    def _start(self, motion: _Motion, options: _Options) -> None:
        """What every scene begins with: the keyframe times, the states there (m, n), the
        page's root path and no objects or tracks yet."""
        self.motion, self.options = motion, options
        self.g = _meshcat().geometry
        t0, t1 = float(motion.t[0]), float(motion.t[-1])
        self.duration = t1 - t0
        self.keys = _frame_keys(self.duration, options.fps)
        self.times = np.minimum(t0 + self.keys / options.fps, t1)
        self.q = _states_at(motion, self.times)                          # (m, n) at the frames
        self.name = _path_element(motion.arm.model.name or "arm")
        self.root = f"/meshcat/{self.name}"
        self.objects: list[tuple[str, object]] = []
        self.tracks: list[_Track] = []

    def manifest(self) -> dict:
        """A plain summary of the scene, written into the page for readers and tests."""
        return {**self._summary(),
                "frame": {"centre": self.centre.tolist(),
                          "half_extent": self.half_extent.tolist(), "lift": self.lift}}

    def _summary(self) -> dict:
        """The manifest's keys that every scene has."""
        return {
            "generator": "pinflex.export_html",
            "arm": self.name,
            "duration_s": self.duration,
            "t0_s": float(self.motion.t[0]),
            "fps": self.options.fps,
            "frames": len(self.keys),
            "magnification": self.options.magnification,
            "segments": self.options.segments,
            "objects": [path for path, _ in self.objects],
            "animated": [track.path for track in self.tracks],
            "beam_segments": self.segment_paths,
            "desired_path": self.desired_drawn,
            "camera": self.camera(),
            "converged": self.motion.converged,
        }


# ---------------------------------------------------------------------------------------------
# The page
# ---------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def _viewer_bundle() -> tuple[str, str, str]:
    """meshcat's viewer script, its licence notes and the package's version, from the install."""
    from importlib.metadata import PackageNotFoundError, version

    meshcat = _meshcat()
    folder = Path(meshcat.__file__).resolve().parent / "viewer" / "dist"
    bundle = folder / "main.min.js"
    if not bundle.is_file():
        raise PinflexError(f"the meshcat package has no viewer bundle at {bundle}")
    script = bundle.read_text(encoding="utf-8")
    notice = folder / "main.min.js.LICENSE.txt"
    licences = notice.read_text(encoding="utf-8") if notice.is_file() else ""
    # Both go inside <script> elements, which only "</script" can end early.
    if "</script" in script.lower() or "</script" in licences.lower():
        raise PinflexError(f"{bundle} cannot be inlined in a page: it contains '</script'")
    try:
        release = version("meshcat")
    except PackageNotFoundError:
        release = "unknown"
    return script, licences, release


_BOOT = """
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {
  // Each command is what meshcat's server would send as one websocket message.
  var commands = JSON.parse(document.getElementById("pinflex-commands").textContent);
  commands.forEach(function (encoded) {
    var text = atob(encoded), bytes = new Uint8Array(text.length);
    for (var i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
  });
  var camera = JSON.parse(document.getElementById("pinflex-scene").textContent).camera;
  viewer.controls.target.fromArray(camera.target);
  viewer.controls.update();
  viewer.gui.open();   // show meshcat's controls, the animation's play / pause / time among them
  pinflexFrame();
  window.addEventListener("resize", pinflexFrame);
})();

// Frame the motion's box (the arm over the whole motion) in the part of the window that
// meshcat's control panel (top right, about 245 px wide and most of a small window's height)
// and the label (top left) leave free: the scale that fits the box there, and the camera moved
// so that the box's centre shows in the middle of that part; the camera stands back by the
// hubs' height too, so that their tops, nearer it, fit as well. Looking straight down, screen
// right is the base's +x and screen up its +y; three.js world is base (x, z, -y).
function pinflexFrame() {
  var frame = JSON.parse(document.getElementById("pinflex-scene").textContent).frame;
  var width = window.innerWidth, height = window.innerHeight, margin = 12;
  var panel = viewer.gui.domElement.getBoundingClientRect();
  var label = document.getElementById("pinflex-label").getBoundingClientRect();
  var right = (panel.width ? width - panel.left : 0) + margin, top = label.bottom + margin;
  var free = [Math.max(width - right - margin, 0.3 * width), Math.max(height - top - margin, 0.3 * height)];
  var metresPerPixel = Math.max(2 * frame.half_extent[0] / free[0], 2 * frame.half_extent[1] / free[1]);
  var distance = frame.lift + 0.5 * metresPerPixel * height / Math.tan(viewer.camera.fov * Math.PI / 360);
  var shift = [(margin + free[0] / 2) - width / 2, (top + free[1] / 2) - height / 2];   // px
  var x = frame.centre[0] - shift[0] * metresPerPixel, y = frame.centre[1] + shift[1] * metresPerPixel;
  var z = frame.centre[2];
  viewer.camera.position.set(x, z + distance, -y + 1e-3 * distance);
  viewer.controls.target.set(x, z, -y);
  viewer.controls.update();
  viewer.set_dirty && viewer.set_dirty();
}
"""


def _page(scene: _Scene) -> str:
    script, licences, release = _viewer_bundle()
    encoded = scene.packed(scene.commands())
    mag = scene.options.magnification
    deflection = "deflection to scale" if mag == 1.0 else f"deflection x{mag:g}"
    failed = "" if scene.motion.converged else ", not converged"
    title = f"pinflex: {scene.name}, {scene.duration:.4g} s, {deflection}{failed}"
    legend = scene.legend()
    label = (f"<b>{html.escape(scene.name)}</b>{'' if scene.motion.converged else ' (not converged)'}"
             f" &middot; {scene.duration:.4g} s from t = "
             f"{scene.motion.t[0]:.4g} s, {scene.options.fps:g} fps ({len(scene.keys)} frames) "
             f"&middot; beam {html.escape(deflection)} &middot; {html.escape(legend)}")
    manifest = json.dumps(scene.manifest()).replace("</", "<\\/")
    return f"""<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{html.escape(title)}</title>
<style>
  body {{ margin: 0; font: 13px sans-serif; }}
  #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
  #pinflex-label {{ position: absolute; left: 0; top: 0; padding: 6px 10px; max-width: 60vw;
                    color: #fff; background: rgba(0, 0, 0, 0.45); pointer-events: none; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="pinflex-label">{label}</div>
<script type="text/plain" id="meshcat-licences">
The viewer below is meshcat's (meshcat-python {html.escape(release)}, main.min.js), inlined unchanged.
Its bundled libraries' licence notes:
{licences}
</script>
<script>
{script}
</script>
<script type="application/json" id="pinflex-scene">{manifest}</script>
<script type="application/json" id="pinflex-commands">{encoded}</script>
<script>{scene.boot or _BOOT}</script>
</body>
</html>
"""
