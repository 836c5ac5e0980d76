"""The body of ``ftic run``, once its output worker is forked (:mod:`.run`): build the
experiment, open the viewer, stream the run into its folder, write the outputs, print the
summary."""

from __future__ import annotations

import argparse
import gc
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ftic.analysis.metrics import summary_table
from ftic.cli.common import (
    exit_code,
    held_warnings,
    print_error,
    print_warning,
    release,
    show_viewer,
    signal_name,
    wait_then_close,
)
from ftic.errors import OutputExists, RunInterrupted, SimulationDiverged
from ftic.files import quoted, show_path
from ftic.jit import CompileClock
from ftic.outputs.extras import write_extras
from ftic.outputs.run import (
    OUTPUTS,
    RunFolder,
    StreamedRun,
    extras,
    stream_run,
    write_outputs,
)
from ftic.robot.model import Robot
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import Experiment, build
from ftic.viz.live import LiveViewer, ViewerError


def run_into_folder(args: argparse.Namespace, path: Path, overrides: list[str], worker: Any) -> int:
    """Run the scenario at ``path`` into its folder; the exit code (0, 1 diverged, 130/143).

    The kernels a machine's first run compiles (:mod:`ftic.jit`) are announced as the
    compilation starts (in a terminal), and timed apart from the simulation."""
    with CompileClock(_compiling if sys.stderr.isatty() else None) as clock:
        return _run_into_folder(args, path, overrides, worker, clock)


def _compiling() -> None:
    print(
        "compiling the controller's and the plant's kernels (once: later runs load them from "
        "the disk cache)…",
        file=sys.stderr,
        flush=True,
    )


def _run_into_folder(
    args: argparse.Namespace, path: Path, overrides: list[str], worker: Any, clock: CompileClock
) -> int:
    """:func:`run_into_folder`, the compilation timed by ``clock``."""
    with held_warnings() as caught:
        scenario = load_scenario(path, overrides)
        experiment = build(scenario)
    release(caught)
    if worker is not None:  # the figures' joints and span: it readies their sheet meanwhile
        worker.prepare(experiment.robot.joint_names, scenario.duration)
    # What is loaded now lives as long as this process, which makes one run: the garbage
    # collector need not walk it again each time the run's outputs allocate (about 0.1 s).
    gc.freeze()
    # with --robot the folder, like the summary, names the arm: runs on two arms keep apart
    label = (
        scenario.name if args.robot is None else f"{scenario.name}_{_safe(experiment.robot.name)}"
    )
    out: Path = args.out if args.out is not None else Path("results") / label
    if path.name in OUTPUTS and _same_file(path.parent, out):
        raise OutputExists(
            f"the scenario {show_path(path)} is an output of the run folder {show_path(out)}, "
            "which this run would replace; copy it elsewhere or choose another --out"
        )
    viewer = frames = None
    if args.view:  # before touching any file: a viewer that cannot start costs nothing
        viewer = LiveViewer(experiment.robot, args.zmq_url, args.rate)
        frames = _Frames(viewer)  # a viewer failure stops the viewer, never the run
    status, written = "unfinished", False
    try:
        if viewer is not None:
            show_viewer(viewer, args.wait)  # the URL first; then, maybe, wait for a browser
        with RunFolder(out, args.overwrite) as folder:
            compiled = clock.seconds
            run = _stream(experiment, folder, frames)
            compiled = clock.seconds - compiled  # within the simulation's wall time
            status = run.status
            outcome = _write(args, experiment, run, folder, out, worker)
            if isinstance(outcome, int):  # interrupted while writing
                return outcome
        written = True
    finally:
        if viewer is not None and not (written and status == "complete"):
            viewer.close()  # kept open only for a complete run, until its summary is printed
    metrics, where = outcome
    name = scenario.name if args.robot is None else f"{scenario.name} on {experiment.robot.name}"
    timing = (compiled, clock.seconds)
    code = _report(experiment, run, metrics, where, folder.previous, out, name, timing)
    if code == 0 and frames is not None and frames.alive and status == "complete":
        wait_then_close(frames.viewer)  # outputs written and summary printed: now the user may look
    return code


class _Frames:
    """The live viewer's ``on_frame``: a viewer that fails (its browser closed mid-message,
    its server gone) is stopped with one warning line, and the run goes on without it."""

    def __init__(self, viewer: LiveViewer) -> None:
        self.viewer = viewer
        self.alive = True

    def __call__(self, *frame: Any) -> bool:
        if not self.alive:
            return False
        try:
            return self.viewer.update(*frame)
        except (ViewerError, OSError) as exc:
            self.alive = False
            self.viewer.close()
            if sys.stderr.isatty():
                print(file=sys.stderr)  # off the progress line
            print_warning(f"the live viewer stopped ({exc}); the run goes on without it")
            return False


def _stream(experiment: Experiment, folder: RunFolder, frames: _Frames | None) -> StreamedRun:
    """The run, streamed into the folder's staging sibling (drawn live through ``frames``)."""
    scenario = experiment.scenario
    kwargs: dict = {}
    if frames is not None:
        kwargs = {"on_frame": frames, "frame_every": max(round(1 / (30 * scenario.sim.dt)), 1)}
    return stream_run(experiment, folder.staging, progress=_progress(scenario.name), **kwargs)


