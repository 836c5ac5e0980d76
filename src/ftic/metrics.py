"""Numbers that say whether a run did what the paper claims.

Per executed segment (:class:`~ftic.simulation.Segment`): when the unified error ``r`` settled,
how large the mode's own error is at the end and on average, and how much the joint torque moved
across the switch that starts the segment versus inside it.
"""

from __future__ import annotations

import json
import warnings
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


def convergence_time(t: np.ndarray, err: np.ndarray, tol: float) -> float | None:
    """Time from ``t[0]`` after which ``err`` (one value per tick) stays below ``tol``."""
    above = np.flatnonzero(~(err < tol))
    if len(above) == 0:
        return 0.0
    last = above[-1]
    if last == len(err) - 1:
        return None
    return float(t[last + 1] - t[0])


class _Running:
    """The running reductions of one segment (:class:`SegmentAccumulator`)."""

    def __init__(self, law: int, first: int, start: float, switch_step: float | None) -> None:
        self.law, self.first, self.start = law, first, start
        self.switch_step = switch_step
        self.rows = 0
        self.converged_at: float | None = start  # t after the last tick above tolerance
        self.pending = False  # the last tick seen was above tolerance
        self.final = np.nan
        self.squares = 0.0
        self.count = 0
        self.max_step = np.float64(0.0)
        self.saturated = 0
        self.q_lo: np.ndarray | None = None
        self.q_hi: np.ndarray | None = None
        self.v_hi: np.ndarray | None = None


