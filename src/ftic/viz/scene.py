"""Seeing a run: the meshcat scene that the replay page and the live viewer draw.

The scene: the robot's visual geometry (its URDF, through Pinocchio); the human force as an arrow
at the interaction frame, ``force_scale·‖f_h‖`` long, coloured by the active mode (AIM green,
PIM blue, SSM red) and hidden when ~0; a mode-coloured halo at the interaction frame; the active
law's position reference ``q_ref`` as a translucent ghost robot, hidden when NaN (SSM); in
replays, the path of the reference's interaction frame. The camera faces the plane of motion of
a planar arm, else looks from three quarters.

:func:`ftic.viz.replay.write_replay` writes one HTML file that plays the run offline;
:mod:`ftic.viz.live` draws the same scene into a meshcat server as a run goes. meshcat is
imported late, so ``import ftic.viz.scene`` is cheap, and a replay page never imports meshcat's
package at all: it is built with meshcat's own scene modules, loaded without the server stack
that the package's ``__init__`` imports (:func:`page_modules`, :class:`PageVisualizer`).

A URDF (and a scenario) is untrusted input, and the page it becomes is opened in a browser, so:

* **Text only.** Scene node names are reduced to ``[A-Za-z0-9_.-]``; the page itself takes
  every string as text (:mod:`ftic.viz.replay`).
* **Mesh folder rule.** A mesh is read only if its real path (symlinks resolved) lies under the
  URDF's folder, one of the robot's ``package_dirs`` (``robot.package_dirs``), a folder of
  ``ROS_PACKAGE_PATH`` or the URDF's own ROS package (:func:`mesh_folders`), names a regular file
  of at most :data:`MESH_MAX_BYTES`, is STL, COLLADA or OBJ and parses as one (COLLADA without a
  DOCTYPE; its images, which a browser would fetch, are removed). Meshes resolve as Pinocchio
  resolves them: ``package://p/x`` as ``<dir>/p/x`` for each package dir, ``file:///x`` as ``/x``,
  relative paths against the package dirs then the URDF's folder. Any other mesh (outside those
  folders, missing, a device or FIFO, too large, corrupt, another URL) is an
  :class:`~ftic.errors.FticWarning` and a grey box in its place; the replay is written anyway. The
  URDF itself is read with entity declarations refused, and its visuals are placed by ftic
  (:class:`VisualGeometry`, as Pinocchio's URDF reader places them, in time linear in their
  number), so Pinocchio never opens a mesh file.

These rules hold for the replay page and the live viewer alike (both draw a ``Scene``); the
mesh files themselves are read by :mod:`ftic.viz.meshes`.
"""

from __future__ import annotations

import importlib
import importlib.util
import io
import math
import os
import re
import sys
import types
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ftic.errors import FticWarning
from ftic.files import read_regular
from ftic.robot.model import Robot
from ftic.viz.meshes import MESH_MAX_BYTES, Mesh, load_mesh, parse_xml
from ftic.viz.server import ViewerError

__all__ = [
    "GHOST_MAX_MESH_BYTES",
    "MESH_MAX_BYTES",
    "MODE_COLORS",
    "MODE_NAMES",
    "PageVisualizer",
    "Scene",
    "frame_indices",
    "page_modules",
]

#: Names and colours (0xRRGGBB) of the mode codes 0, 1, 2 of a log.
MODE_NAMES = ("AIM", "PIM", "SSM")
MODE_COLORS = (0x2CA02C, 0x1F77B4, 0xD62728)
#: With more mesh bytes than this, no ghost robot is drawn by default (it doubles the page).
GHOST_MAX_MESH_BYTES = 2_000_000
#: A URDF larger than this is not read for visual geometry (the robot is then not drawn).
URDF_MAX_BYTES = 16_000_000
PLACEHOLDER_COLOR = 0x8C8C8C  # the grey box drawn for a mesh that is not read
FLOOR_COLOR = 0xC8BFA8  # a warm light grey, unlike any mode's colour or the default grey
#: the reference's ghost robot: a violet that stands out on the floor, the sky and the links
GHOST_COLOR = 0x9B30FF
_FOV = 75.0  # vertical field of view of meshcat's camera [deg]
_Y, _Z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])

