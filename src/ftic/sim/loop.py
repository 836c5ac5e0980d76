"""The fixed-step closed loop; it returns a :class:`~ftic.sim.result.Result`.

For each control tick ``t_k = k·dt``:

1. ``f_h(t_k)`` from the timeline's force signal; ``τ_h = J(q)ᵀ f_h`` on the *true* kinematics;
2. the supervisor picks the law (timeline, or the latched stop if ``‖f_h‖ ≥ R``):
   ``controller.choose(…)``;
3. ``τ = controller.command(…)``, the rest of ``controller.step``;
4. the plant integrates the true model under ``τ + τ_h``, held over the tick, with substeps;
5. one row of the log.

Steps 1–5 are the components' own calls (:class:`_Tick`); on the ticks that allow it they run
written out around their Pinocchio calls (:func:`_fused`), with the same numbers to the bit.

The errors of Figs. 2–3 (``e_im``, ``e_p``) are computed after the loop, vectorised per segment,
from the logged state and the plant's acceleration at each tick.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ftic.control import ActiveInteraction, Mode, MultiModalController, PassiveTracking
from ftic.control.multimodal import compose
from ftic.errors import RunInterrupted, SimulationDiverged
from ftic.jit import bound, kernel
from ftic.scenario.signals import Signal
from ftic.sim.plant import (
    A1,
    DQ,
    QS,
    QT,
    TAU,
    TAU_H,
    US,
    VS,
    InteractionJacobian,
    Plant,
    Q,
    V,
    hold,
    rk4_stage,
    transpose_times,
)
from ftic.sim.result import Result, Segment, find_segments, tick_count

__all__ = ["Result", "Segment", "find_segments", "simulate", "tick_count"]  # Result's home: .result

#: A state with ``‖q̇‖² ≥ V_LIMIT`` [rad²/s²] counts as diverged.
V_LIMIT = 1e8


#: Per-tick float arrays of the log other than ``t`` and ``f_h``: ``q`` has ``nq`` columns, the
#: others ``nv``. In the loop they are column blocks of one ``(rows, nq + 7·nv)`` buffer, in
#: this order, that :func:`record` fills.
_STATE = ("q", "v", "a", "tau", "tau_h", "r", "phi", "q_ref")


@kernel
def _put(rows: np.ndarray, j: int, column: int, x: np.ndarray) -> int:
    for i in range(x.size):
        rows[j, column + i] = x[i]
    return column + x.size


@kernel
def record(rows: np.ndarray, j: int, q: np.ndarray, v: np.ndarray, a: np.ndarray,
           tau: np.ndarray, tau_h: np.ndarray, r: np.ndarray, phi: np.ndarray,
           q_ref: np.ndarray, v_next: np.ndarray) -> float:  # fmt: skip
    """Write one tick's row of the log (the arrays of :data:`_STATE`, in order) into row ``j``
    of ``rows``; return ``‖v_next‖²``, the next state's, for the divergence check."""
    c = _put(rows, j, 0, q)
    c = _put(rows, j, c, v)
    c = _put(rows, j, c, a)
    c = _put(rows, j, c, tau)
    c = _put(rows, j, c, tau_h)
    c = _put(rows, j, c, r)
    c = _put(rows, j, c, phi)
    _put(rows, j, c, q_ref)
    s = 0.0
    for i in range(v_next.size):
        s += v_next[i] * v_next[i]
    return s


@kernel
def torque_and_hold_on(tau: np.ndarray, a: np.ndarray, table: np.ndarray, sta: np.ndarray,
                       saturated: np.ndarray, Qt: np.ndarray, X: np.ndarray) -> None:  # fmt: skip
    """:func:`~ftic.control.multimodal.compose` (the controller's torque), then
    :func:`~ftic.sim.plant.hold` (the plant's start of the tick under ``τ + τ_h``): one call on
    the plant's :attr:`~ftic.sim.plant.Plant.tables`, whose rows :data:`~ftic.sim.plant.V` and
    :data:`~ftic.sim.plant.TAU_H` hold ``q̇`` and ``τ_h`` (the loop writes ``τ_h`` there)."""
    compose(tau, X[TAU_H], X[V], a, table, sta, saturated)
    hold(Qt, X, tau, X[TAU_H])


