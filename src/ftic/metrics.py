"""Numbers that say whether a run did what the paper claims.

Per executed segment (:class:`~ftic.simulation.Segment`): when the unified error ``r`` settled,
how large the mode's own error is at the end and on average, and how much the joint torque moved
across the switch that starts the segment versus inside it.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .control import Mode
from .simulation import Result, write_atomic

#: Default tolerance on ``‖r‖∞`` for the convergence time.
R_TOL = 1e-3

ERROR_NAME = {Mode.AIM: "e_im", Mode.PIM: "e_p", Mode.SSM: "v"}


@dataclass
class SegmentMetrics:
    """Metrics of one segment.

    Attributes:
        mode: ``"AIM"``, ``"PIM"`` or ``"SSM"``.
        start, end: its time span [s].
        forced: the stop was triggered by ``‖f_h‖ ≥ R``.
        tolerance: the tolerance on ``‖r‖∞`` used for ``convergence_time``.
        convergence_time: time [s] from the segment's start after which ``‖r‖∞`` stays below
            ``tolerance`` until the segment ends; ``None`` if it never does.
        error: which error the next two numbers are about: ``e_im`` (AIM), ``e_p`` (PIM) or
            ``v`` (SSM, the joint velocity).
        final_error: ``‖error‖∞`` at the segment's last tick.
        rms_error: root mean square of all components of the error over the segment.
        switch_torque_step: ``‖τ_k − τ_{k−1}‖∞`` [N·m] at the segment's first tick (``None``
            for the first segment).
        max_torque_step: the largest ``‖τ_k − τ_{k−1}‖∞`` [N·m] between ticks inside it.
        saturated_fraction: fraction of its ticks on which some joint's torque was clamped at
            its effort limit.
        position_excursion: per joint, how far [rad or m] the joint went past its position
            limits (0 if it stayed within them); ``None`` without limits.
        velocity_excursion: per joint, how far [rad/s or m/s] ``|q̇|`` went past its velocity
            limit; ``None`` without limits.
    """

    mode: str
    start: float
    end: float
    forced: bool
    tolerance: float
    convergence_time: float | None
    error: str
    final_error: float
    rms_error: float
    switch_torque_step: float | None
    max_torque_step: float
    saturated_fraction: float = 0.0
    position_excursion: list[float] | None = None
    velocity_excursion: list[float] | None = None


@dataclass(frozen=True)
class Limits:
    """Joint limits to judge a run against, in velocity coordinates ``(nv,)``.

    Attributes:
        lower, upper: position limits (±inf where none, e.g. continuous joints).
        velocity: velocity limits (inf where none).
        q_index: column of each joint's position in the log's ``q``.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    q_index: np.ndarray


def _excursion(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> list[float]:
    """Per column, the largest distance of ``x`` outside ``[lower, upper]`` (0 inside)."""
    if len(x) == 0:
        return [0.0] * len(lower)
    with np.errstate(invalid="ignore"):
        over = np.maximum(np.nanmax(x, axis=0) - upper, 0.0)
        under = np.maximum(lower - np.nanmin(x, axis=0), 0.0)
    return [float(v) for v in np.nan_to_num(np.maximum(over, under))]


def convergence_time(t: np.ndarray, err: np.ndarray, tol: float) -> float | None:
    """Time from ``t[0]`` after which ``err`` (one value per tick) stays below ``tol``."""
    above = np.flatnonzero(~(err < tol))
    if len(above) == 0:
        return 0.0
    last = above[-1]
    if last == len(err) - 1:
        return None
    return float(t[last + 1] - t[0])


def segment_metrics(
    result: Result, tol: float = R_TOL, limits: Limits | None = None
) -> list[SegmentMetrics]:
    """Metrics of every segment of ``result`` (limit excursions if ``limits`` are given)."""
    steps = np.abs(np.diff(result.tau, axis=0)).max(axis=1) if len(result.t) > 1 else np.zeros(0)
    out = []
    for seg in result.segments:
        sl = slice(seg.first, seg.stop)
        t = result.t[sl]
        r_inf = np.abs(result.r[sl]).max(axis=1)
        name = ERROR_NAME[seg.mode]
        err = getattr(result, name)[sl]
        inside = steps[seg.first : seg.stop - 1]
        out.append(
            SegmentMetrics(
                mode=seg.mode.name,
                start=seg.start,
                end=seg.end,
                forced=seg.forced,
                tolerance=tol,
                convergence_time=convergence_time(t, r_inf, tol),
                error=name,
                final_error=float(np.abs(err[-1]).max()),
                rms_error=float(np.sqrt(np.mean(err**2))),
                switch_torque_step=float(steps[seg.first - 1]) if seg.first > 0 else None,
                max_torque_step=float(inside.max()) if len(inside) else 0.0,
                saturated_fraction=_fraction(result.saturated[sl]),
                position_excursion=None
                if limits is None
                else _excursion(result.q[sl][:, limits.q_index], limits.lower, limits.upper),
                velocity_excursion=None
                if limits is None
                else _excursion(
                    np.abs(result.v[sl]), np.zeros_like(limits.velocity), limits.velocity
                ),
            )
        )
    return out


def _fraction(saturated: np.ndarray) -> float:
    return float(saturated.any(axis=1).mean()) if saturated.size else 0.0


def window_max(result: Result, name: str, start: float, end: float) -> float:
    """``max |x|`` of the logged array ``name`` over ticks in ``[start, end)`` (NaN ignored)."""
    sel = (result.t >= start - 1e-9) & (result.t < end - 1e-9)
    return float(np.nanmax(np.abs(getattr(result, name)[sel])))


def save_metrics(metrics: list[SegmentMetrics], path: Path, **extra: object) -> None:
    """Write ``metrics.json`` atomically."""
    doc = {**extra, "segments": [asdict(m) for m in metrics]}
    write_atomic(path, (json.dumps(doc, indent=2) + "\n").encode())


def summary_table(metrics: list[SegmentMetrics]) -> str:
    """A one-screen text table of the metrics."""
    head = (
        f"{'mode':<5} {'start':>6} {'end':>6} {'t_conv':>8} {'error':>5} {'final':>10} "
        f"{'rms':>10} {'switch Δτ':>10} {'max Δτ':>10}"
    )
    lines = [head, "-" * len(head)]
    for m in metrics:
        conv = "never" if m.convergence_time is None else f"{m.convergence_time:.3f}"
        switch = "-" if m.switch_torque_step is None else f"{m.switch_torque_step:.3g}"
        mode = m.mode + ("*" if m.forced else "")
        lines.append(
            f"{mode:<5} {m.start:>6.2f} {m.end:>6.2f} {conv:>8} {m.error:>5} "
            f"{m.final_error:>10.3e} {m.rms_error:>10.3e} {switch:>10} {m.max_torque_step:>10.3g}"
        )
    tol = metrics[0].tolerance if metrics else R_TOL
    lines.append(
        f"t_conv: time [s] after which ‖r‖∞ stays below {tol:g}; Δτ in N·m per tick"
        + ("; * stop forced by ‖f_h‖ ≥ R" if any(m.forced for m in metrics) else "")
    )
    return "\n".join(lines)
