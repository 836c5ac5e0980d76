"""Baseline laws to judge the paper's against (``controller.type``; ``docs/controllers.md``).

Each baseline runs inside the same mode machinery as the paper's law
(:class:`~ftic.control.baseline_controller.BaselineController`): the timeline and the supervisor
pick the mode, the mode law computes its reference ``[q_r, q̇_r, q̈_r]`` and position error ``e``
exactly as for the paper's law (AIM: the admittance reference (7); PIM: ``q̄_r``; SSM: the stop
target ``q̇_r = q̈_r = 0``, ``e = 0``), and only the law below turns them into a torque. Every
law compensates the measured human torque (``−τ_h``), as the paper's does, and none has a
continuity term ϕ.

The gains are in acceleration units: the controller multiplies the laws' accelerations by the
nominal ``M0(q)`` (RNEA), so one set of defaults fits every arm. With ``ė = q̇_r − q̇``:

* ``ctc`` (computed torque): ``a = q̈_r + k_d ė + k_p e``, ``τ = M0 a + C0 q̇ + G0 − τ_h``;
* ``pd_gravity``: ``a = k_d ė + k_p e``, ``τ = M0 a + G0 − τ_h`` (no feed-forward, no Coriolis);
* ``smc`` (first-order sliding mode, boundary layer ``w``): ``s = ė + Λe``,
  ``a = q̈_r + Λė + k_s·sat(s/w)``, ``τ = M0 a + C0 q̇ + G0 − τ_h``;
* ``adaptive`` (Slotine & Li 1987): ``q̇_a = q̇_r + Λe``, ``q̈_a = q̈_r + Λė``, ``s = q̇_a − q̇``,
  ``τ = Y(q, q̇, q̇_a, q̈_a)·θ̂ + M0 k_d s − τ_h``, ``dθ̂/dt = Γ Yᵀ s``, ``Y`` from Pinocchio's
  joint torque regressor (the controller's torque composition; see there for the ``C q̇_a``
  term) and θ̂ starting at the nominal model's inertial parameters.

The ``sta`` baseline (standard super-twisting) is the paper's law with ``l2 = l4 = 0``
(:func:`~ftic.control.super_twisting.twist`), so it needs no kernel of its own.
"""

from __future__ import annotations

import numpy as np

from ftic.jit import kernel

#: Rows of a baseline's gain table ``(5, n)``: sliding-surface gain Λ, ``k_p``, ``k_d``,
#: switching gain ``k_s``, boundary-layer width ``w``.
LAMBDA, KP, KD, KS, WIDTH = range(5)


@kernel
def computed_torque(
    ref: np.ndarray, e: np.ndarray, v: np.ndarray, g: np.ndarray, a: np.ndarray
) -> None:
    """``ctc``: ``a = q̈_r + k_d (q̇_r − q̇) + k_p e`` per joint (``ref = [q_r, q̇_r, q̈_r]``)."""
    n = v.size
    for i in range(n):
        a[i] = ref[2 * n + i] + g[KD, i] * (ref[n + i] - v[i]) + g[KP, i] * e[i]


@kernel
def pd_gravity(ref: np.ndarray, e: np.ndarray, v: np.ndarray, g: np.ndarray, a: np.ndarray) -> None:
    """``pd_gravity``: ``a = k_d (q̇_r − q̇) + k_p e``; the controller adds ``G0`` only."""
    n = v.size
    for i in range(n):
        a[i] = g[KD, i] * (ref[n + i] - v[i]) + g[KP, i] * e[i]


@kernel
def sliding_mode(
    ref: np.ndarray, e: np.ndarray, v: np.ndarray, g: np.ndarray, a: np.ndarray
) -> None:
    """``smc``: ``s = ė + Λe``, ``a = q̈_r + Λė + k_s·sat(s/w)``, ``sat(x) = clip(x, −1, 1)``."""
    n = v.size
    for i in range(n):
        de = ref[n + i] - v[i]
        s = de + g[LAMBDA, i] * e[i]
        x = min(max(s / g[WIDTH, i], -1.0), 1.0)
        a[i] = ref[2 * n + i] + g[LAMBDA, i] * de + g[KS, i] * x


@kernel
def slotine_li_reference(
    ref: np.ndarray, e: np.ndarray, v: np.ndarray, g: np.ndarray, work: np.ndarray
) -> None:
    """``adaptive``, the reference velocity and acceleration of Slotine–Li and its sliding
    variable: ``work = [q̇_a, q̈_a, s, q̇ + q̇_a, q̇ − q̇_a]`` with ``q̇_a = q̇_r + Λe``,
    ``q̈_a = q̈_r + Λė``, ``s = q̇_a − q̇`` (the last two for the regressor's polarisation)."""
    n = v.size
    for i in range(n):
        de = ref[n + i] - v[i]
        va = ref[n + i] + g[LAMBDA, i] * e[i]
        work[i] = va
        work[n + i] = ref[2 * n + i] + g[LAMBDA, i] * de
        work[2 * n + i] = va - v[i]
        work[3 * n + i] = v[i] + va
        work[4 * n + i] = v[i] - va


@kernel
def slotine_li(
    Y: np.ndarray,
    theta: np.ndarray,
    gamma_h: np.ndarray,
    kds: np.ndarray,
    s: np.ndarray,
    tau: np.ndarray,
    theta0: np.ndarray,
    leak_h: np.ndarray,
) -> None:
    """``adaptive``: ``τ = Y θ̂ + kds`` (``kds = M0 k_d s``, computed by the controller), then
    ``θ̂ ← θ̂ + h Γ (Yᵀ s − σ (θ̂ − θ̂0))`` (explicit Euler over the tick; ``gamma_h = h·Γ`` and
    ``leak_h = h·Γ·σ`` per parameter: σ-modification, 0 for none)."""
    n, p = Y.shape
    for i in range(n):
        x = kds[i]
        for j in range(p):
            x += Y[i, j] * theta[j]
        tau[i] = x
    for j in range(p):
        x = 0.0
        for i in range(n):
            x += Y[i, j] * s[i]
        theta[j] += gamma_h[j] * x - leak_h[j] * (theta[j] - theta0[j])
