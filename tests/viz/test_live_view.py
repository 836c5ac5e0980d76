"""The live view in a real headless Chromium (:mod:`browser`): an overlay with the time and the
mode (text in the page's DOM), a camera that looks down on the arm, and ``--wait`` that starts
the playback only once the browser has drawn the scene, and notices a browser that leaves
before it has."""

from __future__ import annotations

import math
import os
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from browser import CHROMIUM, Page
from ftic.resources import scenario_path
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import scenario_robot
from ftic.sim.logfile import read_log
from ftic.viz.live import LiveViewer
from ftic.viz.scene import MODE_NAMES, frame_indices

pytestmark = pytest.mark.skipif(
    not Path(CHROMIUM).is_file(), reason="no Chromium (apt-get install chromium)"
)
FTIC = [sys.executable, "-m", "ftic.cli"]
HUD = "((document.getElementById('ftic-hud') || {}).textContent || '')"
#: Before the page's own scripts: record when the viewer handles each robot mesh, robot frame
#: and overlay clock (``window.__seen``); with ``DROP`` true, ignore meshcat's ``capture_image``.
RECORDER = """
Object.defineProperty(window, "viewer", {configurable: true,
  get: function () { return window.__viewer; },
  set: function (v) {
    window.__viewer = v;
    var handle = v.handle_command.bind(v);
    window.__seen = [];  // [ms, "robot" or the overlay's clock] as the commands are handled
    v.handle_command = function (c) {
      if (DROP && c.type === "capture_image") { return; }
      handle(c);
      var now = performance.now();
      if (c.type === "set_object" && c.path.indexOf("/robot/") >= 0) {
        window.__seen.push([now, "robot"]);
      } else if (c.type === "set_property" && c.path.indexOf("/robot/") >= 0) {
        window.__seen.push([now, "frame"]);
      } else if (c.type === "set_property" && c.property === "ftic_hud" && c.value[1]) {
        window.__seen.push([now, c.value[1]]);
      }
    };
  }});
"""


def _line(proc: subprocess.Popen[bytes], pattern: str, timeout: float) -> str:
    """The first stderr line of ``proc`` that matches ``pattern``."""
    assert proc.stderr is not None
    fd, line, deadline = proc.stderr.fileno(), b"", time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not select.select([fd], [], [], 0.2)[0]:
            continue
        byte = os.read(fd, 1)
        assert byte, f"stderr ended before {pattern!r}"
        line += byte
        if byte == b"\n":
            if re.search(pattern, line.decode()):
                return line.decode()
            line = b""
    raise AssertionError(f"no line matching {pattern!r} within {timeout} s")


