"""Stop figures and window maxima of a run, as pure functions of logged arrays.

What robot-safety practice asks of a stop (ISO 10218-1's stopping time and distance) and what a
last-sample summary hides: every function takes plain arrays of one segment (time-major, one
row per control tick of period ``dt``, the torque/velocity held over the tick) and returns
numbers; nothing here runs a model. The Cartesian path needs the interaction frame's positions,
from :meth:`ftic.robot.statics.Statics.frame_positions`.

* :func:`stopping_time`: from the stop command until ``‖q̇‖∞`` stays below ``tol``;
* :func:`joint_stopping_distance`: ``∫|q̇ᵢ| dt`` per joint (a path length, not a displacement:
  a joint that swings out and back travels twice);
* :func:`path_length`: ``Σ‖p_{k+1} − p_k‖`` of the interaction frame;
* :func:`peak_speed`: ``max ‖q̇‖∞`` after the stop command, and :func:`surge_ratio`, its ratio
  to ``‖q̇‖∞`` at the command (above 1: the stop first sped the arm up; :func:`surge_warnings`);
* :func:`window_max`: the maximum of an error over a segment's last second and over all of it;
* :func:`phi_warnings`: the switches where ϕ (eq. (17)) settles after the segment has ended.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from ftic.analysis.units import known_unit
from ftic.control.continuity import settling_time, transition_gain

#: ``‖q̇‖∞`` [rad/s] below which the arm counts as stopped.
STOP_TOLERANCE = 1e-3


def _inf_norm(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return np.abs(x).max(axis=1) if x.ndim == 2 else np.abs(x)


def stopping_time(t: np.ndarray, v: np.ndarray, tol: float = STOP_TOLERANCE) -> float | None:
    """Time [s] from ``t[0]`` (the stop command) until ``‖q̇‖∞ < tol`` for good.

    Args:
        t: tick times of the stop segment, ``(N,)``.
        v: joint velocities at those ticks, ``(N, n)``.

    Returns:
        ``t[k] − t[0]`` for the first tick ``k`` from which every later sample is below
        ``tol`` (0 if all are); ``None`` if the last sample is not below it (never stopped).
    """
    speed = _inf_norm(v)
    if len(speed) == 0 or not speed[-1] < tol:
        return None
    above = np.flatnonzero(~(speed < tol))
    return 0.0 if len(above) == 0 else float(t[above[-1] + 1] - t[0])


def joint_stopping_distance(v: np.ndarray, dt: float) -> np.ndarray:
    """Per joint, the path length ``∫|q̇ᵢ| dt`` [rad or m] over the segment, ``(n,)``
    (rectangle rule on the ticks: ``Σ_k |q̇ᵢ(t_k)|·dt``)."""
    return np.abs(np.asarray(v, dtype=float)).sum(axis=0) * float(dt)


def path_length(positions: np.ndarray) -> float:
    """Length [m] of a polyline of positions ``(N, 3)``: ``Σ‖p_{k+1} − p_k‖``."""
    p = np.asarray(positions, dtype=float)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def peak_speed(v: np.ndarray) -> float:
    """``max_k ‖q̇(t_k)‖∞`` [rad/s] over the segment (0 for an empty one)."""
    speed = _inf_norm(v)
    return float(speed.max()) if len(speed) else 0.0


def surge_ratio(peak: float, at_command: float) -> float | None:
    """``peak / at_command``: how much a stop sped the arm up (1: not at all); ``None`` for a
    stop commanded at rest."""
    return float(peak / at_command) if at_command > 0.0 else None


#: [rad/s or m/s] How far a stop's peak ‖q̇‖∞ may exceed the speed at its command before
#: :func:`surge_warnings` calls it a surge: the arm's speed still changes over the tick the
#: command lands in (on Panda's stop, 2e-4 rad/s over 0.29).
SURGE_NOISE = 1e-3


def surge_warnings(figures: dict, joint_types: Sequence[str] | None = None) -> list[str]:
    """A warning if a stop's :class:`StopFigures` (as a dict) peak after the command exceeds
    the speed at the command by more than :data:`SURGE_NOISE`: the stop first sped the arm
    up. Its units are the joints' (``rad``, ``m``; ``(rad or m)`` for mixed or unknown
    ``joint_types``, :func:`~ftic.analysis.units.known_unit`)."""
    peak, v0 = figures["peak_speed"], figures["speed_at_command"]
    if not peak > v0 + SURGE_NOISE:
        return []
    ratio = figures.get("surge_ratio")
    times = "" if ratio is None else f" ({ratio:.3g}×)"
    speed, unit = (known_unit(u, joint_types) for u in ("rad/s or m/s", "rad or m"))
    speed, unit = (f"({u})" if " or " in u else u for u in (speed, unit))
    return [
        f"the stop at t = {figures['start']:g} s sped the arm up: peak ‖q̇‖∞ {peak:.3g} {speed} "
        f"after the command, from {v0:.3g} at it{times}; a joint travelled up to "
        f"{figures['max_joint_distance']:.3g} {unit}"
    ]


def window_max(t: np.ndarray, err: np.ndarray, end: float, window: float = 1.0) -> dict:
    """The maximum of ``‖err‖∞`` over the segment's last ``window`` seconds
    (``t ≥ end − window``) and over all of it (NaN samples ignored).

    Args:
        t: tick times of the segment, ``(N,)``; ``end``: the segment's end time [s].
        err: the error at those ticks, ``(N, n)`` or ``(N,)``.

    Returns:
        ``{"last_window": …, "segment": …, "window": window}`` (NaN where there is no sample).
    """
    size = _inf_norm(err)
    t = np.asarray(t, dtype=float)
    last = size[t >= end - window - 1e-12]

    def _max(x: np.ndarray) -> float:
        x = x[~np.isnan(x)]
        return float(x.max()) if len(x) else float("nan")

    return {"last_window": _max(last), "segment": _max(size), "window": float(window)}


@dataclass
class StopFigures:
    """The stop figures of one SSM segment (:func:`stop_figures`)."""

    start: float
    forced: bool
    stopping_time: float | None
    joint_distance: list[float]
    max_joint_distance: float
    path_length: float | None
    peak_speed: float
    speed_at_command: float
    #: ``peak_speed / speed_at_command`` (:func:`surge_ratio`)
    surge_ratio: float | None = None

    def __post_init__(self) -> None:
        self.surge_ratio = surge_ratio(self.peak_speed, self.speed_at_command)

    def to_dict(self) -> dict:
        return asdict(self)


def stop_figures(
    t: np.ndarray,
    v: np.ndarray,
    dt: float,
    *,
    forced: bool = False,
    positions: np.ndarray | None = None,
    tol: float = STOP_TOLERANCE,
) -> StopFigures:
    """All stop figures of one stop segment from its ticks ``t``, velocities ``v`` and (if
    given) the interaction frame's positions ``(N, 3)``."""
    dist = joint_stopping_distance(v, dt)
    speed = _inf_norm(v)
    return StopFigures(
        start=float(t[0]) if len(t) else float("nan"),
        forced=bool(forced),
        stopping_time=stopping_time(t, v, tol),
        joint_distance=[float(x) for x in dist],
        max_joint_distance=float(dist.max()) if dist.size else 0.0,
        path_length=None if positions is None else path_length(positions),
        peak_speed=peak_speed(v),
        speed_at_command=float(speed[0]) if len(speed) else 0.0,
    )


