"""The checks at the controller's API boundary: each sample of
:meth:`~ftic.control.multimodal.MultiModalController.step` (and of
:meth:`~ftic.sim.plant.Plant.step`) is a finite real vector of the model's size, checked once per
call and never in the loop's ticks; the constructor's angle map and effort limits fit the model.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ftic.jit import kernel
from ftic.robot.angles import AngleMap


def checked_angles(angles: AngleMap | None, nq: int, nv: int) -> AngleMap | None:
    """The angle map the laws see ``q`` through, for a model of ``nq`` coordinates and ``nv``
    velocities: ``None`` where ``q`` already is the angles.

    Raises:
        ValueError: the map does not fit the model, or a model with continuous joints has none.
    """
    if angles is not None and (angles.nv != nv or angles.nq > nq):
        raise ValueError(
            f"angles map {angles.nv} coordinates from nq ≥ {angles.nq}; the model has "
            f"nv = {nv}, nq = {nq}"
        )
    if angles is not None and angles.is_identity and nq == nv:
        return None  # q already is the angles: the vector-space path, at its cost
    if angles is None and nq != nv:
        raise ValueError(
            f"the model has nq = {nq} ≠ nv = {nv} (continuous joints): pass angles="
            "AngleMap(...) so the laws see joint angles"
        )
    return angles


def effort_limits(effort_limit: ArrayLike | None, nv: int) -> np.ndarray | None:
    """The per-joint torque limit the command is clamped to (``None``: no clamp).

    Raises:
        ValueError: a limit is not > 0.
    """
    if effort_limit is None:
        return None
    limit = np.array(np.broadcast_to(np.asarray(effort_limit, dtype=float), (nv,)))
    if not np.all(limit > 0.0):
        raise ValueError(f"effort_limit must be > 0 (inf for none), got {limit}")
    return None if np.all(np.isinf(limit)) else limit


@kernel
def all_finite(x: np.ndarray) -> bool:
    """Whether every entry of ``x`` is finite (a compiled loop: a fifth of
    ``np.isfinite(x).all()``'s cost on a few joints, paid three times a :meth:`step`)."""
    for i in range(x.size):
        if not np.isfinite(x[i]):
            return False
    return True


def checked_vector(name: str, x: object, n: int, *, finite: bool = True) -> np.ndarray:
    """``x`` as the C-contiguous ``(n,)`` float64 array the kernels read, checked once at an API
    boundary (the loop's ticks call the unchecked halves): an array of that type passes as is,
    other real arrays of the shape are converted.

    Raises:
        ValueError: ``x`` is not a real array of shape ``(n,)``, or (``finite``) has a NaN or an
            infinite entry; the message names ``name``.
    """
    a = x if type(x) is np.ndarray else np.asarray(x)
    if a.shape != (n,) or a.dtype.kind not in "fiu":
        got = f"shape {a.shape}" if a.dtype.kind in "fiu" else f"dtype {a.dtype}"
        raise ValueError(f"{name} must be a real array of shape ({n},), got {got}")
    if a.dtype != np.float64 or not a.flags.c_contiguous:
        a = np.ascontiguousarray(a, dtype=np.float64)
    if finite and not all_finite(a):
        bad = int(np.flatnonzero(~np.isfinite(a))[0])
        raise ValueError(f"{name}[{bad}] = {a[bad]} is not finite: the sample is refused")
    return a


def checked_force(force: object, components: np.ndarray | None) -> np.ndarray:
    """``force`` of :meth:`MultiModalController.step`: a finite real vector holding every
    component of ``components`` (``None``: any length).

    Raises:
        ValueError: it is not, naming ``force``.
    """
    f = np.asarray(force)
    need = 0 if components is None or components.size == 0 else int(components.max()) + 1
    if f.ndim != 1 or f.size < need:
        raise ValueError(f"force must be a real array of shape (n,), n ≥ {need}, got {f.shape}")
    return checked_vector("force", f, f.size)