@kernel
def torque_and_hold(tau: np.ndarray, a: np.ndarray, table: np.ndarray, sta: np.ndarray,
                    saturated: np.ndarray, T: np.ndarray) -> None:  # fmt: skip
    """:func:`torque_and_hold_on` on the plant's :attr:`~ftic.sim.plant.Plant.table` ``T`` (a
    vector space: both tables in one array, one argument less to pass)."""
    torque_and_hold_on(tau, a, table, sta, saturated, T[QT:], T[:QT])


@kernel
def stage_on(stage: int, h: float, T: np.ndarray, a: np.ndarray) -> None:
    """:func:`~ftic.sim.plant.rk4_stage` on the plant's :attr:`~ftic.sim.plant.Plant.table`."""
    rk4_stage(stage, h, T[QT:], T[:QT], a)


@kernel
def record_and_finish_on(rows: np.ndarray, j: int, Qt: np.ndarray, X: np.ndarray,
                         r: np.ndarray, phi: np.ndarray, q_ref: np.ndarray, h: float,
                         a4: np.ndarray, k: int, laws: np.ndarray, saturated: np.ndarray,
                         clamped: np.ndarray) -> float:  # fmt: skip
    """:func:`record` of the tick (its state, first acceleration and torques still rows of the
    plant's :attr:`~ftic.sim.plant.Plant.tables`) with its law ``k`` and its ``saturated``
    joints (into row ``j`` of ``laws`` and ``clamped``), then the plant's last RK4 stage
    (:func:`~ftic.sim.plant.rk4_stage` 4; off a vector space the loop then integrates ``q``):
    one call; returns the new ``‖q̇‖²``."""
    record(rows, j, Qt[Q], X[V], X[A1], X[TAU], X[TAU_H], r, phi, q_ref, X[V])
    laws[j] = k
    for i in range(saturated.size):
        clamped[j, i] = saturated[i]
    rk4_stage(4, h, Qt, X, a4)
    s = 0.0
    for i in range(X.shape[1]):
        s += X[V, i] * X[V, i]
    return s


@kernel
def record_and_finish(rows: np.ndarray, j: int, T: np.ndarray, r: np.ndarray, phi: np.ndarray,
                      q_ref: np.ndarray, h: float, a4: np.ndarray, k: int, laws: np.ndarray,
                      saturated: np.ndarray, clamped: np.ndarray) -> float:  # fmt: skip
    """:func:`record_and_finish_on` on the plant's :attr:`~ftic.sim.plant.Plant.table` ``T``."""
    return record_and_finish_on(rows, j, T[QT:], T[:QT], r, phi, q_ref, h, a4, k, laws,
                                saturated, clamped)  # fmt: skip


class _Tick:
    """One tick of the loop, through the components' own calls: ``τ_h`` (interaction),
    :meth:`~ftic.control.multimodal.MultiModalController.choose` and ``command``,
    :meth:`~ftic.sim.plant.Plant.step`, then :func:`record` of row ``j``; returns the new
    ``‖q̇‖²``."""

    def __init__(self, controller: MultiModalController, plant: Plant,
                 interaction: InteractionJacobian, rows: np.ndarray, laws: np.ndarray,
                 clamped: np.ndarray) -> None:  # fmt: skip
        self.controller, self.plant, self.interaction, self.rows = (
            controller,
            plant,
            interaction,
            rows,
        )
        self.laws, self.clamped = laws, clamped  # the log's law and saturated columns
        self.clamps = controller.effort_limit is not None  # else nothing is ever clamped
        self.dt = controller.dt
        self.q, self.v = plant.q, plant.v  # rows of the plant's tables, updated in place
        self.tau_h = plant.tau_h  # written here each tick, then held by the plant

    def __call__(self, t: float, j: int, f: np.ndarray, fn: float) -> float:
        self.interaction.torque(self.q, f, self.tau_h)
        return self.modular(self.controller.choose(t, fn), t, j, f)

    def modular(self, k: int, t: float, j: int, f: np.ndarray) -> float:
        controller, plant, tau_h = self.controller, self.plant, self.tau_h
        tau = controller.command(k, t, self.q, self.v, tau_h, f)
        plant.advance(tau, self.dt, tau_h)
        law = controller.law
        self.laws[j] = controller.active
        if self.clamps:
            self.clamped[j] = controller.saturated
        return record(self.rows, j, plant.q_start, plant.v_start, plant.a, tau, tau_h, law.r,
                      controller.tau_phi, law.q_ref, self.v)  # fmt: skip