def phi_settling(phi0: np.ndarray, k1: float, k2: float, settle: float | None = None) -> float:
    """Time [s] for every component of ϕ to reach zero from ``phi0`` (eq. (17)):
    ``max_i ln(1 + k1|ϕ0,i|/k2)/k1`` (0 for ϕ0 = 0), with the transition's ``k1``
    (:func:`~ftic.control.continuity.transition_gain`, ``settle`` as ``controller.phi.settle``)."""
    times = settling_time(phi0, transition_gain(phi0, k1, k2, settle), k2)
    return float(np.max(times)) if times.size else 0.0


def phi_warnings(
    switches: Sequence[tuple[float, np.ndarray, float]],
    k1: float,
    k2: float,
    settle: float | None = None,
) -> list[str]:
    """Warnings for the switches where ϕ is still non-zero when the segment it starts ends.

    Args:
        switches: per switch ``(t_k, ϕ(t_k), end)``: its time, ϕ's value there (acceleration
            units, ``M0⁻¹`` of the logged ``M0ϕ``) and the end of the segment it starts.
        k1, k2: the gains of eq. (17); settle: ``controller.phi.settle`` (:func:`phi_settling`).

    Returns:
        One message per offending switch (empty if ϕ settles in time everywhere).
    """
    out = []
    for t_k, phi0, end in switches:
        needs = phi_settling(phi0, k1, k2, settle)
        left = end - t_k
        if needs > left:
            gain = transition_gain(phi0, k1, k2, settle)
            out.append(
                f"ϕ of the switch at t = {t_k:g} s needs {needs:.3g} s to settle "
                f"(k1 = {gain:g}, k2 = {k2:g}), longer than the {left:.3g} s left in its segment: "
                "the next mode runs with ϕ still acting"
            )
    return out
