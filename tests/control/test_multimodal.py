"""The multi-modal controller: torque composition (NOTES §1) and continuity at switches (§3)."""

from __future__ import annotations

import bisect
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ftic.control import (
    ActiveInteraction,
    AdmittanceModel,
    Continuity,
    ModeLaw,
    MultiModalController,
    PassiveTracking,
    SafetyStop,
    SuperTwisting,
)
from ftic.control.supervisor import Supervisor
from ftic.robot import load_robot
from ftic.scenario.signals import Sine

ROBOTS = Path(__file__).resolve().parents[2] / "robots"


class FixedAcceleration(ModeLaw):
    """A test double: the law asks for a given acceleration."""

    def __init__(self, a, n):
        super().__init__(SuperTwisting(1, 1, 1, 1, n), 1e-3)
        self.a = np.asarray(a, dtype=float)

    def acceleration(self, t, q, v, tau_h):
        return self.a.copy()


@pytest.fixture(scope="module")
def arm():
    return load_robot(
        ROBOTS / "two_link.urdf", nominal=ROBOTS / "two_link_nominal.urdf", frame="tool"
    )


def controller(arm, laws, starts, R=np.inf, k1=5.0, k2=5.0):
    sup = Supervisor(starts, R, stop=len(laws) - 1)
    return MultiModalController(arm.nominal, laws, Continuity(k1, k2, 2), sup, 1e-3)


def test_torque_is_nominal_inverse_dynamics_minus_tau_h(arm):
    a = np.array([0.7, -1.3])
    ctrl = controller(arm, [FixedAcceleration(a, 2)], [0.0])
    data = arm.nominal.createData()
    rng = np.random.default_rng(2)
    for k in range(5):
        q, v, tau_h = rng.normal(size=2), rng.normal(size=2), rng.normal(size=2)
        tau = ctrl.step(k * 1e-3, q, v, tau_h)
        M0 = pin.crba(arm.nominal, data, q)
        n0 = pin.nonLinearEffects(arm.nominal, data, q, v)
        np.testing.assert_allclose(tau, M0 @ a + n0 - tau_h, atol=1e-10)


def test_switch_keeps_the_torque_and_phi_settles_on_time(arm):
    # Switch at t = 0.5 between two laws asking for very different accelerations, while τ_h
    # jumps by 10 N·m at the same tick: the torque does not move at the switch, then ϕ decays
    # to zero at the predicted settling time and the new law's torque is applied.
    dt = 1e-3
    a1, a2 = np.array([1.0, 2.0]), np.array([-20.0, 15.0])
    ctrl = controller(
        arm,
        [
            FixedAcceleration(a1, 2),
            FixedAcceleration(a2, 2),
            SafetyStop(SuperTwisting(3, 5, 8, 4, 2), dt),
        ],
        [0.0, 0.5],
    )
    q, v = np.array([0.3, 0.2]), np.array([0.0, 0.0])
    taus, phis = [], []
    T = None
    for k in range(2500):
        t = k * dt
        tau_h = np.array([1.0, 0.5]) if t < 0.5 - 1e-9 else np.array([11.0, -9.5])
        taus.append(ctrl.step(t, q, v, tau_h))
        if k == 500:
            T = ctrl.continuity.settling_time().max()
        phis.append(ctrl.tau_phi.copy())
    taus, phis = np.array(taus), np.array(phis)
    np.testing.assert_allclose(taus[500], taus[499], atol=1e-10)
    without_phi = taus[500] - phis[500]
    assert np.abs(without_phi - taus[499]).max() > 10.0  # what ϕ absorbed
    settle = 500 + int(np.ceil(T / dt))
    assert 0.05 < T < 1.8
    assert np.abs(phis[settle - 2]).max() > 0.0
    np.testing.assert_array_equal(phis[settle + 1 :], 0.0)
    data = arm.nominal.createData()
    expected = pin.rnea(arm.nominal, data, q, v, a2) - np.array([11.0, -9.5])
    np.testing.assert_allclose(taus[-1], expected, atol=1e-10)


def test_force_threshold_latches_the_stop(arm):
    dt = 1e-3
    track = PassiveTracking(
        Sine(0.1, 1.0, 0.0, 0.0, dim=2), np.full(2, 2.0), SuperTwisting(3, 5, 8, 4, 2), dt
    )
    stop = SafetyStop(SuperTwisting(3, 5, 8, 4, 2), dt)
    ctrl = controller(arm, [track, stop], [0.0], R=15.0)
    q, v = np.zeros(2), np.zeros(2)
    modes = []
    for k, f in enumerate([1.0, 14.9, 15.0, 3.0, 0.0]):
        ctrl.step(k * dt, q, v, np.zeros(2), force_norm=f)
        modes.append(ctrl.mode.name)
    assert modes == ["PIM", "PIM", "SSM", "SSM", "SSM"]
    assert ctrl.supervisor.latched_at == pytest.approx(2 * dt)
    ctrl.reset()
    ctrl.step(0.0, q, v, np.zeros(2), force_norm=0.0)
    assert ctrl.mode.name == "PIM"