def _fused(modular: _Tick) -> Callable[[float, int, np.ndarray, float], float]:
    """:class:`_Tick` with the calls of a steady tick written out, for a controller that is
    :attr:`~ftic.control.multimodal.MultiModalController.fusable` on a
    :attr:`~ftic.sim.plant.Plant.fusable` plant: the six Pinocchio calls (frame Jacobian, RNEA,
    four ABA) with six compiled calls between them and little else, where the components' own
    calls make about twice as many. Off a vector space (continuous joints) the laws take the
    joint angles (``AngleMap.to_angles``, as the controller does) and each RK4 stage's
    ``q ⊕ δ`` is Pinocchio's ``integrate``. A switch tick and a tick with ϕ go through
    :meth:`_Tick.modular`. The numbers are the same to the bit (``tests/sim/test_simulation.py``).

    Long by design: the two ticks (a vector space, a manifold) are written out whole, each a
    closure over local names, because every call or attribute lookup a tick saves is paid
    20,000 times a run; splitting them into functions would add those calls back.
    """
    controller, plant, interaction = modular.controller, modular.plant, modular.interaction
    rows, q, v, tau_h, h = modular.rows, modular.q, modular.v, modular.tau_h, modular.dt
    law_rows, clamped = modular.laws, modular.clamped
    Qt, X = plant.tables
    qs, vs, us, dq = Qt[QS], X[VS], X[US], X[DQ]
    table, saturated, tau_phi = controller.torque_table, controller.saturated, controller.tau_phi
    laws = controller.laws
    # the bound Pinocchio calls, unwrapped (a partial costs a call)
    rnea, (nominal, ndata) = controller.rnea.func, controller.rnea.args
    aba, (model, data) = plant.aba.func, plant.aba.args
    integrate, (true_model,) = plant.integrate.func, plant.integrate.args
    jacobian = interaction.frame_jacobian
    # compiled for the types these buffers always have (their own, and Pinocchio's results)
    tau = np.zeros(plant.model.nv)
    times = bound(transpose_times, jacobian(q), np.zeros(interaction.dim), tau)
    select, resolve = controller.supervisor.select, controller.resolve
    T = plant.table
    angles = controller.angles
    if (T is None) != (angles is not None):  # angles without continuous joints, or the reverse
        return modular
    if angles is not None:  # continuous joints: the laws see angles, q moves by integrate
        theta = np.zeros(plant.model.nv)
        to_angles = angles.to_angles
        plans_qx = [(law.on(theta, v, tau_h), law.sta_table, law.r, law.q_ref) for law in laws]
        start_qx = bound(torque_and_hold_on, tau, tau, table, laws[0].sta_table, saturated, Qt, X)
        stage_qx = plant.stage
        finish_qx = bound(record_and_finish_on, rows, 0, Qt, X, tau, tau, tau, 0.0, tau, 0,
                          law_rows, saturated, clamped)  # fmt: skip

        # The tick below, with the tables apart, the angles and integrate: written out twice
        # rather than branching on the layout at every tick (each branch is a cost per tick).
        def on_manifold(t: float, j: int, f: np.ndarray, fn: float) -> float:
            times(jacobian(q), f, tau_h)
            k = select(t, fn)
            if k != controller.steady_law:  # a switch, ϕ, a request: the components' calls
                return modular.modular(resolve(k), t, j, f)
            acceleration, sta, r, q_ref = plans_qx[k]
            to_angles(q, out=theta)
            a = acceleration(t)
            tau = rnea(nominal, ndata, q, v, a)
            start_qx(tau, a, table, sta, saturated, Qt, X)
            a1 = aba(model, data, q, v, us)
            stage_qx(1, h, Qt, X, a1)
            stage_qx(2, h, Qt, X, aba(model, data, integrate(true_model, q, dq), vs, us))
            stage_qx(3, h, Qt, X, aba(model, data, integrate(true_model, q, dq), vs, us))
            controller.tau, plant.a = tau, a1
            a4 = aba(model, data, integrate(true_model, q, dq), vs, us)
            vv = finish_qx(rows, j, Qt, X, r, tau_phi, q_ref, h, a4, k, law_rows, saturated,
                           clamped)  # fmt: skip
            q[:] = integrate(true_model, q, dq)
            return vv

        return on_manifold

    assert T is not None  # a vector space: both tables are one array
    start = bound(torque_and_hold, tau, tau, table, laws[0].sta_table, saturated, T)
    stage = bound(stage_on, 0, 0.0, T, tau)
    finish = bound(record_and_finish, rows, 0, T, tau, tau, tau, 0.0, tau, 0, law_rows,
                   saturated, clamped)  # fmt: skip
    # per law: its acceleration on the loop's buffers, its STA table, r and q_ref
    plans = [(law.on(q, v, tau_h), law.sta_table, law.r, law.q_ref) for law in laws]

    def tick(t: float, j: int, f: np.ndarray, fn: float) -> float:
        times(jacobian(q), f, tau_h)
        k = select(t, fn)
        if k != controller.steady_law:  # a switch, ϕ, a request: the components' calls
            return modular.modular(resolve(k), t, j, f)
        acceleration, sta, r, q_ref = plans[k]
        a = acceleration(t)
        tau = rnea(nominal, ndata, q, v, a)
        start(tau, a, table, sta, saturated, T)
        a1 = aba(model, data, q, v, us)
        stage(1, h, T, a1)
        stage(2, h, T, aba(model, data, qs, vs, us))
        stage(3, h, T, aba(model, data, qs, vs, us))
        controller.tau, plant.a = tau, a1
        return finish(rows, j, T, r, tau_phi, q_ref, h, aba(model, data, qs, vs, us), k,
                      law_rows, saturated, clamped)  # fmt: skip

    return tick


