"""The units of the metrics, and numbers rounded to what they mean.

- :data:`UNITS`: the unit of every :class:`~ftic.analysis.metrics.SegmentMetrics` field;
  :data:`ERROR_UNITS` the unit of ``final_error``/``rms_error`` for each kind of ``error``
  (:func:`segment_units` gives a segment's units with that filled in).
- :data:`STOP_UNITS`: the units of a segment's ``stop`` figures.
- :func:`rounded`: times to the tick, everything else to 4 significant digits
  (``2.088000000000001`` → ``2.088``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = [
    "ACTUATOR_UNITS",
    "ERROR_UNITS",
    "NAMED_ERROR_UNITS",
    "SIGNIFICANT_DIGITS",
    "STOP_UNITS",
    "TIME_FIELDS",
    "UNITS",
    "known_unit",
    "rounded",
    "rounded_segment",
    "segment_units",
]

#: The unit of each kind of segment error (``SegmentMetrics.error``): per joint, the first for a
#: revolute joint, the second for a prismatic one.
ERROR_UNITS: dict[str, str] = {
    "e_im": "N·m or N",  # the impedance error (AIM): a generalised force
    "e_p": "rad or m",  # the position error (PIM)
    "v": "rad/s or m/s",  # the joint velocity (SSM)
}


def known_unit(unit: str, joint_types: Sequence[str] | None) -> str:
    """``unit`` where the joints' kinds decide it: ``"rad or m"`` is ``"rad"`` when no joint is
    prismatic (revolute, continuous), ``"m"`` when all are; unchanged for mixed or unknown
    joints (``None``), and for a unit that does not depend on them."""
    first, sep, second = unit.partition(" or ")
    if not sep or not joint_types:
        return unit
    prismatic = [kind == "prismatic" for kind in joint_types]
    if not any(prismatic):
        return first
    return second if all(prismatic) else unit


#: The unit of every :class:`~ftic.analysis.metrics.SegmentMetrics` field ("" for a plain number or
#: a
#: label; ``final_error``/``rms_error``: that of the segment's ``error``, see
#: :data:`ERROR_UNITS` and :func:`segment_units`).
UNITS: dict[str, str] = {
    "mode": "",
    "start": "s",
    "end": "s",
    "forced": "",
    "tolerance": "as ‖r‖∞ (the sliding variable of the segment's mode)",
    "convergence_time": "s",
    "error": "",
    "final_error": "unit of error: " + "; ".join(f"{k}: {u}" for k, u in ERROR_UNITS.items()),
    "rms_error": "unit of error: " + "; ".join(f"{k}: {u}" for k, u in ERROR_UNITS.items()),
    "switch_torque_step": "N·m or N (per tick)",
    "max_torque_step": "N·m or N (per tick)",
    "saturated_fraction": "1 (fraction of the segment's ticks)",
    "position_excursion": "rad or m (per joint)",
    "velocity_excursion": "rad/s or m/s (per joint)",
    "max_error_last_second": "unit of error: "
    + "; ".join(f"{k}: {u}" for k, u in ERROR_UNITS.items()),
    "max_error": "unit of error: " + "; ".join(f"{k}: {u}" for k, u in ERROR_UNITS.items()),
    "stop": "the stop figures, with their units under units.stop",
    "phi_settling_time": "s",
    "trigger": "",
    "errors": "per named error (e_a, e_im, e_p, v): its own unit, under its key 'unit'",
    "actuator": "the actuator costs, with their units under units.actuator",
}

#: The units of the fields of a segment's ``stop`` mapping (:mod:`ftic.analysis.stops`).
STOP_UNITS: dict[str, str] = {
    "stopping_time": "s",
    "joint_distance": "rad or m (per joint)",
    "max_joint_distance": "rad or m",
    "path_length": "m",
    "peak_speed": "rad/s or m/s",
    "speed_at_command": "rad/s or m/s",
    "surge_ratio": "1 (peak_speed / speed_at_command)",
}

#: The actuator-cost figures of a segment (``SegmentMetrics.actuator``) and their units.
ACTUATOR_UNITS: dict[str, str] = {
    "peak_torque": "N·m or N (max over ticks and joints of |τ|)",
    "peak_torque_above_static": "N·m or N (max of |τ − τ_static|, τ_static = g(q) holds the pose)",
    "effort": "N²·m²·s (∫‖τ‖² dt)",
    "effort_above_gravity": "N²·m²·s (∫‖τ − g(q)‖² dt)",
    "torque_variation": "N·m or N (Σ_k Σ_i |τ_i(t_k) − τ_i(t_k−1)| inside the segment)",
    "chattering": "N·m/s or N/s (torque_variation / duration)",
    "torque_rate_energy": "N²·m²/s (∫‖τ̇‖² dt, τ̇ by finite differences)",
}

#: The units of the fields of each named error (``SegmentMetrics.errors``; ``final``, ``rms``,
#: ``max`` and ``threshold`` are in the error's own ``unit``).
NAMED_ERROR_UNITS: dict[str, str] = {
    "unit": "",
    "threshold": "the error's unit",
    "convergence_time": "s",
    "final": "the error's unit (‖error‖∞ at the last tick)",
    "rms": "the error's unit (over all components and ticks)",
    "max": "the error's unit (largest ‖error‖∞)",
    "k_floor": "s",
}

#: Fields that are times, rounded to the tick by :func:`rounded`.
TIME_FIELDS = frozenset(
    {"start", "end", "convergence_time", "phi_settling_time", "stopping_time", "k_floor"}
)
#: Significant digits :func:`rounded` keeps of every other number.
SIGNIFICANT_DIGITS = 4


def segment_units(error: str) -> dict[str, str]:
    """:data:`UNITS` for a segment whose ``error`` is ``error`` (``e_im``, ``e_p`` or ``v``)."""
    units = dict(UNITS)
    if error in ERROR_UNITS:
        for field in ("final_error", "rms_error", "max_error_last_second", "max_error"):
            units[field] = ERROR_UNITS[error]
    return units


def _tick_decimals(dt: float) -> int:
    """The fewest decimals that write ``dt`` exactly enough (``0.001`` → 3; at most 12)."""
    for d in range(13):
        if math.isclose(round(dt, d), dt, rel_tol=1e-9, abs_tol=0.0):
            return d
    return 12


def rounded(value: Any, field: str, dt: float) -> Any:
    """``value`` of the :class:`~ftic.analysis.metrics.SegmentMetrics` field ``field``, rounded to
    what
    it means: a time (:data:`TIME_FIELDS`) to the nearest tick of ``dt`` seconds, written with
    the decimals of ``dt``; any other number to :data:`SIGNIFICANT_DIGITS` significant digits.

    ``None``, booleans, strings and non-finite numbers are returned as they are; a list is
    rounded element by element.

    Raises:
        ValueError: ``dt`` is not a finite number > 0.
    """
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
    if isinstance(value, list | tuple):
        return [rounded(v, field, dt) for v in value]
    if isinstance(value, Mapping):  # a stop's figures: each by its own name
        return {k: rounded(v, str(k), dt) for k, v in value.items()}
    if value is None or isinstance(value, bool | str) or not isinstance(value, int | float):
        return value
    x = float(value)
    if not math.isfinite(x):
        return x
    if field in TIME_FIELDS:
        return round(round(x / dt) * dt, _tick_decimals(dt))
    return float(f"{x:.{SIGNIFICANT_DIGITS}g}")


def rounded_segment(segment: Mapping[str, Any], dt: float) -> dict[str, Any]:
    """Every field of one segment (``dataclasses.asdict`` of a SegmentMetrics) rounded."""
    return {k: rounded(v, k, dt) for k, v in segment.items()}
