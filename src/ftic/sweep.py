"""Sweeps: one scenario run over many points (gains, perturbations, arms) on a Dask cluster.

A sweep file (YAML, strict like a scenario, read by the same loader) names a ``base`` scenario
and the axes, written with the dotted keys of ``ftic run --set``::

    base: paper_two_link
    set: {robot.nominal.urdf: null}            # fixed overrides for every point
    robot: [two_link, panda]                   # an axis of arms (``ftic run --robot``)
    grid: {controller.phi.k1: [2, 5, 10]}      # every combination
    zip: {timeline.0.end: [7, 8], timeline.1.start: [7, 8]}   # axes that move together
    random:                                    # Monte Carlo draws, seeded
      samples: 32
      seed: 0
      draw:
        robot.nominal.perturbation.random: {uniform: [0.0, 0.4]}
        robot.nominal.perturbation.seed: {integers: [0, 1000000]}

The points are robot × grid × zip × random samples (sample ``i`` is drawn from
``numpy.random.default_rng([seed, i])``, the same draws in every grid cell). Each point is a
list of ``--set`` overrides, applied in the order ``ftic run --robot R --set …`` applies them
(robot, ``set``, then the axes), so a point's ``metrics.json`` is ``ftic run``'s, bit for bit.
Every point is loaded and built before anything runs; a bad value names its point and key.

:func:`run_sweep` sits on top of the single-run API (:func:`~ftic.scenario.load_scenario`,
:func:`~ftic.experiment.build`, :func:`~ftic.outputs.write_outputs`,
:class:`~ftic.outputs.RunFolder`): a Dask task (:func:`run_point`) runs one point in a
temporary folder and returns its metrics (and its files, if they are kept); the client appends
each result to a journal as it arrives and rewrites ``results.csv`` from it. A point is known by
the hash of its resolved scenario (:func:`digest`): rerunning a killed sweep skips the points
the journal holds.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import itertools
import json
import logging
import math
import os
import socket
import tempfile
import time
import uuid
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .errors import ConfigError, FticError, OutputExists
from .files import FileError, FolderLock, brief, read_text, show_path, write_atomic
from .resources import scenario_path, shipped_or_path, shipped_sweeps
from .scenario import MAX_FILE_BYTES, Seed, load_scenario, parse_yaml

#: Most points a sweep may have.
MAX_POINTS = 100_000
Keep = Literal["none", "failed", "all"]
KEEP: tuple[Keep, ...] = ("none", "failed", "all")
#: A point's status: it ran to the end, its simulation diverged, or it could not run.
STATUSES = ("ok", "diverged", "error")
#: The robot axis's column in the table.
ROBOT_KEY = "robot"
#: Written into a sweep's output folder, so that a folder of something else is never used.
SWEEP_MARKER = ".ftic-sweep"
JOURNAL = ".journal.jsonl"
#: The table's leading columns, before the swept keys; then status, message, wall time.
HEAD = ("index", "folder")
TAIL = ("status", "message", "wall_time")
#: Metric fields left out of the flattened columns: they name the segment's mode and error,
#: which the column's segment label already says.
_NOT_COLUMNS = ("mode", "error")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class RandomSpec(_Strict):
    """Monte Carlo draws: ``samples`` points, each key drawn from its distribution."""

    samples: int = Field(ge=1, le=MAX_POINTS)
    seed: Seed = 0
    draw: dict[str, Any] = Field(min_length=1)


class SweepSpec(_Strict):
    """A sweep file, validated for structure (points are checked by :func:`points`)."""

    description: str = ""
    base: str = "paper_two_link"
    robot: list[str] | None = Field(None, min_length=1)
    set: dict[str, Any] = {}
    grid: dict[str, list[Any]] = {}
    zip: dict[str, list[Any]] = {}
    random: RandomSpec | None = None


@dataclass(frozen=True)
class Sweep:
    """A sweep file, read and checked.

    Attributes:
        path: the file, as given.
        name: its stem (the default output folder is ``results/<name>/``).
        spec: its content.
        base: the base scenario (a path made absolute, or a shipped scenario's name).
        robots: the robot axis (paths made absolute), or ``None``.
    """

    path: Path
    name: str
    spec: SweepSpec
    base: str
    robots: tuple[str, ...] | None

    def axes(self) -> list[str]:
        """The swept keys, in table order: robot, grid, zip, random draws."""
        keys = [ROBOT_KEY] if self.robots is not None else []
        keys += list(self.spec.grid) + list(self.spec.zip)
        keys += list(self.spec.random.draw) if self.spec.random else []
        return keys

    @property
    def size(self) -> int:
        """How many points the sweep has."""
        return _size(self.spec, self.robots)

    def resolved(self) -> dict[str, Any]:
        """The sweep as it runs, as plain data: a sweep file that gives the same points."""
        d = self.spec.model_dump(exclude_defaults=False)
        d["base"] = self.base
        d["robot"] = list(self.robots) if self.robots is not None else None
        return {k: v for k, v in d.items() if v not in (None, {}, "")}


@dataclass(frozen=True)
class Point:
    """One point of a sweep.

    Attributes:
        index: its place in the sweep (robot, grid, zip, random: the last moves fastest).
        values: each swept key's value.
        overrides: the ``--set`` assignments that make it (robot, fixed, then swept ones).
        robot: the robot axis's value, if any (``ftic run --robot``).
        digest: the hash of its resolved scenario (:func:`digest`).
    """

    index: int
    values: dict[str, Any]
    overrides: tuple[str, ...]
    robot: str | None = None
    digest: str = ""

    @property
    def folder(self) -> str:
        """Its folder's name under ``points/``: the hash's first 12 hex digits."""
        return self.digest[:12]

    def describe(self) -> str:
        """``key=value, …`` of its swept values."""
        return ", ".join(f"{k}={value_text(v)}" for k, v in self.values.items()) or "no axes"


# --------------------------------------------------------------------------- the file


def sweep_path(name: str | Path) -> Path:
    """The sweep file ``name`` names: a path, or the name of a shipped sweep (``sweeps/``).

    Raises:
        ConfigError: a name that is neither a file nor a shipped sweep.
    """
    try:
        return shipped_or_path(name, shipped_sweeps(), "sweep")
    except FileNotFoundError as exc:
        raise ConfigError(str(exc)) from None


def load_sweep(path: str | Path, robots: list[str] | None = None) -> Sweep:
    """Read and check a sweep file (its structure; :func:`points` checks each point).

    Args:
        path: the file, or the name of a shipped sweep.
        robots: a robot axis that replaces the file's (``ftic sweep --robot``; paths relative
            to the current folder).

    Raises:
        ConfigError: the file cannot be read or is invalid; the message starts with its path.
    """
    path = sweep_path(path)
    where = str(path)
    try:
        text = read_text(path, MAX_FILE_BYTES, "sweep file")
    except FileError as exc:
        raise ConfigError(str(exc)) from None
    raw = parse_yaml(text, where)
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: a sweep is a mapping of keys, got {type(raw).__name__}")
    try:
        spec = SweepSpec.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(f"{where}: {_first_error(exc)}") from None
    try:
        _check(spec)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    here = path.resolve().parent
    base = spec.base
    if _is_path(base):
        base = str(_relative_to(base, here))
        if not Path(base).is_file():
            raise ConfigError(f"{where}: base: scenario file {show_path(base)} not found")
    else:
        try:
            scenario_path(base)
        except FileNotFoundError as exc:
            raise ConfigError(f"{where}: base: {exc}") from None
    if robots is not None:
        axis: tuple[str, ...] | None = tuple(_robot_path(r, Path.cwd()) for r in robots)
    elif spec.robot is not None:
        axis = tuple(_robot_path(r, here) for r in spec.robot)
    else:
        axis = None
    sweep = Sweep(path, path.stem, spec, base, axis)
    if sweep.size > MAX_POINTS:
        raise ConfigError(
            f"{where}: {sweep.size:,} points, more than the {MAX_POINTS:,} a sweep may have"
        )
    return sweep


def _is_path(text: str) -> bool:
    return "/" in text or text.endswith((".yaml", ".yml"))


def _relative_to(text: str, here: Path) -> Path:
    p = Path(text).expanduser()
    return p if p.is_absolute() else (here / p).resolve()


def _robot_path(robot: str, here: Path) -> str:
    """A robot given as a file relative to ``here`` made absolute; a name stays a name."""
    try:
        candidate = _relative_to(robot, here)
        if candidate.is_file():
            return str(candidate)
    except (OSError, ValueError):
        pass
    return robot


def _first_error(exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = [str(p) for p in err["loc"] if not str(p).startswith(("function-", "constrained-"))]
    path = ".".join(loc)
    if err["type"] == "extra_forbidden":
        model: type[BaseModel] = RandomSpec if loc[:1] == ["random"] else SweepSpec
        valid = ", ".join(model.model_fields)
        return f"{path}: unknown key {brief(loc[-1])}; valid keys here: {valid}"
    if err["type"] == "missing":
        return f"{path}: required key is missing"
    return f"{path}: {err['msg']} (got {brief(err['input'])})"


def _check_key(key: str, path: str) -> None:
    if not key or not all(key.split(".")) or "=" in key or key != key.strip():
        raise ConfigError(
            f"{brief(key)} is not a dotted scenario key (e.g. controller.phi.k1)", path
        )


def _check(spec: SweepSpec) -> None:
    """What the schema cannot say: keys, list lengths, draws, one place per key."""
    seen: dict[str, str] = {}
    places: list[tuple[str, list[str]]] = [
        ("set", list(spec.set)),
        ("grid", list(spec.grid)),
        ("zip", list(spec.zip)),
        ("random.draw", list(spec.random.draw) if spec.random else []),
    ]
    for place, keys in places:
        for key in keys:
            _check_key(key, f"{place}.{key}")
            if key in seen:
                raise ConfigError(
                    f"{key} is given in both {seen[key]} and {place}", f"{place}.{key}"
                )
            if spec.robot is not None and key in ("robot.urdf", ROBOT_KEY):
                raise ConfigError(
                    f"{key} is set by the robot axis; give the arms there", f"{place}.{key}"
                )
            seen[key] = place
    for key, values in spec.grid.items():
        if not values:
            raise ConfigError("expected a non-empty list of values", f"grid.{key}")
    lengths = {key: len(values) for key, values in spec.zip.items()}
    if lengths and (min(lengths.values()) == 0 or len(set(lengths.values())) > 1):
        raise ConfigError(
            "zip axes move together: they need lists of one same, non-zero length, got "
            + ", ".join(f"{k}: {n}" for k, n in lengths.items()),
            "zip",
        )
    if spec.robot is not None and any(not r for r in spec.robot):
        raise ConfigError("a robot is a name from 'ftic robots' or a URDF path", "robot")
    if spec.random:
        for key, draw in spec.random.draw.items():
            _check_draw(draw, f"random.draw.{key}")
    for key, value in spec.set.items():
        value_text(value, f"set.{key}")
    for place, axes in (("grid", spec.grid), ("zip", spec.zip)):
        for key, values in axes.items():
            for i, v in enumerate(values):
                value_text(v, f"{place}.{key}.{i}")


def _number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _check_draw(draw: Any, path: str) -> None:
    kinds = ("uniform", "integers", "choice")
    if not isinstance(draw, dict) or len(draw) != 1 or next(iter(draw)) not in kinds:
        raise ConfigError(
            f"a draw is one of {{uniform: [lo, hi]}}, {{integers: [lo, hi]}}, "
            f"{{choice: [a, b, …]}}; got {brief(draw)}",
            path,
        )
    kind, body = next(iter(draw.items()))
    where = f"{path}.{kind}"
    if kind == "choice":
        if not isinstance(body, list) or not body:
            raise ConfigError(f"expected a non-empty list of values, got {brief(body)}", where)
        for v in body:
            value_text(v, where)
        return
    if not (isinstance(body, list) and len(body) == 2 and all(map(_number, body))):
        raise ConfigError(f"expected [lo, hi], two numbers, got {brief(body)}", where)
    lo, hi = body
    if kind == "uniform":
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"expected finite lo < hi, got {brief(body)}", where)
    elif not (isinstance(lo, int) and isinstance(hi, int) and -(2**63) <= lo <= hi < 2**63):
        raise ConfigError(f"expected integers lo ≤ hi (64-bit), got {brief(body)}", where)


def _size(spec: SweepSpec, robots: tuple[str, ...] | None) -> int:
    n = len(robots) if robots is not None else 1
    for values in spec.grid.values():
        n *= len(values)
    n *= len(next(iter(spec.zip.values()))) if spec.zip else 1
    return n * (spec.random.samples if spec.random else 1)


# --------------------------------------------------------------------------- points


def value_text(value: Any, path: str = "value") -> str:
    """``value`` as the YAML text after ``--set key=``, one line, read back to the same value.

    Floats are written as ``repr`` (exact), infinities as ``.inf``; strings JSON-quoted.

    Raises:
        ConfigError: a value that has no such text (a mapping with non-string keys…).
    """
    text = _text(value, path)
    try:
        back = parse_yaml(text, path)
    except ConfigError:
        back = object()
    if not _same(back, value):
        raise ConfigError(f"the value {brief(value)} cannot be written as an override", path)
    return text


def _text(value: Any, path: str) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(_text(v, path) for v in value) + "]"
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise ConfigError(f"mapping keys must be strings, got {brief(value)}", path)
        return (
            "{" + ", ".join(f"{_text(k, path)}: {_text(v, path)}" for k, v in value.items()) + "}"
        )
    raise ConfigError(f"cannot write {brief(value)} as an override", path)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if type(a) is not type(b):
        return False
    if isinstance(a, list):
        return len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    return bool(a == b)


def _draw(draw: dict[str, Any], rng: Any) -> Any:
    kind, body = next(iter(draw.items()))
    if kind == "uniform":
        return float(rng.uniform(body[0], body[1]))
    if kind == "integers":
        return int(rng.integers(body[0], body[1], endpoint=True))
    return body[int(rng.integers(len(body)))]


def expand(sweep: Sweep) -> list[Point]:
    """The sweep's points, in order (their digests not yet computed: see :func:`points`)."""
    import numpy as np

    from .scenario import robot_overrides  # what ``ftic run --robot`` sets, the same here

    spec = sweep.spec
    fixed = [f"{k}={value_text(v)}" for k, v in spec.set.items()]
    robots: list[str | None] = list(sweep.robots) if sweep.robots is not None else [None]
    grid = list(itertools.product(*spec.grid.values())) if spec.grid else [()]
    zipped = list(zip(*spec.zip.values(), strict=True)) if spec.zip else [()]
    draws: list[dict[str, Any]] = [{}]
    if spec.random:
        draws = []
        for i in range(spec.random.samples):
            rng = np.random.default_rng([spec.random.seed, i])
            draws.append({k: _draw(d, rng) for k, d in spec.random.draw.items()})
    out: list[Point] = []
    for robot, cell, row, drawn in itertools.product(robots, grid, zipped, draws):
        values: dict[str, Any] = {ROBOT_KEY: robot} if robot is not None else {}
        values.update(zip(spec.grid, cell, strict=True))
        values.update(zip(spec.zip, row, strict=True))
        values.update(drawn)
        swept = [f"{k}={value_text(v)}" for k, v in values.items() if k != ROBOT_KEY]
        overrides = (*robot_overrides(robot), *fixed, *swept)
        out.append(Point(len(out), values, overrides, robot))
    return out


