"""A run's output folder, written so that nothing is ever half replaced.

:class:`RunFolder` is how ``ftic run`` (and anything that runs scenarios into folders) writes:

1. it takes an exclusive lock on the folder (a second run on it fails at once);
2. everything is written into a hidden sibling, ``.<name>.partial/``;
3. a status marker, ``.ftic-run`` (JSON: ``status``, ``ftic``), is written there last;
4. only then is the sibling swapped in for the folder, atomically where Linux allows
   (``renameat2``), and the old run deleted.

Files a user put into a run folder are carried over into the new one (hard links, so that a
crash at any moment leaves them in one of the two). A run that is interrupted (Ctrl-C, SIGTERM),
fails or is killed never touches the previous outputs: its partial files stay in
``.<name>.partial/``. A complete run is replaced only by another complete run; a diverged or
interrupted run is swapped in only where no complete run was. A folder that ftic did not
write (no marker) is never swapped: with ``overwrite`` the outputs are moved into it file by
file, and the folder stays the user's.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from ftic.analysis.metrics import Limits, SegmentAccumulator, save_metrics
from ftic.analysis.units import known_unit
from ftic.errors import FticError, OutputExists, RunInterrupted, SimulationDiverged
from ftic.files import FileError, FolderLock, exchange, show_path, write_atomic
from ftic.outputs.extras import Extras, write_extras
from ftic.outputs.intention_plot import thresholds
from ftic.outputs.plots import FIGURE_STEMS, figure_data
from ftic.outputs.plots import FORMATS as FIGURE_FORMATS
from ftic.outputs.provenance import provenance
from ftic.resources import data_dir
from ftic.robot.description import nominal_description
from ftic.robot.source import shipped_robot
from ftic.robot.statics import NominalInverse, Statics
from ftic.sim.logfile import ChunkWriter, write_log_from_chunks
from ftic.version import version
from ftic.viz.replay import write_replay

MARKER = ".ftic-run"
#: What a run writes into its folder (and figures/).
OUTPUTS = ("log.npz", "metrics.json", "scenario.yaml", "nominal.urdf", "replay.html", "figures")
#: Suffix of each format ``ftic export`` writes the log in (``log.csv``…, beside ``log.npz``);
#: here, not in :mod:`ftic.outputs.export` (which imports this module), so that a rerun can drop
#: the exports of the run it replaces.
EXPORT_SUFFIXES = {"csv": ".csv", "hdf5": ".h5", "parquet": ".parquet"}
#: What was derived from a run and so goes with it: ``ftic export``'s logs beside ``log.npz``,
#: and the figures a run draws (``figures/<stem>.<fmt>``). Any other file is the user's.
DERIVED = frozenset(f"log{suffix}" for suffix in EXPORT_SUFFIXES.values())
FIGURES = frozenset(
    f"{stem}.{fmt}" for stem in (*FIGURE_STEMS, "intention") for fmt in FIGURE_FORMATS
)
Status = Literal["complete", "diverged", "interrupted"]


def read_status(folder: Path) -> str | None:
    """The status a folder's marker records; ``None`` for a folder ftic did not write.

    A marker of an older ftic (plain text) counts as ``"complete"``.
    """
    marker = folder / MARKER
    try:
        text = marker.read_text("utf-8", "replace") if marker.is_file() else None
    except OSError:
        return "complete"
    if text is None:
        return None
    try:
        status = json.loads(text).get("status")
    except (ValueError, AttributeError):
        return "complete"
    return str(status) if status else "complete"


def _check_replaceable(out: Path) -> None:
    """Refuse an ``out`` that cannot be swapped whole: ``.``, ``..``, ``/`` (the current
    folder, one above it, the root), and a symbolic link (the swap would replace the link
    with a folder and leave the run it points to where it is).

    Raises:
        FileError: one line saying why and what to give instead.
    """
    name = os.path.basename(os.path.normpath(str(out)))
    if name in ("", ".", ".."):
        raise FileError(
            f"output folder {show_path(out)} names no folder of its own ('.', '..' or '/'): a "
            "run is written beside its folder, then swapped in whole, which cannot be done to "
            "the current folder, one above it or the root; give --out a folder name (e.g. "
            "--out run1)"
        )
    if out.is_symlink():
        try:
            target = os.path.realpath(out)
        except (OSError, ValueError):  # pragma: no cover - realpath does not raise on Linux
            target = "its target"
        raise FileError(
            f"output folder {show_path(out)} is a symbolic link: a run replaces its folder "
            "whole, which would replace the link and leave the run it points to; give --out "
            f"the folder itself ({show_path(target)})"
        )


class RunFolder:
    """The output folder of one run (a context manager that holds its lock).

    Args:
        out: the folder the run's outputs end up in.
        overwrite: allow writing into a non-empty folder ftic did not write.

    Attributes:
        staging: where to write the outputs (``.<name>.partial/`` beside ``out``).

    Raises:
        OutputExists: ``out`` is a file, or a non-empty folder not written by ftic (without
            ``overwrite``).
        FileError: the folder is locked by another run, or cannot be created; ``out`` is a
            symbolic link, or the current folder or one above it (it cannot be swapped).
    """

    def __init__(self, out: Path, overwrite: bool = False) -> None:
        self.out = Path(out)
        self.overwrite = overwrite
        self.staging = self.out.parent / f".{self.out.name}.partial"
        self._lock = FolderLock(self.out)
        self.previous: str | None = None  # status of the run already in ``out``
        self.foreign = False

    def __enter__(self) -> RunFolder:
        out = self.out
        try:
            _check_replaceable(out)
            if out.exists() and not out.is_dir():
                raise OutputExists(f"output {show_path(out)} exists and is not a folder")
            self._lock.__enter__()
            try:
                if out.is_dir() and any(out.iterdir()):
                    self.previous = read_status(out)
                    if self.previous is None:
                        if not self.overwrite:
                            raise OutputExists(
                                f"output folder {show_path(out)} is not empty and was not written "
                                "by ftic; choose another --out or pass --overwrite"
                            )
                        self.foreign = True
                if self.staging.exists():
                    _remove(self.staging)
                self.staging.mkdir(parents=True)
            except BaseException:
                self._lock.__exit__()
                raise
        except (OSError, ValueError) as exc:
            if isinstance(exc, FticError):
                raise
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise FileError(f"cannot create output folder {show_path(out)}: {reason}") from None
        return self

    def __exit__(self, kind: object, exc: object, tb: object) -> None:
        self._lock.__exit__()
        if isinstance(exc, FileError) and not getattr(exc, "staging_named", False):
            renamed = self.named(str(exc))
            if renamed != str(exc):
                raise FileError(renamed) from None

    def named(self, message: str) -> str:
        """``message`` with the staged files named where they belong, in ``out`` (the user's
        path), and where the partial outputs are."""
        staged, wanted = show_path(self.staging)[:-1], show_path(self.out)[:-1]
        if staged + "/" not in message and show_path(self.staging) not in message:
            return message
        kept = f"; the previous run in {show_path(self.out)} is kept" if self.previous else ""
        message = message.replace(staged + "/", wanted + "/")
        message = message.replace(show_path(self.staging), show_path(self.out))
        return f"{message} (partial outputs in {show_path(self.staging)}{kept})"

    def replaces(self, status: Status) -> bool:
        """Whether a run ending with ``status`` takes the place of what ``out`` holds."""
        return status == "complete" or self.previous != "complete"

    def finish(self, status: Status) -> Path:
        """Mark the staged outputs with ``status`` and, if :meth:`replaces`, swap them in.

        Returns:
            Where the outputs are: ``out``, or the staging folder if they were kept apart.
        """

        marker = {"status": status, "ftic": version()}
        try:
            if not self.foreign:
                write_atomic(self.staging / MARKER, (json.dumps(marker) + "\n").encode())
            if not self.replaces(status):
                return self.staging
            if self.foreign:
                self._move_into(self.out)
            elif self.out.is_dir():
                _carry_over(self.out, self.staging)
                exchange(self.staging, self.out)
                _remove(self.staging)  # now the previous run
            else:
                self.out.parent.mkdir(parents=True, exist_ok=True)
                os.rename(self.staging, self.out)
        except OSError as exc:
            error = FileError(
                f"cannot move the outputs into {show_path(self.out)}: {exc.strerror or exc}; "
                f"they are in {show_path(self.staging)}"
            )
            error.staging_named = True  # type: ignore[attr-defined]  # said right: keep it
            raise error from None
        return self.out

    def _move_into(self, out: Path) -> None:
        """Move each staged output into a foreign folder, replacing files of the same name."""
        for entry in sorted(self.staging.iterdir()):
            target = out / entry.name
            if entry.is_dir():
                target.mkdir(exist_ok=True)
                for f in entry.iterdir():
                    os.replace(f, target / f.name)
            else:
                os.replace(entry, target)
        _remove(self.staging)


def resolved(experiment: Any, folder: Path | None = None) -> dict[str, Any]:
    """The scenario as it ran: defaults the robot decided (locks, frame, integrator) filled in,
    so that ``ftic run scenario.yaml`` reproduces the run.

    Portable: a shipped robot file is written as its name (``two_link``), which resolves in any
    installation; another file as a path relative to ``folder`` (the run folder the scenario is
    written into), so a run folder moved together with its robot files still reruns, and
    absolute as ``urdf_absolute``, so a folder moved alone (to any depth) reruns too; an
    ``example-robot-data`` name stays a name. Without ``folder``, other files stay absolute.
    """
    d: dict[str, Any] = experiment.scenario.to_dict()
    robot = experiment.robot
    for spec in (d["robot"], d["robot"]["nominal"]):
        if spec.get("urdf") is not None:
            written = _portable(spec["urdf"], folder)
            relative = written != spec["urdf"] and shipped_robot(written) is None
            if relative:  # and where it is, for a folder moved without its robot files
                spec["urdf_absolute"] = spec["urdf"]
            spec["urdf"] = written
    d["robot"]["locked_joints"] = {k: float(v) for k, v in robot.locked.items()}
    d["robot"]["interaction_frame"] = robot.frame
    d["sim"]["integrator"] = experiment.plant.integrator
    for mode, values in experiment.gains.items():  # the gains used, per joint
        for name, value in values.items():
            d["controller"][mode][name] = [float(x) for x in value]
    return d


def _portable(urdf: str, folder: Path | None) -> str:
    """``urdf`` (absolute, or a name) as a shipped name, or relative to ``folder``."""

    path = Path(urdf)
    if not path.is_absolute():
        return urdf  # a name
    try:
        shipped = data_dir().resolve() / "robots"
        if path.parent == shipped and shipped_robot(path.stem) == path:
            return path.stem
    except (FileNotFoundError, OSError):
        pass
    if folder is None:
        return urdf
    try:
        return os.path.relpath(path, Path(folder).resolve())
    except (OSError, ValueError):  # another drive (Windows)
        return urdf


def _link_or_copy(src: str, dst: str) -> None:
    try:
        os.link(src, dst, follow_symlinks=False)
    except OSError:
        shutil.copy2(src, dst, follow_symlinks=False)


def _carry_over(old: Path, new: Path) -> None:
    """Give ``new`` the entries of ``old`` that ftic did not write (a user's notes, a figure of
    their own in ``figures/``…); what the old run wrote or was derived from it (:data:`DERIVED`,
    :data:`FIGURES`) is dropped, as it would disagree with the new run.

    They are hard-linked (copied where links are impossible), so ``old`` keeps them until it is
    deleted: a crash at any point loses none of them.
    """
    for entry in old.iterdir():
        if entry.name in (MARKER, *DERIVED) or (entry.name in OUTPUTS and entry.name != "figures"):
            continue
        if entry.name == "figures" and entry.is_dir() and not entry.is_symlink():
            for f in entry.iterdir():
                if f.name not in FIGURES and not (new / "figures" / f.name).exists():
                    (new / "figures").mkdir(exist_ok=True)
                    _copy_entry(f, new / "figures" / f.name)
        elif not (new / entry.name).exists():
            _copy_entry(entry, new / entry.name)


def _copy_entry(src: Path, dst: Path) -> None:
    if src.is_dir() and not src.is_symlink():
        shutil.copytree(src, dst, symlinks=True, copy_function=_link_or_copy)
    else:
        _link_or_copy(str(src), str(dst))


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


#: A run keeps every row in memory (for its figures and replay page) while they take at most
#: this many bytes; past that, only an envelope and replay frames (``simulate(keep_bytes=…)``):
#: the full log streams to disk and the metrics are computed from the stream.
KEEP_BYTES = 32e6


@dataclass
class StreamedRun:
    """A run streamed to a folder by :func:`stream_run`.

    Attributes:
        result: what the run kept in memory (every row, or an envelope for long runs).
        status: ``"complete"``, ``"diverged"`` or ``"interrupted"``.
        failure: the :class:`~ftic.errors.SimulationDiverged` or
            :class:`~ftic.errors.RunInterrupted` it ended with, or ``None``.
        wall: seconds the simulation took.
        metrics: the segment metrics, computed from the streamed rows.
        chunks: the log's chunk files (one per simulated second), for :func:`write_outputs`.
        warnings: what the metrics warn of (a ϕ that settles after its segment has ended).
    """

    result: Any
    status: str
    failure: Any
    wall: float
    metrics: list[Any]
    chunks: Any
    warnings: list[str]


def stream_run(experiment: Any, folder: Path, **kwargs: Any) -> StreamedRun:
    """Simulate ``experiment`` as ``ftic run`` does: each simulated second of the log is
    written to ``folder/log.chunks/`` (what a SIGKILL leaves) and fed to the metrics; memory
    stays flat in the run's length (:data:`KEEP_BYTES`). Keyword arguments (``progress``,
    ``on_frame``…) go to :func:`ftic.sim.loop.simulate`. A divergence or an interrupt is a
    status, not an exception."""
    import time

    chunks = ChunkWriter(folder / "log.chunks")
    dt = experiment.scenario.sim.dt
    accumulator = metrics_accumulator(experiment)

    def streamed(rows: dict[str, np.ndarray]) -> None:
        chunks.write(rows)
        accumulator.add(rows)

    kwargs.update(on_chunk=streamed, chunk_every=max(round(1.0 / dt), 100), keep_bytes=KEEP_BYTES)
    start = time.perf_counter()
    failure: SimulationDiverged | RunInterrupted | None = None
    try:
        result, status = experiment.run(**kwargs), "complete"
    except SimulationDiverged as exc:
        result, status, failure = exc.result, "diverged", exc
    except RunInterrupted as exc:
        result, status, failure = exc.result, "interrupted", exc
    wall = time.perf_counter() - start
    metrics = accumulator.result()
    return StreamedRun(result, status, failure, wall, metrics, chunks, accumulator.warnings)


def metrics_accumulator(experiment: Any) -> Any:
    """The :class:`~ftic.analysis.metrics.SegmentAccumulator` of a run of ``experiment``: its
    limits,
    the interaction frame's path for the stop figures, and ϕ's settling at each switch."""

    ctrl, s = experiment.controller, experiment.scenario
    phi = (
        NominalInverse(experiment.robot).acceleration_units,
        s.controller.phi.k1,
        s.controller.phi.k2,
        s.controller.phi.settle,
    )
    return SegmentAccumulator(
        [law.mode for law in ctrl.laws],
        ctrl.supervisor.stop,
        s.sim.dt,
        limits=run_limits(experiment),
        positions=Statics(experiment.robot).frame_positions,
        phi=phi,
        stop_settle=s.controller.ssm.settle,
        ramp=getattr(ctrl, "ramp_ticks", 0) > 0,
        ks=[_smallest_k(law) for law in ctrl.laws],
        angles=_admittance_error(ctrl.angles),
        gravity=Statics(experiment.robot).gravities,
    )


def _smallest_k(law: Any) -> float | None:
    """A tracking law's smallest surface gain ``k`` (``r = ė + k e``), else ``None``."""
    k = getattr(law, "k", None)
    return None if k is None or np.size(k) == 0 else float(np.min(k))


