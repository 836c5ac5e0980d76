"""One point of a sweep, as a Dask task: :func:`run_point` runs it as ``ftic run`` does, in a
temporary folder, and returns plain data (its status, its ``metrics.json``, its files if kept).

It sits on top of the single-run API (:func:`~ftic.scenario.load_scenario`,
:func:`~ftic.sim.builder.build`, :func:`~ftic.outputs.run.stream_run`,
:func:`~ftic.outputs.run.write_outputs`), and writes only what the sweep keeps: a point whose
folder is not kept writes no ``log.npz`` and no ``nominal.urdf`` (its metrics are the same, bit
for bit: they come from the stream).
"""

from __future__ import annotations

import os
import socket
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from ftic.errors import ConfigError, FticError
from ftic.outputs.extras import write_extras
from ftic.outputs.run import extras, stream_run, write_outputs
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build
from ftic.study.sweep_file import digest

Keep = Literal["none", "failed", "all"]
KEEP: tuple[Keep, ...] = ("none", "failed", "all")
#: A point's status: it ran to the end, its simulation diverged, or it could not run.
STATUSES = ("ok", "diverged", "error")


@dataclass(frozen=True)
class Task:
    """What a worker needs to run one point (plain data: it travels to the cluster).

    Attributes:
        base: the base scenario (an absolute path or a shipped name).
        overrides: the point's ``--set`` assignments.
        digest: the hash the client computed, which the worker's scenario must match.
        keep: which folders to send back (``none``, ``failed``, ``all``).
    """

    base: str
    overrides: tuple[str, ...]
    digest: str
    keep: Keep

    def kept(self, status: str) -> bool:
        """Whether a point that ended with ``status`` sends its folder back."""
        return self.keep == "all" or (self.keep == "failed" and status != "ok")


def _set_options(overrides: tuple[str, ...]) -> list[str]:
    """The point's overrides as ``ftic run`` options: ``--set A --set B…``."""
    return [x for assignment in overrides for x in ("--set", assignment)]


def run_point(task: Task) -> dict[str, Any]:
    """Run one point as ``ftic run`` does, into a temporary folder (the Dask task).

    Never raises for what a point can do wrong: the outcome is in the returned dict, ``status``
    (``ok``, ``diverged``, ``error``), ``message``, ``wall_time`` [s], ``metrics`` (the text of
    ``metrics.json``, or ``None``), ``files`` (the folder's files, relative path → bytes, when
    ``keep`` asks for them, else ``None``), ``cpu_time`` [s] (the worker process's) and
    ``worker`` (host and pid).
    """

    start, cpu = time.perf_counter(), time.process_time()
    out: dict[str, Any] = {"status": "error", "message": "", "metrics": None, "files": None}
    out["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    try:
        with warnings.catch_warnings(), tempfile.TemporaryDirectory(prefix="ftic-point-") as tmp:
            warnings.simplefilter("ignore")  # the client showed them when it validated the point
            out.update(_run(task, Path(tmp)))
    except Exception as exc:  # a point that cannot run is a row, not the end of the sweep
        out["message"] = str(exc) if isinstance(exc, FticError) else f"{type(exc).__name__}: {exc}"
    out["wall_time"] = time.perf_counter() - start
    out["cpu_time"] = time.process_time() - cpu
    return out


def _run(task: Task, folder: Path) -> dict[str, Any]:
    """The point's run into ``folder``: ``status``, ``message``, ``metrics``, ``files``."""
    scenario = load_scenario(task.base, list(task.overrides))
    mine = digest(scenario)
    if mine != task.digest:
        raise ConfigError(
            f"this worker resolves the point to another scenario (hash {mine[:12]}, the "
            f"client's {task.digest[:12]}): workers need the same ftic and the same files "
            "at the same paths as the client"
        )
    experiment = build(scenario)
    run = stream_run(experiment, folder)  # as ftic run: the same metrics, bit for bit
    if run.status == "interrupted":
        raise run.failure
    status = "ok" if run.status == "complete" else "diverged"
    kept = task.kept(status)
    write_outputs(
        run.result,
        experiment,
        folder,
        figures=False,
        replay=False,
        metrics=run.metrics,
        chunks=run.chunks.folder,
        warnings=run.warnings,
        urdf=False,
        log=kept,
        command=["ftic", "run", str(task.base), *_set_options(task.overrides)],
    )
    run.chunks.remove()
    files = None
    if kept:  # nominal.urdf only for a folder that is kept: yourdfpy loads in 0.4 s
        write_extras(extras(run.result, experiment, figures=False, urdf=True), folder)
        files = {
            str(f.relative_to(folder)): f.read_bytes()
            for f in sorted(folder.rglob("*"))
            if f.is_file()
        }
    return {
        "status": status,
        "message": "" if run.failure is None else str(run.failure),
        "metrics": (folder / "metrics.json").read_text("utf-8"),
        "files": files,
    }