#: Properties of each animated node for one state: ``{path: {"position": [...], ...}}``.
State = dict[str, dict[str, Any]]


#: How many folders up from a URDF's folder its ROS package (``package.xml``) is looked for.
PACKAGE_DEPTH = 3


def _warn(message: str) -> None:
    warnings.warn(message, FticWarning, stacklevel=3)


def meshcat_module() -> Any:
    """Import meshcat (late; it imports a zmq module that warns that it is deprecated)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import meshcat.servers.tree
        import meshcat.visualizer
    return meshcat


#: The private package under which :func:`page_modules` loads meshcat's scene modules.
PAGE_PACKAGE = "ftic._meshcat_page"


def page_modules() -> Any:
    """meshcat's modules that build a scene (``geometry``, ``animation``, ``commands``,
    ``path``, ``servers.tree``) without meshcat's package, for the replay page.

    meshcat's ``__init__`` imports its viewer's server and notebook support (zmq, tornado,
    IPython): 0.17 s, twice the rest of writing a page, for nothing a static page uses. These are
    meshcat's own files, unchanged, loaded under a private package whose path is meshcat's folder
    (they import one another relatively), so ``import meshcat`` is never run for a page. If they
    no longer load that way (another meshcat), the whole package is used instead.
    """
    family = sys.modules.get(PAGE_PACKAGE)
    if family is not None:
        return family
    spec = importlib.util.find_spec("meshcat")  # finds the package without running it
    if spec is None or not spec.submodule_search_locations:
        return meshcat_module()
    family = types.ModuleType(PAGE_PACKAGE, "meshcat's scene modules, for replay pages")
    family.__path__ = list(spec.submodule_search_locations)
    family.__file__ = spec.origin  # where meshcat's viewer (its JavaScript) is
    sys.modules[PAGE_PACKAGE] = family
    try:
        for name in ("geometry", "animation", "commands", "path", "servers.tree"):
            importlib.import_module(f"{PAGE_PACKAGE}.{name}")
    except Exception:  # another meshcat's layout: its package, then
        for name in [
            m for m in sys.modules if m == PAGE_PACKAGE or m.startswith(PAGE_PACKAGE + ".")
        ]:
            del sys.modules[name]
        return meshcat_module()
    return family


def family_of(vis: Any) -> Any:
    """The meshcat modules whose objects ``vis`` takes: the page's (:func:`page_modules`) for
    a :class:`PageVisualizer`, meshcat's own for a meshcat ``Visualizer``."""
    return vis.family if isinstance(vis, PageVisualizer) else meshcat_module()


class PageVisualizer:
    """meshcat's ``Visualizer`` for a page: the calls :class:`Scene` and
    :func:`~ftic.viz.replay.write_replay` make (a path per ``vis[...]``, and ``set_object``,
    ``set_transform``, ``set_property``, ``set_animation``, ``static_html``), as meshcat's own
    methods make them, on the modules of :func:`page_modules`."""

    def __init__(self, family: Any, window: Any, path: Any = None) -> None:
        self.family, self.window = family, window
        self.path = family.path.Path(("meshcat",)) if path is None else path

    def __getitem__(self, path: str) -> PageVisualizer:
        return PageVisualizer(self.family, self.window, self.path.append(path))

    def set_object(self, geometry: Any, material: Any = None) -> Any:
        return self.window.send(self.family.commands.SetObject(geometry, material, self.path))

    def set_transform(self, matrix: np.ndarray | None = None) -> Any:
        matrix = np.eye(4) if matrix is None else matrix
        return self.window.send(self.family.commands.SetTransform(matrix, self.path))

    def set_property(self, key: str, value: Any) -> Any:
        return self.window.send(self.family.commands.SetProperty(key, value, self.path))

    def set_animation(self, animation: Any, play: bool = True, repetitions: int = 1) -> Any:
        command = self.family.commands.SetAnimation(animation, play=play, repetitions=repetitions)
        return self.window.send(command)

    def static_html(self) -> str:
        return self.window.get_scene()


