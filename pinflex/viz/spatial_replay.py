"""The replay of a spatial arm: the URDF's own meshes, the flexible links drawn deformed in 3-D.

:func:`pinflex.export_html` hands an arm that is not planar (``arm.is_planar`` False) to
:class:`SpatialScene`, which draws

- every geometry of the URDF (``pin.buildGeomFromUrdfString(arm.model, arm.urdf, VISUAL or
  COLLISION, arm.package_dirs)``) as its mesh file (.dae, .stl, .obj) or its primitive (box,
  sphere, cylinder), sent once and then moved by its pose ``data.oMg`` = ``data.oMi[parentJoint]
  * placement`` at every frame; what a flexible link carries hangs on its tip joints, so it
  rides the deformed tip;
- except each flexible link's own geometry, which is rigid and cannot bend: it is left out, and
  the link is drawn as a tube of S cylinders along the chords of its deformed centreline

  .. math::  r(x, t) = O_c + R_c\\,(x,\\; v(x, t),\\; w(x, t)),\\qquad
             v = \\psi_y(x)^T \\phi_y,\\quad w = \\psi_z(x)^T \\phi_z,

  (O_c, R_c) the clamp frame's origin and axes in the base (x the beam, e1 = y, e2 = z), each
  cylinder turned in full 3-D: its axis along its chord, its cross-section's e1 the clamp's e1
  turned by the twist chi(x)^T theta at the chord's middle about the beam axis;
- the elastic tip's trace (and the magnified tip's), the desired tip path and its marker;

and frames a 3-D box: the meshes' bounding boxes, the tube and the lines over the whole motion.
Every length is in metres in the arm's base frame. The page carries the scene gzipped
(:meth:`SpatialScene.packed`): the meshes' text compresses about 3 times.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import ModelError
from ..model.arm import FlexibleArm, FlexibleLink
from ..model.spatial_beam import SpatialBeam
from .visualisation import (
    _COLOURS,
    _VIEW_ANGLE,
    _drawn,
    _meshcat,
    _Motion,
    _Options,
    _path_element,
    _quaternions,
    _Scene,
    _Track,
    _translated,
)

__all__ = ["SpatialScene", "geometry_model", "one_material_per_geometry"]

#: From the box's centre towards the camera, in the base frame: in front (-y), to the right (+x)
#: and above, the way a robot is usually shown (any direction but the vertical would do).
VIEW_DIRECTION = np.array([0.85, -1.45, 0.8]) / np.linalg.norm([0.85, -1.45, 0.8])
#: Sides of each tube segment's cylinder: enough to look round, few enough to show the twist.
TUBE_SIDES = 16
MESH_FORMATS = {".dae": "dae", ".stl": "stl", ".obj": "obj"}

# meshcat's cylinder runs along its own y axis: these turn it onto z (a coal Cylinder's axis)
# and onto x (a tube segment's, along its chord).
_Y_TO_Z = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 1.0]])
_Y_TO_X = np.array([[0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
                    [0.0, 0.0, 0.0, 1.0]])


def geometry_model(arm: FlexibleArm, light: bool = False) -> pin.GeometryModel:
    """Pinocchio's geometry of the arm: its URDF's visual meshes, or with ``light`` its collision
    meshes (the UR5's STLs are 0.27 MB against 6.7 MB of COLLADA), on the extended model."""
    if arm.urdf is None:
        raise ModelError(f"{arm!r} has no URDF text (arm.urdf): its meshes cannot be drawn")
    kind = pin.COLLISION if light else pin.VISUAL
    try:
        return pin.buildGeomFromUrdfString(arm.model, arm.urdf, kind,
                                           package_dirs=list(arm.package_dirs))
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"the meshes of {arm.model.name} cannot be loaded from "
                         f"{list(arm.package_dirs)}: {exc}") from None


