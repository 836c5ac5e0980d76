"""The replay page: one self-contained HTML file that plays a run offline.

:func:`write_replay` draws the :class:`~ftic.viz.scene.Scene` of each frame of a log into a meshcat
``Visualizer`` that records instead of talking to a server (:func:`static_visualizer`), as one
meshcat ``Animation``, and writes meshcat's static page with its JavaScript inlined: nothing is
fetched, and ``replay.html#t=5`` opens it paused at t = 5 s. A corner shows the title, the clock
and the active mode; a hint points at meshcat's playback controls.

The page is opened in a browser and its data come from a URDF and a scenario, so:

* **Text only.** Every string from a URDF or a scenario (the robot's name, the title, link names)
  reaches the page as text: the HUD is built from DOM nodes and ``textContent``, never
  ``innerHTML``; scene node names are reduced to ``[A-Za-z0-9_.-]`` (:mod:`ftic.viz.scene`).
* **Escaped JSON.** Data inlined in a ``<script>`` is JSON with ``<``, ``>`` and ``&`` written as
  ``\\u003c``, ``\\u003e``, ``\\u0026``, so no string can end the script (``</script>``).
* Meshes are read under the rules of :mod:`ftic.viz.scene`.
"""

from __future__ import annotations

import base64
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ftic.files import write_atomic
from ftic.robot.model import Robot
from ftic.viz.scene import (
    MODE_COLORS,
    MODE_NAMES,
    PAGE_PACKAGE,
    PageVisualizer,
    Scene,
    State,
    family_of,
    fit_force_scale,
    frame_indices,
    log_arrays,
    page_modules,
    reference_path,
)

__all__ = ["CONTROLS_HINT", "static_visualizer", "write_replay"]


#: Shown under meshcat's "Open Controls" button: where play, pause and the time slider are.
CONTROLS_HINT = "\u2197 play, pause, time slider: Open Controls (top right)"


def _script_json(value: Any) -> str:
    """``value`` as JSON that is safe inside ``<script>``: ``<``, ``>``, ``&`` as ``\\u00XX``."""
    text = json.dumps(value)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def static_visualizer() -> Any:
    """A meshcat ``Visualizer`` that records into memory instead of talking to a server.

    Its ``static_html()`` is one self-contained page: meshcat's JavaScript and the scene inlined,
    the scene decoded synchronously while the page loads (no ``fetch``).
    """
    family = page_modules()
    window = _Recorder(family)
    if family.__name__ == PAGE_PACKAGE:
        return PageVisualizer(family, window)
    return family.Visualizer(window=window)


#: msgpack extension code of a ``Float32Array`` in meshcat's decoder.
_FLOAT32_EXT = 0x17


def _typed_tracks(command: dict[str, Any], ext: Any) -> None:
    """Give each numeric track of a lowered ``set_animation`` as ``times`` and ``values``
    Float32Arrays instead of a list of ``{time, value}`` keys: three.js's
    ``AnimationClip.parse`` reads either, and packing two byte strings is about a hundred times
    faster than packing every number (boolean tracks keep their few keys)."""
    for animation in command["animations"]:
        for track in animation["clip"]["tracks"]:
            if track["type"] == "boolean":
                continue
            keys = track.pop("keys")
            times = np.array([k["time"] for k in keys], np.float32)
            values = np.array([k["value"] for k in keys], np.float32).reshape(-1)
            track["times"] = ext(_FLOAT32_EXT, times.tobytes())
            track["values"] = ext(_FLOAT32_EXT, values.tobytes())


class _Recorder:
    """Stand-in for meshcat's ``ViewerWindow``: keeps the scene tree as meshcat's server does."""

    def __init__(self, family: Any) -> None:
        self.family = family  # the meshcat modules of its objects (page_modules())
        self.tree = family.servers.tree.SceneTree()
        self.animation: bytes | None = None
        self.hud: dict[str, Any] | None = None
        self.web_url = ""

    def send(self, command: Any) -> None:
        import umsgpack

        tree = self.family.servers.tree
        data = command.lower()
        if data["type"] == "set_animation":
            _typed_tracks(data, umsgpack.Ext)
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
        for node in self.family.servers.tree.walk(self.tree):
            cmds += [node.object] if node.object is not None else []
            cmds += [*node.properties, *([node.transform] if node.transform is not None else [])]
        cmds += [self.animation] if self.animation is not None else []
        return _page([_packed(c) for c in cmds], self.hud, self.family)


#: Commands larger than this many bytes are gzipped in the page (meshes: COLLADA text shrinks
#: about fourfold), and inflated by the browser (``DecompressionStream``).
GZIP_OVER = 16_384


def _packed(command: bytes) -> str:
    """A command for the page: base64, after ``"z:"`` when it is gzipped."""
    if len(command) > GZIP_OVER:
        import gzip

        # level 6: Panda's 10.6 MB of meshes in 0.66 s instead of 1.8 s at 9, 0.5 % larger
        return "z:" + base64.b64encode(gzip.compress(command, 6, mtime=0)).decode("ascii")
    return base64.b64encode(command).decode("ascii")