def _own_package(folder: Path) -> Path | None:
    """The ROS package a URDF's folder lies in: the nearest folder up from it (itself
    included, at most :data:`PACKAGE_DEPTH` up) that holds a ``package.xml``."""
    for up in [folder, *folder.parents][: PACKAGE_DEPTH + 1]:
        if (up / "package.xml").is_file():
            return up
    return None


def mesh_folders(robot: Robot) -> tuple[list[Path], list[Path]]:
    """Where a robot's meshes are looked for, and the folders they may be read from.

    Looked for: the robot's ``package_dirs`` (its own, then ``robot.package_dirs``), each folder
    of ``ROS_PACKAGE_PATH``, the URDF's folder, and the folder above the URDF's own ROS package
    (the nearest folder up with a ``package.xml``: ``package://<package>/meshes/…`` in the
    standard layout). Read from: those folders, except that the last one is only its package.
    """
    urdf = Path(robot.urdf)
    ros = [Path(d) for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
    named = list(dict.fromkeys([*map(Path, robot.package_dirs), *ros, urdf.parent]))
    roots = [Path(os.path.realpath(d)) for d in named]
    own = _own_package(urdf.parent)
    search = named + ([own.parent] if own is not None and own.parent not in named else [])
    if own is not None:
        roots.append(Path(os.path.realpath(own)))
    return search, list(dict.fromkeys(roots))


class VisualObject:
    """One visual of a link, as Pinocchio's ``GeometryObject`` names its fields: ``name``
    (``<link>_<k>``), the ``parentJoint`` that moves it, its ``placement`` in that joint's
    frame, its ``geometry`` (an hpp-fcl shape; a mesh's stand-in is a unit ``Box``, ``None``
    for a shape ftic does not draw) and ``meshColor`` (RGBA)."""

    __slots__ = ("geometry", "meshColor", "name", "parentJoint", "placement")

    def __init__(
        self, name: str, joint: int, placement: pin.SE3, geometry: Any, color: np.ndarray
    ) -> None:
        self.name, self.parentJoint, self.placement = name, joint, placement
        self.geometry, self.meshColor = geometry, color


class VisualGeometry:
    """A robot's visual objects and their world placements.

    Not Pinocchio's ``GeometryModel``: it keeps an ``ngeoms × ngeoms`` collision-pair matrix,
    resized as each object is added, so 2,000 visuals took 3.3 s to add and 4,000 took 38 s
    (and 20,000 would need a 1.6 GB matrix), where the scene needs only where each object is.
    """

    def __init__(self, objects: list[VisualObject]) -> None:
        self.geometryObjects = objects
        self.ngeoms = len(objects)

    def placements(self, data: pin.Data) -> list[pin.SE3]:
        """Each object's world placement, its joint's ``oMi`` (after forward kinematics) times
        its placement, as ``pin.updateGeometryPlacements`` computes ``oMg``."""
        oMi = list(data.oMi)
        return [oMi[o.parentJoint] * o.placement for o in self.geometryObjects]


#: Pinocchio's colour for a visual without a ``<material>``.
_DEFAULT_COLOR = (0.9, 0.9, 0.9, 1.0)


def _vector(element: ET.Element | None, key: str, count: int, default: str) -> list[float]:
    text = default if element is None else element.get(key, default)
    values = [float(x) for x in text.split()]
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{key}={text[:40]!r} is not {count} finite numbers")
    return values


def _origin(visual: ET.Element) -> pin.SE3:
    origin = visual.find("origin")
    xyz = _vector(origin, "xyz", 3, "0 0 0")
    rpy = _vector(origin, "rpy", 3, "0 0 0")
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))


def _shape(shape: ET.Element | None) -> Any:
    """The hpp-fcl shape of a URDF ``<geometry>``'s first element (``None``: not drawn)."""
    fcl = pin.hppfcl
    if shape is None:
        return None
    if shape.tag == "box":
        return fcl.Box(*_vector(shape, "size", 3, ""))
    if shape.tag == "sphere":
        return fcl.Sphere(_vector(shape, "radius", 1, "")[0])
    if shape.tag in ("cylinder", "capsule"):
        radius, length = _vector(shape, "radius", 1, "")[0], _vector(shape, "length", 1, "")[0]
        return (fcl.Cylinder if shape.tag == "cylinder" else fcl.Capsule)(radius, length)
    if shape.tag == "mesh":
        return fcl.Box(1.0, 1.0, 1.0)  # a stand-in: the mesh itself is read by load_mesh
    return None


