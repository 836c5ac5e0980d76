"""Every catalogued arm runs ``configs/generic_arm.yaml``: all three modes, within its limits.

For each arm ``ftic robots`` lists, ``ftic run generic_arm --robot NAME`` must exit 0 and:

* PIM's final tracking error is below 1e-3 (rad or m);
* every stop (the timed one and the forced, latched one) ends with ``|q̇|`` below 1e-3;
* the torque step across each switch is no larger than the largest step inside the segments;
* no joint leaves its position limits, and no applied torque exceeds its effort limit;
* each AIM segment converges: its ``‖r‖∞`` settles below the tolerance within the segment, and
  its final impedance error ``e_im``, per joint over its ``M_d`` (the paper's units,
  ``urdf_chains.final_e_im``), is below ``urdf_chains.AIM_E_IM``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.cli import main
from ftic.resources import scenario_path
from ftic.robot import load_robot
from ftic.robot.catalogue import arms
from ftic.robot.statics import inverse_inertia_diagonal
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build
from ftic.sim.logfile import read_log
from ftic.sim.tuning import STOP_RATE_REF, damping_rate, inverse_inertia, relay_coupling
from urdf_chains import chain_urdf, check_aim, drake_gripper_urdf, final_e_im, push_scenario

#: Arms on which generic_arm does not yet meet every check, and why (measured; see the
#: closing note of the any-arm issue). Strict: a fix makes the test fail until it is removed.
KNOWN_GAPS: dict[str, str] = {}
ARMS = [
    pytest.param(name, marks=pytest.mark.xfail(reason=KNOWN_GAPS[name], strict=True))
    if name in KNOWN_GAPS
    else name
    for name in sorted(entry.name for entry in arms())
]


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("arms")


@pytest.mark.parametrize("name", ARMS)
def test_generic_arm_runs_on(name: str, runs: Path) -> None:
    out = runs / name
    code = main(
        ["run", "generic_arm", "--robot", name, "--out", str(out), "--no-figures", "--no-replay"]
    )
    assert code == 0, name
    doc = json.loads((out / "metrics.json").read_text())
    segments = doc["segments"]
    assert [s["mode"] for s in segments] == ["AIM", "PIM", "SSM", "AIM", "SSM"], segments
    assert segments[-1]["forced"], "the push must force the stop"
    pim = segments[1]
    assert pim["final_error"] < 1e-3, pim
    for stop in (segments[2], segments[4]):
        assert stop["final_error"] < 1e-3, stop
    inside = max(s["max_torque_step"] for s in segments)
    for s in segments[1:]:
        assert s["switch_torque_step"] <= inside + 1e-12, s
    for s in segments:
        assert max(s["position_excursion"]) == 0.0, s
    log = read_log(out / "log.npz")
    exp = build(load_scenario(out / "scenario.yaml"))  # as the run had it
    M_d = np.diag(exp.controller.laws[0].admittance.M_d)
    check_aim(segments, final_e_im(segments, log, M_d))
    limit = exp.robot.effort_limit
    assert np.all(np.abs(log["tau"]) <= limit * (1 + 1e-12)), name


def test_the_stop_integral_scales_with_the_damping_rate(tmp_path: Path) -> None:
    """``tuning: robot``, damping not compensated implicitly: the SSM's ``l4`` is
    ``4·max(1, λ_j / 1 s⁻¹)`` with ``λ_j`` the joint's damping rate ``D_j·(M0⁻¹)_jj``; its
    ``l1, l2, l3`` stay the paper's."""
    path = tmp_path / "damped.urdf"
    path.write_text(chain_urdf(["revolute"] * 3, mass=[2.0, 1.0, 0.1], damping=[0.0, 0.5, 2.0]))
    # the damping scale fits damping the controller leaves to the disturbance (urdf, none)
    overrides = [f"robot.urdf={path}", "controller.friction_compensation=urdf"]
    exp = build(load_scenario(scenario_path("generic_arm"), overrides))
    rate = damping_rate(exp.robot, exp.plant.q)
    assert rate[0] == 0.0 and rate[2] > 100.0  # an undamped and a damping-dominated joint
    ssm = exp.gains["ssm"]
    np.testing.assert_allclose(ssm["l4"], 4.0 * np.maximum(1.0, rate / STOP_RATE_REF))
    for gain, paper in (("l1", 3.0), ("l2", 5.0), ("l3", 8.0)):
        np.testing.assert_array_equal(ssm[gain], paper)
    stop = exp.controller.laws[-1].sta  # the force-triggered stop has the same gains
    np.testing.assert_allclose(stop.l4, ssm["l4"])