#: Bins of ticks of the envelope a long run keeps for its figures (:class:`_Store`).
ENVELOPE_BINS = 10_000
#: Frames per simulated second a long run keeps for its replay page (as the page draws).
REPLAY_FPS = 30.0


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
    keep_bytes: float | None = None,
) -> Result:
    """Run the closed loop from the plant's current state for ``duration`` [s].

    The loop writes its rows into a buffer of ``chunk_every`` rows; each time it fills (and at
    the end) the rows are completed (``mode``, ``e_im``, ``e_p``), handed to ``on_chunk`` and
    kept in the returned :class:`Result` as ``keep_bytes`` says, so memory need not grow with
    the run's length.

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
        on_chunk: called with each block of rows, every array of :attr:`Result.ARRAYS`: every
            ``chunk_every`` ticks during the run and once with the rest at its end (also when it
            diverges or is interrupted). The arrays are a buffer reused for the next block:
            write or reduce them, copy what you keep (:class:`ftic.sim.logfile.ChunkWriter`,
            :class:`ftic.analysis.metrics.SegmentAccumulator`).
        chunk_every: ticks per block.
        keep_bytes: ``None``: the result keeps every row. A number: it keeps every row while
            they take at most about this many bytes; past that, only an envelope of
            :data:`ENVELOPE_BINS` bins (each bin's minimum and maximum row, for figures; bins
            never straddle a switch) and :attr:`Result.frames` for a replay — the full rows
            then go only to ``on_chunk``.

    Raises:
        SimulationDiverged: the state became non-finite or ``‖q̇‖² ≥ V_LIMIT``; its ``result``
            holds the run up to the bad tick.
        RunInterrupted: a ``KeyboardInterrupt`` (Ctrl-C) arrived during the loop; its
            ``result`` holds the ticks done before it.
    """
    dt = controller.dt
    N = tick_count(duration, dt)
    blocks = _Blocks(controller, plant, force, N, chunk_every, on_chunk, keep_bytes)
    n_done, pending, interrupt = _loop(
        controller, plant, interaction, blocks, N, progress, on_frame, max(int(frame_every), 1)
    )
    if pending:
        with np.errstate(all="ignore"):  # the rows of a run that blew up are inf: no warnings
            blocks.emit(pending)
    result = blocks.store.result(list(plant.model.names)[1:], controller.supervisor.stop)
    result.complete = n_done == N
    if progress is not None:
        progress(1.0)
    if not result.complete:
        bad = n_done  # the state at this tick is the first bad one; the last law ran before it
        last = result.segments[-1].law if result.segments else 0
        mode = blocks.modes[last]
        if interrupt is not None:
            raise RunInterrupted(bad * dt, mode.name, result, interrupt) from None
        raise SimulationDiverged(bad * dt, mode.name, result)
    return result