def _colour(rgba: np.ndarray) -> int:
    """0xRRGGBB of an (r, g, b, a) colour in [0, 1]."""
    r, g, b = (round(255 * min(max(float(c), 0.0), 1.0)) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _column_major(matrix: np.ndarray) -> list[float]:
    """A 4x4 matrix as three.js's Matrix4.fromArray reads it (column by column)."""
    return [float(v) for v in np.asarray(matrix).T.flatten()]


class SpatialScene(_Scene):
    """The drawing of one motion of a spatial arm (module docstring): meshcat objects by path
    and the tracks of the moving ones, every pose computed here at the keyframe times."""

    def __init__(self, motion: _Motion, options: _Options, desired_path: np.ndarray | None):
        self._start(motion, options)
        arm = motion.arm
        self.segment_paths: list[str] = []
        self.mesh_paths: dict[str, str] = {}          # drawn path -> mesh file (or primitive)
        self.hidden: list[str] = []                   # geometries left out: the flexible links'
        self.skipped: list[str] = []                  # geometries of a kind meshcat cannot draw
        self.extent: list[np.ndarray] = []            # points (k, 3) the camera must see

        geometry = geometry_model(arm, options.light)
        self.joints, self.geometry_poses = self._kinematics(geometry)
        self._meshes(geometry)
        self.tube_radius = {link.name: self._tube_radius(link, geometry)
                            for link in arm.flexible_links}
        self.centrelines = [self._tube(link) for link in arm.flexible_links]
        self._traces()
        desired = self._desired(desired_path)
        self.desired_drawn = desired is not None
        points = np.concatenate(self.extent)
        self.low, self.high = points.min(axis=0), points.max(axis=0)
        self.outline = _hull(points)

    # ------------------------------------------------------------------ kinematics
    def _kinematics(self, geometry: pin.GeometryModel) -> tuple[np.ndarray, np.ndarray]:
        """At each frame's drawn configuration (the modal coordinates magnified): every joint's
        placement (m, njoints, 4, 4) and every geometry's (m, G, 4, 4) in the base."""
        arm, model = self.motion.arm, self.motion.arm.model
        data, geometry_data = model.createData(), pin.GeometryData(geometry)
        drawn = _drawn(arm, self.q, self.options.magnification) @ arm.coordinate_map.T
        joints = np.empty((len(drawn), model.njoints, 4, 4))
        poses = np.empty((len(drawn), geometry.ngeoms, 4, 4))
        for k, configuration in enumerate(drawn):
            pin.forwardKinematics(model, data, configuration)
            pin.updateGeometryPlacements(model, data, geometry, geometry_data)
            joints[k] = [placement.homogeneous for placement in data.oMi]
            poses[k] = [placement.homogeneous for placement in geometry_data.oMg]
        return joints, poses

    def clamp_frames(self, link: FlexibleLink) -> np.ndarray:
        """The clamp frame of a flexible link in the base at every frame (m, 4, 4): its joint's
        placement times (R_c, the link frame's origin) (pinflex.model.loading)."""
        clamp = np.eye(4)
        clamp[:3, :3] = link.clamp_rotation
        clamp[:3, 3] = self.motion.arm.model.frames[link.frame].placement.translation
        return self.joints[:, link.pin_joint] @ clamp

    # ------------------------------------------------------------------ the meshes
    def _meshes(self, geometry: pin.GeometryModel) -> None:
        """Every geometry but the flexible links' own, as one object each, on a track."""
        flexible = {link.frame for link in self.motion.arm.flexible_links}
        contents: dict[str, object] = {}
        for index, item in enumerate(geometry.geometryObjects):
            if item.parentFrame in flexible:
                self.hidden.append(item.name)
                continue
            lowered = self._lowered(item, contents)
            if lowered is None:
                self.skipped.append(item.name)
                continue
            path = f"{self.root}/meshes/{_path_element(item.name)}"
            self.objects.append((path, lowered))
            self.mesh_paths[path] = item.meshPath
            poses = self.geometry_poses[:, index]
            self.tracks.append(_Track(path, poses[0], poses[:, :3, 3],
                                      _quaternions(poses[:, :3, :3])))
            self._box_corners(item, poses)

    def _lowered(self, item: pin.GeometryObject, contents: dict[str, object]) -> dict | None:
        """The meshcat object (lowered, as meshcat's SetObject sends it) of one geometry, or None
        for a kind it cannot draw. A COLLADA file keeps its own materials; the others take the
        URDF's colour."""
        scale = np.diag([*np.asarray(item.meshScale, dtype=float), 1.0])
        colour = _colour(np.asarray(item.meshColor))
        shape = type(item.geometry).__name__
        suffix = Path(item.meshPath).suffix.lower()
        if suffix in MESH_FORMATS:
            data = self._mesh_file(item.meshPath, MESH_FORMATS[suffix], contents)
            if MESH_FORMATS[suffix] == "dae":
                return _object({"type": "_meshfile_object", "format": "dae", "data": data,
                                "resources": {}}, scale)
            geometry = {"type": "_meshfile_geometry", "format": MESH_FORMATS[suffix],
                        "data": data}
            # flat shading: the face normals from the triangles themselves, as many STLs (the
            # UR5's collision meshes) carry zero normals, which would draw them black
            return _mesh_object(geometry, colour, scale,
                                self.g.MeshPhongMaterial(color=colour, flatShading=True))
        g = self.g
        if shape == "Box":
            primitive, matrix = g.Box((2.0 * np.asarray(item.geometry.halfSide)).tolist()), scale
        elif shape == "Sphere":
            primitive, matrix = g.Sphere(float(item.geometry.radius)), scale
        elif shape == "Cylinder":
            primitive = g.Cylinder(2.0 * float(item.geometry.halfLength),
                                   float(item.geometry.radius))
            matrix = scale @ _Y_TO_Z
        else:
            return None
        return _mesh_object(primitive.lower({}), colour, matrix)

    @staticmethod
    def _mesh_file(path: str, kind: str, contents: dict[str, object]) -> object:
        """A mesh file's contents, read once per file: text (dae, obj) or bytes (stl, packed as
        meshcat packs a Uint8Array)."""
        if path not in contents:
            try:
                if kind == "stl":
                    import umsgpack

                    contents[path] = umsgpack.Ext(0x12, Path(path).read_bytes())
                elif kind == "dae":
                    contents[path] = one_material_per_geometry(Path(path).read_bytes())
                else:
                    contents[path] = Path(path).read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError, etree.XMLSyntaxError) as exc:
                raise ModelError(f"cannot read the mesh {path}: {exc}") from None
        return contents[path]

    def _box_corners(self, item: pin.GeometryObject, poses: np.ndarray) -> None:
        """The corners of a geometry's own bounding box (scaled) at every frame, for the camera."""
        shape = item.geometry
        shape.computeLocalAABB()
        low, high = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
        scale = np.asarray(item.meshScale, dtype=float)
        corners = np.array([[(low, high)[b >> i & 1][i] for i in range(3)] for b in range(8)])
        corners = corners * scale
        self.extent.append((np.einsum("mij,cj->mci", poses[:, :3, :3], corners)
                            + poses[:, None, :3, 3]).reshape(-1, 3))

    # ------------------------------------------------------------------ the flexible links
    def _tube_radius(self, link: FlexibleLink, geometry: pin.GeometryModel) -> float:
        """The tube's radius (m): the link's own cylinder's if its URDF draws it as one (the
        Panda's tool), else its section's radius of gyration sqrt(rho I_p / rho A) if it twists
        (a thin tube's radius), else 2.5 % of its length."""
        for item in geometry.geometryObjects:
            if item.parentFrame == link.frame and type(item.geometry).__name__ == "Cylinder":
                return float(item.geometry.radius)
        beam = link.beam
        if isinstance(beam, SpatialBeam) and beam.torsion is not None:
            return math.sqrt(beam.torsion.polar_inertia_per_length
                             / beam.bending_y.mass_per_length)
        return 0.025 * beam.length

    def _drawn_modes(self, link: FlexibleLink) -> np.ndarray:
        """The link's modal coordinates as drawn (magnified) at every frame (m, n_link)."""
        nj = self.motion.arm.n_joints
        return self.options.magnification * self.q[:, nj:][:, link.modes]

    def centreline(self, link: FlexibleLink, x: np.ndarray) -> np.ndarray:
        """The drawn centreline (m, len(x), 3) in the base at every frame at the points x (m):
        r = O_c + R_c (x, v, w) (module docstring), the deformation magnified."""
        beam, phi = link.beam, self._drawn_modes(link)
        local = np.zeros((len(phi), len(x), 3))
        local[..., 0] = x
        if isinstance(beam, SpatialBeam):
            ny, nz = beam.n_y, beam.n_z
            local[..., 1] = phi[:, :ny] @ beam.bending_y.mode_shapes(x)
            if beam.bending_z is not None:
                local[..., 2] = phi[:, ny:ny + nz] @ beam.bending_z.mode_shapes(x)
        else:                         # a planar family on a spatial chain: along the clamp's y
            local[..., 1] = phi @ beam.mode_shapes(x)
        frames = self.clamp_frames(link)
        return frames[:, None, :3, 3] + np.einsum("mij,msj->msi", frames[:, :3, :3], local)

    def twist(self, link: FlexibleLink, x: np.ndarray) -> np.ndarray:
        """The drawn twist chi(x)^T theta (m, len(x)) rad at the points x (m), 0 without
        torsion modes."""
        beam, phi = link.beam, self._drawn_modes(link)
        if not isinstance(beam, SpatialBeam) or beam.torsion is None:
            return np.zeros((len(phi), len(x)))
        return phi[:, beam.n_y + beam.n_z:] @ beam.torsion.mode_shapes(x)

    def _tube(self, link: FlexibleLink) -> np.ndarray:
        """A flexible link as S cylinders, each from x_s to x_(s+1) = L (s + 1) / S on the drawn
        centreline (stretched along its axis to the chord's length), turned by its chord and the
        twist at its middle. Returns the centreline's points (m, S + 1, 3)."""
        n_seg, length = self.options.segments, link.beam.length
        x = np.linspace(0.0, length, n_seg + 1)
        points = self.centreline(link, x)
        chord = np.diff(points, axis=1)                                   # (m, S, 3)
        span = np.linalg.norm(chord, axis=-1)
        axis = chord / span[..., None]
        angle = self.twist(link, 0.5 * (x[1:] + x[:-1]))
        frames = self.clamp_frames(link)[:, None, :3, :3]
        e1 = np.cos(angle)[..., None] * frames[..., 1] + np.sin(angle)[..., None] * frames[..., 2]
        e1 = e1 - np.sum(e1 * axis, axis=-1, keepdims=True) * axis       # square to the chord
        e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
        rotation = np.stack([axis, e1, np.cross(axis, e1)], axis=-1)     # (m, S, 3, 3)
        centre = 0.5 * (points[:, 1:] + points[:, :-1])
        dx = length / n_seg
        cylinder = self.g.Cylinder(dx, self.tube_radius[link.name])
        cylinder.radialSegments = TUBE_SIDES
        material = self.g.MeshLambertMaterial(color=_COLOURS["beam"])
        for s in range(n_seg):
            path = f"{self.root}/links/{_path_element(link.name)}/segment_{s:03d}"
            self.segment_paths.append(path)
            self.objects.append((path, _mesh_object(cylinder.lower({}), _COLOURS["beam"],
                                                    _Y_TO_X, material)))
            scale = np.ones((len(points), 3))
            scale[:, 0] = span[:, s] / dx
            matrix = _translated(np.eye(4), centre[0, s])
            matrix[:3, :3] = rotation[0, s] * scale[0]
            self.tracks.append(_Track(path, matrix, centre[:, s],
                                      _quaternions(rotation[:, s]), scale))
        radius = self.tube_radius[link.name]
        self.extent += [points.reshape(-1, 3) - radius, points.reshape(-1, 3) + radius]
        return points

    # ------------------------------------------------------------------ lines
    def _traces(self) -> None:
        """Lines through the elastic tip at the motion's own samples and, magnified, the drawn
        tip's: p_e(q) and p_e(theta, m phi) (m, 3) in the base."""
        arm, magnification = self.motion.arm, self.options.magnification
        traces = [("elastic_tip_trace", 1.0, "trace" if magnification == 1.0 else "true_trace")]
        if magnification != 1.0:
            traces.append(("magnified_tip_trace", magnification, "trace"))
        for name, factor, colour in traces:
            tip = arm.elastic_tip_batch(_drawn(arm, self.motion.q, factor))[0]
            self._line(f"{self.root}/{name}", tip, colour)
            self.extent.append(tip)

    def _desired(self, desired_path: np.ndarray | None) -> np.ndarray | None:
        """The desired tip path (k, 3) as a line and a marker following ``problem.desired_tip``
        in time, when there is one. Returns the path drawn, or None."""
        desired, radius = desired_path, 0.014 * self._reach()
        if self.motion.desired_tip is not None:
            t0, t1 = self.motion.t[0], self.motion.t[-1]
            along = self._desired_tip(np.linspace(t0, t1, max(len(self.times), 301)))
            marker = self._desired_tip(self.times)
            path = f"{self.root}/desired_tip"
            self._mesh(path, self.g.Sphere(radius), "desired")
            self.tracks.append(_Track(path, _translated(np.eye(4), marker[0]), marker))
            if desired is None:
                desired = along
        if desired is not None:
            self._line(f"{self.root}/desired_path", desired, "desired")
            self.extent.append(desired)
        return desired

    def _reach(self) -> float:
        """The arm's size (m): its joints' spread at the first frame, for the marker's size."""
        origins = self.joints[0, 1:, :3, 3]
        return max(float(np.max(np.ptp(origins, axis=0))), 0.1)

    # ------------------------------------------------------------------ page
    def camera(self) -> dict[str, list[float]]:
        """The camera's position and target in three.js world coordinates (base (x, y, z) is
        three.js (x, z, -y)): the box's centre seen along :data:`VIEW_DIRECTION`, at the
        distance that holds the box's bounding sphere (the page refits it to its window)."""
        centre, radius = 0.5 * (self.low + self.high), 0.5 * float(np.linalg.norm(self.high - self.low))
        position = centre + VIEW_DIRECTION * max(radius, 0.05) / math.sin(_VIEW_ANGLE)

        def three(p: np.ndarray) -> list[float]:
            return [float(p[0]), float(p[2]), float(-p[1])]

        return {"target": three(centre), "position": three(position)}

    @staticmethod
    def packed(commands: list[bytes]) -> str:
        """The page's commands block: {"gzip": base64 of gzip of the commands, each after its
        length (4 bytes, little-endian)}. The meshes' text compresses about 3 times, which
        brings the UR5's page from 9 to 3.6 MB and the Panda's from 15 to 6 MB; the page
        inflates it with the browser's DecompressionStream."""
        import base64
        import gzip
        import json

        joined = b"".join(len(c).to_bytes(4, "little") + c for c in commands)
        # mtime=0: the same scene makes the same page
        return json.dumps({"gzip": base64.b64encode(gzip.compress(joined, 6, mtime=0))
                           .decode("ascii")})

    def legend(self) -> str:
        meshes = ("collision meshes (light page)" if self.options.light
                  else "the URDF's meshes in their own colours")
        mag = self.options.magnification
        return (f"{meshes}; flexible link an orange tube along its deformed centreline"
                f" (its own mesh hidden); tip trace yellow"
                + ("" if mag == 1.0 else " (magnified), true elastic tip white")
                + ("; desired path green" if self.desired_drawn else ""))

    def manifest(self) -> dict:
        """A plain summary of the scene, written into the page for readers and tests: the
        planar page's keys, with the 3-D box the page frames, the meshes drawn (path -> file),
        the geometries left out and each tube's radius (m)."""
        return {**self._summary(), "spatial": True, "light": self.options.light,
                "meshes": self.mesh_paths, "hidden_geometries": self.hidden,
                "skipped_geometries": self.skipped, "tube_radius": self.tube_radius,
                "frame": {"low": self.low.tolist(), "high": self.high.tolist(),
                          "view": VIEW_DIRECTION.tolist(),
                          "outline": np.round(self.outline, 5).tolist()}}


