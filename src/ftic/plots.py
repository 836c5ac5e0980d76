"""Figures in the spirit of the paper's Figs. 2–5, drawn with matplotlib (Agg, no screen).

* ``aim.png`` (Fig. 2): impedance errors ``e_im`` and the control inputs during AIM;
* ``pim.png`` (Fig. 3): tracking errors ``e_p`` and the control inputs during PIM;
* ``ssm.png`` (Fig. 4): joint velocities ``q̇`` and the control inputs during SSM;
* ``torque.png`` (Fig. 5): the joint torques over the whole run with the switches marked, and the
  continuity term ``M0 ϕ`` below.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .control import Mode
from .simulation import Result, write_atomic

_TITLES = {
    Mode.AIM: ("aim", "e_im", "impedance error $e_{im}$", "Active interaction mode (cf. Fig. 2)"),
    Mode.PIM: ("pim", "e_p", "tracking error $e_p$ [rad]", "Passive interaction mode (cf. Fig. 3)"),
    Mode.SSM: ("ssm", "v", r"joint velocity $\dot q$ [rad/s]", "Safety-stop mode (cf. Fig. 4)"),
}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    write_atomic(path, buf.getvalue())


def _switches(ax, result: Result) -> None:
    for seg in result.segments[1:]:
        ax.axvline(seg.start, color="0.5", lw=0.8, ls="--")


def save_figures(result: Result, folder: Path) -> list[Path]:
    """Draw the figures of ``result`` into ``folder``; returns the files written."""
    plt = _pyplot()
    names = result.joint_names
    written = []
    for mode, (stem, attr, ylabel, title) in _TITLES.items():
        sel = result.mode == int(mode)
        if not sel.any():
            continue
        t = np.where(sel, result.t, np.nan)
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
        data = getattr(result, attr)
        for j, name in enumerate(names):
            ax1.plot(t, np.where(sel, data[:, j], np.nan), lw=1, label=name)
            ax2.plot(t, np.where(sel, result.tau[:, j], np.nan), lw=1, label=name)
        ax1.set_ylabel(ylabel)
        ax2.set_ylabel(r"joint torque $\tau$ [N·m]")
        ax2.set_xlabel("time [s]")
        ax1.set_title(title)
        ax1.legend(loc="upper right", fontsize=8)
        for ax in (ax1, ax2):
            ax.grid(alpha=0.3)
        fig.tight_layout()
        path = folder / f"{stem}.png"
        _save(fig, path)
        plt.close(fig)
        written.append(path)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    for j, name in enumerate(names):
        ax1.plot(result.t, result.tau[:, j], lw=1, label=name)
        ax2.plot(result.t, result.phi[:, j], lw=1, label=name)
    for ax in (ax1, ax2):
        _switches(ax, result)
        ax.grid(alpha=0.3)
    for seg in result.segments:
        ax1.text(seg.start, 1.01, seg.mode.name, transform=ax1.get_xaxis_transform(), fontsize=8)
    ax1.set_ylabel(r"joint torque $\tau$ [N·m]")
    ax2.set_ylabel(r"continuity term $M_0\phi$ [N·m]")
    ax2.set_xlabel("time [s]")
    ax1.legend(loc="upper right", fontsize=8)
    fig.suptitle("Control inputs over the run, switches dashed (cf. Fig. 5)")
    fig.tight_layout()
    path = folder / "torque.png"
    _save(fig, path)
    plt.close(fig)
    written.append(path)
    return written