def _write(
    args: argparse.Namespace,
    experiment: Experiment,
    run: StreamedRun,
    folder: RunFolder,
    out: Path,
    worker: Any,
) -> tuple[list[Any], Path] | int:
    """Write the run's outputs and swap them in: the metrics written, and where the outputs
    are (``out``, or the staging folder if kept apart); or an exit code if interrupted
    meanwhile. The worker, if any, draws the figures and writes nominal.urdf meanwhile."""
    quick = run.status == "interrupted"  # the user wants out: no figures, no replay
    figures = not (args.no_figures or quick)
    fmt = args.figure_format
    try:
        job = None
        if worker is not None:  # it draws while we write the log, metrics and replay
            job = extras(run.result, experiment, figures=figures, urdf=True, fmt=fmt)
            worker.submit(folder.staging, job)
        metrics = write_outputs(
            run.result,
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
        where = folder.finish(run.status)  # type: ignore[arg-type]
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", None)
        print_error(
            f"interrupted by {signal_name(signum)} while writing the outputs; "
            f"partial outputs in {folder.staging}/"
            + (f"; the previous run in {out}/ is kept" if folder.previous else "")
        )
        return exit_code(signum)
    return metrics, where


def _report(
    experiment: Experiment,
    run: StreamedRun,
    metrics: list[Any],
    where: Path,
    previous: str | None,
    out: Path,
    name: str,
    compiled: tuple[float, float] = (0.0, 0.0),
) -> int:
    """Print how the run ended (a divergence or an interrupt as one ``error:`` line, else the
    summary table and the timing line, which starts with ``name``); the exit code.
    ``compiled``: the seconds spent compiling kernels during the simulation, and in all."""
    failure = run.failure
    kept = f"; the previous run in {out}/ is kept" if where != out else ""
    if isinstance(failure, SimulationDiverged):
        print_error(f"{failure}; partial log written to {where}/log.npz{kept}")
        return 1
    if isinstance(failure, RunInterrupted):
        print_error(
            f"{failure} by {signal_name(failure.signum)}; partial log in {where}/log.npz{kept}"
        )
        return exit_code(failure.signum)
    if previous is not None:
        print(f"replaced the previous run in {out}/", file=sys.stderr)
    if experiment.robot.fixed_base_welded:
        print(
            f"note: {experiment.robot.name}'s root link is held fixed to the world "
            "(robot.fixed_base: true)"
        )
    _mimic_notes(experiment.robot)
    for link, (before, after) in experiment.robot.balanced.items():
        print(
            f"note: robot.balance_inertia: link {quoted(link)}'s principal moments "
            f"{_moments(before)} kg·m² broke the triangle inequality; set to {_moments(after)}"
        )
    _unclamped_warning(experiment.robot)
    for text in run.warnings:
        print_warning(text)
    print(summary_table(metrics, experiment.robot.joint_types))
    result, steps = run.result, run.result.ticks
    wall = max(run.wall - compiled[0], 1e-9)  # the simulation, its compilation apart
    simulated = steps * result.dt
    once = f", after {compiled[1]:.1f} s compiling the kernels (once)" if compiled[1] > 0.0 else ""
    print(
        f"{name}: {simulated:g} s simulated in {wall:.2f} s "
        f"({speed(simulated / wall)} real time, {1e6 * wall / steps:.0f} µs per tick){once}; "
        f"outputs in {out}/",
        flush=True,
    )
    return 0


def speed(ratio: float) -> str:
    """A speed ratio to real time, ``36×``, ``2.4×`` or ``0.31×``: two significant digits below
    10× (never ``0×``)."""
    return f"{ratio:.0f}×" if ratio >= 10.0 else f"{ratio:.2g}×"


def _moments(x: list[float]) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in x) + "]"


def _mimic_notes(robot: Robot) -> None:
    """A ``note:`` per mimic joint locked where its leader's lock puts it (a leader that moves
    gets a warning when the robot loads instead)."""
    for joint, why in robot.lock_reasons.items():
        leader = why.removeprefix("mimic of ")
        if leader != why and leader in robot.locked:
            print(
                f"note: joint {quoted(joint)} mimics joint {quoted(leader)} (a <mimic> in its "
                f"URDF): it is locked at {robot.locked[joint]:.6g}, where {quoted(leader)}'s "
                "lock puts it (ftic does not couple joints)"
            )


def _unclamped_warning(robot: Robot) -> None:
    """A ``warning:`` naming the joints whose URDF gives no effort limit (``effort="0"``, as in
    ROS-Industrial's files, or none): their torque is applied unclamped."""
    free = [name for name, limit in zip(robot.joint_names, robot.effort_limit, strict=True)
            if not np.isfinite(limit)]  # fmt: skip
    if free:
        shown = ", ".join(quoted(n) for n in free[:6]) + (", …" if len(free) > 6 else "")
        print_warning(
            f"{len(free)} of {robot.name}'s {robot.nv} joints ({shown}) have no effort limit in "
            'the URDF (effort="0" or none): their torque is applied unclamped; give them '
            '<limit effort="…"> to clamp it'
        )


def _progress(name: str) -> Any:
    if not sys.stderr.isatty():
        return None

    def show(fraction: float) -> None:
        end = "\n" if fraction >= 1.0 else ""
        print(f"\rrunning {name}: {fraction:4.0%}", end=end, file=sys.stderr, flush=True)

    return show


def _safe(name: str) -> str:
    """``name`` as one folder name: runs of letters, digits, ``.``, ``-``, ``_``."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "robot"


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except (OSError, RuntimeError, ValueError):
        return False
