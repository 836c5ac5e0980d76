"""The meshcat server a :class:`~ftic.viz.live.LiveViewer` starts, tied to this process.

Light to import (no Pinocchio, no meshcat): ``ftic view`` spawns the server first and loads the
robot while the server starts, so the URL is printed as soon as possible.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib.util
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO

from ftic.errors import FticError

#: Seconds a connected browser has to draw the scene before the playback starts anyway
#: (:meth:`ftic.viz.live.LiveViewer.wait_for_browser`).
LOAD_TIMEOUT = 30.0
#: Seconds to wait for a meshcat server that :class:`LiveViewer` starts to print its URLs.
SERVER_START_TIMEOUT = 30.0


#: The environment variable naming the interface the meshcat server's web page listens on
#: (default :data:`DEFAULT_HOST`; ``0.0.0.0`` to serve other machines, at your own risk).
HOST_VARIABLE = "FTIC_VIEWER_HOST"
#: Where the web page listens unless :data:`HOST_VARIABLE` asks otherwise: this machine only.
DEFAULT_HOST = "127.0.0.1"
#: The server, started as ``python -m meshcat.servers.zmqserver`` with one change: its web
#: page listens on ``argv[1]`` (meshcat's own binds every interface; its ZeroMQ socket is
#: already on 127.0.0.1).
LAUNCH = (
    "import runpy, sys, tornado.web as w; listen, host = w.Application.listen, sys.argv.pop(1)\n"
    "w.Application.listen = lambda app, port, address=None, **kw: "
    "listen(app, port, address or host, **kw)\n"
    "runpy.run_module('meshcat.servers.zmqserver', run_name='__main__', alter_sys=True)"
)


class ViewerError(FticError, RuntimeError):
    """The viewer cannot be started, reached or fed (no server, bad log)."""


def die_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` that makes a child get SIGKILL when this process dies (Linux only).

    ``prctl(PR_SET_PDEATHSIG, SIGKILL)``: the kernel kills the child when the thread that started
    it ends, even if this process is SIGKILLed. Elsewhere: ``None`` (no such guarantee).
    """
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    parent = os.getpid()
    args = (ctypes.c_int(1), ctypes.c_ulong(signal.SIGKILL), *[ctypes.c_ulong(0)] * 3)

    def preexec() -> None:
        prctl(*args)  # PR_SET_PDEATHSIG = 1
        if os.getppid() != parent:  # the parent died before that: do not outlive it
            os.kill(os.getpid(), signal.SIGKILL)

    return preexec


def stop_server(proc: subprocess.Popen[bytes]) -> None:
    """Kill a server's whole process group and reap it; harmless if that is done already."""
    if proc.returncode is None:  # not reaped, so its pid (and process group) is still its own
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired, ChildProcessError):
        proc.wait(timeout=5)


class SpawnedServer:
    """``python -m meshcat.servers.zmqserver``, started as meshcat does but tied to this process,
    its web page on 127.0.0.1 only (unless :data:`HOST_VARIABLE` says otherwise).

    It runs in its own session (process group, so that :func:`stop_server` kills all of it), and
    gets SIGKILL when this process dies (:func:`die_with_parent`). Its output goes to an
    unlinked file, opened for appending, which :meth:`urls` polls for the two URLs it prints
    and :meth:`browsers` for the websockets it opens and closes (closed by :meth:`stop`).

    Raises:
        ViewerError: it cannot be started.
    """

    def __init__(self) -> None:
        spec = importlib.util.find_spec("meshcat")
        if spec is None or spec.origin is None:
            raise ViewerError("cannot start a meshcat server: meshcat is not installed")
        site = str(Path(spec.origin).resolve().parents[1])
        env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join(filter(None, [site, os.getenv("PYTHONPATH")])),
        }
        host = os.environ.get(HOST_VARIABLE) or DEFAULT_HOST
        args = [sys.executable, "-u", "-c", LAUNCH, host]
        self._log: IO[bytes] = tempfile.TemporaryFile(mode="a+b")
        try:
            self.proc = subprocess.Popen(
                args,
                stdin=subprocess.DEVNULL,
                stdout=self._log,
                stderr=subprocess.STDOUT,
                env=env,
                start_new_session=True,
                preexec_fn=die_with_parent(),
            )
        except (OSError, subprocess.SubprocessError) as exc:
            self._log.close()
            raise ViewerError(f"cannot start a meshcat server: {exc}") from None

    def urls(self, timeout: float) -> tuple[str, str]:
        """Its ZeroMQ URL and web URL, once printed; the server is stopped if they are not.

        Raises:
            ViewerError: it exits, or prints no URLs within ``timeout`` seconds.
        """
        proc, log = self.proc, self._log
        try:
            deadline = time.monotonic() + timeout
            while True:
                out = os.pread(log.fileno(), 1 << 16, 0).decode("utf-8", "replace")
                urls = [re.search(rf"^{k}=(\S+)\r?\n", out, re.M) for k in ("zmq_url", "web_url")]
                if urls[0] and urls[1]:
                    return urls[0][1], urls[1][1]
                if proc.poll() is not None:
                    last = (out.strip().splitlines() or ["no output"])[-1][:200]
                    raise ViewerError(
                        f"the meshcat server exited with code {proc.returncode} ({last})"
                    )
                if time.monotonic() > deadline:
                    raise ViewerError(f"the meshcat server printed no URL within {timeout:g} s")
                time.sleep(0.02)
        except BaseException:
            self.stop()
            raise

    def browsers(self) -> int | None:
        """How many browsers (websockets) are connected now, from the ``opened:`` and
        ``closed:`` lines the server prints for each; ``None`` once the log is closed."""
        if self._log.closed:
            return None
        with contextlib.suppress(OSError):
            out, size = b"", os.fstat(self._log.fileno()).st_size
            while len(out) < size:
                more = os.pread(self._log.fileno(), 1 << 20, len(out))
                if not more:
                    break
                out += more
            lines = out.decode("utf-8", "replace").splitlines()
            return sum(x.startswith("opened:") for x in lines) - sum(
                x.startswith("closed:") for x in lines
            )
        return None

    def stop(self) -> None:
        """Kill the server; idempotent."""
        stop_server(self.proc)
        self._log.close()


def spawn_server() -> SpawnedServer:
    """Start a meshcat server without waiting for it (:meth:`SpawnedServer.urls` waits)."""
    return SpawnedServer()


def start_server(timeout: float) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start a meshcat server and wait for its URLs.

    Returns:
        The server process, its ZeroMQ URL and its web URL.

    Raises:
        ViewerError: it cannot be started, exits, or prints no URLs within ``timeout`` seconds.
    """
    server = SpawnedServer()
    zmq_url, web_url = server.urls(timeout)
    server._log.close()  # nothing reads it now
    return server.proc, zmq_url, web_url
