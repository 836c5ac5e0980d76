"""The three mode laws of Section 3, as commanded joint accelerations.

Each law returns the acceleration ``a`` that eqs. (13)–(15) ask for once the feed-through terms
``−τ_h`` and ``−g(q, q̇)`` are taken out (they are restored exactly by the nominal inverse dynamics,
see :mod:`ftic.control.multimodal` and ``NOTES.md`` §1):

* AIM, eq. (13): ``a = q̈_r + k_a1·ė_a + STA(r_a)``, ``e_a = q_r − q``, ``r_a = ė_a + k_a1·e_a``,
  with ``q_r`` from the admittance model (7).
* PIM, eq. (14): ``a = q̄̈_r + k_p1·ė_p + STA(r_p)``, ``e_p = q̄_r − q``, ``r_p = ė_p + k_p1·e_p``.
  Eqs. (9) and (14) print ``q̈_r``; it is the PIM trajectory's ``q̄̈_r``.
* SSM, eq. (15): ``a = −STA(q̇)``. Eq. (15) prints ``l_p4`` in the integral; it is ``l_s4``.

Every law is pure NumPy on arrays of shape ``(n,)``. Its :attr:`r` is the unified error of
Remark 1 after the last :meth:`~ModeLaw.acceleration` call.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import IntEnum

import numpy as np

from ..signals import Signal
from .admittance import AdmittanceModel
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
    """

    mode: Mode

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


class ActiveInteraction(ModeLaw):
    """AIM: finite-time admittance, eqs. (7), (8), (13).

    Args:
        q_d: desired trajectory of eq. (6) (dimension n).
        admittance: the reference model (7).
        k: ``k_a1`` of ``r_a = ė_a + k_a1·e_a``, scalar or ``(n,)``.
        sta: super-twisting term with gains ``l_a1..l_a4``.
        dt: control period [s].
    """

    mode = Mode.AIM

    def __init__(
        self,
        q_d: Signal,
        admittance: AdmittanceModel,
        k: np.ndarray,
        sta: SuperTwisting,
        dt: float,
    ) -> None:
        super().__init__(sta, dt)
        self.q_d = q_d
        self.admittance = admittance
        self.k = k
        n = admittance.n
        self.v_r = np.zeros(n)
        self.a_r = np.zeros(n)
        self.e = np.zeros(n)
        self.desired: tuple[np.ndarray, np.ndarray, np.ndarray] = (
            np.zeros(n),
            np.zeros(n),
            np.zeros(n),
        )

    def enter(self, t: float, q: np.ndarray, v: np.ndarray) -> None:
        """Start the reference at the robot's state: ``q_r = q``, ``q̇_r = q̇`` (bumpless)."""
        super().enter(t, q, v)
        qd, vd, _ = self.q_d(t)
        self.admittance.reset(q - qd, v - vd)

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        adm = self.admittance
        qd, vd, ad = self.desired = self.q_d(t)
        self.q_ref = qd + adm.delta
        self.v_r = vd + adm.delta_dot
        self.a_r = ad + adm.advance(tau_h)  # δ̈ now; (δ, δ̇) move on to the next tick
        self.e = self.q_ref - q
        e_dot = self.v_r - v
        self.r = e_dot + self.k * self.e
        return self.a_r + self.k * e_dot + self.sta(self.r, self.dt)

    def impedance_error(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, tau_h: np.ndarray
    ) -> np.ndarray:
        """``e_im = M_d(q̈_d − q̈) + B_d(q̇_d − q̇) + K_d(q_d − q) − σ·τ_h`` (Fig. 2), at the
        desired trajectory of the last call and the given actual ``q, q̇, q̈``."""
        qd, vd, ad = self.desired
        adm = self.admittance
        return adm.M_d @ (ad - a) + adm.B_d @ (vd - v) + adm.K_d @ (qd - q) - adm.sigma * tau_h


class PassiveTracking(ModeLaw):
    """PIM: finite-time tracking of ``q̄_r``, eqs. (9), (14).

    Args:
        q_ref: the trajectory ``q̄_r`` (dimension n).
        k: ``k_p1``, scalar or ``(n,)``.
        sta: super-twisting term with gains ``l_p1..l_p4``.
        dt: control period [s].
    """

    mode = Mode.PIM

    def __init__(self, q_ref: Signal, k: np.ndarray, sta: SuperTwisting, dt: float) -> None:
        super().__init__(sta, dt)
        self.trajectory = q_ref
        self.k = k
        self.e = np.zeros(sta.z.shape)

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, tau_h: np.ndarray) -> np.ndarray:
        qr, vr, ar = self.trajectory(t)
        self.q_ref = qr
        self.e = qr - q
        e_dot = vr - v
        self.r = e_dot + self.k * self.e
        return ar + self.k * e_dot + self.sta(self.r, self.dt)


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