_HUD_JS = """(function (hud) {
  var el = document.getElementById("ftic-hud"), a = viewer.animator;
  var m = /[#&]t=([0-9.]+)/.exec(location.hash);
  if (m) { var t = parseFloat(m[1]); a.play(); a.seek(t); a.pause(); a.display_progress(t); }
  function hex(c) { return "#" + ("00000" + c.toString(16)).slice(-6); }
  function span(text) {  // data only ever as text: textContent, never innerHTML
    var s = document.createElement("span");
    s.textContent = text;
    s.style.marginRight = "0.9em";
    el.appendChild(s);
    return s;
  }
  var title = span(hud.title), clock = span(""), marks = [];
  for (var i = 0; i < hud.names.length; i++) {
    marks.push(span("\\u25a0 " + hud.names[i]));
    marks[i].style.color = hex(hud.colors[i]);
  }
  function draw() {
    var t = a.time + hud.t0, k = 0;
    while (k + 1 < hud.switches.length && hud.switches[k + 1][0] <= t + 1e-9) k++;
    clock.textContent = "t = " + t.toFixed(2) + " s";
    for (var i = 0; i < marks.length; i++) {
      var on = hud.switches.length > 0 && hud.switches[k][1] === i;
      marks[i].style.opacity = on ? "1" : "0.5";
      marks[i].style.fontWeight = on ? "bold" : "normal";
    }
    requestAnimationFrame(draw);
  }
  draw();
  document.title = hud.title + " - ftic replay";
})"""


def _page(cmds: list[str], hud: Mapping[str, Any] | None, family: Any) -> str:
    """meshcat's static page, its commands decoded in order (gzipped ones, ``"z:"``, inflated
    by the browser), then the optional HUD; a hint points at the playback controls. ``family``:
    the meshcat modules (:func:`page_modules`), whose folder has meshcat's JavaScript.

    The data is inlined as :func:`_script_json`; a command that fails does not stop the rest.
    """
    js = (Path(family.__file__).parent / "viewer/dist/main.min.js").read_text("utf-8")
    hud_div = hud_js = ""
    if hud is not None:
        hud_div = (
            '<div id="ftic-hud" style="position:absolute;left:10px;bottom:10px;padding:6px 10px;'
            'font:15px sans-serif;color:#fff;background:rgba(0,0,0,0.6);border-radius:4px"></div>'
        )
        hud_js = f"{_HUD_JS}({_script_json(hud)});"
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>MeshCat</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="ftic-controls-hint" style="position:absolute;right:10px;top:26px;padding:3px 8px;
font:13px sans-serif;color:#fff;background:rgba(0,0,0,0.6);border-radius:4px"></div>
{hud_div}
<script>{js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function (hint) {{
  var el = document.getElementById("ftic-controls-hint");
  el.textContent = hint;  // text, never HTML
  var button = document.querySelector(".dg .close-button");
  if (button) button.addEventListener("click", function () {{ el.style.display = "none"; }});
}})({_script_json(CONTROLS_HINT)});
var loaded = (async function (cmds) {{
  for (var i = 0; i < cmds.length; i++) {{
    var zipped = cmds[i].slice(0, 2) === "z:";
    var s = atob(zipped ? cmds[i].slice(2) : cmds[i]), b = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) b[j] = s.charCodeAt(j);
    try {{
      if (zipped) {{
        var inflated = new Blob([b]).stream().pipeThrough(new DecompressionStream("gzip"));
        b = new Uint8Array(await new Response(inflated).arrayBuffer());
      }}
      viewer.handle_command_bytearray(b);
    }} catch (e) {{ console.error(e); }}
  }}
}})({_script_json(cmds)});
loaded.then(function () {{
{hud_js}
}});
</script>
</body>
</html>
"""


def _animation(vis: Any, states: list[State], frames: list[float], fps: float) -> Any:
    """A meshcat ``Animation`` of per-frame states (boolean tracks keep only their changes)."""
    ma = family_of(vis).animation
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

    Warns:
        FticWarning: a mesh is drawn as a grey box, as it breaks a rule of the module docstring
            (outside the robot's folders, missing, not a regular file, too large, corrupt), or
            the URDF cannot be read for its visual geometry (then the robot is not drawn).
    """
    arrays = log_arrays(robot, log)
    t, idx = arrays["t"], frame_indices(arrays["t"], fps)
    scene = Scene(robot, force_scale, ghost)
    f = arrays["f_h"][idx]
    if force_scale is None:
        fit_force_scale(scene, f)
    vis = static_visualizer()
    scene.load(vis)
    states = [
        scene.state(arrays["q"][i], arrays["f_h"][i], arrays["mode"][i], arrays["q_ref"][i])
        for i in idx
    ]
    tips = np.array([scene.positions(arrays["q"][i]) for i in idx])
    scene.camera(vis, np.vstack([*tips, tips[:, -1] + scene.force_scale * f]))
    trace = reference_path(scene, arrays, idx, vis)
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
