"""Seeing a run: a self-contained meshcat replay page and a live meshcat viewer.

The scene: the robot's visual geometry (its URDF, through Pinocchio); the human force as an arrow
at the interaction frame, ``force_scale·‖f_h‖`` long, coloured by the active mode (AIM green,
PIM blue, SSM red) and hidden when ~0; a mode-coloured halo at the interaction frame; the active
law's position reference ``q_ref`` as a translucent ghost robot, hidden when NaN (SSM); in
replays, the path of the reference's interaction frame. The camera faces the plane of motion of
a planar arm, else looks from three quarters.

:func:`write_replay` writes one HTML file that plays the run offline (meshcat's JavaScript is
inlined, nothing is fetched); ``replay.html#t=5`` opens it paused at t = 5 s.
:class:`LiveViewer` draws states into a meshcat server as they come; :func:`replay_live` plays a
finished log in one. meshcat is imported late, so ``import ftic.viz`` is cheap.
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import math
import socket
import time
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

import numpy as np
import pinocchio as pin

from .errors import FticError
from .robot import Robot
from .simulation import write_atomic

__all__ = [
    "MODE_COLORS",
    "MODE_NAMES",
    "LiveViewer",
    "ViewerError",
    "frame_indices",
    "replay_live",
    "static_visualizer",
    "write_replay",
]

#: Names and colours (0xRRGGBB) of the mode codes 0, 1, 2 of a log.
MODE_NAMES = ("AIM", "PIM", "SSM")
MODE_COLORS = (0x2CA02C, 0x1F77B4, 0xD62728)
#: With more mesh bytes than this, no ghost robot is drawn by default (it doubles the page).
GHOST_MAX_MESH_BYTES = 2_000_000
_FOV = 75.0  # vertical field of view of meshcat's camera [deg]
_Y, _Z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])

#: Properties of each animated node for one state: ``{path: {"position": [...], ...}}``.
State = dict[str, dict[str, Any]]


class ViewerError(FticError, RuntimeError):
    """The viewer cannot be started, reached or fed (no server, bad log)."""


def _meshcat() -> Any:
    """Import meshcat (late; it imports a zmq module that warns that it is deprecated)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import meshcat.servers.tree
        import meshcat.visualizer
    return meshcat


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


def static_visualizer() -> Any:
    """A meshcat ``Visualizer`` that records into memory instead of talking to a server.

    Its ``static_html()`` is one self-contained page: meshcat's JavaScript and the scene inlined,
    the scene decoded synchronously while the page loads (no ``fetch``).
    """
    return _meshcat().Visualizer(window=_Recorder())


class _Recorder:
    """Stand-in for meshcat's ``ViewerWindow``: keeps the scene tree as meshcat's server does."""

    def __init__(self) -> None:
        self.tree = _meshcat().servers.tree.SceneTree()
        self.animation: bytes | None = None
        self.hud: dict[str, Any] | None = None
        self.web_url = ""

    def send(self, command: Any) -> None:
        import umsgpack

        tree = _meshcat().servers.tree
        data = command.lower()
        packed = umsgpack.packb(data, force_float_precision="single")
        path = [p for p in data["path"].split("/") if p]
        if data["type"] == "set_animation":
            self.animation = packed
        elif data["type"] == "delete":
            if path:
                tree.find_node(self.tree, path[:-1]).pop(path[-1], None)
            else:
                self.tree = tree.SceneTree()
        else:
            node = tree.find_node(self.tree, path)
            if data["type"] == "set_object":
                node.object, node.properties = packed, []
            elif data["type"] == "set_transform":
                node.transform = packed
            elif data["type"] == "set_property":
                node.properties.append(packed)

    def get_scene(self) -> str:
        cmds: list[bytes] = []
        for node in _meshcat().servers.tree.walk(self.tree):
            cmds += [node.object] if node.object is not None else []
            cmds += [*node.properties, *([node.transform] if node.transform is not None else [])]
        cmds += [self.animation] if self.animation is not None else []
        return _page([base64.b64encode(c).decode("ascii") for c in cmds], self.hud)


