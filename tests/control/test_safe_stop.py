"""Issue 20: a safety stop that never speeds the arm up, with a continuous torque.

Every shipped scenario and a handful of catalogued arms (``generic_arm --robot NAME``: a timed and
a forced stop each) against the issue's bounds; the integral hand-over and the force ramp against
one step of eqs. (11), (15), (17) written out with NumPy; the paper's literal law (one option
away) still reproducing its 2.13 rad/s surge.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ftic.analysis.metrics import segment_metrics
from ftic.control import Mode
from ftic.control.multimodal import MultiModalController
from ftic.resources import shipped_configs
from ftic.scenario import load_scenario, robot_overrides
from ftic.sim.builder import build

#: ``--set`` overrides of the paper's literal law (eqs. (13)–(17) as printed).
LITERAL = ["controller.ssm.handover=none", "controller.phi.force_ramp=0"]


def stop_figures(result, dt):
    """Per stop: speed at the command, peak after it, largest travel of a joint, the speed at
    its end and its length, from the log."""
    out = []
    for seg in result.segments:
        if seg.mode is not Mode.SSM:
            continue
        v = result.v[seg.first : seg.stop]
        speed = np.abs(v).max(axis=1)
        travel = np.abs(v).sum(axis=0) * dt
        out.append((speed[0], speed.max(), travel.max(), speed[-1], (seg.stop - seg.first) * dt))
    return out


def check(result, *, ratio, offset, travel, stopped):
    """The issue's bounds on every stop of a run, and the continuity of the torque across every
    switch (against the largest step inside a segment, the force ramps included)."""
    dt = result.dt
    figures = stop_figures(result, dt)
    assert figures, "no stop in this run"
    for v0, peak, path, end, length in figures:
        assert peak <= ratio * v0 + offset, (v0, peak)
        assert path <= travel, path
        if length >= 2.0 - 1e-9:
            assert end < stopped, end
    metrics = segment_metrics(result)
    inside = max(m.max_torque_step for m in metrics)
    for m in metrics[1:]:
        assert m.switch_torque_step <= 1.25 * inside, (m.start, m.switch_torque_step, inside)


@pytest.mark.parametrize(
    "config",
    ["paper_two_link", "force_triggered_stop", "panda_compliant", "recorded_push",
     "recorded_push_panda"],
)  # fmt: skip
def test_every_shipped_stop_keeps_below_its_speed_at_the_command(config):
    result = build(load_scenario(shipped_configs()[config])).run()
    check(result, ratio=1.05, offset=0.01, travel=0.15, stopped=1e-4)


@pytest.mark.parametrize("robot", [None, "so101", "ur5", "double_pendulum", "kinova"])
def test_generic_arm_stops_timed_and_forced_on_catalogued_arms(robot):
    s = load_scenario(shipped_configs()["generic_arm"], robot_overrides(robot))
    result = build(s).run()
    assert [seg.forced for seg in result.segments if seg.mode is Mode.SSM] == [False, True]
    check(result, ratio=1.1, offset=0.02, travel=0.2, stopped=1e-3)


def test_the_literal_law_is_one_option_away_and_still_surges():
    result = build(load_scenario(shipped_configs()["paper_two_link"], LITERAL)).run()
    ((v0, peak, path, _, _),) = stop_figures(result, result.dt)
    assert v0 == pytest.approx(0.157, abs=1e-3)
    assert peak == pytest.approx(2.13, abs=0.01)  # the surge of issue 20
    assert path == pytest.approx(1.27, abs=0.01)
    with pytest.raises(AssertionError):  # the bounds do fail on it
        check(result, ratio=1.05, offset=0.01, travel=0.15, stopped=1e-4)


def test_the_hand_over_and_the_force_ramp_against_the_equations():
    """PIM ticks, then the stop with a force step, on states we choose: the controller's torque
    of the stop's second tick is eqs. (11), (15), (17) with ``z`` handed over, ``ϕ`` without the
    force's jump and the jump on the ramp, written out here with NumPy and Pinocchio."""
    ex = build(load_scenario(shipped_configs()["paper_two_link"]))
    c = ex.controller
    model, data = c.model, c.model.createData()
    pim, stop = 1, 2
    assert c.laws[pim].mode is Mode.PIM and c.laws[stop].mode is Mode.SSM
    h = c.dt
    rng = np.random.default_rng(20)
    q, v = np.array([0.3, 0.2]), np.array([0.1, -0.05])
    for j in range(200):  # PIM long enough for its integral to hold something
        t = 8.0 + j * h
        tau_h = np.array([2.0, 1.0]) + 0.01 * np.sin(t)
        c.step(t, q + 1e-3 * j * v, v, tau_h, law=pim)
    z_pim, tau_before, tau_h_before = c.laws[pim].sta.z.copy(), c.tau.copy(), tau_h.copy()
    assert np.abs(z_pim).max() > 0.1

    t = 8.0 + 200 * h
    qk, vk = q + 0.2 * v, v + rng.normal(0.0, 0.01, 2)
    tau_hk = tau_h_before + np.array([9.0, -4.0])  # the force steps with the switch
    tau_k = c.step(t, qk, vk, tau_hk, law=stop)
    np.testing.assert_allclose(tau_k, tau_before, atol=1e-10)  # continuous at the switch

    sta = c.laws[stop].sta
    l1, l2, l3, l4 = sta.l1, sta.l2, sta.l3, sta.l4
    z0 = -z_pim  # (15) has −STA(q̇): σ_SSM σ_PIM = −1
    a_k = -(l1 * np.sqrt(np.abs(vk)) * np.sign(vk) + l2 * vk + z0)
    tau_S = pin.rnea(model, data, qk, vk, a_k) - tau_hk
    rho = tau_hk - tau_h_before  # the force's jump, on the ramp
    M0 = pin.crba(model, data, qk)
    M0 = np.triu(M0) + np.triu(M0, 1).T
    phi0 = np.linalg.solve(M0, tau_before - tau_S - rho)
    np.testing.assert_allclose(c.switches[-1].tau_phi, M0 @ phi0, atol=1e-9)  # ϕ, not the ramp

    q1, v1 = qk + h * vk, vk * 0.99
    tau_h1 = tau_hk + 0.01
    tau_1 = c.step(t + h, q1, v1, tau_h1, law=stop)
    z1 = z0 + h * (l3 * np.sign(vk) + l4 * vk)
    a_1 = -(l1 * np.sqrt(np.abs(v1)) * np.sign(v1) + l2 * v1 + z1)
    k1, k2 = c.continuity.gain, c.continuity.k2
    phi1 = np.sign(phi0) * np.maximum(
        np.abs(phi0) * np.exp(-k1 * h) - k2 / k1 * (1 - np.exp(-k1 * h)), 0.0
    )
    M1 = pin.crba(model, data, q1)
    M1 = np.triu(M1) + np.triu(M1, 1).T
    N = c.ramp_ticks
    assert N == 10
    expected = pin.rnea(model, data, q1, v1, a_1) - tau_h1 + M1 @ phi1 + (N - 1) / N * rho
    np.testing.assert_allclose(tau_1, expected, atol=1e-9)
    np.testing.assert_allclose(sta.z, z1 + h * (l3 * np.sign(v1) + l4 * v1), atol=1e-12)


