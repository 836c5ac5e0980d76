"""ftic.viz: the replay page (decoded, and rendered in headless Chromium) and the live viewer.

The Chromium tests are skipped if ``/usr/bin/chromium`` (Debian package ``chromium``) is absent.
With ``FTIC_UPDATE_DOCS=1`` the replay's screenshot is also written to docs/images/replay.png.
"""

from __future__ import annotations

import base64
import json
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import umsgpack
from matplotlib import image

from ftic import viz
from ftic.cli import main
from ftic.errors import FticError
from ftic.robot import Robot, load_robot

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
needs_chromium = pytest.mark.skipif(
    not Path(CHROMIUM).is_file(), reason="no Chromium (apt-get install chromium) to render with"
)
SHOT_T = 8.3  # just after the AIM -> PIM switch: ghost (PIM reference) apart from the arm


@pytest.fixture(scope="module")
def two_link() -> Robot:
    return load_robot(
        ROOT / "robots/two_link.urdf", nominal=ROOT / "robots/two_link_nominal.urdf", frame="tool"
    )


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``ftic run`` of the paper's scenario (Section 4): the folder with its replay.html."""
    out = tmp_path_factory.mktemp("paper")
    assert main(["run", "--out", str(out), "--no-figures"]) == 0
    return out


@pytest.fixture(scope="module")
def paper_log(paper_run: Path) -> dict[str, Any]:
    with np.load(paper_run / "log.npz") as log:
        return {name: log[name] for name in log.files}


@pytest.fixture(scope="module")
def replay(paper_run: Path) -> Path:
    return paper_run / "replay.html"


def synthetic_log(n: int = 2001, dt: float = 1e-3) -> dict[str, np.ndarray]:
    """2 s: force along x growing as 10·t N; AIM, PIM, SSM by thirds; q_ref NaN in SSM."""
    t = np.arange(n) * dt
    q = np.stack([0.5 * np.sin(t), 0.3 * t], axis=1)
    mode = np.digitize(t, [2 / 3, 4 / 3])
    q_ref = np.where((mode == 2)[:, None], np.nan, q + 0.2)
    f_h = np.stack([10 * t, 0 * t, 0 * t], axis=1)
    return {"t": t, "q": q, "f_h": f_h, "mode": mode, "q_ref": q_ref}


# --- decoding the page ------------------------------------------------------------------------

_CMDS = re.compile(r"\}\)\((\[\"[^\]]*\])\);")


def commands(html: str) -> list[dict[str, Any]]:
    """The meshcat commands embedded in a replay page."""
    return [umsgpack.unpackb(base64.b64decode(c)) for c in json.loads(_CMDS.search(html)[1])]


def without(html: str, prefix: str) -> str:
    """The page, minus the objects whose path starts with ``prefix``."""
    m = _CMDS.search(html)
    kept = [
        c
        for c in json.loads(m[1])
        if not (
            (d := umsgpack.unpackb(base64.b64decode(c)))["type"] == "set_object"
            and d["path"].startswith(prefix)
        )
    ]
    return html[: m.start(1)] + json.dumps(kept) + html[m.end(1) :]


def tracks(html: str) -> dict[str, dict[str, Any]]:
    """``{node path: {property: track}}`` of the page's animation."""
    (anim,) = [c for c in commands(html) if c["type"] == "set_animation"]
    return {
        a["path"]: {tr["name"].lstrip("."): tr for tr in a["clip"]["tracks"]}
        for a in anim["animations"]
    }


def value_at(track: dict[str, Any], frame: float) -> Any:
    """A track's value at ``frame`` (held from the last key at or before it)."""
    keys = [k for k in track["keys"] if k["time"] <= frame + 1e-3]
    return keys[-1]["value"]


