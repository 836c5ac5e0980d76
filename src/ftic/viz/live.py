"""The live meshcat viewer: :class:`LiveViewer` draws states into a meshcat server as they come,
:func:`replay_live` plays a finished log in one. The scene is :mod:`ftic.viz.scene`'s (the same
rules for untrusted input hold); meshcat is imported late.
"""

from __future__ import annotations

import contextlib
import math
import socket
import time
import weakref
from collections.abc import Callable, Mapping
from typing import Any
from urllib.parse import urlparse

import numpy as np

from ftic.robot.model import Robot
from ftic.viz.scene import (
    MODE_COLORS,
    MODE_NAMES,
    Scene,
    State,
    fit_force_scale,
    frame_indices,
    log_arrays,
    meshcat_module,
    reference_path,
)
from ftic.viz.server import (
    LOAD_TIMEOUT,
    SERVER_START_TIMEOUT,
    SpawnedServer,
    ViewerError,
    spawn_server,
)
from ftic.viz.server import stop_server as _stop_server

__all__ = ["LiveViewer", "ViewerError", "replay_live"]

#: The scene node whose ``ftic_hud`` property is the overlay's text: ``[title, clock, mode,
#: colour]``, shown as text (``textContent``) by :data:`HUD_SCRIPT` in a corner of the page.
HUD_PATH = "ftic_hud"
#: Degrees the live camera looks down on the robot at least (the floor seen from above).
CAMERA_ELEVATION = 20.0
#: The overlay's script, sent once (meshcat's ``set_control`` evaluates a control's callback;
#: this constant is the only script ftic sends): a ``<div>`` in the top left corner, and a
#: setter of :data:`HUD_PATH`'s ``ftic_hud`` property that writes each value into it with
#: ``textContent`` (never HTML), its colour only if a ``#rrggbb``; the control it returns is a
#: "hide the clock" button in meshcat's controls.
HUD_SCRIPT = r"""(function (viewer) {
  var box = document.getElementById("ftic-hud");
  if (!box) {
    box = document.createElement("div");
    box.id = "ftic-hud";
    box.style.cssText = "position:absolute;left:8px;top:8px;padding:4px 8px;z-index:10;"
      + "font:14px/1.35 sans-serif;background:rgba(255,255,255,0.85);border-radius:4px;"
      + "border-left:6px solid #888;white-space:pre;pointer-events:none";
    document.body.appendChild(box);
  }
  var node = viewer.scene_tree.find(["meshcat", "NODE"]);
  Object.defineProperty(node.object, "ftic_hud", {configurable: true,
    get: function () { return box.textContent; },
    set: function (v) {
      v = Array.isArray(v) ? v.map(String) : [String(v)];
      box.textContent = v.slice(0, 3).join("\n");
      if (/^#[0-9a-fA-F]{6}$/.test(v[3] || "")) { box.style.borderLeftColor = v[3]; }
    }});
  return function () { box.style.display = box.style.display === "none" ? "" : "none"; };
})(this)""".replace("NODE", HUD_PATH)
_HUD_COLORS = tuple(f"#{c:06x}" for c in MODE_COLORS)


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
            localhost (meshcat moves to the next port if one is taken). A server started so
            is killed by :meth:`close`, at exit, and (Linux) by the kernel when this process
            dies, even by SIGKILL; it is tied to the thread that creates the viewer, so create
            it in a thread that lives as long as it.
        rate: simulated seconds per wall-clock second; ``math.inf``: no pacing.
        fps: at most this many frames per simulated second; other updates return at once.
        force_scale: arrow length per newton [m/N]; default: 20 N is half the robot's reach.
        ghost: draw ``q_ref`` as a ghost robot; default: unless the meshes are large.
        timeout: seconds to wait for an answer of the server.
        server: a server started by :func:`~ftic.viz.server.spawn_server` (not awaited yet)
            to use instead of starting one; this viewer owns it then.
        title: the overlay's first line (as text); default: the robot's name.

    The page shows an overlay in its top left corner: the title, the simulated time and the
    active mode of the last frame drawn (text only, :data:`HUD_SCRIPT`). The camera looks down
    on the robot's workspace from :data:`CAMERA_ELEVATION` degrees at least.

    Raises:
        ViewerError: the server cannot be started, or does not answer within ``timeout``.

    Warns:
        FticWarning: as :func:`~ftic.viz.replay.write_replay`, for meshes drawn as grey boxes.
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
        server: SpawnedServer | None = None,
        title: str | None = None,
    ) -> None:
        import zmq

        meshcat = meshcat_module()
        if not rate > 0:
            raise ValueError(f"rate must be > 0, got {rate}")
        self._server: weakref.finalize[Any, Any] | None = None
        self._spawned: SpawnedServer | None = None
        window = meshcat.visualizer.ViewerWindow.__new__(meshcat.visualizer.ViewerWindow)
        window.server_proc, self._window = None, window
        if zmq_url is None or server is not None:
            self._spawned = spawned = server if server is not None else spawn_server()
            window.server_proc = proc = spawned.proc
            self._server = weakref.finalize(self, _stop_server, proc)  # at exit, if not closed
            window.zmq_url, window.web_url = spawned.urls(SERVER_START_TIMEOUT)
        else:  # meshcat's own connection blocks forever on a silent URL (and leaks a socket)
            window.zmq_url = zmq_url
            window.web_url = _probe(zmq_url, timeout)
        try:
            window.connect_zmq()
            self.vis = meshcat.Visualizer(window=window)
            self.vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(max(timeout, 5.0) * 1000))
            self.zmq_url: str = self.vis.window.zmq_url
            self.rate, self.fps = float(rate), float(fps)
            self.scene = Scene(robot, force_scale, ghost)
            self._sent: State = {}
            self._start: tuple[float, float] | None = None
            self._slot = -1
            self.title = robot.name if title is None else str(title)
            self._send(self.vis.delete)
            self._send(lambda: self.scene.load(self.vis))
            self.frame(self.scene.samples())
            self._send(self._install_hud)
        except BaseException as exc:
            self.close()
            if isinstance(exc, zmq.ZMQError):
                raise ViewerError(f"cannot connect to the meshcat server: {exc}") from None
            raise

    def _send(self, action: Callable[[], Any]) -> None:
        import zmq

        try:
            action()
        except zmq.ZMQError as exc:
            raise ViewerError(
                f"the meshcat server at {self.zmq_url} stopped answering ({exc})"
            ) from None

    def frame(self, points: np.ndarray) -> None:
        """Point the camera at ``points`` (world positions), from above
        (:data:`CAMERA_ELEVATION`)."""
        self._send(lambda: self.scene.camera(self.vis, points, elevation=CAMERA_ELEVATION))

    def _install_hud(self) -> None:
        """Send :data:`HUD_SCRIPT` (as meshcat's ``set_control``, through a ``set_property``
        the server keeps, so a browser that connects later gets it too), then an empty overlay."""
        import umsgpack

        path = f"/meshcat/{HUD_PATH}"
        command = {"type": "set_control", "name": "hide the clock", "callback": HUD_SCRIPT}
        sock = self.vis.window.zmq_socket
        sock.send_multipart([b"set_property", path.encode(), umsgpack.packb(command)])
        sock.recv()
        self._draw({HUD_PATH: {"ftic_hud": [self.title, "", "", "#888888"]}})

    def url(self) -> str:
        """The browser URL of the viewer."""
        return str(self.vis.url())

    def wait_for_browser(
        self,
        poll: float = 0.2,
        load_timeout: float = LOAD_TIMEOUT,
        on_left: Callable[[], None] | None = None,
    ) -> bool:
        """Block until a browser has connected *and drawn the scene* sent so far.

        Two round trips through the server: meshcat's ``wait`` (answered once a websocket is
        open; the server then sends it the scene drawn so far), then meshcat's
        ``capture_image``, which the server forwards to the browsers after the scene, on the
        same ordered websocket: a browser answers it (with a picture of what it draws) only
        once it has built every object before it. A browser that leaves before it answers is
        noticed from the server's log of websockets (a server this viewer started): the
        request is answered in its place, ``on_left()`` is called, and the wait goes on for
        another browser. Polled every ``poll`` seconds, so Ctrl-C interrupts it at once.

        Returns:
            ``True`` once a browser has drawn the scene; ``False`` if a connected browser has
            not within ``load_timeout`` seconds (the request is then answered in its place,
            so the server serves the frames that follow).

        Raises:
            ViewerError: the server stopped while we waited.
        """
        import umsgpack

        while True:
            self._round_trip([b"wait"], poll, None)
            since = time.monotonic()
            capture = [b"capture_image", b"", umsgpack.packb({"type": "capture_image"})]
            answered = self._round_trip(capture, poll, since + load_timeout)
            if answered != "left":
                return answered == "answered"
            if on_left is not None:
                on_left()

    def _round_trip(self, frames: list[bytes], poll: float, deadline: float | None) -> str:
        """Send ``frames`` to the server on a socket of its own and wait for its answer:
        ``"answered"``; ``"late"`` past ``deadline`` or ``"left"`` once no browser is connected
        (both: the request is answered in the browser's place first).

        A socket of its own: the server answers ``wait`` late, and the viewer's socket, whose
        requests time out, must not be the one left waiting."""
        import zmq

        sock: Any = zmq.Context.instance().socket(zmq.REQ)
        try:
            sock.connect(self.zmq_url)
            self._send(lambda: sock.send_multipart(frames))
            while not sock.poll(int(poll * 1000), zmq.POLLIN):
                proc = getattr(self._window, "server_proc", None)
                if proc is not None and proc.poll() is not None:
                    raise ViewerError(f"the meshcat server at {self.zmq_url} stopped")
                if deadline is None:
                    continue
                left = self._spawned is not None and self._spawned.browsers() == 0
                if left or time.monotonic() > deadline:
                    self._answer_capture()
                    sock.poll(int(max(poll, 5.0) * 1000), zmq.POLLIN)
                    return "left" if left else "late"
            self._send(sock.recv)
            return "answered"
        finally:
            sock.close(linger=0)

    def _answer_capture(self) -> None:
        """Answer a pending ``capture_image`` in a browser's place: connect to the server's
        websocket as a browser does and send an empty picture (the server relays it to the
        request). Without it, the server would wait for the answer forever, and serve no frame
        meanwhile."""
        import asyncio

        from tornado.websocket import websocket_connect

        url = urlparse(self.url())

        async def answer() -> None:
            ws = await asyncio.wait_for(websocket_connect(f"ws://{url.netloc}/"), 10.0)
            try:
                await ws.write_message('{"type": "img", "data": "data:image/png;base64,"}')
            finally:
                ws.close()
            # until the server has closed it too: the next wait must not count this socket
            while await asyncio.wait_for(ws.read_message(), 10.0) is not None:
                pass

        try:
            asyncio.run(answer())
        except (TimeoutError, OSError) as exc:
            raise ViewerError(f"cannot reach the meshcat server at {self.url()} ({exc})") from None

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
        m = int(mode)
        name, color = (MODE_NAMES[m], _HUD_COLORS[m]) if 0 <= m < 3 else (f"mode {m}", "")
        state[HUD_PATH] = {"ftic_hud": [self.title, f"t = {float(t):.2f} s", name, color]}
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
        """Close the connection, and stop the server (its process group) if this viewer started it.

        Idempotent, and safe in a ``finally`` that runs after a signal: the server is killed
        first (killing it again is harmless until it is reaped), and nothing here raises.
        """
        window = getattr(self, "_window", None)
        proc = getattr(window, "server_proc", None)
        if proc is not None:  # again on a second call, in case a signal cut the first one short
            _stop_server(proc)
        server = getattr(self, "_server", None)
        if server is not None:
            server.detach()  # the safety net (at exit, or when garbage-collected) is not needed
        spawned = getattr(self, "_spawned", None)
        if spawned is not None:
            spawned.stop()  # its log too
        sock = getattr(window, "zmq_socket", None)
        if sock is not None:
            with contextlib.suppress(Exception):
                sock.close(linger=0)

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
    on_ready: Callable[[LiveViewer], None] | None = None,
    server: SpawnedServer | None = None,
) -> LiveViewer:
    """Play a finished log in a :class:`LiveViewer` (a new one unless ``viewer`` is given).

    ``on_ready(viewer)`` is called once the scene is loaded, before the first frame: to print
    the viewer's URL, or to wait for a browser (:meth:`LiveViewer.wait_for_browser`).
    ``server``: as for :class:`LiveViewer`.

    Returns:
        The viewer, still open: close it when done. A viewer this function started is closed
        (its server stopped) if the playback raises, a signal's exception included.

    Raises:
        ViewerError: as :class:`LiveViewer`, or the log does not fit the robot.
    """
    arrays = log_arrays(robot, log)
    idx = frame_indices(arrays["t"], fps)
    ours = viewer is None
    live = LiveViewer(robot, zmq_url, rate, fps=fps, server=server) if viewer is None else viewer
    try:
        if ours:
            fit_force_scale(live.scene, arrays["f_h"][idx])
        # the camera on the run's motion (its tool's path and forces), as the replay frames it
        tips = np.array([live.scene.positions(arrays["q"][i]) for i in idx])
        live.frame(np.vstack([*tips, tips[:, -1] + live.scene.force_scale * arrays["f_h"][idx]]))
        trace = reference_path(live.scene, arrays, idx)
        if trace is not None:
            live._send(lambda: live.vis["reference_path"].set_object(trace))
        if on_ready is not None:
            on_ready(live)
        for i in idx:
            a = arrays
            live.update(a["t"][i], a["q"][i], a["f_h"][i], int(a["mode"][i]), a["q_ref"][i])
    except BaseException:
        if ours:
            live.close()
        raise
    return live
