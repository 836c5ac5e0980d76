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

**Continuous joints** (``nq ≠ nv``, an extension). With an
:class:`~ftic.control.angles.AngleMap` the controller converts ``q`` to joint angles once per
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
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..supervisor import Supervisor
from .angles import AngleMap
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
        angles: the joint-angle map of a model with continuous joints (``nq > nv``); required
            then. ``None`` or an identity map: ``q`` is the laws' vector, the paper's arithmetic.
        effort_limit: ``τ_max`` per joint [N·m or N], ``(nv,)`` or a scalar, ``> 0``; ``inf`` for
            no limit on a joint, ``None`` for none at all.
        anti_windup: conditional integration of ``z`` while clamped (module docstring);
            ``False`` only to show what windup does.
        friction: viscous friction the controller compensates, ``D_c q̇`` added to the torque
            (``(nv,)`` [N·m·s/rad], zero where it is not known), or ``None``: the paper's
            controller, for which friction is part of the disturbance. Not in the paper.

    Attributes:
        saturated: ``(nv,)`` bool, the joints clamped at the last :meth:`step` (a buffer
            rewritten every tick; copy it to keep it).
        tau: the torque returned by the last :meth:`step` (after clamping).

    Raises:
        ValueError: ``nq ≠ nv`` without ``angles``, an ``angles`` map of the wrong size, or an
            effort limit that is not ``> 0`` (NaN included) or of the wrong shape.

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
        *,
        angles: AngleMap | None = None,
        effort_limit: ArrayLike | None = None,
        anti_windup: bool = True,
        friction: ArrayLike | None = None,
    ) -> None:
        nv = nominal.nv
        self.friction = None
        if friction is not None and np.any(np.asarray(friction) != 0.0):
            self.friction = np.array(np.broadcast_to(np.asarray(friction, dtype=float), (nv,)))
        if angles is not None and (angles.nv != nv or angles.nq > nominal.nq):
            raise ValueError(
                f"angles map {angles.nv} coordinates from nq ≥ {angles.nq}; the model has "
                f"nv = {nv}, nq = {nominal.nq}"
            )
        if angles is not None and angles.is_identity and nominal.nq == nv:
            angles = None  # q already is the angles: the vector-space path, at its cost
        if angles is None and nominal.nq != nv:
            raise ValueError(
                f"the model has nq = {nominal.nq} ≠ nv = {nv} (continuous joints): pass angles="
                "AngleMap(...) so the laws see joint angles"
            )
        self.angles = angles
        self._theta = np.zeros(nv)
        limit = None
        if effort_limit is not None:
            limit = np.array(np.broadcast_to(np.asarray(effort_limit, dtype=float), (nv,)))
            if not np.all(limit > 0.0):
                raise ValueError(f"effort_limit must be > 0 (inf for none), got {limit}")
            if np.all(np.isinf(limit)):
                limit = None
        self.effort_limit = limit
        self.anti_windup = bool(anti_windup)
        self.saturated = np.zeros(nv, dtype=bool)
        self._excess = np.zeros(nv)
        self._z_prev = np.zeros(nv)
        self.model = nominal
        self.data = nominal.createData()
        self.laws = list(laws)
        for law in self.laws:
            law.angles = angles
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
        self.saturated[:] = False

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
            q, v: measured configuration ``(nq,)`` and joint velocities ``(nv,)``.
            tau_h: measured human torque ``Jᵀ f_h`` [N·m], shape ``(n,)``.
            force_norm: measured ``‖f_h‖`` [N] (of the force part of a wrench) for the safety
                threshold R; ``None``: no measurement this tick.
            law: force this law index instead of asking the supervisor.

        Returns:
            ``τ_joint`` of eq. (11) in torque units, clamped to ``effort_limit`` if there is one,
            shape ``(nv,)`` (a new array).
        """
        k = self.supervisor.select(t, force_norm) if law is None else law
        current = self.laws[k]
        switched = k != self.active
        theta = q if self.angles is None else self.angles.to_angles(q, out=self._theta)
        if switched:
            current.enter(t, theta, v)
        limit = self.effort_limit
        if limit is not None:
            np.copyto(self._z_prev, current.sta.z)
        a = current.acceleration(t, theta, v, tau_h)
        tau = pin.rnea(self.model, self.data, q, v, a) - tau_h
        if self.friction is not None:
            tau += self.friction * v  # the known part of the friction, as M0, C0, G0 are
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
        if limit is not None:
            self._saturate(tau, limit, current.sta.z)
        self.tau = tau
        return tau

    def _saturate(self, tau: np.ndarray, limit: np.ndarray, z: np.ndarray) -> None:
        """Clamp ``tau`` in place, set :attr:`saturated`, and drop the windup increments of
        ``z`` (conditional integration, module docstring)."""
        sat, excess = self.saturated, self._excess
        np.greater(np.abs(tau, out=excess), limit, out=sat)  # no allocation while unsaturated
        if not sat.any():
            return
        np.clip(tau, -limit, limit, out=excess)
        np.subtract(tau, excess, out=excess)  # x = τ_joint − clip(τ_joint)
        tau -= excess
        if self.anti_windup:
            z_prev = self._z_prev
            hold = sat & ((z - z_prev) * excess > 0.0)
            z[hold] = z_prev[hold]
