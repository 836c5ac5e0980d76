"""ftic.viz: the replay page (decoded, and rendered in headless Chromium) and the live viewer.

Also the rules for untrusted URDFs (names reach the page as text, inlined JSON cannot end its
script, meshes only from the robot's folders, unreadable meshes drawn as grey boxes) and the
meshcat server's life (it dies with ftic, even by SIGKILL). The Chromium tests are skipped if
``/usr/bin/chromium`` (Debian package ``chromium``) is absent.
With ``FTIC_UPDATE_DOCS=1`` the replay's screenshot is also written to docs/images/replay.png.
"""

from __future__ import annotations

import base64
import contextlib
import gzip
import html as html_lib
import json
import math
import os
import re
import select
import shutil
import signal
import socket
import struct
import subprocess
import sys
import textwrap
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any
from urllib.parse import urlparse
from xml.sax.saxutils import quoteattr

import numpy as np
import pytest
import umsgpack
from matplotlib import image

from browser import CHROMIUM, HEADLESS
from ftic.cli import main
from ftic.errors import FticError, FticWarning
from ftic.robot import Robot, load_robot
from ftic.viz import live as live_viewer
from ftic.viz import replay as replay_page
from ftic.viz import scene as viz

ROOT = Path(__file__).resolve().parents[2]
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


def decode(c: str) -> dict[str, Any]:
    """One command of the page: base64 msgpack, gzipped after a ``z:``."""
    if c.startswith("z:"):
        return umsgpack.unpackb(gzip.decompress(base64.b64decode(c[2:])))
    return umsgpack.unpackb(base64.b64decode(c))


def commands(html: str) -> list[dict[str, Any]]:
    """The meshcat commands embedded in a replay page."""
    return [decode(c) for c in json.loads(_CMDS.search(html)[1])]


def without(html: str, prefix: str) -> str:
    """The page, minus the objects whose path starts with ``prefix``."""
    m = _CMDS.search(html)
    kept = [
        c
        for c in json.loads(m[1])
        if not ((d := decode(c))["type"] == "set_object" and d["path"].startswith(prefix))
    ]
    return html[: m.start(1)] + json.dumps(kept) + html[m.end(1) :]


def _keys(track: dict[str, Any]) -> dict[str, Any]:
    """A track with ``keys``: numeric tracks come as Float32Array ``times`` and ``values``
    (msgpack extension 0x17), as three.js's ``AnimationClip.parse`` reads them."""
    if "keys" in track:
        return track
    times = np.frombuffer(track["times"].data, np.float32)
    assert track["times"].type == track["values"].type == 0x17
    values = np.frombuffer(track["values"].data, np.float32).reshape(len(times), -1)
    assert values.shape[1] == {"vector3": 3, "quaternion": 4}[track["type"]]
    keys = [{"time": float(t), "value": v.tolist()} for t, v in zip(times, values, strict=True)]
    return {**track, "keys": keys}