def _loop(
    controller: MultiModalController,
    plant: Plant,
    interaction: InteractionJacobian,
    blocks: _Blocks,
    N: int,
    progress: Callable[[float], None] | None,
    on_frame: Callable[[float, np.ndarray, np.ndarray, int, np.ndarray], object] | None,
    frame_every: int,
) -> tuple[int, int, KeyboardInterrupt | None]:
    """The fixed-step loop of :func:`simulate` over ``N`` ticks, its rows into ``blocks``:
    the ticks done, the rows of the last block not yet handed on, and the interrupt that ended
    it (``None``: it ran to the end or diverged)."""
    size = blocks.size
    lq, lref = blocks.buf["q"], blocks.buf["q_ref"]
    every = max(N // 20, 1)
    n_done, interrupt = N, None
    base = 0  # tick of the buffer's first row
    pending = 0  # rows of the buffer complete and not yet handed on
    f_rows, fn_chunk, t_chunk = blocks.forces(0)
    k = 0
    # the next tick that reports progress or a frame (past the end: none)
    report = 0 if progress is not None else N
    frame = 0 if on_frame is not None else N
    mark = min(report, frame)
    try:
        with np.errstate(all="ignore"):  # a diverging state is caught below, not warned about
            law, saturated = blocks.buf["law"], blocks.buf["saturated"]
            modular = _Tick(controller, plant, interaction, blocks.state, law, saturated)
            fused = controller.fusable and plant.fusable
            tick: Callable[[float, int, np.ndarray, float], float] = (
                _fused(modular) if fused else modular
            )
            v = plant.v  # the state's row, updated in place by plant.step
            vv = float(v @ v)  # ‖q̇‖² of the state at the tick about to run
            for k in range(N):
                j = k - base
                if j == size:
                    blocks.emit(size)
                    base, j, pending = k, 0, 0
                    f_rows, fn_chunk, t_chunk = blocks.forces(k)
                if not vv < V_LIMIT:
                    n_done = k
                    break
                vv = tick(t_chunk[j], j, f_rows[j], fn_chunk[j])
                pending = j + 1
                if k == mark:
                    if k == report:
                        assert progress is not None  # else report is past the end
                        progress(k / N)
                        report += every
                    if k == frame:
                        assert on_frame is not None  # else frame is past the end
                        law_mode = int(controller.law.mode)
                        on_frame(t_chunk[j], lq[j], f_rows[j], law_mode, lref[j])
                        frame += frame_every
                    mark = min(report, frame)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM as the CLI maps it: keep the log
        interrupt, n_done = exc, base + pending  # a half-written row is dropped
    return n_done, pending, interrupt


class _Blocks:
    """The loop's rows, a block of ``chunk_every`` at a time: the buffer the tick writes, the
    block's forces, and where a full block goes (``on_chunk``, and the :class:`_Store` the
    result is made of)."""

    def __init__(
        self,
        controller: MultiModalController,
        plant: Plant,
        force: Signal,
        N: int,
        chunk_every: int,
        on_chunk: Callable[[dict[str, np.ndarray]], object] | None,
        keep_bytes: float | None,
    ) -> None:
        self.controller, self.force, self.N, self.on_chunk = controller, force, N, on_chunk
        self.dt = dt = controller.dt
        nv, nq = plant.model.nv, plant.model.nq
        self.size = size = max(1, min(int(chunk_every), N))
        #: the _STATE blocks, which record() fills
        self.state = state = np.full((size, nq + 7 * nv), np.nan)
        edges = np.cumsum([0, nq] + [nv] * 7)
        self.buf: dict[str, np.ndarray] = {
            "t": np.zeros(size),
            "law": np.zeros(size, dtype=np.int64),
            "f_h": np.zeros((size, force.dim)),
            "saturated": np.zeros((size, nv), dtype=bool),
            **{name: state[:, edges[i] : edges[i + 1]] for i, name in enumerate(_STATE)},
        }
        self.modes = [lw.mode for lw in controller.laws]
        row_bytes = sum(a[:1].nbytes for a in self.buf.values()) + 3 * 8 * nv  # mode, e_im, e_p
        self.store = _Store(N, dt, self.modes, keep_bytes is None or N * row_bytes <= keep_bytes)
        self.base = 0  # tick of the buffer's first row
        self.f_chunk = np.zeros((0, force.dim))
        self.handed = {"chunk": 0, "store": 0}  # ticks handed to on_chunk and to the store

    def forces(self, first: int) -> tuple[list[np.ndarray], list[float], list[float]]:
        """Start the block at tick ``first``: its ``f_h`` rows (a list of its rows), ``‖f_h‖``
        and the tick times (lists of Python floats: ``(first + i)·dt`` as the loop would
        compute it)."""
        self.base = first
        t = (first + np.arange(min(self.size, self.N - first))) * self.dt
        with np.errstate(all="ignore"):  # a huge force is the run's business (it diverges)
            f = np.asarray(self.force(t)[0], dtype=float)
            self.f_chunk = f
            return list(f), np.linalg.norm(f[:, :3], axis=1).tolist(), t.tolist()

    def emit(self, n: int) -> None:
        """Complete the block's first ``n`` rows and hand them on. Each step is done once per
        block, even if an interrupt lands inside it and the block is emitted again after the
        loop."""
        buf, base, handed = self.buf, self.base, self.handed
        buf["t"][:n] = (base + np.arange(n)) * self.dt
        buf["f_h"][:n] = self.f_chunk[:n]
        rows = {name: a[:n] for name, a in buf.items()}
        complete_rows(rows, self.controller, self.modes)
        if handed["chunk"] < base + n:
            if self.on_chunk is not None:
                self.on_chunk(rows)
            handed["chunk"] = base + n
        if handed["store"] < base + n:
            self.store.add(base, rows)
            handed["store"] = base + n


class _Store:
    """What a run keeps of its rows for the :class:`Result`: all of them, or (``full=False``)
    an envelope for figures and frames for a replay, plus its segments."""

    def __init__(self, N: int, dt: float, modes: list[Mode], full: bool) -> None:
        self.dt, self.modes, self.full = dt, modes, full
        self.ticks = 0
        self.segments: list[list[int]] = []  # [law, first, stop]
        self.parts: list[dict[str, np.ndarray]] = []
        self.frames: list[dict[str, np.ndarray]] = []
        self.bin = max(1, -(-N // ENVELOPE_BINS))
        self.stride = max(1, int(1.0 / (REPLAY_FPS * dt) + 1e-9))

    def add(self, base: int, rows: dict[str, np.ndarray]) -> None:
        law = rows["law"]
        n = len(law)
        cuts = np.flatnonzero(np.diff(law)) + 1
        for a, b in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [n]]), strict=True):
            k = int(law[a])
            if self.segments and self.segments[-1][0] == k and self.segments[-1][2] == base + a:
                self.segments[-1][2] = base + b
            else:
                self.segments.append([k, base + int(a), base + int(b)])
        self.ticks = base + n
        if self.full:
            self.parts.append({name: a.copy() for name, a in rows.items()})
            return
        picks = np.flatnonzero((base + np.arange(n)) % self.stride == 0)
        self.frames.append({k: rows[k][picks] for k in ("t", "q", "f_h", "mode", "q_ref")})
        # bins of self.bin ticks, cut at switches and at this block's ends
        edges = np.union1d(np.arange(-(base % self.bin), n, self.bin).clip(0), cuts)
        starts = np.unique(np.concatenate([[0], edges[edges < n]]))
        stops = np.concatenate([starts[1:], [n]])
        env: dict[str, np.ndarray] = {}
        for name, a in rows.items():
            if name in ("t", "law", "mode"):
                first, last = a[starts], a[stops - 1]
                env[name] = np.stack([first, last], axis=1).reshape(-1)
            else:
                lo = np.minimum.reduceat(a, starts, axis=0)
                hi = np.maximum.reduceat(a, starts, axis=0)
                env[name] = np.stack([lo, hi], axis=1).reshape(-1, *a.shape[1:])
        self.parts.append(env)

    def result(self, joint_names: list[str], forced: int) -> Result:
        def joined(parts: list[dict[str, np.ndarray]], name: str) -> np.ndarray:
            return np.concatenate([p[name] for p in parts]) if parts else np.zeros(0)

        kw: dict[str, Any] = {name: joined(self.parts, name) for name in Result.ARRAYS}
        dt, ticks = self.dt, self.ticks
        segments = [  # the end of the last one is its last tick + dt, as find_segments has it
            Segment(
                k,
                self.modes[k],
                a * dt,
                b * dt if b < ticks else (b - 1) * dt + dt,
                a,
                b,
                k == forced,
            )
            for k, a, b in self.segments
        ]
        result = Result(**kw, joint_names=joint_names, dt=dt, segments=segments)
        result.ticks = self.ticks
        if not self.full:
            result.bin = self.bin
            result.frames = (
                {k: joined(self.frames, k) for k in self.frames[0]} if self.frames else {}
            )
        return result


