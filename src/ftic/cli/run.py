"""``ftic run [CONFIG] [--out DIR] [--set key=value …]``: run a scenario into a folder.

Writes ``log.npz``, ``metrics.json``, ``scenario.yaml``, ``figures/`` and ``replay.html`` into
``DIR`` (default ``results/<scenario name>/``) through :class:`~ftic.outputs.run.RunFolder`: a
run that fails, diverges over a complete one, or is interrupted never touches the previous
outputs.

This module starts the output worker, a forked process, before anything heavy is loaded;
:mod:`.running` (the simulation and its outputs) is imported after it.
"""

from __future__ import annotations

import argparse
import os
from typing import Any

from ftic.cli.common import config_path
from ftic.outputs.worker import OutputWorker
from ftic.scenario.schema import robot_overrides


def main(args: argparse.Namespace) -> int:
    path = config_path(args.config)
    overrides = robot_overrides(args.robot) + args.overrides
    worker = _worker(args)
    try:
        # Imported only now: the worker is forked before Pinocchio, numba and the rest load
        # (start-up and memory of the forked process; see ftic.outputs.worker).
        from ftic.cli.running import run_into_folder

        return run_into_folder(args, path, overrides, worker)
    finally:
        if worker is not None:
            worker.close()


def _worker(args: argparse.Namespace) -> Any:
    """An :class:`~ftic.outputs.worker.OutputWorker` for the figures and nominal.urdf, started
    before anything else so its imports overlap the run; ``None`` with a single core (it would
    only compete with the simulation) or with ``FTIC_WORKER=0``."""
    if os.environ.get("FTIC_WORKER", "1") == "0" or len(os.sched_getaffinity(0)) < 2:
        return None
    try:
        return OutputWorker(figures=not args.no_figures)
    except (OSError, RuntimeError):  # no second process here: the run writes everything itself
        return None