def _view(folder: Path, *extra: str) -> tuple[subprocess.Popen[bytes], str]:
    proc = subprocess.Popen(
        [*FTIC, "view", str(folder), "--wait", *extra],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    url = re.search(r"http://\S+", _line(proc, r"^viewer at ", 120))
    assert url is not None
    return proc, url.group()


def _end(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
    proc.wait(timeout=30)
    if proc.stderr is not None:
        proc.stderr.close()


@pytest.fixture(scope="module")
def panda_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2 s of ``panda_compliant``: its meshes (several MB) take the browser a while to build."""
    out = tmp_path_factory.mktemp("panda") / "run"
    args = ["run", "panda_compliant", "--set", "sim.duration=2", "--no-figures", "--no-replay"]
    subprocess.run([*FTIC, *args, "--out", str(out)], check=True, capture_output=True)
    return out


def test_the_overlay_shows_time_and_mode_and_the_camera_looks_down(
    run_folder: Path, tmp_path: Path
) -> None:
    proc, url = _view(run_folder, "--rate", "1")
    page = Page(url, tmp_path / "profile")
    try:
        assert proc.wait(timeout=120) == 0  # played (after the browser drew the scene), closed
        robot = scenario_robot(load_scenario(run_folder / "scenario.yaml"))
        log = read_log(run_folder / "log.npz", nq=robot.nq)
        last = frame_indices(log["t"], 30.0)[-1]  # the last frame drawn
        expected = f"{robot.name}t = {log['t'][last]:.2f} s{MODE_NAMES[int(log['mode'][last])]}"
        assert page.evaluate(HUD).replace("\n", "") == expected
        # the camera's height and direction in the world (three.js's, z up as meshcat's)
        camera = page.evaluate("viewer.camera.matrixWorld.elements")
        floor = page.evaluate(
            "viewer.scene_tree.find(['meshcat', 'floor']).object.matrixWorld.elements"
        )
        forward = -np.array(camera[8:11]) / np.linalg.norm(camera[8:11])
        assert math.degrees(math.asin(-forward[2])) >= 19.9  # it looks down, 20° or more
        assert camera[14] > floor[14] + 0.5  # from well above the floor
    finally:
        page.kill()
        _end(proc)


def test_wait_starts_the_playback_once_the_browser_has_drawn_the_scene(
    panda_run: Path, tmp_path: Path
) -> None:
    proc, url = _view(panda_run, "--rate", "1")
    page = Page(url, tmp_path / "profile", before=RECORDER.replace("DROP", "false"))
    try:
        assert proc.wait(timeout=180) == 0
        seen = page.evaluate("window.__seen")
    finally:
        page.kill()
        _end(proc)
    built = max(ms for ms, what in seen if what == "robot")  # the last robot mesh built
    frames = [ms for ms, what in seen if what == "frame"]
    assert frames and min(frames) > built
    # the browser gets the 2 s of frames at their pace, 1 s of the wall clock per simulated
    # second; not in a burst once the meshes are built, as when the playback had started at
    # the connection (the Panda's meshes take the browser about 2.5 s here)
    assert (max(frames) - min(frames)) / 1000 >= 1.0, (built, frames[:3], frames[-1])
    clocks = [what for _, what in seen if what.startswith("t = ")]
    assert clocks[0] == "t = 0.00 s", clocks[:5]  # the first frame it shows: the first tick


def test_a_browser_that_leaves_before_drawing_the_scene_is_noticed(
    run_folder: Path, tmp_path: Path
) -> None:
    proc, url = _view(run_folder, "--rate", "1")
    first = Page(url, tmp_path / "first", before=RECORDER.replace("DROP", "true"))
    try:  # it gets the scene but never answers meshcat's capture, as if still building it
        first.until("(window.__seen || []).some(function (s) { return s[1] === 'robot'; })")
        assert proc.poll() is None
        first.kill()  # then it leaves
        _line(proc, r"^the browser left before it had drawn the scene; waiting for another", 60)
        second = Page(url, tmp_path / "second")
        try:
            assert proc.wait(timeout=120) == 0  # the next browser is served
            assert "t = " in second.evaluate(HUD)
        finally:
            second.kill()
    finally:
        first.kill()
        _end(proc)


def test_a_browser_that_never_draws_the_scene_times_out_and_the_overlay_is_text(
    tmp_path: Path,
) -> None:
    """``wait_for_browser`` gives up after ``load_timeout`` on a browser that stays but never
    answers, answers meshcat's request in its place (so the server serves the next frames),
    and a title that looks like HTML is shown as text."""
    robot = scenario_robot(load_scenario(scenario_path("paper_two_link")))
    title = '<img src=x onerror="document.title=1">arm & co'
    viewer = LiveViewer(robot, rate=math.inf, title=title)
    page = Page(viewer.url(), tmp_path / "profile", before=RECORDER.replace("DROP", "true"))
    try:
        start = time.monotonic()
        assert viewer.wait_for_browser(load_timeout=10.0) is False
        assert time.monotonic() - start >= 10.0
        q = pin.neutral(robot.model)
        assert viewer.update(1.25, q, mode=1)  # the server answers: this frame goes through
        hud = page.until(f"{HUD}.indexOf('PIM') >= 0 && {HUD}")
        assert hud.split("\n") == [title, "t = 1.25 s", "PIM"]
        assert page.evaluate("document.images.length") == 0  # text, not an element
        assert page.evaluate("document.title") == "MeshCat"
        hide = "viewer.gui_controllers['hide the clock'].fire(), "  # the button in the controls
        assert page.evaluate(hide + "document.getElementById('ftic-hud').style.display") == "none"
    finally:
        page.kill()
        viewer.close()