_PRIMITIVES = {"triangles", "polylist", "polygons", "trifans", "tristrips", "lines", "linestrips"}


def one_material_per_geometry(collada: bytes) -> str:
    """A COLLADA document with every mesh of several materials split into one mesh per material.

    meshcat's viewer merges a file's meshes into one geometry with one group per mesh, and
    draws group i with the i-th mesh's material: a mesh of several materials (its material an
    array) is then not drawn at all (the UR5's wrists, shoulder and upper arm lose their grey
    bodies). So each such <geometry> becomes one copy per primitive (its sources copied, their
    ids suffixed to stay unique), and each <instance_geometry> of it one instance per copy,
    bound to that primitive's material only. A file of one mesh, which the viewer keeps whole,
    and a file of one-material meshes are returned unchanged.
    """
    root = etree.fromstring(collada)
    if sum(1 for _ in root.iter("{*}instance_geometry")) < 2:
        return collada.decode("utf-8")
    parts: dict[str, list[tuple[str, str | None]]] = {}
    for geometry in list(root.iter("{*}geometry")):
        mesh = geometry.find("{*}mesh")
        primitives = [] if mesh is None else [
            c for c in mesh if isinstance(c.tag, str) and etree.QName(c).localname in _PRIMITIVES]
        if len(primitives) < 2:
            continue
        parent, at, name = geometry.getparent(), geometry.getparent().index(geometry), geometry.get("id")
        parts[name] = []
        for k, primitive in enumerate(primitives):
            part = _part(geometry, f"__part{k}", keep=k)
            parent.insert(at + 1 + k, part)
            parts[name].append((part.get("id"), primitive.get("material")))
        parent.remove(geometry)
    if not parts:
        return collada.decode("utf-8")
    for instance in list(root.iter("{*}instance_geometry")):
        split = parts.get((instance.get("url") or "").lstrip("#"))
        if not split:
            continue
        node, at = instance.getparent(), instance.getparent().index(instance)
        for k, (part, symbol) in enumerate(split):
            copy = etree.fromstring(etree.tostring(instance))
            copy.set("url", f"#{part}")
            for bound in list(copy.iter("{*}instance_material")):
                if bound.get("symbol") != symbol:
                    bound.getparent().remove(bound)
            node.insert(at + k, copy)
        node.remove(instance)
    return etree.tostring(root, xml_declaration=True, encoding="utf-8").decode("utf-8")