_HUD_JS = """(function (hud) {
  var el = document.getElementById("ftic-hud"), a = viewer.animator;
  var m = /[#&]t=([0-9.]+)/.exec(location.hash);
  if (m) { var t = parseFloat(m[1]); a.play(); a.seek(t); a.pause(); a.display_progress(t); }
  function hex(c) { return "#" + ("00000" + c.toString(16)).slice(-6); }
  function draw() {
    var t = a.time + hud.t0, k = 0, html = hud.title + " &nbsp; t = " + t.toFixed(2) + " s &nbsp;";
    while (k + 1 < hud.switches.length && hud.switches[k + 1][0] <= t + 1e-9) k++;
    for (var i = 0; i < hud.names.length; i++) {
      var on = hud.switches.length > 0 && hud.switches[k][1] === i;
      html += "<span style='color:" + hex(hud.colors[i]) + ";opacity:" + (on ? 1 : 0.5) + "'>" +
        "&#9632; " + (on ? "<b>" + hud.names[i] + "</b>" : hud.names[i]) + "</span> ";
    }
    el.innerHTML = html;
    requestAnimationFrame(draw);
  }
  draw();
  document.title = hud.title + " - ftic replay";
})"""


def _page(cmds: list[str], hud: Mapping[str, Any] | None) -> str:
    """meshcat's static page, its commands decoded synchronously, with an optional HUD."""
    js = (Path(_meshcat().__file__).parent / "viewer/dist/main.min.js").read_text("utf-8")
    hud_div = hud_js = ""
    if hud is not None:
        hud_div = (
            '<div id="ftic-hud" style="position:absolute;left:10px;bottom:10px;padding:6px 10px;'
            'font:15px sans-serif;color:#fff;background:rgba(0,0,0,0.6);border-radius:4px"></div>'
        )
        hud_js = f"{_HUD_JS}({json.dumps(hud)});"
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>MeshCat</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</head>
<body>
<div id="meshcat-pane"></div>
{hud_div}
<script>{js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function (cmds) {{
  for (var i = 0; i < cmds.length; i++) {{
    var s = atob(cmds[i]), b = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) b[j] = s.charCodeAt(j);
    viewer.handle_command_bytearray(b);
  }}
}})({json.dumps(cmds)});
{hud_js}
</script>
</body>
</html>
"""


def _placed(geometry: Any, matrix: np.ndarray) -> Any:
    """Give a meshcat geometry a fixed transform (meshcat sends it row-major: transpose it)."""
    geometry.intrinsic_transform = lambda: np.asarray(matrix, dtype=float).T
    return geometry


def _geometry(obj: Any) -> Any | None:
    """The meshcat geometry of a Pinocchio geometry object, or ``None`` if unsupported."""
    mg = _meshcat().geometry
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
    path = Path(obj.meshPath) if obj.meshPath else None
    ext = path.suffix.lower() if path is not None and path.is_file() else ""
    scale = np.diag([*np.asarray(obj.meshScale, dtype=float), 1.0])
    if ext == ".stl":
        return _placed(mg.StlMeshGeometry.from_file(str(path)), scale)
    if ext in (".dae", ".obj"):
        mesh = mg.MeshGeometry(Path(obj.meshPath).read_text("utf-8", "replace"), ext[1:])
        lower = mesh.lower  # meshcat's "_meshfile" type is deprecated in its own viewer
        mesh.lower = lambda data: {**lower(data), "type": "_meshfile_geometry"}
        return _placed(mesh, scale)
    return None


def _pose(m: pin.SE3) -> dict[str, list[float]]:
    return {
        "position": [*map(float, m.translation)],
        "quaternion": [*map(float, pin.Quaternion(m.rotation).coeffs())],
    }


class _Scene:
    """The objects drawn for a robot, and the node properties for one state of a run."""

    def __init__(self, robot: Robot, force_scale: float | None, ghost: bool | None) -> None:
        self.robot, self.model = robot, robot.model
        self.data = self.model.createData()
        self.geom = pin.buildGeomFromUrdf(
            self.model,
            str(robot.urdf),
            pin.GeometryType.VISUAL,
            package_dirs=list(robot.package_dirs),
        )
        self.gdata = pin.GeometryData(self.geom)
        objs = self.geom.geometryObjects
        self.nodes = [f"{i:02d}_{o.name.replace('/', '_')}" for i, o in enumerate(objs)]
        self.reach = max(float(np.linalg.norm(self.samples(), axis=1).max()), 0.05)
        self.force_scale = 0.5 * self.reach / 20 if force_scale is None else float(force_scale)
        size = sum(Path(o.meshPath).stat().st_size for o in objs if Path(o.meshPath).is_file())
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
        mg = _meshcat().geometry
        for node, obj in zip(self.nodes, self.geom.geometryObjects, strict=True):
            geometry = _geometry(obj)
            if geometry is None:
                warnings.warn(f"ftic.viz: cannot draw geometry {obj.name!r}", stacklevel=3)
                continue
            rgba = np.clip(np.asarray(obj.meshColor, dtype=float), 0, 1)
            color = int.from_bytes(bytes(round(255 * c) for c in rgba[:3]), "big")
            vis["robot"][node].set_object(
                geometry, mg.MeshPhongMaterial(color=color, opacity=rgba[3])
            )
            if self.ghost:
                ghost = mg.MeshPhongMaterial(color=0xFFFFFF, opacity=0.3, depthWrite=False)
                vis["ghost"][node].set_object(geometry, ghost)
        s = self.reach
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
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
        out.update(
            {f"robot/{n}": _pose(m) for n, m in zip(self.nodes, self.gdata.oMg, strict=True)}
        )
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
                pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
            out["ghost"] = {"visible": ok}
            out.update(
                {f"ghost/{n}": _pose(m) for n, m in zip(self.nodes, self.gdata.oMg, strict=True)}
            )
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
        out["mode"] = {"position": [*map(float, tip)]}
        for m, name in enumerate(MODE_NAMES):
            for part in ("force/shaft", "force/head", "mode"):
                out[f"{part}/{name}"] = {"visible": m == int(mode)}
        return out

    def camera(self, vis: Any, points: np.ndarray, aspect: float = 1.5) -> None:
        """Frame ``points``, looking along the normal of their plane if they are coplanar."""
        centre = (points.min(axis=0) + points.max(axis=0)) / 2
        _, sv, vt = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)
        n = vt[-1]
        planar = len(sv) == 3 and sv[0] > 0 and sv[2] <= 1e-3 * sv[0] and abs(n[2]) < 0.9
        if planar:  # from -y (x to the right) if the plane allows, else from +x
            d = n * (np.sign(-n[1]) if abs(n[1]) > 1e-3 else np.sign(n[0]))
        else:
            d = np.array([1.0, -1.2, 0.7]) / np.linalg.norm([1.0, -1.2, 0.7])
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
            behind = -d * (depth + 0.15 * self.reach)
            shift = pin.SE3(pin.Quaternion.FromTwoVectors(_Z, d).matrix(), behind).homogeneous
        vis["/Grid"].set_transform(shift)
        vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
        vis["/Background"].set_property("bottom_color", [0.72, 0.75, 0.8])
        vis["/Cameras/default/rotated/<object>"].set_property("position", [off[0], off[2], -off[1]])


def _log_arrays(robot: Robot, log: Mapping[str, Any]) -> dict[str, np.ndarray]:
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


def _fit_force_scale(scene: _Scene, f: np.ndarray) -> None:
    """Make the largest force in ``f`` half the robot's reach long."""
    top = float(np.linalg.norm(f, axis=1).max())
    if top > 0:
        scene.force_scale = 0.5 * scene.reach / top