def complete_rows(
    rows: dict[str, np.ndarray], controller: MultiModalController, modes: list[Mode]
) -> None:
    """Add ``mode``, ``e_im`` (AIM) and ``e_p`` (PIM) to a block of logged rows, in place.

    Position differences are taken in angle coordinates and, on continuous joints, wrapped to
    (−π, π], as the laws take them.
    """
    angles = controller.angles
    law, t, q = rows["law"], rows["t"], rows["q"]
    codes = np.array([int(m) for m in modes])
    rows["mode"] = codes[law]
    n, nv = rows["v"].shape
    e_im, e_p = np.full((n, nv), np.nan), np.full((n, nv), np.nan)

    def minus(ref: np.ndarray, q: np.ndarray) -> np.ndarray:
        if angles is None:
            return ref - q
        return angles.wrap(ref - angles.to_angles(q))

    components = getattr(controller, "admittance_components", None)
    drive = rows["tau_h"] if components is None else rows["f_h"][:, components]
    for k in np.unique(law):
        sel = law == k
        lw = controller.laws[int(k)]
        if isinstance(lw, ActiveInteraction):
            qd, vd, ad = lw.q_d(t[sel])
            adm = lw.admittance
            e_im[sel] = (
                (ad - rows["a"][sel]) @ adm.M_d.T
                + (vd - rows["v"][sel]) @ adm.B_d.T
                + minus(qd, q[sel]) @ adm.K_d.T
                - adm.sigma * drive[sel]
            )
        elif isinstance(lw, PassiveTracking):
            e_p[sel] = minus(lw.trajectory(t[sel])[0], q[sel])
    rows["e_im"], rows["e_p"] = e_im, e_p
