"""Run one scenario with several controllers and compare them, per segment (``ftic compare``).

Sits on top of the single-run API (:func:`ftic.scenario.load_scenario`,
:func:`ftic.sim.builder.build`, :meth:`~ftic.sim.builder.Experiment.run`,
:func:`ftic.outputs.run.write_outputs`): each controller is the scenario with a few overrides
(:data:`CONTROLLERS`), so only the law differs. Per controller and segment
(:func:`segment_figures`), the figures are the run's ``metrics.json`` segments
(:class:`ftic.analysis.metrics.SegmentMetrics`), under the same names:

* ``errors``: each named error of the mode with its unit, threshold, ``convergence_time``,
  ``final``, ``rms``, ``max`` and ``k_floor``: AIM the admittance error ``e_a = q_r − q`` [rad]
  and the impedance error ``e_im`` [N·m], PIM ``e_p`` [rad], SSM ``v`` = ``q̇`` [rad/s];
* ``actuator``: ``peak_torque``, ``peak_torque_above_static`` (``max|τ − g(q)|``), ``effort``
  (``∫‖τ‖²dt``), ``effort_above_gravity``, ``torque_variation`` (``Σ|Δτᵢ|``), ``chattering``
  (that per second) and ``torque_rate_energy`` (``∫‖τ̇‖²dt``), units in ``comparison.json``;
* ``switch_torque_step`` ``‖τ(t_k) − τ(t_k − h)‖∞`` at the segment's first tick,
  ``max_torque_step`` the largest inside it;
* ``stop`` (SSM segments): the figures of :mod:`ftic.analysis.stops`, with the surge
  ratio (peak over speed at the command) and the travel per joint.

Each controller says whether it ran with ϕ (``phi``: ``on``/``off``).
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ftic.analysis.units import (
    ACTUATOR_UNITS,
    NAMED_ERROR_UNITS,
    STOP_UNITS,
    UNITS,
    rounded_segment,
)
from ftic.errors import ConfigError, OutputExists, SimulationDiverged
from ftic.files import FileError, check_output_file, show_path, write_atomic
from ftic.outputs.run import RunFolder, metrics_accumulator, read_status, write_outputs
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build

#: The controllers ``ftic compare`` knows, as scenario overrides.
CONTROLLERS: dict[str, list[str]] = {
    "ftic": ["controller.type=ftic"],
    "ftic_no_phi": ["controller.type=ftic", "controller.phi.enabled=false"],
    "adaptive": ["controller.type=adaptive"],
    "ctc": ["controller.type=ctc"],
    "pd_gravity": ["controller.type=pd_gravity"],
    "smc": ["controller.type=smc"],
    "sta": ["controller.type=sta"],
}

#: ``‖e‖∞`` [rad, rad/s in SSM] below which a segment's error counts as converged.
TOLERANCE = 1e-3
#: The file that marks a folder as one ``ftic compare`` made (it may write into it again).
COMPARE_MARKER = ".ftic-compare"


def phi_overrides(phi: str | None) -> list[str]:
    """``--phi on|off`` as the override that gives every law (but ``ftic_no_phi``) that ϕ;
    ``None``: as the scenario says."""
    if phi is None:
        return []
    if phi not in ("on", "off"):
        raise ConfigError(f"--phi is on or off, got {phi!r}", "--phi")
    return [f"controller.phi.enabled={'true' if phi == 'on' else 'false'}"]


def parse_controllers(text: str | None) -> list[str]:
    """``a,b,c`` as a list of known controller names (all of them for ``None``)."""
    if text is None:
        return list(CONTROLLERS)
    names = [x.strip() for x in text.split(",") if x.strip()]
    unknown = [x for x in names if x not in CONTROLLERS]
    if unknown or not names:
        what = f"unknown controller {unknown[0]!r}" if unknown else "no controller given"
        raise ConfigError(f"{what}; valid: {', '.join(CONTROLLERS)}", "--controllers")
    return list(dict.fromkeys(names))


@dataclass
class Run:
    """One controller's run: its result, its experiment and where its folder is."""

    name: str
    result: Any
    experiment: Any
    folder: Path | None
    status: str
    segments: list[dict] = field(default_factory=list)