def _admittance_error(angles: Any) -> Any:
    """``(q_ref, q) ↦ q_ref − q`` in angle coordinates, wrapped (``None`` for plain joints)."""
    if angles is None:
        return None
    return lambda ref, q: angles.wrap(ref - angles.to_angles(q))


def _triggers(metrics: list[Any], controller: Any, dt: float) -> None:
    """Give each segment's metrics the trigger of the switch that started it."""
    by_tick = {round(sw.t / dt): sw.trigger for sw in getattr(controller, "switches", [])}
    for m in metrics:
        m.trigger = by_tick.get(round(m.start / dt), m.trigger)


def extras(result: Any, experiment: Any, *, figures: bool, urdf: bool, fmt: str = "png") -> Extras:
    """The :class:`Extras` of a run: figures only if asked and the run has two ticks."""

    draw = figures and len(result.t) > 1
    return Extras(
        description=nominal_description(experiment.robot) if urdf else None,
        data=_figure_data(result, experiment.robot) if draw else None,
        limits=thresholds(experiment.controller),
        intention=experiment.scenario.supervisor.type == "intention",
        fmt=fmt,
    )


def _figure_data(result: Any, robot: Any) -> Any:
    """What the figures draw of ``result``: titled with the arm, ``q`` as angles in its unit."""
    unit = known_unit("rad or m", robot.joint_types)
    return figure_data(result, robot.name, robot.to_angles, unit)


