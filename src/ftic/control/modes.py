"""The three mode laws of Section 3, as commanded joint accelerations.

Each law returns the acceleration ``a`` that eqs. (13)–(15) ask for once the feed-through terms
``−τ_h`` and ``−g(q, q̇)`` are taken out (they are restored exactly by the nominal inverse dynamics,
see :mod:`ftic.control.multimodal` and ``docs/paper-notes.md`` §1):

* AIM, eq. (13): ``a = q̈_r + k_a1·ė_a + STA(r_a)``, ``e_a = q_r − q``, ``r_a = ė_a + k_a1·e_a``,
  with ``q_r`` from the admittance model (7).
* PIM, eq. (14): ``a = q̄̈_r + k_p1·ė_p + STA(r_p)``, ``e_p = q̄_r − q``, ``r_p = ė_p + k_p1·e_p``.
  Eqs. (9) and (14) print ``q̈_r``; it is the PIM trajectory's ``q̄̈_r``.
* SSM, eq. (15): ``a = −STA(q̇)``. Eq. (15) prints ``l_p4`` in the integral; it is ``l_s4``.

Every law is pure NumPy on arrays of shape ``(n,)``. Its :attr:`r` is the unified error of
Remark 1 after the last :meth:`~ModeLaw.acceleration` call.

**Continuous joints.** The laws see joint *angles* ``θ`` (``n = nv``), not Pinocchio's
configuration. With :attr:`ModeLaw.angles` set (the controller sets it, see
:class:`~ftic.control.angles.AngleMap`), every position error — ``e_a``, ``e_p`` and the
admittance deviation ``δ`` at AIM entry — is wrapped to ``(−π, π]`` on the continuous joints,
so a reference at ``3π`` and a joint at ``π`` give ``e = 0``. Velocities and accelerations are
not wrapped. This extends the paper, which has revolute joints only; with ``angles = None`` the
arithmetic is the paper's vector-space one.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import IntEnum

import numpy as np

from ..signals import Signal
from .admittance import AdmittanceModel
from .angles import AngleMap
from .super_twisting import SuperTwisting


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

    def __init__(self, sta: SuperTwisting, dt: float) -> None:
        self.sta = sta
        self.dt = float(dt)
        self.r = np.zeros(sta.z.shape)
        self.q_ref = np.full(sta.z.shape, np.nan)

    def enter(self, t: float, q: np.ndarray, v: np.ndarray) -> None:
        """Called once when the law becomes active: restart the STA integral at zero."""
        self.sta.reset()

    @abstractmethod
    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        """Commanded acceleration at this tick, then advance the law's state by ``dt``."""


class _Tracking(ModeLaw):
    """A law that tracks a reference ``ref = [q_r, q̇_r, q̈_r]`` through ``r = ė + k·e``."""

    n: int
    k: np.ndarray
    e: np.ndarray

    def _track(self, ref: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``a = q̈_r + k·ė + STA(r)``, ``e = q_r − q``, ``r = ė + k·e``: eqs. (8)–(9), (13)–(14)."""
        n = self.n
        self.q_ref = ref[:n]
        self.e = ref[:n] - q
        if self.angles is not None:
            self.angles.wrap(self.e, out=self.e)
        e_dot = ref[n : 2 * n] - v
        r = self.k * self.e
        r += e_dot
        self.r = r
        a = self.k * e_dot
        a += ref[2 * n :]
        a += self.sta(r, self.dt)
        return a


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
            each bound (default a tenth of the range, at most 0.2; :meth:`_wall`). The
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
        super().__init__(sta, dt)
        self.q_d = q_d
        self.admittance = admittance
        self.bounds = bounds
        #: width of the band inside each bound over which q_r bends towards it
        if bend is None:  # a tenth of the range, at most 0.2
            bend = 0.2 if bounds is None else np.minimum(0.1 * (bounds[1] - bounds[0]), 0.2)
        width = np.broadcast_to(np.asarray(bend, dtype=float), (admittance.n,))
        self.bend = np.maximum(width, 1e-9)
        self.k = k
        self.n = admittance.n
        self.e = np.zeros(self.n)

    def enter(self, t: float, q: np.ndarray, v: np.ndarray) -> None:
        """Start the reference at the robot's state: ``q_r = q``, ``q̇_r = q̇`` (bumpless).

        On a continuous joint ``δ = wrap(θ − q_d)``: ``q_r`` is then ``θ`` up to a multiple of
        2π, and ``e_a`` (wrapped) is zero.
        """
        super().enter(t, q, v)
        ref = self.q_d.stacked(t)  # the same evaluation as in acceleration(): r = 0 exactly
        delta = q - ref[: self.n]
        if self.angles is not None:
            self.angles.wrap(delta, out=delta)
        self.admittance.reset(delta, v - ref[self.n : 2 * self.n])

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        # [q_r, q̇_r, q̈_r] = [q_d, q̇_d, q̈_d] + [δ, δ̇, δ̈]; (δ, δ̇) then move on to the next tick
        desired = self.q_d.stacked(t)
        ref = desired + self.admittance.advance(tau_h)
        if self.bounds is not None:
            self._wall(ref, desired)
        return self._track(ref, q, v)

    def _wall(self, ref: np.ndarray, desired: np.ndarray) -> None:
        """Bend ``[q_r, q̇_r, q̈_r]`` (in place) so ``q_r`` never passes :attr:`bounds`.

        Within ``w`` of a bound ``b`` (``w`` from :attr:`bend`) the position is mapped through
        ``s(x) = b − w + w·tanh((x − b + w)/w)``, which is the identity up to there, has
        ``s' = 1, s'' = 0`` where it starts (so the torque stays continuous) and tends to
        ``b``; velocity and acceleration follow by the chain rule,
        ``q̇ ← s'·q̇``, ``q̈ ← s''·q̇² + s'·q̈``. The admittance state itself is not touched.
        """
        n = self.n
        lower, upper = self.bounds  # type: ignore[misc]
        w = self.bend
        position, velocity, acceleration = ref[:n], ref[n : 2 * n], ref[2 * n :]
        for side, bound in ((1.0, upper), (-1.0, lower)):
            y = side * (position - bound) + w  # > 0: inside the band of this bound
            near = y > 0
            if not near.any():
                continue
            th = np.tanh(y[near] / w[near])
            d1 = 1.0 - th * th
            d2 = -2.0 * th * d1 / w[near] * side
            v = velocity[near]
            position[near] = bound[near] - side * w[near] * (1.0 - th)
            acceleration[near] = d2 * v * v + d1 * acceleration[near]
            velocity[near] = d1 * v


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
        super().__init__(sta, dt)
        self.trajectory = q_ref
        self.k = k
        self.n = q_ref.dim
        self.e = np.zeros(self.n)

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        return self._track(self.trajectory.stacked(t), q, v)  # ref = [q̄_r, q̄̇_r, q̄̈_r]


class SafetyStop(ModeLaw):
    """SSM: finite-time stop, ``r = q̇``, eq. (15).

    Args:
        sta: super-twisting term with gains ``l_s1..l_s4``.
        dt: control period [s].
    """

    mode = Mode.SSM

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        self.r = v.copy()
        return -self.sta(v, self.dt)
