"""The viewer waits for you: the URL first (within 2 s), ``--wait`` for a browser, and the
outputs and summary before any "press Enter"."""

from __future__ import annotations

import asyncio
import os
import re
import select
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import urlparse

import pytest

from ftic.cli import main

FTIC = [sys.executable, "-m", "ftic.cli"]


@pytest.fixture(scope="module")
def short_run(run_folder: Path) -> Path:
    return run_folder


def _line(proc: subprocess.Popen[bytes], deadline: float) -> str:
    """The next stderr line of ``proc``, or ``""`` if none comes before ``deadline``."""
    assert proc.stderr is not None
    fd, line = proc.stderr.fileno(), b""
    while not line.endswith(b"\n"):
        if not select.select([fd], [], [], max(deadline - time.monotonic(), 0))[0]:
            return ""
        byte = os.read(fd, 1)  # unbuffered: the next line stays in the pipe
        if not byte:
            break
        line += byte
    return line.decode()


def _start(folder: Path, *extra: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [*FTIC, "view", str(folder), *extra],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()  # ftic stops the server it started on SIGTERM
    proc.wait(timeout=20)
    if proc.stderr is not None:
        proc.stderr.close()


def test_view_prints_its_url_within_two_seconds(short_run: Path) -> None:
    start = time.monotonic()
    proc = _start(short_run, "--no-wait", "--rate", "1")
    try:
        line = _line(proc, start + 2.0)
        assert re.fullmatch(r"viewer at http://127\.0\.0\.1:\d+/static/\n", line), line
        assert proc.poll() is None  # printed before the playback, which lasts 0.5 s
    finally:
        _stop(proc)


async def _browse(web_url: str, proc: subprocess.Popen[bytes], timeout: float) -> None:
    """Connect to the viewer as a browser does, answer meshcat's ``capture_image`` (sent once
    the scene is, to learn that the browser has it) as a browser does, and stay until ``proc``
    ends."""
    import umsgpack
    from tornado.websocket import websocket_connect

    url = urlparse(web_url)
    ws = await websocket_connect(f"ws://{url.hostname}:{url.port}/")
    deadline = time.monotonic() + timeout
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            message = await asyncio.wait_for(ws.read_message(), 0.1)
        except TimeoutError:
            continue
        if message is None:
            break
        if isinstance(message, bytes) and umsgpack.unpackb(message).get("type") == "capture_image":
            await ws.write_message('{"type": "img", "data": "data:image/png;base64,"}')
    ws.close()


def test_wait_holds_the_playback_until_a_browser_connects(short_run: Path) -> None:
    start = time.monotonic()
    proc = _start(short_run, "--wait", "--rate", "inf")
    try:
        url = _line(proc, start + 10.0)
        assert url.startswith("viewer at http://"), url
        assert _line(proc, start + 10.0).startswith("waiting for a browser to connect")
        with pytest.raises(subprocess.TimeoutExpired):
            proc.wait(timeout=1.5)  # no browser: it waits
        asyncio.run(_browse(url.split()[-1], proc, 20.0))
        assert proc.wait(timeout=1) == 0  # connected: it played, and (no terminal) closed
    finally:
        _stop(proc)


def test_run_view_writes_outputs_and_summary_before_press_enter(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "r"
    seen: list[str] = []

    def enter(prompt: str) -> str:
        assert (out / "metrics.json").is_file() and (out / "log.npz").is_file()
        printed = capsys.readouterr()
        seen.append(printed.out)
        assert "simulated in" in printed.out  # the summary came first
        assert prompt.startswith("viewer at http://") and "press Enter" in prompt
        return ""

    monkeypatch.setattr(sys.stdin, "isatty", lambda: True)
    monkeypatch.setattr("builtins.input", enter)
    args = ["run", "--out", str(out), "--set", "sim.duration=0.2", "--no-figures", "--no-replay"]
    assert main([*args, "--view", "--no-wait", "--rate", "inf"]) == 0
    assert len(seen) == 1