def _part(geometry: etree._Element, suffix: str, keep: int) -> etree._Element:
    """A copy of ``geometry`` with only its ``keep``-th primitive, every id in it and every
    reference to one suffixed by ``suffix``."""
    part = etree.fromstring(etree.tostring(geometry))
    mesh = part.find("{*}mesh")
    primitives = [c for c in mesh if isinstance(c.tag, str)
                  and etree.QName(c).localname in _PRIMITIVES]
    for k, primitive in enumerate(primitives):
        if k != keep:
            mesh.remove(primitive)
    for element in part.iter():
        if not isinstance(element.tag, str):
            continue
        if element.get("id"):
            element.set("id", element.get("id") + suffix)
        if (element.get("source") or "").startswith("#"):
            element.set("source", element.get("source") + suffix)
    return part


def _hull(points: np.ndarray) -> np.ndarray:
    """The vertices (k, 3) of the convex hull of ``points`` (n, 3): what the camera must hold
    (a view holds a convex set iff it holds its hull's vertices); all points if flat."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        return points[ConvexHull(points).vertices]
    except (QhullError, ValueError):
        return points


def _object(body: dict, matrix: np.ndarray) -> dict:
    """A lowered meshcat object whose ``body`` is the whole object (a mesh file object)."""
    from uuid import uuid4

    return {"metadata": {"version": 4.5, "type": "Object"}, "geometries": [], "materials": [],
            "object": {"uuid": str(uuid4()), **body, "matrix": _column_major(matrix)}}


def _mesh_object(geometry: dict, colour: int, matrix: np.ndarray, material: object = None) -> dict:
    """A lowered three.js Mesh of a lowered ``geometry`` and a Lambert material of ``colour``,
    its own matrix ``matrix`` (4x4) under its node."""
    from uuid import uuid4

    g = _meshcat().geometry
    material = material or g.MeshLambertMaterial(color=colour)
    geometry = {**geometry, "uuid": str(uuid4())}
    lowered_material = material.lower({})
    return {"metadata": {"version": 4.5, "type": "Object"}, "geometries": [geometry],
            "materials": [lowered_material],
            "object": {"uuid": str(uuid4()), "type": "Mesh", "geometry": geometry["uuid"],
                       "material": lowered_material["uuid"], "matrix": _column_major(matrix)}}


#: The page's script for a spatial scene: the commands as in :data:`visualisation._BOOT`, then
#: the 3-D box framed in the part of the window that meshcat's panel and the label leave free.
BOOT = """
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {
  // The commands, gzipped, each after its length: each is what meshcat's server would send as
  // one websocket message.
  var packed = JSON.parse(document.getElementById("pinflex-commands").textContent);
  var text = atob(packed.gzip), bytes = new Uint8Array(text.length);
  for (var i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  if (typeof DecompressionStream !== "function") {
    document.getElementById("pinflex-label").textContent =
      "This browser cannot inflate the page's scene (no DecompressionStream): open it in a current one.";
    return;
  }
  var inflated = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  new Response(inflated).arrayBuffer().then(function (buffer) {
    var view = new DataView(buffer), at = 0;
    while (at < buffer.byteLength) {
      var length = view.getUint32(at, true);
      viewer.handle_command_bytearray(new Uint8Array(buffer.slice(at + 4, at + 4 + length)));
      at += 4 + length;
    }
    viewer.gui.open();   // meshcat's controls, the animation's play / pause / time among them
    pinflexFrame();
    window.addEventListener("resize", pinflexFrame);
  }).catch(function (error) { console.error("pinflex: the scene could not be read: " + error); });
})();

