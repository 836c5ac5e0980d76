"""A scenario's signals and per-joint values: from their YAML form to
:class:`~ftic.scenario.signals.Signal` objects and arrays (:mod:`ftic.scenario` reads the file and
checks
the signals' structure with these; :mod:`ftic.sim.builder` builds with them).

Every error is a :class:`~ftic.errors.ConfigError` naming the dotted path of the bad key.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ftic.errors import ConfigError
from ftic.files import brief
from ftic.scenario.recorded import RecordingError, read_recording
from ftic.scenario.signals import (
    Constant,
    Exponential,
    Piecewise,
    Polynomial,
    Recorded,
    Scaled,
    Signal,
    Sine,
    Stack,
    Sum,
    simplify,
)

#: Deepest nesting of YAML collections, and of signals inside signals.
MAX_DEPTH = 64
#: Most terms (nodes) in one signal.
MAX_SIGNAL_TERMS = 1_000


def dotted(loc: tuple[Any, ...]) -> str:
    """A key's place as a dotted path (``timeline.0.force``), long or odd parts abridged."""
    return ".".join(p if len(p) <= 40 and p.isprintable() else brief(p) for p in map(str, loc))


SIGNAL_KINDS = (
    "constant",
    "sin",
    "cos",
    "exp",
    "poly",
    "sum",
    "stack",
    "piecewise",
    "scale",
    "around_home",
    "weight",
    "file",
)


@dataclass(frozen=True)
class RobotScale:
    """What robot-relative signals are relative to (known once the robot is loaded).

    Attributes:
        home: the home configuration, in angle coordinates ``(n,)``.
        span: per joint, the unit of ``around_home`` signals: a quarter of the joint's finite
            range, at most 1 rad (revolute) or 0.1 m (prismatic) ``(n,)``.
        weight: the robot's weight ``m·g`` [N], the unit of ``weight`` signals.
    """

    home: np.ndarray
    span: np.ndarray
    weight: float


def signal_terms(spec: Any, path: str) -> int:
    """How many terms a signal has (each sine, polynomial coefficient, piece… counts one).

    Raises:
        ConfigError: more than :data:`MAX_SIGNAL_TERMS` terms, or nested deeper than
            :data:`MAX_DEPTH`; checked before the signal is built, so neither costs time.
    """
    count = 0
    stack: list[tuple[Any, int]] = [(spec, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise ConfigError(f"signals nested deeper than {MAX_DEPTH} levels", path)
        count += 1
        if count > MAX_SIGNAL_TERMS:
            raise ConfigError(
                f"a signal may have at most {MAX_SIGNAL_TERMS:,} terms; for recorded data "
                "use fewer, longer pieces",
                path,
            )
        if isinstance(node, dict):
            for kind, body in node.items():
                if kind in ("sum", "stack") and isinstance(body, list):
                    stack.extend((b, depth + 1) for b in body)
                elif kind in ("around_home", "weight"):
                    stack.append((body, depth + 1))
                elif kind == "scale" and isinstance(body, dict):
                    stack.append((body.get("signal"), depth + 1))
                elif kind == "piecewise" and isinstance(body, list):
                    for item in body:
                        if isinstance(item, dict):
                            stack.append((item.get("signal"), depth + 1))
                elif kind == "poly" and isinstance(body, dict):
                    coeffs = body.get("coefficients")
                    count += len(coeffs) if isinstance(coeffs, list) else 0
    return count


def _numbers(x: Any, path: str) -> np.ndarray:
    if isinstance(x, bool) or not (
        isinstance(x, int | float)
        or (
            isinstance(x, list)
            and x
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in x)
        )
    ):
        raise ConfigError(f"expected a number or a list of numbers, got {brief(x)}", path)
    try:
        a = np.atleast_1d(np.asarray(x, dtype=float))
    except OverflowError:
        raise ConfigError(f"values must be finite, got {brief(x)}", path) from None
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"values must be finite, got {brief(x)}", path)
    return a