def mode_error(result: Any, experiment: Any, seg: Any) -> np.ndarray:
    """The segment's error per tick (module docstring), ``(N, n)``."""
    sl = slice(seg.first, seg.stop)
    if seg.mode.name == "SSM":
        return np.asarray(result.v[sl])
    q = result.q[sl]
    robot = experiment.robot
    theta = q if robot.nq == robot.nv else np.array([robot.to_angles(x) for x in q])
    e = result.q_ref[sl] - theta
    if robot.nq != robot.nv:  # continuous joints: wrapped errors, as the laws see them
        e = (e + np.pi) % (2 * np.pi) - np.pi
    return np.asarray(e)


def segment_figures(result: Any, experiment: Any) -> list[dict]:
    """The comparison figures of every segment of a run: its ``metrics.json`` segments, from the
    same accumulator ``ftic run`` streams (:func:`ftic.outputs.run.metrics_accumulator`), so
    both report the same numbers under the same names (module docstring)."""
    acc = metrics_accumulator(experiment)
    acc.add(result.arrays())
    metrics = acc.result()
    dt = experiment.scenario.sim.dt
    return [rounded_segment(asdict(m), dt) for m in metrics]


def scenario_phi(scenario: Any) -> str:
    """``on`` or ``off``: whether a run of ``scenario`` has ϕ of (17) at its switches (every
    law, the baselines too, unless ``controller.phi: off``)."""
    return "on" if scenario.controller.phi.enabled else "off"


def phi_setting(experiment: Any) -> str:
    """``on`` or ``off``: whether the run's controller had ϕ of (17) at its switches."""
    return "on" if experiment.controller.continuity.enabled else "off"


def run_one(
    config: Path,
    name: str,
    overrides: Sequence[str],
    out: Path | None,
    overwrite: bool = False,
    progress: Callable[[float], None] | None = None,
) -> Run:
    """Run ``config`` with controller ``name`` (and ``overrides``); write its folder under
    ``out/name`` (none for ``out = None``); ``progress`` is called with the fraction run."""

    scenario = load_scenario(config, [*overrides, *CONTROLLERS[name]])
    experiment = build(scenario)
    status = "complete"
    try:
        result = experiment.run(progress=progress)
    except SimulationDiverged as exc:
        result, status = exc.result, "diverged"
    folder = None
    if out is not None:
        with RunFolder(out / name, overwrite) as staged:
            write_outputs(result, experiment, staged.staging, figures=False, replay=False)
            folder = staged.finish(status)  # type: ignore[arg-type]
    with np.errstate(all="ignore"):
        figures = segment_figures(result, experiment)
    return Run(name, result, experiment, folder, status, figures)


def compare(
    config: Path,
    names: Sequence[str],
    out: Path | None,
    overrides: Sequence[str] = (),
    overwrite: bool = False,
    progress: Callable[[str, float | None], None] | None = None,
) -> list[Run]:
    """Run every controller of ``names``; write ``comparison.json`` and ``comparison.png``
    into ``out`` (nothing for ``None``). ``progress(label, fraction)``: ``("ftic (1/7)", 0.4)``
    as each run goes, ``("comparison.png", None)`` while the figure is drawn.

    Raises:
        OutputExists: ``out`` is a link or a file, a non-empty folder ``compare`` did not make
            (without ``overwrite``), or one of its outputs is a link or not a regular file:
            all checked before the first run (:func:`check_output_folder`).
        FileError: ``out`` cannot be created or written.
    """
    if out is not None:
        check_output_folder(out, names, overwrite)
    runs = []
    for i, name in enumerate(names, 1):
        label = f"{name} ({i}/{len(names)})"
        shown = None if progress is None else partial(progress, label)
        runs.append(run_one(config, name, overrides, out, overwrite, shown))
    if out is not None:
        doc = {
            "scenario": runs[0].experiment.scenario.name,
            "units": {
                "fields": UNITS,
                "stop": STOP_UNITS,
                "errors": NAMED_ERROR_UNITS,
                "actuator": ACTUATOR_UNITS,
            },
            "controllers": {
                r.name: {
                    "status": r.status,
                    "phi": phi_setting(r.experiment),
                    "segments": r.segments,
                }
                for r in runs
            },
        }
        write_atomic(out / "comparison.json", (json.dumps(doc, indent=2) + "\n").encode())
        if progress is not None:
            progress("comparison.png", None)
        plot(runs, out / "comparison.png")
    return runs