def test_the_tracking_relays_are_scaled_down_by_their_coupling(tmp_path: Path) -> None:
    """``tuning: robot``: AIM's and PIM's ``l3`` is ``8·max(1, λ_j / (10 s⁻¹·κ²))``, with ``κ``
    the coupling of the relays' per-tick step (:func:`relay_coupling`); ``l4`` keeps the damping
    scale ``4·max(1, λ_j / 10 s⁻¹)``."""
    path = tmp_path / "damped.urdf"
    path.write_text(
        chain_urdf(
            ["revolute"] * 3, mass=[2.0, 0.1, 0.1], inertia=[0.02, 1e-4, 1e-4], damping=[0, 2, 2]
        )
    )
    # the damping scale fits damping the controller leaves to the disturbance (urdf, none)
    overrides = [f"robot.urdf={path}", "controller.friction_compensation=urdf"]
    exp = build(load_scenario(scenario_path("generic_arm"), overrides))
    q = exp.plant.q
    np.testing.assert_allclose(
        np.diag(inverse_inertia(exp.robot, q)),
        inverse_inertia_diagonal(exp.robot.nominal, q),
        rtol=1e-9,
    )
    rate = damping_rate(exp.robot, q)
    kappa = relay_coupling(exp.robot, q, 1e-3, 8.0 * np.maximum(1.0, rate / 10.0))
    assert kappa > 1.05  # the links are coupled: the relays add up
    light = _light_scale_by_hand(exp.robot, q)
    for mode in ("aim", "pim"):
        gains = exp.gains[mode]
        relay = np.maximum(np.maximum(1.0, rate / (10.0 * kappa**2)), light)
        np.testing.assert_allclose(gains["l3"], 8.0 * relay)
        np.testing.assert_allclose(gains["l4"], 4.0 * np.maximum(1.0, rate / 10.0))
    assert gains["l3"][2] > 8.0  # the damped tip keeps a scaled relay


def test_uncoupled_relays_are_not_scaled_down(tmp_path: Path) -> None:
    """One joint: nothing to couple with, ``κ = 1``."""
    path = tmp_path / "one.urdf"
    path.write_text(chain_urdf(["revolute"], mass=0.1, damping=2.0))
    robot = load_robot(path)
    assert relay_coupling(robot, robot.neutral(), 1e-3, np.array([800.0])) == 1.0


def test_the_weight_unit_is_capped_by_the_effort_margin(tmp_path: Path) -> None:
    """``force: {weight: s}``: the unit is ``m·g`` unless a push of ``PUSH_HELD`` units would
    exceed some joint's effort margin over gravity at home; then it is the largest that fits."""
    from ftic.robot import chain_mass
    from ftic.robot.statics import Statics
    from ftic.sim.tuning import PUSH_HELD, robot_scale

    for effort, capped in ((100.0, False), (1.0, True)):
        path = tmp_path / f"weak{effort:g}.urdf"
        path.write_text(chain_urdf(["revolute"] * 3, mass=1.0, effort=effort))
        robot = load_robot(path)
        scale = robot_scale(robot)
        q = robot.to_configuration(scale.home)
        statics = Statics(robot)
        reach = np.linalg.norm(statics.linear_jacobian(q), axis=0)
        margin = robot.effort_limit - np.abs(statics.gravity(q))
        bound = float(np.min(margin / reach)) / PUSH_HELD
        weight = chain_mass(robot) * 9.81
        assert (bound < weight) == capped
        assert scale.weight == pytest.approx(min(weight, bound), rel=1e-12)
        tau_h = reach * PUSH_HELD * scale.weight  # the push's worst torque per joint
        assert np.all(tau_h <= margin * (1 + 1e-9))


