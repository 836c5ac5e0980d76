"""The sweep file and its points (:mod:`ftic.study.sweep` runs them).

Sweeps: one scenario run over many points (gains, perturbations, arms) on a Dask cluster.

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
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ftic.errors import ConfigError, FticError
from ftic.files import FileError, brief, read_text, show_path
from ftic.resources import scenario_path, shipped_or_path, shipped_sweeps
from ftic.scenario.schema import (
    MAX_FILE_BYTES,
    Seed,
    apply_override,
    load_scenario,
    parse_yaml,
    robot_overrides,
)
from ftic.sim.builder import build
from ftic.version import version

#: Most points a sweep may have.
MAX_POINTS = 100_000
#: The most ``key=value`` assignments a sweep's points may hold (points × keys: about 200 bytes
#: each in memory, so 400 MB), as ``sim.max_work`` bounds a run.
MAX_ASSIGNMENTS = 2_000_000
#: The robot axis's column in the table.
ROBOT_KEY = "robot"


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

    def describe(self, most: int = 6) -> str:
        """``key=value, …`` of its swept values: the first ``most``, then how many more."""
        shown = [f"{k}={value_text(v)}" for k, v in itertools.islice(self.values.items(), most)]
        more = len(self.values) - len(shown)
        return ", ".join(shown + ([f"… and {more} more"] if more > 0 else [])) or "no axes"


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


def load_sweep(
    path: str | Path,
    robots: list[str] | None = None,
    samples: int | None = None,
    overrides: Sequence[str] = (),
) -> Sweep:
    """Read and check a sweep file (its structure; :func:`points` checks each point).

    Args:
        path: the file, or the name of a shipped sweep.
        robots: a robot axis that replaces the file's (``ftic sweep --robot``; paths relative
            to the current folder).
        samples: how many random draws, instead of the file's ``random.samples`` (``ftic sweep
            --samples``: sample ``i`` is the same draw whatever the count, so a trial's points
            are the first of the full sweep's).
        overrides: ``key=value`` assignments added to the file's ``set`` (``ftic sweep
            --set``), the value read as YAML; a key the sweep sweeps is refused.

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
    _trial(raw, samples, overrides, where)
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
    keys = len(sweep.axes()) + len(spec.set)
    if sweep.size * keys > MAX_ASSIGNMENTS:
        raise ConfigError(
            f"{where}: {sweep.size:,} points of {keys:,} keys each are "
            f"{sweep.size * keys:,} assignments, more than the {MAX_ASSIGNMENTS:,} a sweep "
            "holds in memory: split it into sweeps of fewer points, or sweep fewer keys"
        )
    return sweep


def _trial(raw: dict, samples: int | None, overrides: Sequence[str], where: str) -> None:
    """``--samples`` and ``--set`` applied to the sweep file's data, before it is checked."""
    if samples is not None:
        if not isinstance(raw.get("random"), dict):
            raise ConfigError(
                f"--samples {samples}: {where} has no random draws (random.samples) to count"
            )
        raw["random"]["samples"] = samples
    if not overrides:
        return
    fixed = raw.setdefault("set", {})
    if not isinstance(fixed, dict):
        return  # the schema says what is wrong with the file's set
    random = raw.get("random")
    swept = {
        "grid": raw.get("grid"),
        "zip": raw.get("zip"),
        "random.draw": random.get("draw") if isinstance(random, dict) else None,
    }
    for assignment in overrides:
        key, _, _ = assignment.partition("=")
        key = key.strip()
        parsed: dict[str, Any] = {}
        apply_override(parsed, assignment)  # the value read as ftic run --set reads it
        value: Any = parsed
        for part in key.split("."):
            value = value[part]
        for place, keys in swept.items():
            if isinstance(keys, dict) and key in keys:
                raise ConfigError(
                    f"--set {brief(assignment)}: {where} sweeps {key} in its {place}; "
                    "a --set fixes a key the sweep does not sweep"
                )
        fixed[key] = value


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


def is_number(x: Any) -> bool:
    """An int or a float, not a bool."""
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
    if not (isinstance(body, list) and len(body) == 2 and all(map(is_number, body))):
        raise ConfigError(f"expected [lo, hi], two numbers, got {brief(body)}", where)
    lo, hi = body
    if kind == "uniform":
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"expected finite lo < hi, got {brief(body)}", where)
        if not math.isfinite(hi - lo):
            raise ConfigError(f"hi − lo overflows to infinity, got {brief(body)}", where)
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
    return list(_expand(sweep))


def _expand(sweep: Sweep) -> Iterator[Point]:
    """:func:`expand`, one point at a time: point 0 is checked before point 1 is drawn, so a
    sweep whose points are all wrong costs one point's memory and time."""
    spec = sweep.spec
    fixed = [f"{k}={value_text(v)}" for k, v in spec.set.items()]
    robots: list[str | None] = list(sweep.robots) if sweep.robots is not None else [None]
    grid = itertools.product(*spec.grid.values()) if spec.grid else [()]
    zipped = list(zip(*spec.zip.values(), strict=True)) if spec.zip else [()]
    samples = range(spec.random.samples) if spec.random else range(1)
    index = 0
    for robot, cell, row, i in itertools.product(robots, grid, zipped, samples):
        values: dict[str, Any] = {ROBOT_KEY: robot} if robot is not None else {}
        values.update(zip(spec.grid, cell, strict=True))
        values.update(zip(spec.zip, row, strict=True))
        values.update(_drawn(spec.random, i))
        swept = [f"{k}={value_text(v)}" for k, v in values.items() if k != ROBOT_KEY]
        overrides = (*robot_overrides(robot), *fixed, *swept)
        yield Point(index, values, overrides, robot)
        index += 1


def _drawn(random: RandomSpec | None, i: int) -> dict[str, Any]:
    """Sample ``i``'s draws: ``numpy.random.default_rng([seed, i])``, the same whatever the
    count of samples and the grid cell."""
    if random is None:
        return {}
    import numpy as np  # numpy loads in 0.1 s: the CLI's other commands need none of this

    rng = np.random.default_rng([random.seed, i])
    return {k: _draw(d, rng) for k, d in random.draw.items()}


def digest(scenario: Any) -> str:
    """The hash that identifies a point: SHA-256 of its resolved scenario (``to_dict``, paths
    absolute) and of ftic's version, as canonical JSON."""
    doc = {"ftic": version(), "scenario": scenario.to_dict()}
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

    out: list[Point] = []
    by_digest: dict[str, Point] = {}
    for p in _expand(sweep):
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


def cell_text(value: Any) -> str:
    """A value as a table cell: ``""`` for none, ``repr`` for a float, YAML flow for a list or
    mapping."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return value
    if isinstance(value, list | dict):
        return value_text(value)
    return str(value)