def _colors(root: ET.Element) -> dict[str, np.ndarray]:
    """The colours of the robot's named materials, as urdfdom registers them: the robot's own
    ``<material>`` elements, then those of the visuals in file order; the first of a name wins."""
    named: dict[str, np.ndarray] = {}
    visuals = [m for link in root.findall("link") for m in link.iterfind("visual/material")]
    for material in [*root.findall("material"), *visuals]:
        color, name = material.find("color"), material.get("name")
        if name and color is not None and name not in named:
            named[name] = np.array(_vector(color, "rgba", 4, ""))
    return named


def _color(visual: ET.Element, named: Mapping[str, np.ndarray]) -> np.ndarray:
    """A visual's colour: its material's by name (the first of that name wins), else its own, else
    Pinocchio's default (an unknown name without a colour)."""
    material = visual.find("material")
    if material is None:
        return np.array(_DEFAULT_COLOR)
    if material.get("name") in named:
        return named[str(material.get("name"))]
    color = material.find("color")
    return np.array(_DEFAULT_COLOR if color is None else _vector(color, "rgba", 4, ""))


def _link_order(root: ET.Element) -> list[ET.Element]:
    """The links in the order Pinocchio's URDF reader visits them: depth first from the root,
    a link's children in the order of their joints' names (urdfdom keeps joints sorted)."""
    links = {str(link.get("name")): link for link in root.findall("link")}
    children: dict[str, list[tuple[str, str]]] = {}
    has_parent = set()
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue
        pair = (str(joint.get("name")), str(child.get("link")))
        children.setdefault(str(parent.get("link")), []).append(pair)
        has_parent.add(pair[1])
    order, stack = [], [n for n in links if n not in has_parent][::-1]
    seen: set[str] = set()
    while stack:
        name = stack.pop()
        if name in seen or name not in links:
            continue
        seen.add(name)
        order.append(links[name])
        stack += [child for _, child in sorted(children.get(name, []), reverse=True)]
    return order


def _visual_objects(
    robot: Robot, root: ET.Element, load: Any
) -> tuple[list[VisualObject], list[Mesh | None]]:
    """Each visual of each link (:func:`_link_order`), placed on its link's body frame, and its
    mesh (``load(filename, scale, link)``; ``None`` for a primitive)."""
    model, named = robot.model, _colors(root)
    frames: dict[str, int] = {}
    for i, f in enumerate(model.frames):
        if f.type == pin.FrameType.BODY:
            frames.setdefault(f.name, i)
    objects: list[VisualObject] = []
    meshes: list[Mesh | None] = []
    for link in _link_order(root):
        name = str(link.get("name"))
        visuals = link.findall("visual")
        if not visuals:
            continue
        if name not in frames:
            raise ValueError(f"link {name[:100]!r} is not a frame of the robot")
        frame = model.frames[frames[name]]
        for k, visual in enumerate(visuals):
            geometry = visual.find("geometry")
            shape = next(iter(geometry), None) if geometry is not None else None
            placement = frame.placement * _origin(visual)
            obj = VisualObject(
                f"{name}_{k}", frame.parentJoint, placement, _shape(shape), _color(visual, named)
            )
            objects.append(obj)
            is_mesh = shape is not None and shape.tag == "mesh"
            meshes.append(
                load(shape.get("filename", ""), shape.get("scale"), name)
                if is_mesh and shape is not None
                else None
            )
    return objects, meshes


