"""The multi-modal controller, eq. (11): mode law + continuity term ϕ → joint torque.

The paper's control input ``τ = S + ϕ`` of eq. (11) is an acceleration
(``docs/paper-notes.md`` §1). With ``a`` the active mode law's acceleration
(:mod:`ftic.control.modes`) the joint torque is one call of RNEA on the nominal model::

    τ_joint = M0(q)(a + ϕ) + C0(q, q̇) q̇ + G0(q) − τ_h = rnea(nominal, q, q̇, a + ϕ) − τ_h

**Continuity.** At a switch at tick ``k`` the paper resets ``ϕ(t_k) = S(t_k⁻) − S(t_k)``
(eq. (17)). We take ``S(t_k⁻)`` to be the command actually applied over the previous tick,
including its own ϕ and the ``−τ_h`` feed-through, and solve

    M0(q_k)·ϕ(t_k) = τ_{k−1} − τ_S,k ,   τ_S,k = rnea(nominal, q_k, q̇_k, a_k) − τ_h,k

so the torque at the switch tick equals the previous tick's exactly, even when the human force
jumps at the same instant (``docs/paper-notes.md`` §3) or a switch comes before ϕ has
settled. This equals the paper's reset when ϕ had settled and S varies continuously; it needs
no left limit of the force, so it works in a real control loop.

With ``absorb="feedback"`` (``controller.phi.absorb``) ϕ takes over only the feedback part,
``M0·ϕ(t_k) = (τ_{k−1} + τ_h,k−1) − (τ_S,k + τ_h,k)``: the ``−τ_h`` feed-through follows the
force at once, so the joint torque steps by the force's jump while the net torque on the arm,
``τ + τ_h``, stays continuous; the old mode's feed-through no longer lingers while ϕ settles.

**Integral hand-over** (``handover``, ``controller.<mode>.handover``, an extension; the paper
restarts the integrals of (13)–(15) at zero). Closing (11) on the plant gives
``q̈ = a + ϕ + δ``, with ``δ`` all the nominal model gets wrong. On a sliding surface of a
tracking law, ``ṙ = −(l1|r|^½ sgn r + l2 r + z) − ϕ − δ`` (eqs. (13)–(14), (18)–(19) with
``ρ = −z − δ``); in the stop, ``r = q̇`` and ``ṙ = −(l1|r|^½ sgn r + l2 r + z) + ϕ + δ``
(eq. (15)). So the integral converges to the same plant quantity in every law, entering the
acceleration as ``σ·z`` with ``σ = +1`` for (13)–(14) and ``σ = −1`` for (15)
(:attr:`~ftic.control.modes.ModeLaw.sign`): ``σ z → −δ``. ``δ`` is continuous across a switch
(``a + ϕ`` is, by the reset below, and ``q, q̇`` are), so on entry to a mode in ``handover`` the
new integral starts at ``z_new = σ_new σ_old z_old``
(:func:`~ftic.control.super_twisting.hand_over`) instead of 0: the new law's command already
holds the learned compensation (mostly the gravity mismatch), ϕ carries only the rest of the
jump, and nothing has to be learned again while ϕ fades open loop.

**Force ramp** (``force_ramp``, ``controller.phi.force_ramp``, an extension). The reset's jump
``τ_{k−1} − τ_S,k`` holds the feed-through's jump ``Δτ_h = τ_h,k − τ_h,k−1``; in ϕ it keeps the
old mode's ``−τ_h`` acting for ϕ's whole transition while the new force acts, an uncompensated
push of impulse ``≈ Δτ_h·T/2`` over ϕ's settling time ``T``. With ``force_ramp = T_r > 0`` it is
taken out of ϕ and carried as a torque on a linear ramp of ``N = round(T_r/h)`` ticks::

    M0(q_k) ϕ(t_k) = τ_{k−1} − τ_S,k − ρ_k ,   τ_ramp(t_{k+j}) = (1 − j/N) ρ_k ,  j = 0 … N

with ``ρ_k = Δτ_h`` plus what an earlier ramp still carried at ``k − 1``. The torque at the
switch tick still equals the previous tick's; it then moves by ``ρ_k/N`` a tick. For a given
largest step a tick, the linear ramp is the one with the smallest impulse (``ρ_k T_r/2``): the
part still carried can fall no faster than that step. ``force_ramp = 0``: ``Δτ_h`` stays in ϕ,
eq. (17) as printed. With ``absorb="feedback"`` there is no force part in ϕ to ramp.

**Continuous joints** (``nq ≠ nv``, an extension). With an
:class:`~ftic.robot.angles.AngleMap` the controller converts ``q`` to joint angles once per
tick for the laws (their position errors are wrapped, :mod:`ftic.control.modes`) and gives the
configuration ``q`` unchanged to RNEA and CRBA.

**Effort saturation with anti-windup** (an extension; the paper has no actuator limits). With
``effort_limit`` the returned torque is ``τ = clip(τ_joint, −τ_max, τ_max)``, the torque the
actuators apply (the plant adds ``τ_h``; that is not clamped). The continuity reset above uses
this applied ``τ_{k−1}``. Anti-windup by *conditional integration* of the super-twisting integral
``z`` (eqs. (13)–(15)): on a tick where joint ``j`` is clamped with excess
``x_j = τ_joint,j − τ_j ≠ 0``, the active law's increment ``Δz_j`` of that tick is dropped when
``Δz_j·x_j > 0`` (it would push the torque further past the limit; ``z_j`` enters ``τ_j``
through ``M0_jj > 0``) and kept otherwise, so ``z`` can always integrate back out of saturation.
Unclamped joints integrate as in the paper.

**Choosing the law from your own loop.** Each tick the supervisor chooses the law
(:class:`~ftic.control.supervisor.Supervisor`: the timeline;
:class:`~ftic.control.supervisor.IntentionSupervisor`:
the human force). Two ways to choose it yourself, e.g. on a button:

* :meth:`MultiModalController.request` (a law index or a :class:`~ftic.control.modes.Mode`):
  used from the next :meth:`~MultiModalController.step` on instead of the supervisor's choice,
  until ``request(None)``; the supervisor is still asked every tick, so ``‖f_h‖ ≥ R`` still forces
  and latches the stop, which wins over any request until it is released
  (``controller.supervisor.release()``).
* ``step(..., law=k)``: this tick only, law ``k``, the supervisor not asked at all (no safety
  stop from ``R``): for loops that run their own supervision.

Every switch, however it comes, resets ϕ as above, so the torque stays continuous; each is
recorded in :attr:`MultiModalController.switches` (:class:`Switch`: time, laws, trigger, the
``M0 ϕ`` it started and ϕ's settling time).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ftic.control.continuity import Continuity
from ftic.control.inputs import checked_angles, checked_force, checked_vector, effort_limits
from ftic.control.modes import Mode, ModeLaw
from ftic.control.super_twisting import Z_PREV, Z, hand_over
from ftic.control.supervisor import SupervisorBase
from ftic.jit import kernel
from ftic.robot.angles import AngleMap

#: Rows of the controller's torque table (``(6, nv)``, :func:`compose`): the friction ``D_c`` it
#: compensates (zero where none), the effort limit ``τ_max`` (``inf`` where none), the continuity
#: torque ``M0 ϕ`` plus the force ramp (zero while both are), 1.0 where the STA integral is held
#: while clamped, ``h·D_c`` where the compensation is implicit (zero otherwise), and the ``τ_h``
#: fed through at the last tick (written by :func:`compose`, read at a switch).
FRICTION, LIMIT, PHI, ANTI_WINDUP, IMPLICIT, HUMAN = range(6)


@kernel
def compose(
    tau: np.ndarray,
    tau_h: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    table: np.ndarray,
    sta: np.ndarray,
    saturated: np.ndarray,
) -> None:
    """The joint torque from the nominal RNEA of the law's acceleration ``a``, in place
    (eq. (11), module docstring), per joint::

        τ = rnea(q, q̇, a) − τ_h + D_c (q̇ + c·h·a) + M0 ϕ ,   then clamped to ±τ_max

    with ``D_c``, ``τ_max``, ``M0 ϕ`` and ``c·h·D_c`` (``c`` = 1 for implicit friction
    compensation, else 0) from the controller's ``table`` (rows :data:`FRICTION` …). On a
    clamped joint (``saturated``) with excess ``x = τ − clip(τ)``, the tick's increment
    of the STA integral (rows ``Z``, ``Z_PREV`` of the active law's term ``sta``) is undone where
    :data:`ANTI_WINDUP` is set and it has the sign of ``x``. ``τ_h`` is kept in row
    :data:`HUMAN` (the force ramp's left limit at a switch).
    """
    for i in range(tau.size):
        table[HUMAN, i] = tau_h[i]
        x = tau[i] - tau_h[i] + table[FRICTION, i] * v[i]
        if table[IMPLICIT, i] != 0.0:
            x += table[IMPLICIT, i] * a[i]
        x += table[PHI, i]
        limit = table[LIMIT, i]
        saturated[i] = abs(x) > limit
        if saturated[i]:
            excess = x - min(max(x, -limit), limit)
            x -= excess
            if table[ANTI_WINDUP, i] != 0.0 and (sta[Z, i] - sta[Z_PREV, i]) * excess > 0.0:
                sta[Z, i] = sta[Z_PREV, i]
        tau[i] = x


@dataclass(frozen=True)
class Switch:
    """One switch of the active law, as the controller made it.

    Attributes:
        t: time [s] of the first tick of the new law.
        previous: the law before (``-1``: the first tick).
        law: the law entered.
        mode: its mode (``None`` for a law that declares none).
        trigger: why (the supervisor's :attr:`~ftic.control.supervisor.SupervisorBase.trigger`,
            ``"request"`` for :meth:`MultiModalController.request`, ``"law="`` for ``step(law=)``).
        tau_phi: ``M0 ϕ(t)`` [N·m] the switch started, ``(nv,)`` (the torque jump ϕ absorbs).
        settling_time: time [s] ϕ takes to reach zero from the switch (eq. (17), exact).
    """

    t: float
    previous: int
    law: int
    mode: Mode | None
    trigger: str
    tau_phi: np.ndarray
    settling_time: float


#: The modes whose entry hands the super-twisting integral over by default: the stop, whose
#: literal restart at ``z = 0`` speeds the arm up (module docstring). A scenario's default too
#: (``controller.ssm.handover: integral``).
SAFE_HANDOVER: tuple[Mode, ...] = (Mode.SSM,)
#: The force ramp ``T_r`` [s] by default, a scenario's too (``controller.phi.force_ramp``).
SAFE_FORCE_RAMP = 0.01


class MultiModalController:
    """The paper's controller, usable from any fixed-rate loop.

    Args:
        nominal: the controller's model (``M0, C0, G0``); the controller owns its ``pin.Data``.
        laws: one law per timeline segment, plus the law for a force-triggered stop.
        continuity: the ϕ term (17).
        supervisor: chooses the law index at each tick.
        dt: control period [s]; :meth:`step` is to be called every ``dt``.
        angles: the joint-angle map of a model with continuous joints (``nq > nv``); required
            then. ``None`` or an identity map: ``q`` is the laws' vector, the paper's arithmetic.
        effort_limit: ``τ_max`` per joint [N·m or N], ``(nv,)`` or a scalar, ``> 0``; ``inf`` for
            no limit on a joint, ``None`` for none at all.
        anti_windup: conditional integration of ``z`` while clamped (module docstring);
            ``False`` only to show what windup does.
        absorb: ``"command"`` (ϕ takes over the whole previous command) or ``"feedback"`` (only
            its feedback part; module docstring).
        handover: the modes on whose entry the super-twisting integral ``z`` is handed over
            from the law before (module docstring); default the stop (:data:`SAFE_HANDOVER`,
            as a scenario's); empty: it restarts at 0, the paper's law, whose stop speeds the
            arm up.
        force_ramp: ``T_r`` [s], ``≥ 0``: the force's jump at a switch is carried on a linear
            ramp this long instead of in ϕ (module docstring); default
            :data:`SAFE_FORCE_RAMP`, as a scenario's; 0: in ϕ, the paper's law.
        stop_settle: the longest ϕ transition [s] on entry to the stop (module docstring);
            ``None``: as any other switch's.
        admittance_components: ``None``: AIM's admittance model (7) is driven by ``τ_h = Jᵀ f_h``
            (ours). Indices into ``f_h``, ``n`` of them: (7) is driven by those components of
            the force itself, the paper's literal reading (``docs/paper-notes.md`` §2); then
            :meth:`step` needs ``force``.
        friction: viscous friction the controller compensates, ``D_c q̇`` added to the torque
            (``(nv,)`` [N·m·s/rad], zero where it is not known), or ``None``: the paper's
            controller, for which friction is part of the disturbance. Not in the paper.
        implicit_friction: on these joints (``True``: all; or a per-joint mask) compensate
            ``D_c (q̇ + h·a)`` instead of ``D_c q̇`` (``h = dt``, ``a`` the law's acceleration):
            the damping at the velocity the tick is to reach, which is what a tick of
            ``(M + hD) v̇ = τ − … − D q̇`` needs to realise ``a``, and stays right on joints whose
            damping acts within a tick (``h·λ ≫ 1``), where ``D_c q̇`` does not.

    Attributes:
        saturated: ``(nv,)`` bool, the joints clamped at the last :meth:`step` (a buffer
            rewritten every tick; copy it to keep it).
        tau: the torque returned by the last :meth:`step` (after clamping).

    Raises:
        ValueError: ``nq ≠ nv`` without ``angles``, an ``angles`` map of the wrong size, or an
            effort limit that is not ``> 0`` (NaN included) or of the wrong shape.

    Bad samples (:meth:`step`, the API for a real loop): a NaN or infinite value in ``t``,
    ``q``, ``v``, ``tau_h`` or ``force``, or an array of the wrong shape or a non-real dtype,
    raises :class:`ValueError` naming the input, before any state is touched, so one bad
    sample never poisons ϕ, the super-twisting integrals or the supervisor: the next clean
    sample gets a finite torque as if the bad one never came (hold or stop the arm on the
    exception yourself). A NaN or infinite ``force_norm`` is fail-safe instead: it counts as
    ``‖f_h‖ = +∞``, which latches the stop whatever ``R`` (a failed force sensor stops the
    arm; unless ``law=`` bypasses the supervisor). :meth:`choose` and :meth:`command`, the
    simulator's halves of :meth:`step`, check nothing.

    Example:
        >>> tau = controller.step(t, q, v, tau_h, force_norm=np.linalg.norm(f_h))
    """

    def __init__(
        self,
        nominal: pin.Model,
        laws: Sequence[ModeLaw],
        continuity: Continuity,
        supervisor: SupervisorBase,
        dt: float,
        *,
        angles: AngleMap | None = None,
        effort_limit: ArrayLike | None = None,
        anti_windup: bool = True,
        friction: ArrayLike | None = None,
        absorb: str = "command",
        admittance_components: Sequence[int] | None = None,
        implicit_friction: bool | ArrayLike = False,
        handover: Collection[Mode] = SAFE_HANDOVER,
        force_ramp: float = SAFE_FORCE_RAMP,
        stop_settle: float | None = None,
    ) -> None:
        nv = nominal.nv
        self._switching(handover, force_ramp, stop_settle, dt, nv)
        if absorb == "feedback" or not continuity.enabled:
            self.ramp_ticks = 0  # the feed-through follows the force (ϕ off: at every switch)
        #: the components of ``f_h`` that drive AIM's admittance model (7) instead of ``τ_h``
        self.admittance_components = (
            None if admittance_components is None else np.array(admittance_components, dtype=int)
        )
        if absorb not in ("command", "feedback"):
            raise ValueError(f"absorb must be 'command' or 'feedback', got {absorb!r}")
        self.absorb_feedback = absorb == "feedback"
        self._tau_h_prev = np.zeros(nv)
        #: what :func:`compose` reads (rows :data:`FRICTION` …); its reset twin has no limit, ϕ or
        #: anti-windup (the new law's command before ϕ at a switch)
        self._table, self._plain = np.zeros((6, nv)), np.zeros((6, nv))
        self._table[LIMIT] = self._plain[LIMIT] = np.inf
        self.friction = None
        if friction is not None and np.any(np.asarray(friction) != 0.0):
            self.friction = np.array(np.broadcast_to(np.asarray(friction, dtype=float), (nv,)))
            self._table[FRICTION] = self._plain[FRICTION] = self.friction
            implicit = np.broadcast_to(np.asarray(implicit_friction, dtype=bool), (nv,))
            self._table[IMPLICIT] = self._plain[IMPLICIT] = np.where(
                implicit, float(dt) * self.friction, 0.0
            )
        self.angles = angles = checked_angles(angles, nominal.nq, nominal.nv)
        self._theta = np.zeros(nv)
        self.effort_limit = limit = effort_limits(effort_limit, nv)
        if limit is not None:
            self._table[LIMIT] = limit
        self.anti_windup = bool(anti_windup)
        self._table[ANTI_WINDUP] = float(self.anti_windup)
        self.saturated = np.zeros(nv, dtype=bool)
        self.model = nominal
        self.data = nominal.createData()
        #: ``(q, q̇, a) ↦ rnea(q, q̇, a)`` on the nominal model and the controller's data
        self.rnea = functools.partial(pin.rnea, nominal, self.data)
        self.laws = list(laws)
        for law in self.laws:
            law.angles = angles
        self.continuity = continuity
        self.supervisor = supervisor
        self.dt = float(dt)
        self.active = -1
        self.tau = np.zeros(nominal.nv)
        #: ``M0 ϕ`` [N·m] added at the last step (a row of the torque table, rewritten each tick)
        self.tau_phi = self._table[PHI]
        self._zero = np.zeros(nominal.nv)
        self._zero.flags.writeable = False
        self._requested: int | None = None
        self._trigger = "start"
        self._phi_on = False  # tau_phi holds a nonzero M0 ϕ
        #: the next tick of the active law, if it stays active, has no ϕ to add (:attr:`fusable`)
        self.steady = False
        #: the active law if it is :attr:`steady` and no :meth:`request` is pending, else -1: a
        #: supervisor's choice equal to it makes a tick a loop may run itself
        self.steady_law = -1
        #: every switch made, in order (:class:`Switch`)
        self.switches: list[Switch] = []

    def _switching(
        self,
        handover: Collection[Mode],
        force_ramp: float,
        stop_settle: float | None,
        dt: float,
        nv: int,
    ) -> None:
        """The options of the switches beyond eq. (17): the integral hand-over, the force ramp,
        the stop's ϕ transition (module docstring)."""
        if stop_settle is not None and not stop_settle > 0.0:
            raise ValueError(f"stop_settle must be > 0 s, got {stop_settle}")
        #: the longest ϕ transition on entry to the stop [s] (module docstring), or ``None``
        self.stop_settle = stop_settle
        #: the modes on whose entry ``z`` is handed over (module docstring)
        self.handover = frozenset(Mode(m) for m in handover)
        if not force_ramp >= 0.0:
            raise ValueError(f"force_ramp must be >= 0 s, got {force_ramp}")
        #: ticks of the force ramp (0: none; module docstring)
        self.ramp_ticks = 0 if force_ramp == 0.0 else max(1, round(force_ramp / dt))
        self._ramp = np.zeros(nv)  # ρ_k, the torque the ramp carries from its switch
        self._ramp_left = 0  # ticks of it still to apply, this one included
        self._ramp_weight = 0.0  # the fraction of ρ_k applied at the last tick

    def reset(self) -> None:
        """Forget the state: the next :meth:`step` starts afresh (no ϕ, no latched stop)."""
        self.active = -1
        self.tau = np.zeros(self.model.nv)
        self.tau_phi[:] = 0.0
        self.continuity.reset(self._zero)
        self.supervisor.reset()
        self.saturated[:] = False
        self._ramp_left, self._ramp_weight = 0, 0.0
        self._requested = None
        self.switches = []
        self.steady = False
        self.steady_law = -1

    def warm_up(
        self,
        q: ArrayLike,
        v: ArrayLike,
        tau_h: ArrayLike | None = None,
        *,
        t: float = 0.0,
        force: ArrayLike | None = None,
    ) -> None:
        """Run every law and every switch path once at the state ``(q, v)``, then :meth:`reset`.

        Call it once before a real-time loop. A law's compiled kernels load (from numba's disk
        cache, or compile) on their first call, and a switch's first CRBA, solve and ϕ kernels
        cost more than later ones: without it, the first tick and the first switch into each
        law take milliseconds (measured on the paper arm: about 20 ms at 0 s, 12 ms at 8 s and
        8 ms at 15 s; ``benchmarks/realtime.py``), missed deadlines of a 1 kHz loop exactly when
        the human pushes or the stop fires.

        What runs: each law in turn, entered from the one before (its switch, ϕ's reset and the
        force ramp's), for as many ticks as the ramp lasts and two more; then every law into the
        stop law (the integral hand-over); then the supervisor, once with no force and once with
        one at ``R`` (its latch). ``q`` and ``v`` are not advanced: no plant is involved.
        Afterwards the controller is as :meth:`reset` leaves it (each law is entered afresh on
        the next :meth:`step`), so the loop's torques are those of a controller that was never
        warmed up, to the bit.

        Args:
            q, v: a configuration ``(nq,)`` and joint velocities ``(nv,)``, best the robot's.
            tau_h: a human torque ``(nv,)`` [N·m]; default zero.
            t: the time [s] the ticks are given.
            force: ``f_h`` for a controller with ``admittance_components``; default zero.
        """
        q, v = np.array(q, dtype=float), np.array(v, dtype=float)
        tau_h = np.zeros(self.model.nv) if tau_h is None else np.array(tau_h, dtype=float)
        if force is None and self.admittance_components is not None:
            force = np.zeros(int(self.admittance_components.max(initial=0)) + 1)
        f = None if force is None else np.array(force, dtype=float)
        stop = self.supervisor.stop
        for k in range(len(self.laws)):
            for _ in range(max(self.ramp_ticks, 1) + 2):
                self.step(t, q, v, tau_h, law=k, force=f)
        for k in range(len(self.laws)):
            self.step(t, q, v, tau_h, law=k, force=f)
            self.step(t, q, v, tau_h, law=stop, force=f)
        self.step(t, q, v, tau_h, force_norm=0.0, force=f)
        if np.isfinite(self.supervisor.R):
            self.step(t, q, v, tau_h, force_norm=self.supervisor.R, force=f)
        self.reset()
        self._tau_h_prev[:] = 0.0
        self._ramp[:] = 0.0
        self._table[HUMAN] = 0.0
        self._phi_on = False
        self._trigger = "start"

    def request(self, law: int | Mode | None) -> None:
        """Use ``law`` from the next :meth:`step` on, in place of the supervisor's choice.

        Args:
            law: a law index, or a :class:`Mode`: the first law of that mode (``Mode.SSM``: the
                supervisor's stop law); ``None`` gives the choice back to the supervisor.

        The supervisor is still asked every tick: a stop it latches (``‖f_h‖ ≥ R``) wins over the
        request until it is released (``controller.supervisor.release()``). The switch, like
        any other, keeps the torque continuous (module docstring).

        Raises:
            ValueError: no such law, or no law of that mode.
        """
        if law is None:
            self._requested = None
            self._note_steady()
            return
        if isinstance(law, Mode):
            if law == Mode.SSM:
                index = self.supervisor.stop
            else:
                found = [i for i, lw in enumerate(self.laws) if lw.mode == law]
                if not found:
                    raise ValueError(f"no {law.name} law in this controller")
                index = found[0]
        else:
            index = int(law)
            if not 0 <= index < len(self.laws):
                raise ValueError(f"law {law} out of range: the controller has {len(self.laws)}")
        self._requested = index
        self._note_steady()

    def _note_steady(self) -> None:
        """Keep :attr:`steady_law` (the loop reads it each tick) to what it says."""
        self.steady_law = self.active if self.steady and self._requested is None else -1

    @property
    def mode(self) -> Mode:
        """The active mode (AIM before the first step)."""
        return self.laws[max(self.active, 0)].mode

    @property
    def law(self) -> ModeLaw:
        return self.laws[max(self.active, 0)]

    def step(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        tau_h: np.ndarray,
        *,
        force_norm: float | None = None,
        law: int | None = None,
        force: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joint torque [N·m] to apply over ``[t, t + dt)``.

        Args:
            t: time [s].
            q, v: measured configuration ``(nq,)`` and joint velocities ``(nv,)``.
            tau_h: measured human torque ``Jᵀ f_h`` [N·m], shape ``(n,)``.
            force_norm: measured ``‖f_h‖`` [N] (of the force part of a wrench) for the safety
                threshold R; ``None``: no measurement this tick.
            law: apply this law index at this tick without asking the supervisor (which
                then neither advances nor forces the stop); see :meth:`request` for a choice
                that keeps the safety stop.

        Returns:
            ``τ_joint`` of eq. (11) in torque units, clamped to ``effort_limit`` if there is one,
            shape ``(nv,)`` (a new array).

        Raises:
            ValueError: ``t``, ``q``, ``v``, ``tau_h`` (or ``force``) is not finite, or an array
                is not real or not of its shape; the message names the input. The sample is
                refused before anything is touched: the controller's state is as before the
                call, and the next clean sample is served as if this one never came.

        A non-finite ``force_norm`` (a failed force sensor) is taken as ``‖f_h‖ = +∞``: the
        supervisor latches the stop (the class docstring's fail-safe).
        """
        nv = self.model.nv
        if not math.isfinite(t):
            raise ValueError(f"t must be a finite time [s], got {t}")
        q = checked_vector("q", q, self.model.nq)
        v = checked_vector("v", v, nv)
        tau_h = checked_vector("tau_h", tau_h, nv)
        if force is not None:
            force = checked_force(force, self.admittance_components)
        if force_norm is not None and not math.isfinite(force_norm):
            force_norm = math.inf  # fail-safe: a failed force sensor stops the arm
        return self.command(self.choose(t, force_norm, law), t, q, v, tau_h, force)

    def choose(self, t: float, force_norm: float | None = None, law: int | None = None) -> int:
        """The first half of :meth:`step`: the law index for the tick at ``t`` (the supervisor's,
        a :meth:`request`, or ``law``), the supervisor advanced. Arguments as for :meth:`step`;
        hand the result to :meth:`command` for the same tick."""
        if law is None:
            return self.resolve(self.supervisor.select(t, force_norm))
        if law != self.active:
            self._trigger = "law="
        return law

    def resolve(self, k: int) -> int:
        """The law index for the tick whose supervisor chose ``k`` (its ``select`` already
        called): a pending :meth:`request`'s unless a stop is latched, with the trigger of a
        switch noted. :meth:`choose` without ``law``."""
        if self._requested is not None and self.supervisor.latched_at is None:
            k = self._requested
            if k != self.active:
                self._trigger = "request"
        elif k != self.active:
            self._trigger = self.supervisor.trigger
        return k

    def command(
        self,
        k: int,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        tau_h: np.ndarray,
        force: np.ndarray | None = None,
    ) -> np.ndarray:
        """The second half of :meth:`step`: the torque of law ``k`` (from :meth:`choose`),
        entered (a switch, with ϕ's reset) if it is not the active one."""
        current, theta, switched = self._enter(k, t, q, v)
        drive = tau_h if self.admittance_components is None else self._drive(force)
        a = current.acceleration(t, theta, v, drive)
        tau = self.rnea(q, v, a)
        return self._finish(k, t, q, v, a, tau, tau_h, switched, current)

    def _finish(
        self,
        k: int,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        a: np.ndarray,
        tau: np.ndarray,
        tau_h: np.ndarray,
        switched: bool,
        current: ModeLaw,
    ) -> np.ndarray:
        """The rest of :meth:`command` once the law's torque ``tau`` (before the feed-through,
        friction and ϕ) is known: the switch's ϕ reset, ϕ and the force ramp, :func:`compose`
        (``tau`` is completed in place and returned). A baseline's command ends here too."""
        feed_h, feed_v, feed_a, M0 = tau_h, v, a, None
        if switched:
            M0 = self._reset(k, t, q, v, a, tau, tau_h)
            feed_h = feed_v = feed_a = self._zero  # the feed-through is in tau already
        continuity = self.continuity
        self._ramp_weight = 0.0  # the fraction of ρ_k this tick applies
        if continuity.active or self._ramp_left:
            if continuity.active:
                M0 = pin.crba(self.model, self.data, q) if M0 is None else M0
                np.matmul(M0, continuity.phi, out=self.tau_phi)
                continuity.step(self.dt)
            else:
                self.tau_phi[:] = 0.0
            if self._ramp_left:  # (1 − j/N) ρ_k, j ticks after the switch
                self._ramp_weight = self._ramp_left / self.ramp_ticks
                self.tau_phi += self._ramp_weight * self._ramp
                self._ramp_left -= 1
            self._phi_on = True
        elif self._phi_on:  # ϕ has settled
            self.tau_phi[:] = 0.0
            self._phi_on = False
        compose(tau, feed_h, feed_v, feed_a, self._table, current.sta_table, self.saturated)
        if switched:
            self._table[HUMAN] = tau_h  # compose had the feed-through in tau already
        self.tau = tau
        if self.absorb_feedback:
            self._tau_h_prev[:] = tau_h
        self.steady = not (self._phi_on or continuity.active or self._ramp_left)
        self._note_steady()
        return tau

    @property
    def fusable(self) -> bool:
        """Whether a tick of the active law can be no more than its
        :meth:`~ftic.control.modes.ModeLaw.acceleration` (on the joint angles of
        :attr:`angles`, if any), :attr:`rnea` and :func:`compose` on :attr:`torque_table` (no
        force-driven admittance or feedback absorption): a loop may then run those calls
        itself on the ticks that are :attr:`steady`."""
        return self.admittance_components is None and not self.absorb_feedback

    @property
    def torque_table(self) -> np.ndarray:
        """The table :func:`compose` reads (rows :data:`FRICTION` …)."""
        return self._table

    def _drive(self, force: np.ndarray | None) -> np.ndarray:
        """The components of ``f_h`` that drive the admittance model (7) under
        ``admittance_components`` (without them, ``τ_h`` does: the callers pass it on the tick's
        path without a call)."""
        if force is None:
            raise ValueError("admittance_components is set: step() needs force=f_h")
        return np.asarray(force, dtype=float)[self.admittance_components]

    def _enter(
        self, k: int, t: float, q: np.ndarray, v: np.ndarray
    ) -> tuple[ModeLaw, np.ndarray, bool]:
        """Law ``k``, entered if it is new; returns the law, the joint angles and whether it
        switched."""
        current = self.laws[k]
        theta = q if self.angles is None else self.angles.to_angles(q, out=self._theta)
        switched = k != self.active
        if switched:
            current.enter(t, theta, v)
            if self.active >= 0 and getattr(current, "mode", None) in self.handover:
                old = self.laws[self.active]
                hand_over(old.sta, current.sta, old.sign * current.sign)
        return current, theta, switched

    def _reset(
        self,
        k: int,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        a: np.ndarray,
        tau: np.ndarray,
        tau_h: np.ndarray,
    ) -> np.ndarray:
        """On a switch tick: add the feed-through to ``tau`` (the new law's command before ϕ,
        unclamped) and reset ϕ so the torque continues from the last tick's (module docstring).
        Returns ``M0(q)``, which the tick's ϕ term uses too."""
        law = self.laws[k]
        compose(tau, tau_h, v, a, self._plain, law.sta_table, self.saturated)
        M0 = pin.crba(self.model, self.data, q)
        if self.active >= 0:
            jump = self.tau - tau
            if self.absorb_feedback:  # the feed-through −τ_h follows the force at once
                jump += self._tau_h_prev - tau_h
            elif self.ramp_ticks:  # ρ_k = Δτ_h + what the last ramp still carried, on a ramp
                self._ramp *= self._ramp_weight
                self._ramp += tau_h - self._table[HUMAN]
                jump -= self._ramp
                self._ramp_left = self.ramp_ticks
            stop = getattr(law, "mode", None) == Mode.SSM
            self.continuity.reset(np.linalg.solve(M0, jump), self.stop_settle if stop else None)
        previous, self.active = self.active, k
        c = self.continuity
        jumped = M0 @ c.phi if c.active else self._zero.copy()
        settle = float(np.max(c.settling_time())) if c.active else 0.0
        self.switches.append(
            Switch(t, previous, k, getattr(law, "mode", None), self._trigger, jumped, settle)
        )
        return M0