def _reach_by_finite_differences(robot, q: np.ndarray) -> np.ndarray:
    """‖∂p/∂q_j‖ of the interaction frame's origin, by central differences (an independent
    Jacobian: positions only)."""
    import pinocchio as pin

    data = robot.model.createData()

    def position(x: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(robot.model, data, x)
        return data.oMf[robot.frame_id].translation.copy()

    eps = 1e-6
    cols = []
    for j in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[j] = eps
        plus = pin.integrate(robot.model, q, dq)
        minus = pin.integrate(robot.model, q, -dq)
        cols.append((position(plus) - position(minus)) / (2 * eps))
    return np.linalg.norm(np.array(cols), axis=1)


def _fitted_deflection(exp) -> tuple[np.ndarray, np.ndarray]:
    """Per joint, the paper's static deflection under a push of 0.15 weight units, and the
    fitted impedance's, in spans, at the states the fit samples: the largest ``‖J_j‖`` over
    them, each by finite differences of the frame's position (not ftic's Jacobian)."""
    from ftic.sim.tuning import PUSH_HELD, reachable_states, robot_scale

    scale = robot_scale(exp.robot)
    states = reachable_states(exp.robot, scale)
    reach = np.max([_reach_by_finite_differences(exp.robot, q) for q in states], axis=0)
    paper = PUSH_HELD * scale.weight * reach / (16.0 * scale.span)
    K = np.diag(exp.controller.laws[0].admittance.K_d)
    return paper, PUSH_HELD * scale.weight * reach / K / scale.span


@pytest.mark.parametrize("name", ["pr2", "ur10", "panda", "kinova"])
def test_the_robots_impedance_bounds_the_push_deflection(name: str) -> None:
    """``tuning: robot`` with the impedance left out: per joint, ``M_d, B_d, K_d`` are the
    paper's times ``s_j = max(1, δ_j)``, ``δ_j = 0.15·w·‖J_j‖ / (16·span_j)`` the paper's static
    deflection under a push of 0.15 weight units, in spans, with ``‖J_j‖`` the largest over the
    states the run can reach (``reachable_states``: home, each joint a span off, random draws
    within a span). The natural frequency and damping ratio stay the paper's, and the push
    deflects no joint more than one span at any of those states."""
    from ftic.scenario.schema import robot_overrides

    exp = build(load_scenario(scenario_path("generic_arm"), robot_overrides(name)))
    paper, fitted = _fitted_deflection(exp)
    expected = np.maximum(1.0, paper)
    gains = exp.gains["aim"]
    np.testing.assert_allclose(gains["K_d"], 16.0 * expected, rtol=1e-5)
    np.testing.assert_allclose(gains["M_d"], expected, rtol=1e-5)
    np.testing.assert_allclose(gains["B_d"], 8.0 * expected, rtol=1e-5)
    adm = exp.controller.laws[0].admittance
    M, B, K = np.diag(adm.M_d), np.diag(adm.B_d), np.diag(adm.K_d)
    np.testing.assert_allclose(np.sqrt(K / M), 4.0, rtol=1e-12)  # the paper's √(16/1)
    np.testing.assert_allclose(B / (2 * np.sqrt(K * M)), 1.0, rtol=1e-12)  # 8/(2·4)
    assert np.all(fitted <= 1.0 + 1e-5)
    if name in ("pr2", "ur10"):
        assert expected.max() > 2.0  # the paper's impedance would yield several spans


def test_a_wrist_singular_at_home_is_fitted_where_the_arm_goes(tmp_path: Path) -> None:
    """KR210's case: at home the roll ``j3``'s axis passes through the tool, so ``‖J_j3‖ = 0``
    and a fit at home alone leaves it the paper's ``K_d = 16``; with the wrist bent by a span
    (1 rad) the push turns it by 0.15·w·0.5·sin(1)/16 = 1.55 spans. Fitted over the reachable
    states, it yields at most one span at each of them, the wrist bent included."""
    from ftic.robot.statics import Statics
    from ftic.sim.tuning import PUSH_HELD, robot_scale
    from urdf_chains import wrist_chain_urdf

    path = tmp_path / "wrist.urdf"
    path.write_text(wrist_chain_urdf())
    exp = build(load_scenario(scenario_path("generic_arm"), [f"robot.urdf={path}"]))
    robot = exp.robot
    scale = robot_scale(robot)
    np.testing.assert_allclose(scale.home, [0.0, 0.0, 1.5, 0.0, 0.0])
    home = robot.to_configuration(scale.home)
    assert np.linalg.norm(Statics(robot).linear_jacobian(home)[:, 3]) < 1e-12
    bent = robot.to_configuration(scale.home + np.array([0.0, 0.0, 0.0, 0.0, 1.0]))
    reach = _reach_by_finite_differences(robot, bent)[3]
    np.testing.assert_allclose(reach, 0.5 * np.sin(1.0), rtol=1e-6)
    assert PUSH_HELD * scale.weight * reach / 16.0 > 1.5  # the paper's K_d yields 1.5 spans
    K = np.diag(exp.controller.laws[0].admittance.K_d)
    assert PUSH_HELD * scale.weight * reach / K[3] <= 1.0 + 1e-5
    _, fitted = _fitted_deflection(exp)
    assert np.all(fitted <= 1.0 + 1e-5)


def test_an_impedance_the_scenario_gives_is_kept(tmp_path: Path) -> None:
    from ftic.scenario.schema import robot_overrides

    overrides = [*robot_overrides("pr2"), "controller.aim.K_d=16.0"]
    exp = build(load_scenario(scenario_path("generic_arm"), overrides))
    adm = exp.controller.laws[0].admittance
    np.testing.assert_array_equal(np.diag(adm.K_d), 16.0)
    np.testing.assert_array_equal(np.diag(adm.M_d), 1.0)
    assert "K_d" not in exp.gains.get("aim", {})


def test_the_robots_impedance_is_written_and_reruns(tmp_path: Path) -> None:
    from ftic.outputs.run import resolved
    from ftic.scenario.schema import robot_overrides, validate

    exp = build(load_scenario(scenario_path("generic_arm"), robot_overrides("ur10")))
    again = build(validate(resolved(exp)))
    for law, other in zip(exp.controller.laws, again.controller.laws, strict=True):
        if hasattr(law, "admittance"):
            for x in ("M_d", "B_d", "K_d"):
                np.testing.assert_array_equal(
                    getattr(law.admittance, x), getattr(other.admittance, x)
                )


def test_implicitly_compensated_damping_leaves_the_papers_sta_gains(tmp_path: Path) -> None:
    """``friction_compensation: implicit`` (generic_arm's): the controller cancels the damping,
    so ``tuning: robot`` fits none: the stop keeps the paper's ``l1..l4``, AIM and PIM their
    ``l2, l4`` (and ``k = 4``); their relays ``l3, l1`` scale with the light joints only
    (:func:`~ftic.sim.tuning.light_scale`), not with the damping."""
    path = tmp_path / "damped.urdf"
    path.write_text(chain_urdf(["revolute"] * 3, mass=[2.0, 1.0, 0.1], damping=[0.0, 0.5, 2.0]))
    exp = build(load_scenario(scenario_path("generic_arm"), [f"robot.urdf={path}"]))
    assert exp.scenario.controller.friction_compensation == "implicit"
    assert damping_rate(exp.robot, exp.plant.q)[2] > 100.0
    light = _light_scale_by_hand(exp.robot, exp.plant.q)
    paper = {"l1": 3.0, "l2": 5.0, "l3": 8.0, "l4": 4.0}
    for mode in ("aim", "pim", "ssm"):
        for gain, value in paper.items():
            if mode != "ssm" and gain in ("l1", "l3"):
                value = value * (np.sqrt(light) if gain == "l1" else light)
            np.testing.assert_allclose(
                exp.gains[mode][gain], value, rtol=1e-12, err_msg=f"{mode}.{gain}"
            )


def _light_scale_by_hand(robot, q: np.ndarray) -> np.ndarray:
    """``max(1, (M0⁻¹)_jj / 5)^¼`` from the nominal mass matrix, inverted here."""
    M0 = pin.crba(robot.nominal, robot.nominal.createData(), q)
    M0 = np.triu(M0) + np.triu(M0, 1).T
    return np.maximum(1.0, np.diag(np.linalg.inv(M0)) / 5.0) ** 0.25


def test_light_joints_get_stronger_relays_in_aim_and_pim(tmp_path: Path) -> None:
    """``tuning: robot``: a joint whose ``(M0⁻¹)_jj`` exceeds 5 (a light tip) gets AIM's and
    PIM's ``l3 = 8·s_j``, ``l1 = 3·√s_j`` with ``s_j = ((M0⁻¹)_jj / 5)^¼``; the heavy joints,
    the stop and ``tuning: paper`` keep the paper's."""
    path = tmp_path / "light.urdf"
    path.write_text(chain_urdf(["revolute"] * 3, mass=[5.0, 1.0, 0.02], inertia=[0.2, 0.02, 1e-5]))
    exp = build(load_scenario(scenario_path("generic_arm"), [f"robot.urdf={path}"]))
    light = _light_scale_by_hand(exp.robot, exp.plant.q)
    assert light[0] == 1.0 and light[2] > 3.0  # a heavy base, a light tip
    for mode in ("aim", "pim"):
        np.testing.assert_allclose(exp.gains[mode]["l3"], 8.0 * light, rtol=1e-12)
        np.testing.assert_allclose(exp.gains[mode]["l1"], 3.0 * np.sqrt(light), rtol=1e-12)
    np.testing.assert_array_equal(exp.gains["ssm"]["l3"], 8.0)
    paper = build(
        load_scenario(
            scenario_path("generic_arm"), [f"robot.urdf={path}", "controller.tuning=paper"]
        )
    )
    np.testing.assert_array_equal(paper.gains["aim"]["l3"], 8.0)


def test_a_one_joint_pendulum_runs_and_converges(tmp_path: Path) -> None:
    """``nv = 1``: Pinocchio's frame Jacobian is a ``(6,)`` array there. A pendulum swinging in
    gravity builds, runs all three modes to convergence, and its ``τ_h = Jᵀ f_h`` is the
    lever arm's, computed here by hand."""
    from ftic.robot.statics import Statics

    path = tmp_path / "pendulum.urdf"
    path.write_text(chain_urdf(["revolute"], axes=["0 1 0"], mass=1.0, damping=0.05))
    exp = build(load_scenario(scenario_path("generic_arm"), [f"robot.urdf={path}"]))
    assert exp.robot.nv == 1
    q = exp.plant.q.copy()
    # the tool sits 0.5 m along the link's x axis, which the hinge about y turns by q:
    # p = 0.5·(cos q, 0, −sin q), so ∂p/∂q = 0.5·(−sin q, 0, −cos q)
    dp = 0.5 * np.array([-np.sin(q[0]), 0.0, -np.cos(q[0])])
    np.testing.assert_allclose(Statics(exp.robot).linear_jacobian(q), dp[:, None], atol=1e-12)
    f = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(exp.interaction.torque(q, f), [dp @ f], atol=1e-12)
    result = exp.run()
    assert result.complete
    assert [s.mode.name for s in result.segments] == ["AIM", "PIM", "SSM", "AIM", "SSM"]
    assert result.segments[-1].forced
    pim, stop = result.segments[1], result.segments[-1]
    assert np.max(np.abs(result.e_p[pim.stop - 1])) < 1e-3  # PIM tracks its reference
    assert np.max(np.abs(result.v[stop.stop - 1])) < 1e-3  # the forced stop holds the arm
    assert np.any(np.abs(result.tau_h) > 0.1)  # the push acted on the joint
    np.testing.assert_allclose(
        result.tau_h[:, 0],
        0.5
        * (-np.sin(result.q[:, 0]) * result.f_h[:, 0] - np.cos(result.q[:, 0]) * result.f_h[:, 2]),
        atol=1e-9,
    )


def test_a_drake_gripper_runs_with_its_mimic_finger_where_its_leader_puts_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Undeclared ``drake:`` attributes and a ``<mimic>``: the run says where the follower is
    locked, and its finger sits there, 0.01 m past its leader's, all run long."""
    path = tmp_path / "drake.urdf"
    path.write_text(drake_gripper_urdf())
    out = tmp_path / "run"
    argv = ["run", "generic_arm", "--robot", str(path), "--out", str(out), "--no-figures"]
    assert main([*argv, "--no-replay"]) == 0
    printed = capsys.readouterr().out
    assert (
        "note: joint 'jaw_b' mimics joint 'jaw_a' (a <mimic> in its URDF): it is locked at 0.01,"
        in printed
    )
    exp = build(load_scenario(out / "scenario.yaml"))
    model, data = exp.robot.model, exp.robot.model.createData()
    a, b = model.getFrameId("finger_a"), model.getFrameId("finger_b")
    for q in read_log(out / "log.npz")["q"][::500]:
        pin.framesForwardKinematics(model, data, q)
        # the fingers open along ∓y of link2 from the same origin: 0.01 m apart
        gap = data.oMf[b].translation - data.oMf[a].translation
        np.testing.assert_allclose(data.oMf[a].rotation.T @ gap, [0, -0.01, 0], atol=1e-12)


@pytest.mark.parametrize(
    ("kind", "unit", "limit"), [("revolute", "rad/s", 0.05), ("prismatic", "m/s", 0.005)]
)
def test_limit_excursions_and_missing_effort_limits_are_warned(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str, unit: str, limit: float
) -> None:
    """A joint whose velocity limit (0.05 rad/s, 0.005 m/s) PIM's sweep exceeds: each segment where
    it does is a ``warning:`` line and a ``metrics.json`` warning, with the excursion the log
    shows, in the joint's own unit; a URDF's ``effort="0"`` (no limit, no clamp) is a warning
    too."""
    kinds = ["revolute", kind, "revolute"]
    axis = "0 1 0" if kind == "revolute" else "0 0 1"  # a prismatic joint lifting against gravity
    text = chain_urdf(kinds, axes=["0 0 1", axis, "0 1 0"], effort=0.0)
    slow = f'<limit lower="-3.14" upper="3.14" effort="0.0" velocity="{limit}"/>'
    head, sep, tail = text.partition('<joint name="j1"')
    tail = tail.replace('<limit lower="-3.14" upper="3.14" effort="0.0" velocity="10"/>', slow, 1)
    path = tmp_path / "slow.urdf"
    path.write_text(head + sep + tail)
    out = tmp_path / "run"
    argv = ["run", "generic_arm", "--robot", str(path), "--out", str(out), "--no-figures"]
    assert main([*argv, "--no-replay"]) == 0
    err = capsys.readouterr().err
    assert "warning: 3 of chain's 3 joints ('j0', 'j1', 'j2') have no effort limit" in err
    doc = json.loads((out / "metrics.json").read_text())
    log = read_log(out / "log.npz")
    pim = doc["segments"][1]
    first, stop = np.searchsorted(log["t"], [pim["start"], pim["end"]])
    measured = np.abs(log["v"][first:stop, 1]).max() - limit
    assert measured > limit  # PIM's sweep runs well past the limit
    line = f"PIM at 3–7 s: joint 'j1' went {measured:.3g} {unit} past its velocity limit"
    assert f"warning: {line} {limit:.4g}" in err
    assert any(w.startswith(line) for w in doc["warnings"]), doc["warnings"]
    assert not any("'j0' went" in w or "'j2' went" in w for w in doc["warnings"])


def test_a_triangle_refusal_names_balance_inertia_which_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = chain_urdf(["revolute"] * 3, axes=["0 0 1", "0 1 0", "0 1 0"])
    good = '<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>'
    bad = '<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"/>'
    path = tmp_path / "thin.urdf"
    path.write_text(text.replace(good, bad, 1))
    argv = ["run", "generic_arm", "--robot", str(path), "--no-figures", "--no-replay"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: robot: link 'link0'"), err
    assert "robot.balance_inertia: true" in err[0]
    fixed = ["--set", "robot.balance_inertia=true", "--out", str(tmp_path / "b")]
    assert main([*argv, *fixed]) == 0
    out = capsys.readouterr().out
    assert (
        "note: robot.balance_inertia: link 'link0''s principal moments [0.001, 0.001, 0.01]" in out
    )
    # the rerun from the folder balances again
    again = build(load_scenario(tmp_path / "b" / "scenario.yaml"))
    np.testing.assert_allclose(again.robot.model.inertias[1].inertia, 0.004 * np.eye(3))


def _full_jacobian_ratio(robot, q: np.ndarray) -> float:
    J = pin.computeFrameJacobian(
        robot.model, robot.model.createData(), q, robot.frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    s = np.linalg.svd(J, compute_uv=False)
    return float(s[-1] / s[0])


def test_a_wrench_starts_off_the_singularity_of_the_full_jacobian() -> None:
    """UR5's home ``q = 0`` is fine for a force (its linear Jacobian has full rank) but its
    full 6×6 Jacobian at ``tool0`` is singular there, so a 6-D wrench has directions that move no
    joint. A scenario that pushes with wrenches starts (and refers ``around_home``) off it:
    ``σ_6/σ_1 ≥ 0.01`` (a quarter of UR5's median over its range: the rows mix metres and
    radians); one with forces keeps the catalogue's home."""
    from ftic.scenario.schema import validate

    force = build(validate(push_scenario("ur5", "compliant", [0.0, 0.0, 0.01], end=0.5)))
    np.testing.assert_allclose(force.plant.q, np.zeros(6), atol=1e-12)  # the catalogue's home
    assert _full_jacobian_ratio(force.robot, force.plant.q) < 1e-9  # singular for a wrench
    wrench = build(
        validate(push_scenario("ur5", "compliant", [0.0, 0.0, 0.01, 0.0, 0.0, 0.0], end=0.5))
    )
    assert _full_jacobian_ratio(wrench.robot, wrench.plant.q) >= 0.01
    lower, upper = wrench.robot.position_limits
    assert np.all((lower < wrench.plant.q) & (wrench.plant.q < upper))


def test_a_chain_without_a_tool_frame_is_pushed_at_its_last_links_far_end(
    tmp_path: Path,
) -> None:
    """No tool frame: the tip's link frame sits on its joint's axis, where a push never turns
    that joint. The default interaction frame is ``<link>_far_end``, twice the link's centre of
    mass from the joint (its end, for :func:`chain_urdf`'s uniform links: 0.5 m along x); the
    push then turns the last joint, and a rerun from the folder finds the same frame."""
    text = chain_urdf(["revolute"] * 3, axes=["0 0 1", "0 1 0", "0 1 0"])
    head, _, _ = text.partition('  <link name="tool"/>')
    path = tmp_path / "bare.urdf"
    path.write_text(head + "</robot>")
    robot = load_robot(path)
    assert robot.frame == "link2_far_end"
    frame = robot.model.frames[robot.frame_id]
    assert robot.model.names[frame.parentJoint] == "j2"
    np.testing.assert_allclose(frame.placement.translation, [0.5, 0.0, 0.0], atol=1e-12)
    q = robot.neutral()
    assert _reach_by_finite_differences(robot, q)[2] == pytest.approx(0.5, rel=1e-6)
    on_axis = load_robot(path, frame="link2")  # the link frame: the last joint cannot turn
    assert _reach_by_finite_differences(on_axis, q)[2] < 1e-9
    out = tmp_path / "run"
    argv = ["run", "generic_arm", "--robot", str(path), "--out", str(out), "--no-figures"]
    assert main([*argv, "--no-replay"]) == 0
    again = build(load_scenario(out / "scenario.yaml")).robot
    assert again.frame == "link2_far_end"
    np.testing.assert_allclose(
        again.model.frames[again.frame_id].placement.translation, [0.5, 0.0, 0.0], atol=1e-12
    )