def _visual_geometry(robot: Robot) -> tuple[VisualGeometry, list[Mesh | None]]:
    """The robot's visual geometry, and for each object its mesh (``None``: a primitive).

    The URDF is read (entities refused), each visual mesh checked and read by
    :func:`load_mesh`, and each visual placed on its link's frame of ``robot.model`` as
    Pinocchio's URDF reader places it (:class:`VisualGeometry`: in time linear in the number
    of visuals; no file is opened but the URDF and the checked meshes).
    """
    urdf = Path(robot.urdf)
    try:
        root = parse_xml(
            read_regular(Path(os.path.realpath(urdf)), URDF_MAX_BYTES, nofollow=True), "the URDF"
        )
    except (OSError, ValueError) as exc:
        _warn(f"cannot read the visual geometry of {str(urdf)!r} ({exc}); robot not drawn")
        return VisualGeometry([]), []
    search, roots = mesh_folders(robot)

    def load(filename: str, scale: str | None, link: str) -> Mesh:
        return load_mesh(filename, scale, link, search, roots)

    try:
        objects, meshes = _visual_objects(robot, root, load)
    except (ValueError, RuntimeError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:200]
        _warn(
            f"cannot build the visual geometry of {str(urdf)!r} ({first}); the robot is not drawn"
        )
        return VisualGeometry([]), []
    return VisualGeometry(objects), meshes


def frame_indices(t: np.ndarray, fps: float) -> np.ndarray:
    """Rows of a log to draw: the first tick at or after each ``t[0] + k/fps``.

    Args:
        t: tick times [s], increasing.
        fps: frames per second of simulated time, > 0.

    Returns:
        ``floor((t[-1] - t[0])·fps) + 1`` row indices (fewer if ticks are sparser than frames).
    """
    t = np.asarray(t, dtype=float)
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps must be finite and > 0, got {fps}")
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    k = np.arange(math.floor((t[-1] - t[0]) * fps + 1e-9) + 1)
    return np.unique(np.searchsorted(t, t[0] + k / fps - 1e-9))


def _placed(geometry: Any, matrix: np.ndarray) -> Any:
    """Give a meshcat geometry a fixed transform (meshcat sends it row-major: transpose it)."""
    geometry.intrinsic_transform = lambda: np.asarray(matrix, dtype=float).T
    return geometry


def _geometry(obj: Any, mesh: Mesh | None, mg: Any) -> Any | None:
    """The meshcat geometry of a Pinocchio geometry object, or ``None`` if unsupported.

    ``mesh``: the checked mesh of the object (whose Pinocchio geometry is a stand-in box);
    ``mg``: the ``geometry`` module of the visualizer it is for (:func:`family_of`).
    """
    if mesh is not None:
        if mesh.data is None:
            return None
        scale = np.diag([*mesh.scale, 1.0])
        if isinstance(mesh.data, bytes):  # STL
            geometry = mg.StlMeshGeometry.from_stream(io.BytesIO(mesh.data))
        else:
            geometry = mg.MeshGeometry(mesh.data, mesh.fmt)
        lower = geometry.lower  # meshcat's "_meshfile" type is deprecated in its own viewer
        geometry.lower = lambda data: {**lower(data), "type": "_meshfile_geometry"}
        return _placed(geometry, scale)
    g, kind = obj.geometry, type(obj.geometry).__name__
    z_to_y = pin.SE3(pin.utils.rotate("x", np.pi / 2), np.zeros(3)).homogeneous
    if kind == "Box":
        return mg.Box(list(2 * np.asarray(g.halfSide)))
    if kind == "Sphere":
        return mg.Sphere(float(g.radius))
    if kind in ("Cylinder", "Capsule"):  # meshcat's cylinders are along y, hpp-fcl's along z
        extra = 2 * g.radius if kind == "Capsule" else 0.0
        return _placed(mg.Cylinder(2 * g.halfLength + extra, float(g.radius)), z_to_y)
    if kind == "Cone":
        return _placed(mg.Cylinder(2 * g.halfLength, 0, 0, float(g.radius)), z_to_y)
    return None


def _collada_object(text: str, scale: tuple[float, float, float], mg: Any) -> Any:
    """A COLLADA mesh as meshcat's ``_meshfile_object``: drawn with the file's own materials
    (its colours), through meshcat's Collada loader. Images were removed (:func:`_clean_dae`),
    and no resource is given, so nothing is fetched."""

    class ColladaObject(mg.Object):
        def lower(self) -> dict[str, Any]:
            matrix = np.diag([*scale, 1.0]).T.flatten()  # column-major, as three.js reads it
            return {
                "metadata": {"version": 4.5, "type": "Object"},
                "geometries": [],
                "materials": [],
                "object": {
                    "uuid": self.uuid,
                    "type": "_meshfile_object",
                    "format": "dae",
                    "data": text,
                    "resources": {},
                    "matrix": [float(x) for x in matrix],
                },
            }

    return ColladaObject(None, None)


