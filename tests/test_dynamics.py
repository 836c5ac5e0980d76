"""The plant (eq. (1) with friction) and τ_h = Jᵀ f_h, against independent computations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.dynamics import InteractionJacobian, Plant
from ftic.robot import load_robot

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


@pytest.fixture(scope="module")
def arm():
    return load_robot(ROBOTS / "two_link.urdf", frame="tool")


def test_acceleration_includes_the_friction(arm):
    plant = Plant(arm)
    data = arm.model.createData()
    rng = np.random.default_rng(0)
    for _ in range(10):
        q, v, tau = rng.normal(size=2), rng.normal(size=2), rng.normal(size=2) * 5
        M = pin.crba(arm.model, data, q)
        nle = pin.nonLinearEffects(arm.model, data, q, v)
        expected = np.linalg.solve(M, tau - nle - 0.3 * v)
        np.testing.assert_allclose(plant.acceleration(q, v, tau), expected, atol=1e-10)


@pytest.mark.parametrize(("integrator", "order"), [("rk4", 4), ("euler", 1)])
def test_integrator_order(arm, integrator, order):
    # Free motion under gravity from rest: halving the step divides the error by 2^order.
    def final(substeps):
        plant = Plant(arm, integrator, substeps, q0=np.array([0.2, 0.4]))
        for _ in range(20):
            plant.step(np.zeros(2), 0.02)
        return plant.q

    ref = Plant(arm, "rk4", 400, q0=np.array([0.2, 0.4]))
    for _ in range(20):
        ref.step(np.zeros(2), 0.02)
    e1 = np.abs(final(2) - ref.q).max()
    e2 = np.abs(final(4) - ref.q).max()
    assert 2**order * 0.7 < e1 / e2 < 2**order * 1.4, (e1, e2)


def test_interaction_torque_is_virtual_work(arm):
    # τ_h·δq = f·δp: the Jacobian rows equal finite differences of the frame position.
    ia = InteractionJacobian(arm.model, arm.frame_id, 3)
    data = arm.model.createData()
    q = np.array([0.4, -1.1])
    eps = 1e-6

    def p(qq):
        pin.framesForwardKinematics(arm.model, data, qq)
        return data.oMf[arm.frame_id].translation.copy()

    J_fd = np.column_stack([(p(q + eps * e) - p(q - eps * e)) / (2 * eps) for e in np.eye(2)])
    np.testing.assert_allclose(ia.jacobian(q), J_fd, atol=1e-8)
    f = np.array([5.0, 0.0, -2.0])
    np.testing.assert_allclose(ia.torque(q, f), J_fd.T @ f, atol=1e-7)


def test_wrench_uses_all_six_rows(arm):
    ia = InteractionJacobian(arm.model, arm.frame_id, 6)
    q = np.array([0.4, -1.1])
    # a pure moment about −y turns both joints (axes are −y) one for one
    tau = ia.torque(q, np.array([0.0, 0.0, 0.0, 0.0, -2.0, 0.0]))
    np.testing.assert_allclose(tau, [2.0, 2.0], atol=1e-12)