def check_output_folder(out: Path, names: Sequence[str], overwrite: bool = False) -> None:
    """Check ``out`` as :func:`compare` would write it, before any run (the rules of ``ftic
    run``'s folder), then make it, with :data:`COMPARE_MARKER` in it.

    Raises:
        OutputExists: ``out`` is a symbolic link or not a folder; a non-empty folder without
            the marker (not made by ``compare``) and no ``overwrite``; ``comparison.json`` or
            ``.png`` a link or not a regular file; a run's folder a link, a file, or a non-empty
            folder ftic did not write (without ``overwrite``).
        FileError: ``out`` cannot be created or written.
    """
    shown = show_path(out)
    if out.is_symlink() or (os.path.lexists(out) and not out.is_dir()):
        what = "a symbolic link" if out.is_symlink() else "not a folder"
        raise OutputExists(f"output {shown} is {what}: refused; choose another --out")
    if out.is_dir() and any(out.iterdir()) and not (out / COMPARE_MARKER).is_file():
        if not overwrite:
            raise OutputExists(
                f"output folder {shown} is not empty and was not written by ftic compare; "
                "choose another --out or pass --overwrite"
            )
    for name in ("comparison.json", "comparison.png", COMPARE_MARKER):
        check_output_file(out / name)
    for name in names:
        run = out / name
        if run.is_symlink() or (os.path.lexists(run) and not run.is_dir()):
            raise OutputExists(f"output {show_path(run)} exists and is not a folder: refused")
        if run.is_dir() and any(run.iterdir()) and read_status(run) is None and not overwrite:
            raise OutputExists(
                f"output folder {show_path(run)} is not empty and was not written by ftic; "
                "choose another --out or pass --overwrite"
            )
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / COMPARE_MARKER, b'{"kind": "comparison"}\n')
    except OSError as exc:
        raise FileError(f"cannot create output folder {shown}: {exc.strerror or exc}") from None


def _g(x: float | str | None) -> str:
    if isinstance(x, str):
        return x
    return "never" if x is None else f"{x:.3g}"


def table(runs: Sequence[Run]) -> str:
    """A text table: one row per controller, segment and named error (actuator costs on the
    segment's first row)."""
    head = (
        f"{'controller':<12} {'ϕ':<3} {'mode':<4} {'error':<5} {'t_conv':>7} {'k_floor':>7} "
        f"{'final':>9} {'rms':>9} {'switch Δτ':>9} {'peak|τ-g|':>9} {'TV τ':>9} "
        f"{'∫τ̇²dt':>9} {'surge':>6} {'travel':>7}"
    )
    lines = [head, "-" * len(head)]
    for r in runs:
        phi = phi_setting(r.experiment)
        for s in r.segments:
            sw = "-" if s["switch_torque_step"] is None else f"{s['switch_torque_step']:.3g}"
            stop = s.get("stop") or {}
            ratio = stop.get("surge_ratio")
            surge = "-" if ratio is None else f"{ratio:.3g}"
            travel = "-" if not stop else f"{stop['max_joint_distance']:.3g}"
            a = s["actuator"]
            above = a["peak_torque_above_static"]
            costs = (
                f"{sw:>9} {_g(above):>9} {a['torque_variation']:9.3g} "
                f"{a['torque_rate_energy']:9.3g} {surge:>6} {travel:>7}"
            )
            for i, (name, e) in enumerate(s["errors"].items()):
                lines.append(
                    f"{r.name:<12} {phi:<3} {s['mode']:<4} {name:<5} "
                    f"{_g(e['convergence_time']):>7} {_g(e.get('k_floor', '-')):>7} "
                    f"{e['final']:9.2e} {e['rms']:9.2e} " + (costs if i == 0 else "")
                )
    lines.append(
        "e_a = q_r − q [rad], e_im [N·m] (AIM), e_p [rad], v = q̇ [rad/s]; t_conv: s until "
        "‖error‖∞ stays below its threshold (e_a, e_p, v 1e-3; e_im 1e-2); k_floor: "
        "ln(‖e(0)‖∞/threshold)/k, the t_conv of r ≡ 0, set by k not by the law; Δτ: N·m per "
        "tick; peak|τ-g|: N·m; TV τ: total variation Σ|Δτᵢ| [N·m]; ∫τ̇²dt: N²·m²/s; "
        "ϕ: the continuity term at switches"
    )
    return "\n".join(lines)


