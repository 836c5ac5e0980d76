"""Evaluations of a robot's models for choosing poses and judging gains: gravity and the
interaction frame's Jacobian on the true model (:class:`Statics`), the diagonal of ``M(q)⁻¹``,
and the nominal model's inverse dynamics over a log (:class:`NominalInverse`). Each owns its
``pin.Data``; none of them runs in the control loop.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ftic.robot.model import Robot


class Statics:
    """Gravity and the interaction frame's Jacobian on the true model, for choosing poses
    (a home the arm can hold, away from singularities). Owns its ``pin.Data``."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.data = robot.model.createData()

    def linear_jacobian(self, q: np.ndarray) -> np.ndarray:
        """The interaction frame's linear Jacobian in world axes, ``(3, nv)`` (also for
        ``nv = 1``, where Pinocchio returns a ``(6,)`` array)."""
        model, frame = self.robot.model, self.robot.frame_id
        J = pin.computeFrameJacobian(
            model, self.data, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return np.array(np.reshape(J, (6, model.nv))[:3])

    def jacobian(self, q: np.ndarray, rows: int = 3) -> np.ndarray:
        """The interaction frame's Jacobian in world axes as a push of ``rows`` components uses
        it: ``(3, nv)`` linear for a force, ``(6, nv)`` linear then angular for a wrench."""
        model, frame = self.robot.model, self.robot.frame_id
        J = pin.computeFrameJacobian(
            model, self.data, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return np.array(np.reshape(J, (6, model.nv))[:rows])

    def frame_positions(self, qs: np.ndarray) -> np.ndarray:
        """The interaction frame's origin in the world [m] at each configuration of ``qs``
        ``(N, nq)``: ``(N, 3)`` (for the Cartesian path length of :mod:`ftic.analysis.stops`)."""
        model, data, frame = self.robot.model, self.data, self.robot.frame_id
        out = np.empty((len(qs), 3))
        for k, q in enumerate(qs):
            pin.framesForwardKinematics(model, data, q)
            out[k] = data.oMf[frame].translation
        return out

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """``G(q)`` [N·m or N], ``(nv,)``."""
        return np.array(pin.computeGeneralizedGravity(self.robot.model, self.data, q))

    def gravities(self, qs: np.ndarray) -> np.ndarray:
        """``g(q)`` for each configuration of ``qs`` ``(N, nq)``: ``(N, nv)``."""
        model, data = self.robot.model, self.data
        out = np.empty((len(qs), model.nv))
        for i, q in enumerate(qs):
            out[i] = pin.computeGeneralizedGravity(model, data, q)
        return out

    def gravity_derivative(self, q: np.ndarray) -> np.ndarray:
        """``∂G/∂q`` (in velocity coordinates), ``(nv, nv)``."""
        return np.array(pin.computeGeneralizedGravityDerivatives(self.robot.model, self.data, q))


def inverse_inertia_diagonal(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """The diagonal of ``M(q)⁻¹`` [1/(kg·m²) or 1/kg]: each joint's acceleration per unit of
    its own torque."""
    Minv = pin.computeMinverse(model, model.createData(), q)
    return np.diag(np.triu(Minv) + np.triu(Minv, 1).T).copy()


def input_gain(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Per joint, ``g_j = (M(q)⁻¹M0(q))_jj``: how much of a commanded acceleration the true arm
    makes of it, the nominal model's inertia over the true one's (1 for an exact model)."""
    M = pin.crba(robot.model, robot.model.createData(), q)
    M0 = pin.crba(robot.nominal, robot.nominal.createData(), q)
    M, M0 = np.triu(M) + np.triu(M, 1).T, np.triu(M0) + np.triu(M0, 1).T
    return np.diag(np.linalg.solve(M, M0)).copy()


class NominalInverse:
    """The nominal model's inverse dynamics over a log, for the gain theory
    (:mod:`ftic.analysis.gains`).
    Owns its ``pin.Data``.

    The controller commands ``τ = M0 a + C0 q̇ + G0 − τ_h`` (``docs/paper-notes.md`` §1), so the
    arm's acceleration is ``q̈ = a + d`` with the lumped disturbance
    ``d = M0⁻¹(rnea0(q, q̇, q̈) − τ − τ_h)`` (acceleration units), everything the nominal model
    gets wrong.
    """

    def __init__(self, robot: Robot) -> None:
        self.model = robot.nominal
        self.data = self.model.createData()

    def disturbance(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, tau: np.ndarray, tau_h: np.ndarray
    ) -> np.ndarray:
        """``d`` at each logged tick (rows of ``(N, ·)`` arrays), ``(N, nv)``."""
        model, data = self.model, self.data
        out = np.empty_like(np.asarray(v, dtype=float))
        for k in range(len(out)):
            M = pin.crba(model, data, q[k])
            out[k] = np.linalg.solve(M, pin.rnea(model, data, q[k], v[k], a[k]) - tau[k] - tau_h[k])
        return out

    def acceleration_units(self, q: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``M0(q)⁻¹ x``: a logged ``M0 ϕ`` back to ϕ [rad/s²]."""
        return np.linalg.solve(pin.crba(self.model, self.data, q), x)

    def model_error(
        self, robot: Robot, q: np.ndarray, v: np.ndarray, compensated: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Over logged ticks (rows), for the certificate
        (:func:`ftic.analysis.run_certificate.sliding_data`): the
        true and nominal inertia ``M(q)``, ``M0(q)`` (full symmetric matrices, ``(N, nv, nv)``)
        and ``Δh = h − h0`` (``(N, nv)``) with ``h = C q̇ + G + F q̇`` of the true model and
        ``h0 = C0 q̇ + G0 + D_c q̇``, ``D_c`` the friction the controller compensates."""
        model, data = robot.model, robot.model.createData()
        nom, ndata = self.model, self.data
        F = np.asarray(robot.friction, dtype=float)
        D_c = np.asarray(compensated, dtype=float)
        N, n = np.shape(v)
        zero = np.zeros(n)
        M, M0, dh = np.empty((N, n, n)), np.empty((N, n, n)), np.empty((N, n))
        for i in range(N):
            A = pin.crba(model, data, q[i])
            B = pin.crba(nom, ndata, q[i])
            M[i] = np.triu(A) + np.triu(A, 1).T  # CRBA fills the upper triangle
            M0[i] = np.triu(B) + np.triu(B, 1).T
            dh[i] = (pin.rnea(model, data, q[i], v[i], zero) + F * v[i]) - (
                pin.rnea(nom, ndata, q[i], v[i], zero) + D_c * v[i]
            )
        return M, M0, dh
