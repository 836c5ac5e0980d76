"""The three mode laws of Section 3, as commanded joint accelerations.

Each law returns the acceleration ``a`` that eqs. (13)–(15) ask for once the feed-through terms
``−τ_h`` and ``−g(q, q̇)`` are taken out (they are restored exactly by the nominal inverse dynamics,
see :mod:`ftic.control.multimodal` and ``docs/paper-notes.md`` §1):

* AIM, eq. (13): ``a = q̈_r + k_a1·ė_a + STA(r_a)``, ``e_a = q_r − q``, ``r_a = ė_a + k_a1·e_a``,
  with ``q_r`` from the admittance model (7).
* PIM, eq. (14): ``a = q̄̈_r + k_p1·ė_p + STA(r_p)``, ``e_p = q̄_r − q``, ``r_p = ė_p + k_p1·e_p``.
  Eqs. (9) and (14) print ``q̈_r``; it is the PIM trajectory's ``q̄̈_r``.
* SSM, eq. (15): ``a = −STA(q̇)``. Eq. (15) prints ``l_p4`` in the integral; it is ``l_s4``.

Each law is one compiled kernel on plain arrays (:mod:`ftic.jit`): :func:`track` (eqs. (8)–(9),
(13)–(14)), :func:`admit` (AIM: (7) then :func:`track`) and :func:`stop` (15), written as a loop
over the joints next to the equations, with the super-twisting term
:func:`~ftic.control.super_twisting.twist` inlined. The classes hold their gains and state in
small tables and call their kernel once a tick. After a call, :attr:`ModeLaw.r` is the unified
error of Remark 1 (the arrays are buffers rewritten every tick: copy them to keep them).

**Continuous joints.** The laws see joint *angles* ``θ`` (``n = nv``), not Pinocchio's
configuration. With :attr:`ModeLaw.angles` set (the controller sets it, see
:class:`~ftic.robot.angles.AngleMap`), every position error — ``e_a``, ``e_p`` and the
admittance deviation ``δ`` at AIM entry — is wrapped to ``(−π, π]`` on the continuous joints,
so a reference at ``3π`` and a joint at ``π`` give ``e = 0``. Velocities and accelerations are
not wrapped. This extends the paper, which has revolute joints only; with ``angles = None`` the
arithmetic is the paper's vector-space one.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable
from enum import IntEnum

import numpy as np

from ftic.control.admittance import AdmittanceModel, zero_order_hold
from ftic.control.super_twisting import SuperTwisting, twist
from ftic.jit import bound, kernel
from ftic.robot.angles import AngleMap, wrap_angle
from ftic.scenario.signals import Signal

#: Rows of a law's table (``(7, n)``): its gain ``k``, the AIM bounds and bend width, 1.0 on a
#: continuous joint (its position error is wrapped), and the errors ``e`` and ``r`` it writes.
K, LOWER, UPPER, BEND, WRAP, E, R = range(7)


@kernel
def harmonic(table: np.ndarray, t: float, i: int) -> float:
    """Entry ``i`` of ``[s, ṡ, s̈]`` of a reference given as ``offset + gain·sin(omega·t +
    phase)`` (:meth:`ftic.scenario.signals.Signal.harmonic`; a constant has ``gain = 0``)."""
    return table[0, i] + table[1, i] * np.sin(table[2, i] * t + table[3, i])


@kernel
def harmonics(table: np.ndarray, t: float, out: np.ndarray) -> None:
    """Every entry of :func:`harmonic` into ``out``."""
    for i in range(out.size):
        out[i] = harmonic(table, t, i)


@kernel
def track(
    ref: np.ndarray, q: np.ndarray, v: np.ndarray, law: np.ndarray, sta: np.ndarray, a: np.ndarray
) -> None:
    """Finite-time tracking of ``ref = [q_r, q̇_r, q̈_r]``, eqs. (8)–(9) and (13)–(14), per joint::

        e = q_r − q  (wrapped on a continuous joint),  ė = q̇_r − q̇,  r = ė + k·e
        a = q̈_r + k·ė + STA(r)

    Writes ``a``, and ``e``, ``r`` into the law's table; advances the STA integral.
    """
    n = q.size
    for i in range(n):
        e = ref[i] - q[i]
        if law[WRAP, i] != 0.0:
            e = wrap_angle(e)
        e_dot = ref[n + i] - v[i]
        r = law[K, i] * e + e_dot
        law[E, i] = e
        law[R, i] = r
        a[i] = law[K, i] * e_dot + ref[2 * n + i] + twist(r, sta, i)


@kernel
def wall(ref: np.ndarray, law: np.ndarray) -> None:
    """Bend ``ref = [q_r, q̇_r, q̈_r]`` in place so ``q_r`` never passes the law's bounds.

    Within ``w`` of a bound ``b`` (``w`` from the table's :data:`BEND` row) the position is
    mapped through ``s(x) = b − w + w·tanh((x − b + w)/w)``, which is the identity up to there,
    has ``s' = 1, s'' = 0`` where it starts (so the torque stays continuous) and tends to ``b``;
    velocity and acceleration follow by the chain rule, ``q̇ ← s'·q̇``, ``q̈ ← s''·q̇² + s'·q̈``.
    The admittance state itself is not touched.
    """
    n = ref.size // 3
    for i in range(n):
        w = law[BEND, i]
        for side in (1.0, -1.0):
            bound = law[UPPER, i] if side > 0.0 else law[LOWER, i]
            y = side * (ref[i] - bound) + w  # > 0: inside the band of this bound
            if y > 0.0:
                th = np.tanh(y / w)
                d1 = 1.0 - th * th
                d2 = -2.0 * th * d1 / w * side
                vel = ref[n + i]
                ref[i] = bound - side * w * (1.0 - th)
                ref[2 * n + i] = d2 * vel * vel + d1 * ref[2 * n + i]
                ref[n + i] = d1 * vel


@kernel
def admit(
    t: float,
    desired: np.ndarray,
    W: np.ndarray,
    buffer: np.ndarray,
    tau_h: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    law: np.ndarray,
    sta: np.ndarray,
    work: np.ndarray,
) -> None:
    """AIM, eqs. (7), (8), (13): ``[q_r, q̇_r, q̈_r] = [q_d, q̇_d, q̈_d] + [δ, δ̇, δ̈]`` with
    ``(δ, δ̇)`` the admittance state advanced over the tick (``W``, ``buffer`` of
    :class:`~ftic.control.admittance.AdmittanceModel`), bent inside the law's bounds
    (:func:`wall`; none if they are infinite), then tracked by :func:`track`. ``desired`` is
    ``q_d`` as a :func:`harmonic` table; ``work`` is ``[ref, a]``, the reference and the
    commanded acceleration written."""
    n = q.size
    ref, a = work[: 3 * n], work[3 * n :]
    for i in range(n):
        buffer[2 * n + i] = tau_h[i]
    zero_order_hold(W, buffer)
    for i in range(3 * n):
        ref[i] = harmonic(desired, t, i) + buffer[3 * n + i]
    wall(ref, law)
    track(ref, q, v, law, sta, a)


@kernel
def tracking(
    t: float,
    trajectory: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    law: np.ndarray,
    sta: np.ndarray,
    ref: np.ndarray,
    a: np.ndarray,
) -> None:
    """PIM, eqs. (9), (14): :func:`track` of ``q̄_r`` (a :func:`harmonic` table)."""
    harmonics(trajectory, t, ref)
    track(ref, q, v, law, sta, a)


@kernel
def stop(v: np.ndarray, law: np.ndarray, sta: np.ndarray, a: np.ndarray) -> None:
    """SSM, eq. (15): ``r = q̇``, ``a = −STA(q̇)``."""
    for i in range(v.size):
        law[R, i] = v[i]
        a[i] = -twist(v[i], sta, i)


class Reference:
    """A signal as the :func:`harmonic` table a law kernel reads.

    A :class:`~ftic.scenario.signals.Sine` or :class:`~ftic.scenario.signals.Constant` is its own
    table, evaluated
    inside the kernel; any other signal is evaluated by
    :meth:`~ftic.scenario.signals.Signal.stacked` in
    :meth:`at` and handed over as the table's offset row (gain 0).
    """

    def __init__(self, signal: Signal) -> None:
        self.signal = signal
        table = signal.harmonic()
        self.compiled = table is not None
        self.table = table if table is not None else np.zeros((4, 3 * signal.dim))

    def at(self, t: float) -> np.ndarray:
        """The table, valid at time ``t``."""
        if not self.compiled:
            self.table[0] = self.signal.stacked(t)
        return self.table

    @property
    def refresh(self) -> Callable[[float], np.ndarray] | None:
        """:meth:`at`, or ``None`` where the table is valid at all times (a compiled signal)."""
        return None if self.compiled else self.at


class Mode(IntEnum):
    """Interaction modes, with the integer codes used in logs."""

    AIM = 0
    PIM = 1
    SSM = 2


class ModeLaw(ABC):
    """One mode's control law and its state.

    Attributes:
        mode: which mode this law implements.
        sta: its super-twisting term.
        r: unified error after the last call, shape ``(n,)``.
        q_ref: the position reference it tracked at the last call (``q_r``, ``q̄_r``; NaN for
            SSM), shape ``(n,)``.
        angles: wraps position errors on continuous joints; ``None`` (vector space). Set by
            :class:`~ftic.control.multimodal.MultiModalController`.
    """

    mode: Mode
    angles: AngleMap | None = None
    #: how the STA term enters the acceleration: ``+STA(r)`` in eqs. (13)–(14), ``−STA(q̇)`` in
    #: (15) (:func:`~ftic.control.super_twisting.hand_over`)
    sign: float = 1.0

    def __init__(self, sta: SuperTwisting, dt: float) -> None:
        self.sta = sta
        self.dt = float(dt)
        #: the STA's table for this law's period (the same array for the law's life)
        self.sta_table = sta.table(self.dt)
        self.r = np.zeros(sta.z.shape)
        self.q_ref = np.full(sta.z.shape, np.nan)

    def enter(self, t: float, q: np.ndarray, v: np.ndarray) -> None:
        """Called once when the law becomes active: restart the STA integral at zero (the
        controller may then hand the last law's over, :mod:`ftic.control.multimodal`)."""
        self.sta.reset()

    @abstractmethod
    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        """Commanded acceleration at this tick, then advance the law's state by ``dt``."""

    def on(self, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> Callable[[float], np.ndarray]:
        """``t ↦`` :meth:`acceleration` ``(t, q, v, tau_h)`` on these three arrays, which the
        caller rewrites in place every tick: its kernel called without numba's type dispatch
        (:func:`ftic.jit.bound`). They must be float64, C-contiguous, ``(n,)``, always the same
        arrays (a loop's own buffers); anything else is undefined behaviour."""
        return functools.partial(self.acceleration, q=q, v=v, tau_h=tau_h)


class _Tracking(ModeLaw):
    """A law that tracks a reference ``[q_r, q̇_r, q̈_r]`` through ``r = ė + k·e``.

    Attributes:
        k: its gain, ``(n,)``.
        e: the position error after the last call, ``(n,)``.
        q_ref: the position reference it tracked.
    """

    def __init__(self, sta: SuperTwisting, dt: float, k: np.ndarray, n: int) -> None:
        super().__init__(sta, dt)
        self.n = n
        self._angles: AngleMap | None = None
        self.table = np.zeros((7, n))
        self.table[K] = k
        self.table[LOWER], self.table[UPPER], self.table[BEND] = -np.inf, np.inf, 1.0
        self.k, self.e, self.r = self.table[K], self.table[E], self.table[R]
        self._work = np.zeros(4 * n)  # [ref, a] the kernels write
        self._ref, self._a = self._work[: 3 * n], self._work[3 * n :]
        self.q_ref = self._ref[:n]

    @property
    def angles(self) -> AngleMap | None:
        return self._angles

    @angles.setter
    def angles(self, value: AngleMap | None) -> None:
        self._angles = value
        self.table[WRAP] = 0.0 if value is None else value.continuous


class ActiveInteraction(_Tracking):
    """AIM: finite-time admittance, eqs. (7), (8), (13).

    Args:
        q_d: desired trajectory of eq. (6) (dimension n).
        admittance: the reference model (7).
        k: ``k_a1`` of ``r_a = ė_a + k_a1·e_a``, scalar or ``(n,)``.
        sta: super-twisting term with gains ``l_a1..l_a4``.
        dt: control period [s].
        bounds: ``(lower, upper)`` in angle coordinates, or ``None``: the reference ``q_r`` is
            kept inside them by a smooth (C²) saturation over a band ``bend`` wide inside
            each bound (default a tenth of the range, at most 0.2; :func:`wall`). The
            paper's (7) knows no limits; this keeps a human from pushing the arm into its
            stops through the reference, without a step in the torque.
        bend: width of that band, scalar or ``(n,)``.

    Attributes:
        e: admittance error ``e_a = q_r − q`` after the last call.
    """

    mode = Mode.AIM

    def __init__(
        self,
        q_d: Signal,
        admittance: AdmittanceModel,
        k: np.ndarray,
        sta: SuperTwisting,
        dt: float,
        bounds: tuple[np.ndarray, np.ndarray] | None = None,
        bend: np.ndarray | float | None = None,
    ) -> None:
        super().__init__(sta, dt, k, admittance.n)
        self.q_d = q_d
        self._desired = Reference(q_d)
        self.admittance = admittance
        self.bounds = bounds
        #: width of the band inside each bound over which q_r bends towards it
        if bend is None:  # a tenth of the range, at most 0.2
            bend = 0.2 if bounds is None else np.minimum(0.1 * (bounds[1] - bounds[0]), 0.2)
        width = np.broadcast_to(np.asarray(bend, dtype=float), (admittance.n,))
        self.bend = self.table[BEND]
        self.bend[:] = np.maximum(width, 1e-9)
        if bounds is not None:
            self.table[LOWER], self.table[UPPER] = bounds

    def enter(self, t: float, q: np.ndarray, v: np.ndarray) -> None:
        """Start the reference at the robot's state: ``q_r = q``, ``q̇_r = q̇`` (bumpless).

        On a continuous joint ``δ = wrap(θ − q_d)``: ``q_r`` is then ``θ`` up to a multiple of
        2π, and ``e_a`` (wrapped) is zero.
        """
        super().enter(t, q, v)
        ref = np.empty(3 * self.n)
        harmonics(self._desired.at(t), t, ref)  # as in acceleration(): r = 0 up to rounding
        delta = q - ref[: self.n]
        if self.angles is not None:
            self.angles.wrap(delta, out=delta)
        self.admittance.reset(delta, v - ref[self.n : 2 * self.n])

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        # [q_r, q̇_r, q̈_r] = [q_d, q̇_d, q̈_d] + [δ, δ̇, δ̈]; (δ, δ̇) then move on to the next tick
        adm, desired = self.admittance, self._desired
        table = desired.table if desired.compiled else desired.at(t)
        admit(t, table, adm._W, adm._buffer, tau_h, q, v, self.table, self.sta_table, self._work)
        return self._a

    def on(self, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> Callable[[float], np.ndarray]:
        desired, W, buffer = self._desired, self.admittance._W, self.admittance._buffer
        law, sta, work, a = self.table, self.sta_table, self._work, self._a
        table, refresh = desired.table, desired.refresh
        kernel = bound(admit, 0.0, table, W, buffer, tau_h, q, v, law, sta, work)

        def acceleration(t: float) -> np.ndarray:
            if refresh is not None:
                refresh(t)
            kernel(t, table, W, buffer, tau_h, q, v, law, sta, work)
            return a

        return acceleration


class PassiveTracking(_Tracking):
    """PIM: finite-time tracking of ``q̄_r``, eqs. (9), (14).

    Args:
        q_ref: the trajectory ``q̄_r`` (dimension n).
        k: ``k_p1``, scalar or ``(n,)``.
        sta: super-twisting term with gains ``l_p1..l_p4``.
        dt: control period [s].

    Attributes:
        e: tracking error ``e_p = q̄_r − q`` after the last call.
    """

    mode = Mode.PIM

    def __init__(self, q_ref: Signal, k: np.ndarray, sta: SuperTwisting, dt: float) -> None:
        super().__init__(sta, dt, k, q_ref.dim)
        self.trajectory = q_ref
        self._trajectory = Reference(q_ref)

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        a = self._a  # ref = [q̄_r, q̄̇_r, q̄̈_r]
        tracking(t, self._trajectory.at(t), q, v, self.table, self.sta_table, self._ref, a)
        return a

    def on(self, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> Callable[[float], np.ndarray]:
        table, refresh = self._trajectory.table, self._trajectory.refresh
        law, sta, ref, a = self.table, self.sta_table, self._ref, self._a
        kernel = bound(tracking, 0.0, table, q, v, law, sta, ref, a)

        def acceleration(t: float) -> np.ndarray:
            if refresh is not None:
                refresh(t)
            kernel(t, table, q, v, law, sta, ref, a)
            return a

        return acceleration


class SafetyStop(ModeLaw):
    """SSM: finite-time stop, ``r = q̇``, eq. (15).

    Args:
        sta: super-twisting term with gains ``l_s1..l_s4``.
        dt: control period [s].
    """

    mode = Mode.SSM
    sign = -1.0

    def __init__(self, sta: SuperTwisting, dt: float) -> None:
        super().__init__(sta, dt)
        self.table = np.zeros((7, sta.z.size))
        self.r = self.table[R]
        self._a = np.zeros(sta.z.size)

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        stop(v, self.table, self.sta_table, self._a)
        return self._a

    def on(self, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> Callable[[float], np.ndarray]:
        law, sta, a = self.table, self.sta_table, self._a
        kernel = bound(stop, v, law, sta, a)

        def acceleration(t: float) -> np.ndarray:
            kernel(v, law, sta, a)
            return a

        return acceleration


class PostureStop(_Tracking):
    """SSM at a posture, Remark 2: drive the arm to ``posture`` and hold it there.

    Remark 2 asks for stops "at a desired position" (a limb brought from a bent to a stretched
    posture). We implement it as eq. (14) with a constant reference ``q̄_r = posture``
    (``q̄̇_r = q̄̈_r = 0``), i.e. the :func:`track` kernel with ``ref = [q_p, 0, 0]``::

        e = q_p − q,  ė = −q̇,  r = ė + k·e,  a = k·ė + STA(r)

    The super-twisting term brings the sliding variable ``r`` to zero in finite time (eqs.
    (18)–(19), as for PIM); on ``r = 0`` the posture error decays as ``e^(−k t)`` and the arm is
    at rest at the posture (``q̇ = −k·e → 0``). The switch into it, like any, is carried by ϕ.
    The integral ``z`` restarts at zero on entry (§7), so the STA absorbs gravity afresh, unless
    the controller hands the last law's over (``controller.ssm.handover``).

    Args:
        posture: the posture, in angle coordinates ``(n,)``.
        k: gain of ``r = ė + k·e``, scalar or ``(n,)``.
        sta: super-twisting term with gains ``l_s1..l_s4``.
        dt: control period [s].

    Attributes:
        e: posture error ``q_p − q`` after the last call.
    """

    mode = Mode.SSM

    def __init__(self, posture: np.ndarray, k: np.ndarray, sta: SuperTwisting, dt: float) -> None:
        posture = np.asarray(posture, dtype=float)
        super().__init__(
            sta, dt, np.broadcast_to(np.asarray(k, dtype=float), posture.shape), posture.size
        )
        self.posture = posture.copy()
        self._ref[: self.n] = self.posture  # q̄̇_r = q̄̈_r = 0: the kernel reads, never writes ref

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        track(self._ref, q, v, self.table, self.sta_table, self._a)
        return self._a
