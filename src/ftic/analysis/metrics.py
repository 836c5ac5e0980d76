"""Numbers that say whether a run did what the paper claims.

Per executed segment (:class:`~ftic.sim.loop.Segment`): when the unified error ``r`` settled,
how large the mode's own error is at the end and on average, and how much the joint torque moved
across the switch that starts the segment versus inside it.

Each segment also names its errors one by one (``errors``, :data:`ERRORS`): AIM both the
admittance error ``e_a = q_r − q`` [rad] and the impedance error ``e_im`` [N·m], PIM ``e_p``
[rad], SSM ``v`` [rad/s], each with its own threshold, convergence time and ``k_floor`` (the
time the ideal sliding motion ``r ≡ 0`` needs, ``ln(‖e(0)‖∞/threshold)/k``: a bound set by the
surface gain ``k``, not by the law). ``actuator`` holds what the torque cost
(:data:`ACTUATOR`): ``ftic compare`` and a sweep read the same numbers.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ftic.analysis.stops import (
    StopFigures,
    joint_stopping_distance,
    path_length,
    peak_speed,
    phi_settling,
    phi_warnings,
    surge_warnings,
)
from ftic.analysis.stops import window_max as last_second
from ftic.analysis.units import ACTUATOR_UNITS as ACTUATOR
from ftic.analysis.units import (
    ERROR_UNITS,
    NAMED_ERROR_UNITS,
    STOP_UNITS,
    UNITS,
    known_unit,
    rounded_segment,
)
from ftic.control import Mode
from ftic.control.continuity import shorter
from ftic.files import write_atomic
from ftic.sim.result import Result

#: Default tolerance on ``‖r‖∞`` for the convergence time.
R_TOL = 1e-3

ERROR_NAME = {Mode.AIM: "e_im", Mode.PIM: "e_p", Mode.SSM: "v"}

#: The named errors of each mode (``SegmentMetrics.errors``): name → (unit, threshold, what).
ERRORS: dict[Mode, dict[str, tuple[str, float, str]]] = {
    Mode.AIM: {
        "e_a": ("rad or m", 1e-3, "admittance error q_r − q"),
        "e_im": ("N·m or N", 1e-2, "impedance error M_d ë + B_d ė + K_d e − σ τ_h"),
    },
    Mode.PIM: {"e_p": ("rad or m", 1e-3, "tracking error q̄_r − q")},
    Mode.SSM: {"v": ("rad/s or m/s", 1e-3, "joint velocity q̇")},
}
#: The errors whose decay, once ``r = ė + k e`` is zero, is ``e^{−kt}``: they get a ``k_floor``.
K_FLOORED = ("e_a", "e_p")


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
        max_error_last_second: the largest ``‖error‖∞`` over the segment's last second (what
            ``final_error``, one sample, can hide); NaN samples ignored.
        max_error: the largest ``‖error‖∞`` over the whole segment.
        stop: for an SSM segment (timed or forced), the figures robot-safety standards ask of a
            stop (:mod:`ftic.analysis.stops`): ``stopping_time`` [s] (as ``convergence_time``: in
            SSM
            ``r = q̇``), ``joint_distance`` [rad or m] per joint (``∫|q̇ᵢ|dt``) and its maximum
            ``max_joint_distance`` (the travel per joint after the command, and the largest),
            ``path_length`` [m] of the interaction frame, ``peak_speed`` and
            ``speed_at_command`` (``‖q̇‖∞`` [rad/s]) and ``surge_ratio``, the one over the other
            (above 1 is a warning); ``None`` for AIM and PIM.
        phi_settling_time: the time [s] ϕ (eq. (17)) needs to settle after the switch that
            starts the segment (``None`` for the first); longer than the segment is a warning.
        trigger: what started the segment (``start``, ``timeline``, ``force ≥ R``, ``engage``,
            ``release``, ``request``…: :attr:`ftic.control.Switch.trigger`), where the controller
            records it.
        errors: each named error of the mode (:data:`ERRORS`): its ``unit``, ``threshold``,
            ``convergence_time`` [s] (until ``‖error‖∞`` stays below the threshold),
            ``final``, ``rms``, ``max`` and, for ``e_a`` and ``e_p``, ``k_floor`` [s] (module
            docstring); ``e_a`` needs the logged ``q_ref``.
        actuator: the torque's cost over the segment (:data:`ACTUATOR`); the ``_static`` and
            ``_gravity`` figures need a gravity model (``None`` otherwise).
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
    max_error_last_second: float = float("nan")
    max_error: float = float("nan")
    stop: dict[str, Any] | None = None
    phi_settling_time: float | None = None
    trigger: str | None = None
    errors: dict[str, dict[str, Any]] | None = None
    actuator: dict[str, float | None] | None = None


@dataclass(frozen=True)
class Limits:
    """Joint limits to judge a run against, in velocity coordinates ``(nv,)``.

    Attributes:
        lower, upper: position limits (±inf where none, e.g. continuous joints).
        velocity: velocity limits (inf where none).
        q_index: column of each joint's position in the log's ``q``.
        names: the joints' names, for the warnings on excursions (``joint 3`` where none).
        types: the joints' kinds (``"revolute"``, ``"prismatic"``, ``"continuous"``), for the
            units of the warnings (``rad or m`` where not given).
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    q_index: np.ndarray
    names: tuple[str, ...] = ()
    types: tuple[str, ...] = ()


