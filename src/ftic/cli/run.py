"""``ftic run [CONFIG] [--out DIR] [--set key=value …]``: run a scenario into a folder.

Writes ``log.npz``, ``metrics.json``, ``scenario.yaml``, ``figures/`` and ``replay.html`` into
``DIR`` (default ``results/<scenario name>/``) through :class:`~ftic.outputs.RunFolder`: a run
that fails, diverges over a complete one, or is interrupted never touches the previous outputs.
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
from pathlib import Path
from typing import Any

from ..errors import ConfigError, OutputExists, RunInterrupted, SimulationDiverged
from ..files import show_path
from .common import (
    checked,
    exit_code,
    held_warnings,
    print_error,
    print_warning,
    release,
    signal_name,
)


def add_parser(sub: Any) -> argparse.ArgumentParser:
    run = sub.add_parser("run", help="run a scenario and write its log, metrics and figures")
    run.add_argument(
        "config",
        nargs="?",
        help="scenario YAML file or the name of a shipped scenario (default: paper_two_link)",
    )
    run.add_argument("--out", type=Path, help="output folder (default: results/<name>/)")
    override_option(run)
    run.add_argument(
        "--robot",
        metavar="NAME_OR_URDF",
        help="run the scenario on another arm: a name from 'ftic robots' or a URDF file "
        "(its interaction frame and locked joints become the arm's defaults)",
    )
    run.add_argument("--no-figures", action="store_true", help="skip the figures")
    run.add_argument(
        "--figure-format",
        choices=("png", "svg", "pdf"),
        default="png",
        help="format of the figures (default png; svg or pdf for papers)",
    )
    run.add_argument("--no-replay", action="store_true", help="skip replay.html")
    run.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an output folder even if it holds files ftic did not write",
    )
    viewer_options(run)
    run.add_argument("--view", action="store_true", help="animate the run in a live Meshcat viewer")
    return run


def override_option(p: argparse.ArgumentParser) -> None:
    """``--set KEY=VALUE`` (repeatable), shared by the commands that load a scenario."""
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value, e.g. --set controller.phi.k1=10 (repeatable)",
    )


def viewer_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--zmq-url", help="connect to a running meshcat server (default: start one on localhost)"
    )
    p.add_argument(
        "--rate",
        type=_positive,
        default=1.0,
        help="viewer speed, simulated seconds per second (default 1: real time; inf: no pacing)",
    )
    p.add_argument(
        "--wait",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="hold the start until a browser has connected to the viewer "
        "(default: wait when run in a terminal)",
    )


def show_viewer(viewer: Any, wait: bool | None) -> None:
    """Print the viewer's URL at once; then, if ``wait`` (default: in a terminal), wait for a
    browser to connect."""
    print(f"viewer at {viewer.url()}", file=sys.stderr, flush=True)
    if wait if wait is not None else sys.stdin.isatty():
        print(
            "waiting for a browser to connect (open the URL; --no-wait starts at once)",
            file=sys.stderr,
            flush=True,
        )
        viewer.wait_for_browser()


_positive = checked(float, lambda x: x > 0, "a number > 0")


def config_path(config: str | None) -> Path:
    """The scenario file ``config`` names: a path, or the name of a shipped scenario."""
    from ..resources import scenario_path

    try:
        return scenario_path(config)
    except FileNotFoundError as exc:
        raise ConfigError(str(exc)) from None


def _progress(name: str) -> Any:
    if not sys.stderr.isatty():
        return None

    def show(fraction: float) -> None:
        end = "\n" if fraction >= 1.0 else ""
        print(f"\rrunning {name}: {fraction:4.0%}", end=end, file=sys.stderr, flush=True)

    return show


def _wait_then_close(viewer: Any) -> None:
    """Keep a viewer we started open until the user is done (never waits without a terminal)."""
    if sys.stdin.isatty():
        try:
            input(f"viewer at {viewer.url()}; press Enter to close it ")
        except (EOFError, KeyboardInterrupt):
            pass
    viewer.close()


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except (OSError, RuntimeError, ValueError):
        return False


def main(args: argparse.Namespace) -> int:
    from ..scenario import robot_overrides

    path = config_path(args.config)
    overrides = robot_overrides(args.robot) + args.overrides
    worker = _worker(args)
    try:
        return _run(args, path, overrides, worker)
    finally:
        if worker is not None:
            worker.close()


def _worker(args: argparse.Namespace) -> Any:
    """An :class:`~ftic.worker.OutputWorker` for the figures and nominal.urdf, started before
    anything else so its imports overlap the run; ``None`` with a single core (it would only
    compete with the simulation) or with ``FTIC_WORKER=0``."""
    if os.environ.get("FTIC_WORKER", "1") == "0" or len(os.sched_getaffinity(0)) < 2:
        return None
    from ..worker import OutputWorker

    try:
        return OutputWorker(figures=not args.no_figures)
    except (OSError, RuntimeError):  # no second process here: the run writes everything itself
        return None


def _run(args: argparse.Namespace, path: Path, overrides: list[str], worker: Any) -> int:
    from ..experiment import build
    from ..metrics import summary_table
    from ..outputs import OUTPUTS, RunFolder, extras, stream_run, write_extras, write_outputs
    from ..scenario import load_scenario

    with held_warnings() as caught:
        scenario = load_scenario(path, overrides)
        experiment = build(scenario)
    release(caught)
    if worker is not None:  # the figures' joints and span: it readies their sheet meanwhile
        worker.prepare(experiment.robot.joint_names, scenario.duration)
    # What is loaded now lives as long as this process, which makes one run: the garbage
    # collector need not walk it again each time the run's outputs allocate (about 0.1 s).
    gc.freeze()
    out: Path = args.out if args.out is not None else Path("results") / scenario.name
    if path.name in OUTPUTS and _same_file(path.parent, out):
        raise OutputExists(
            f"the scenario {show_path(path)} is an output of the run folder {show_path(out)}, "
            "which this run would replace; copy it elsewhere or choose another --out"
        )
    viewer = None
    if args.view:  # before touching any file: a viewer that cannot start costs nothing
        from ..live_viewer import LiveViewer

        viewer = LiveViewer(experiment.robot, args.zmq_url, args.rate)
    status, written = "unfinished", False
    try:
        if viewer is not None:
            show_viewer(viewer, args.wait)  # the URL first; then, maybe, wait for a browser
        with RunFolder(out, args.overwrite) as folder:
            kwargs: dict = {}
            if viewer is not None:
                kwargs = {
                    "on_frame": viewer.update,
                    "frame_every": max(round(1 / (30 * scenario.sim.dt)), 1),
                }
            run = stream_run(
                experiment, folder.staging, progress=_progress(scenario.name), **kwargs
            )
            result, status, failure, wall = run.result, run.status, run.failure, run.wall
            quick = status == "interrupted"  # the user wants out: no figures, no replay
            figures = not (args.no_figures or quick)
            fmt = args.figure_format
            try:
                job = None
                if worker is not None:  # it draws while we write the log, metrics and replay
                    job = extras(result, experiment, figures=figures, urdf=True, fmt=fmt)
                    worker.submit(folder.staging, job)
                metrics = write_outputs(
                    result,
                    experiment,
                    folder.staging,
                    figures=figures and worker is None,
                    replay=not (args.no_replay or quick),
                    metrics=run.metrics,
                    chunks=run.chunks.folder,
                    warnings=run.warnings,
                    urdf=worker is None,
                    fmt=fmt,
                    command=["ftic", *getattr(args, "argv", [])],
                )
                if job is not None and not worker.wait():  # it could not: here, then
                    write_extras(job, folder.staging)
                run.chunks.remove()  # log.npz holds it all now
                where = folder.finish(status)  # type: ignore[arg-type]
            except KeyboardInterrupt as exc:
                signum = getattr(exc, "signum", None)
                print_error(
                    f"interrupted by {signal_name(signum)} while writing the outputs; "
                    f"partial outputs in {folder.staging}/"
                    + (f"; the previous run in {out}/ is kept" if folder.previous else "")
                )
                return exit_code(signum)
        written = True
    finally:
        if viewer is not None and not (written and status == "complete"):
            viewer.close()  # kept open only for a complete run, until its summary is printed
    kept = f"; the previous run in {out}/ is kept" if where != out else ""
    if isinstance(failure, SimulationDiverged):
        print_error(f"{failure}; partial log written to {where}/log.npz{kept}")
        return 1
    if isinstance(failure, RunInterrupted):
        print_error(
            f"{failure} by {signal_name(failure.signum)}; partial log in {where}/log.npz{kept}"
        )
        return exit_code(failure.signum)
    if folder.previous is not None:
        print(f"replaced the previous run in {out}/", file=sys.stderr)
    if experiment.robot.fixed_base_welded:
        print(
            f"note: {experiment.robot.name}'s floating base was welded to the world "
            "(robot.fixed_base: true)"
        )
    for text in run.warnings:
        print_warning(text)
    print(summary_table(metrics))
    steps = result.ticks
    simulated = steps * result.dt
    print(
        f"{scenario.name}: {simulated:g} s simulated in {wall:.2f} s "
        f"({simulated / wall:.0f}× real time, {1e6 * wall / steps:.0f} µs per tick); "
        f"outputs in {out}/",
        flush=True,
    )
    if viewer is not None and status == "complete":
        _wait_then_close(viewer)  # outputs written and summary printed: now the user may look
    return 0