def tracks(html: str) -> dict[str, dict[str, Any]]:
    """``{node path: {property: track}}`` of the page's animation."""
    (anim,) = [c for c in commands(html) if c["type"] == "set_animation"]
    return {
        a["path"]: {tr["name"].lstrip("."): _keys(tr) for tr in a["clip"]["tracks"]}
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
    js = (Path(viz.meshcat_module().__file__).parent / "viewer/dist/main.min.js").read_text("utf-8")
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
    page = replay_page.write_replay(
        tmp_path / "replay.html", two_link, log, fps=30, force_scale=0.05
    )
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
        replay_page.write_replay(tmp_path / "a.html", two_link, {"t": log["t"]})
    with pytest.raises(viz.ViewerError, match="shape"):
        replay_page.write_replay(
            tmp_path / "a.html", two_link, {"t": log["t"], "q": log["q"][:, :1]}
        )
    assert not list(tmp_path.iterdir())


# --- rendering in headless Chromium -----------------------------------------------------------


def run_chromium(
    url: str, tmp: Path, name: str, outputs: list[str], size: tuple[int, int] = (1200, 800)
) -> str:
    """Load ``url`` in headless Chromium with ``outputs`` (``--screenshot=…``…); its stdout."""
    args = [
        *HEADLESS,
        "--disable-sync",
        "--disable-quic",
        f"--window-size={size[0]},{size[1]}",
        "--hide-scrollbars",
        "--virtual-time-budget=4000",  # the scene is built on load; this lets frames render
        *outputs,
    ]
    # Headless Chromium now and then hangs at start-up (seen once in ~10 runs): give each try
    # 40 s, kill its whole process group, and try again; the page itself is not retried into
    # passing, every assertion is made on the output of the one run that finished.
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
            out, err = proc.communicate(timeout=40)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            continue
        assert proc.returncode == 0, err[-2000:]
        return out
    raise AssertionError(f"Chromium hung three times on {url}")


def chromium(
    url: str, tmp: Path, name: str, size: tuple[int, int] = (1200, 800)
) -> tuple[Path, Path]:
    """Screenshot ``url``; return the PNG and the network log."""
    png, netlog = tmp / f"{name}.png", tmp / f"{name}.netlog.json"
    run_chromium(url, tmp, name, [f"--log-net-log={netlog}", f"--screenshot={png}"], size)
    assert png.is_file()
    return png, netlog


def chromium_dom(url: str, tmp: Path, name: str) -> str:
    """The DOM of ``url`` once its scripts have run (``--dump-dom``), serialized as HTML."""
    return run_chromium(url, tmp, name, ["--dump-dom"])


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
    # the animation plays (its tracks are typed arrays that three.js parses): at 1 s the arm is
    # elsewhere
    early, _ = chromium(f"{replay.as_uri()}#t=1", tmp_path, "early")
    moved = int((np.abs(image.imread(early)[..., :3] - a).max(axis=2) > 0.1).sum())
    assert moved > 2000, moved


# --- untrusted URDFs: names as text, the mesh folder rule -----------------------------------

PWN = "document.title='PWNED'"
EVIL_NAMES = [f'<img src=x onerror="{PWN}">', f"</script><script>{PWN}</script>"]


def stl_bytes(marker: bytes) -> bytes:
    """A valid binary STL (one triangle) whose 80-byte header starts with ``marker``."""
    tri = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0, 0)
    return marker.ljust(80, b" ") + struct.pack("<I", 1) + tri


def arm_urdf(
    folder: Path, meshes: list[str], name: str = "meshy", extra: str = "", prolog: str = ""
) -> Path:
    """A one-joint arm: link ``arm`` has a sphere, then one visual per mesh filename."""
    folder.mkdir(parents=True, exist_ok=True)
    visuals = "".join(
        f'<visual><origin xyz="0.2 0 0"/><geometry><mesh filename={quoteattr(m)}/></geometry>'
        "</visual>"
        for m in meshes
    )
    urdf = folder / "arm.urdf"
    urdf.write_text(
        f"""<?xml version="1.0"?>{prolog}
<robot name={quoteattr(name)}>
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0.2 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
    {visuals}
    <collision><geometry><mesh filename="/etc/passwd"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 -1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
  {extra}
</robot>
""",
        "utf-8",
    )
    return urdf


def arm_log(n: int = 31) -> dict[str, np.ndarray]:
    t = np.arange(n) * 0.01
    return {"t": t, "q": np.sin(t)[:, None]}


def robot_objects(html: str) -> dict[str, dict[str, Any]]:
    """``{node: object}`` of the robot's objects in a replay page, in node order."""
    objs = {
        c["path"]: c["object"]
        for c in commands(html)
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")
    }
    return dict(sorted(objs.items()))


def raw_page(html: str) -> bytes:
    """All the command bytes of a replay page (mesh files appear in them verbatim)."""
    return b"".join(
        gzip.decompress(base64.b64decode(c[2:])) if c.startswith("z:") else base64.b64decode(c)
        for c in json.loads(_CMDS.search(html)[1])
    )


def mesh_layout(tmp_path: Path) -> tuple[Path, Path]:
    """``robot/`` with a valid ``ok.stl``; ``outside/secret.stl``, a valid STL outside it."""
    robot, outside = tmp_path / "robot", tmp_path / "outside"
    robot.mkdir()
    outside.mkdir()
    (robot / "ok.stl").write_bytes(stl_bytes(b"INSIDE-OK"))
    (outside / "secret.stl").write_bytes(stl_bytes(b"SECRET-OUTSIDE"))
    return robot, outside


def _link(path: Path, target: str | Path) -> None:
    path.symlink_to(target)


