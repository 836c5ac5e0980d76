"""Effort saturation of the controller's torque and the anti-windup of the STA integrals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.control import (
    Continuity,
    ModeLaw,
    MultiModalController,
    PassiveTracking,
    SafetyStop,
    SuperTwisting,
)
from ftic.control.supervisor import Supervisor
from ftic.resources import default_scenario
from ftic.robot import load_robot
from ftic.scenario.schema import load_scenario
from ftic.scenario.signals import Constant
from ftic.sim.builder import build
from ftic.sim.loop import simulate
from ftic.sim.plant import Plant

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
DT = 1e-3
GAINS = (3.0, 5.0, 8.0, 4.0)


@pytest.fixture(scope="module")
def arm():
    return load_robot(ROBOTS / "two_link.urdf", frame="tool")


class DriveWithSTA(ModeLaw):
    """A test double: ``a = a0 + STA(r)`` with a given sliding variable ``r``."""

    def __init__(self, a0, r, n=2):
        super().__init__(SuperTwisting(*GAINS, n), DT)
        self.a0 = np.asarray(a0, dtype=float)
        self.r_given = np.asarray(r, dtype=float)

    def acceleration(self, t, q, v, tau_h):
        self.r = self.r_given.copy()
        return self.a0 + self.sta(self.r, self.dt)


def controller(arm, laws, starts=(0.0,), **kw):
    sup = Supervisor(list(starts), np.inf, stop=len(laws) - 1)
    return MultiModalController(arm.nominal, laws, Continuity(5.0, 5.0, 2), sup, DT, **kw)


def test_the_returned_torque_is_clamped_and_flagged(arm):
    law = DriveWithSTA([60.0, -1.0], [0.0, 0.0])
    limit = np.array([150.0, 60.0])
    stop = SafetyStop(SuperTwisting(*GAINS, 2), DT)
    ctrl = controller(arm, [law, stop], effort_limit=limit)
    free = controller(arm, [DriveWithSTA([60.0, -1.0], [0.0, 0.0]), stop])
    q, v, tau_h = np.array([0.3, 0.2]), np.array([0.5, -0.1]), np.array([4.0, -3.0])
    tau = ctrl.step(0.0, q, v, tau_h)
    raw = free.step(0.0, q, v, tau_h)
    data = arm.nominal.createData()
    np.testing.assert_allclose(raw, pin.rnea(arm.nominal, data, q, v, law.a0) - tau_h, atol=1e-10)
    assert raw[0] > 150.0 and abs(raw[1]) < 60.0  # 193, 53
    np.testing.assert_array_equal(tau, np.clip(raw, -limit, limit))
    np.testing.assert_array_equal(ctrl.saturated, [True, False])
    assert ctrl.tau is tau
    np.testing.assert_array_equal(free.saturated, [False, False])  # no limits: never


def test_conditional_integration_rule(arm):
    # Joint 0 clamped at +τ_max: an increment of z0 with the sign of the excess (r0 > 0) is
    # dropped, one against it (r0 < 0) is kept. Joint 1 is not clamped and always integrates.
    limit = np.array([50.0, 400.0])
    q, v = np.array([0.3, 0.2]), np.zeros(2)
    for r, kept in (([0.5, 0.2], [False, True]), ([-0.5, 0.2], [True, True])):
        law = DriveWithSTA([60.0, 0.0], r)
        ctrl = controller(arm, [law, SafetyStop(SuperTwisting(*GAINS, 2), DT)], effort_limit=limit)
        increment = DT * (8.0 * np.sign(r) + 4.0 * np.asarray(r))
        z = np.zeros(2)
        for k in range(5):
            ctrl.step(k * DT, q, v, np.zeros(2))
            assert ctrl.saturated.tolist() == [True, False]
            z = z + np.where(kept, increment, 0.0)
            np.testing.assert_allclose(law.sta.z, z, atol=1e-15)
    # without anti-windup every increment is kept
    law = DriveWithSTA([60.0, 0.0], [0.5, 0.2])
    ctrl = controller(
        arm,
        [law, SafetyStop(SuperTwisting(*GAINS, 2), DT)],
        effort_limit=limit,
        anti_windup=False,
    )
    for k in range(5):
        ctrl.step(k * DT, q, v, np.zeros(2))
    np.testing.assert_allclose(law.sta.z, 5 * DT * (8.0 + 4.0 * np.array([0.5, 0.2])), atol=1e-14)


def test_continuity_starts_from_the_applied_torque(arm):
    # A switch out of a clamped law: ϕ(t_k) is solved from the torque that was applied (at
    # the limit), M0 ϕ = τ_{k−1} − τ_S,k, not from the unclamped demand.
    limit = np.array([50.0, 40.0])
    a1, a2 = np.array([80.0, 0.0]), np.array([1.0, 1.0])
    laws = [DriveWithSTA(a1, [0.0, 0.0]), DriveWithSTA(a2, [0.0, 0.0])]
    ctrl = controller(
        arm, [*laws, SafetyStop(SuperTwisting(*GAINS, 2), DT)], [0.0, 0.01], effort_limit=limit
    )
    q, v = np.array([0.3, 0.2]), np.zeros(2)
    taus = [ctrl.step(k * DT, q, v, np.zeros(2)).copy() for k in range(10)]
    assert taus[-1][0] == 50.0
    data = arm.nominal.createData()
    demand = pin.rnea(arm.nominal, data, q, v, a1)
    assert demand[0] > 200.0
    tau_switch = ctrl.step(0.01, q, v, np.zeros(2))
    tau_S = pin.rnea(arm.nominal, data, q, v, a2)
    np.testing.assert_allclose(ctrl.tau_phi, taus[-1] - tau_S, atol=1e-10)
    np.testing.assert_allclose(tau_switch, taus[-1], atol=1e-10)
    for k in range(11, 3000):  # ϕ settles; the new law's torque is applied, unclamped
        tau = ctrl.step(k * DT, q, v, np.zeros(2))
    np.testing.assert_allclose(tau, tau_S, atol=1e-10)
    assert not ctrl.saturated.any()


def test_effort_limits_are_checked(arm):
    laws = [SafetyStop(SuperTwisting(*GAINS, 2), DT)] * 2
    for bad in ([0.0, 1.0], [np.nan, 1.0], [-1.0, 1.0], [1.0, 2.0, 3.0]):
        with pytest.raises(ValueError):
            controller(arm, laws, effort_limit=bad)
    assert controller(arm, laws, effort_limit=np.inf).effort_limit is None
    np.testing.assert_array_equal(controller(arm, laws, effort_limit=7.0).effort_limit, [7.0, 7.0])


def held_then_released(arm, hold, anti_windup, after=5.0):
    """PIM towards q̄_r = [0.6, 0.4] from q = 0, the arm held at q = 0 for ``hold`` seconds
    (a person or an obstacle) with both torques clamped, then released."""
    target = np.array([0.6, 0.4])
    law = PassiveTracking(Constant(target), np.full(2, 2.0), SuperTwisting(*GAINS, 2), DT)
    ctrl = controller(
        arm,
        [law, SafetyStop(SuperTwisting(*GAINS, 2), DT)],
        effort_limit=np.array([35.0, 10.0]),  # gravity alone needs 24.3 and 5.5 N·m at q = 0
        anti_windup=anti_windup,
    )
    plant = Plant(arm, "rk4", 1, np.zeros(2))
    n_hold = round(hold / DT)
    qs, sat = [], []
    for k in range(n_hold + round(after / DT)):
        tau = ctrl.step(k * DT, plant.q, plant.v, np.zeros(2))
        if k == n_hold:
            z_release = law.sta.z.copy()
        if k >= n_hold:
            plant.step(tau, DT)
        qs.append(plant.q.copy())
        sat.append(ctrl.saturated.copy())
    qs, sat = np.array(qs), np.array(sat)
    overshoot = (qs[n_hold:] - target).max()  # past the target on either joint [rad]
    return {
        "overshoot": max(overshoot, 0.0),
        "final_error": np.abs(qs[-500:] - target).max(),
        "saturated_while_held": sat[:n_hold].mean(axis=0),
        "z_release": z_release,
    }


def test_anti_windup_overshoot_does_not_grow_with_the_time_saturated(arm):
    short, long = (held_then_released(arm, hold, True) for hold in (1.0, 3.0))
    for run in (short, long):
        np.testing.assert_array_equal(run["saturated_while_held"], 1.0)
        assert run["final_error"] < 1e-3  # it recovers and tracks
        assert np.abs(run["z_release"]).max() < 1e-12  # nothing integrated while clamped
    assert long["overshoot"] <= short["overshoot"] + 1e-3
    assert long["overshoot"] < 0.01


def test_without_anti_windup_the_overshoot_grows_with_the_time_saturated(arm):
    # The same runs with every increment kept: z winds up by about dt·(l3 + l4·r) per tick while
    # held, and the arm overshoots by more the longer it was held.
    short, long = (held_then_released(arm, hold, False) for hold in (1.0, 3.0))
    assert short["overshoot"] > 0.3
    assert long["overshoot"] > 2.5 * short["overshoot"]
    assert np.abs(long["z_release"]).min() > 2.5 * np.abs(short["z_release"]).max()


def test_paper_run_is_unchanged_by_limits_it_never_reaches():
    # The paper's torques stay below the URDF's 500 N·m: clamping there changes no bit.
    s = load_scenario(default_scenario(), ["timeline.2.end=16.0"])
    runs = []
    for limit in (None, 500.0):
        e = build(s)
        c = e.controller
        e.controller = MultiModalController(
            c.model, c.laws, c.continuity, c.supervisor, c.dt, effort_limit=limit
        )
        runs.append((simulate(e.controller, e.plant, e.interaction, e.force, 16.0), e.controller))
    (free, _), (limited, ctrl) = runs
    assert np.abs(free.tau).max() < 500.0
    for name in ("q", "v", "tau", "phi", "r"):
        np.testing.assert_array_equal(getattr(free, name), getattr(limited, name))
    assert not ctrl.saturated.any()