def _reference_path(scene: _Scene, arrays: Mapping[str, np.ndarray], idx: np.ndarray) -> Any:
    """Line segments along the reference's interaction frame, coloured by mode, or ``None``."""
    mg = _meshcat().geometry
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


def _animation(vis: Any, states: list[State], frames: list[float], fps: float) -> Any:
    """A meshcat ``Animation`` of per-frame states (boolean tracks keep only their changes)."""
    ma = _meshcat().animation
    anim = ma.Animation(default_framerate=fps)
    kinds = {"position": "vector3", "scale": "vector3", "quaternion": "quaternion"}
    last = len(states) - 1
    for path, props in states[0].items():
        tracks = {}
        for prop in props:
            values = [s[path][prop] for s in states]
            keep = list(range(len(values)))
            if prop == "visible":
                keep = [k for k in keep if k in (0, last) or values[k] != values[k - 1]]
            kind = kinds.get(prop, "boolean")
            tracks[prop] = ma.AnimationTrack(
                prop, kind, [frames[k] for k in keep], [values[k] for k in keep]
            )
        anim.clips[vis[path].path] = ma.AnimationClip(tracks=tracks, fps=fps)
    return anim


def write_replay(
    path: str | Path,
    robot: Robot,
    log: Mapping[str, Any],
    fps: float = 30,
    *,
    force_scale: float | None = None,
    ghost: bool | None = None,
    title: str | None = None,
) -> Path:
    """Write one self-contained HTML page that replays a run, with meshcat's animation controls.

    Args:
        path: the file to write (``replay.html``); replaced atomically.
        robot: the robot of the run.
        log: the run's arrays (``np.load("log.npz")``, a dict…): ``t``, ``q`` and, if present,
            ``f_h``, ``mode``, ``q_ref``.
        fps: at most this many frames per second of simulated time.
        force_scale: arrow length per newton [m/N]; default: the largest force is half the reach.
        ghost: draw ``q_ref`` as a ghost robot; default: unless the meshes are large.
        title: shown in the page's corner; default: the robot's name.

    Returns:
        The path written.

    Raises:
        ViewerError: the log lacks ``t`` or ``q``, is empty, or does not fit the robot.
    """
    arrays = _log_arrays(robot, log)
    t, idx = arrays["t"], frame_indices(arrays["t"], fps)
    scene = _Scene(robot, force_scale, ghost)
    f = arrays["f_h"][idx]
    if force_scale is None:
        _fit_force_scale(scene, f)
    vis = static_visualizer()
    scene.load(vis)
    states = [
        scene.state(arrays["q"][i], arrays["f_h"][i], arrays["mode"][i], arrays["q_ref"][i])
        for i in idx
    ]
    tips = np.array([scene.positions(arrays["q"][i]) for i in idx])
    scene.camera(vis, np.vstack([*tips, tips[:, -1] + scene.force_scale * f]))
    trace = _reference_path(scene, arrays, idx)
    if trace is not None:
        vis["reference_path"].set_object(trace)
    vis.set_animation(_animation(vis, states, [float((t[i] - t[0]) * fps) for i in idx], fps))
    mode = arrays["mode"][idx]
    vis.window.hud = {
        "title": title or robot.name,
        "t0": float(t[0]),
        "names": MODE_NAMES,
        "colors": MODE_COLORS,
        "switches": [
            [float(t[idx[k]]), int(mode[k])] for k in [0, *(np.flatnonzero(np.diff(mode)) + 1)]
        ],
    }
    out = Path(path)
    write_atomic(out, vis.static_html().encode("utf-8"))
    return out


