"""A second process that draws a run's figures while the run goes on.

Of a full ``ftic run``, most of the time spent on outputs is not writing: it is importing
matplotlib and yourdfpy (about a second together) and drawing the four figures. None of it
needs the simulation's core. So ``ftic run`` starts an :class:`OutputWorker` first: a second
process (forked before the parent has loaded anything heavy, :func:`start_method`) that
imports matplotlib's Agg canvas and yourdfpy (not Pinocchio, numba or the scenario models: it
needs none of them), draws a throwaway figure (matplotlib's first drawing loads its fonts and
parsers), then waits. Once the experiment is built, the run's joint names and duration come
(:class:`Prepare`), and it draws a stand-in on a sheet of their figures' width, so that their
ticks and text are ready (:func:`ftic.outputs.plots.prepare_figures`). When the run ends, what the
figures
draw and the nominal model, as plain data (:class:`ftic.outputs.extras.Extras`), go to it over a
pipe,
and it writes ``nominal.urdf`` and the figures while the main process writes the log, the
metrics and the replay page. On a machine with a free core, the imports and most of the drawing
leave the user's wall-clock time.

The worker writes only into the folder it is given (the run's staging folder), ignores
SIGINT/SIGTERM (the parent decides; a worker whose parent dies exits at the pipe's end), and
reports a failure as one line that the parent raises as :class:`~ftic.files.FileError`.
"""

from __future__ import annotations

import contextlib
import gc
import multiprocessing
import os
import signal
import sys
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ftic.files import FileError
from ftic.outputs.extras import write_extras
from ftic.outputs.plots import prepare_figures

#: Seconds the parent waits for the worker's answer before drawing the figures itself.
TIMEOUT = 120.0


def start_method() -> str:
    """``fork`` on Linux while this process has a single thread, else ``spawn``.

    ``ftic run`` starts the worker first thing, when the parent holds little more than its
    command line, and a fork is ready at once where a fresh interpreter takes about 0.2 s to
    start. Forking is safe only without other threads (one could hold a lock the child then
    waits on forever), and not on macOS.
    """
    single = threading.active_count() == 1
    return "fork" if sys.platform.startswith("linux") and single else "spawn"


def _serve(conn: Any, figures: bool, parent_end: Any) -> None:
    """The worker's body: never a line on the user's terminal (the parent reports), and no
    traceback whatever happens; its answer goes through the pipe. ``parent_end`` is the
    parent's end of it, which a forked worker holds too: closed, so that the pipe ends when
    the parent does."""
    parent_end.close()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    warnings.simplefilter("ignore")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    with contextlib.suppress(BaseException):  # a closed pipe, a dying parent: just end
        _answer(conn, figures)