def _node_name(index: int, name: str) -> str:
    """A scene node's name: the object's index and name, reduced to ``[A-Za-z0-9_.-]``."""
    return f"{index:02d}_{re.sub(r'[^A-Za-z0-9_.-]', '_', name)[:80]}"


def _pose(m: pin.SE3) -> dict[str, list[float]]:
    return {  # tolist(): the same Python floats as float() of each, in half the time
        "position": m.translation.tolist(),
        "quaternion": pin.Quaternion(m.rotation).coeffs().tolist(),
    }


class Scene:
    """The objects drawn for a robot, and the node properties for one state of a run."""

    def __init__(self, robot: Robot, force_scale: float | None, ghost: bool | None) -> None:
        self.robot, self.model = robot, robot.model
        self.data = self.model.createData()
        self.geom, self.meshes = _visual_geometry(robot)
        objs = self.geom.geometryObjects
        self.nodes = [_node_name(i, o.name) for i, o in enumerate(objs)]
        # the paths :meth:`state` writes, made once (it runs for every frame of a replay)
        self._robot_paths = [f"robot/{n}" for n in self.nodes]
        self._ghost_paths = [f"ghost/{n}" for n in self.nodes]
        self._mode_paths = [
            (m, f"{part}/{name}")
            for m, name in enumerate(MODE_NAMES)
            for part in ("force/shaft", "force/head", "mode")
        ]
        samples = self.samples()
        self.reach = max(float(np.linalg.norm(samples, axis=1).max()), 0.05)
        # the floor: at the base, or below the lowest point the robot reaches (at rest and over
        # its sampled workspace), so that no link of a run sinks into it
        low = float(samples[:, 2].min())
        self.floor = min(0.0, low) - (0.05 * self.reach if low < -1e-9 else 0.0)
        self.force_scale = 0.5 * self.reach / 20 if force_scale is None else float(force_scale)
        size = sum(m.size for m in self.meshes if m is not None)
        self.ghost = size <= GHOST_MAX_MESH_BYTES if ghost is None else ghost

    def positions(self, q: np.ndarray) -> np.ndarray:
        """World positions of the joints and (last) the interaction frame at ``q``."""
        pin.forwardKinematics(self.model, self.data, q)
        tip = pin.updateFramePlacement(self.model, self.data, self.robot.frame_id).translation
        return np.array([*(m.translation for m in self.data.oMi), tip])

    def samples(self, n: int = 64) -> np.ndarray:
        """:meth:`positions` at the neutral and ``n`` random configurations (seeded)."""
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
        rng = np.random.default_rng(0)
        qs = [pin.neutral(self.model), *(rng.uniform(lo, hi) for _ in range(n))]
        return np.vstack([self.positions(q) for q in qs])

    def load(self, vis: Any) -> None:
        """Send every object."""
        mg = family_of(vis).geometry
        objs = self.geom.geometryObjects
        for node, obj, mesh in zip(self.nodes, objs, self.meshes, strict=True):
            geometry = _geometry(obj, mesh, mg)
            rgba = np.clip(np.asarray(obj.meshColor, dtype=float), 0, 1)
            if geometry is None:  # a rejected mesh (warned about) or an unknown shape: a grey box
                if mesh is None:
                    _warn(f"geometry {obj.name[:100]!r} is drawn as a grey box: unsupported shape")
                geometry = mg.Box([max(0.05 * self.reach, 0.02)] * 3)
                rgba = np.array([*(((PLACEHOLDER_COLOR >> s) & 255) / 255 for s in (16, 8, 0)), 1])
            color = int.from_bytes(bytes(round(255 * c) for c in rgba[:3]), "big")
            if mesh is not None and mesh.fmt == "dae" and isinstance(mesh.data, str):
                # the file's own colours (a URDF rarely gives a .dae a <material>)
                vis["robot"][node].set_object(_collada_object(mesh.data, mesh.scale, mg))
            else:
                vis["robot"][node].set_object(
                    geometry, mg.MeshPhongMaterial(color=color, opacity=rgba[3])
                )
            if self.ghost:
                ghost = mg.MeshPhongMaterial(color=GHOST_COLOR, opacity=0.45, depthWrite=False)
                vis["ghost"][node].set_object(geometry, ghost)
        s = self.reach
        # a floor under the robot: meshcat's grid fades out near the camera in software rendering
        floor = _placed(
            mg.Box([6 * s, 6 * s, 0.002 * s]),
            pin.SE3(np.eye(3), np.array([0.0, 0.0, self.floor - 0.001 * s])).homogeneous,
        )
        vis["floor"].set_object(floor, mg.MeshLambertMaterial(color=FLOOR_COLOR))
        head = _placed(
            mg.Cylinder(0.06 * s, 0, 0, 0.02 * s), pin.SE3(np.eye(3), 0.03 * s * _Y).homogeneous
        )
        for name, color in zip(MODE_NAMES, MODE_COLORS, strict=True):
            paint = mg.MeshPhongMaterial(color=color)
            vis["force/shaft"][name].set_object(mg.Cylinder(1.0, 0.008 * s), paint)
            vis["force/head"][name].set_object(head, paint)
            halo = mg.MeshPhongMaterial(color=color, opacity=0.45, depthWrite=False)
            vis["mode"][name].set_object(mg.Sphere(0.035 * s), halo)

    def state(
        self, q: np.ndarray, f: np.ndarray | None, mode: int, q_ref: np.ndarray | None
    ) -> State:
        """Node properties for the robot at ``q``, force ``f`` (world), ``mode``, ``q_ref``."""
        out: State = {}
        pin.forwardKinematics(self.model, self.data, q)
        placed = self.geom.placements(self.data)
        out.update({p: _pose(m) for p, m in zip(self._robot_paths, placed, strict=True)})
        tip = pin.updateFramePlacement(
            self.model, self.data, self.robot.frame_id
        ).translation.copy()
        if self.ghost:
            ok = (
                q_ref is not None
                and np.shape(q_ref) == np.shape(q)
                and bool(np.isfinite(q_ref).all())
            )
            if ok:  # else the ghost stays hidden where the robot is
                pin.forwardKinematics(self.model, self.data, q_ref)
                placed = self.geom.placements(self.data)
            out["ghost"] = {"visible": ok}
            out.update({p: _pose(m) for p, m in zip(self._ghost_paths, placed, strict=True)})
        f = np.zeros(3) if f is None else np.nan_to_num(np.asarray(f, dtype=float)[:3])
        norm = float(np.linalg.norm(f))
        length = self.force_scale * norm
        rot = pin.Quaternion.FromTwoVectors(_Y, f / norm).matrix() if norm > 0 else np.eye(3)
        out["force"] = {**_pose(pin.SE3(rot, tip)), "visible": length >= 0.002 * self.reach}
        out["force/shaft"] = {
            "position": [0.0, length / 2, 0.0],
            "scale": [1.0, max(length, 1e-6), 1.0],
        }
        out["force/head"] = {"position": [0.0, length, 0.0]}
        out["mode"] = {"position": tip.tolist()}
        mode = int(mode)
        for m, path in self._mode_paths:
            out[path] = {"visible": m == mode}
        return out

    def camera(
        self, vis: Any, points: np.ndarray, aspect: float = 1.5, elevation: float = 0.0
    ) -> None:
        """Frame ``points``, looking along the normal of their plane if they are coplanar,
        from at least ``elevation`` degrees above the horizontal (looking down on them)."""
        centre = (points.min(axis=0) + points.max(axis=0)) / 2
        _, sv, vt = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)
        n = vt[-1]
        planar = len(sv) == 3 and sv[0] > 0 and sv[2] <= 1e-3 * sv[0] and abs(n[2]) < 0.9
        if planar:  # from -y (x to the right) if the plane allows, else from +x
            d = n * (np.sign(-n[1]) if abs(n[1]) > 1e-3 else np.sign(n[0]))
        else:
            d = np.array([1.0, -1.2, 0.7]) / np.linalg.norm([1.0, -1.2, 0.7])
        face, flat = d, np.array([d[0], d[1], 0.0])
        low = math.radians(elevation)
        if math.asin(min(max(d[2], -1.0), 1.0)) < low and np.linalg.norm(flat) > 1e-9:
            d = math.cos(low) * flat / np.linalg.norm(flat) + math.sin(low) * _Z
        right = np.cross(-d, _Z) / np.linalg.norm(np.cross(-d, _Z))
        rel, tan = points - centre, math.tan(math.radians(_FOV) / 2)
        half_w, half_h = np.abs(rel @ right).max(), np.abs(rel @ np.cross(right, -d)).max()
        depth = np.abs(rel @ d).max()
        off = d * (1.15 * max(half_h / tan, half_w / (tan * aspect), 0.1) + depth)
        # meshcat 0.3's orbit controls look at the world origin: move the scene there instead.
        shift = pin.SE3(np.eye(3), -centre).homogeneous
        vis["/meshcat"].set_transform(shift)
        vis["/Axes"].set_transform(shift)
        if planar:  # the grid as graph paper behind the plane of motion
            behind = -face * (np.abs(rel @ face).max() + 0.15 * self.reach)
            shift = pin.SE3(pin.Quaternion.FromTwoVectors(_Z, face).matrix(), behind).homogeneous
        vis["/Grid"].set_transform(shift)
        vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
        vis["/Background"].set_property("bottom_color", [0.72, 0.75, 0.8])
        vis["/Cameras/default/rotated/<object>"].set_property("position", [off[0], off[2], -off[1]])


