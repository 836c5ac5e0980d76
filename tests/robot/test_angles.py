"""Continuous joints (nq ≠ nv): the angle map against Pinocchio, and the controller on them."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ftic.control import (
    ActiveInteraction,
    AdmittanceModel,
    AngleMap,
    Continuity,
    MultiModalController,
    PassiveTracking,
    SafetyStop,
    SuperTwisting,
)
from ftic.control.supervisor import Supervisor
from ftic.robot import angle_map
from ftic.scenario.signals import Constant, Polynomial, Sine, Stack
from ftic.sim.plant import Plant
from urdf_chains import chain_urdf, model_of, plant_robot

TYPES = ["revolute", "continuous", "prismatic", "continuous"]


@pytest.fixture(scope="module")
def mixed():
    model = model_of(
        chain_urdf(TYPES, axes=["0 0 1", "0 1 0", "1 0 0", "0 0 1"], inertia=0.05, damping=0.1)
    )
    assert (model.nq, model.nv) == (6, 4)
    return model


def test_map_of_the_model(mixed):
    m = angle_map(mixed)
    np.testing.assert_array_equal(m.continuous, [False, True, False, True])
    np.testing.assert_array_equal(m.q_index, [0, 1, 3, 4])
    assert (m.nv, m.nq) == (4, 6)
    assert not m.is_identity
    assert angle_map(model_of(chain_urdf(["revolute"] * 3))).is_identity


def test_to_angles_is_pinocchio_difference_from_neutral(mixed):
    # pin.difference(neutral, q) is the angle on a continuous joint, wrapped to (−π, π].
    m = angle_map(mixed)
    rng = np.random.default_rng(1)
    qs = []
    for _ in range(20):
        theta = rng.uniform(-9.0, 9.0, size=4)
        q = pin.integrate(mixed, pin.neutral(mixed), theta)
        qs.append(q)
        expected = pin.difference(mixed, pin.neutral(mixed), q)
        np.testing.assert_allclose(m.to_angles(q), expected, atol=1e-12)
        np.testing.assert_allclose(m.to_angles(q)[[0, 2]], theta[[0, 2]], atol=0.0)
        np.testing.assert_allclose(m.to_configuration(m.to_angles(q), 6), q, atol=1e-12)
    # vectorised over rows, as a log (N, nq) would be
    stacked = m.to_angles(np.array(qs))
    np.testing.assert_array_equal(stacked, [m.to_angles(q) for q in qs])
    out = np.empty(4)
    assert m.to_angles(qs[0], out=out) is out


def test_wrap_is_pinocchio_difference_between_configurations(mixed):
    # wrap(θ2 − θ1) is the displacement pin.difference(q1, q2): shortest on continuous joints.
    m = angle_map(mixed)
    rng = np.random.default_rng(2)
    for _ in range(50):
        t1, t2 = rng.uniform(-12.0, 12.0, size=(2, 4))
        q1 = pin.integrate(mixed, pin.neutral(mixed), t1)
        q2 = pin.integrate(mixed, pin.neutral(mixed), t2)
        np.testing.assert_allclose(m.wrap(t2 - t1), pin.difference(mixed, q1, q2), atol=1e-9)


def test_wrap_range_and_the_3pi_example():
    m = AngleMap([True, False], [0, 2])
    assert m.wrap(np.array([3 * np.pi - np.pi, 7.0])).tolist() == [0.0, 7.0]
    e = np.array([np.pi, -np.pi, -1e-300, 5 * np.pi, -5 * np.pi + 1e-9, 0.0])
    w = AngleMap(np.ones(6, bool), np.arange(0, 12, 2)).wrap(e)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    np.testing.assert_allclose(np.mod(w - e + np.pi, 2 * np.pi) - np.pi, 0.0, atol=1e-9)
    assert w[0] == w[1] == np.pi
    buf = np.array([4.0, 4.0])
    assert m.wrap(buf, out=buf) is buf and buf[0] == pytest.approx(4.0 - 2 * np.pi)


def test_bad_maps_and_models_are_refused():
    with pytest.raises(ValueError, match="same length"):
        AngleMap([True], [0, 1])
    sphere = pin.Model()
    sphere.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(ValueError, match="'ball' is JointModelSpherical"):
        angle_map(sphere)


# --- the controller on a continuous joint ----------------------------------------------------

DT = 1e-3
GAINS = (3.0, 5.0, 8.0, 4.0)


def two_arms():
    """The same planar arm with joint 0 continuous (nq = 3) and revolute (nq = 2)."""
    cont = model_of(chain_urdf(["continuous", "revolute"], damping=[0.2, 0.1]))
    rev = model_of(chain_urdf(["revolute", "revolute"], damping=[0.2, 0.1]))
    return cont, rev


def controller(model, laws, starts, angles=None):
    sup = Supervisor(starts, np.inf, stop=len(laws) - 1)
    return MultiModalController(model, laws, Continuity(5.0, 5.0, model.nv), sup, DT, angles=angles)


def test_continuous_model_needs_the_angle_map():
    cont, _ = two_arms()
    with pytest.raises(ValueError, match=r"nq = 3 ≠ nv = 2 .* pass angles=AngleMap"):
        controller(cont, [SafetyStop(SuperTwisting(*GAINS, 2), DT)], [0.0])
    with pytest.raises(ValueError, match="angles map 3 coordinates"):
        controller(
            cont, [SafetyStop(SuperTwisting(*GAINS, 2), DT)], [0.0], AngleMap([0, 0, 0], [0, 1, 2])
        )


def test_pim_tracks_past_pi_as_the_revolute_arm_does():
    # The reference of joint 0 ramps from 2.5 rad through π, 2π, 3π. The continuous arm's
    # controller sees θ in (−π, π] and a reference given 2π ahead of the revolute arm's;
    # with wrapped errors both loops apply the same torques (no 2π jump at ±π) and converge.
    cont, rev = two_arms()
    angles = angle_map(cont)

    def reference(shift):
        return Stack([Polynomial([2.5 + shift, 1.5]), Sine(0.3, 2.0, 0.0, 0.2)])

    def run(model, ref, angles, q0):
        law = PassiveTracking(ref, np.full(2, 2.0), SuperTwisting(*GAINS, 2), DT)
        ctrl = controller(model, [law, SafetyStop(SuperTwisting(*GAINS, 2), DT)], [0.0], angles)
        plant = Plant(plant_robot(model, model.damping), "rk4", 1, q0)
        taus, errors = [], []
        for k in range(6000):
            tau = ctrl.step(k * DT, plant.q, plant.v, np.zeros(2))
            plant.step(tau, DT)
            taus.append(tau)
            errors.append(law.e.copy())
        return np.array(taus), np.array(errors), plant

    theta0 = np.array([2.3, 0.0])
    tau_c, e_c, plant_c = run(
        cont, reference(2 * np.pi), angles, angles.to_configuration(theta0, 3)
    )
    tau_r, e_r, plant_r = run(rev, reference(0.0), None, theta0)
    assert plant_r.q[0] > 3 * np.pi + 1.0  # the revolute arm went round more than once
    np.testing.assert_allclose(tau_c, tau_r, atol=1e-6)
    np.testing.assert_allclose(e_c, e_r, atol=1e-8)
    assert np.abs(e_c[-1000:]).max() < 1e-3
    assert np.abs(np.diff(tau_c, axis=0)).max() < 1.0  # no jump anywhere, in N·m per tick
    np.testing.assert_allclose(angles.wrap(angles.to_angles(plant_c.q) - plant_r.q), 0.0, atol=1e-6)


def test_aim_entry_wraps_the_deviation():
    # Entering AIM with θ = π − 0.1 while q_d(0) = 3π + 0.2: δ = wrap(θ − q_d) = −0.3, not
    # −2π − 0.3, and the first tick has r = 0.
    cont, _ = two_arms()
    angles = angle_map(cont)
    adm = AdmittanceModel(np.eye(2), 8 * np.eye(2), 16 * np.eye(2), DT)
    q_d = Constant([3 * np.pi + 0.2, 0.5])
    aim = ActiveInteraction(q_d, adm, np.full(2, 2.0), SuperTwisting(*GAINS, 2), DT)
    ctrl = controller(cont, [aim, SafetyStop(SuperTwisting(*GAINS, 2), DT)], [0.0], angles)
    theta = np.array([np.pi - 0.1, 0.4])
    v = np.array([0.3, 0.0])
    aim.enter(0.0, theta, v)  # as the controller calls it, with the angles
    np.testing.assert_allclose(adm.delta, [-0.3, -0.1], atol=1e-12)
    aim.sta.reset()
    ctrl.step(0.0, angles.to_configuration(theta, 3), v, np.zeros(2))
    np.testing.assert_allclose(aim.e, 0.0, atol=1e-12)
    np.testing.assert_allclose(aim.r, 0.0, atol=1e-12)
    # the reference stays within π of the joint: q_r = q_d + δ is θ + 2π, and e_a is wrapped
    assert aim.q_ref[0] == pytest.approx(theta[0] + 2 * np.pi)


def test_an_identity_map_takes_the_vector_space_path():
    # A map with no continuous joint is dropped: the controller runs the paper's arithmetic,
    # torque for torque the same as with no map.
    _, rev = two_arms()

    def torques(angles):
        law = PassiveTracking(
            Sine(0.3, 1.0, 0.0, 0.2, dim=2), np.full(2, 2.0), SuperTwisting(*GAINS, 2), DT
        )
        ctrl = controller(rev, [law, SafetyStop(SuperTwisting(*GAINS, 2), DT)], [0.0], angles)
        assert ctrl.angles is None
        q, v = np.array([0.1, -0.2]), np.array([0.3, 0.0])
        return [ctrl.step(k * DT, q, v, np.zeros(2)) for k in range(50)]

    identity = angle_map(rev)
    assert identity.is_identity
    np.testing.assert_array_equal(torques(identity), torques(None))
