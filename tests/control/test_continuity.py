"""The continuity term ϕ of eq. (17): exact step, settling time, no chattering."""

from __future__ import annotations

import numpy as np
import pytest

from ftic.control import Continuity, settling_time


def test_exact_solution_and_settling_time():
    k1, k2, dt = 5.0, 5.0, 1e-3
    phi0 = np.array([30.0, -10.0, 0.2, 0.0])
    phi = Continuity(k1, k2, n=4)
    phi.reset(phi0)
    T = settling_time(phi0, k1, k2)
    np.testing.assert_allclose(T, np.log1p(k1 * np.abs(phi0) / k2) / k1, rtol=1e-15)
    np.testing.assert_allclose(phi.settling_time(), T)
    c = k2 / k1
    history = []
    for k in range(1, 1500):
        phi.step(dt)
        t = k * dt
        expected = np.sign(phi0) * np.maximum((np.abs(phi0) + c) * np.exp(-k1 * t) - c, 0.0)
        np.testing.assert_allclose(phi.phi, expected, atol=1e-12)
        history.append(phi.phi.copy())
    history = np.array(history)
    times = np.arange(1, 1500) * dt
    for j in range(4):
        nonzero = times[history[:, j] != 0.0]
        last = nonzero[-1] if len(nonzero) else 0.0
        assert last <= T[j] < last + dt + 1e-12, (j, last, T[j])
    # the sign never flips and zero is absorbing: no chattering around zero
    assert np.all(history * np.sign(phi0) >= 0.0)
    assert not phi.active
    np.testing.assert_array_equal(history[-1], 0.0)


def test_explicit_euler_would_chatter():
    # The reason for the exact step: Euler on ϕ̇ = −k1 ϕ − k2 sgn ϕ oscillates around 0 with
    # amplitude ≈ k2·dt, the exact step stays at zero.
    k1, k2, dt = 5.0, 5.0, 1e-3
    x = 1.0
    tail = []
    for k in range(3000):
        x += dt * (-k1 * x - k2 * np.sign(x))
        if k > 2000:
            tail.append(x)
    assert 0.5 * k2 * dt < np.abs(tail).max() < 2 * k2 * dt
    phi = Continuity(k1, k2, n=1)
    phi.reset(np.array([1.0]))
    for _ in range(3000):
        phi.step(dt)
    assert phi.phi[0] == 0.0


def test_exact_step_matches_a_fine_integration_of_eq17():
    # Independent reference: RK4 with a 1 µs step on ϕ̇ = −k1 ϕ − k2 sgn ϕ while ϕ ≠ 0.
    k1, k2, dt = 3.0, 7.0, 1e-3
    phi = Continuity(k1, k2, n=1)
    phi.reset(np.array([4.0]))
    x, h = 4.0, 1e-6

    def f(y):
        return -k1 * y - k2 * np.sign(y)

    for _ in range(200):  # 0.2 s, well before it settles (T ≈ 0.28 s)
        phi.step(dt)
        for _ in range(round(dt / h)):
            a = f(x)
            b = f(x + 0.5 * h * a)
            c = f(x + 0.5 * h * b)
            d = f(x + h * c)
            x += h / 6 * (a + 2 * b + 2 * c + d)
        assert phi.phi[0] == pytest.approx(x, abs=1e-9)


def test_tiny_k1_loses_no_precision():
    # k1 → 0 is ϕ̇ = −k2 sgn ϕ: a linear decay, not an instant jump to zero.
    phi = Continuity(1e-300, 5.0, n=1)
    phi.reset(np.array([2.0]))
    phi.step(0.1)
    assert phi.phi[0] == pytest.approx(1.5, rel=1e-12)
    assert phi.settling_time()[0] == pytest.approx(0.3, rel=1e-9)


@pytest.mark.parametrize("settle", [0.5, 0.05])
def test_settle_raises_k1_just_enough_to_end_the_transition_in_time(settle):
    # controller.phi.settle: the smallest k1' ≥ k1 whose closed-form settling time of the
    # largest component is the bound; the decay is then eq. (17)'s closed form with k1'.
    from ftic.control.continuity import transition_gain

    k1, k2, dt = 5.0, 5.0, 1e-3
    phi0 = np.array([6.0e4, -2.0e3, 0.0])
    assert settling_time(phi0, k1, k2).max() > settle  # the paper's k1 would take longer
    gain = transition_gain(phi0, k1, k2, settle)
    assert gain > k1
    assert settling_time(phi0, gain, k2).max() <= settle
    assert settling_time(phi0, gain * (1 - 1e-9), k2).max() > settle  # no larger than needed
    phi = Continuity(k1, k2, n=3, settle=settle)
    phi.reset(phi0)
    assert phi.gain == gain
    np.testing.assert_allclose(phi.settling_time(), settling_time(phi0, gain, k2))
    c = k2 / gain
    steps = 0
    while phi.active:
        phi.step(dt)
        steps += 1
        t = steps * dt
        expected = np.sign(phi0) * np.maximum((np.abs(phi0) + c) * np.exp(-gain * t) - c, 0.0)
        np.testing.assert_allclose(phi.phi, expected, rtol=1e-9, atol=1e-9)
    assert (steps - 1) * dt <= settle


def test_settle_leaves_a_transition_that_ends_in_time_to_the_papers_k1():
    from ftic.control.continuity import transition_gain

    phi0 = np.array([0.3, -0.1])
    assert settling_time(phi0, 5.0, 5.0).max() < 0.5
    assert transition_gain(phi0, 5.0, 5.0, 0.5) == 5.0
    assert transition_gain(phi0, 5.0, 5.0, None) == 5.0
    assert transition_gain(np.zeros(2), 5.0, 5.0, 1e-3) == 5.0
    phi = Continuity(5.0, 5.0, n=2, settle=0.5)
    phi.reset(phi0)
    assert phi.gain == 5.0
    with pytest.raises(ValueError, match="settle"):
        Continuity(5.0, 5.0, n=2, settle=0.0)


def test_a_switch_records_the_bounded_transition():
    # on the allegro hand the PIM → SSM switch of generic_arm would take 1.4 s with k1 = 5
    from ftic.resources import shipped_configs
    from ftic.scenario.schema import load_scenario, robot_overrides
    from ftic.sim.builder import build

    overrides = [*robot_overrides("allegro_left_hand"), "sim.duration=7.2"]
    experiment = build(load_scenario(shipped_configs()["generic_arm"], overrides))
    assert experiment.scenario.controller.phi.settle == 0.5
    experiment.run()
    switch = next(s for s in experiment.controller.switches if s.t == pytest.approx(7.0))
    assert 0.0 < switch.settling_time <= 0.5
    assert experiment.controller.continuity.gain > 5.0
