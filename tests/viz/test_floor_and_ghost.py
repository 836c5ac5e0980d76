"""The replay's floor lies below the robot's reachable workspace (the paper arm no longer sinks
into it at 9.2 s) and the reference's ghost robot is a colour that shows (it was white on grey):
looked at in headless Chromium."""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image

from browser import CHROMIUM, HEADLESS
from ftic.cli import main
from ftic.robot import load_robot
from ftic.sim.logfile import read_log
from ftic.viz.scene import GHOST_COLOR, Scene

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("paper") / "run"
    assert main(["run", "--out", str(out), "--no-figures", "--set", "sim.duration=9.5"]) == 0
    return out


def test_no_joint_of_the_run_goes_below_the_floor(paper_run: Path) -> None:
    robot = load_robot(ROOT / "robots/two_link.urdf", frame="tool")
    scene = Scene(robot, None, None)
    log = read_log(paper_run / "log.npz")
    lowest = min(float(scene.positions(q)[:, 2].min()) for q in log["q"][::50])
    assert lowest < -0.2  # the arm does swing below its base
    assert scene.floor < lowest
    assert scene.floor > -2.0 * scene.reach  # and the floor stays in the picture


def _screenshot(url: str, tmp: Path) -> np.ndarray:
    png = tmp / "shot.png"
    for attempt in range(3):  # headless Chromium now and then hangs at start-up: try again
        proc = subprocess.Popen(
            [
                *HEADLESS,
                "--disable-gpu",
                f"--user-data-dir={tmp / f'profile{attempt}'}",
                "--window-size=1200,800",
                "--hide-scrollbars",
                "--virtual-time-budget=4000",
                f"--screenshot={png}",
                url,
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            proc.wait(timeout=40)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            continue
        assert proc.returncode == 0 and png.is_file()
        return (image.imread(str(png))[..., :3] * 255).astype(int)
    raise AssertionError(f"Chromium hung three times on {url}")


@pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason="no Chromium (apt-get install chromium)")
def test_at_9_2_s_the_arm_and_its_ghost_both_show(paper_run: Path, tmp_path: Path) -> None:
    assert GHOST_COLOR != 0xFFFFFF
    px = _screenshot(f"{(paper_run / 'replay.html').as_uri()}#t=9.2", tmp_path)
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    ghost = ((b - g > 60) & (r - g > 40)).sum()  # violet
    link2 = ((r - b > 100) & (r > 200) & (g > 90)).sum()  # the second link's orange
    # before: 0 and 0 (link 2 under the floor, the ghost a white sliver on it)
    assert ghost > 3000 and link2 > 1500, (ghost, link2)
