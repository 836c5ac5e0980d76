"""Joint angles from a configuration with continuous joints (``nq ≠ nv``).

Pinocchio stores an unbounded revolute ("continuous") joint as ``[cos θ, sin θ]``: two
configuration entries for one velocity. The paper's laws (eqs. (7)–(15)) are written for a
vector space, ``e = q_r − q``; on such a joint they act on the angle ``θ`` and on the error
wrapped to ``(−π, π]``, the shortest rotation (for ``θ``, ``pin.difference`` gives the same).
This is the one place ftic departs from vector-space arithmetic, and only on those joints.

:class:`AngleMap` is pure NumPy: it needs only which velocity coordinates are continuous and where
each one's first configuration entry is (``robot.continuous``, ``robot.q_index``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ftic.jit import kernel

TWO_PI = 2.0 * np.pi


@kernel
def wrap_angle(x: float) -> float:
    """``x`` wrapped to ``(−π, π]``: ``π − mod(π − x, 2π)``."""
    w = np.pi - (np.pi - x) % TWO_PI
    if w <= -np.pi:  # the modulo may round up to 2π for a tiny negative argument
        w += TWO_PI
    return w


@kernel
def _wrap_each(values: np.ndarray) -> None:
    for i in range(values.size):
        values[i] = wrap_angle(values[i])


class AngleMap:
    """From a configuration ``q`` (``nq``) to the ``nv`` joint coordinates the laws use.

    Args:
        continuous: ``(nv,)`` bool, ``True`` for a continuous joint's velocity coordinate.
        q_index: ``(nv,)`` int, the index in ``q`` of each coordinate's first entry (its
            ``cos θ`` for a continuous joint, followed by ``sin θ``).

    Raises:
        ValueError: shapes that differ or are not 1-D, negative indices.
    """

    def __init__(self, continuous: ArrayLike, q_index: ArrayLike) -> None:
        cont = np.array(continuous, dtype=bool)
        idx = np.array(q_index, dtype=np.intp)
        if cont.ndim != 1 or cont.shape != idx.shape:
            raise ValueError(
                f"continuous {cont.shape} and q_index {idx.shape} must be 1-D of the same length"
            )
        if idx.size and idx.min() < 0:
            raise ValueError("q_index must be ≥ 0")
        self.continuous = cont
        self.q_index = idx
        self.nv = int(cont.size)
        #: entries of ``q`` the map reads: ``q`` needs at least this many
        self.nq = int((idx + cont).max()) + 1 if idx.size else 0
        self._cont = np.flatnonzero(cont)
        self._cos = idx[cont]
        self._sin = self._cos + 1

    @property
    def is_identity(self) -> bool:
        """``True`` when ``q`` already is the angles: no continuous joint, ``q_index = 0..nv−1``."""
        return not self._cont.size and bool(np.array_equal(self.q_index, np.arange(self.nv)))

    def to_angles(self, q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``θ`` of shape ``(..., nv)`` from ``q`` of shape ``(..., nq)``: ``atan2(q[i+1], q[i])``
        on a continuous coordinate (in ``(−π, π]``), ``q[i]`` otherwise.

        Args:
            q: configuration(s), the last axis the configuration.
            out: where to write the result (1-D ``q`` only); a new array if ``None``.
        """
        q = np.asarray(q, dtype=float)
        if out is None:
            theta = np.take(q, self.q_index, axis=-1)
        else:
            # mode="clip": the indices are valid (checked against the model), and numpy buffers
            # the output of the default mode="raise"
            theta = np.take(q, self.q_index, axis=-1, out=out, mode="clip")
        if self._cont.size:
            theta[..., self._cont] = np.arctan2(q[..., self._sin], q[..., self._cos])
        return theta

    def wrap(self, e: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``e`` with its continuous coordinates wrapped to ``(−π, π]`` (the others unchanged).

        Args:
            e: position differences, shape ``(..., nv)``.
            out: where to write (may be ``e`` itself); a new array if ``None``.
        """
        if out is None:
            out = np.array(e, dtype=float)
        elif out is not e:
            np.copyto(out, e)
        if self._cont.size:
            c = np.ascontiguousarray(out[..., self._cont], dtype=float)  # a copy: fancy index
            _wrap_each(c.reshape(-1))
            out[..., self._cont] = c
        return out

    def to_configuration(self, theta: ArrayLike, nq: int) -> np.ndarray:
        """A configuration of size ``nq`` with angles ``θ`` (the inverse of :meth:`to_angles`;
        for initial states written as angles).

        Raises:
            ValueError: ``nq`` too small for the map, or ``θ`` not of shape ``(nv,)``.
        """
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (self.nv,) or nq < self.nq:
            raise ValueError(f"expected {self.nv} angles and nq ≥ {self.nq}")
        q = np.zeros(nq)
        q[self.q_index] = theta
        q[self._cos] = np.cos(theta[self._cont])
        q[self._sin] = np.sin(theta[self._cont])
        return q