def _params(spec: Any, path: str, allowed: dict[str, float | None]) -> dict[str, Any]:
    if not isinstance(spec, dict):
        raise ConfigError(
            f"expected a mapping with keys {', '.join(allowed)}, got {brief(spec)}", path
        )
    _refuse_unknown(spec, allowed, path)
    out = {}
    for k, default in allowed.items():
        if k in spec:
            out[k] = _numbers(spec[k], f"{path}.{k}")
        elif default is not None:
            out[k] = np.array([default])
    return out


def _refuse_unknown(spec: Mapping[Any, Any], allowed: Any, path: str, what: str = "key") -> None:
    """A :class:`ConfigError` for the first key of ``spec`` not in ``allowed``, listing those."""
    for k in spec:
        if k not in allowed:
            raise ConfigError(
                f"unknown {what} {brief(k)}; valid {what}s here: {', '.join(allowed)}",
                f"{path}.{dotted((k,))}",
            )


def _dims(params: dict[str, np.ndarray], path: str) -> int:
    sizes = {v.size for v in params.values()} - {1}
    if len(sizes) > 1:
        raise ConfigError(f"parameters have different lengths {sorted(sizes)}", path)
    return sizes.pop() if sizes else 1


def parse_signal(
    spec: Any, path: str, robot: RobotScale | None = None, base: Path | None = None
) -> Signal:
    """Build a :class:`~ftic.scenario.signals.Signal` from scenario data.

    Forms: a number or list (constant); ``{constant: x}``; ``{sin: {amplitude, omega | period,
    phase, offset}}``, ``{cos: …}``; ``{exp: {amplitude, rate, t0, offset}}``;
    ``{poly: {coefficients: [c0, c1, …], t0}}``; ``{sum: [s, …]}``; ``{stack: [s, …]}``;
    ``{piecewise: [{until: t1, signal: s}, …, {signal: s}]}``; ``{scale: {gain, signal}}``.

    Robot-relative forms, for scenarios that run on any arm: ``{around_home: s}`` is
    ``home + span ⊙ s(t)`` (``s`` dimensionless: ±1 is a joint's span, see
    :class:`RobotScale`), ``{weight: s}`` is ``m·g·s(t)`` [N]. Without ``robot`` (validation
    before the robot is loaded) they are checked for structure only.

    Recorded form: ``{file: {path, time, columns, interpolation, outside, header}}``, a CSV or
    NPZ file relative to ``base`` (the scenario's folder; the working directory if ``None``),
    see :mod:`ftic.scenario.recorded`. Derivatives are the interpolant's.
    """
    if not isinstance(spec, dict):
        return Constant(_numbers(spec, path))
    if len(spec) != 1:
        raise ConfigError(
            f"a signal is a single key, one of {', '.join(SIGNAL_KINDS)}; got keys {list(spec)}",
            path,
        )
    kind, body = next(iter(spec.items()))
    here = f"{path}.{kind}"
    if kind == "constant":
        return Constant(_numbers(body, here))
    if kind in ("sin", "cos"):
        return _sine(kind, body, here)
    if kind == "exp":
        return _exponential(body, here)
    if kind == "poly":
        return _polynomial(body, here)
    if kind in ("sum", "stack"):
        return _combined(kind, body, here, robot, base)
    if kind == "piecewise":
        return _piecewise(body, here, robot, base)
    if kind == "file":
        return _recorded(body, here, base)
    if kind == "scale":
        if not isinstance(body, dict) or set(body) != {"gain", "signal"}:
            raise ConfigError("expected {gain: number or list, signal: s}", here)
        inner = parse_signal(body["signal"], f"{here}.signal", robot, base)
        return _scaled(inner, body["gain"], here)
    if kind in ("around_home", "weight"):
        return _robot_relative(kind, body, here, robot, base)
    raise ConfigError(
        f"unknown signal kind {brief(kind)}; valid kinds: {', '.join(SIGNAL_KINDS)}", path
    )


