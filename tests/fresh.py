"""Running code in a new Python interpreter, for tests that look at what an import loads; and
``ftic`` in a process of its own, for tests that signal it."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any


def fresh(code: str) -> Any:
    """Run ``code`` in a new interpreter; it may bind ``out`` (JSON), which is returned.

    ``loaded`` is bound before ``code`` runs: a function giving the top-level names of the
    modules loaded so far.
    """
    script = (
        "import json, sys\n"
        "out = None\n"
        "def loaded():\n"
        "    return sorted({m.split('.')[0] for m in sys.modules})\n"
        f"{code}\n"
        "print(json.dumps(out))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True
    )
    return json.loads(done.stdout.splitlines()[-1])


@contextlib.contextmanager
def ftic_process(args: list[str]) -> Iterator[subprocess.Popen[str]]:
    """``python -m ftic.cli ARGS`` in a session of its own (stderr piped, as text); ended with
    its children (SIGTERM, then SIGKILL) if it still runs when the block ends."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "ftic.cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        yield proc
    finally:
        stop(proc)


def stop(proc: subprocess.Popen[Any]) -> None:
    """End a process started in a session of its own, and its children: SIGTERM, then SIGKILL
    after 10 s."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def until(proc: subprocess.Popen[str], ready: Callable[[], bool], timeout: float = 120.0) -> bool:
    """Poll ``ready()`` until it holds, ``proc`` has ended or ``timeout`` seconds have passed;
    returns its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if ready():
            return True
        time.sleep(0.005)
    return ready()