def log_arrays(robot: Robot, log: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The arrays of a log that the viewer uses, checked against the robot."""
    keys = set(log.keys())
    if not {"t", "q"} <= keys:
        raise ViewerError(f"the log has no {'t' if 't' not in keys else 'q'!r} array")
    t, q = np.asarray(log["t"], dtype=float), np.asarray(log["q"], dtype=float)
    if len(t) == 0 or q.shape != (len(t), robot.nq):
        raise ViewerError(
            f"log q has shape {q.shape}, expected ({len(t)}, {robot.nq}) for {robot.name}"
        )
    n = len(t)
    return {
        "t": t,
        "q": q,
        "f_h": np.asarray(log["f_h"], dtype=float)[:, :3] if "f_h" in keys else np.zeros((n, 3)),
        "mode": np.asarray(log["mode"], dtype=int) if "mode" in keys else np.zeros(n, dtype=int),
        "q_ref": np.asarray(log["q_ref"], dtype=float)
        if "q_ref" in keys
        else np.full(q.shape, np.nan),
    }


def fit_force_scale(scene: Scene, f: np.ndarray) -> None:
    """Make the largest force in ``f`` half the robot's reach long."""
    top = float(np.linalg.norm(f, axis=1).max())
    if top > 0:
        scene.force_scale = 0.5 * scene.reach / top


def reference_path(
    scene: Scene, arrays: Mapping[str, np.ndarray], idx: np.ndarray, vis: Any = None
) -> Any:
    """Line segments along the reference's interaction frame, coloured by mode, or ``None``;
    built for ``vis`` (default: a meshcat ``Visualizer``)."""
    mg = meshcat_module().geometry if vis is None else family_of(vis).geometry
    q_ref, mode = arrays["q_ref"], arrays["mode"]
    if q_ref.shape[1:] != (scene.robot.nq,):
        return None
    pts, cols, prev = [], [], None
    for i in idx:
        if not np.isfinite(q_ref[i]).all():
            prev = None
            continue
        p, m = scene.positions(q_ref[i])[-1], int(mode[i])
        if prev is not None and prev[1] == m:
            c = [((MODE_COLORS[m % 3] >> s) & 255) / 255 for s in (16, 8, 0)]
            pts += [prev[0], p]
            cols += [c, c]
        prev = (p, m)
    if not pts:
        return None
    geometry = mg.PointsGeometry(np.array(pts, np.float32).T, color=np.array(cols, np.float32).T)
    return mg.LineSegments(geometry, mg.LineBasicMaterial(vertexColors=True))