def _sine(kind: str, body: Any, here: str) -> Signal:
    """``{sin: {amplitude, omega | period, phase, offset}}``, or ``cos``."""
    p = _params(
        body,
        here,
        {"amplitude": 1.0, "omega": None, "period": None, "phase": 0.0, "offset": 0.0},
    )
    if ("omega" in p) == ("period" in p):
        raise ConfigError("give exactly one of omega [rad/s] or period [s]", here)
    if "period" in p and np.any(p["period"] <= 0):
        raise ConfigError(f"period must be > 0, got {p['period'].tolist()}", f"{here}.period")
    with np.errstate(all="ignore"):
        omega = p.pop("omega") if "omega" in p else 2.0 * np.pi / p.pop("period")
    n = _dims({**p, "omega": omega}, here)
    with np.errstate(all="ignore"):
        peak = np.abs(p["amplitude"]) * omega * omega  # the largest second derivative
    if not (np.all(np.isfinite(omega)) and np.all(np.isfinite(peak))):
        raise ConfigError(
            f"the frequency is too high: ω = {brief(omega.tolist())} rad/s gives "
            "non-finite derivatives",
            here,
        )
    phase = p["phase"] + (np.pi / 2 if kind == "cos" else 0.0)
    return Sine(p["amplitude"], omega, phase, p["offset"], dim=n)


def _exponential(body: Any, here: str) -> Signal:
    """``{exp: {amplitude, rate, t0, offset}}``."""
    p = _params(body, here, {"amplitude": 1.0, "rate": None, "t0": 0.0, "offset": 0.0})
    if "rate" not in p:
        raise ConfigError("required key is missing", f"{here}.rate")
    if p["t0"].size != 1:
        raise ConfigError("t0 is one number", f"{here}.t0")
    n = _dims({k: v for k, v in p.items() if k != "t0"}, here)
    return Exponential(p["amplitude"], p["rate"], float(p["t0"][0]), p["offset"], dim=n)


def _polynomial(body: Any, here: str) -> Signal:
    """``{poly: {coefficients: [c0, c1, …], t0}}``."""
    if not isinstance(body, dict) or "coefficients" not in body:
        raise ConfigError("expected {coefficients: [c0, c1, ...], t0: ...}", here)
    _refuse_unknown(body, ("coefficients", "t0"), here)
    coeffs = body["coefficients"]
    if not isinstance(coeffs, list) or not coeffs:
        raise ConfigError("expected a non-empty list", f"{here}.coefficients")
    cs = [_numbers(c, f"{here}.coefficients.{i}") for i, c in enumerate(coeffs)]
    n = _dims({str(i): c for i, c in enumerate(cs)}, here)
    t0 = float(_numbers(body.get("t0", 0.0), f"{here}.t0")[0])
    return Polynomial(cs, t0, dim=n)


def _combined(
    kind: str, body: Any, here: str, robot: RobotScale | None, base: Path | None
) -> Signal:
    """``{sum: [s, …]}`` (the terms broadcast to one dimension) or ``{stack: [s, …]}``."""
    if not isinstance(body, list) or not body:
        raise ConfigError("expected a non-empty list of signals", here)
    parts = [parse_signal(s, f"{here}.{i}", robot, base) for i, s in enumerate(body)]
    if kind == "stack":
        return simplify(Stack(parts))
    dims = {p.dim for p in parts}
    if len(dims - {1}) > 1:
        raise ConfigError(f"terms have different dimensions {sorted(dims)}", here)
    n = max(dims)
    return simplify(Sum([_broadcast(p, n) for p in parts]))