def plot(runs: Sequence[Run], path: Path) -> None:
    """``comparison.png`` in the spirit of Fig. 6: per segment, ``‖e‖∞`` of every controller
    (log scale from near the data's floor, with its unit; ftic drawn on top); per switch, each
    joint's torque ``τᵢ`` of every controller over ±0.5 s (a jump on one joint shows)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    segments = runs[0].result.segments
    rows = max(len(segments), 1)
    fig, axes = plt.subplots(rows, 2, figsize=(12, 3.2 * rows), squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.94, hspace=0.45, wspace=0.22)
    styles = ("-", "--", ":", "-.")
    for i, seg in enumerate(segments):
        ax = axes[i, 0]
        low = np.inf
        for r in runs:
            if i >= len(r.result.segments):
                continue
            s = r.result.segments[i]
            err = np.abs(mode_error(r.result, r.experiment, s)).max(axis=1)
            top = r.name.startswith("ftic")
            ax.semilogy(
                r.result.t[s.first : s.stop],
                np.maximum(err, 1e-12),
                label=r.name,
                lw=1.4 if top else 1,
                zorder=3 if top else 2,
            )
            finite = err[np.isfinite(err) & (err > 0)]
            if finite.size:
                low = min(low, float(np.percentile(finite, 1)))
        if np.isfinite(low):
            ax.set_ylim(bottom=low / 2)
        name, unit = {"AIM": ("e_a", "rad"), "PIM": ("e_p", "rad"), "SSM": ("q̇", "rad/s")}[
            seg.mode.name
        ]
        ax.set_title(f"{seg.mode.name} [{seg.start:g}, {seg.end:g}) s: ‖{name}‖∞")
        ax.set_ylabel(f"‖{name}‖∞ [{unit}]")
        ax.set_xlabel("t [s]")
        ax.grid(True, which="both", alpha=0.3)
        if i == 0:
            ax.legend(fontsize=7, ncol=2)
        ax = axes[i, 1]
        for n, r in enumerate(runs):
            t = r.result.t
            sel = slice(None) if i == 0 else (t >= seg.start - 0.5) & (t < seg.start + 0.5)
            top = r.name.startswith("ftic")
            for j in range(r.result.tau.shape[1]):
                ax.plot(
                    t[sel],
                    r.result.tau[sel, j],
                    lw=1.2 if top else 0.8,
                    ls=styles[j % len(styles)],
                    color=f"C{n}",
                    zorder=3 if top else 2,
                    label=r.name if j == 0 else None,
                )
        if i == 0:
            ax.set_title("τᵢ [N·m], whole run (one line style per joint)")
        else:
            ax.axvline(seg.start, color="k", lw=0.5, ls="--")
            ax.set_title(f"τᵢ [N·m] around the switch at {seg.start:g} s (style: joint)")
        ax.set_ylabel("τᵢ [N·m]")
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
    buffer = io.BytesIO()
    fig.savefig(buffer, dpi=100, format="png")
    plt.close(fig)
    write_atomic(path, buffer.getvalue())  # replaces the file, never writes through it