# --- unit tests -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("duration", "fps", "expected"), [(19.999, 30, 600), (2.5, 7.5, 19), (1.0, 60, 61)]
)
def test_frame_indices_count_and_spacing(duration: float, fps: float, expected: int) -> None:
    t = np.arange(round(duration * 1000) + 1) * 1e-3
    idx = viz.frame_indices(t, fps)
    assert len(idx) == expected == math.floor(duration * fps + 1e-9) + 1
    assert idx[0] == 0 and np.all(np.diff(t[idx]) > 1 / fps - 1e-3 - 1e-12)
    assert np.all(np.diff(t[idx]) < 1 / fps + 1e-3 + 1e-12)


def test_frame_indices_sparse_ticks_and_bad_fps() -> None:
    t = np.arange(11) * 0.1
    assert list(viz.frame_indices(t, 30)) == list(range(11))
    with pytest.raises(ValueError, match="fps"):
        viz.frame_indices(t, 0)


def test_replay_is_self_contained_and_small(replay: Path, paper_log: dict[str, Any]) -> None:
    html = replay.read_text("utf-8")
    assert replay.stat().st_size < 4e6
    import meshcat

    js = (Path(meshcat.__file__).parent / "viewer/dist/main.min.js").read_text("utf-8")
    assert js[:2000] in html and js[-2000:] in html  # meshcat's viewer inlined
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", html, re.I)
    assert not re.search(r"<(script|link|img|iframe)[^>]*\b(src|href)\s*=", html, re.I)
    assert "fetch(" not in html.replace(js, "")
    assert not replay.with_name(f".{replay.name}.tmp").exists()
    # 600 frames of the 20 s run at 30 fps
    robot = tracks(html)
    link = next(v for k, v in robot.items() if k.startswith("/meshcat/robot/"))
    assert len(link["position"]["keys"]) == 600
    assert link["position"]["keys"][-1]["time"] == pytest.approx(599, abs=0.05)


def test_arrow_length_mode_colour_and_hidden_ghost(tmp_path: Path, two_link: Robot) -> None:
    log = synthetic_log()
    page = viz.write_replay(tmp_path / "replay.html", two_link, log, fps=30, force_scale=0.05)
    tr = tracks(page.read_text("utf-8"))
    idx = viz.frame_indices(log["t"], 30)
    assert len(idx) == 61
    for frame, i in enumerate(idx):
        ft = float(log["t"][i] * 30)  # key time, in frames
        norm = float(np.linalg.norm(log["f_h"][i]))
        shaft = tr["/meshcat/force/shaft"]["scale"]["keys"][frame]["value"]
        assert shaft[1] == pytest.approx(max(0.05 * norm, 1e-6), rel=1e-5, abs=1e-7)
        head = tr["/meshcat/force/head"]["position"]["keys"][frame]["value"]
        assert head[1] == pytest.approx(0.05 * norm, rel=1e-5, abs=1e-7)
        assert value_at(tr["/meshcat/force"]["visible"], ft) == (norm > 0.1)
        mode = int(log["mode"][i])
        for m, name in enumerate(viz.MODE_NAMES):
            assert value_at(tr[f"/meshcat/force/shaft/{name}"]["visible"], ft) == (m == mode)
        finite = bool(np.isfinite(log["q_ref"][i]).all())
        assert value_at(tr["/meshcat/ghost"]["visible"], ft) == finite
    assert not value_at(tr["/meshcat/ghost"]["visible"], 60)  # SSM: no reference


def test_camera_faces_the_plane_of_motion(replay: Path) -> None:
    (cam,) = [c for c in commands(replay.read_text("utf-8")) if c["path"].startswith("/Cameras")]
    x, y, z = cam["value"][0], -cam["value"][2], cam["value"][1]  # meshcat's camera frame -> world
    assert y < 0 and abs(x) < 1e-6 and abs(z) < 1e-6  # on -y, looking along +y at the x-z plane


