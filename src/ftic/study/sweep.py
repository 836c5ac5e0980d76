"""Sweeps: one scenario run over many points (gains, perturbations, arms) on a Dask cluster.

The sweep file and its points are :mod:`ftic.study.sweep_file`'s (its docstring has the format);
a point's run on a worker is :mod:`ftic.study.point`'s, the cluster :mod:`ftic.study.cluster`'s;
:mod:`ftic.study.sweep_plot` draws ``sweep.png``.

:func:`run_sweep` sits on top of the single-run API: a Dask task
(:func:`~ftic.study.point.run_point`) runs one point as ``ftic run`` does, in a temporary folder,
and returns its metrics (and its files, if they are kept); the client appends
each result to a journal as it arrives and rewrites ``results.csv`` from it. A point is known by
the hash of its resolved scenario (:func:`digest`): rerunning a killed sweep skips the points
the journal holds.
"""

from __future__ import annotations

import contextlib
import csv
import importlib
import io
import json
import math
import os
import threading
import time
import uuid
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ftic.errors import OutputExists
from ftic.files import FileError, FolderLock, open_regular, show_path, write_atomic
from ftic.outputs.run import RunFolder
from ftic.study.cluster import Workers, check_scheduler, cluster, probe_scheduler
from ftic.study.point import KEEP, STATUSES, Keep, Task, run_point
from ftic.study.sweep_file import (
    Point,
    Sweep,
    cell_text,
    expand,
    is_number,
    load_sweep,
    points,
    sweep_path,
    value_text,
)
from ftic.study.sweep_plot import save_figure

__all__ = [  # the sweep's API, for ``from ftic.study.sweep import …``
    "KEEP",
    "STATUSES",
    "Point",
    "Sweep",
    "Task",
    "Workers",
    "check_scheduler",
    "cluster",
    "expand",
    "load_sweep",
    "points",
    "probe_scheduler",
    "run_point",
    "run_sweep",
    "sweep_path",
    "value_text",
]

#: Written into a sweep's output folder, so that a folder of something else is never used.
SWEEP_MARKER = ".ftic-sweep"
JOURNAL = ".journal.jsonl"
#: The table's leading columns, before the swept keys; then status, message, wall time.
HEAD = ("index", "folder")
TAIL = ("status", "message", "wall_time")
#: Metric fields left out of the flattened columns: they name the segment's mode and error,
#: which the column's segment label already says.
_NOT_COLUMNS = ("mode", "error")

# --------------------------------------------------------------------------- the table


def segment_labels(segments: list[dict[str, Any]]) -> list[str]:
    """A column prefix per segment: its mode (``aim``), ``aim_2`` for the second AIM…"""
    counts: dict[str, int] = {}
    labels = []
    for seg in segments:
        mode = str(seg.get("mode", "segment")).lower()
        counts[mode] = counts.get(mode, 0) + 1
        labels.append(mode if counts[mode] == 1 else f"{mode}_{counts[mode]}")
    return labels


def flatten(metrics: dict[str, Any] | None) -> dict[str, Any]:
    """``metrics.json`` as columns ``<segment>.<metric>`` (per-joint lists: their maximum); a
    stop's figures as ``<segment>.stop.<figure>`` (``ssm.stop.surge_ratio``,
    ``ssm.stop.joint_distance``: the largest travel of a joint), and deeper mappings the same
    way (``aim.errors.e_a.rms``, ``aim.actuator.torque_variation``)."""
    if not metrics:
        return {}
    segments = metrics.get("segments") or []
    out: dict[str, Any] = {}

    def put(key: str, value: Any) -> None:
        if isinstance(value, dict):
            for name, x in value.items():
                put(f"{key}.{name}", x)
            return
        if isinstance(value, list):
            value = max(value) if value else None
        out[key] = value

    for label, seg in zip(segment_labels(segments), segments, strict=True):
        for name, value in seg.items():
            if name in _NOT_COLUMNS:
                continue
            if isinstance(value, dict):
                for figure, x in value.items():
                    put(f"{label}.{name}.{figure}", x)
            else:
                put(f"{label}.{name}", value)
    return out


