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


def _aim_with_walls(upper: float):
    from ftic.control import ActiveInteraction, SuperTwisting
    from ftic.scenario.signals import Constant

    I = np.eye(1)
    adm = AdmittanceModel(I, 8 * I, 16 * I, 1e-3, "compliant")
    sta = SuperTwisting(3.0, 5.0, 8.0, 4.0, n=1)
    bounds = (np.array([-1.0]), np.array([upper]))
    law = ActiveInteraction(Constant([0.0]), adm, np.array([2.0]), sta, 1e-3, bounds=bounds)
    law.enter(0.0, np.zeros(1), np.zeros(1))
    return law


def test_the_aim_reference_stops_at_the_wall_and_leaves_it_smoothly():
    # A push of 16 N·m would take q_r to 1 rad (compliant: δ∞ = K_d⁻¹ τ_h); a wall at 0.3 stops
    # it there. When the push fades, q_r leaves the wall with no step in its acceleration.
    law = _aim_with_walls(0.3)
    refs = []
    for k in range(6000):
        t = k * 1e-3
        push = 16.0 if t < 3.0 else 16.0 * np.exp(-(t - 3.0) * 3.0)
        q = law.q_ref.copy() if k else np.zeros(1)  # a perfect arm: it is where q_r was
        law.acceleration(t, q, np.zeros(1), np.array([push]))
        refs.append(law.q_ref[0])
    refs = np.array(refs)
    assert refs.max() <= 0.3 + 1e-12  # never past the wall
    assert refs[2900] > 0.3 - 1e-3  # resting against it while pushed
    assert refs[-1] < 0.05  # and back towards q_d once the push is gone
    # without the wall the same push takes it far beyond: the wall is what held it
    free = _aim_with_walls(10.0)
    for k in range(3000):
        free.acceleration(k * 1e-3, np.zeros(1), np.zeros(1), np.array([16.0]))
    assert free.q_ref[0] > 0.9
    # the reference's second difference (its acceleration) has no spike at catch or release
    acc = np.diff(refs, 2) / 1e-6
    assert np.abs(acc).max() < 20.0  # the push alone accelerates it at 16 rad/s² at most


@pytest.mark.parametrize("reading", ["joint_torque", "force"])
def test_what_drives_the_admittance_model(reading: str) -> None:
    """``controller.admittance_input``: AIM's reference ``q_r = q_d + δ`` follows (7) driven by
    ``τ_h = Jᵀ f_h`` (ours) or by the force's own components (the paper's literal reading),
    checked by stepping (7) by hand from the logged inputs, with the exact zero-order hold."""
    from ftic.resources import default_scenario
    from ftic.scenario.schema import load_scenario
    from ftic.sim.builder import build

    sets = [f"controller.admittance_input={reading}", "timeline.0.end=2", "timeline.1.start=2"]
    if reading == "force":
        sets.append("controller.admittance_components=[0, 2]")
    x = build(load_scenario(default_scenario(), sets))
    log = x.run()
    law = x.controller.laws[0]
    adm = law.admittance
    n, dt, sigma = 2, x.controller.dt, adm.sigma
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(adm.M_d, adm.K_d),
                  -np.linalg.solve(adm.M_d, adm.B_d)]])  # fmt: skip
    B = np.vstack([np.zeros((n, n)), -sigma * np.linalg.inv(adm.M_d)])
    E = expm(np.block([[A, B], [np.zeros((n, 3 * n))]]) * dt)
    Phi, Gamma = E[: 2 * n, : 2 * n], E[: 2 * n, 2 * n :]
    aim = log.mode == 0
    t = log.t[aim]
    q_d, v_d, _ = law.q_d(t)
    inputs = {"joint_torque": log.tau_h[aim], "force": log.f_h[aim][:, [0, 2]]}
    x_k = np.concatenate([log.q[0] - q_d[0], log.v[0] - v_d[0]])
    deltas = []
    for u in inputs[reading]:
        deltas.append(x_k[:n])
        x_k = Phi @ x_k + Gamma @ u
    np.testing.assert_allclose(log.q_ref[aim] - q_d, np.array(deltas), atol=1e-9)
    other = "force" if reading == "joint_torque" else "joint_torque"
    assert not np.allclose(inputs[reading], inputs[other], atol=1e-3)  # the readings differ