def digest(scenario: Any) -> str:
    """The hash that identifies a point: SHA-256 of its resolved scenario (``to_dict``, paths
    absolute) and of ftic's version, as canonical JSON."""
    from . import __version__

    doc = {"ftic": __version__, "scenario": scenario.to_dict()}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def points(sweep: Sweep, on_point: Callable[[int], None] | None = None) -> list[Point]:
    """Expand the sweep and validate every point: its scenario loads and builds (every check
    ``ftic run`` makes before it runs). Returns the points with their digests.

    Args:
        sweep: from :func:`load_sweep`.
        on_point: called with the number of points checked so far (progress).

    Raises:
        ConfigError: ``<sweep file>: point <i> (<key>=<value>, …): <the scenario's error>``, or
            two points that are the same scenario.
    """
    from .experiment import build

    out: list[Point] = []
    by_digest: dict[str, Point] = {}
    for p in expand(sweep):
        try:
            scenario = load_scenario(sweep.base, list(p.overrides))
            build(scenario)
        except FticError as exc:
            raise ConfigError(f"{sweep.path}: point {p.index} ({p.describe()}): {exc}") from None
        p = Point(p.index, p.values, p.overrides, p.robot, digest(scenario))
        twin = by_digest.get(p.digest)
        if twin is not None:
            raise ConfigError(
                f"{sweep.path}: points {twin.index} ({twin.describe()}) and {p.index} "
                f"({p.describe()}) are the same scenario; remove the repeated value"
                + (" or change random.seed" if sweep.spec.random else "")
            )
        by_digest[p.digest] = p
        out.append(p)
        if on_point is not None:
            on_point(len(out))
    return out