def convergence_time(t: np.ndarray, err: np.ndarray, tol: float) -> float | None:
    """Time from ``t[0]`` after which ``err`` (one value per tick) stays below ``tol``."""
    above = np.flatnonzero(~(err < tol))
    if len(above) == 0:
        return 0.0
    last = above[-1]
    if last == len(err) - 1:
        return None
    return float(t[last + 1] - t[0])


class _Named:
    """The running reductions of one named error of a segment (:data:`ERRORS`)."""

    def __init__(self, unit: str, threshold: float, k: float | None) -> None:
        self.unit, self.threshold, self.k = unit, threshold, k
        self.converged_at: float | None = None
        self.seen = False
        self.pending = False
        self.first = self.final = self.max = float("nan")
        self.squares, self.count = 0.0, 0

    def feed(self, t: np.ndarray, err: np.ndarray) -> None:
        size = np.abs(err).max(axis=1)
        if not self.seen:
            self.seen, self.first, self.converged_at = True, float(size[0]), float(t[0])
        elif self.pending:
            self.converged_at = float(t[0])
        above = np.flatnonzero(~(size < self.threshold))
        if len(above):
            self.pending = bool(above[-1] == len(t) - 1)
            self.converged_at = None if self.pending else float(t[above[-1] + 1])
        else:
            self.pending = False
        self.final = float(size[-1])
        self.max = float(np.fmax(self.max, np.nanmax(size, initial=-np.inf)))
        self.squares += float(np.nansum(err**2))
        self.count += int(np.isfinite(err).sum())

    def figures(self, start: float) -> dict[str, Any]:
        floor = None
        if self.k is not None and self.k > 0 and self.first > self.threshold:
            floor = float(np.log(self.first / self.threshold) / self.k)
        elif self.k is not None:
            floor = 0.0
        out: dict[str, Any] = {
            "unit": self.unit,
            "threshold": self.threshold,
            "convergence_time": None if self.converged_at is None else self.converged_at - start,
            "final": self.final,
            "rms": float(np.sqrt(self.squares / self.count)) if self.count else float("nan"),
            "max": self.max,
        }
        if self.k is not None:
            out["k_floor"] = floor
        return out


