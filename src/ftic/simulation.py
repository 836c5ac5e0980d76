"""The fixed-step closed loop and the :class:`Result` it returns.

For each control tick ``t_k = k·dt``:

1. ``f_h(t_k)`` from the timeline's force signal; ``τ_h = J(q)ᵀ f_h`` on the *true* kinematics;
2. the supervisor picks the law (timeline, or the latched stop if ``‖f_h‖ ≥ R``);
3. ``τ = controller.step(…)``;
4. the plant integrates the true model under ``τ + τ_h``, held over the tick, with substeps;
5. one row of the log.

The errors of Figs. 2–3 (``e_im``, ``e_p``) are computed after the loop, vectorised per segment,
from the logged state and the plant's acceleration at each tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .control import ActiveInteraction, Mode, MultiModalController, PassiveTracking
from .dynamics import InteractionJacobian, Plant
from .errors import RunInterrupted, SimulationDiverged
from .files import write_atomic  # noqa: F401 - re-exported (viz)
from .logfile import write_log
from .signals import Signal

#: A state with ``‖q̇‖² ≥ V_LIMIT`` [rad²/s²] counts as diverged.
V_LIMIT = 1e8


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
        phi: continuity term in joint-torque units ``M0 ϕ`` [N·m], ``(N, nv)``.
        e_im: impedance error of Fig. 2, NaN outside AIM, ``(N, nv)``.
        e_p: PIM tracking error ``q̄_r − q`` [rad], NaN outside PIM, ``(N, nv)``.
        q_ref: position reference of the active law (AIM ``q_r``, PIM ``q̄_r``; NaN in SSM),
            ``(N, nv)``.
        saturated: joints whose torque was clamped at its effort limit, ``(N, nv)`` booleans.
        joint_names: names of the ``nv`` joints.
        segments: the stretches of the run, in order.
        dt: control period [s].
        complete: ``False`` if the run stopped early (divergence).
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


def simulate(
    controller: MultiModalController,
    plant: Plant,
    interaction: InteractionJacobian,
    force: Signal,
    duration: float,
    progress: Callable[[float], None] | None = None,
    on_frame: Callable[[float, np.ndarray, np.ndarray, int, np.ndarray], object] | None = None,
    frame_every: int = 1,
    on_chunk: Callable[[dict[str, np.ndarray]], object] | None = None,
    chunk_every: int = 1000,
) -> Result:
    """Run the closed loop from the plant's current state for ``duration`` [s].

    Args:
        controller: the controller; its ``dt`` is the control period.
        plant: the true arm, with its initial state set.
        interaction: maps ``f_h`` to ``τ_h`` on the true kinematics.
        force: ``f_h(t)`` in the world frame (dimension 3 or 6).
        duration: simulated time [s].
        progress: called with the fraction done, about 20 times a run.
        on_frame: called every ``frame_every`` ticks, after the tick, with
            ``(t, q, f_h, mode, q_ref)`` (a live viewer); the loop does not wait otherwise.
        frame_every: ticks between two ``on_frame`` calls.
        on_chunk: called every ``chunk_every`` ticks with the rows logged since the last call
            (``t``, ``law``, ``q``, ``v``, ``a``, ``tau``, ``tau_h``, ``f_h``, ``r``, ``phi``,
            ``q_ref``), so a run killed outright still leaves its log up to the last chunk
            (:class:`ftic.logfile.ChunkWriter`).
        chunk_every: ticks per chunk.

    Raises:
        SimulationDiverged: the state became non-finite or ``‖q̇‖² ≥ V_LIMIT``; its ``result``
            holds the run up to the bad tick.
        RunInterrupted: a ``KeyboardInterrupt`` (Ctrl-C) arrived during the loop; its
            ``result`` holds the ticks done before it.
    """
    dt = controller.dt
    N = tick_count(duration, dt)
    nv, nq = plant.model.nv, plant.model.nq
    t = np.arange(N) * dt
    with np.errstate(all="ignore"):  # a huge force is the run's business (it diverges)
        f_all = force(t)[0]
        f_norm = np.linalg.norm(f_all[:, :3], axis=1)
    log: dict[str, Any] = {
        name: np.full((N, nq if name == "q" else nv), np.nan)
        for name in ("q", "v", "a", "tau", "tau_h", "r", "phi", "q_ref")
    }
    law = np.zeros(N, dtype=np.int64)
    saturated = np.zeros((N, nv), dtype=bool)
    clamps = controller.effort_limit is not None  # else nothing is ever clamped
    lq, lv, la, ltau, ltau_h, lr, lphi, lref = (
        log[k] for k in ("q", "v", "a", "tau", "tau_h", "r", "phi", "q_ref")
    )
    every = max(N // 20, 1)
    n_done = N
    interrupt: KeyboardInterrupt | None = None
    k = 0
    try:
        with np.errstate(all="ignore"):  # a diverging state is caught below, not warned about
            for k in range(N):
                tk = float(t[k])
                q, v = plant.q, plant.v
                vv = float(v @ v)
                if not vv < V_LIMIT:
                    n_done = k
                    break
                tau_h = interaction.torque(q, f_all[k])
                tau = controller.step(tk, q, v, tau_h, force_norm=float(f_norm[k]))
                plant.step(tau + tau_h, dt)
                lq[k], lv[k], la[k] = q, v, plant.a
                ltau[k], ltau_h[k] = tau, tau_h
                current = controller.law
                lr[k], lphi[k], lref[k] = current.r, controller.tau_phi, current.q_ref
                law[k] = controller.active
                if clamps:
                    saturated[k] = controller.saturated
                if progress is not None and k % every == 0:
                    progress(k / N)
                if on_frame is not None and k % frame_every == 0:
                    on_frame(tk, lq[k], f_all[k], int(current.mode), lref[k])
                if on_chunk is not None and (k + 1) % chunk_every == 0:
                    rows = slice(k + 1 - chunk_every, k + 1)
                    on_chunk(
                        {
                            "t": t[rows],
                            "law": law[rows],
                            "f_h": f_all[rows],
                            "saturated": saturated[rows],
                            **{name: log[name][rows] for name in log},
                        }
                    )
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM as the CLI maps it: keep the log
        interrupt, n_done = exc, k  # row k may be half written: it is dropped
    modes = [lw.mode for lw in controller.laws]
    result = Result(
        t=t,
        mode=np.array([int(m) for m in modes])[law],
        law=law,
        **log,
        f_h=f_all,
        e_im=np.full((N, nv), np.nan),
        e_p=np.full((N, nv), np.nan),
        joint_names=list(plant.model.names)[1:],
        dt=dt,
        saturated=saturated,
    )
    if n_done < N:
        result = result.truncated(n_done)
        result.complete = False
    forced = controller.supervisor.stop
    result.segments = find_segments(result.law, result.t, modes, forced)
    fill_errors(result, controller)
    if progress is not None:
        progress(1.0)
    if not result.complete:
        bad = n_done  # the state at this tick is the first bad one; the last law ran before it
        mode = modes[int(law[bad - 1])] if bad > 0 else modes[0]
        if interrupt is not None:
            raise RunInterrupted(float(t[bad]), mode.name, result, interrupt) from None
        raise SimulationDiverged(float(t[bad]), mode.name, result)
    return result


def fill_errors(result: Result, controller: MultiModalController) -> None:
    """Compute ``e_im`` (AIM) and ``e_p`` (PIM) per segment from the log, vectorised.

    Position differences are taken in angle coordinates and, on continuous joints, wrapped to
    (−π, π], as the laws take them.
    """
    angles = controller.angles

    def minus(ref: np.ndarray, q: np.ndarray) -> np.ndarray:
        if angles is None:
            return ref - q
        return angles.wrap(ref - angles.to_angles(q))

    for seg in result.segments:
        sl = slice(seg.first, seg.stop)
        lw = controller.laws[seg.law]
        t, q, v, a = result.t[sl], result.q[sl], result.v[sl], result.a[sl]
        if isinstance(lw, ActiveInteraction):
            qd, vd, ad = lw.q_d(t)
            adm = lw.admittance
            result.e_im[sl] = (
                (ad - a) @ adm.M_d.T
                + (vd - v) @ adm.B_d.T
                + minus(qd, q) @ adm.K_d.T
                - adm.sigma * result.tau_h[sl]
            )
        elif isinstance(lw, PassiveTracking):
            result.e_p[sl] = minus(lw.trajectory(t)[0], q)
