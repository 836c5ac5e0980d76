"""The figure of an interaction driven by the human's intention: ``‖f_h‖``, the thresholds and
the modes over time.

Three panels sharing the time axis: the measured ``‖f_h‖`` with the engage and release
thresholds and ``R``, over a background coloured by the active mode (AIM green, PIM blue, SSM
red, as the replay page colours them); the active mode as a step line; the joint torques, with
every switch marked. matplotlib is imported only when drawing (Agg canvas, pyplot untouched),
the layout is fixed (no ``tight_layout``), and long runs are decimated as in
:mod:`ftic.outputs.plots`.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from ftic.files import write_atomic
from ftic.outputs.plots import DPI, MAX_POINTS, MODE_COLOURS, decimate
from ftic.outputs.png import canvas

_COLOURS = MODE_COLOURS  # AIM green, PIM blue, SSM red, as the run figures shade them
_NAMES = {0: "AIM", 1: "PIM", 2: "SSM"}
_SIZE = (7.5, 6.5)
_MARGINS = {"left": 0.11, "right": 0.975, "bottom": 0.075, "top": 0.94, "hspace": 0.12}


def intention_figure(
    result: Any,
    engage: float | None = None,
    release: float | None = None,
    R: float | None = None,
    max_points: int = MAX_POINTS,
) -> Any:
    """The figure (a :class:`matplotlib.figure.Figure` on an Agg canvas) of ``result``.

    Args:
        result: a :class:`~ftic.sim.loop.Result`.
        engage, release, R: thresholds [N] to draw (``None``: not drawn).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=_SIZE, dpi=DPI, layout=None)
    canvas(fig)  # Agg, with PNGs written by ftic.outputs.png
    ax_f, ax_m, ax_tau = fig.subplots(3, 1, sharex=True, height_ratios=[3, 1, 2])
    fig.subplots_adjust(**_MARGINS)
    t = result.t
    norm = np.linalg.norm(result.f_h[:, :3], axis=1)
    for seg in result.segments:
        ax_f.axvspan(seg.start, seg.end, color=_COLOURS[int(seg.mode)], alpha=0.12, lw=0)
    ax_f.plot(*decimate(t, norm[:, None], max_points), color="black", lw=0.9, label="‖f_h‖")
    for value, name, style in ((engage, "engage", "--"), (release, "release", ":"), (R, "R", "-")):
        if value is not None and np.isfinite(value):
            ax_f.axhline(value, color="0.35", ls=style, lw=0.9, label=f"{name} {value:g} N")
    ax_f.set_ylabel("‖fₕ‖ [N]")
    ax_f.set_title("Human force, thresholds and modes (background: AIM green, PIM blue, SSM red)")
    ax_f.legend(loc="upper left", fontsize=7, ncols=4)
    ax_m.step(t, result.mode, where="post", color="black", lw=1.0)
    ax_m.set_yticks([0, 1, 2], [_NAMES[k] for k in range(3)])
    ax_m.set_ylim(-0.4, 2.4)
    ax_m.set_ylabel("mode")
    ax_tau.plot(*decimate(t, result.tau, max_points), lw=0.8)
    for seg in result.segments[1:]:
        for ax in (ax_m, ax_tau):
            ax.axvline(seg.start, color="0.6", lw=0.6, ls="--")
    ax_tau.set_ylabel("joint torque τ [N·m]")
    ax_tau.set_xlabel("time [s]")
    for ax in (ax_f, ax_m, ax_tau):
        ax.grid(True, lw=0.3)
    ax_tau.set_xlim(float(t[0]), float(t[-1]) if len(t) > 1 else float(t[0]) + 1.0)
    return fig


def thresholds(controller: Any) -> dict[str, float | None]:
    """The force thresholds of ``controller.supervisor`` where it has them: ``engage`` and
    ``release`` (an intention supervisor) and ``R`` (any)."""
    sup = getattr(controller, "supervisor", None)
    return {
        "engage": getattr(sup, "engage", None),
        "release": getattr(sup, "release_threshold", None),
        "R": getattr(sup, "R", None),
    }


def save_intention_figure(
    result: Any, path: Path, controller: Any = None, *, limits: dict | None = None
) -> Path:
    """Draw :func:`intention_figure` into ``path`` (its format from the suffix: png, svg,
    pdf); the thresholds are ``limits`` (:func:`thresholds`), or ``controller``'s."""
    limits = thresholds(controller) if limits is None else limits
    fig = intention_figure(
        result, engage=limits["engage"], release=limits["release"], R=limits["R"]
    )
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".") or "png", dpi=DPI)
    write_atomic(Path(path), buf.getvalue())
    return Path(path)