class _Costs:
    """The running actuator costs of one segment (:data:`ACTUATOR`)."""

    def __init__(self) -> None:
        self.peak = self.peak_static = 0.0
        self.effort = self.effort_static = 0.0
        self.variation = self.rate = 0.0
        self.static = True

    def feed(
        self, tau: np.ndarray, diffs: np.ndarray, dt: float, gravity: np.ndarray | None
    ) -> None:
        self.peak = max(self.peak, float(np.abs(tau).max(initial=0.0)))
        self.effort += float((tau**2).sum() * dt)
        self.variation += float(np.abs(diffs).sum())
        self.rate += float((diffs**2).sum() / dt)
        if gravity is None:
            self.static = False
            return
        above = tau - gravity
        self.peak_static = max(self.peak_static, float(np.abs(above).max(initial=0.0)))
        self.effort_static += float((above**2).sum() * dt)

    def figures(self, duration: float) -> dict[str, float | None]:
        return {
            "peak_torque": self.peak,
            "peak_torque_above_static": self.peak_static if self.static else None,
            "effort": self.effort,
            "effort_above_gravity": self.effort_static if self.static else None,
            "torque_variation": self.variation,
            "chattering": self.variation / duration if duration > 0 else 0.0,
            "torque_rate_energy": self.rate,
        }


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
        self.tail_t = np.zeros(0)  # the last second: times and ‖error‖∞
        self.tail_e = np.zeros(0)
        self.max_error = float("nan")
        self.distance: np.ndarray | None = None  # SSM: ∫|q̇ᵢ|dt so far
        self.path: float | None = None
        self.last_position: np.ndarray | None = None
        self.peak = 0.0
        self.speed_at_command = float("nan")
        self.phi0: np.ndarray | None = None  # ϕ at the switch that starts it
        self.named: dict[str, _Named] = {}
        self.costs = _Costs()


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
        positions: the interaction frame's world positions ``(N, 3)`` at configurations
            ``(N, nq)`` (:meth:`ftic.robot.statics.Statics.frame_positions`), for the stops' path
            length; ``None``: no path length.
        phi: ``(phi_of, k1, k2, settle)``: ϕ [rad/s²] from a configuration and the logged ``M0ϕ``
            (:meth:`ftic.robot.statics.NominalInverse.acceleration_units`), the gains of (17) and
            ``controller.phi.settle``, for each switch's settling time; ``None``: not reported.

    Attributes:
        stop_settle: ``controller.ssm.settle``, the bound on ϕ's transition into a stop.
        ramp: the controller carries the force's jump at a switch on a ramp
            (``controller.phi.force_ramp``): the logged ``M0ϕ`` then holds it too at the switch
            tick, and ϕ's settling time is that of the rest (``phi − Δτ_h``).
        ks: per law index, the smallest surface gain ``k`` of a tracking law (for ``k_floor``),
            or ``None``.
        angles: ``(q_ref, q) ↦ e_a`` (angle coordinates, wrapped); ``None``: ``q_ref − q``.
        gravity: the true model's ``g(q)`` for configurations ``(N, nq)`` → ``(N, nv)``, for
            the actuator figures above gravity; ``None``: not reported.

    Attributes:
        warnings: one message per switch whose ϕ settles after its segment has ended, and per
            stop that sped the arm up (:func:`~ftic.analysis.stops.surge_warnings`).
    """

    def __init__(
        self,
        modes: list[Mode],
        forced: int,
        dt: float,
        tol: float = R_TOL,
        limits: Limits | None = None,
        positions: Callable[[np.ndarray], np.ndarray] | None = None,
        phi: tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], float, float, float | None]
        | None = None,
        stop_settle: float | None = None,
        ramp: bool = False,
        ks: list[float | None] | None = None,
        angles: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        gravity: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        self.modes, self.forced, self.dt, self.tol, self.limits = modes, forced, dt, tol, limits
        self.ks = ks if ks is not None else [None] * len(modes)
        self.angles, self.gravity = angles, gravity
        self.stop_settle, self.ramp = stop_settle, ramp
        self._last_tau_h: np.ndarray | None = None
        self.positions, self.phi = positions, phi
        self.warnings: list[str] = []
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
        diffs = np.zeros_like(tau)  # τ_k − τ_{k−1} per joint (the first: from the last block)
        diffs[1:] = np.diff(tau, axis=0)
        if self._last_tau is not None:
            diffs[0] = tau[0] - self._last_tau
        cuts = np.flatnonzero(np.diff(law)) + 1
        for a, b in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [n]]), strict=True):
            k = int(law[a])
            seg = self._open
            inside_diffs = diffs[a:b]
            if seg is None or seg.law != k:
                inside_diffs = diffs[a + 1 : b]  # the switch's own step is not inside
                if seg is not None:
                    self._close(seg)
                step = (joined if a == 0 else float(steps[a - 1])) if self._ticks + a else None
                seg = self._open = _Running(k, self._ticks + int(a), float(rows["t"][a]), step)
                if step is not None and self.phi is not None:
                    phi = rows["phi"][a]
                    if self.ramp:  # the force's jump is on the ramp, not in ϕ
                        before = rows["tau_h"][a - 1] if a else self._last_tau_h
                        phi = phi if before is None else phi - (rows["tau_h"][a] - before)
                    seg.phi0 = self.phi[0](rows["q"][a], phi)
            elif a == 0 and joined is not None:  # the segment goes on from the last block
                seg.max_step = np.maximum(seg.max_step, joined)
            block = {name: x[a:b] for name, x in rows.items()}
            self._feed(seg, block, steps[a : b - 1])
            self._feed_named(seg, block, inside_diffs)
        self._ticks += n
        self._last_tau = tau[-1].copy()
        if self.ramp:
            self._last_tau_h = rows["tau_h"][-1].copy()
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
        size = np.abs(err).max(axis=1) if err.ndim == 2 else np.abs(err)
        keep = round(1.0 / self.dt) + 1  # the ticks of the last second, and one more
        seg.tail_t = np.concatenate([seg.tail_t, t])[-keep:]
        seg.tail_e = np.concatenate([seg.tail_e, size])[-keep:]
        seg.max_error = float(np.fmax(seg.max_error, np.nanmax(size, initial=-np.inf)))
        if self.modes[seg.law] is Mode.SSM:
            v = rows["v"]
            d = joint_stopping_distance(v, self.dt)
            seg.distance = d if seg.distance is None else seg.distance + d
            seg.peak = max(seg.peak, peak_speed(v))
            if seg.rows == 0:
                seg.speed_at_command = float(np.abs(v[0]).max())
            if self.positions is not None:
                p = self.positions(rows["q"])
                if seg.last_position is not None:
                    p = np.concatenate([seg.last_position[None], p])
                seg.path = (seg.path or 0.0) + path_length(p)
                seg.last_position = p[-1]
        if self.limits is not None:
            q = rows["q"][:, self.limits.q_index]
            with np.errstate(invalid="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: no extreme
                lo, hi = np.nanmin(q, axis=0), np.nanmax(q, axis=0)
                vh = np.nanmax(np.abs(rows["v"]), axis=0)
            seg.q_lo = lo if seg.q_lo is None else np.fmin(seg.q_lo, lo)
            seg.q_hi = hi if seg.q_hi is None else np.fmax(seg.q_hi, hi)
            seg.v_hi = vh if seg.v_hi is None else np.fmax(seg.v_hi, vh)
        seg.rows += len(t)

    def _feed_named(self, seg: _Running, rows: dict[str, np.ndarray], diffs: np.ndarray) -> None:
        """The named errors (:data:`ERRORS`) and the actuator costs of one block of a segment."""
        mode = self.modes[seg.law]
        t = rows["t"]
        for name, (unit, threshold, _) in ERRORS[mode].items():
            if name == "e_a":
                q = rows["q"]
                if "q_ref" not in rows or (self.angles is None and q.shape != rows["q_ref"].shape):
                    continue  # no reference, or continuous joints without their angle map
                err = rows["q_ref"] - q if self.angles is None else self.angles(rows["q_ref"], q)
            else:
                err = rows[name]
            if name not in seg.named:
                k = self.ks[seg.law] if name in K_FLOORED else None
                seg.named[name] = _Named(unit, threshold, k)
            seg.named[name].feed(t, err)
        gravity = None if self.gravity is None else self.gravity(rows["q"])
        seg.costs.feed(rows["tau"], diffs, self.dt, gravity)

    def _close(self, seg: _Running, end: float | None = None) -> None:
        stop = seg.first + seg.rows
        end = stop * self.dt if end is None else end
        limits = self.limits
        conv = None if seg.converged_at is None else seg.converged_at - seg.start
        figures = None
        if seg.distance is not None:
            figures = StopFigures(
                start=seg.start,
                forced=seg.law == self.forced,
                stopping_time=conv,
                joint_distance=[float(x) for x in seg.distance],
                max_joint_distance=float(seg.distance.max()) if seg.distance.size else 0.0,
                path_length=seg.path,
                peak_speed=seg.peak,
                speed_at_command=seg.speed_at_command,
            ).to_dict()
            self.warnings += surge_warnings(figures, limits.types if limits is not None else None)
        beyond_q = beyond_v = None
        if limits is not None:
            beyond_q = _beyond(seg.q_lo, seg.q_hi, limits.lower, limits.upper)
            beyond_v = _beyond(None, seg.v_hi, np.zeros_like(limits.velocity), limits.velocity)
            what = f"{self.modes[seg.law].name} at {seg.start:g}–{end:g} s"
            self.warnings += excursion_warnings(what, beyond_q, beyond_v, limits)
        settling = None
        if seg.phi0 is not None and self.phi is not None:
            _, k1, k2, settle = self.phi
            if self.modes[seg.law] is Mode.SSM:
                settle = shorter(settle, self.stop_settle)
            settling = phi_settling(seg.phi0, k1, k2, settle)
            self.warnings += phi_warnings([(seg.start, seg.phi0, end)], k1, k2, settle)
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
                position_excursion=beyond_q,
                velocity_excursion=beyond_v,
                max_error_last_second=last_second(seg.tail_t, seg.tail_e, end)["last_window"],
                max_error=seg.max_error,
                stop=figures,
                phi_settling_time=settling,
                errors={name: x.figures(seg.start) for name, x in seg.named.items()},
                actuator=seg.costs.figures(seg.rows * self.dt),
            )
        )

    def result(self) -> list[SegmentMetrics]:
        """The metrics of every segment fed so far (the last one closed at the last row)."""
        if self._open is not None:
            self._close(self._open, self._last_t + self.dt)  # the run's last tick + dt
            self._open = None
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


def excursion_warnings(
    what: str, position: list[float], velocity: list[float], limits: Limits
) -> list[str]:
    """One message per joint of a segment (``what``) that went past its position or velocity
    limit, naming the limit and how far past it."""
    out = []
    for j, (dq, dv) in enumerate(zip(position, velocity, strict=True)):
        name = repr(limits.names[j]) if j < len(limits.names) else f"{j}"
        kind = limits.types[j : j + 1] or None  # this joint's kind decides its unit
        unit, speed = known_unit("rad or m", kind), known_unit("rad/s or m/s", kind)
        unit, speed = (f"({u})" if " or " in u else u for u in (unit, speed))
        past = []
        if dq > 0.0:
            lo, hi = limits.lower[j], limits.upper[j]
            past.append(f"{dq:.3g} {unit} past its position limits [{lo:.4g}, {hi:.4g}]")
        if dv > 0.0:
            past.append(f"{dv:.3g} {speed} past its velocity limit {limits.velocity[j]:.4g}")
        if past:
            out.append(f"{what}: joint {name} went {' and '.join(past)}")
    return out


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


def save_metrics(
    metrics: list[SegmentMetrics], path: Path, dt: float | None = None, **extra: object
) -> None:
    """Write ``metrics.json`` atomically: ``extra`` entries, the units of every field, and the
    segments, with their numbers rounded to what they mean when the control period ``dt`` is
    given (times to the tick; :func:`ftic.analysis.units.rounded`)."""

    rows = [asdict(m) for m in metrics]
    if dt is not None:
        rows = [rounded_segment(row, dt) for row in rows]
        extra = {"dt": dt, **extra}
    units = {"fields": UNITS, "stop": STOP_UNITS, "errors": NAMED_ERROR_UNITS, "actuator": ACTUATOR}
    doc = {**extra, "units": units, "segments": rows}
    write_atomic(path, (json.dumps(doc, indent=2, ensure_ascii=False) + "\n").encode())


def summary_table(metrics: list[SegmentMetrics], joint_types: Sequence[str] | None = None) -> str:
    """A one-screen text table of the metrics, and a line per stop with its stop figures.

    The error column names each error's unit (``e_p [rad]``): ``rad`` or ``m`` as the
    ``joint_types`` (``"revolute"``, ``"prismatic"``, ``"continuous"`` per joint) decide it,
    ``rad or m`` when they are mixed or not given."""
    units = {name: known_unit(unit, joint_types) for name, unit in ERROR_UNITS.items()}
    width = max([5] + [len(f"{m.error} [{units.get(m.error, '')}]") for m in metrics])
    head = (
        f"{'mode':<5} {'start':>6} {'end':>6} {'t_conv':>8} {'error':>{width}} {'final':>10} "
        f"{'max 1 s':>10} {'max':>10} {'rms':>10} {'switch Δτ':>10} {'max Δτ':>10}"
    )
    lines = [head, "-" * len(head)]
    stops = []
    for m in metrics:
        conv = "never" if m.convergence_time is None else f"{m.convergence_time:.3f}"
        switch = "-" if m.switch_torque_step is None else f"{m.switch_torque_step:.3g}"
        mode = m.mode + ("*" if m.forced else "")
        error = f"{m.error} [{units[m.error]}]" if m.error in units else m.error
        lines.append(
            f"{mode:<5} {m.start:>6.2f} {m.end:>6.2f} {conv:>8} {error:>{width}} "
            f"{m.final_error:>10.3e} {m.max_error_last_second:>10.3e} {m.max_error:>10.3e} "
            f"{m.rms_error:>10.3e} {switch:>10} {m.max_torque_step:>10.3g}"
        )
        if m.stop is not None:
            st = m.stop
            took = (
                "never stopped"
                if st["stopping_time"] is None
                else (f"stopped after {st['stopping_time']:.3f} s")
            )
            path = "" if st["path_length"] is None else f", tool path {st['path_length']:.3g} m"
            ratio = st.get("surge_ratio")
            surge = "" if ratio is None else f", {ratio:.3g}×"
            stops.append(
                f"stop at {m.start:.2f} s: {took}, peak ‖q̇‖∞ {st['peak_speed']:.3g} "
                f"{_distance(joint_types, 'rad/s or m/s')} (from {st['speed_at_command']:.3g}"
                f"{surge}), joint path up to {st['max_joint_distance']:.3g} "
                f"{_distance(joint_types)}{path}"
            )
    tol = metrics[0].tolerance if metrics else R_TOL
    lines.append(
        f"t_conv: time [s] after which ‖r‖∞ stays below {tol:g}; max 1 s: over the segment's "
        "last second; Δτ in N·m per tick"
        + ("; * stop forced by ‖f_h‖ ≥ R" if any(m.forced for m in metrics) else "")
    )
    return "\n".join(lines + named_error_lines(metrics, joint_types) + stops)


def _distance(joint_types: Sequence[str] | None, unit: str = "rad or m") -> str:
    """A joint path's unit (or that of ``unit``) in the stop line: ``rad``, ``m``, or
    ``(rad or m)`` for mixed or unknown joints."""
    unit = known_unit(unit, joint_types)
    return f"({unit})" if " or " in unit else unit


def named_error_lines(
    metrics: list[SegmentMetrics], joint_types: Sequence[str] | None = None
) -> list[str]:
    """The summary's lines of each segment's named errors and actuator cost (one per error),
    indented: the main table's rows are the only lines that start with a mode's name. The
    units are the joints' where ``joint_types`` decide them (:func:`summary_table`)."""
    head = (
        f"  {'mode':<5} {'start':>6} {'error':<5} {'unit':<12} {'threshold':>9} {'t_conv':>8} "
        f"{'k_floor':>7} {'final':>10} {'rms':>10} {'max':>10}"
    )
    lines = ["", head, "  " + "-" * (len(head) - 2)]
    for m in metrics:
        for name, e in (m.errors or {}).items():
            conv = "never" if e["convergence_time"] is None else f"{e['convergence_time']:.3f}"
            floor = e.get("k_floor")
            floor_text = "-" if floor is None else f"{floor:.3f}"
            lines.append(
                f"  {m.mode:<5} {m.start:>6.2f} {name:<5} "
                f"{known_unit(e['unit'], joint_types):<12} {e['threshold']:>9.0e} "
                f"{conv:>8} {floor_text:>7} {e['final']:>10.3e} {e['rms']:>10.3e} "
                f"{e['max']:>10.3e}"
            )
    lines.append(
        "  e_a = q_r − q (AIM admittance error), e_im the impedance error, e_p = q̄_r − q, v = q̇; "
        "t_conv: s until ‖error‖∞ stays below its threshold; k_floor: ln(‖e(0)‖∞/threshold)/k, "
        "the t_conv of r ≡ 0: set by k, not by the law"
    )
    costs = [m for m in metrics if m.actuator]
    if costs:
        lines.append("")
        for m in costs:
            a = m.actuator or {}
            above = a.get("peak_torque_above_static")
            above_text = "-" if above is None else f"{above:.3g}"
            lines.append(
                f"  {m.mode:<5} {m.start:>6.2f} actuator: peak |τ| {a['peak_torque']:.3g} N·m, "
                f"peak |τ − g(q)| {above_text} N·m, torque variation "
                f"{a['torque_variation']:.3g} N·m, ∫‖τ̇‖²dt {a['torque_rate_energy']:.3g} "
                f"N²·m²/s"
            )
    return lines