def _robot_relative(
    kind: str, body: Any, here: str, robot: RobotScale | None, base: Path | None
) -> Signal:
    """``{around_home: s}`` or ``{weight: s}``; without ``robot``, ``s`` (structure only)."""
    inner = parse_signal(body, here, robot, base)
    if robot is None:
        return inner
    if kind == "weight":
        return _scaled(inner, robot.weight, here)
    n = robot.home.size
    if inner.dim not in (1, n):
        raise ConfigError(f"around_home takes 1 or {n} components, got {inner.dim}", here)
    return simplify(Sum([Constant(robot.home), _scaled(inner, robot.span, here)]))


def _broadcast(s: Signal, n: int) -> Signal:
    return s if s.dim == n else simplify(Stack([s] * n))


def _scaled(signal: Signal, gain: Any, path: str) -> Signal:
    g = _numbers(gain, f"{path}.gain") if not isinstance(gain, np.ndarray) else gain
    n = max(signal.dim, g.size)
    if signal.dim not in (1, n) or g.size not in (1, n):
        raise ConfigError(f"gain has {g.size} values, the signal {signal.dim}", path)
    return simplify(Scaled(_broadcast(signal, n), np.broadcast_to(g, (n,))))


def _piecewise(body: Any, here: str, robot: RobotScale | None, base: Path | None) -> Signal:
    if not isinstance(body, list) or not body:
        raise ConfigError("expected a list of {until: t, signal: s}, the last without until", here)
    breaks, pieces = [], []
    for i, item in enumerate(body):
        p = f"{here}.{i}"
        if not isinstance(item, dict) or "signal" not in item:
            raise ConfigError("expected {until: t, signal: s}", p)
        _refuse_unknown(item, ("until", "signal"), p)
        last = i == len(body) - 1
        if last == ("until" in item):
            raise ConfigError("every piece but the last needs until; the last has none", p)
        if not last:
            until = _numbers(item["until"], f"{p}.until")
            if until.size != 1:
                raise ConfigError(
                    f"until is one time [s], got {brief(item['until'])}", f"{p}.until"
                )
            breaks.append(float(until[0]))
        pieces.append(parse_signal(item["signal"], f"{p}.signal", robot, base))
    try:
        return Piecewise(breaks, pieces)
    except ValueError as exc:
        raise ConfigError(str(exc), here) from None


_FILE_KEYS = ("path", "time", "columns", "interpolation", "outside", "header")


def _recorded(body: Any, here: str, base: Path | None) -> Signal:
    """A ``file`` signal (:mod:`ftic.scenario.recorded`); every problem is a ConfigError at
    ``here``."""

    if not isinstance(body, dict):
        raise ConfigError(
            "expected {path: file.csv, time: t, columns: [...], interpolation, outside}", here
        )
    _refuse_unknown(body, _FILE_KEYS, here)
    given = body.get("path")
    if not isinstance(given, str) or not given:
        raise ConfigError("required: the path of a .csv or .npz file", f"{here}.path")

    def column(x: Any, key: str) -> str | int:
        if isinstance(x, str) or (isinstance(x, int) and not isinstance(x, bool) and x >= 0):
            return x
        raise ConfigError(f"expected a column name or a 0-based index, got {brief(x)}", key)

    time = column(body.get("time", "t"), f"{here}.time")
    if "columns" not in body:
        raise ConfigError("required key is missing", f"{here}.columns")
    raw = body["columns"]
    if isinstance(raw, list):
        if not raw:
            raise ConfigError("expected at least one column", f"{here}.columns")
        columns: list[str | int] = [column(c, f"{here}.columns.{i}") for i, c in enumerate(raw)]
    else:
        columns = [column(raw, f"{here}.columns")]
    choices = {"interpolation": ("hold", "linear", "cubic"), "outside": ("hold", "error")}
    chosen = {"interpolation": "linear", "outside": "error"}
    for key, allowed in choices.items():
        value = body.get(key, chosen[key])
        if value not in allowed:
            raise ConfigError(
                f"got {brief(value)}, expected one of {', '.join(allowed)}", f"{here}.{key}"
            )
        chosen[key] = value
    header = body.get("header", True)
    if not isinstance(header, bool):
        raise ConfigError(f"expected true or false, got {brief(header)}", f"{here}.header")
    p = Path(given)
    file = p if p.is_absolute() or base is None else base / p
    try:
        times, values = read_recording(file, time, columns, header=header, shown=given)
    except RecordingError as exc:
        raise ConfigError(str(exc), here) from None
    except (OSError, ValueError) as exc:  # a path the OS refuses (NUL byte, too long…)
        message = f"recording {brief(given)} cannot be read: {brief(str(exc))}"
        raise ConfigError(message, here) from None
    return Recorded(times, values, chosen["interpolation"], chosen["outside"], name=given)


