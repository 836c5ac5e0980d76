"""A viewer failure stops the viewer, never the run: ``ftic run --view`` whose browser (a real
headless Chromium) connects and is killed, or whose meshcat server dies, finishes with exit 0
and its outputs, with at most one ``warning:`` line about the viewer."""

from __future__ import annotations

import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import IO

import pytest

from browser import CHROMIUM, HEADLESS

FTIC = [sys.executable, "-m", "ftic.cli"]
#: 6 s of the paper's scenario at real time: the AIM → PIM switch at 8 s is not reached, but
#: the browser is killed while frames flow, which is what broke the run
RUN = ["run", "paper_two_link", "--view", "--no-replay", "--rate", "1", "--set", "sim.duration=6"]


def _lines_until(stream: IO[bytes] | None, pattern: str, timeout: float) -> list[str]:
    """Lines of ``stream`` (a pipe) up to the first matching ``pattern``."""
    assert stream is not None
    fd, seen, buf = stream.fileno(), [], b""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not select.select([fd], [], [], 0.2)[0]:
            continue
        byte = os.read(fd, 1)
        if not byte:
            break
        buf += byte
        if byte == b"\n":
            seen.append(buf.decode())
            buf = b""
            if re.search(pattern, seen[-1]):
                return seen
    raise AssertionError(f"no line matching {pattern!r} in {timeout} s: {seen}")


def _running(out: Path, proc: subprocess.Popen[bytes], timeout: float) -> None:
    """Wait until the run of ``proc`` into ``out`` has streamed its first simulated second."""
    chunks = out.parent / f".{out.name}.partial" / "log.chunks"
    deadline = time.monotonic() + timeout
    while not (chunks.is_dir() and any(chunks.iterdir())):
        assert proc.poll() is None and time.monotonic() < deadline, "the run did not start"
        time.sleep(0.05)


def _finish(proc: subprocess.Popen[bytes], before: list[str]) -> tuple[int, str]:
    """Wait for ``proc``; its exit code and its whole stderr."""
    assert proc.stderr is not None
    try:
        rest = proc.stderr.read()
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()
    return proc.returncode, "".join(before) + rest.decode()


def _check_outputs(out: Path, code: int, err: str) -> None:
    assert code == 0, err
    assert not re.search(r"^error:", err, re.M), err
    viewer_warnings = [line for line in err.splitlines() if "live viewer" in line]
    assert len(viewer_warnings) <= 1, err
    for name in ("log.npz", "metrics.json", "scenario.yaml", "figures/torque.png"):
        assert (out / name).is_file(), (name, err)


def _browser(url: str, profile: Path) -> subprocess.Popen[bytes]:
    """A headless Chromium on ``url`` that stays open (its remote-debugging port keeps it)."""
    return subprocess.Popen(
        [
            *HEADLESS,
            "--disable-gpu",
            "--remote-debugging-port=0",
            f"--user-data-dir={profile}",
            url,
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


@pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason="no Chromium (apt-get install chromium)")
@pytest.mark.parametrize("after", [1.0, 3.0])
def test_killing_the_browser_never_kills_the_run(tmp_path, after):
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [*FTIC, *RUN, "--wait", "--out", str(out)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    browser = None
    try:
        seen = _lines_until(proc.stderr, r"^viewer at ", 120)
        url = re.search(r"http://\S+", seen[-1]).group()  # type: ignore[union-attr]
        browser = _browser(url, tmp_path / "profile")
        _running(out, proc, 60)  # so the browser connected: --wait starts the run only then
        time.sleep(after)
        assert proc.poll() is None  # still running: the browser is killed mid-run
        os.killpg(browser.pid, signal.SIGKILL)
        browser.wait(timeout=10)
        code, err = _finish(proc, seen)
    finally:
        if browser is not None and browser.poll() is None:
            os.killpg(browser.pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if proc.stderr is not None:
            proc.stderr.close()
    _check_outputs(out, code, err)


def test_a_server_that_dies_mid_run_stops_only_the_viewer(tmp_path):
    """Deterministic: the meshcat server (``--zmq-url``) is killed while frames flow; the viewer
    stops with exactly one warning line and the run writes everything."""
    server = subprocess.Popen(
        [sys.executable, "-m", "meshcat.servers.zmqserver"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    out = tmp_path / "run"
    try:
        zmq_url = _lines_until(server.stdout, r"zmq_url=", 60)[-1].split("zmq_url=")[1].strip()
        proc = subprocess.Popen(
            [*FTIC, *RUN, "--no-wait", "--zmq-url", zmq_url, "--out", str(out)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
        seen = _lines_until(proc.stderr, r"^viewer at ", 120)
        _running(out, proc, 60)
        time.sleep(1.0)
        os.killpg(server.pid, signal.SIGKILL)
        code, err = _finish(proc, seen)
    finally:
        if server.poll() is None:
            os.killpg(server.pid, signal.SIGKILL)
        server.wait(timeout=10)
        if server.stdout is not None:
            server.stdout.close()
    _check_outputs(out, code, err)
    assert re.search(r"^warning: the live viewer stopped \(.*\); the run goes on", err, re.M), err
