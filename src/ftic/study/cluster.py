"""The Dask cluster a sweep runs on: a local one, or a running one at ``--scheduler``.

:class:`Workers` starts it in the background, so that its worker processes start and load
Pinocchio and the kernels (:func:`warm`) while the client validates the points; and closes it in
the background while the client writes the tables and the figure. A ``--scheduler`` address is
checked for its protocol (:func:`check_scheduler`) before anything, and probed
(:func:`probe_scheduler`) before Dask is given it: a server that is not a Dask scheduler (an SSH
server, an HTTP server) gets one line, where Dask would allocate what its first bytes claim, or
wait forever.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import struct
import threading
from collections.abc import Iterator
from typing import Any

from ftic.errors import ConfigError
from ftic.files import FileError, brief
from ftic.scenario.schema import load_scenario
from ftic.study.point import Task, run_point
from ftic.study.sweep_file import digest

#: How long a scheduler has to send its handshake, and Dask to connect [s].
SCHEDULER_TIMEOUT = 10.0
#: The largest first message a Dask scheduler sends (its handshake is a few hundred bytes).
_MAX_HANDSHAKE = 1 << 20


def check_scheduler(scheduler: str | None) -> None:
    """Refuse a ``--scheduler`` address ftic cannot connect to: only ``tcp://host:port`` (or
    ``host:port``, which Dask reads as tcp). ``tls://`` needs a security configuration ftic does
    not pass, ``ucx://`` the UCX library; Dask fails on them with a traceback.

    Raises:
        ConfigError: another protocol, or no port.
    """
    if scheduler is None:
        return
    protocol, sep, _ = scheduler.partition("://")
    if sep and protocol.lower() != "tcp":
        raise ConfigError(
            f"--scheduler: only tcp:// addresses are supported (tcp://host:8786), got "
            f"{brief(scheduler)}"
        )
    _host_port(scheduler)


def _host_port(scheduler: str) -> tuple[str, int]:
    """``(host, port)`` of ``tcp://host:port``, ``host:port`` or ``tcp://[v6]:port``."""
    address = scheduler.partition("://")[2] if "://" in scheduler else scheduler
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isascii() or not port.isdigit() or int(port) > 65535:
        raise ConfigError(
            f"--scheduler: expected tcp://host:port (tcp://127.0.0.1:8786), got {brief(scheduler)}"
        )
    return host.strip("[]"), int(port)


def probe_scheduler(scheduler: str, timeout: float = SCHEDULER_TIMEOUT) -> None:
    """Check that a Dask scheduler answers at ``scheduler``: one connects, reads the first 8
    bytes of its handshake (the length of the message that follows, which Dask's TCP comm
    writes first) and checks that they are a handshake's length.

    Raises:
        FileError: nothing listens there, nothing was sent within ``timeout`` (an HTTP server
            waits for a request), or something that is not a Dask message (an SSH banner).
    """
    host, port = _host_port(scheduler)
    where = f"the --scheduler address {brief(scheduler)}"
    head = b""
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            while len(head) < 8:
                chunk = sock.recv(8 - len(head))
                if not chunk:
                    break
                head += chunk
    except TimeoutError:
        raise FileError(
            f"{where} sent nothing within {timeout:.0f} s: is it a Dask scheduler? (an HTTP "
            "server, for one, waits for a request)"
        ) from None
    except OSError as exc:
        raise FileError(f"cannot connect to {where}: {exc.strerror or exc}") from None
    length = struct.unpack("<Q", head)[0] if len(head) == 8 else 0
    if not 0 < length <= _MAX_HANDSHAKE:
        if len(head) < 8:
            raise FileError(f"{where} closed the connection at once: is it a Dask scheduler?")
        kind = {b"SSH-": "an SSH server", b"HTTP": "an HTTP server"}.get(head[:4], "")
        raise FileError(
            f"{where} is not a Dask scheduler: it sent {brief(head.decode('latin-1'))}"
            + (f" ({kind})" if kind else "")
        )