# --------------------------------------------------------------------------- per-joint values


def per_joint(value: Any, names: list[str], path: str, positive: bool = False) -> np.ndarray:
    """A scalar, an n-list or a ``{joint: value}`` mapping as an ``(n,)`` array."""
    n = len(names)
    if isinstance(value, Mapping):
        unknown = [k for k in value if k not in names]
        if unknown:
            raise ConfigError(
                f"unknown joint {brief(unknown[0])}; joints are: {', '.join(names)}",
                f"{path}.{unknown[0]}",
            )
        missing = [k for k in names if k not in value]
        if missing:
            raise ConfigError(f"missing joints {', '.join(missing)}", path)
        a = np.array([float(value[k]) for k in names])
    else:
        a = np.atleast_1d(np.asarray(value, dtype=float))
        if a.ndim != 1 or a.size not in (1, n):
            raise ConfigError(
                f"expected a scalar, {n} values (one per joint: {', '.join(names)}) or a mapping "
                f"by joint name, got {brief(value)}",
                path,
            )
        a = np.broadcast_to(a, (n,)).copy()
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"values must be finite, got {a.tolist()}", path)
    if positive and not np.all(a > 0):
        raise ConfigError(f"must be > 0, got {a.tolist()}", path)
    return a


def spd_matrix(value: Any, names: list[str], path: str) -> np.ndarray:
    """A scalar (× I), a diagonal (list or mapping) or a full symmetric positive definite matrix."""
    n = len(names)
    if isinstance(value, list) and value and isinstance(value[0], list):
        if not all(isinstance(row, list) and len(row) == n for row in value):
            raise ConfigError(
                f"expected a {n}×{n} matrix (rows of {n} numbers), got {brief(value)}", path
            )
        M = np.asarray(value, dtype=float)
        if M.shape != (n, n):
            raise ConfigError(f"expected a {n}×{n} matrix, got shape {M.shape}", path)
        if not np.all(np.isfinite(M)):
            raise ConfigError(f"values must be finite, got {brief(value)}", path)
        if not np.allclose(M, M.T, atol=1e-12):
            raise ConfigError("matrix must be symmetric", path)
    else:
        M = np.diag(per_joint(value, names, path))
    eig = np.linalg.eigvalsh(M)
    if eig.min() <= 0:
        raise ConfigError(
            f"must be positive definite, smallest eigenvalue is {eig.min():.6g}", path
        )
    return M


def sized_signal(
    spec: object,
    dim: int | tuple[int, ...],
    path: str,
    what: str,
    scale: RobotScale,
    base: Path | None = None,
) -> Signal:
    """The signal ``spec`` at ``path``, checked to have ``dim`` components (or one of ``dim``);
    a scalar stands for every component of an ``int`` ``dim``. ``what`` names it in errors.

    Raises:
        ConfigError: it has another number of components.
    """
    sig = parse_signal(spec, path, scale, base)
    dims = (dim,) if isinstance(dim, int) else dim
    if isinstance(dim, int) and sig.dim == 1 and dim > 1:  # a scalar for every joint
        sig = parse_signal({"stack": [spec] * dim}, path, scale, base)
    if sig.dim not in dims:
        expected = " or ".join(str(d) for d in dims)
        raise ConfigError(f"{what} has {sig.dim} components, expected {expected}", path)
    return sig
