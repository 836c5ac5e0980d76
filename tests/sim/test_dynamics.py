"""The plant (eq. (1) with friction), its integrators and their stability check, and
τ_h = Jᵀ f_h, against closed forms, finite differences and Pinocchio."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.errors import ConfigError
from ftic.robot import angle_map, load_robot
from ftic.sim.plant import (
    AUTO_MARGIN,
    EULER_BOUND,
    RK4_BOUND,
    InteractionJacobian,
    Plant,
    choose_integrator,
    damping_stiffness,
)
from urdf_chains import chain_urdf, model_of, plant_robot

ROBOTS = Path(__file__).resolve().parents[2] / "robots"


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


# --- implicit joint damping and the stability check ------------------------------------------


def one_joint(inertia=0.02, damping=1.0):
    """A 1-DOF arm turning about the vertical: no gravity torque, ``M = inertia`` exactly (the
    link's centre of mass is on the axis), ``D = damping``."""
    model = model_of(chain_urdf(["revolute"], mass=1.0, length=0.0, inertia=inertia))
    return plant_robot(model, [damping])


def test_implicit_matches_the_closed_form_of_its_scheme():
    # M v̇ = τ − D v: v⁺ = (M v + hτ)/(M + hD), so v_k = v∞ + (v0 − v∞) ρᵏ with ρ = M/(M + hD),
    # v∞ = τ/D, and q_k = q0 + h Σ_{j=1..k} v_j.
    I, D, tau, h = 0.02, 1.0, 0.3, 0.2  # h·D/M = 10
    robot = one_joint(I, D)
    assert pin.crba(robot.model, robot.model.createData(), np.zeros(1))[0, 0] == pytest.approx(I)
    plant = Plant(robot, "implicit", q0=np.array([0.1]), v0=np.array([2.0]))
    rho, v_inf = I / (I + h * D), tau / D
    qs, vs = [], []
    for _ in range(30):
        plant.step(np.array([tau]), h)
        qs.append(plant.q[0])
        vs.append(plant.v[0])
    k = np.arange(1, 31)
    v_exact = v_inf + (2.0 - v_inf) * rho**k
    q_exact = 0.1 + h * (k * v_inf + (2.0 - v_inf) * rho * (1 - rho**k) / (1 - rho))
    np.testing.assert_allclose(vs, v_exact, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(qs, q_exact, rtol=1e-12, atol=1e-12)


def test_implicit_is_stable_where_rk4_blows_up():
    # h·D/M = 10 ≫ 2.785: RK4 multiplies v − v∞ by R(−10) ≈ 291 per step; the implicit scheme
    # by ρ = 1/11.
    robot = one_joint(0.02, 1.0)
    h = 0.2
    assert damping_stiffness(robot, np.zeros(1), h) == pytest.approx(10.0)
    rk4 = Plant(robot, "rk4", v0=np.array([1.0]))
    imp = Plant(robot, "implicit", v0=np.array([1.0]))
    for _ in range(10):
        rk4.step(np.zeros(1), h)
        imp.step(np.zeros(1), h)
    assert abs(rk4.v[0]) > 1e20
    assert 0.0 < imp.v[0] < 1e-10


@pytest.mark.parametrize(("integrator", "bound"), [("rk4", RK4_BOUND), ("euler", EULER_BOUND)])
def test_explicit_bounds_are_where_the_plant_turns_unstable(integrator, bound):
    # The constants are the plant's own limits: on v̇ = −(D/M) v a step with h·D/M 1 % inside
    # the bound damps v, 1 % outside it amplifies v.
    robot = one_joint(0.02, 1.0)
    growth = {}
    for factor in (0.99, 1.01):
        h = factor * bound * 0.02 / 1.0
        plant = Plant(robot, integrator, v0=np.array([1.0]))
        for _ in range(400):
            plant.step(np.zeros(1), h)
        growth[factor] = abs(plant.v[0])
    assert growth[0.99] < 0.1
    assert growth[1.01] > 10.0
    roots = np.roots([1, 4, 12, 24])  # 1 + z + z²/2 + z³/6 + z⁴/24 = 1, z ≠ 0
    real = roots[np.abs(roots.imag) < 1e-12].real
    assert RK4_BOUND == pytest.approx(-real[0], rel=1e-14)


def test_implicit_reports_the_realised_acceleration(arm):
    # (v⁺ − v)/dt over the control step: with stiff damping the start acceleration −D v/M is
    # meaningless (what e_im of Fig. 2 needs is the motion's own acceleration)
    plant = Plant(arm, "implicit", 3, q0=np.array([0.2, -0.4]), v0=np.array([0.5, 1.0]))
    tau = np.array([3.0, -1.0])
    v = plant.v.copy()
    plant.step(tau, 0.01)
    np.testing.assert_allclose(plant.a, (plant.v - v) / 0.01, rtol=1e-12)
    assert not np.allclose(plant.a, plant.acceleration(plant.q, v, tau))


def test_implicit_step_against_pinocchio(arm):
    # One step by hand: v⁺ = v + h (M + hD)⁻¹ (τ − C q̇ − G − D v), q⁺ = q + h v⁺.
    q, v, tau, h = np.array([0.3, 0.7]), np.array([-0.4, 1.2]), np.array([5.0, 2.0]), 0.01
    data = arm.model.createData()
    M = pin.crba(arm.model, data, q)
    f = tau - pin.rnea(arm.model, data, q, v, np.zeros(2)) - 0.3 * v
    v1 = v + h * np.linalg.solve(M + h * np.diag([0.3, 0.3]), f)
    plant = Plant(arm, "implicit", q0=q, v0=v)
    plant.step(tau, h)
    np.testing.assert_allclose(plant.v, v1, atol=1e-12)
    np.testing.assert_allclose(plant.q, q + h * v1, atol=1e-12)


def test_implicit_converges_to_rk4_at_first_order(arm):
    # Gravity, Coriolis and damping on the paper's arm: the error to a fine RK4 run halves
    # with the step.
    def final(integrator, substeps):
        plant = Plant(arm, integrator, substeps, q0=np.array([0.2, 0.4]), v0=np.array([1.0, -1.0]))
        for _ in range(20):
            plant.step(np.array([10.0, 2.0]), 0.02)
        return np.concatenate([plant.q, plant.v])

    ref = final("rk4", 400)
    errors = [np.abs(final("implicit", s) - ref).max() for s in (4, 8, 16, 32)]
    for e1, e2 in itertools.pairwise(errors):
        assert 2 * 0.8 < e1 / e2 < 2 * 1.25, errors
    assert errors[-1] < 2e-3


def test_implicit_with_a_continuous_joint_matches_the_revolute_model():
    # The same arm with joint 0 continuous (q = [cos θ, sin θ, q1]) and revolute: the implicit
    # scheme integrates through pin.integrate and gives the same motion, past θ = π.
    types = ["continuous", "revolute"]
    cont = model_of(chain_urdf(types, damping=[0.5, 0.2]))
    rev = model_of(chain_urdf(["revolute", "revolute"], damping=[0.5, 0.2]))
    assert (cont.nq, cont.nv) == (3, 2)
    angles = angle_map(cont)
    theta0 = np.array([2.9, -0.3])
    pc = Plant(plant_robot(cont, cont.damping), "implicit", 2, angles.to_configuration(theta0, 3))
    pr = Plant(plant_robot(rev, rev.damping), "implicit", 2, theta0)
    pc.v[:] = pr.v[:] = [3.0, 0.5]
    for _ in range(200):
        pc.step(np.array([0.2, 0.1]), 0.005)
        pr.step(np.array([0.2, 0.1]), 0.005)
    assert pr.q[0] > np.pi + 1.0  # went past π
    np.testing.assert_allclose(np.linalg.norm(pc.q[:2]), 1.0, atol=1e-12)
    np.testing.assert_allclose(angles.wrap(angles.to_angles(pc.q) - pr.q), 0.0, atol=1e-9)
    np.testing.assert_allclose(pc.v, pr.v, atol=1e-9)


def _rk4_reference(model, q, v, tau, F, h):
    """Classic RK4 of eq. (1) written out with NumPy and Pinocchio, ``q ⊕ δ`` as
    ``pin.integrate``: what :class:`Plant` must compute on any configuration space."""
    data = model.createData()

    def acc(q, v):
        return pin.aba(model, data, q, v, tau - F * v)

    step, hh = (lambda q, dq: pin.integrate(model, q, dq)), 0.5 * h
    a1 = acc(q, v)
    v2 = v + hh * a1
    a2 = acc(step(q, hh * v), v2)
    v3 = v + hh * a2
    a3 = acc(step(q, hh * v2), v3)
    v4 = v + h * a3
    a4 = acc(step(q, h * v3), v4)
    h6 = h / 6.0
    return step(q, h6 * (v + v4 + 2.0 * (v2 + v3))), v + h6 * (a1 + a4 + 2.0 * (a2 + a3)), a1


@pytest.mark.parametrize("substeps", [1, 3])
def test_rk4_with_continuous_joints_is_rk4_on_the_configuration_space(substeps):
    # q = [cos θ0, sin θ0, q1, cos θ2, sin θ2]: every stage's q ⊕ δ goes through pin.integrate.
    types = ["continuous", "revolute", "continuous"]
    model = model_of(chain_urdf(types, damping=[0.5, 0.2, 0.3], axes=["0 0 1", "0 1 0", "1 0 0"]))
    assert (model.nq, model.nv) == (5, 3)
    F = np.array([0.5, 0.2, 0.3])
    plant = Plant(plant_robot(model, F), "rk4", substeps, angle_map(model).to_configuration(
        np.array([3.0, -0.4, 1.2]), 5))  # fmt: skip
    plant.v[:] = [4.0, -1.0, 2.5]
    q, v = plant.q.copy(), plant.v.copy()
    tau, tau_h, dt = np.array([0.3, -0.2, 0.1]), np.array([0.05, 0.0, -0.02]), 0.004
    for _ in range(150):
        plant.step(tau, dt, tau_h)
        accelerations = []
        for _ in range(substeps):
            q, v, a = _rk4_reference(model, q, v, tau + tau_h, F, dt / substeps)
            accelerations.append(a)
        np.testing.assert_allclose(plant.q, q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(plant.v, v, rtol=0, atol=1e-12)
        np.testing.assert_allclose(plant.a, accelerations[0], rtol=0, atol=1e-12)
    assert abs(np.arctan2(q[1], q[0]) - 3.0) > 0.5  # it moved, past ±π
    np.testing.assert_allclose(np.linalg.norm(plant.q[[0, 1]]), 1.0, atol=1e-12)


@pytest.mark.parametrize(
    ("types", "substeps"), [(["revolute"] * 3, 1), (["continuous", "revolute", "continuous"], 2)]
)
def test_implicit_steps_are_the_scheme_on_any_configuration_space(types, substeps):
    # v⁺ = v + h (M + hD)⁻¹ (τ − C q̇ − G − D v), q⁺ = q ⊕ h v⁺, per substep, written out with
    # NumPy and Pinocchio; distinct dampings, so that a row or a joint mixed up shows.
    F = np.array([0.5, 0.05, 0.3])
    model = model_of(chain_urdf(types, damping=list(F), axes=["0 0 1", "0 1 0", "1 0 0"]))
    data = model.createData()
    theta = np.array([3.0, -0.4, 1.2])
    q = angle_map(model).to_configuration(theta, model.nq) if model.nq > 3 else theta
    plant = Plant(plant_robot(model, F), "implicit", substeps, q.copy())
    v = np.array([4.0, -1.0, 2.5])
    plant.v[:] = v
    tau, tau_h, dt = np.array([0.3, -0.2, 0.1]), np.array([0.05, 0.0, -0.02]), 0.004
    h = dt / substeps
    for _ in range(150):
        v_start = v.copy()
        plant.step(tau, dt, tau_h)
        for _ in range(substeps):
            M = pin.crba(model, data, q)
            f = tau + tau_h - pin.nonLinearEffects(model, data, q, v) - F * v
            v = v + h * np.linalg.solve(M + h * np.diag(F), f)
            q = pin.integrate(model, q, h * v)
        np.testing.assert_allclose(plant.v, v, rtol=0, atol=1e-12)
        np.testing.assert_allclose(plant.q, q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(plant.a, (v - v_start) / dt, rtol=0, atol=1e-9)
    assert np.abs(plant.v - [4.0, -1.0, 2.5]).max() > 0.1  # it moved


def stiff_arm():
    """Three light links with URDF damping: h·λmax(M⁻¹D) ≈ 4.6 at dt = 1 ms."""
    model = model_of(chain_urdf(["revolute"] * 3, mass=0.05, length=0.1, inertia=1e-5, damping=0.1))
    return plant_robot(model, model.damping)


Q_STIFF = np.array([0.3, -0.5, 0.4])


def test_damping_stiffness_is_the_generalised_eigenvalue():
    scipy_linalg = pytest.importorskip("scipy.linalg")
    robot = stiff_arm()
    M = pin.crba(robot.model, robot.model.createData(), Q_STIFF)
    lam = scipy_linalg.eigh(np.diag(robot.friction), M, eigvals_only=True)
    assert damping_stiffness(robot, Q_STIFF, 1e-3, 1) == pytest.approx(1e-3 * lam.max(), rel=1e-10)
    assert damping_stiffness(robot, Q_STIFF, 1e-3, 4) == pytest.approx(2.5e-4 * lam.max())
    assert 2 * RK4_BOUND > damping_stiffness(robot, Q_STIFF, 1e-3, 1) > RK4_BOUND
    assert damping_stiffness(plant_robot(robot.model, np.zeros(3)), Q_STIFF, 1e-3) == 0.0


def test_choose_integrator_on_a_stiff_arm():
    robot = stiff_arm()
    dt = 1e-3
    stiffness = damping_stiffness(robot, Q_STIFF, dt, 1)
    assert choose_integrator(robot, Q_STIFF, dt, 1, "auto") == "implicit"
    assert choose_integrator(robot, Q_STIFF, dt, 1, "implicit") == "implicit"
    with pytest.raises(ConfigError) as info:
        choose_integrator(robot, Q_STIFF, dt, 1, "rk4")
    message = str(info.value)
    assert info.value.path == "sim.integrator"
    assert message.startswith("sim.integrator: h·λmax(M⁻¹D) = ")
    assert f"{stiffness:.4g}" in message
    assert f"stability bound {RK4_BOUND:.4g}" in message
    assert "sim.integrator: implicit" in message
    needed = int(message.rsplit("sim.substeps: ", 1)[1].split()[0])
    assert needed == int(np.ceil(stiffness / (AUTO_MARGIN * RK4_BOUND)))
    assert choose_integrator(robot, Q_STIFF, dt, needed, "rk4") == "rk4"
    assert choose_integrator(robot, Q_STIFF, dt, needed, "auto") == "rk4"  # within the margin
    with pytest.raises(ConfigError, match=r"euler's stability bound 2\b"):
        choose_integrator(robot, Q_STIFF, dt, 2, "euler")  # 2.3 > 2
    assert choose_integrator(robot, Q_STIFF, dt, 3, "euler") == "euler"
    with pytest.raises(ConfigError, match="unknown integrator 'rk5'"):
        choose_integrator(robot, Q_STIFF, dt, 1, "rk4".replace("4", "5"))


def test_the_check_predicts_the_plant():
    # Where choose_integrator refuses RK4, RK4 does blow up on the arm; the implicit scheme it
    # recommends holds; RK4 with the suggested substeps holds too.
    robot = stiff_arm()
    dt = 1e-3

    def run(integrator, substeps):
        plant = Plant(robot, integrator, substeps, Q_STIFF, np.array([1.0, -1.0, 2.0]))
        with np.errstate(all="ignore"):
            for _ in range(300):
                plant.step(np.zeros(3), dt)
        return plant.v

    assert not np.all(np.abs(run("rk4", 1)) < 1e6)
    np.testing.assert_allclose(run("implicit", 1), run("rk4", 20), atol=2e-3)
    assert np.abs(run("rk4", 4)).max() < 10.0


def test_auto_keeps_rk4_on_the_paper_arm(arm):
    assert damping_stiffness(arm, np.zeros(2), 1e-3) < 0.01  # 0.0027
    assert choose_integrator(arm, np.zeros(2), 1e-3, 1, "auto") == "rk4"
    assert choose_integrator(arm, np.zeros(2), 1e-3, 1, "rk4") == "rk4"


def test_plant_refuses_an_unknown_integrator(arm):
    with pytest.raises(ValueError, match=r"unknown integrator 'auto' \(resolve it with"):
        Plant(arm, "auto")  # type: ignore[arg-type]