@dataclass
class Table:
    """The results of a sweep's points, by digest (from the journal and from the cluster)."""

    points: list[Point]
    entries: dict[str, dict[str, Any]] = field(default_factory=dict)

    def rows(self) -> list[dict[str, Any]]:
        """One dict per finished point, in index order."""
        rows = []
        for p in self.points:
            e = self.entries.get(p.digest)
            if e is None:
                continue
            row: dict[str, Any] = {"index": p.index, "folder": p.folder}
            row.update(p.values)
            row.update({"status": e["status"], "message": e["message"]})
            row["wall_time"] = e["wall_time"]
            row.update(flatten(e.get("metrics")))
            rows.append(row)
        return rows

    def columns(self, axes: list[str], rows: list[dict[str, Any]]) -> list[str]:
        cols = [*HEAD, *axes, *TAIL]
        known = set(cols)
        for row in rows:
            for k in row:
                if k not in known:
                    known.add(k)
                    cols.append(k)
        return cols

    def csv_text(self, axes: list[str]) -> str:
        rows = self.rows()
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        cols = self.columns(axes, rows)
        writer.writerow(cols)
        for row in rows:
            writer.writerow([_csv_cell(row.get(c)) for c in cols])
        return buf.getvalue()

    def write(self, out: Path, axes: list[str], parquet: bool = False) -> None:
        """Write ``results.csv`` (and ``results.parquet`` if asked and pyarrow is there)."""
        write_atomic(out / "results.csv", self.csv_text(axes).encode())
        if parquet:
            write_parquet(out / "results.parquet", self.rows(), self.columns(axes, self.rows()))


def write_parquet(path: Path, rows: list[dict[str, Any]], columns: list[str]) -> bool:
    """The table as Parquet, if pyarrow is importable; returns whether it was written.

    A column whose values are not all of one kind (numbers, booleans or strings) is written as
    text, as in the CSV.
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    data: dict[str, list[Any]] = {}
    for c in columns:
        values = [row.get(c) for row in rows]
        kinds = {"number" if is_number(v) else type(v).__name__ for v in values if v is not None}
        if len(kinds) > 1 or kinds & {"list", "dict"}:
            values = [None if v is None else cell_text(v) for v in values]
        elif kinds == {"number"}:
            values = [None if v is None else float(v) for v in values]
        data[c] = values
    buf = io.BytesIO()
    pq.write_table(pa.table(data), buf)
    write_atomic(path, buf.getvalue())
    return True


#: A spreadsheet reads a cell starting with one of these as a formula (CSV injection).
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def _csv_cell(value: Any) -> str:
    """:func:`cell_text` for ``results.csv``: a string value a spreadsheet would run as a
    formula (``=HYPERLINK(…)``) is quoted with a leading ``'``; numbers are left as they are."""
    text = cell_text(value)
    return "'" + text if isinstance(value, str) and text.startswith(FORMULA_STARTS) else text


# --------------------------------------------------------------------------- the output folder


def journal_entry(line: bytes) -> dict[str, Any] | None:
    """One line of the journal as a finished point's record, or ``None`` if it is not one (a
    line torn by a kill, or edited by hand): every field the table reads has its type, and its
    metrics flatten into columns."""
    try:
        e = json.loads(line)
    except (ValueError, RecursionError):
        return None
    if not (
        isinstance(e, dict)
        and isinstance(e.get("digest"), str)
        and e.get("status") in STATUSES
        and isinstance(e.get("message", 0), str | None)
        and "wall_time" in e
        and (e["wall_time"] is None or is_number(e["wall_time"]))
        and isinstance(e.get("metrics"), dict | None)
    ):
        return None
    try:
        flatten(e.get("metrics"))
    except Exception:  # any shape flatten cannot read (a list of mixed values, bad segments…)
        return None
    return e


