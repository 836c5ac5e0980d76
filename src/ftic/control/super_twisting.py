"""The modified super-twisting term of eqs. (13)–(15).

For a sliding variable ``r`` (shape ``(n,)``), per component::

    u = l1·|r|^½·sgn(r) + l2·r + z ,     ż = l3·sgn(r) + l4·r ,   z(entry) = 0

Closed with ``ṙ = −u + δ`` (eq. (18)–(19) with ``ρ = −z + δ``), ``r`` reaches zero in finite time
for a disturbance ``δ`` with bounded derivative when the gains satisfy eq. (16) (a sufficient
condition, see ``docs/paper-notes.md`` §4). In discrete time with period ``h`` and the output
held over the period, ``r`` stays in a band of size ``O(h²)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def per_joint(value: ArrayLike, n: int, name: str = "gain") -> np.ndarray:
    """A scalar or an ``(n,)`` array as a fresh ``(n,)`` float array.

    Raises:
        ValueError: if the shape is neither.
    """
    a = np.asarray(value, dtype=float)
    if a.ndim == 0 or a.shape == (1,):
        return np.full(n, float(a.reshape(-1)[0]))
    if a.shape != (n,):
        raise ValueError(f"{name}: expected a scalar or {n} values, got shape {a.shape}")
    return a.copy()


class SuperTwisting:
    """State and gains of one modified super-twisting term.

    Args:
        l1, l2, l3, l4: gains, scalars or per-joint arrays (eq. (13)–(15)).
        n: number of joints.

    Attributes:
        z: the integral term, shape ``(n,)``; :meth:`reset` sets it to zero.
    """

    def __init__(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike, l4: ArrayLike, n: int):
        self.l1 = per_joint(l1, n, "l1")
        self.l2 = per_joint(l2, n, "l2")
        self._l3 = per_joint(l3, n, "l3")
        self._l4 = per_joint(l4, n, "l4")
        self.z = np.zeros(n)
        self._dt = 0.0  # the period the cached dt·l3, dt·l4 are for
        self._l3_dt = np.zeros(n)
        self._l4_dt = np.zeros(n)

    @property
    def l3(self) -> np.ndarray:
        return self._l3

    @l3.setter
    def l3(self, value: ArrayLike) -> None:
        self._l3 = per_joint(value, self.z.size, "l3")
        self._dt = 0.0

    @property
    def l4(self) -> np.ndarray:
        return self._l4

    @l4.setter
    def l4(self, value: ArrayLike) -> None:
        self._l4 = per_joint(value, self.z.size, "l4")
        self._dt = 0.0

    def reset(self) -> None:
        """Restart the integral at zero (mode entry)."""
        self.z[:] = 0.0

    def __call__(self, r: np.ndarray, dt: float) -> np.ndarray:
        """The term ``u(r)`` at this tick; then advance ``z`` over the tick (explicit Euler).

        Args:
            r: sliding variable, shape ``(n,)``.
            dt: control period [s] over which ``u`` is held.
        """
        if dt != self._dt:  # the period is fixed in a control loop: scale the gains once
            self._dt, self._l3_dt, self._l4_dt = dt, dt * self._l3, dt * self._l4
        # In-place arithmetic: a third fewer temporaries than the one-line form, same numbers.
        s = np.sign(r)
        w = np.abs(r)
        np.sqrt(w, out=w)
        w *= s
        w *= self.l1  # l1·|r|^½·sgn(r)
        u = self.l2 * r
        u += w
        u += self.z
        s *= self._l3_dt
        self.z += s
        w = self._l4_dt * r
        self.z += w  # z += dt·(l3·sgn(r) + l4·r)
        return u