def run_limits(experiment: Any) -> Any:
    """The joint limits a run's metrics measure excursions against."""

    robot = experiment.robot
    lower, upper = robot.position_limits
    names, types = tuple(robot.joint_names), tuple(robot.joint_types)
    return Limits(lower, upper, robot.velocity_limit, robot.q_index, names, types)


def write_outputs(
    result: Any,
    experiment: Any,
    folder: Path,
    *,
    figures: bool = True,
    replay: bool = True,
    metrics: list[Any] | None = None,
    chunks: Path | None = None,
    warnings: list[str] | None = None,
    urdf: bool = True,
    fmt: str = "png",
    command: list[str] | None = None,
    log: bool = True,
) -> list[Any]:
    """Write a run's files into ``folder``; returns its segment metrics (for the summary).

    Args:
        result: the run (every tick, or an envelope with frames: ``simulate(keep_bytes=…)``).
        experiment: what ran.
        folder: where to write.
        figures, replay: whether to draw ``figures/`` and ``replay.html``.
        metrics: the segment metrics, if already computed from the streamed rows
            (:class:`ftic.analysis.metrics.SegmentAccumulator`); else computed from ``result``.
        chunks: the folder of the run's log chunks (:class:`ftic.sim.logfile.ChunkWriter`):
            ``log.npz`` is then assembled from them instead of from ``result``.
        warnings: the metrics' warnings that come with ``metrics`` (``metrics.json`` lists
            them under ``warnings``).
        urdf: write ``nominal.urdf`` (``False`` when an :class:`ftic.outputs.worker.OutputWorker`
            writes it, and the figures, in parallel).
        fmt: the figures' file format, ``png``, ``svg`` or ``pdf``.
        command: the command line ``metrics.json``'s provenance names (default: this
            process's, as ``ftic …``).
        log: write ``log.npz`` (``False`` for a sweep's point whose folder is not kept:
            ``metrics`` must then be given).

    Raises:
        FileError: a file cannot be written (disk full…), naming it.
    """
    with np.errstate(all="ignore"):  # metrics of a run that blew up are inf, not warnings
        return _write_outputs(
            result, experiment, folder, figures, replay, metrics, chunks, warnings, urdf, fmt,
            command, log,
        )  # fmt: skip


