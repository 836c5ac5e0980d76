"""The admittance reference model (7) and its exact zero-order-hold step."""

from __future__ import annotations

import numpy as np
import pytest

from ftic.control import AdmittanceModel
from ftic.control.admittance import expm


def test_expm_of_a_rotation_generator():
    w, t = 2.0, 0.7
    R = expm(np.array([[0.0, -w], [w, 0.0]]) * t)
    np.testing.assert_allclose(
        R, [[np.cos(w * t), -np.sin(w * t)], [np.sin(w * t), np.cos(w * t)]], atol=1e-14
    )
    np.testing.assert_allclose(
        expm(np.diag([1.0, -30.0])), np.diag(np.exp([1.0, -30.0])), rtol=1e-12
    )


def test_free_response_is_the_critically_damped_closed_form():
    # M_d = I, B_d = 8 I, K_d = 16 I: a double pole at −4, δ(t) = (δ0 + (δ̇0 + 4δ0) t) e^(−4t).
    I = np.eye(2)
    dt = 1e-3
    adm = AdmittanceModel(I, 8 * I, 16 * I, dt)
    d0, v0 = np.array([1.0, -0.5]), np.array([0.0, 2.0])
    adm.reset(d0, v0)
    zero = np.zeros(2)
    for _ in range(700):
        adm.step(zero)
    t = 0.7
    expected = (d0 + (v0 + 4 * d0) * t) * np.exp(-4 * t)
    np.testing.assert_allclose(adm.delta, expected, atol=1e-12)


@pytest.mark.parametrize(("convention", "sigma"), [("paper", 1.0), ("compliant", -1.0)])
def test_constant_torque_steady_state_and_sign(convention, sigma):
    # Eq. (6)/(7) as printed: δ∞ = −K_d⁻¹ τ_h (the robot yields against the force);
    # the compliant convention flips it.
    M = np.array([[2.0, 0.3], [0.3, 1.0]])
    B = np.diag([10.0, 6.0])
    K = np.diag([20.0, 9.0])
    adm = AdmittanceModel(M, B, K, 1e-2, convention)
    tau = np.array([4.0, -1.0])
    for _ in range(3000):
        adm.step(tau)
    np.testing.assert_allclose(adm.delta, -sigma * np.linalg.solve(K, tau), atol=1e-10)
    np.testing.assert_allclose(adm.delta_dot, 0.0, atol=1e-10)
    np.testing.assert_allclose(adm.acceleration(tau), 0.0, atol=1e-10)


def test_acceleration_is_the_model_equation():
    M = np.array([[2.0, 0.3], [0.3, 1.0]])
    B, K = np.diag([10.0, 6.0]), np.diag([20.0, 9.0])
    adm = AdmittanceModel(M, B, K, 1e-3)
    adm.reset(np.array([0.1, -0.2]), np.array([0.5, 0.3]))
    tau = np.array([1.0, 2.0])
    lhs = M @ adm.acceleration(tau) + B @ adm.delta_dot + K @ adm.delta
    np.testing.assert_allclose(lhs, -tau, atol=1e-12)
