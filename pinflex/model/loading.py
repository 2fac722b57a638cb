"""Loading an arm: a URDF with its ``<pinflex>`` element, checked, into a :class:`FlexibleArm`.

The URDF's rigid chain is checked (a serial chain of revolute joints, planar about parallel axes
for a version-1 ``<pinflex>``, its last link flexible or its tip given), extended by each
flexible link's tip joints (:mod:`pinflex.model.chain`) and built by Pinocchio; each beam's modes
are those of the link clamped at its joint and loaded at its tip by what it carries in the
stretched pose (in each bending direction and in torsion for a spatial link), unless
``<tip_load>`` says otherwise.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import InputError, ModelError
from .arm import _UNBOUNDED, FlexibleArm, FlexibleLink
from .beam import MAX_MODES, EulerBernoulliBeam, modes_beyond_precision
from .chain import TIP_BODY, TipChain, TipLoad, deforming_chain, tip_load
from .checks import count, flag, non_negative
from .description import (
    FlexibleLinkDescription,
    PinflexDescription,
    parse_urdf_file,
    read_pinflex,
)
from .overlay import resolve_overlay
from .remainder import split_remainder
from .robot_data import package_share
from .spatial_beam import SpatialBeam
from .torsion import TorsionShaft
from .urdf_checks import check_rigid_part

__all__ = ["load_arm"]

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


def load_arm(cls: type[FlexibleArm], path: str | Path, n_modes: int | None = None,
             damping_ratio: float | None = None,
             gravity: tuple[float, float, float] | None = None,
             geometric_stiffening: bool | None = None) -> FlexibleArm:
    """The arm of the URDF at ``path`` (see :meth:`FlexibleArm.from_urdf`)."""
    if not isinstance(path, str | os.PathLike):
        raise InputError(f"path must be a file path, got {path!r}")
    n_modes = _per_link(n_modes, _modes)
    damping_ratio = _per_link(damping_ratio, lambda v: non_negative(v, "damping_ratio"))
    geometric_stiffening = _per_link(geometric_stiffening,
                                     lambda v: flag(v, "geometric_stiffening"))
    if gravity is not None:
        gravity = _gravity(gravity)
    path = Path(path)
    source = str(path)
    root, sources = resolve_overlay(parse_urdf_file(path).getroot(), path)
    description = read_pinflex(root, source=source)
    check_rigid_part(root, source)
    root = split_remainder(root, description.links, source)
    _continuous_as_revolute(root)
    g = pin.Motion(np.asarray(gravity if gravity is not None else description.gravity,
                              dtype=float), np.zeros(3))
    rigid = _build(root, path)
    rigid.gravity = g
    links = _check_chain(rigid, description, source)
    links = [_overridden(item, *settings, source) for item, settings in zip(links, zip(
        _overrides(n_modes, len(links), "n_modes"),
        _overrides(damping_ratio, len(links), "damping_ratio"),
        _overrides(geometric_stiffening, len(links), "geometric_stiffening")))]
    extended = deforming_chain(root, [_tip_chain(d) for d in links], source)
    model = _build(extended, path)
    model.gravity = g
    joint_ids = [model.getJointId(name) for name in list(rigid.names)[1:]]
    flexible, offset = [], 0
    for item in links:
        chain = _tip_chain(item)
        first = model.getJointId(f"{item.link}__tip_{chain.joints[0]}")
        load = tip_load(model, first)
        beam = (item.beam(tip_mass=load.mass, tip_inertia=load.inertia) if item.version == 1
                else _spatial_beam(item, load))
        frame = model.getFrameId(item.link, pin.BODY)
        pin_joint = model.frames[frame].parentJoint
        clamp = model.frames[frame].placement * pin.SE3(chain.axes, np.zeros(3))
        flexible.append(FlexibleLink(item.link, beam, joint_ids.index(pin_joint),
                                     slice(offset, offset + beam.n_modes), frame, pin_joint,
                                     first, clamp=clamp.inverse().toActionMatrix(),
                                     clamp_rotation=clamp.rotation.copy()))
        offset += beam.n_modes
    tip_frame = _tip_frame(model, description, links)
    digest = hashlib.sha256(b"".join(Path(f).read_bytes() for f in sources)).hexdigest()
    # the meshes of a URDF's package:// paths: an overlay's in example-robot-data's share
    package_dirs = ((str(package_share()),) if len(sources) > 1
                    else (str(path.resolve().parent.parent),))
    return cls(model, tuple(flexible), joint_ids, tip_frame, source=source,
               source_sha256=digest, urdf=etree.tostring(extended, encoding="unicode"),
               package_dirs=package_dirs)


def _tip_chain(item: FlexibleLinkDescription) -> TipChain:
    """What the chain needs of a flexible link (:class:`~pinflex.model.chain.TipChain`): a
    planar (version 1) link bends along its y axis, its tip at (L, 0, z); a spatial one has the
    clamp axes (axis, e1, e2 = axis x e1) and a tip joint for each direction with modes."""
    if item.version == 1:
        return TipChain(item.link, item.length)
    axis, e1 = np.asarray(item.axis, dtype=float), np.asarray(item.deflection, dtype=float)
    joints = ["deflection", "slope"]
    joints += ["deflection_2", "slope_2"] if item.n_modes_2 else []
    joints += ["twist"] if item.torsion_modes else []
    return TipChain(item.link, item.length, np.column_stack([axis, e1, np.cross(axis, e1)]),
                    tuple(joints), spatial=True)


def _spatial_beam(item: FlexibleLinkDescription, load: TipLoad) -> SpatialBeam:
    """A version-2 link's beam: bending along e1 (its modes loaded by the tip's rotary inertia
    about e2), along e2 (about e1) and torsion (about the axis), each family loaded by the tip's
    mass and its inertia in the clamp axes (:func:`~pinflex.model.chain.tip_load`)."""
    inertia, zeta = load.inertia_matrix, item.damping_ratio

    def bending(rigidity: float, modes: int, tip_inertia: float) -> EulerBernoulliBeam:
        return EulerBernoulliBeam(item.length, rigidity, item.mass_per_length, load.mass,
                                  modes, zeta, tip_inertia)

    along_2 = (bending(item.flexural_rigidity_2, item.n_modes_2, inertia[1, 1])
               if item.n_modes_2 else None)
    torsion = (TorsionShaft(item.length, item.torsional_rigidity, item.polar_inertia_per_length,
                            inertia[0, 0], item.torsion_modes, zeta)
               if item.torsion_modes else None)
    return SpatialBeam(bending(item.flexural_rigidity, item.n_modes, inertia[2, 2]), along_2,
                       torsion)


#: The mode counts of a link that ``n_modes`` may give by name (a mapping), the least of each.
_MODE_KEYS = {"modes": 1, "modes_2": 0, "torsion_modes": 0}


def _overridden(item: FlexibleLinkDescription, modes: object, damping: float | None,
                stiffening: bool | None, source: str) -> FlexibleLinkDescription:
    """The link's description with from_urdf's overrides. ``modes`` an int: the modes of every
    bending direction that has modes (a version-2 link's ``modes`` and ``modes_2``); a mapping:
    the counts it names ("modes", "modes_2", "torsion_modes"; only "modes" for version 1)."""
    where = f"{source}: flexible link '{item.link}'"
    changes = {} if damping is None else {"damping_ratio": damping}
    if stiffening is not None:
        if stiffening and item.version == 2:
            raise ModelError(f"{where}: geometric stiffening is not available for a spatial "
                             "(version 2) link yet")
        changes["geometric_stiffening"] = stiffening
    if isinstance(modes, int):
        modes = {"modes": modes, **({"modes_2": modes} if item.n_modes_2 else {})}
    for key, value in (modes or {}).items():
        if item.version == 1 and key != "modes":
            raise InputError(f"{where} is planar (version 1): n_modes gives its 'modes' only, "
                             f"not {key!r}")
        changes[{"modes": "n_modes", "modes_2": "n_modes_2"}.get(key, key)] = value
    if changes.get("torsion_modes") and item.torsional_rigidity is None:
        raise InputError(f"{where} has no torsional rigidity (GJ) in its <section>: it cannot "
                         "have torsion modes")
    return replace(item, **changes)


def _modes(value: object) -> int | dict[str, int]:
    """An n_modes override: a count >= 1 of modes, or a mapping of :data:`_MODE_KEYS` to counts
    (a version-2 link's each family)."""
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - set(_MODE_KEYS))
        if unknown:
            raise InputError(f"n_modes names {unknown}; a link's mode counts are "
                             f"{sorted(_MODE_KEYS)}")
        return {key: _modes_count(v, f"n_modes[{key!r}]", _MODE_KEYS[key])
                for key, v in value.items()}
    return _modes_count(value, "n_modes", 1)


def _modes_count(value: object, name: str, minimum: int) -> int:
    if count(value, name, minimum) > MAX_MODES:
        raise InputError(modes_beyond_precision(value))
    return int(value)


def _per_link(value: object, check) -> object:
    """None, one checked value for every flexible link, or a tuple of them (one per link)."""
    if value is None:
        return None
    if isinstance(value, list | tuple):
        return tuple(check(v) for v in value)
    return check(value)


def _overrides(value: object, n_links: int, name: str) -> tuple:
    """One override per flexible link (None: the file's)."""
    if not isinstance(value, tuple):
        return (value,) * n_links
    if len(value) != n_links:
        raise InputError(f"{name} must be one value or {n_links} of them (one per flexible "
                         f"link), got {len(value)}")
    return value


def _tip_frame(model: pin.Model, description: PinflexDescription,
               links: list[FlexibleLinkDescription]) -> int:
    """The tip's frame: the last beam's deformed end, or ``<tip>`` on a rigid last link."""
    if description.tip is None:
        return model.getFrameId(links[-1].link + TIP_BODY, pin.BODY)
    name, xyz = description.tip
    body = model.getFrameId(name, pin.BODY)
    frame = model.frames[body]
    placement = frame.placement * pin.SE3(np.eye(3), np.asarray(xyz, dtype=float))
    return model.addFrame(pin.Frame("pinflex_tip", frame.parentJoint, body, placement,
                                    pin.FrameType.OP_FRAME))


def _gravity(gravity: object) -> np.ndarray:
    try:
        g = np.asarray(gravity, dtype=float)
    except (TypeError, ValueError):
        g = None
    if g is None or g.shape != (3,) or not np.isfinite(g).all():
        raise InputError(f"gravity must be 3 finite numbers (m/s^2), got {gravity!r}")
    return g


def _build(root: etree._Element, path: Path) -> pin.Model:
    """Pinocchio's model of a URDF tree; its parser's complaints as a ModelError."""
    with _captured_stderr() as messages:
        try:
            return pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))
        except Exception:  # Pinocchio's parser raises plain RuntimeError/ValueError
            pass
    # urdfdom explains itself on stderr only: bring its words into the message.
    detail = " ".join(line.strip() for line in messages() if line.startswith("Error:"))
    raise ModelError(f"Pinocchio cannot build a model from {path}: "
                     f"{detail.replace('Error: ', '') or 'invalid URDF'}")