// The camera looks at the box's centre from frame.view (base axes; three.js world is base
// (x, z, -y)), its image centred on the free part of the window (a view offset), and stands
// back just far enough that each point of frame.outline (the vertices of the convex hull of
// the meshes' boxes, the tube and the lines over the motion) falls inside that part: a point at
// (r, u, b) in the camera's right, up and back axes from the centre shows f r / (d - b) pixels
// right of the image centre at the distance d, f = (height / 2) / tan(fov / 2).
function pinflexFrame() {
  var frame = JSON.parse(document.getElementById("pinflex-scene").textContent).frame;
  var width = window.innerWidth, height = window.innerHeight, margin = 12;
  var panel = viewer.gui.domElement.getBoundingClientRect();
  var label = document.getElementById("pinflex-label").getBoundingClientRect();
  var right = (panel.width ? width - panel.left : 0) + margin, top = label.bottom + margin;
  var free = [Math.max(width - right - margin, 0.3 * width), Math.max(height - top - margin, 0.3 * height)];
  var middle = [margin + free[0] / 2, top + free[1] / 2];
  var camera = viewer.camera, THREE = camera.position.constructor;
  camera.setViewOffset(width, height, width / 2 - middle[0], height / 2 - middle[1], width, height);
  function three(p) { return new THREE(p[0], p[2], -p[1]); }
  var low = frame.low, high = frame.high;
  var centre = three([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, (low[2] + high[2]) / 2]);
  var back = three(frame.view).normalize();
  var side = new THREE(0, 1, 0).cross(back).normalize(), up = back.clone().cross(side);
  var f = (height / 2) / Math.tan(camera.fov * Math.PI / 360), distance = 0;
  frame.outline.forEach(function (point) {
    var corner = three(point).sub(centre);
    var r = Math.abs(corner.dot(side)), u = Math.abs(corner.dot(up)), b = corner.dot(back);
    distance = Math.max(distance, b + 2 * f * r / free[0], b + 2 * f * u / free[1]);
  });
  distance *= 1.02;
  camera.position.copy(centre).addScaledVector(back, distance);
  camera.near = Math.min(camera.near, 0.01 * distance);
  camera.updateProjectionMatrix();
  viewer.controls.target.copy(centre);
  viewer.controls.update();
  viewer.set_dirty && viewer.set_dirty();
}
"""
SpatialScene.boot = BOOT