def test_bad_logs_raise(tmp_path: Path, two_link: Robot) -> None:
    log = synthetic_log()
    with pytest.raises(viz.ViewerError, match="'q'"):
        viz.write_replay(tmp_path / "a.html", two_link, {"t": log["t"]})
    with pytest.raises(viz.ViewerError, match="shape"):
        viz.write_replay(tmp_path / "a.html", two_link, {"t": log["t"], "q": log["q"][:, :1]})
    assert not list(tmp_path.iterdir())


# --- rendering in headless Chromium -----------------------------------------------------------


def chromium(
    url: str, tmp: Path, name: str, size: tuple[int, int] = (1200, 800)
) -> tuple[Path, Path]:
    """Screenshot ``url``; return the PNG and the network log."""
    png, netlog = tmp / f"{name}.png", tmp / f"{name}.netlog.json"
    args = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--disable-quic",
        f"--window-size={size[0]},{size[1]}",
        "--hide-scrollbars",
        "--virtual-time-budget=4000",  # the scene is built on load; this lets frames render
        f"--log-net-log={netlog}",
        f"--screenshot={png}",
    ]
    # Headless Chromium now and then hangs at start-up (seen once in ~10 runs): give each try
    # 40 s, kill its whole process group, and try again; the page itself is not retried into
    # passing, every assertion is made on the screenshot that was taken.
    for attempt in range(3):
        profile = f"--user-data-dir={tmp / f'{name}.profile{attempt}'}"  # a killed one stays locked
        proc = subprocess.Popen(
            [*args, profile, url],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            _, err = proc.communicate(timeout=40)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            continue
        assert proc.returncode == 0 and png.is_file(), err[-2000:]
        return png, netlog
    raise AssertionError(f"Chromium hung three times on {url}")


def page_requests(netlog: Path) -> list[str]:
    """URLs that a page (not the browser itself) asked for, other than file/data/blob/about."""
    log = json.loads(netlog.read_text("utf-8"))
    start = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    urls = []
    for ev in log["events"]:
        p = ev.get("params", {})
        browser = p.get("initiator") == "not an origin" and "file://" not in p.get(
            "network_isolation_key", ""
        )
        if (
            ev["type"] == start
            and not browser
            and not re.match(r"(file|data|blob|about):", p.get("url", "about:"))
        ):
            urls.append(p.get("url", ""))
    return urls


@needs_chromium
def test_network_log_check_sees_requests(tmp_path: Path) -> None:
    page = tmp_path / "fetching.html"
    page.write_text(
        '<img src="http://127.0.0.1:9/x.png"><script>fetch("http://127.0.0.1:9/y")</script>'
    )
    _, netlog = chromium(page.as_uri(), tmp_path, "fetching", (200, 100))
    assert set(page_requests(netlog)) >= {"http://127.0.0.1:9/x.png", "http://127.0.0.1:9/y"}


@needs_chromium
def test_replay_renders_the_robot_offline(replay: Path, tmp_path: Path) -> None:
    bare = tmp_path / "no_robot.html"
    bare.write_text(without(replay.read_text("utf-8"), "/meshcat/robot/"), "utf-8")
    shot, netlog = chromium(f"{replay.as_uri()}#t={SHOT_T}", tmp_path, "replay")
    empty, _ = chromium(f"{bare.as_uri()}#t={SHOT_T}", tmp_path, "no_robot")
    if os.environ.get("FTIC_UPDATE_DOCS") == "1":
        (ROOT / "docs/images").mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shot, ROOT / "docs/images/replay.png")
    assert page_requests(netlog) == []
    a, b = image.imread(shot)[..., :3], image.imread(empty)[..., :3]
    assert a.shape == b.shape == (800, 1200, 3)
    changed = int((np.abs(a - b).max(axis=2) > 0.1).sum())
    assert 5000 < changed < 0.25 * a.shape[0] * a.shape[1], changed  # the arm, not everything
    assert a.std() > 0.05  # not a blank page


# --- live viewer ------------------------------------------------------------------------------


def closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_live_viewer_unreachable_server_raises_quickly(two_link: Robot) -> None:
    url = f"tcp://127.0.0.1:{closed_port()}"
    start = time.perf_counter()
    with pytest.raises(viz.ViewerError, match=re.escape(url)) as err:
        viz.LiveViewer(two_link, zmq_url=url, timeout=1.0)
    assert (
        time.perf_counter() - start < 15
    )  # no hang (meshcat alone would wait forever); generous for a loaded CI
    assert isinstance(err.value, FticError) and "\n" not in str(err.value)


def test_live_viewer_silent_server_raises_quickly(two_link: Robot) -> None:
    with socket.socket() as silent:  # accepts TCP connections, never answers
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        url = f"tcp://127.0.0.1:{silent.getsockname()[1]}"
        start = time.perf_counter()
        with pytest.raises(viz.ViewerError, match=re.escape(url)):
            viz.LiveViewer(two_link, zmq_url=url, timeout=0.5)
        assert time.perf_counter() - start < 15  # the 0.5 s timeout, not forever


def test_live_viewer_draws_and_paces(two_link: Robot) -> None:
    log = synthetic_log(n=1001)  # 1 s
    with viz.LiveViewer(two_link, rate=math.inf) as live:
        assert live.url().startswith("http://127.0.0.1:")
        assert live.update(0.0, np.zeros(2)) and not live.update(0.01, np.zeros(2))
        with viz.LiveViewer(two_link, zmq_url=live.zmq_url, rate=4.0) as second:
            start = time.perf_counter()
            viz.replay_live(two_link, log, viewer=second)
            assert 0.2 < time.perf_counter() - start < 20  # paced: 1 s of run at 4x takes ≥ 0.25 s
            assert second.url() == live.url()


# --- command line -----------------------------------------------------------------------------


def test_run_writes_a_replay_by_default(paper_run: Path) -> None:
    html = (paper_run / "replay.html").read_text("utf-8")
    assert "MeshCat.Viewer" in html and "two_link" in html


def test_run_with_a_live_view(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["run", "--out", str(tmp_path / "r"), "--set", "sim.duration=0.3", "--no-figures"]
    assert main([*args, "--no-replay", "--view", "--rate", "inf"]) == 0
    assert re.search(r"viewer at http://127\.0\.0\.1:\d+", capsys.readouterr().err)
    assert not (tmp_path / "r" / "replay.html").exists()


def test_view_replays_a_run_folder(paper_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    start = time.perf_counter()
    assert main(["view", str(paper_run), "--rate", "inf"]) == 0
    assert time.perf_counter() - start < 30


def test_view_and_viewer_errors_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {str(tmp_path)!r} is not an ftic run folder: log.npz is missing\n"
    url = f"tcp://127.0.0.1:{closed_port()}"
    args = ["run", "--out", str(tmp_path / "r"), "--set", "sim.duration=0.1", "--view"]
    assert main([*args, "--zmq-url", url]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"error: no meshcat server at {url}")
    with pytest.raises(SystemExit) as exit_info:  # a usage error, from argparse
        main(["view", str(tmp_path), "--rate", "0"])
    assert exit_info.value.code == 2
    assert "expected a number > 0, got '0'" in capsys.readouterr().err


def test_a_viewer_that_cannot_start_touches_no_file(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["run", "--out", str(out), "--set", "sim.duration=0.1", "--no-figures", "--no-replay"]
    assert main(args) == 0
    before = (out / "log.npz").read_bytes()
    url = f"tcp://127.0.0.1:{closed_port()}"
    assert main([*args, "--view", "--zmq-url", url]) == 2
    assert (out / "log.npz").read_bytes() == before  # the previous run is still there
    assert main([*args[:2], str(tmp_path / "new"), *args[3:], "--view", "--zmq-url", url]) == 2
    assert not (tmp_path / "new").exists()
