"""The modified super-twisting term of eqs. (13)–(15).

For a sliding variable ``r`` (shape ``(n,)``), per component::

    u = l1·|r|^½·sgn(r) + l2·r + z ,     ż = l3·sgn(r) + l4·r ,   z(entry) = 0

Closed with ``ṙ = −u + δ`` (eq. (18)–(19) with ``ρ = −z + δ``), ``r`` reaches zero in finite time
for a disturbance ``δ`` with bounded derivative when the gains satisfy eq. (16) (a sufficient
condition, see ``docs/paper-notes.md`` §4). In discrete time with period ``h`` and the output
held over the period, ``r`` stays in a band of size ``O(h²)``.

:func:`twist` is the law itself, a compiled kernel (:mod:`ftic.jit`) that the mode laws call
inside theirs; :class:`SuperTwisting` holds its gains and state.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ftic.jit import kernel

#: Rows of a term's table (:meth:`SuperTwisting.table`): the gains as the kernels use them, with
#: ``h·l3`` and ``h·l4`` for the control period ``h``, the integral ``z``, and ``z`` before the
#: last tick's update (for the controller's anti-windup).
L1, L2, L3H, L4H, Z, Z_PREV = range(6)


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


@kernel
def twist(r: float, table: np.ndarray, i: int) -> float:
    """Component ``i`` of the term, eqs. (13)–(15): ``u = l1·|r|^½·sgn(r) + l2·r + z``; then
    ``z ← z + h·(l3·sgn(r) + l4·r)`` (explicit Euler over the tick).

    Args:
        r: the sliding variable's component.
        table: the term's table, rows :data:`L1`, :data:`L2`, :data:`L3H` (``h·l3``),
            :data:`L4H` (``h·l4``) and :data:`Z` (``z``, advanced in place; its value before
            is kept in :data:`Z_PREV`).
        i: the component.
    """
    s = np.sign(r)
    table[Z_PREV, i] = table[Z, i]
    u = table[L2, i] * r + np.sqrt(abs(r)) * s * table[L1, i] + table[Z, i]
    table[Z, i] = table[Z, i] + s * table[L3H, i] + table[L4H, i] * r
    return u


@kernel
def twist_all(r: np.ndarray, table: np.ndarray, u: np.ndarray) -> None:
    """:func:`twist` on every component: ``u`` (written) from ``r``; ``z`` advanced."""
    for i in range(r.size):
        u[i] = twist(r[i], table, i)


def hand_over(old: SuperTwisting, new: SuperTwisting, sign: float) -> None:
    """Start ``new``'s integral from ``old``'s at a switch: ``z_new = sign·z_old`` (and its
    :data:`Z_PREV`), ``sign = σ_new σ_old`` with ``σ`` how ``z`` enters each law's acceleration
    (``+1`` in eqs. (13)–(14), ``−1`` in (15)). Both integrals estimate ``−σ⁻¹δ`` for the same
    plant disturbance ``δ`` (``q̈ = a + ϕ + δ``, eqs. (18)–(19));
    :mod:`ftic.control.multimodal` has the derivation."""
    new._table[Z] = sign * old.z
    new._table[Z_PREV] = new._table[Z]


class SuperTwisting:
    """State and gains of one modified super-twisting term.

    Args:
        l1, l2, l3, l4: gains, scalars or per-joint arrays (eq. (13)–(15)).
        n: number of joints.

    Attributes:
        z: the integral term, shape ``(n,)`` (a view of row :data:`Z` of the table);
            :meth:`reset` sets it to zero.
    """

    def __init__(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike, l4: ArrayLike, n: int):
        self._table = np.zeros((6, n))
        self._table[L1] = per_joint(l1, n, "l1")
        self._table[L2] = per_joint(l2, n, "l2")
        self._l3 = per_joint(l3, n, "l3")
        self._l4 = per_joint(l4, n, "l4")
        self.z = self._table[Z]
        self._dt = 0.0  # the period the table's h·l3, h·l4 are for

    @property
    def l1(self) -> np.ndarray:
        return self._table[L1]

    @property
    def l2(self) -> np.ndarray:
        return self._table[L2]

    @property
    def l3(self) -> np.ndarray:
        return self._l3

    @l3.setter
    def l3(self, value: ArrayLike) -> None:
        self._l3 = per_joint(value, self.z.size, "l3")
        self._table[L3H] = self._dt * self._l3

    @property
    def l4(self) -> np.ndarray:
        return self._l4

    @l4.setter
    def l4(self, value: ArrayLike) -> None:
        self._l4 = per_joint(value, self.z.size, "l4")
        self._table[L4H] = self._dt * self._l4

    def table(self, dt: float) -> np.ndarray:
        """The ``(6, n)`` table the kernels read for control period ``dt`` [s] (rows
        :data:`L1` … :data:`Z_PREV`); the same array every call, its ``h·l3``, ``h·l4`` rows
        rescaled when ``dt`` changes, and when a gain is set (for the last ``dt``)."""
        if dt != self._dt:  # the period is fixed in a control loop: scale the gains once
            self._dt = dt
            self._table[L3H] = dt * self._l3
            self._table[L4H] = dt * self._l4
        return self._table

    def reset(self) -> None:
        """Restart the integral at zero (mode entry)."""
        self._table[Z:] = 0.0

    def __call__(self, r: np.ndarray, dt: float) -> np.ndarray:
        """The term ``u(r)`` at this tick (a new array); then advance ``z`` over the tick.

        Args:
            r: sliding variable, shape ``(n,)``.
            dt: control period [s] over which ``u`` is held.
        """
        u = np.empty(r.shape)
        twist_all(np.asarray(r, dtype=float), self.table(dt), u)
        return u
