"""A second process that draws a run's figures while the run goes on.

Of a full ``ftic run``, most of the time spent on outputs is not writing: it is importing
matplotlib and yourdfpy (about a second together) and drawing the four figures. None of it
needs the simulation's core. So ``ftic run`` starts an :class:`OutputWorker` first: a fresh
interpreter (``spawn``, so nothing of the parent's state is shared) that imports matplotlib's
Agg canvas and yourdfpy, builds the same robot from the same scenario, and draws a throwaway
figure (matplotlib's first drawing loads its fonts and parsers), then waits. When the run ends,
the figures' data goes to it over a pipe, and it writes ``nominal.urdf`` and draws the figures
while the main process writes the log, the metrics and the replay page. On a machine with a
free core, the imports and most of the drawing leave the user's wall-clock time.

The worker writes only into the folder it is given (the run's staging folder), ignores
SIGINT/SIGTERM (the parent decides; a worker whose parent dies exits at the pipe's end), and
reports a failure as one line that the parent raises as :class:`~ftic.files.FileError`.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import warnings
from pathlib import Path
from typing import Any

from .files import FileError

#: Seconds the parent waits for the worker's answer before drawing the figures itself.
TIMEOUT = 120.0


def _serve(
    conn: Any, config: str, overrides: list[str], urdf: bool, figures: bool, fmt: str
) -> None:
    """The worker's body: never a line on the user's terminal (the parent reports), and no
    traceback whatever happens; its answer goes through the pipe."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    warnings.simplefilter("ignore")  # the parent shows the scenario's warnings, once
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    with contextlib.suppress(BaseException):  # a closed pipe, a dying parent: just end
        _answer(conn, config, overrides, urdf, figures, fmt)


def _answer(
    conn: Any, config: str, overrides: list[str], urdf: bool, figures: bool, fmt: str
) -> None:
    """Prepare, then answer one job (or none, if the pipe closes)."""
    try:
        if figures:
            import matplotlib.backends.backend_agg  # the imports are the point
            import matplotlib.figure  # noqa: F401
        if urdf:
            import yourdfpy  # noqa: F401
        from .experiment import build
        from .outputs import write_extras
        from .scenario import load_scenario

        experiment = build(load_scenario(Path(config), overrides))  # the same, seeded
        if figures:
            _warm_up(experiment)
        job = conn.recv()
    except EOFError:  # the parent is gone, or needs nothing
        return
    except Exception as exc:  # not prepared: the parent does the work itself
        conn.send(("unprepared", f"{type(exc).__name__}: {exc}"))
        return
    if job is None:
        return
    folder, result = job
    try:
        draw = result is not None
        write_extras(result, experiment, folder, figures=draw, urdf=urdf, fmt=fmt)
    except FileError as exc:
        conn.send(("failed", str(exc)))
        return
    except Exception as exc:
        conn.send(("unprepared", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("ok", ""))


def _warm_up(experiment: Any) -> None:
    """Draw the figures of a two-tick run into a scratch folder: matplotlib's first drawing
    loads fonts and builds its mathtext parser, which the real figures then find ready."""
    import tempfile

    from .plots import save_figures
    from .simulation import simulate

    x = experiment
    q, v = x.plant.q.copy(), x.plant.v.copy()
    try:
        tiny = simulate(x.controller, x.plant, x.interaction, x.force, 2 * x.controller.dt)
    finally:
        x.plant.q, x.plant.v = q, v
        x.controller.reset()
    with tempfile.TemporaryDirectory(prefix="ftic-warm-") as tmp:
        save_figures(tiny, Path(tmp))


class OutputWorker:
    """Figures and ``nominal.urdf`` of one run, written by a second process.

    Args:
        config: the scenario file of the run, and ``overrides`` its ``--set`` assignments: the
            worker builds the same robot for ``nominal.urdf``.
        urdf: write ``nominal.urdf``.
        figures: draw ``figures/``, as ``fmt`` files (``png``, ``svg``, ``pdf``).

    Use :meth:`submit` once the run has ended, then :meth:`wait`; :meth:`close` in any case.
    """

    def __init__(
        self, config: Path, overrides: list[str], *, urdf: bool, figures: bool, fmt: str = "png"
    ) -> None:
        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self.urdf, self.figures = urdf, figures
        self._process = ctx.Process(
            target=_serve,
            args=(child, str(config), list(overrides), urdf, figures, fmt),
            daemon=True,
            name="ftic-outputs",
        )
        self._process.start()
        child.close()
        self._submitted = False

    def submit(self, folder: Path, result: Any) -> None:
        """Hand over the run: write into ``folder``; draw ``result``'s figures if it is given
        (``None``: no figures this time)."""
        try:
            self._conn.send((Path(folder), result if self.figures else None))
            self._submitted = True
        except (OSError, ValueError):  # the worker died: wait() says so
            self._submitted = False

    def wait(self) -> bool:
        """Block until the worker has written its files. Returns ``False`` if it could not do
        the job (not prepared, gone): the caller then writes them itself.

        Raises:
            FileError: the worker could not write a file (a full disk…), naming it.
        """
        if not self._submitted:
            return False
        try:
            if not self._conn.poll(TIMEOUT):
                return False
            status, message = self._conn.recv()
        except (EOFError, OSError):
            return False
        if status == "failed":
            raise FileError(message)
        return status == "ok"

    def close(self) -> None:
        """End the worker (it exits when the pipe closes; killed if it lingers)."""
        self._conn.close()
        self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()