def test_without_the_hand_over_the_stop_integral_restarts_at_zero():
    ex = build(load_scenario(shipped_configs()["paper_two_link"], LITERAL))
    c = ex.controller
    q, v = np.array([0.3, 0.2]), np.array([0.1, -0.05])
    for j in range(100):
        c.step(8.0 + j * c.dt, q, v, np.zeros(2), law=1)
    assert np.abs(c.laws[1].sta.z).max() > 0.1
    c.step(8.1, q, v, np.zeros(2), law=2)
    sta = c.laws[2].sta
    np.testing.assert_allclose(sta.z, c.dt * (sta.l3 * np.sign(v) + sta.l4 * v), atol=1e-15)
    assert c.ramp_ticks == 0 and c.handover == frozenset()


def test_a_controller_built_by_hand_stops_as_a_scenarios_does():
    """``MultiModalController``'s own defaults are the scenario's safe stop (the integral handed
    over, the force on a ramp), not the paper's literal law: the README's own loop and a user's
    code that builds the class get the same torques, bit for bit, as ``ftic run``."""
    s = load_scenario(shipped_configs()["paper_two_link"])
    ours, theirs = build(s), build(s)
    c = theirs.controller
    by_hand = MultiModalController(
        c.model, c.laws, c.continuity, c.supervisor, c.dt, effort_limit=c.effort_limit
    )
    assert by_hand.handover == ours.controller.handover == {Mode.SSM}
    assert by_hand.ramp_ticks == ours.controller.ramp_ticks == 10
    theirs.controller = by_hand
    a, b = ours.run(), theirs.run()
    assert [seg.mode for seg in a.segments] == [seg.mode for seg in b.segments]
    np.testing.assert_array_equal(a.tau, b.tau)
