"""The continuity term ϕ of eq. (17).

``ϕ̇ = −k1·ϕ − k2·sgn(ϕ)``, reset at each switch so that the joint torque does not jump
(see :class:`ftic.control.multimodal.MultiModalController`). Per component, for ``ϕ ≠ 0``::

    |ϕ(t)| = (|ϕ0| + k2/k1)·e^(−k1 t) − k2/k1 ,  until it reaches 0 at
    T = ln(1 + k1|ϕ0|/k2) / k1

and it stays at zero afterwards. :meth:`Continuity.step` applies this solution exactly over a
step (clamped at zero), so ϕ does not chatter around zero as explicit Euler would
(amplitude ≈ k2·h). The transition time after a switch is therefore known in advance.

**Bounded transitions** (``controller.phi.settle``, an extension; the paper's ``k1`` is fixed).
``T`` grows with ``|ϕ0|``, and ``ϕ0`` is in acceleration units (``M0⁻¹`` of the torque jump), so
on light links it is large and the transition can outlast the next segment. With ``settle = T_s``
a transition whose ``ϕ0`` would need longer than ``T_s`` with ``k1`` runs with the smallest
``k1' ≥ k1`` that ends it within ``T_s`` (:func:`transition_gain`); ``k1' ≥ k1`` keeps the
paper's condition on ``k1`` (a lower bound). Without it, every transition uses ``k1``.
A switch may bound its own transition further (:meth:`Continuity.reset`; the controller's
``stop_settle``, ``controller.ssm.settle``, on entry to the stop).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ftic.jit import kernel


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


def shorter(a: float | None, b: float | None) -> float | None:
    """The smaller of two bounds on a transition's length, ``None`` for no bound."""
    return b if a is None else a if b is None else min(a, b)


def transition_gain(phi0: ArrayLike, k1: float, k2: float, settle: float | None = None) -> float:
    """The ``k1`` of the transition from ``phi0`` (module docstring): ``k1``, or with ``settle``
    the smallest ``k1' ≥ k1`` (to about 1e-12 relative, rounded up) with every component's
    :func:`settling_time` at most ``settle`` [s]."""
    top = float(np.max(np.abs(np.asarray(phi0, dtype=float)), initial=0.0))

    def time(k: float) -> float:
        return float(settling_time(top, k, k2))

    if settle is None or top == 0.0 or time(k1) <= settle:
        return float(k1)
    lo, hi = float(k1), 2.0 * float(k1)
    while time(hi) > settle:  # time() decreases with k, to 0
        lo, hi = hi, 2.0 * hi
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if time(mid) > settle else (lo, mid)
    return hi


class Continuity:
    """ϕ of eq. (17) with exact integration.

    Args:
        k1: linear decay rate [1/s], > 0.
        k2: constant decay rate [units of ϕ per s], > 0.
        n: number of components.
        enabled: ``False``: ϕ stays zero (the ablation ``controller.phi: off``, and the
            baselines): :meth:`reset` is ignored.
        settle: the longest transition [s] (module docstring), or ``None``: ``k1`` always.

    Attributes:
        phi: the current value, shape ``(n,)``, in the units of the commanded acceleration
            [rad/s²] (the paper's ``τ`` is an acceleration, see ``docs/paper-notes.md`` §1).
        gain: the ``k1`` of the current transition (:func:`transition_gain`).

    Raises:
        ValueError: ``settle`` not ``> 0``.
    """

    def __init__(
        self, k1: float, k2: float, n: int, *, enabled: bool = True, settle: float | None = None
    ) -> None:
        if settle is not None and not settle > 0:
            raise ValueError(f"settle must be > 0 s, got {settle}")
        self.enabled = bool(enabled)
        self.k1 = float(k1)
        self.k2 = float(k2)
        self.settle = None if settle is None else float(settle)
        self.gain = self.k1
        self.phi = np.zeros(n)
        self.active = False
        self._step = (0.0, 0.0)  # the (step, gain) the two cached factors below are for
        self._decay = 1.0
        self._drop = 0.0

    def reset(self, phi0: np.ndarray, settle: float | None = None) -> None:
        """Set ``ϕ(t_k) = phi0`` at a switch, and the transition's ``k1``; ``settle``: a bound
        on this transition's length [s] besides :attr:`settle` (the smaller one holds)."""
        self.phi[:] = phi0 if self.enabled else 0.0
        self.active = bool(np.any(self.phi != 0.0))
        self.gain = transition_gain(self.phi, self.k1, self.k2, shorter(self.settle, settle))

    def step(self, dt: float) -> None:
        """Advance ϕ exactly by ``dt`` [s]."""
        if not self.active:
            return
        k1 = self.gain
        if (dt, k1) != self._step:
            # |ϕ|e^(−k1 h) − (k2/k1)(1 − e^(−k1 h)), with expm1 so small k1·h loses no digits
            self._step, self._decay = (dt, k1), float(np.exp(-k1 * dt))
            self._drop = float(self.k2 * -np.expm1(-k1 * dt) / k1)
        self.active = settle(self.phi, self._decay, self._drop)

    def settling_time(self) -> np.ndarray:
        """Time [s] until each component reaches zero, from now."""
        return settling_time(self.phi, self.gain, self.k2)
