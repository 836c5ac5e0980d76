"""The simulated plant (true model, eq. (1)) and the human interaction torque ``τ_h = Jᵀ f_h``.

The plant integrates ``M q̈ + C q̇ + G + F q̇ = τ + τ_h`` (eq. (1)) with Pinocchio's ABA on the
true model, adding the viscous friction ``F q̇`` that ABA does not model. It owns its own
``pin.Data``; the controller never touches it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
import pinocchio as pin

from .robot import Robot

Integrator = Literal["rk4", "euler"]
INTEGRATORS: tuple[str, ...] = ("rk4", "euler")


class Plant:
    """The true arm: state ``(q, v)`` advanced under a torque held over each step.

    Args:
        robot: the arm; only its true model and friction are used.
        integrator: ``"rk4"`` (classic 4th-order Runge–Kutta) or ``"euler"`` (semi-implicit
            Euler: ``v ← v + h q̈``, then ``q ← q ⊕ h v``).
        substeps: integration steps per call of :meth:`step`.
        q0, v0: initial state (default: zero).
    """

    def __init__(
        self,
        robot: Robot,
        integrator: Integrator = "rk4",
        substeps: int = 1,
        q0: np.ndarray | None = None,
        v0: np.ndarray | None = None,
    ) -> None:
        self.model = robot.model
        self.data = self.model.createData()
        self.friction = np.asarray(robot.friction, dtype=float)
        self.substeps = int(substeps)
        self.q = robot.neutral() if q0 is None else np.array(q0, dtype=float)
        self.v = np.zeros(robot.nv) if v0 is None else np.array(v0, dtype=float)
        self.a = np.zeros(robot.nv)
        self._advance: Callable[[float, np.ndarray], np.ndarray] = (
            self._rk4 if integrator == "rk4" else self._euler
        )
        vector_space = self.model.nq == self.model.nv
        self._integrate: Callable[[np.ndarray, np.ndarray], np.ndarray] = (
            np.add if vector_space else lambda q, dq: pin.integrate(self.model, q, dq)
        )

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """``q̈ = M⁻¹(τ − C q̇ − G − F q̇)``, eq. (1), with ``τ`` the total applied torque."""
        return pin.aba(self.model, self.data, q, v, tau - self.friction * v)

    def step(self, tau: np.ndarray, dt: float) -> None:
        """Advance the state by ``dt`` [s] with the total joint torque ``tau`` held constant.

        Afterwards :attr:`a` holds the acceleration at the start of the step.
        """
        h = dt / self.substeps
        self.a = self._advance(h, tau)
        for _ in range(self.substeps - 1):
            self._advance(h, tau)

    def _euler(self, h: float, tau: np.ndarray) -> np.ndarray:
        a = self.acceleration(self.q, self.v, tau)
        self.v = self.v + h * a
        self.q = self._integrate(self.q, h * self.v)
        return a

    def _rk4(self, h: float, tau: np.ndarray) -> np.ndarray:
        # The four stages of ``acceleration`` written out: a method call per stage costs as
        # much as the arithmetic at this size.
        model, data, F, step, aba = self.model, self.data, self.friction, self._integrate, pin.aba
        q, v, hh = self.q, self.v, 0.5 * h
        a1 = aba(model, data, q, v, tau - F * v)
        v2 = v + hh * a1
        a2 = aba(model, data, step(q, hh * v), v2, tau - F * v2)
        v3 = v + hh * a2
        a3 = aba(model, data, step(q, hh * v2), v3, tau - F * v3)
        v4 = v + h * a3
        a4 = aba(model, data, step(q, h * v3), v4, tau - F * v4)
        h6 = h / 6.0
        self.q = step(q, h6 * (v + v4 + 2.0 * (v2 + v3)))
        self.v = v + h6 * (a1 + a4 + 2.0 * (a2 + a3))
        return a1


class InteractionJacobian:
    """``τ_h = J(q)ᵀ f_h`` for a force (3) or wrench (6) in the world frame at a robot frame.

    The Jacobian is the frame's, expressed in ``LOCAL_WORLD_ALIGNED`` axes: the force acts at the
    frame's origin and its components are world components. A wrench is ``[force, moment]``.

    Args:
        model: the model whose kinematics map the force (the true one in simulation).
        frame_id: index of the interaction frame.
        dim: 3 (force) or 6 (wrench).
    """

    def __init__(self, model: pin.Model, frame_id: int, dim: int = 3) -> None:
        self.model = model
        self.data = model.createData()
        self.frame_id = frame_id
        self.dim = dim

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The frame Jacobian rows that ``f_h`` acts through, shape ``(dim, nv)``."""
        J = pin.computeFrameJacobian(
            self.model, self.data, q, self.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return J[: self.dim]

    def torque(self, q: np.ndarray, f_h: np.ndarray) -> np.ndarray:
        """``τ_h = Jᵀ f_h`` [N·m], shape ``(nv,)``."""
        return self.jacobian(q).T @ f_h