def test_supervisor_counts_a_tick_a_hair_below_a_start_as_past_it():
    sup = Supervisor([0.0, 15.0], R=np.inf, stop=2)
    assert sup.select(25000 * 0.0006) == 1  # = 14.999999999999998
    assert sup.select(15.0 - 1e-6) == 0


def _bisect_select(sup: Supervisor, t: float, fn: float | None) -> int:
    """Supervisor.select as it was before its shortcut for the common tick: the latch, the
    bisection and the threshold on every tick (the oracle of the test below)."""
    if sup.latched_at is not None and sup._still_latched(t):
        return sup._latched
    i = max(bisect.bisect_right(sup.starts, t) - 1, 0)
    if fn is not None and fn >= sup.R:
        sup._segment = -1
        return sup._latch(t, i if sup.is_stop[i] else sup.stop)
    if i != sup._segment:
        if sup._segment >= 0:
            sup.trigger = "timeline"
        sup._segment = i
    return i


@settings(max_examples=200, deadline=None)
@given(
    gaps=st.lists(st.sampled_from([0.0, 0.5, 1.0, 2.5]), min_size=1, max_size=4),
    steps=st.lists(
        st.tuples(
            # a time step, or (an integer) the time of that stored start exactly
            st.one_of(st.sampled_from([0.0, 0.001, 0.25, 0.5, 1.0]), st.integers(0, 4)),
            st.one_of(st.none(), st.sampled_from([0.0, 4.9, 5.0, 7.0, math.inf, math.nan])),
            st.sampled_from(["", "", "", "release", "reset"]),
        ),
        max_size=40,
    ),
    release_after=st.sampled_from([None, 0.5, 2.0]),
    first_is_stop=st.booleans(),
)
def test_the_supervisors_shortcut_chooses_as_the_bisection(
    gaps: list[float],
    steps: list[tuple[float | int, float | None, str]],
    release_after: float | None,
    first_is_stop: bool,
) -> None:
    # Supervisor.select answers a tick in the current segment, with no latch and the force
    # below R, from the segment's [lo, hi) alone; the full path must agree on every choice and
    # trigger, across starts, latches, timed and manual releases and resets.
    starts = list(np.cumsum([0.0, *gaps]))
    is_stop = [first_is_stop] + [False] * len(gaps)
    fast, slow = (
        Supervisor(
            starts, R=5.0, stop=len(starts) - 1, is_stop=is_stop, release_after=release_after
        )
        for _ in range(2)
    )
    t = -0.5
    for dt, fn, action in steps:
        t = fast.starts[dt % len(starts)] if isinstance(dt, int) else t + dt
        for sup in (fast, slow):
            if action == "release":
                sup.release()
            elif action == "reset":
                sup.reset()
        assert fast.select(t, fn) == _bisect_select(slow, t, fn), (t, fn)
        assert (fast.trigger, fast.latched_at) == (slow.trigger, slow.latched_at)


def test_mode_entry_is_bumpless_and_restarts_z(arm):
    # Entering AIM at any state (q, q̇): q_r = q and q̇_r = q̇, so r = 0 exactly, and the STA
    # integral starts from zero; re-entering a law restarts its integral again.
    dt = 1e-3
    aim = ActiveInteraction(
        Sine([0.3, 0.2], [1.0, 2.0], [0.1, 0.4], [0.5, 0.2]),
        AdmittanceModel(np.eye(2), 8 * np.eye(2), 16 * np.eye(2), dt),
        np.full(2, 2.0),
        SuperTwisting(3, 5, 8, 4, 2),
        dt,
    )
    track = PassiveTracking(
        Sine(0.2, 1.0, 0.0, 0.1, dim=2), np.full(2, 2.0), SuperTwisting(3, 5, 8, 4, 2), dt
    )
    ctrl = controller(
        arm, [aim, track, SafetyStop(SuperTwisting(3, 5, 8, 4, 2), dt)], [0.0, 0.2, 0.4]
    )
    q, v, tau_h = np.array([0.7, -0.3]), np.array([0.4, -1.1]), np.array([1.0, 2.0])
    ctrl.step(0.0, q, v, tau_h)
    np.testing.assert_array_equal(aim.r, 0.0)
    np.testing.assert_array_equal(aim.sta.z, 0.0)  # sgn(0) = 0: nothing integrated yet
    for k in range(1, 200):
        ctrl.step(k * dt, q, v, tau_h)
    assert np.abs(aim.sta.z).max() > 0.1
    ctrl.step(0.2, q, v, tau_h)  # enter PIM
    r = track.r
    np.testing.assert_allclose(track.sta.z, dt * (8 * np.sign(r) + 4 * r), atol=1e-15)
    ctrl.reset()
    ctrl.step(0.0, q, v, tau_h)  # enter AIM again: its old integral is gone
    np.testing.assert_array_equal(aim.sta.z, 0.0)