def _answer(conn: Any, figures: bool) -> None:
    """Prepare (import, warm up), then answer one job (or none, if the pipe closes)."""

    try:
        if figures:
            _warm_up()
        _import_yourdfpy()
        gc.freeze()  # what is loaded stays: the collector need not walk it while drawing
        job = conn.recv()
        while isinstance(job, Prepare):  # the run's joints are known: their sheet, drawn once
            if figures:
                prepare_figures(job.names, job.duration)
            job = conn.recv()
    except EOFError:  # the parent is gone, or needs nothing
        return
    except Exception as exc:  # not prepared: the parent does the work itself
        conn.send(("unprepared", f"{type(exc).__name__}: {exc}"))
        return
    if job is None:
        return
    folder, extras = job
    try:
        write_extras(extras, folder)
    except FileError as exc:
        conn.send(("failed", str(exc)))
        return
    except Exception as exc:
        conn.send(("unprepared", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("ok", ""))


#: What trimesh (which yourdfpy imports whole) imports only if it can, and nominal.urdf never
#: uses: scipy alone is two thirds of yourdfpy's import time.
OPTIONAL = ("scipy", "networkx")


def _import_yourdfpy() -> None:
    """Import yourdfpy (and its lxml) for nominal.urdf, without trimesh's optional modules.

    trimesh works without scipy and networkx (it catches their ImportError), and yourdfpy's
    URDF writer calls neither. A ``None`` in :data:`sys.modules` makes an import raise
    ImportError, so the worker blocks them for the duration of the import, then unblocks
    them: about 0.2 s instead of 0.65 s of CPU, for the same file (checked in the tests).
    """
    blocked = [name for name in OPTIONAL if name not in sys.modules]
    for name in blocked:
        sys.modules[name] = None  # type: ignore[assignment]
    try:
        import lxml.etree  # noqa: F401 - yourdfpy's, for nominal.urdf: the imports are the point
        import yourdfpy  # noqa: F401
    finally:
        for name in blocked:
            if sys.modules.get(name) is None:
                del sys.modules[name]


def _warm_up() -> None:
    """Draw the figures of a stand-in run of two joints: matplotlib's first drawing loads its
    fonts and sets up its renderer, which the real figures then find ready (and, if the run's
    joint names are as short, its sheet too)."""

    prepare_figures(["a", "b"])


@dataclass(frozen=True)
class Prepare:
    """What the run's figures will show, known once its experiment is built: the worker draws
    a stand-in on a sheet of their width (:func:`ftic.outputs.plots.prepare_figures`) while the run
    goes on."""

    names: list[str]
    duration: float


class OutputWorker:
    """``nominal.urdf`` and the figures of one run, written by a second process.

    Args:
        figures: the run will draw figures (the worker warms matplotlib up for them).

    Use :meth:`submit` once the run has ended, then :meth:`wait`; :meth:`close` in any case.
    """

    def __init__(self, *, figures: bool = True) -> None:
        ctx: Any = multiprocessing.get_context(start_method())  # a fork or a spawn context
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(
            target=_serve, args=(child, figures, self._conn), daemon=True, name="ftic-outputs"
        )
        self._process.start()
        child.close()
        self._sender: threading.Thread | None = None
        self._sent = False
        self._answered = False

    def prepare(self, names: list[str], duration: float) -> None:
        """Say, before the run, the joint names and duration its figures will show: the worker
        gets their sheet ready while the run goes on (a few bytes: this never blocks)."""
        with contextlib.suppress(OSError, ValueError):  # the worker died: wait() says so
            self._conn.send(Prepare(list(names), float(duration)))

    def submit(self, folder: Path, extras: Any) -> None:
        """Hand over the run's :class:`~ftic.outputs.extras.Extras`, to be written into ``folder``,
        without waiting: a thread sends them while the worker is still getting ready (a pipe
        takes only 64 KB before its reader reads)."""

        def send() -> None:
            try:
                self._conn.send((Path(folder), extras))
                self._sent = True
            except (OSError, ValueError):  # the worker died: wait() says so
                self._sent = False

        self._sender = threading.Thread(target=send, name="ftic-outputs-send", daemon=True)
        self._sender.start()

    def wait(self) -> bool:
        """Block until the worker has written its files. Returns ``False`` if it could not do
        the job (not prepared, gone): the caller then writes them itself.

        Raises:
            FileError: the worker could not write a file (a full disk…), naming it.
        """
        if self._sender is None:
            return False
        self._sender.join(TIMEOUT)
        if not self._sent:
            return False
        try:
            if not self._conn.poll(TIMEOUT):
                return False
            status, message = self._conn.recv()
        except (EOFError, OSError):
            return False
        self._answered = True
        if status == "failed":
            raise FileError(message)
        return status == "ok"

    def close(self) -> None:
        """End the worker (it exits when the pipe closes; killed if it lingers, and at once
        once it has answered: its files are written and closed, and an interpreter holding
        matplotlib and scipy takes a quarter of a second to tear down)."""
        self._conn.close()
        if self._answered:
            self._process.kill()
        self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()