@contextmanager
def _captured_stderr():
    """Collect what C++ code writes to file descriptor 2 (urdfdom's error lines) meanwhile."""
    lines: list[str] = []
    with tempfile.TemporaryFile(mode="w+") as sink:
        saved = os.dup(2)
        try:
            os.dup2(sink.fileno(), 2)
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            lines.extend(sink.read().splitlines())


def _continuous_as_revolute(root: etree._Element) -> None:
    """Pinocchio models a continuous joint by (cos, sin); pinflex uses the angle itself."""
    for joint in root.findall("joint"):
        if joint.get("type") == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = etree.SubElement(joint, "limit", effort="0", velocity="0")
            limit.set("lower", f"{-_UNBOUNDED:g}")
            limit.set("upper", f"{_UNBOUNDED:g}")


def _check_chain(model: pin.Model, description: PinflexDescription,
                 source: str) -> list[FlexibleLinkDescription]:
    """A serial chain of revolute joints, every flexible link carried by a movable joint (a
    version-1 link: the child link of its joint, on a planar chain whose axes are parallel to
    the base z), its last link flexible or its ``<tip>`` given; the flexible links in chain
    order."""
    links = description.links
    names = list(model.names)
    if model.njoints < 2:
        raise ModelError(f"{source}: no movable joint")
    _check_joints(model, names, source)
    carried = {}
    for item in links:
        frame = model.frames[model.getFrameId(item.link, pin.BODY)]
        if frame.parentJoint == 0:
            raise ModelError(f"{source}: flexible link '{item.link}' is fixed to the base: no "
                             "joint moves it")
        if item.version == 1 and not frame.placement.isIdentity(1e-12):
            raise ModelError(f"{source}: flexible link '{item.link}' is not the child link of "
                             "a movable joint (a version-1 <flexible_link> must be; version 2 "
                             "takes a link fixed on one)")
        if frame.parentJoint in carried:
            raise ModelError(f"{source}: flexible links '{carried[frame.parentJoint].link}' and "
                             f"'{item.link}' are carried by the same joint")
        carried[frame.parentJoint] = item
    _check_tip(model, description, model.njoints - 1 in carried, source)
    if any(item.version == 1 for item in links):
        _check_planar(model, names, carried, source)
    return [carried[j] for j in sorted(carried)]


