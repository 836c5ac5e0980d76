"""Run one scenario with several controllers and compare them, per segment (``ftic compare``).

Sits on top of the single-run API (:func:`ftic.scenario.load_scenario`,
:func:`ftic.sim.builder.build`, :meth:`~ftic.sim.builder.Experiment.run`,
:func:`ftic.outputs.run.write_outputs`): each controller is the scenario with a few overrides
(:data:`CONTROLLERS`), so only the law differs. Per controller and segment
(:func:`segment_figures`), the error is the mode's: AIM ``e_a = q_r − q`` (the admittance
reference), PIM ``e_p = q̄_r − q``, SSM ``q̇``, as ``‖·‖∞`` per tick; with it

* ``convergence_time``: from the segment's start until the error stays below ``tolerance``;
* ``final``, ``rms``, ``window_max`` (last second) and ``max`` (whole segment) of the error;
* ``peak_torque`` ``max‖τ‖∞``; ``switch_step`` ``‖τ(t_k) − τ(t_k − h)‖∞`` at the segment's first
  tick; ``max_step`` the largest ``‖Δτ‖∞`` of one tick inside it;
* ``chattering``: total variation of the torque per second, ``Σ_k Σ_i |Δτ_i| / duration``;
* ``effort``: ``∫‖τ‖² dt``;
* ``stop`` (SSM segments): the figures of :func:`ftic.analysis.stops.stop_figures`, with the surge
  ratio (peak over speed at the command) and the travel per joint; the table shows the surge
  ratio and the largest travel (``surge``, ``travel``).
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ftic.analysis.metrics import convergence_time
from ftic.analysis.stops import stop_figures, window_max
from ftic.errors import ConfigError, OutputExists, SimulationDiverged
from ftic.files import FileError, check_output_file, show_path, write_atomic
from ftic.outputs.run import RunFolder, read_status, write_outputs
from ftic.robot.statics import Statics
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


def segment_figures(result: Any, experiment: Any, tol: float = TOLERANCE) -> list[dict]:
    """The comparison figures of every segment of a run (module docstring)."""

    tau = result.tau
    steps = np.abs(np.diff(tau, axis=0)) if len(tau) > 1 else np.zeros((0, tau.shape[1]))
    step_inf = steps.max(axis=1) if len(steps) else np.zeros(0)
    dt = result.dt
    out = []
    statics = None
    for seg in result.segments:
        sl = slice(seg.first, seg.stop)
        t = result.t[sl]
        err = mode_error(result, experiment, seg)
        size = np.abs(err).max(axis=1)
        inside = step_inf[seg.first : seg.stop - 1]
        duration = max(len(t) * dt, dt)
        windows = window_max(t, err, seg.end)
        fig: dict[str, Any] = {
            "mode": seg.mode.name,
            "start": seg.start,
            "end": seg.end,
            "forced": seg.forced,
            "error": {"AIM": "e_a", "PIM": "e_p", "SSM": "v"}[seg.mode.name],
            "tolerance": tol,
            "convergence_time": convergence_time(t, size, tol),
            "final": float(size[-1]),
            "rms": float(np.sqrt(np.mean(err**2))),
            "window_max": windows["last_window"],
            "max": windows["segment"],
            "peak_torque": float(np.abs(tau[sl]).max()),
            "switch_step": float(step_inf[seg.first - 1]) if seg.first > 0 else None,
            "max_step": float(inside.max()) if len(inside) else 0.0,
            "chattering": float(steps[seg.first : seg.stop - 1].sum() / duration),
            "effort": float((tau[sl] ** 2).sum() * dt),
        }
        if seg.mode.name == "SSM":
            if statics is None:
                statics = Statics(experiment.robot)
            positions = statics.frame_positions(result.q[sl])
            fig["stop"] = stop_figures(
                t, result.v[sl], dt, forced=seg.forced, positions=positions
            ).to_dict()
        out.append(fig)
    return out


def run_one(
    config: Path, name: str, overrides: Sequence[str], out: Path | None, overwrite: bool = False
) -> Run:
    """Run ``config`` with controller ``name`` (and ``overrides``); write its folder under
    ``out/name`` (none for ``out = None``)."""

    scenario = load_scenario(config, [*overrides, *CONTROLLERS[name]])
    experiment = build(scenario)
    status = "complete"
    try:
        result = experiment.run()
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
) -> list[Run]:
    """Run every controller of ``names``; write ``comparison.json`` and ``comparison.png``
    into ``out`` (nothing for ``None``).

    Raises:
        OutputExists: ``out`` is a link or a file, a non-empty folder ``compare`` did not make
            (without ``overwrite``), or one of its outputs is a link or not a regular file:
            all checked before the first run (:func:`check_output_folder`).
        FileError: ``out`` cannot be created or written.
    """
    if out is not None:
        check_output_folder(out, names, overwrite)
    runs = [run_one(config, name, overrides, out, overwrite) for name in names]
    if out is not None:
        doc = {
            "scenario": runs[0].experiment.scenario.name,
            "tolerance": TOLERANCE,
            "controllers": {r.name: {"status": r.status, "segments": r.segments} for r in runs},
        }
        write_atomic(out / "comparison.json", (json.dumps(doc, indent=2) + "\n").encode())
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


def _g(x: float | None) -> str:
    return "never" if x is None else f"{x:.3g}"


def table(runs: Sequence[Run]) -> str:
    """A text table: one row per controller and segment."""
    head = (
        f"{'controller':<12} {'mode':<4} {'t_conv':>7} {'final':>9} {'rms':>9} {'win max':>9} "
        f"{'switch Δτ':>9} {'max Δτ':>8} {'chatter':>9} {'∫τ²dt':>9} {'surge':>6} {'travel':>7}"
    )
    lines = [head, "-" * len(head)]
    for r in runs:
        for s in r.segments:
            sw = "-" if s["switch_step"] is None else f"{s['switch_step']:.3g}"
            stop = s.get("stop") or {}
            ratio = stop.get("surge_ratio")
            surge = "-" if ratio is None else f"{ratio:.3g}"
            travel = "-" if not stop else f"{stop['max_joint_distance']:.3g}"
            lines.append(
                f"{r.name:<12} {s['mode']:<4} {_g(s['convergence_time']):>7} {s['final']:9.2e} "
                f"{s['rms']:9.2e} {s['window_max']:9.2e} {sw:>9} {s['max_step']:8.3g} "
                f"{s['chattering']:9.3g} {s['effort']:9.3g} {surge:>6} {travel:>7}"
            )
    lines.append(
        f"t_conv: s until ‖e‖∞ stays below {TOLERANCE:g} (AIM e_a = q_r − q, PIM e_p, SSM q̇); "
        "Δτ: N·m per tick; chatter: N·m/s"
    )
    return "\n".join(lines)


def plot(runs: Sequence[Run], path: Path) -> None:
    """``comparison.png`` in the spirit of Fig. 6: per segment, ``‖e‖∞`` of every controller
    (log scale); per switch, ``‖τ‖∞`` of every controller over ±0.5 s."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    segments = runs[0].result.segments
    rows = max(len(segments), 1)
    fig, axes = plt.subplots(rows, 2, figsize=(12, 3.2 * rows), squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.94, hspace=0.45, wspace=0.22)
    for i, seg in enumerate(segments):
        ax = axes[i, 0]
        for r in runs:
            if i >= len(r.result.segments):
                continue
            s = r.result.segments[i]
            err = np.abs(mode_error(r.result, r.experiment, s)).max(axis=1)
            ax.semilogy(r.result.t[s.first : s.stop], np.maximum(err, 1e-12), label=r.name, lw=1)
        name = {"AIM": "e_a", "PIM": "e_p", "SSM": "q̇"}[seg.mode.name]
        ax.set_title(f"{seg.mode.name} [{seg.start:g}, {seg.end:g}) s: ‖{name}‖∞")
        ax.set_xlabel("t [s]")
        ax.grid(True, which="both", alpha=0.3)
        if i == 0:
            ax.legend(fontsize=7, ncol=2)
        ax = axes[i, 1]
        if i == 0:
            for r in runs:
                ax.plot(r.result.t, np.abs(r.result.tau).max(axis=1), lw=0.8, label=r.name)
            ax.set_title("‖τ‖∞ [N·m], whole run")
        else:
            for r in runs:
                t = r.result.t
                sel = (t >= seg.start - 0.5) & (t < seg.start + 0.5)
                ax.plot(t[sel], np.abs(r.result.tau[sel]).max(axis=1), lw=1, label=r.name)
            ax.axvline(seg.start, color="k", lw=0.5, ls="--")
            ax.set_title(f"‖τ‖∞ [N·m] around the switch at {seg.start:g} s")
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
    buffer = io.BytesIO()
    fig.savefig(buffer, dpi=100, format="png")
    plt.close(fig)
    write_atomic(path, buffer.getvalue())  # replaces the file, never writes through it
