"""The admittance reference model of eq. (7), integrated exactly inside the controller.

Eq. (7) reads ``M_d q̈_r + B_d q̇_r + K_d q_r = −f_h + l_d`` with
``l_d = M_d q̈_d + B_d q̇_d + K_d q_d``. Written for the deviation ``δ = q_r − q_d`` it is the
linear system

    M_d δ̈ + B_d δ̇ + K_d δ = −σ·τ_h ,        q_r = q_d + δ

which needs no second derivative of the force. Here ``τ_h = Jᵀ f_h`` is the human torque in
joint space (``docs/paper-notes.md`` §2: ``f_h`` in (6)–(7) must have dimension n).
``σ = +1`` is the paper's sign as printed (the robot yields *against* the human force);
``σ = −1`` is the usual compliant convention (it yields *with* it). Over one control period
``τ_h`` is held and the state ``x = [δ, δ̇]`` advances by the exact zero-order-hold
discretisation ``x ← Φx + Γτ_h``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ftic.jit import kernel

Convention = Literal["paper", "compliant"]
SIGN: dict[str, float] = {"paper": 1.0, "compliant": -1.0}


def expm(A: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series (small dense matrices)."""
    norm = float(np.linalg.norm(A, 1))
    s = max(0, int(np.ceil(np.log2(norm / 0.25))) if norm > 0.25 else 0)
    X = A / 2.0**s
    E = np.eye(A.shape[0])
    term = np.eye(A.shape[0])
    for k in range(1, 20):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


@kernel
def zero_order_hold(W: np.ndarray, buffer: np.ndarray) -> None:
    """One tick of (7). ``buffer`` is ``[xu, out]`` (:class:`AdmittanceModel`): with
    ``xu = [δ, δ̇, τ_h]``, ``out = W·xu`` is ``[δ, δ̇, δ̈]`` now and ``[δ, δ̇]`` at the next tick;
    the state ``xu[:2n]`` then moves on to the latter."""
    rows, cols = W.shape  # 5n, 3n
    n = rows // 5
    for r in range(rows):
        acc = 0.0
        for c in range(cols):
            acc += W[r, c] * buffer[c]
        buffer[cols + r] = acc
    for i in range(2 * n):
        buffer[i] = buffer[6 * n + i]


class AdmittanceModel:
    """State ``(δ, δ̇)`` of the reference model (7) and its exact step.

    Args:
        M_d, B_d, K_d: desired inertia, damping, stiffness, ``(n, n)`` (validated SPD upstream).
        dt: control period [s].
        convention: ``"paper"`` (σ = +1) or ``"compliant"`` (σ = −1).
    """

    def __init__(
        self,
        M_d: np.ndarray,
        B_d: np.ndarray,
        K_d: np.ndarray,
        dt: float,
        convention: Convention = "paper",
    ) -> None:
        n = M_d.shape[0]
        self.n = n
        self.M_d, self.B_d, self.K_d = M_d, B_d, K_d
        self.sigma = SIGN[convention]
        M_inv = np.linalg.inv(M_d)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -M_inv @ K_d
        A[n:, n:] = -M_inv @ B_d
        B = np.zeros((2 * n, n))
        B[n:] = -self.sigma * M_inv
        # exp([[A, B], [0, 0]] dt) = [[Φ, Γ], [0, I]]: exact zero-order hold.
        aug = np.zeros((3 * n, 3 * n))
        aug[: 2 * n, : 2 * n] = A * dt
        aug[: 2 * n, 2 * n :] = B * dt
        E = expm(aug)
        self.Phi = E[: 2 * n, : 2 * n].copy()
        self.Gamma = E[: 2 * n, 2 * n :].copy()
        # One matrix-vector product per tick: from [δ, δ̇, τ_h] to
        # [δ, δ̇, δ̈] (now) and [δ, δ̇] (next tick).
        W = np.zeros((5 * n, 3 * n))
        W[: 2 * n, : 2 * n] = np.eye(2 * n)
        W[2 * n : 3 * n] = np.hstack([A[n:], B[n:]])
        W[3 * n :] = np.hstack([self.Phi, self.Gamma])
        self._W = W
        self._buffer = np.zeros(8 * n)  # [xu, out] of zero_order_hold
        self._xu = self._buffer[: 3 * n]
        self._out = self._buffer[3 * n :]
        self.x = self._xu[: 2 * n]

    @property
    def delta(self) -> np.ndarray:
        return self.x[: self.n]

    @property
    def delta_dot(self) -> np.ndarray:
        return self.x[self.n :]

    def reset(self, delta: np.ndarray, delta_dot: np.ndarray) -> None:
        self.x[: self.n] = delta
        self.x[self.n :] = delta_dot

    def acceleration(self, tau_h: np.ndarray) -> np.ndarray:
        """``δ̈ = M_d⁻¹(−σ τ_h − B_d δ̇ − K_d δ)`` at the current state (a new array)."""
        n = self.n
        self._xu[2 * n :] = tau_h
        return self._W[2 * n : 3 * n] @ self._xu

    def advance(self, tau_h: np.ndarray) -> np.ndarray:
        """``[δ, δ̇, δ̈]`` now, shape ``(3n,)``; then advance ``(δ, δ̇)`` by one control period
        with ``τ_h`` held. One matrix-vector product for both.

        The result is a view of an internal buffer, valid until the next call.
        """
        n = self.n
        self._xu[2 * n :] = tau_h
        zero_order_hold(self._W, self._buffer)
        return self._out[: 3 * n]

    def step(self, tau_h: np.ndarray) -> None:
        """Advance ``(δ, δ̇)`` by one control period with ``τ_h`` held."""
        self.advance(tau_h)