LAUGHS = (
    b'<?xml version="1.0"?><!DOCTYPE c [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
    b'<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema"><library_geometries/>'
    b"<asset>&b;</asset></COLLADA>"
)
# (mesh filename, set-up in robot/ (beside ok.stl), what the warning says)
BAD_MESHES: dict[str, tuple[str, Callable[[Path, Path], Any] | None, str]] = {
    "absolute path outside": ("{outside}/secret.stl", None, "outside the robot's folders"),
    "relative ../": ("../outside/secret.stl", None, "outside"),
    "file:// outside": ("file://{outside}/secret.stl", None, "outside"),
    "package:// ../": ("package://../outside/secret.stl", None, "outside"),
    "symlink to outside": (
        "link.stl",
        lambda r, o: _link(r / "link.stl", o / "secret.stl"),
        "outside",
    ),
    "symlinked folder": ("meshes/secret.stl", lambda r, o: _link(r / "meshes", o), "outside"),
    "/etc/passwd": ("/etc/passwd", None, "outside"),
    "missing": ("nothere.stl", None, "not found"),
    "garbage .stl": ("bad.stl", lambda r, o: (r / "bad.stl").write_bytes(b"\0garbage" * 99), "STL"),
    "passwd as .stl": (
        "passwd.stl",
        lambda r, o: (r / "passwd.stl").write_text("root:x:0:0:root:/root:/bin/bash\n"),
        "not a valid STL",
    ),
    "truncated .stl": (
        "cut.stl",
        lambda r, o: (r / "cut.stl").write_bytes(stl_bytes(b"CUT")[:-7]),
        "not a valid STL",
    ),
    "broken .dae": (
        "bad.dae",
        lambda r, o: (r / "bad.dae").write_text("<COLLADA><library_geometries>"),
        "not well-formed",
    ),
    "binary .dae": ("bin.dae", lambda r, o: (r / "bin.dae").write_bytes(bytes(range(256))), "XML"),
    "entities in .dae": ("lol.dae", lambda r, o: (r / "lol.dae").write_bytes(LAUGHS), "DOCTYPE"),
    "not COLLADA": ("svg.dae", lambda r, o: (r / "svg.dae").write_text("<svg/>"), "not a COLLADA"),
    "garbage .obj": ("bad.obj", lambda r, o: (r / "bad.obj").write_text("hello world"), "OBJ"),
    "a URL": ("http://127.0.0.1:9/x.stl", None, "a URL"),
    "other format": ("m.ply", lambda r, o: (r / "m.ply").write_text("ply\n"), "mesh format"),
    "a folder": ("dir.stl", lambda r, o: (r / "dir.stl").mkdir(), "not a regular file"),
}


@pytest.mark.parametrize("case", BAD_MESHES)
def test_a_mesh_that_breaks_a_rule_is_a_grey_box(tmp_path: Path, case: str) -> None:
    robot_dir, outside = mesh_layout(tmp_path)
    filename, setup, reason = BAD_MESHES[case]
    if setup is not None:
        setup(robot_dir, outside)
    urdf = arm_urdf(robot_dir, ["ok.stl", filename.format(outside=outside)])
    robot = load_robot(urdf, frame="arm")
    with pytest.warns(FticWarning, match=re.escape(reason)) as record:
        page = replay_page.write_replay(tmp_path / "replay.html", robot, arm_log())
    assert len(record) == 1 and "grey box" in str(record[0].message)
    html = page.read_text("utf-8")
    sphere, ok, bad = robot_objects(html).values()
    assert sphere["geometries"][0]["type"] == "SphereGeometry"
    assert ok["geometries"][0]["type"] == "_meshfile_geometry"
    assert bad["geometries"][0]["type"] == "BoxGeometry"  # the placeholder, grey
    assert bad["materials"][0]["color"] == viz.PLACEHOLDER_COLOR
    raw = raw_page(html)
    assert b"INSIDE-OK" in raw and b"SECRET-OUTSIDE" not in raw and b"root:x:0" not in raw