class SegmentAccumulator:
    """:class:`SegmentMetrics` of a run fed block by block, in order, never holding it whole.

    Pass :meth:`add` as ``simulate(on_chunk=…)`` (or call it with a whole run's rows, as
    :func:`segment_metrics` does): memory stays that of one segment's per-joint extremes.

    Args:
        modes: the mode of each law index of the controller.
        forced: the law index of the force-triggered stop.
        dt: control period [s].
        tol: the tolerance on ``‖r‖∞`` for the convergence time.
        limits: joint limits to measure excursions against, or ``None``.
    """

    def __init__(
        self,
        modes: list[Mode],
        forced: int,
        dt: float,
        tol: float = R_TOL,
        limits: Limits | None = None,
    ) -> None:
        self.modes, self.forced, self.dt, self.tol, self.limits = modes, forced, dt, tol, limits
        self.done: list[SegmentMetrics] = []
        self._open: _Running | None = None
        self._ticks = 0
        self._last_tau: np.ndarray | None = None
        self._last_t = 0.0

    def add(self, rows: dict[str, np.ndarray]) -> None:
        """Feed the next block of rows (``t``, ``law``, ``r``, ``tau``, ``v``, ``q``,
        ``saturated`` and the mode errors ``e_im``, ``e_p``)."""
        law = rows["law"]
        n = len(law)
        if n == 0:
            return
        tau = rows["tau"]
        steps = np.abs(np.diff(tau, axis=0)).max(axis=1) if n > 1 else np.zeros(0)
        joined = None
        if self._last_tau is not None:
            joined = float(np.abs(tau[0] - self._last_tau).max())
        cuts = np.flatnonzero(np.diff(law)) + 1
        for a, b in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [n]]), strict=True):
            k = int(law[a])
            seg = self._open
            if seg is None or seg.law != k:
                if seg is not None:
                    self._close(seg)
                step = (joined if a == 0 else float(steps[a - 1])) if self._ticks + a else None
                seg = self._open = _Running(k, self._ticks + int(a), float(rows["t"][a]), step)
            elif a == 0 and joined is not None:  # the segment goes on from the last block
                seg.max_step = np.maximum(seg.max_step, joined)
            self._feed(seg, {name: x[a:b] for name, x in rows.items()}, steps[a : b - 1])
        self._ticks += n
        self._last_tau = tau[-1].copy()
        self._last_t = float(rows["t"][-1])

    def _feed(self, seg: _Running, rows: dict[str, np.ndarray], inside: np.ndarray) -> None:
        t = rows["t"]
        r_inf = np.abs(rows["r"]).max(axis=1)
        above = np.flatnonzero(~(r_inf < self.tol))
        if seg.pending:  # the previous block ended above tolerance: this block's first tick
            seg.converged_at = float(t[0])
        if len(above):
            last = above[-1]
            seg.pending = last == len(t) - 1
            seg.converged_at = None if seg.pending else float(t[last + 1])
        elif seg.pending:
            seg.pending = False
        err = rows[ERROR_NAME[self.modes[seg.law]]]
        seg.final = float(np.abs(err[-1]).max())
        seg.squares += float(np.sum(err**2))
        seg.count += err.size
        if len(inside):
            seg.max_step = np.maximum(seg.max_step, inside.max())
        seg.saturated += int(rows["saturated"].any(axis=1).sum()) if rows["saturated"].size else 0
        seg.rows += len(t)
        if self.limits is not None:
            q = rows["q"][:, self.limits.q_index]
            with np.errstate(invalid="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: no extreme
                lo, hi = np.nanmin(q, axis=0), np.nanmax(q, axis=0)
                vh = np.nanmax(np.abs(rows["v"]), axis=0)
            seg.q_lo = lo if seg.q_lo is None else np.fmin(seg.q_lo, lo)
            seg.q_hi = hi if seg.q_hi is None else np.fmax(seg.q_hi, hi)
            seg.v_hi = vh if seg.v_hi is None else np.fmax(seg.v_hi, vh)

    def _close(self, seg: _Running) -> None:
        stop = seg.first + seg.rows
        end = stop * self.dt
        limits = self.limits
        self.done.append(
            SegmentMetrics(
                mode=self.modes[seg.law].name,
                start=seg.start,
                end=end,
                forced=seg.law == self.forced,
                tolerance=self.tol,
                convergence_time=None if seg.converged_at is None else seg.converged_at - seg.start,
                error=ERROR_NAME[self.modes[seg.law]],
                final_error=seg.final,
                rms_error=float(np.sqrt(seg.squares / seg.count)) if seg.count else np.nan,
                switch_torque_step=seg.switch_step,
                max_torque_step=float(seg.max_step),
                saturated_fraction=seg.saturated / seg.rows if seg.rows else 0.0,
                position_excursion=None
                if limits is None
                else _beyond(seg.q_lo, seg.q_hi, limits.lower, limits.upper),
                velocity_excursion=None
                if limits is None
                else _beyond(None, seg.v_hi, np.zeros_like(limits.velocity), limits.velocity),
            )
        )

    def result(self) -> list[SegmentMetrics]:
        """The metrics of every segment fed so far (the last one closed at the last row)."""
        if self._open is not None:
            self._close(self._open)
            self._open = None
            self.done[-1].end = self._last_t + self.dt  # the run's last tick + dt
        return self.done


def _beyond(
    lo: np.ndarray | None, hi: np.ndarray | None, lower: np.ndarray, upper: np.ndarray
) -> list[float]:
    """Per joint, how far the extremes ``lo``, ``hi`` lie outside ``[lower, upper]``."""
    if hi is None:
        return [0.0] * len(lower)
    over = np.maximum(hi - upper, 0.0)
    under = np.zeros_like(over) if lo is None else np.maximum(lower - lo, 0.0)
    return [float(v) for v in np.nan_to_num(np.maximum(over, under))]


def segment_metrics(
    result: Result, tol: float = R_TOL, limits: Limits | None = None
) -> list[SegmentMetrics]:
    """Metrics of every segment of ``result`` (limit excursions if ``limits`` are given):
    :class:`SegmentAccumulator` fed the whole run at once.

    Raises:
        ValueError: ``result`` holds an envelope (``bin > 1``), not every tick.
    """
    if result.bin != 1:
        raise ValueError("metrics need every tick: feed a SegmentAccumulator from on_chunk")
    laws = {seg.law: seg.mode for seg in result.segments}
    modes = [laws.get(k, Mode.AIM) for k in range(max(laws, default=-1) + 1)]
    forced = next((seg.law for seg in result.segments if seg.forced), -1)
    acc = SegmentAccumulator(modes, forced, result.dt, tol, limits)
    acc.add(result.arrays())
    return acc.result()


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