def _probe(zmq_url: str, timeout: float) -> str:
    """The web URL of the meshcat server at ``zmq_url``; :class:`ViewerError` if none answers."""
    import zmq

    url = urlparse(zmq_url)
    if url.scheme == "tcp":  # fail fast on a closed port
        try:
            socket.create_connection((url.hostname or "", url.port or 0), timeout).close()
        except (OSError, ValueError) as exc:
            raise ViewerError(f"no meshcat server at {zmq_url} ({exc})") from None
    sock: Any = zmq.Context.instance().socket(zmq.REQ)
    for opt in (zmq.RCVTIMEO, zmq.SNDTIMEO):
        sock.setsockopt(opt, int(timeout * 1000))
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        return str(sock.recv().decode("utf-8"))
    except zmq.ZMQError as exc:
        raise ViewerError(f"no meshcat server answers at {zmq_url} ({exc})") from None
    finally:
        sock.close(linger=0)


class LiveViewer:
    """Draw states of a robot into a meshcat server, paced to a multiple of real time.

    Args:
        robot: the robot to draw.
        zmq_url: a running meshcat server (``tcp://127.0.0.1:6000``); default: start one on
            localhost (meshcat moves to the next port if one is taken).
        rate: simulated seconds per wall-clock second; ``math.inf``: no pacing.
        fps: at most this many frames per simulated second; other updates return at once.
        force_scale: arrow length per newton [m/N]; default: 20 N is half the robot's reach.
        ghost: draw ``q_ref`` as a ghost robot; default: unless the meshes are large.
        timeout: seconds to wait for an answer of the server.

    Raises:
        ViewerError: the server cannot be started, or does not answer within ``timeout``.
    """

    def __init__(
        self,
        robot: Robot,
        zmq_url: str | None = None,
        rate: float = 1.0,
        *,
        fps: float = 30.0,
        force_scale: float | None = None,
        ghost: bool | None = None,
        timeout: float = 2.0,
    ) -> None:
        import zmq

        meshcat = _meshcat()
        if not rate > 0:
            raise ValueError(f"rate must be > 0, got {rate}")
        if zmq_url is None:
            try:
                with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL
                    self.vis = meshcat.Visualizer()
            except (RuntimeError, zmq.ZMQError) as exc:
                raise ViewerError(f"cannot start a meshcat server: {exc}") from None
        else:  # meshcat's own connection blocks forever on a silent URL (and leaks a socket)
            window = meshcat.visualizer.ViewerWindow.__new__(meshcat.visualizer.ViewerWindow)
            window.server_proc, window.zmq_url = None, zmq_url
            window.web_url = _probe(zmq_url, timeout)
            window.connect_zmq()
            self.vis = meshcat.Visualizer(window=window)
        self.vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(max(timeout, 5.0) * 1000))
        self.zmq_url: str = self.vis.window.zmq_url
        self.rate, self.fps = float(rate), float(fps)
        self.scene = _Scene(robot, force_scale, ghost)
        self._sent: State = {}
        self._start: tuple[float, float] | None = None
        self._slot = -1
        self._send(self.vis.delete)
        self._send(lambda: self.scene.load(self.vis))
        self._send(lambda: self.scene.camera(self.vis, self.scene.samples()))

    def _send(self, action: Callable[[], Any]) -> None:
        import zmq

        try:
            action()
        except zmq.ZMQError as exc:
            raise ViewerError(
                f"the meshcat server at {self.zmq_url} stopped answering ({exc})"
            ) from None

    def url(self) -> str:
        """The browser URL of the viewer."""
        return str(self.vis.url())

    def update(
        self,
        t: float,
        q: np.ndarray,
        f_h: np.ndarray | None = None,
        mode: int = 0,
        q_ref: np.ndarray | None = None,
    ) -> bool:
        """Draw the state at time ``t`` [s], once its time (at ``rate``) has come.

        Returns:
            ``True`` if drawn; ``False`` if skipped (same ``1/fps`` slot as the last frame).
        """
        now = time.perf_counter()
        wall0, t0 = self._start = self._start or (now, float(t))
        slot = math.floor((float(t) - t0) * self.fps + 1e-9)
        if slot <= self._slot:
            return False
        self._slot = slot
        wait = wall0 + (float(t) - t0) / self.rate - now
        if wait > 0:
            time.sleep(wait)
        state = self.scene.state(
            np.asarray(q, dtype=float),
            f_h,
            mode,
            None if q_ref is None else np.asarray(q_ref, dtype=float),
        )
        self._send(lambda: self._draw(state))
        return True

    def _draw(self, state: State) -> None:
        for path, props in state.items():
            sent = self._sent.setdefault(path, {})
            for prop, value in props.items():
                if sent.get(prop) != value:
                    self.vis[path].set_property(prop, value)
                    sent[prop] = value

    def close(self) -> None:
        """Close the connection, and stop the server if this viewer started it."""
        self.vis.window.zmq_socket.close(linger=0)
        proc = getattr(self.vis.window, "server_proc", None)
        if proc is not None:
            proc.kill()
            proc.wait()
            for stream in (proc.stdout, proc.stderr):
                if stream is not None:
                    stream.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def replay_live(
    robot: Robot,
    log: Mapping[str, Any],
    zmq_url: str | None = None,
    rate: float = 1.0,
    *,
    fps: float = 30.0,
    viewer: LiveViewer | None = None,
) -> LiveViewer:
    """Play a finished log in a :class:`LiveViewer` (a new one unless ``viewer`` is given).

    Returns:
        The viewer, still open: close it when done.

    Raises:
        ViewerError: as :class:`LiveViewer`, or the log does not fit the robot.
    """
    arrays = _log_arrays(robot, log)
    idx = frame_indices(arrays["t"], fps)
    if viewer is None:
        viewer = LiveViewer(robot, zmq_url, rate, fps=fps)
        _fit_force_scale(viewer.scene, arrays["f_h"][idx])
    trace = _reference_path(viewer.scene, arrays, idx)
    if trace is not None:
        viewer._send(lambda: viewer.vis["reference_path"].set_object(trace))
    for i in idx:
        a = arrays
        viewer.update(a["t"][i], a["q"][i], a["f_h"][i], int(a["mode"][i]), a["q_ref"][i])
    return viewer