def test_devices_and_fifos_are_never_opened(tmp_path: Path) -> None:
    """/dev/zero (named, or through a symlink) and a FIFO: in a subprocess, as a hang would be
    the failure (Pinocchio's mesh loader reads them forever); each is a placeholder."""
    robot_dir, _ = mesh_layout(tmp_path)
    (robot_dir / "zero.stl").symlink_to("/dev/zero")
    os.mkfifo(robot_dir / "fifo.stl")
    urdf = arm_urdf(robot_dir, ["/dev/zero", "zero.stl", "fifo.stl"])
    script = textwrap.dedent(
        f"""
        import json, warnings
        import numpy as np
        from ftic import replay_page
        from ftic.robot import load_robot
        robot = load_robot({str(urdf)!r}, frame="arm")
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            replay_page.write_replay({str(tmp_path / "replay.html")!r}, robot, {{
                "t": np.arange(3) * 0.1, "q": np.zeros((3, 1))}})
        print(json.dumps([str(w.message) for w in record]))
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr[-2000:]
    messages = json.loads(done.stdout.splitlines()[-1])
    assert len(messages) == 3
    assert "outside" in messages[0] and "outside" in messages[1]
    assert "not a regular file" in messages[2]
    objs = list(robot_objects((tmp_path / "replay.html").read_text("utf-8")).values())
    assert [o["geometries"][0]["type"] for o in objs] == ["SphereGeometry", *["BoxGeometry"] * 3]


@pytest.mark.parametrize(
    "filename",
    [
        "ok.stl",
        "./ok.stl",
        "package://ok.stl",
        "{robot}/ok.stl",
        "file://{robot}/ok.stl",
        "alias.stl",
        "meshes/ok.stl",
        "inner/ok.stl",
    ],
)
def test_meshes_in_the_robot_folder_are_drawn(tmp_path: Path, filename: str) -> None:
    robot_dir, _ = mesh_layout(tmp_path)
    (robot_dir / "alias.stl").symlink_to("ok.stl")  # a symlink that stays inside
    (robot_dir / "meshes").mkdir()
    (robot_dir / "meshes/ok.stl").write_bytes(stl_bytes(b"INSIDE-OK"))
    (robot_dir / "inner").symlink_to("meshes")
    urdf = arm_urdf(robot_dir, [filename.format(robot=robot_dir)])
    page = replay_page.write_replay(tmp_path / "r.html", load_robot(urdf, frame="arm"), arm_log())
    html = page.read_text("utf-8")
    _, mesh = robot_objects(html).values()
    assert mesh["geometries"][0]["type"].startswith("_meshfile")
    assert mesh["geometries"][0]["format"] == "stl" and b"INSIDE-OK" in raw_page(html)


def test_mesh_size_cap(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    robot_dir, _ = mesh_layout(tmp_path)
    from ftic.viz import meshes as mesh_files

    monkeypatch.setattr(mesh_files, "MESH_MAX_BYTES", 100)  # ok.stl has 134; the cap it reads
    robot = load_robot(arm_urdf(robot_dir, ["ok.stl"]), frame="arm")
    with pytest.warns(FticWarning, match="larger than 100 bytes"):
        page = replay_page.write_replay(tmp_path / "r.html", robot, arm_log())
    assert b"INSIDE-OK" not in raw_page(page.read_text("utf-8"))


def test_shipped_robots_keep_every_mesh() -> None:
    """The rule lets example-robot-data's meshes (under its share/ folder) through."""
    scene = viz.Scene(load_robot("panda"), None, None)
    assert len(scene.meshes) == 11
    assert all(m is not None and m.fmt == "dae" and m.data for m in scene.meshes)


def test_collada_images_are_not_inlined(tmp_path: Path) -> None:
    """A COLLADA mesh's images (URLs a browser would fetch) are removed from the page."""
    robot_dir, _ = mesh_layout(tmp_path)
    panda = load_robot("panda")
    dae = (Path(panda.package_dirs[0]) / "example-robot-data/robots/panda_description").joinpath(
        "meshes/visual/link0.dae"
    )
    images = (
        '<library_images><image id="leak"><init_from>http://127.0.0.1:9/leak.png</init_from>'
        "</image></library_images>"
    )
    text = dae.read_text("utf-8")
    i = text.index("<library_")
    (robot_dir / "link0.dae").write_text(text[:i] + images + text[i:], "utf-8")
    robot = load_robot(arm_urdf(robot_dir, ["link0.dae"]), frame="arm")
    html = replay_page.write_replay(tmp_path / "r.html", robot, arm_log()).read_text("utf-8")
    _, mesh = robot_objects(html).values()
    # drawn with its own materials, through meshcat's Collada loader
    assert mesh["object"]["type"] == "_meshfile_object" and mesh["object"]["format"] == "dae"
    assert mesh["object"]["resources"] == {}  # nothing to fetch
    assert "<library_geometries" in mesh["object"]["data"]
    assert b"leak.png" not in raw_page(html) and b"library_images" not in raw_page(html)


def test_a_urdf_with_a_doctype_is_not_read_for_meshes(tmp_path: Path) -> None:
    robot_dir, outside = mesh_layout(tmp_path)
    prolog = '\n<!DOCTYPE robot [<!ENTITY e "x">]>'
    urdf = arm_urdf(robot_dir, [f"{outside}/secret.stl"], prolog=prolog)
    robot = load_robot(urdf, frame="arm")
    with pytest.warns(FticWarning, match="DOCTYPE"):
        page = replay_page.write_replay(tmp_path / "r.html", robot, arm_log())
    html = page.read_text("utf-8")
    assert robot_objects(html) == {} and b"SECRET-OUTSIDE" not in raw_page(html)


def test_inlined_json_cannot_close_the_script(tmp_path: Path, two_link: Robot) -> None:
    title = "</script><script>alert(1)</script>&amp;<!--"
    html = replay_page.write_replay(
        tmp_path / "r.html", two_link, synthetic_log(101), title=title
    ).read_text()
    ours = html.rsplit("<script>", 1)[1]  # after meshcat's own (inlined) script
    assert "<script>alert" not in ours and "<!--" not in ours and "&amp;" not in ours
    assert "\\u003c/script\\u003e\\u003cscript\\u003ealert(1)\\u003c/script\\u003e\\u0026" in ours
    assert ours.count("</script>") == 1 and ours.rstrip().endswith("</script>\n</body>\n</html>")


def dom_parts(dom: str) -> tuple[str, str, set[str], str]:
    """The title, the HUD's text and tags, and the body minus scripts, of a dumped DOM."""
    title = html_lib.unescape(re.search(r"<title>(.*?)</title>", dom, re.S)[1])
    hud = re.search(r'<div id="ftic-hud"[^>]*>(.*?)</div>', dom, re.S)[1]
    tags = set(re.findall(r"<\s*([A-Za-z][\w-]*)", hud))
    body = re.sub(r"<script\b.*?</script>", "", dom, flags=re.S)
    return title, html_lib.unescape(re.sub(r"<[^>]*>", "", hud)), tags, body


@needs_chromium
@pytest.mark.parametrize("name", EVIL_NAMES, ids=["img onerror", "script break-out"])
def test_replay_shows_urdf_names_as_text(tmp_path: Path, name: str) -> None:
    """End to end: a robot (and a link) named as HTML is rendered as text, runs no script."""
    extra = (
        f'<link name={quoteattr(name)}><visual><geometry><box size="0.1 0.1 0.1"/></geometry>'
        '</visual></link><joint name="j2" type="fixed"><parent link="arm"/>'
        f"<child link={quoteattr(name)}/></joint>"
    )
    robot = load_robot(arm_urdf(tmp_path / "robot", [], name=name, extra=extra), frame="arm")
    assert robot.name == name
    page = replay_page.write_replay(tmp_path / "replay.html", robot, arm_log())
    title, hud, tags, body = dom_parts(chromium_dom(page.as_uri(), tmp_path, "evil"))
    assert title == f"{name} - ftic replay"  # set by the HUD script, so it ran; never PWNED
    assert hud.startswith(name) and re.search(r"t = \d+\.\d\d s", hud) and tags == {"span"}
    assert "<img" not in body  # no element made of the name, anywhere
    assert name not in page.read_text("utf-8")  # only escaped: \u003c…


# --- live viewer ------------------------------------------------------------------------------


def closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_live_viewer_unreachable_server_raises_quickly(two_link: Robot) -> None:
    url = f"tcp://127.0.0.1:{closed_port()}"
    start = time.perf_counter()
    with pytest.raises(viz.ViewerError, match=re.escape(url)) as err:
        live_viewer.LiveViewer(two_link, zmq_url=url, timeout=1.0)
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
            live_viewer.LiveViewer(two_link, zmq_url=url, timeout=0.5)
        assert time.perf_counter() - start < 15  # the 0.5 s timeout, not forever


def test_live_viewer_draws_and_paces(two_link: Robot) -> None:
    log = synthetic_log(n=1001)  # 1 s
    with live_viewer.LiveViewer(two_link, rate=math.inf) as live:
        assert live.url().startswith("http://127.0.0.1:")
        assert live.update(0.0, np.zeros(2)) and not live.update(0.01, np.zeros(2))
        with live_viewer.LiveViewer(two_link, zmq_url=live.zmq_url, rate=4.0) as second:
            start = time.perf_counter()
            live_viewer.replay_live(two_link, log, viewer=second)
            assert 0.2 < time.perf_counter() - start < 20  # paced: 1 s of run at 4x takes ≥ 0.25 s
            assert second.url() == live.url()


def test_live_viewer_draws_placeholders_for_bad_meshes(tmp_path: Path) -> None:
    robot_dir, outside = mesh_layout(tmp_path)
    urdf = arm_urdf(robot_dir, ["ok.stl", f"{outside}/secret.stl", "nothere.stl"])
    robot = load_robot(urdf, frame="arm")
    with pytest.warns(FticWarning) as record:
        live = live_viewer.LiveViewer(robot, rate=math.inf)
    with live:
        assert [re.search("outside|not found", str(w.message)) is not None for w in record] == [
            True,
            True,
        ]
        assert live.update(0.0, np.zeros(1))
        scene = live.vis.window.get_scene()  # what the server holds, as meshcat's static page
        blobs = [
            base64.b64decode(b)
            for b in re.findall(r'"data:application/octet-binary;base64,([^"]*)"', scene)
        ]
        objs = {
            d["path"]: d["object"]["geometries"][0]["type"]
            for d in map(umsgpack.unpackb, blobs)
            if d["type"] == "set_object" and d["path"].startswith("/meshcat/robot/")
        }
        kinds = [objs[k] for k in sorted(objs)]
        assert kinds == ["SphereGeometry", "_meshfile_geometry", "BoxGeometry", "BoxGeometry"]
        assert b"INSIDE-OK" in b"".join(blobs) and b"SECRET-OUTSIDE" not in b"".join(blobs)


def alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, dead but not yet reaped, does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


def refused(zmq_url: str) -> bool:
    """Whether nothing listens at a ``tcp://host:port`` URL any more."""
    url = urlparse(zmq_url)
    try:
        socket.create_connection((url.hostname or "", url.port or 0), 2).close()
    except OSError:
        return True
    return False


def wait_until(condition: Callable[[], bool], timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_viewer_server_dies_with_ftic(sig: signal.Signals) -> None:
    """A process that started a LiveViewer dies by a signal, no cleanup code runs: its meshcat
    server dies too, and frees its ports."""
    script = textwrap.dedent(
        f"""
        import math, time
        from ftic import live_viewer
        from ftic.robot import load_robot
        robot = load_robot({str(ROOT / "robots/two_link.urdf")!r}, frame="tool")
        live = live_viewer.LiveViewer(robot, rate=math.inf)
        print(live.vis.window.server_proc.pid, live.zmq_url, flush=True)
        time.sleep(120)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    pid = None
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        assert ready and proc.stdout is not None, "the viewer did not start"
        line = proc.stdout.readline().split()
        assert len(line) == 2, proc.stderr.read() if proc.stderr else ""
        pid, zmq_url = int(line[0]), line[1]
        assert alive(pid) and not refused(zmq_url)
        assert os.getpgid(pid) == pid  # its own process group, which close() kills
        proc.send_signal(sig)
        proc.wait(timeout=30)
        assert proc.returncode == -sig
        assert wait_until(lambda: not alive(pid)), f"meshcat server {pid} outlived ftic"
        assert wait_until(lambda: refused(zmq_url))
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=30)
        if pid is not None and alive(pid):  # the failure case: do not leave it behind
            os.kill(pid, signal.SIGKILL)


def test_live_viewer_close_kills_its_server_and_is_idempotent(two_link: Robot) -> None:
    live = live_viewer.LiveViewer(two_link, rate=math.inf)
    proc = live.vis.window.server_proc
    assert os.getpgid(proc.pid) == proc.pid
    live.close()
    assert proc.returncode is not None and not alive(proc.pid) and refused(live.zmq_url)
    live.close()  # again: nothing to do, nothing raised
    with live_viewer.LiveViewer(two_link, rate=math.inf) as other:
        os.killpg(other.vis.window.server_proc.pid, signal.SIGKILL)  # dies under our feet
        other.vis.window.server_proc.wait(timeout=10)
    other.close()


def test_replay_live_stops_the_server_it_started_when_interrupted(
    two_link: Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    servers = []

    def interrupted(self: live_viewer.LiveViewer, *_: Any) -> bool:
        servers.append(self.vis.window.server_proc)
        raise KeyboardInterrupt  # as a signal handler's exception would, mid-playback

    monkeypatch.setattr(live_viewer.LiveViewer, "update", interrupted)
    with pytest.raises(KeyboardInterrupt):
        live_viewer.replay_live(two_link, synthetic_log(101), rate=math.inf)
    (proc,) = servers
    assert proc.returncode is not None and not alive(proc.pid)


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


# --- the Panda's page: its colours, a floor, the controls hint, under 8 MB --------------------


@pytest.fixture(scope="module")
def panda_replay(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("panda") / "run"
    assert main(["run", "panda_compliant", "--out", str(out), "--no-figures"]) == 0
    return out / "replay.html"


def test_panda_page_is_under_8_mb_with_its_meshes_gzipped(panda_replay: Path) -> None:
    html = panda_replay.read_text("utf-8")
    assert panda_replay.stat().st_size < 8_000_000
    meshes = [c for c in json.loads(_CMDS.search(html)[1]) if c.startswith("z:")]
    assert len(meshes) >= 8  # link0…link7 at least, each gzipped
    objs = robot_objects(html)
    assert all(o["object"]["type"] == "_meshfile_object" for o in objs.values())


@needs_chromium
def test_panda_renders_coloured_links_on_a_visible_floor(
    panda_replay: Path, tmp_path: Path
) -> None:
    shot, _ = chromium(f"{panda_replay.as_uri()}#t=2", tmp_path, "panda")
    px = image.imread(str(shot))[..., :3]
    h, w, _ = px.shape
    middle = px[h // 8 : h - h // 8, w // 8 : w - w // 8]  # clear of the HUD and the hint
    rgb = (middle * 255).astype(int)
    # the .dae's own materials: the Panda's black joint caps beside its white links
    dark = (rgb.max(axis=2) < 50).sum()
    white = (rgb.min(axis=2) > 225).sum()
    assert dark > 500 and white > 2000, (dark, white)
    # the floor (FLOOR_COLOR, shaded): warm grey pixels across the lower half
    lower = rgb[rgb.shape[0] // 2 :]
    r, g, b = lower[..., 0], lower[..., 1], lower[..., 2]
    floor = ((r - b > 12) & (r > 90) & (r < 235) & (abs(r - g) < 25)).mean()
    assert floor > 0.3, floor


@needs_chromium
def test_the_page_points_at_the_playback_controls(replay: Path, tmp_path: Path) -> None:
    dom = chromium_dom(replay.as_uri(), tmp_path, "hint")
    m = re.search(r'<div id="ftic-controls-hint"[^>]*>([^<]*)</div>', dom)
    assert m is not None and html_lib.unescape(m[1]) == replay_page.CONTROLS_HINT
    assert "Open Controls" in replay_page.CONTROLS_HINT


def _fixed_ids(monkeypatch: pytest.MonkeyPatch) -> None:
    """meshcat names each object with a uuid1, new on every call: one fixed id instead, so
    that two pages of the same scene are the same bytes."""
    import uuid

    monkeypatch.setattr(uuid, "uuid1", lambda *a, **k: uuid.UUID(int=0))


def test_a_page_without_meshcat_s_package_is_the_page_with_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, paper_log: dict[str, Any], two_link: Robot
) -> None:
    # viz.page_modules loads meshcat's scene modules without its package (and the server stack
    # its __init__ imports); the page they write is the one meshcat's own Visualizer writes,
    # for the paper arm and for an arm with meshes of each format.
    _fixed_ids(monkeypatch)
    robot_dir, _ = mesh_layout(tmp_path)
    meshes = load_robot(arm_urdf(robot_dir, ["ok.stl"]), frame="arm")
    for name, robot, log in (
        ("paper", two_link, paper_log),
        ("meshes", meshes, arm_log()),
    ):
        ours = replay_page.write_replay(tmp_path / f"{name}_ours.html", robot, log).read_bytes()
        with monkeypatch.context() as m:
            m.setattr(replay_page, "page_modules", viz.meshcat_module)
            assert isinstance(replay_page.static_visualizer(), viz.meshcat_module().Visualizer)
            theirs = replay_page.write_replay(
                tmp_path / f"{name}_theirs.html", robot, log
            ).read_bytes()
        assert ours == theirs, name
    assert viz.page_modules().__name__ == viz.PAGE_PACKAGE


def test_writing_a_page_does_not_import_meshcat_s_server(tmp_path: Path) -> None:
    code = f"""
import sys
from ftic.sim.builder import build
from ftic.scenario import load_scenario
from ftic.viz.replay import write_replay
x = build(load_scenario("paper_two_link", ["timeline.2.end=16"]))
write_replay({str(tmp_path / "r.html")!r}, x.robot, x.run().arrays())
print(sorted(m for m in ("meshcat", "zmq", "tornado", "IPython") if m in sys.modules))
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split("\n")[-2] == "[]"
    assert (tmp_path / "r.html").stat().st_size > 100_000


def test_page_modules_fall_back_to_meshcat_s_package(monkeypatch: pytest.MonkeyPatch) -> None:
    # A meshcat whose scene modules no longer load on their own (here: one raises) gives its
    # whole package, and leaves no half-loaded private package behind.
    import importlib

    for name in [m for m in sys.modules if m.startswith(viz.PAGE_PACKAGE)]:
        monkeypatch.delitem(sys.modules, name)
    real = importlib.import_module

    def failing(name: str, package: str | None = None) -> Any:
        if name == f"{viz.PAGE_PACKAGE}.animation":
            raise ImportError("no such module in this meshcat")
        return real(name, package)

    monkeypatch.setattr(importlib, "import_module", failing)
    assert viz.page_modules() is viz.meshcat_module()
    assert not [m for m in sys.modules if m.startswith(viz.PAGE_PACKAGE)]


def _ros_layout(tmp_path: Path) -> tuple[Path, Path]:
    """``ws/src/arm_description/{package.xml, urdf/arm.urdf, meshes/ok.stl}`` (the URDF names
    ``package://arm_description/meshes/ok.stl``), a sibling package ``ws/src/other`` holding a
    ``secret.stl``, and ``elsewhere/tools_pkg/meshes/tool.stl``, a package outside the workspace."""
    package = tmp_path / "ws" / "src" / "arm_description"
    (package / "meshes").mkdir(parents=True)
    (package / "package.xml").write_text("<package><name>arm_description</name></package>")
    (package / "meshes" / "ok.stl").write_bytes(stl_bytes(b"INSIDE-OK"))
    (tmp_path / "ws" / "src" / "other").mkdir()
    (tmp_path / "ws" / "src" / "other" / "secret.stl").write_bytes(stl_bytes(b"SECRET-SIBLING"))
    tools = tmp_path / "elsewhere" / "tools_pkg" / "meshes"
    tools.mkdir(parents=True)
    (tools / "tool.stl").write_bytes(stl_bytes(b"TOOL-OK"))
    names = [
        "package://arm_description/meshes/ok.stl",
        "package://tools_pkg/meshes/tool.stl",
        "package://other/secret.stl",
    ]
    return arm_urdf(package / "urdf", names), tmp_path / "elsewhere"


def _mesh_kinds(html: str) -> list[str]:
    return [o["geometries"][0]["type"] for o in list(robot_objects(html).values())[1:]]


def test_package_meshes_follow_the_ros_layout_and_package_dirs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``package://p/…`` in the standard ROS layout: the URDF's own package (found by its
    ``package.xml``) is read, not its sibling packages; another package is found through
    ``ROS_PACKAGE_PATH`` or ``robot.package_dirs``, and read from there only."""
    urdf, elsewhere = _ros_layout(tmp_path)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    robot = load_robot(urdf, frame="arm")
    with pytest.warns(FticWarning) as record:
        page = replay_page.write_replay(tmp_path / "a.html", robot, arm_log())
    other, tool = sorted(str(w.message) for w in record)  # 'package://other…' first
    assert "package://tools_pkg" in tool and "not found" in tool  # not looked for yet
    assert "package://other" in other and "outside the robot's folders" in other
    html = page.read_text("utf-8")
    assert _mesh_kinds(html) == ["_meshfile_geometry", "BoxGeometry", "BoxGeometry"]
    assert b"INSIDE-OK" in raw_page(html) and b"SECRET-SIBLING" not in raw_page(html)
    # ROS_PACKAGE_PATH, and the scenario key (relative to the scenario's folder), find the tool
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"/nonexistent{os.pathsep}{elsewhere}")
    robot = load_robot(urdf, frame="arm")
    with pytest.warns(FticWarning, match="outside the robot's folders"):
        html = replay_page.write_replay(tmp_path / "b.html", robot, arm_log()).read_text()
    assert _mesh_kinds(html) == ["_meshfile_geometry", "_meshfile_geometry", "BoxGeometry"]
    assert b"TOOL-OK" in raw_page(html) and b"SECRET-SIBLING" not in raw_page(html)
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    robot = load_robot(urdf, frame="arm", base=tmp_path, package_dirs=["elsewhere"])
    assert robot.package_dirs[-1] == str(elsewhere)
    with pytest.warns(FticWarning, match="outside the robot's folders"):
        html = replay_page.write_replay(tmp_path / "c.html", robot, arm_log()).read_text()
    assert _mesh_kinds(html) == ["_meshfile_geometry", "_meshfile_geometry", "BoxGeometry"]