class SweepFolder:
    """A sweep's output folder (a context manager holding its lock): the journal of finished
    points, the tables, the kept point folders under ``points/``.

    Raises:
        OutputExists: the folder is a file, or a non-empty folder that is not a sweep's.
        FileError: another sweep holds it, or it cannot be created.
    """

    def __init__(self, out: Path) -> None:
        self.out = Path(out)
        self._lock = FolderLock(self.out)

    @staticmethod
    def check(out: Path) -> None:
        """Refuse an output that is a file, or a non-empty folder that is not a sweep's (cheap:
        ``ftic sweep`` checks it before it validates the points).

        Raises:
            OutputExists: it cannot be a sweep's folder.
        """
        if out.exists() and not out.is_dir():
            raise OutputExists(f"output {show_path(out)} exists and is not a folder")
        if out.is_dir() and any(out.iterdir()) and not (out / SWEEP_MARKER).is_file():
            raise OutputExists(
                f"output folder {show_path(out)} is not empty and is not a sweep's; "
                "choose another --out"
            )

    def __enter__(self) -> SweepFolder:
        out = self.out
        self.check(out)
        self._lock.__enter__()
        try:
            self.check(out)  # again, under the lock: another process may have written it since
            try:
                out.mkdir(parents=True, exist_ok=True)
                write_atomic(out / SWEEP_MARKER, b'{"kind": "sweep"}\n')
            except OSError as exc:
                raise FileError(
                    f"cannot create output folder {show_path(out)}: {exc.strerror or exc}"
                ) from None
        except BaseException:
            self._lock.__exit__()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self._lock.__exit__()

    def journal(self) -> dict[str, dict[str, Any]]:
        """The finished points recorded so far, by digest (a torn last line is skipped;
        points lost with their worker are left out, to run again)."""
        entries: dict[str, dict[str, Any]] = {}
        path = self.out / JOURNAL
        if not os.path.lexists(path):
            return entries
        bad: list[int] = []
        with os.fdopen(open_regular(path, os.O_RDONLY), "rb") as f:
            for number, line in enumerate(f, 1):
                e = journal_entry(line)
                if e is None:
                    if line.endswith(b"\n"):  # not the torn last line of a killed sweep
                        bad.append(number)
                    continue
                key = e["digest"]
                if e.get("lost"):
                    entries.pop(key, None)
                else:
                    entries[key] = e
        if bad:
            more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
            warnings.warn(
                f"{show_path(path)}: line {bad[0]}{more} is not a point's record; skipped "
                "(its point runs again)",
                stacklevel=2,
            )
        return entries

    def record(self, entry: dict[str, Any]) -> None:
        """Append one finished point to the journal (flushed to disk before returning)."""
        line = json.dumps(entry, allow_nan=True, separators=(",", ":")) + "\n"
        fd = open_regular(self.out / JOURNAL, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        try:
            os.write(fd, line.encode())
            os.fsync(fd)
        finally:
            os.close(fd)

    def keep_folder(self, point: Point, status: str, files: dict[str, bytes]) -> None:
        """Write a point's files into ``points/<folder>/`` through a :class:`RunFolder`."""

        with RunFolder(self.out / "points" / point.folder) as folder:
            for name, data in files.items():
                target = folder.staging / name
                if not target.resolve().is_relative_to(folder.staging.resolve()):
                    continue  # only names a run writes; never outside its folder
                write_atomic(target, data)
            folder.finish("complete" if status == "ok" else "diverged")


# --------------------------------------------------------------------------- running


@dataclass
class Progress:
    """Where a sweep is: points done (of ``total``), failed, running; and its timing.

    Attributes:
        total: points in the sweep.
        skipped: points already done by an earlier run (resumed).
        done: points finished in this run (``failed`` of them diverged or errored).
        running: points being run now (at most the cluster's threads).
        elapsed: seconds since the first point was submitted.
        workers: the cluster's worker threads.
    """

    total: int
    skipped: int = 0
    done: int = 0
    failed: int = 0
    running: int = 0
    elapsed: float = 0.0
    workers: int = 0

    @property
    def eta(self) -> float | None:
        """Seconds left at the rate so far, ``None`` before the first point finishes."""
        if self.done == 0:
            return None
        left = self.total - self.skipped - self.done
        return self.elapsed / self.done * left

    def line(self) -> str:
        eta = self.eta
        when = "ETA ?" if eta is None else f"ETA {_duration(eta)}"
        resumed = f" ({self.skipped} from before)" if self.skipped else ""
        return (
            f"sweep: {self.skipped + self.done}/{self.total} done{resumed}, {self.failed} failed, "
            f"{self.running} running, {when}"
        )


def _duration(seconds: float) -> str:
    s = round(seconds)
    return (
        f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
    )


@dataclass
class Summary:
    """What :func:`run_sweep` did.

    Attributes:
        total, skipped, ok, diverged, error: point counts (``skipped``: done before, resumed).
        workers: worker threads of the cluster.
        startup: seconds waited for the cluster to start (or be reached) and its workers to
            warm up, beyond the time it started in while the points were validated.
        elapsed: seconds from the first point submitted to the last result.
        task_times: each point's ``wall_time`` on its worker, for the points run now.
        cpu_times: the same points' CPU time on their worker (below ``task_times`` when the
            machine's cores are shared with other work).
        out: the output folder.
    """

    total: int
    skipped: int
    ok: int
    diverged: int
    error: int
    workers: int
    startup: float
    elapsed: float
    task_times: list[float]
    cpu_times: list[float]
    out: Path


def run_sweep(
    sweep: Sweep,
    pts: list[Point],
    out: Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    keep: Keep = "failed",
    progress: Callable[[Progress], None] | None = None,
    figure: bool = True,
    task: Callable[[Task], dict[str, Any]] = run_point,
    pool: Workers | None = None,
) -> Summary:
    """Run the points not yet done into ``out``; write the tables, ``sweep.yaml`` and the figure.

    Args:
        sweep: from :func:`load_sweep`.
        pts: its points, from :func:`points`.
        out: the output folder (a sweep's, or new).
        scheduler: a Dask scheduler's address (``tcp://host:8786``); ``None``: a local cluster.
        workers: worker processes of the local cluster (default: one per core).
        keep: which point folders to keep under ``points/``.
        progress: called with the :class:`Progress` as points finish (and every second).
        figure: draw ``sweep.png``.
        task: what runs a point on a worker (:func:`run_point`; a test's stand-in).
        pool: the cluster, already starting (:class:`~ftic.study.cluster.Workers`, made
            before the points were validated, so that its workers start meanwhile); it is
            closed, in the background, as soon as the points are done. ``None``: one is started
            here from ``scheduler`` and ``workers``, if any point is left to run.

    Raises:
        OutputExists, FileError: the folder cannot be used, or the cluster reached.
    """
    with SweepFolder(out) as folder, contextlib.ExitStack() as stack:
        text = yaml.safe_dump(sweep.resolved(), sort_keys=False, allow_unicode=True)
        header = f"# the resolved sweep: 'ftic sweep {out}/sweep.yaml' runs the same points\n"
        write_atomic(out / "sweep.yaml", (header + text).encode())
        journal = folder.journal()
        table = Table(pts, {p.digest: journal[p.digest] for p in pts if p.digest in journal})
        todo = [p for p in pts if p.digest not in table.entries]
        state = Progress(len(pts), skipped=len(pts) - len(todo))
        start = time.perf_counter()
        startup = 0.0
        times: tuple[list[float], list[float]] = ([], [])
        if pool is None and todo:
            pool = stack.enter_context(Workers(scheduler, workers))
        try:
            if todo:
                assert pool is not None
                client = pool.client()
                state.workers = sum(
                    w["nthreads"] for w in client.scheduler_info()["workers"].values()
                )
                startup = time.perf_counter() - start
                _preload(figure)
                _run(client, sweep, todo, folder, table, keep, state, progress, times, task)
        finally:  # the journal is the record: a point an interrupt caught half-noted is in it
            if pool is not None:
                pool.close_soon()  # its workers exit while the tables and figure are written
            journal = folder.journal()
            table.entries.update({p.digest: journal[p.digest] for p in pts if p.digest in journal})
            table.write(out, sweep.axes(), parquet=True)
        if figure:
            _figure(out / "sweep.png", sweep, table)
        statuses = [e["status"] for e in table.entries.values()]
        return Summary(
            total=len(pts),
            skipped=state.skipped,
            ok=statuses.count("ok"),
            diverged=statuses.count("diverged"),
            error=statuses.count("error"),
            workers=state.workers,
            startup=startup,
            elapsed=state.elapsed,
            task_times=times[0],
            cpu_times=times[1],
            out=out,
        )


def _figure(path: Path, sweep: Sweep, table: Table) -> None:
    """Draw ``sweep.png``: random draws other than choices are binned, as continuous axes."""
    draws = sweep.spec.random.draw if sweep.spec.random else {}
    continuous = tuple(k for k, d in draws.items() if "choice" not in d)
    save_figure(path, table.rows(), sweep.axes(), sweep.name, continuous)


def _preload(figure: bool) -> None:
    """Import, in a background thread, what the end of the sweep needs (matplotlib for the
    figure, pyarrow for the Parquet table: 0.5 s), while the client waits for the points."""

    names = ("matplotlib.figure", "matplotlib.backends.backend_agg") if figure else ()

    def load() -> None:
        for name in (*names, "pyarrow.parquet"):
            with contextlib.suppress(ImportError):  # pyarrow is an extra
                importlib.import_module(name)

    threading.Thread(target=load, name="ftic-preload", daemon=True).start()


def _answer(future: Any, killed: type[BaseException]) -> tuple[dict[str, Any], bool]:
    """A point's finished task: its result, and whether the point was lost (its worker died
    twice, ``killed``, or the cluster could not run it): then an ``error`` result saying so."""
    try:
        return future.result(), False
    except killed as exc:
        message = f"its worker died twice (retried once): {exc}"
    except Exception as exc:  # the task could not run at all (the cluster failed)
        message = f"{type(exc).__name__}: {exc}"
    return {"status": "error", "message": message, "wall_time": None, "metrics": None}, True


def _run(
    client: Any,
    sweep: Sweep,
    todo: list[Point],
    folder: SweepFolder,
    table: Table,
    keep: Keep,
    state: Progress,
    progress: Callable[[Progress], None] | None,
    times: tuple[list[float], list[float]],
    task_fn: Callable[[Task], dict[str, Any]],
) -> None:
    from distributed import KilledWorker, wait

    session = uuid.uuid4().hex[:8]
    by_future = {}
    for p in todo:
        task = Task(sweep.base, p.overrides, p.digest, keep)
        future = client.submit(
            task_fn, task, key=f"ftic-point-{p.folder}-{session}", pure=False, retries=1
        )
        by_future[future] = p
    pending = set(by_future)
    first = time.perf_counter()
    last_table = 0.0
    try:
        while pending:
            try:
                finished, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
            except TimeoutError:  # none finished within the second: show the progress anyway
                finished = set()
            for future in finished:
                p = by_future.pop(future)
                result, lost = _answer(future, KilledWorker)
                future.release()
                entry = {
                    "digest": p.digest,
                    "index": p.index,
                    "status": result["status"],
                    "message": result["message"],
                    "wall_time": result["wall_time"],
                    "metrics": json.loads(result["metrics"]) if result.get("metrics") else None,
                    "worker": result.get("worker"),
                }
                if result.get("files"):
                    folder.keep_folder(p, result["status"], result["files"])
                folder.record({**entry, "lost": True} if lost else entry)
                table.entries[p.digest] = entry
                if result["wall_time"] is not None:
                    times[0].append(float(result["wall_time"]))
                    times[1].append(float(result.get("cpu_time", math.nan)))
                state.done += 1
                state.failed += result["status"] != "ok"
            state.elapsed = time.perf_counter() - first
            state.running = min(len(pending), state.workers)
            now = time.perf_counter()
            if finished and now - last_table > 1.0:
                table.write(folder.out, sweep.axes())
                last_table = now
            if progress is not None:
                progress(state)
    finally:
        if pending:
            client.cancel(list(pending))
