"""What a run gives: the :class:`Result` of :func:`ftic.sim.loop.simulate` (every logged array,
its :class:`Segment` of each mode), and how a log is cut into segments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ftic.control import Mode
from ftic.sim.logfile import write_log


def tick_count(duration: float, dt: float) -> int:
    """Control ticks that cover ``[0, duration)``: ``ceil(duration/dt)``, ignoring rounding."""
    return max(math.ceil(duration / dt - 1e-9), 1)


@dataclass
class Segment:
    """A stretch of the run during which one law was active.

    Attributes:
        law: index of the law in the controller.
        mode: its mode.
        start, end: times [s] of its first tick and of the tick after its last.
        first, stop: tick indices, ``[first, stop)``.
        forced: ``True`` for a stop triggered by ``‖f_h‖ ≥ R``.
    """

    law: int
    mode: Mode
    start: float
    end: float
    first: int
    stop: int
    forced: bool = False


@dataclass
class Result:
    """A run, one row per control tick (time-major arrays).

    Attributes:
        t: tick times [s], ``(N,)``.
        mode: active mode code (0 AIM, 1 PIM, 2 SSM), ``(N,)``.
        law: active law index, ``(N,)``.
        q, v: state at the tick, ``(N, nq)``, ``(N, nv)``.
        a: the plant's acceleration at the tick under the applied torque, ``(N, nv)``.
        tau: joint torque applied over the tick [N·m], ``(N, nv)``.
        tau_h: human torque ``Jᵀ f_h`` [N·m], ``(N, nv)``.
        f_h: human force or wrench in the world frame, ``(N, k)``.
        r: unified error of the active mode (Remark 1), ``(N, nv)``.
        phi: continuity term in joint-torque units ``M0 ϕ`` [N·m], plus the force ramp
            (``controller.phi.force_ramp``) while it lasts, ``(N, nv)``.
        e_im: impedance error of Fig. 2, NaN outside AIM, ``(N, nv)``.
        e_p: PIM tracking error ``q̄_r − q`` [rad], NaN outside PIM, ``(N, nv)``.
        q_ref: position reference of the active law (AIM ``q_r``, PIM ``q̄_r``; NaN in SSM),
            ``(N, nv)``.
        saturated: joints whose torque was clamped at its effort limit, ``(N, nv)`` booleans.
        joint_names: names of the ``nv`` joints.
        segments: the stretches of the run, in order.
        dt: control period [s].
        complete: ``False`` if the run stopped early (divergence).
        ticks: how many ticks the run made (the rows of its full log).
        bin: ticks per row pair of an envelope: 1 when the arrays hold every tick; ``b > 1``
            when they hold, per bin of at most ``b`` ticks of one law, its minimum and its
            maximum row (:func:`simulate` with ``keep_bytes``), for figures only.
        frames: with an envelope, ``t``, ``q``, ``f_h``, ``mode`` and ``q_ref`` every
            ``1/REPLAY_FPS`` s, for a replay; ``None`` otherwise.
    """

    t: np.ndarray
    mode: np.ndarray
    law: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    tau_h: np.ndarray
    f_h: np.ndarray
    r: np.ndarray
    phi: np.ndarray
    e_im: np.ndarray
    e_p: np.ndarray
    q_ref: np.ndarray
    joint_names: list[str]
    dt: float
    saturated: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=bool))
    segments: list[Segment] = field(default_factory=list)
    complete: bool = True
    ticks: int = -1
    bin: int = 1
    frames: dict[str, np.ndarray] | None = None

    def __post_init__(self) -> None:
        if self.ticks < 0:
            self.ticks = len(self.t)

    ARRAYS: ClassVar[tuple[str, ...]] = (
        "t",
        "mode",
        "law",
        "q",
        "v",
        "a",
        "tau",
        "tau_h",
        "f_h",
        "r",
        "phi",
        "e_im",
        "e_p",
        "q_ref",
        "saturated",
    )

    def truncated(self, n: int) -> Result:
        """The first ``n`` ticks."""
        kw: dict[str, Any] = {name: getattr(self, name)[:n] for name in self.ARRAYS}
        return Result(**kw, joint_names=self.joint_names, dt=self.dt)

    def arrays(self) -> dict[str, Any]:
        """The per-tick arrays by name (the content of ``log.npz``, without ``joint_names``)."""
        return {name: getattr(self, name) for name in self.ARRAYS}

    def save(self, path: str | Path) -> None:
        """Write ``log.npz`` atomically (a temporary file renamed into place)."""
        write_log(Path(path), self.arrays(), self.joint_names, self.dt)


def find_segments(law: np.ndarray, t: np.ndarray, modes: list[Mode], forced: int) -> list[Segment]:
    """Split the run into maximal stretches of one active law."""
    if len(law) == 0:
        return []
    cuts = np.flatnonzero(np.diff(law)) + 1
    firsts = np.concatenate([[0], cuts])
    stops = np.concatenate([cuts, [len(law)]])
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    out = []
    for a, b in zip(firsts, stops, strict=True):
        k = int(law[a])
        end = float(t[b]) if b < len(t) else float(t[b - 1]) + dt
        out.append(Segment(k, modes[k], float(t[a]), end, int(a), int(b), k == forced))
    return out