@contextlib.contextmanager
def cluster(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A Dask client: of a ``LocalCluster`` (one single-threaded worker process per core, or
    ``workers``), or of the running cluster at ``scheduler``.

    A task whose worker dies is run again on another one once (``allowed-failures: 1`` for the
    local cluster's scheduler; a cluster of your own has its own setting), then reported.

    Raises:
        FileError: the scheduler cannot be reached, or is not a Dask scheduler.
    """
    import dask  # Dask loads in 0.5 s: not for the CLI's other commands
    from distributed import Client, LocalCluster

    if scheduler is not None:
        check_scheduler(scheduler)
        probe_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT:.0f}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise FileError(
                f"cannot connect to the Dask scheduler at {brief(scheduler)}: {exc}"
            ) from None
        with client:
            yield client
        return
    n = workers if workers is not None else len(os.sched_getaffinity(0))
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        local = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            # not Dask's own reports of a shutdown (tasks cancelled at the end, a heartbeat cut
            # short when a warming worker is closed): a point that fails is a row, a cluster
            # that cannot start an exception
            silence_logs=logging.CRITICAL,
        )
    with local, Client(local) as client:
        yield client


def warm() -> None:
    """Run a 10 ms point of the paper's scenario, perturbed, on a worker: its imports
    (Pinocchio, numba's cached kernels) are then loaded, so that the first point's time is its
    own."""
    base = "paper_two_link"
    overrides = ("sim.duration=0.01", "robot.nominal.urdf=null", "robot.nominal.perturbation={}")
    run_point(Task(base, overrides, digest(load_scenario(base, list(overrides))), "none"))


class Workers:
    """A :func:`cluster` started, and its workers warmed (:func:`warm`), in a background
    thread: the points are validated meanwhile. A context manager; :meth:`client` waits for it.

    Args:
        scheduler, workers: as :func:`cluster`'s.
        start: start now; else on :meth:`start` (``ftic sweep`` starts it once the first point
            is valid: a sweep file that is wrong from its first point starts no cluster).
    """

    def __init__(
        self, scheduler: str | None = None, workers: int | None = None, *, start: bool = True
    ) -> None:
        self.scheduler, self.workers = scheduler, workers
        self._stack = contextlib.ExitStack()
        self._ready = threading.Event()
        self._client: Any = None
        self._error: BaseException | None = None
        self._closer: threading.Thread | None = None
        self._thread: threading.Thread | None = None
        if start:
            self.start()

    def start(self) -> None:
        """Start the cluster in the background, if not yet started."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._start, name="ftic-cluster", daemon=True)
            self._thread.start()

    def _start(self) -> None:
        try:
            client = self._stack.enter_context(cluster(self.scheduler, self.workers))
            client.run(warm)
            self._client = client
        except BaseException as exc:  # raised to the client by client() or check()
            self._error = exc
        finally:
            self._ready.set()

    def check(self) -> None:
        """Raise now what the start raised, if it has failed already (else nothing)."""
        if self._ready.is_set() and self._error is not None:
            raise self._error

    def client(self) -> Any:
        """The Dask client, once the cluster is up and warm.

        Raises:
            FileError: the scheduler cannot be reached (what :func:`cluster` raises).
        """
        self.start()
        self._ready.wait()
        if self._error is not None:
            raise self._error
        return self._client

    def close_soon(self) -> None:
        """Start closing the cluster in the background (:meth:`close` waits for it)."""
        if self._thread is None:  # never started: nothing to close
            return
        if self._closer is None:
            self._closer = threading.Thread(target=self._close, name="ftic-cluster-close")
            self._closer.start()

    def _close(self) -> None:
        self._ready.wait()
        with contextlib.suppress(Exception):  # Dask's time-outs at shutdown: the results are
            self._stack.close()  # written already, and a cluster that failed has nothing open

    def close(self) -> None:
        """Close the cluster and wait until its worker processes are gone."""
        self.close_soon()
        if self._closer is not None:
            self._closer.join()

    def __enter__(self) -> Workers:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