def _write_outputs(
    result: Any,
    experiment: Any,
    folder: Path,
    figures: bool,
    replay: bool,
    metrics: list[Any] | None,
    chunks: Path | None,
    warnings: list[str] | None,
    urdf: bool,
    fmt: str,
    command: list[str] | None,
    log: bool,
) -> list[Any]:

    s = experiment.scenario
    target = folder / "log.npz"
    try:
        if log and chunks is not None and result.bin != 1:  # an envelope: the log is on disk
            write_log_from_chunks(target, chunks, result.ARRAYS, result.joint_names, result.dt)
        elif log:  # every row is in memory: the same file, without reading the chunks back
            result.save(target)
        if metrics is None:  # from the rows in memory (every tick), as from the stream
            accumulator = metrics_accumulator(experiment)
            accumulator.add(result.arrays())
            metrics, warnings = accumulator.result(), accumulator.warnings
        _triggers(metrics, experiment.controller, s.sim.dt)
        target = folder / "metrics.json"
        scenario = resolved(experiment, folder)
        save_metrics(
            metrics,
            target,
            dt=s.sim.dt,
            scenario=s.name,
            complete=result.complete,
            duration=float((result.ticks - 1) * result.dt + result.dt) if result.ticks else 0.0,
            warnings=list(warnings or []),
            provenance=provenance(command or ["ftic", *sys.argv[1:]], scenario),
        )
        target = folder / "scenario.yaml"
        text = yaml.safe_dump(scenario, sort_keys=False, allow_unicode=True)
        write_atomic(target, text.encode())
        if figures or urdf:
            write_extras(extras(result, experiment, figures=figures, urdf=urdf, fmt=fmt), folder)
        if replay and len(result.t) > 0:
            target = folder / "replay.html"
            frames = result.frames if result.frames is not None else result.arrays()
            write_replay(target, experiment.robot, frames)
    except OSError as exc:
        if isinstance(exc, FticError):
            raise
        raise FileError(f"cannot write {show_path(target)}: {exc.strerror or exc}") from None
    return metrics
