"""The multi-modal controller, eq. (11): mode law + continuity term ϕ → joint torque.

The paper's control input ``τ = S + ϕ`` of eq. (11) is an acceleration (``NOTES.md`` §1). With
``a`` the active mode law's acceleration (:mod:`ftic.control.modes`) the joint torque is one
call of RNEA on the nominal model::

    τ_joint = M0(q)(a + ϕ) + C0(q, q̇) q̇ + G0(q) − τ_h = rnea(nominal, q, q̇, a + ϕ) − τ_h

**Continuity.** At a switch at tick ``k`` the paper resets ``ϕ(t_k) = S(t_k⁻) − S(t_k)``
(eq. (17)). We take ``S(t_k⁻)`` to be the command actually applied over the previous tick,
including its own ϕ and the ``−τ_h`` feed-through, and solve

    M0(q_k)·ϕ(t_k) = τ_{k−1} − τ_S,k ,   τ_S,k = rnea(nominal, q_k, q̇_k, a_k) − τ_h,k

so the torque at the switch tick equals the previous tick's exactly, even when the human force
jumps at the same instant (``NOTES.md`` §3) or a switch comes before ϕ has settled. This equals
the paper's reset when ϕ had settled and S varies continuously; it needs no left limit of the
force, so it works in a real control loop.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..supervisor import Supervisor
from .continuity import Continuity
from .modes import Mode, ModeLaw


class MultiModalController:
    """The paper's controller, usable from any fixed-rate loop.

    Args:
        nominal: the controller's model (``M0, C0, G0``); the controller owns its ``pin.Data``.
        laws: one law per timeline segment, plus the law for a force-triggered stop.
        continuity: the ϕ term (17).
        supervisor: chooses the law index at each tick.
        dt: control period [s]; :meth:`step` is to be called every ``dt``.

    Example:
        >>> tau = controller.step(t, q, v, tau_h, force_norm=np.linalg.norm(f_h))
    """

    def __init__(
        self,
        nominal: pin.Model,
        laws: Sequence[ModeLaw],
        continuity: Continuity,
        supervisor: Supervisor,
        dt: float,
    ) -> None:
        self.model = nominal
        self.data = nominal.createData()
        self.laws = list(laws)
        self.continuity = continuity
        self.supervisor = supervisor
        self.dt = float(dt)
        self.active = -1
        self.tau = np.zeros(nominal.nv)
        self.tau_phi = np.zeros(nominal.nv)
        self._zero = np.zeros(nominal.nv)
        self._zero.flags.writeable = False  # shared as tau_phi while ϕ is zero

    def reset(self) -> None:
        """Forget the state: the next :meth:`step` starts afresh (no ϕ, no latched stop)."""
        self.active = -1
        self.tau = np.zeros(self.model.nv)
        self.tau_phi = self._zero
        self.continuity.reset(self._zero)
        self.supervisor.reset()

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
    ) -> np.ndarray:
        """Joint torque [N·m] to apply over ``[t, t + dt)``.

        Args:
            t: time [s].
            q, v: measured joint positions and velocities, shape ``(n,)``.
            tau_h: measured human torque ``Jᵀ f_h`` [N·m], shape ``(n,)``.
            force_norm: measured ``‖f_h‖`` [N] (of the force part of a wrench) for the safety
                threshold R; ``None``: no measurement this tick.
            law: force this law index instead of asking the supervisor.

        Returns:
            ``τ_joint`` of eq. (11) in torque units, shape ``(n,)`` (a new array).
        """
        k = self.supervisor.select(t, force_norm) if law is None else law
        current = self.laws[k]
        switched = k != self.active
        if switched:
            current.enter(t, q, v)
        a = current.acceleration(t, q, v, tau_h)
        tau = pin.rnea(self.model, self.data, q, v, a) - tau_h
        M0 = None
        if switched and self.active >= 0:
            M0 = pin.crba(self.model, self.data, q)
            self.continuity.reset(np.linalg.solve(M0, self.tau - tau))
        self.active = k
        if self.continuity.active:
            if M0 is None:  # computed above on a switch tick
                M0 = pin.crba(self.model, self.data, q)
            self.tau_phi = M0 @ self.continuity.phi
            tau += self.tau_phi
        else:
            self.tau_phi = self._zero
        self.continuity.step(self.dt)
        self.tau = tau
        return tau