def test_friction_compensation_adds_exactly_d_qdot(arm) -> None:
    # controller.friction_compensation: the torque is the paper's plus D_c q̇, nothing else
    import pinocchio as pin

    D = np.array([0.3, 0.7])
    q, v, tau_h = np.array([0.3, -0.2]), np.array([0.5, -1.1]), np.array([0.2, 0.1])
    a = np.array([1.5, -2.0])

    def torque(friction):
        law = FixedAcceleration(a, 2)
        ctrl = MultiModalController(
            arm.nominal,
            [law],
            Continuity(5.0, 5.0, 2),
            Supervisor([0.0], np.inf, stop=0),
            1e-3,
            friction=friction,
        )
        return ctrl.step(0.0, q, v, tau_h, force_norm=0.0)

    expected = pin.rnea(arm.nominal, arm.nominal.createData(), q, v, a) - tau_h
    np.testing.assert_allclose(torque(None), expected, atol=1e-12)
    np.testing.assert_allclose(torque(D), expected + D * v, atol=1e-12)
    np.testing.assert_allclose(torque(np.zeros(2)), expected, atol=1e-12)


def test_implicit_friction_compensation_adds_d_at_the_velocity_the_tick_reaches(arm) -> None:
    # implicit_friction: D_c (q̇ + h·a), on the first tick (a switch) and on a steady one
    D = np.array([0.3, 700.0])
    q, v, tau_h = np.array([0.3, -0.2]), np.array([0.5, -1.1]), np.array([0.2, 0.1])
    a, h = np.array([1.5, -2.0]), 1e-3
    ctrl = MultiModalController(
        arm.nominal,
        [FixedAcceleration(a, 2)],
        Continuity(5.0, 5.0, 2),
        Supervisor([0.0], np.inf, stop=0),
        h,
        friction=D,
        implicit_friction=True,
    )
    expected = pin.rnea(arm.nominal, arm.nominal.createData(), q, v, a) - tau_h + D * (v + h * a)
    for k in range(2):
        np.testing.assert_allclose(ctrl.step(k * h, q, v, tau_h), expected, atol=1e-10)


def test_implicit_compensation_realises_the_commanded_acceleration_on_a_stiff_joint(tmp_path):
    # One joint with h·λ = 50 (λ = D/M): compensating D q̇ leaves the damping to cut the
    # commanded velocity change by (1 + h·λ); D (q̇ + h·a) realises it exactly on the implicit
    # plant, v⁺ = v + h (M + hD)⁻¹ (τ − G − D v), when the controller's model is the plant's.
    from ftic.sim.plant import Plant
    from urdf_chains import chain_urdf

    path = tmp_path / "stiff.urdf"
    path.write_text(chain_urdf(["revolute"], mass=0.5, damping=0.0))
    light = load_robot(path)
    m = float(pin.crba(light.model, light.model.createData(), light.neutral())[0, 0])
    h, lam = 1e-3, 5e4
    damped = tmp_path / "stiff_damped.urdf"
    damped.write_text(chain_urdf(["revolute"], mass=0.5, damping=lam * m))
    robot = load_robot(damped)
    a = np.array([3.0])
    for implicit, gain in ((True, 1.0), (False, 1.0 / (1.0 + h * lam))):
        ctrl = MultiModalController(
            robot.nominal,
            [FixedAcceleration(a, 1)],
            Continuity(5.0, 5.0, 1),
            Supervisor([0.0], np.inf, stop=0),
            h,
            friction=robot.friction,
            implicit_friction=implicit,
        )
        plant = Plant(robot, "implicit", q0=robot.neutral(), v0=np.array([0.2]))
        v0 = plant.v.copy()
        tau = ctrl.step(0.0, plant.q, plant.v, np.zeros(1))
        plant.step(tau, h)
        np.testing.assert_allclose((plant.v - v0) / h, gain * a, rtol=1e-6)
