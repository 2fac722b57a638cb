"""Overlay URDFs: a small file that names a real robot's URDF as its base and states the changes.

An overlay is a ``<robot name=...>`` whose ``<pinflex version="2">`` holds a ``<base>``::

    <robot name="ur5_flexible_forearm">
      <pinflex version="2">
        <base package="example-robot-data" urdf="ur_description/urdf/ur5_robot.urdf"/>
        <remove link="panda_hand"/>        <!-- optional, any number: a subtree deleted -->
        <flexible_link link="forearm_link" ...> ... </flexible_link>
      </pinflex>
      <link name="tool"> ... </link>        <!-- optional: links, joints, materials added -->
      <joint name="tool_mount" type="fixed"> ... </joint>
    </robot>

``urdf`` is relative to :func:`pinflex.model.robot_data.robots_directory`. The resolved tree is the
base's, in this order:

1. each ``<remove link="X"/>``: X, every link and joint below it, and the joint that carries X are
   deleted (a link the base lacks, or its root link, is a ModelError);
2. the overlay's ``<link>``, ``<joint>`` and ``<material>`` elements appended; one that defines a link
   or joint the base still has is a ModelError (nothing is replaced silently);
3. the overlay's ``<pinflex>``, without ``<base>`` and ``<remove>``, in place of the base's own;
   the robot takes the overlay's name.

Only those elements may stand in an overlay's ``<robot>``; anything else is a ModelError.
"""

from __future__ import annotations

import copy
from pathlib import Path, PurePosixPath

from lxml import etree

from ..errors import ModelError
from . import robot_data
from .description import parse_urdf_file

__all__ = ["resolve_overlay"]

_ADDED = ("link", "joint", "material")


def resolve_overlay(root: etree._Element, source: str | Path
                    ) -> tuple[etree._Element, list[Path]]:
    """The URDF tree an overlay stands for, and the files read (overlay first, then its base).

    ``root``: the parsed ``<robot>`` of the file ``source``. Without a ``<base>`` in its
    ``<pinflex>`` the file is no overlay: ``(root, [source])``, the tree unchanged.
    """
    source = Path(source)
    extension = root.find("pinflex")
    base = None if extension is None else extension.find("base")
    if base is None:
        return root, [source]
    where = f"{source} <pinflex> <base>"
    if extension.get("version") != "2" or len(extension.findall("base")) > 1:
        raise ModelError(f"{where}: an overlay has one <base>, in a <pinflex version=\"2\">; "
                         f"got version={extension.get('version')!r} and "
                         f"{len(extension.findall('base'))} <base> element(s)")
    base_path = _base_path(base, where)
    resolved = parse_urdf_file(base_path).getroot()
    base_source = f"{base_path} (the base of {source})"
    for remove in extension.findall("remove"):
        _remove_subtree(resolved, remove, source, base_source)
    _append_additions(root, resolved, source, base_source)
    for old in resolved.findall("pinflex"):
        resolved.remove(old)
    merged = copy.deepcopy(extension)
    for child in merged.findall("base") + merged.findall("remove"):
        merged.remove(child)
    resolved.append(merged)
    if root.get("name") is not None:
        resolved.set("name", root.get("name"))
    return resolved, [source, base_path]


def _base_path(base: etree._Element, where: str) -> Path:
    """The base URDF's file: ``urdf`` (a relative path) in the package's robots folder."""
    package = base.get("package")
    if package != robot_data.PACKAGE:
        raise ModelError(f"{where}: package={package!r}; the bases pinflex can read come from "
                         f"package=\"{robot_data.PACKAGE}\"")
    relative = base.get("urdf")
    if not relative:
        raise ModelError(f"{where} lacks the attribute 'urdf' (a path in {robot_data.PACKAGE}'s "
                         "robots folder, e.g. ur_description/urdf/ur5_robot.urdf)")
    parts = PurePosixPath(relative)
    if parts.is_absolute() or ".." in parts.parts:
        raise ModelError(f"{where}: urdf={relative!r} must be a path inside "
                         f"{robot_data.PACKAGE}'s robots folder, without '..'")
    path = robot_data.robots_directory() / parts
    if not path.is_file():
        raise ModelError(f"{where}: urdf={relative!r}: no such file {path} in "
                         f"{robot_data.PACKAGE}")
    return path


def _remove_subtree(robot: etree._Element, remove: etree._Element, source: Path,
                    base_source: str) -> None:
    """Delete link X of ``<remove link="X"/>``, the joint carrying it and everything below."""
    name = remove.get("link")
    if name is None:
        raise ModelError(f"{source} <pinflex> <remove> lacks the attribute 'link' (the link "
                         "whose subtree goes)")
    where = f"{source} <pinflex> <remove link={name!r}>"
    links = {link.get("name"): link for link in robot.findall("link")}
    if name not in links:
        raise ModelError(f"{where}: {base_source} has no link {name!r} (or an earlier <remove> "
                         "took it)")
    joints = robot.findall("joint")
    carrying = [j for j in joints if _joint_link(j, "child") == name]
    if not carrying:
        raise ModelError(f"{where}: {name!r} is the root link of {base_source}: removing it "
                         "would remove the whole robot")
    doomed_links, doomed_joints, frontier = {name}, list(carrying), [name]
    while frontier:
        parent = frontier.pop()
        for joint in joints:
            if _joint_link(joint, "parent") == parent and joint not in doomed_joints:
                doomed_joints.append(joint)
                child = _joint_link(joint, "child")
                if child not in doomed_links:
                    doomed_links.add(child)
                    frontier.append(child)
    for joint in doomed_joints:
        robot.remove(joint)
    for link_name in doomed_links:
        if link_name in links:
            robot.remove(links[link_name])


def _joint_link(joint: etree._Element, role: str) -> str | None:
    element = joint.find(role)
    return None if element is None else element.get("link")


def _append_additions(overlay: etree._Element, robot: etree._Element, source: Path,
                      base_source: str) -> None:
    """Copy the overlay's links, joints and materials onto ``robot``; refuse a second
    definition of a link or joint and any other element."""
    defined = {kind: {e.get("name"): base_source for e in robot.findall(kind)}
               for kind in ("link", "joint")}
    for element in overlay:
        if not isinstance(element.tag, str) or element.tag == "pinflex":
            continue                                    # comments, processing instructions
        if element.tag not in _ADDED:
            raise ModelError(f"{source}: an overlay holds only <link>, <joint>, <material> and "
                             f"<pinflex>; it has a <{element.tag}>")
        name = element.get("name")
        if element.tag in defined:
            if name in defined[element.tag]:
                raise ModelError(f"{source}: <{element.tag} name={name!r}> is already defined by "
                                 f"{defined[element.tag][name]}; an overlay adds, it does not "
                                 "replace (<remove> the base's first, for a link)")
            defined[element.tag][name] = "the overlay itself"
        robot.append(copy.deepcopy(element))
