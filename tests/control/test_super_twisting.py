"""The modified super-twisting term (13)–(15) on the scalar loop ṙ = −u + δ(t)."""

from __future__ import annotations

import numpy as np
import pytest

from ftic.analysis.metrics import convergence_time
from ftic.control import SuperTwisting
from ftic.control.super_twisting import per_joint

PAPER_GAINS = (3.0, 5.0, 8.0, 4.0)


def closed_loop(h, T, r0, delta_integral, gains=PAPER_GAINS, n=1):
    """ṙ = −u_k + δ(t) with u held over each period h; r integrated exactly (∫δ in closed form)."""
    sta = SuperTwisting(*gains, n=n)
    r = np.full(n, float(r0))
    steps = round(T / h)
    out = np.empty((steps, n))
    for k in range(steps):
        out[k] = r
        u = sta(r, h)
        r = r - h * u + (delta_integral((k + 1) * h) - delta_integral(k * h))
    return np.arange(steps) * h, out, sta


def test_output_matches_the_formula():
    sta = SuperTwisting(1.5, 2.0, 3.0, 4.0, n=3)
    sta.z[:] = [0.1, -0.2, 0.3]
    r = np.array([0.25, -4.0, 0.0])
    expected = 1.5 * np.sqrt(np.abs(r)) * np.sign(r) + 2.0 * r + sta.z
    z_next = sta.z + 0.01 * (3.0 * np.sign(r) + 4.0 * r)
    np.testing.assert_allclose(sta(r, 0.01), expected, atol=1e-15)
    np.testing.assert_allclose(sta.z, z_next, atol=1e-15)
    sta.reset()
    np.testing.assert_array_equal(sta.z, 0.0)


def test_finite_time_convergence_without_disturbance():
    # From r0 = 1 the STA reaches the O(h²) band in finite time; a purely linear law
    # (l1 = l3 = 0) with the same l2, l4 is still far away then.
    t, r, _ = closed_loop(1e-4, 6.0, 1.0, lambda t: 0.0)
    reached = convergence_time(t, np.abs(r[:, 0]), 1e-6)  # stays below from then on
    assert reached is not None and 0.1 < reached < 3.0
    t_lin, r_lin, _ = closed_loop(1e-4, 6.0, 1.0, lambda t: 0.0, gains=(0.0, 5.0, 0.0, 4.0))
    assert np.abs(r_lin[t_lin >= reached, 0]).max() > 1e-3


def test_rejects_a_disturbance_with_bounded_derivative():
    # δ(t) = 2 + sin(3t): |δ̇| ≤ 3 < l3 = 8. r → 0 and z tracks δ (z absorbs the disturbance).
    def delta_integral(t):
        return 2.0 * t - np.cos(3.0 * t) / 3.0

    h = 1e-4
    t, r, sta = closed_loop(h, 8.0, 0.5, delta_integral)
    assert np.abs(r[t > 4.0, 0]).max() < 1e-6
    delta_end = 2.0 + np.sin(3.0 * (len(t) * h))
    assert sta.z[0] == pytest.approx(delta_end, abs=5e-3)


def test_steady_sliding_error_is_second_order_in_the_period():
    # Halving the control period divides the steady band of r by about 4 (O(h²)).
    def delta_integral(t):
        return -np.cos(t)  # δ = sin t

    bands = []
    for h in (2e-3, 1e-3, 5e-4):
        t, r, _ = closed_loop(h, 20.0, 0.5, delta_integral)
        bands.append(np.abs(r[t > 10.0, 0]).max())
    ratios = [bands[0] / bands[1], bands[1] / bands[2]]
    for ratio in ratios:
        assert 3.0 < ratio < 5.5, (bands, ratios)


def test_vectorised_over_joints_with_per_joint_gains():
    # n independent loops with different gains equal n scalar loops.
    gains = ([3.0, 1.0], [5.0, 2.0], [8.0, 6.0], [4.0, 1.0])
    _, r_vec, _ = closed_loop(1e-3, 2.0, 0.3, lambda t: 0.1 * t, gains=gains, n=2)
    for j in range(2):
        _, r_j, _ = closed_loop(1e-3, 2.0, 0.3, lambda t: 0.1 * t, gains=[g[j] for g in gains])
        np.testing.assert_allclose(r_vec[:, j], r_j[:, 0], atol=1e-14)


def test_per_joint_rejects_wrong_shapes():
    np.testing.assert_array_equal(per_joint(2.0, 3), [2.0, 2.0, 2.0])
    with pytest.raises(ValueError, match=r"l1: expected a scalar or 3 values, got shape \(2,\)"):
        per_joint([1.0, 2.0], 3, "l1")


def test_changing_a_gain_takes_effect_at_once():
    # The loop caches dt·l3 and dt·l4; setting a gain must not leave a stale cache behind.
    sta = SuperTwisting(1.0, 1.0, 2.0, 3.0, n=1)
    r = np.array([0.5])
    sta(r, 0.01)
    sta.l3, sta.l4 = 20.0, 30.0
    z0 = sta.z.copy()
    sta(r, 0.01)
    np.testing.assert_allclose(sta.z - z0, 0.01 * (20.0 * 1.0 + 30.0 * 0.5), atol=1e-15)
