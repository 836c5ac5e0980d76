"""The continuity term ϕ of eq. (17).

``ϕ̇ = −k1·ϕ − k2·sgn(ϕ)``, reset at each switch so that the joint torque does not jump
(see :class:`ftic.control.multimodal.MultiModalController`). Per component, for ``ϕ ≠ 0``::

    |ϕ(t)| = (|ϕ0| + k2/k1)·e^(−k1 t) − k2/k1 ,  until it reaches 0 at
    T = ln(1 + k1|ϕ0|/k2) / k1

and it stays at zero afterwards. :meth:`Continuity.step` applies this solution exactly over a
step (clamped at zero), so ϕ does not chatter around zero as explicit Euler would
(amplitude ≈ k2·h). The transition time after a switch is therefore known in advance.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..jit import kernel


@kernel
def settle(phi: np.ndarray, decay: float, drop: float) -> bool:
    """Eq. (17) over one step, exactly, per component: ``|ϕ| ← max(|ϕ|·e^(−k1 h) −
    (k2/k1)(1 − e^(−k1 h)), 0)`` with its sign kept (``decay``, ``drop`` those two factors).
    Returns whether any component is still non-zero; if none is, ``ϕ`` is set to zero."""
    active = False
    for i in range(phi.size):
        mag = abs(phi[i]) * decay - drop
        phi[i] = np.copysign(np.maximum(mag, 0.0), phi[i])
        active = active or mag > 0.0
    if not active:
        phi[:] = 0.0
    return active


def settling_time(phi0: ArrayLike, k1: float, k2: float) -> np.ndarray:
    """Time [s] for each component of ϕ to reach zero from ``phi0``: ``ln(1 + k1|ϕ0|/k2)/k1``."""
    return np.log1p(k1 * np.abs(np.asarray(phi0, dtype=float)) / k2) / k1


class Continuity:
    """ϕ of eq. (17) with exact integration.

    Args:
        k1: linear decay rate [1/s], > 0.
        k2: constant decay rate [units of ϕ per s], > 0.
        n: number of components.
        enabled: ``False``: ϕ stays zero (the ablation ``controller.phi: off``, and the
            baselines): :meth:`reset` is ignored.

    Attributes:
        phi: the current value, shape ``(n,)``, in the units of the commanded acceleration
            [rad/s²] (the paper's ``τ`` is an acceleration, see ``docs/paper-notes.md`` §1).
    """

    def __init__(self, k1: float, k2: float, n: int, *, enabled: bool = True) -> None:
        self.enabled = bool(enabled)
        self.k1 = float(k1)
        self.k2 = float(k2)
        self.phi = np.zeros(n)
        self.active = False
        self._dt = 0.0  # the step the two cached factors below are for
        self._decay = 1.0
        self._drop = 0.0

    def reset(self, phi0: np.ndarray) -> None:
        """Set ``ϕ(t_k) = phi0`` at a switch."""
        self.phi[:] = phi0 if self.enabled else 0.0
        self.active = bool(np.any(self.phi != 0.0))

    def step(self, dt: float) -> None:
        """Advance ϕ exactly by ``dt`` [s]."""
        if not self.active:
            return
        if dt != self._dt:
            # |ϕ|e^(−k1 h) − (k2/k1)(1 − e^(−k1 h)), with expm1 so small k1·h loses no digits
            self._dt, self._decay = dt, float(np.exp(-self.k1 * dt))
            self._drop = float(self.k2 * -np.expm1(-self.k1 * dt) / self.k1)
        self.active = settle(self.phi, self._decay, self._drop)

    def settling_time(self) -> np.ndarray:
        """Time [s] until each component reaches zero, from now."""
        return settling_time(self.phi, self.k1, self.k2)