def _check_planar(model: pin.Model, names: list[str], carried: dict, source: str) -> None:
    """A version-1 link bends in its xy plane, so the chain must be planar about the base z
    and that link's frame not tilted out of the plane."""
    _check_axes(model, names, source)
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(model.nq))
    for joint, item in carried.items():
        if item.version == 1 and abs(abs(data.oMi[joint].rotation[2, 2]) - 1.0) > 1e-9:
            raise ModelError(f"{source}: the frame of flexible link '{item.link}' is tilted "
                             "out of the plane")


def _check_tip(model: pin.Model, description: PinflexDescription, last_flexible: bool,
               source: str) -> None:
    """The tip: the last beam's end, or a ``<tip>`` on the chain's last (rigid) link."""
    names = list(model.names)
    if description.tip is None:
        if not last_flexible:
            raise ModelError(f"{source}: the last link of the chain (after joint '{names[-1]}') "
                             "is rigid, so <pinflex> must give its tip: <tip link=... xyz=.../>; "
                             f"flexible: {', '.join(d.link for d in description.links)}")
        return
    if last_flexible:
        raise ModelError(f"{source}: <pinflex> <tip> on an arm whose last link is flexible: its "
                         "tip is the beam's end")
    frame = model.frames[model.getFrameId(description.tip[0], pin.BODY)]
    if frame.parentJoint != model.njoints - 1:
        raise ModelError(f"{source}: <pinflex> <tip> is on link '{description.tip[0]}', not on "
                         f"the last link of the chain (after joint '{names[-1]}')")


