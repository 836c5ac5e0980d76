"""The segments that actually happened, why, and how each switch's ϕ carried the torque.

:func:`switch_report` joins the segments :func:`ftic.sim.loop.find_segments` builds from the
logged law index with the controller's own record of its switches
(:attr:`ftic.control.MultiModalController.switches`): for every segment its mode, start and end,
what triggered it (``start``, ``timeline``, ``engage``, ``release``, ``force ≥ R``,
``released``, ``timed release``, ``request``), the torque step across the switch that starts it,
the largest step inside it, and its ϕ transition (``‖M0 ϕ‖∞`` at the switch, the exact settling
time of eq. (17), and whether the next switch came before ϕ had settled).

It is plain data (JSON-ready); :func:`save_switch_report` writes it. The lead wires it into the
run's outputs (``metrics.json``); until then, call it on an :class:`~ftic.sim.builder.Experiment`'s
run.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ftic.analysis.metrics import segment_metrics
from ftic.files import write_atomic


@dataclass
class SegmentReport:
    """One segment that happened.

    Attributes:
        mode: ``"AIM"``, ``"PIM"`` or ``"SSM"``.
        law: index of its law in the controller.
        start, end: its time span [s].
        trigger: what started it (module docstring); ``"?"`` if the controller has no record.
        forced: a stop forced by ``‖f_h‖ ≥ R``.
        switch_torque_step: ``‖τ_k − τ_{k−1}‖∞`` [N·m] across the switch at its first tick
            (``None`` for the first segment).
        max_torque_step: the largest ``‖τ_k − τ_{k−1}‖∞`` [N·m] between its ticks.
        phi_start: ``‖M0 ϕ‖∞`` [N·m] the switch started (the jump ϕ absorbs).
        phi_settling_time: time [s] ϕ takes to reach zero from the switch.
        phi_settled: whether ϕ reached zero before the segment ended.
    """

    mode: str
    law: int
    start: float
    end: float
    trigger: str
    forced: bool
    switch_torque_step: float | None
    max_torque_step: float
    phi_start: float
    phi_settling_time: float
    phi_settled: bool


def switch_report(result: Any, controller: Any) -> list[SegmentReport]:
    """The segments of ``result`` (a :class:`~ftic.sim.loop.Result`) with their triggers and
    ϕ transitions, from ``controller`` (the one that ran it)."""

    dt = result.dt
    by_tick = {round(s.t / dt): s for s in controller.switches}
    out = []
    for seg, metrics in zip(result.segments, segment_metrics(result), strict=True):
        sw = by_tick.get(seg.first)
        settle = sw.settling_time if sw is not None else 0.0
        out.append(
            SegmentReport(
                mode=seg.mode.name,
                law=seg.law,
                start=seg.start,
                end=seg.end,
                trigger=sw.trigger if sw is not None else "?",
                forced=seg.forced,
                switch_torque_step=metrics.switch_torque_step,
                max_torque_step=metrics.max_torque_step,
                phi_start=float(np.abs(sw.tau_phi).max()) if sw is not None else 0.0,
                phi_settling_time=settle,
                phi_settled=settle <= seg.end - seg.start + 1e-9,
            )
        )
    return out


def summary(report: list[SegmentReport]) -> dict[str, Any]:
    """Counts and extremes: switches between AIM and PIM, the largest torque step across a
    switch and inside the segments, when the stop latched (``None`` if it did not)."""
    across = [r.switch_torque_step for r in report if r.switch_torque_step is not None]
    pairs = itertools.pairwise(report)
    forced = [r.start for r in report if r.forced]
    return {
        "segments": len(report),
        "aim_pim_switches": sum({a.mode, b.mode} == {"AIM", "PIM"} for a, b in pairs),
        "largest_step_across": max(across, default=0.0),
        "largest_step_inside": max((r.max_torque_step for r in report), default=0.0),
        "latched_at": forced[0] if forced else None,
        "unsettled_switches": sum(not r.phi_settled for r in report),
    }


def save_switch_report(report: list[SegmentReport], path: Path) -> None:
    """Write ``{"summary": …, "segments": […]}`` as JSON, atomically."""
    doc = {"summary": summary(report), "segments": [asdict(r) for r in report]}
    write_atomic(Path(path), (json.dumps(doc, indent=2) + "\n").encode())


def crossing_times(
    t: np.ndarray, force_norm: np.ndarray, engage: float, release: float
) -> list[tuple[float, str]]:
    """The ticks where ``‖f_h‖`` crosses the thresholds, hysteresis applied but no dwell:
    ``(t, "engage")`` where it first exceeds ``engage`` after having been below ``release``,
    ``(t, "release")`` where it first falls below ``release`` after having exceeded ``engage``.
    The times the intention supervisor should switch at, less its dwell times."""
    out: list[tuple[float, str]] = []
    held = False
    for tk, f in zip(t, force_norm, strict=True):
        if not held and f > engage:
            held = True
            out.append((float(tk), "engage"))
        elif held and f < release:
            held = False
            out.append((float(tk), "release"))
    return out