# --------------------------------------------------------------------------- one point (a task)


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
    from .experiment import build
    from .outputs import stream_run, write_outputs

    start, cpu = time.perf_counter(), time.process_time()
    out: dict[str, Any] = {"status": "error", "message": "", "metrics": None, "files": None}
    out["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    try:
        with warnings.catch_warnings(), tempfile.TemporaryDirectory(prefix="ftic-point-") as tmp:
            warnings.simplefilter("ignore")  # the client showed them when it validated the point
            scenario = load_scenario(task.base, list(task.overrides))
            mine = digest(scenario)
            if mine != task.digest:
                raise ConfigError(
                    f"this worker resolves the point to another scenario (hash {mine[:12]}, the "
                    f"client's {task.digest[:12]}): workers need the same ftic and the same files "
                    "at the same paths as the client"
                )
            experiment = build(scenario)
            folder = Path(tmp)
            run = stream_run(experiment, folder)  # as ftic run: the same metrics, bit for bit
            if run.status == "interrupted":
                raise run.failure
            status = "ok" if run.status == "complete" else "diverged"
            if run.failure is not None:
                out["message"] = str(run.failure)
            write_outputs(
                run.result,
                experiment,
                folder,
                figures=False,
                replay=False,
                metrics=run.metrics,
                chunks=run.chunks.folder,
                warnings=run.warnings,
                command=["ftic", "run", str(task.base), *_set_options(task.overrides)],
            )
            run.chunks.remove()
            out["metrics"] = (folder / "metrics.json").read_text("utf-8")
            if task.keep == "all" or (task.keep == "failed" and status != "ok"):
                out["files"] = {
                    str(f.relative_to(folder)): f.read_bytes()
                    for f in sorted(folder.rglob("*"))
                    if f.is_file()
                }
            out["status"] = status
    except Exception as exc:  # a point that cannot run is a row, not the end of the sweep
        out["message"] = str(exc) if isinstance(exc, FticError) else f"{type(exc).__name__}: {exc}"
    out["wall_time"] = time.perf_counter() - start
    out["cpu_time"] = time.process_time() - cpu
    return out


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
    """``metrics.json`` as columns ``<segment>.<metric>`` (per-joint lists: their maximum)."""
    if not metrics:
        return {}
    segments = metrics.get("segments") or []
    out: dict[str, Any] = {}
    for label, seg in zip(segment_labels(segments), segments, strict=True):
        for name, value in seg.items():
            if name in _NOT_COLUMNS:
                continue
            if isinstance(value, list):
                value = max(value) if value else None
            out[f"{label}.{name}"] = value
    return out


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return value
    if isinstance(value, list | dict):
        return value_text(value)
    return str(value)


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
            writer.writerow([_cell(row.get(c)) for c in cols])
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
        kinds = {"number" if _number(v) else type(v).__name__ for v in values if v is not None}
        if len(kinds) > 1 or kinds & {"list", "dict"}:
            values = [None if v is None else _cell(v) for v in values]
        elif kinds == {"number"}:
            values = [None if v is None else float(v) for v in values]
        data[c] = values
    buf = io.BytesIO()
    pq.write_table(pa.table(data), buf)
    write_atomic(path, buf.getvalue())
    return True


# --------------------------------------------------------------------------- the output folder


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

    def __enter__(self) -> SweepFolder:
        out = self.out
        if out.exists() and not out.is_dir():
            raise OutputExists(f"output {show_path(out)} exists and is not a folder")
        self._lock.__enter__()
        try:
            if out.is_dir() and any(out.iterdir()) and not (out / SWEEP_MARKER).is_file():
                raise OutputExists(
                    f"output folder {show_path(out)} is not empty and is not a sweep's; "
                    "choose another --out"
                )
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
        if not path.is_file():
            return entries
        with path.open("rb") as f:
            for line in f:
                try:
                    e = json.loads(line)
                    key = e["digest"]
                except (ValueError, KeyError, TypeError):
                    continue
                if e.get("lost"):
                    entries.pop(key, None)
                else:
                    entries[key] = e
        return entries

    def record(self, entry: dict[str, Any]) -> None:
        """Append one finished point to the journal (flushed to disk before returning)."""
        line = json.dumps(entry, allow_nan=True, separators=(",", ":")) + "\n"
        fd = os.open(self.out / JOURNAL, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        try:
            os.write(fd, line.encode())
            os.fsync(fd)
        finally:
            os.close(fd)

    def keep_folder(self, point: Point, status: str, files: dict[str, bytes]) -> None:
        """Write a point's files into ``points/<folder>/`` through a :class:`RunFolder`."""
        from .outputs import RunFolder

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
        startup: seconds to start (or reach) the cluster and warm its workers.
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


@contextlib.contextmanager
def cluster(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A Dask client: of a ``LocalCluster`` (one single-threaded worker process per core, or
    ``workers``), or of the running cluster at ``scheduler``.

    A task whose worker dies is run again on another one once (``allowed-failures: 1`` for the
    local cluster's scheduler; a cluster of your own has its own setting), then reported.

    Raises:
        FileError: the scheduler cannot be reached.
    """
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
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
            silence_logs=logging.ERROR,  # not Dask's warnings of tasks cancelled at the end
        )
    with local, Client(local) as client:
        yield client


def _warm() -> None:
    """Run a 10 ms point of the paper's scenario, perturbed, on a worker: its imports
    (Pinocchio, the URDF writer) and caches are then loaded, so that the first point's time is
    its own."""
    base = "paper_two_link"
    overrides = ("sim.duration=0.01", "robot.nominal.urdf=null", "robot.nominal.perturbation={}")
    run_point(Task(base, overrides, digest(load_scenario(base, list(overrides))), "none"))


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

    Raises:
        OutputExists, FileError: the folder cannot be used.
    """
    with SweepFolder(out) as folder:
        text = yaml.safe_dump(sweep.resolved(), sort_keys=False, allow_unicode=True)
        header = f"# the resolved sweep: 'ftic sweep {out}/sweep.yaml' runs the same points\n"
        write_atomic(out / "sweep.yaml", (header + text).encode())
        journal = folder.journal()
        table = Table(pts, {p.digest: journal[p.digest] for p in pts if p.digest in journal})
        todo = [p for p in pts if p.digest not in table.entries]
        state = Progress(len(pts), skipped=len(pts) - len(todo))
        axes = sweep.axes()
        start = time.perf_counter()
        startup = 0.0
        task_times: list[float] = []
        cpu_times: list[float] = []
        try:
            if todo:
                with cluster(scheduler, workers) as client:
                    client.run(_warm)
                    state.workers = sum(
                        w["nthreads"] for w in client.scheduler_info()["workers"].values()
                    )
                    startup = time.perf_counter() - start
                    times = (task_times, cpu_times)
                    _run(client, sweep, todo, folder, table, keep, state, progress, times, task)
            else:
                startup = time.perf_counter() - start
        finally:  # the journal is the record: a point an interrupt caught half-noted is in it
            journal = folder.journal()
            table.entries.update({p.digest: journal[p.digest] for p in pts if p.digest in journal})
            table.write(out, axes, parquet=True)
        if figure:
            draws = sweep.spec.random.draw if sweep.spec.random else {}
            continuous = tuple(k for k, d in draws.items() if "choice" not in d)
            save_figure(out / "sweep.png", table.rows(), axes, sweep.name, continuous)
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
            task_times=task_times,
            cpu_times=cpu_times,
            out=out,
        )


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
                lost = False
                try:
                    result = future.result()
                except KilledWorker as exc:
                    lost = True
                    result = {
                        "status": "error",
                        "message": f"its worker died twice (retried once): {exc}",
                        "wall_time": None,
                        "metrics": None,
                    }
                except Exception as exc:  # the task could not run at all (the cluster failed)
                    lost = True
                    result = {
                        "status": "error",
                        "message": f"{type(exc).__name__}: {exc}",
                        "wall_time": None,
                        "metrics": None,
                    }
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


# --------------------------------------------------------------------------- the figure

#: Most boxes drawn against an axis of values (grid, zip, robots, choices), and the bins of a
#: continuous one (random uniform and integer draws).
MAX_BOXES = 48
BINS = 8


def key_metrics(rows: list[dict[str, Any]]) -> list[str]:
    """The columns ``sweep.png`` draws: each segment's final error (``pim.final_error``: the
    mode's own error at the segment's end, ``ssm.final_error``: ``|q̇|``…), in table order."""
    seen: dict[str, None] = {}
    for row in rows:
        for k in row:
            if k.endswith(".final_error"):
                seen[k] = None
    return list(seen)


def _numeric(values: list[Any]) -> bool:
    return all(_number(v) for v in values)


def save_figure(
    path: Path,
    rows: list[dict[str, Any]],
    axes: list[str],
    title: str,
    continuous: tuple[str, ...] = (),
) -> None:
    """Draw ``sweep.png``: each key metric (rows) against each swept axis (columns), for the
    points that ran to the end: one box per value of the axis, across the points that share it
    (the random draws of a grid cell…); for a ``continuous`` axis (a uniform or integer draw),
    the points and one box per bin of :data:`BINS`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ok = [r for r in rows if r.get("status") == "ok"]
    metrics = key_metrics(ok) or ["(no metrics)"]
    columns = axes or ["(all points)"]
    fig = Figure(figsize=(3.6 * len(columns) + 0.6, 2.6 * len(metrics) + 0.8), dpi=100)
    FigureCanvasAgg(fig)
    grid = fig.subplots(len(metrics), len(columns), squeeze=False)
    for i, metric in enumerate(metrics):
        for j, axis in enumerate(columns):
            ax = grid[i][j]
            pairs = [
                (r.get(axis, 0), r[metric])
                for r in ok
                if _number(r.get(metric)) and math.isfinite(r[metric])
            ]
            if not pairs:
                ax.text(0.5, 0.5, "no finished points", ha="center", va="center")
            else:
                _panel(ax, pairs, axis in continuous)
            if i == len(metrics) - 1:
                ax.set_xlabel(axis, fontsize=8)
            if j == 0:
                ax.set_ylabel(metric, fontsize=8)
            ax.tick_params(labelsize=7)
    fig.suptitle(f"{title}: {len(ok)} of {len(rows)} points ran to the end", fontsize=10)
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.08, top=0.92, hspace=0.35, wspace=0.3)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    write_atomic(path, buf.getvalue())


def _label(x: Any) -> str:
    return f"{x:.4g}" if isinstance(x, float) else _cell(x)[:16]


def _panel(ax: Any, pairs: list[tuple[Any, float]], continuous: bool) -> None:
    xs = [x for x, _ in pairs]
    ys = [y for _, y in pairs]
    if min(ys) > 0 and max(ys) / min(ys) > 100:
        ax.set_yscale("log")
    distinct = list(dict.fromkeys(_cell(x) for x in xs))
    numeric = _numeric(xs)
    if not (continuous and numeric and min(xs) < max(xs)):
        values = sorted(dict.fromkeys(xs)) if numeric else list(dict.fromkeys(xs))
        values = values[:MAX_BOXES]
        boxes = [[y for x, y in pairs if _cell(x) == _cell(v)] for v in values]
        ax.boxplot(boxes)
        ax.set_xticks(range(1, len(values) + 1), [_label(v) for v in values])
        return
    bins = min(BINS, len(distinct))
    lo, hi = min(xs), max(xs)
    width = (hi - lo) / bins
    groups: list[list[float]] = [[] for _ in range(bins)]
    for x, y in pairs:
        groups[min(int((x - lo) / width), bins - 1)].append(y)
    centres = [lo + width * (k + 0.5) for k in range(bins)]
    used = [k for k in range(bins) if groups[k]]
    ax.boxplot(
        [groups[k] for k in used],
        positions=[centres[k] for k in used],
        widths=width * 0.7,
        manage_ticks=False,
    )
    ax.scatter(xs, ys, s=6, alpha=0.5, color="tab:blue")
    ax.set_xlim(lo - width / 2, hi + width / 2)