def _check_joints(model: pin.Model, names: list[str], source: str) -> None:
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind in _PRISMATIC:
            raise ModelError(f"{source}: joint '{names[j]}' is prismatic; pinflex supports "
                             "revolute joints only")
        if kind not in _REVOLUTE:
            raise ModelError(f"{source}: joint '{names[j]}' is of kind {kind}; pinflex supports "
                             "revolute joints only")
    for j in range(model.njoints):
        children = [names[k] for k in range(1, model.njoints) if model.parents[k] == j]
        if len(children) > 1:
            carrier = "the base" if j == 0 else f"joint '{names[j]}'"
            raise ModelError(f"{source}: {carrier} carries {len(children)} joints "
                             f"({', '.join(children)}): pinflex needs a serial chain, not a "
                             "branching tree")


def _check_axes(model: pin.Model, names: list[str], source: str) -> None:
    data = model.createData()
    pin.computeJointJacobians(model, data, np.zeros(model.nq))
    axes = data.J.reshape(6, model.nv)[3:]           # world angular part, one column per joint
    for j in range(model.nv):
        axis = axes[:, j]
        if abs(axis[0]) > 1e-9 or abs(axis[1]) > 1e-9:
            raise ModelError(f"{source}: joint '{names[j + 1]}' turns about "
                             f"{np.round(axis, 6).tolist()} in the base frame; a version-1 "
                             "<flexible_link> needs every axis parallel to the base z axis (a "
                             "planar arm): <pinflex version=\"2\"> takes spatial chains")
        if abs(abs(axis[2]) - 1.0) > 1e-9:
            raise ModelError(f"{source}: joint '{names[j + 1]}' has the axis "
                             f"{np.round(axis, 6).tolist()}; a revolute joint's <axis xyz> must "
                             "be a unit vector (here along the base z axis)")
