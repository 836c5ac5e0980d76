"""Closed-loop runs: the paper's Section 4 and the acceptance numbers of the core issue."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.analysis.metrics import segment_metrics, window_max
from ftic.errors import SimulationDiverged
from ftic.resources import default_scenario
from ftic.robot import load_robot
from ftic.scenario.schema import load_scenario, validate
from ftic.sim.builder import build

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def paper():
    return build(load_scenario(default_scenario())).run()


def test_paper_errors_converge(paper):
    # Issue 2, "done when": the paper's gains at a 1 ms control period.
    assert window_max(paper, "e_im", 7.0, 8.0) < 0.05
    assert window_max(paper, "e_p", 14.0, 15.0) < 1e-4
    assert window_max(paper, "v", 19.0, 20.0 + 1e-3) < 1e-4
    assert [s.mode.name for s in paper.segments] == ["AIM", "PIM", "SSM"]
    assert [s.start for s in paper.segments] == [0.0, 8.0, 15.0]


def test_paper_torque_is_continuous_across_switches(paper):
    metrics = segment_metrics(paper)
    inside = max(m.max_torque_step for m in metrics)
    for m in metrics[1:]:
        assert m.switch_torque_step is not None
        assert m.switch_torque_step <= inside
        assert m.switch_torque_step < 1e-9  # the same torque, up to rounding
    # ϕ was really needed: without it the command would jump by more than 1 N·m
    for seg in paper.segments[1:]:
        k = seg.first
        assert np.abs((paper.tau[k] - paper.phi[k]) - paper.tau[k - 1]).max() > 1.0
    # about 0.5 N·m per millisecond (issue 2), away from the 10 ms force ramps (issue 20), where
    # the torque moves by the force's jump over 10 ticks
    steps = np.abs(np.diff(paper.tau, axis=0)).max(axis=1)
    ramps = np.zeros(len(steps), dtype=bool)
    for seg in paper.segments[1:]:
        k = seg.first
        ramps[k - 1 : k + 10] = True
        jump = np.abs(paper.tau_h[k] - paper.tau_h[k - 1]).max()
        assert steps[k : k + 10].max() <= jump / 10 + 0.6
    assert steps[~ramps].max() < 0.6


def test_paper_log_shapes_and_nan_masks(paper):
    N = 20000
    assert paper.t.shape == (N,)
    for name in ("q", "v", "tau", "tau_h", "r", "phi", "e_im", "e_p", "q_ref"):
        assert getattr(paper, name).shape == (N, 2)
    assert paper.f_h.shape == (N, 3)
    aim, pim = paper.mode == 0, paper.mode == 1
    assert np.isfinite(paper.e_im[aim]).all() and np.isnan(paper.e_im[~aim]).all()
    assert np.isfinite(paper.e_p[pim]).all() and np.isnan(paper.e_p[~pim]).all()
    # τ_h = Jᵀ f_h; at t = 0 the arm is straight along x: J = [[0, 0], [0, 0], [1.6, 0.8]]
    np.testing.assert_allclose(paper.tau_h[0], [1.6 * 5.0, 0.8 * 5.0], atol=1e-12)


def test_aim_reaches_the_impedance_of_eq6(paper):
    # Steady AIM: q tracks q_r of eq. (7), so e_im is small; and the admittance sign is the
    # paper's: the arm is displaced against the force (q_d − q ≈ K_d⁻¹ τ_h up to M_d, B_d terms).
    sel = (paper.t > 7.0) & (paper.t < 8.0)
    np.testing.assert_allclose(paper.q_ref[sel], paper.q[sel], atol=1e-3)


FORCE_STOP = ROOT / "configs" / "force_triggered_stop.yaml"


def test_force_above_R_stops_the_robot_even_in_aim():
    # configs/force_triggered_stop.yaml: AIM only, |f| = 5t crosses R = 15 at t = 3 s, then
    # fades from 20 N to 1 N after t = 4 s.
    result = build(load_scenario(FORCE_STOP)).run()
    k = int(np.argmax(result.mode == 2))
    assert result.t[k] == pytest.approx(3.0, abs=1.5e-3)
    assert np.linalg.norm(result.f_h[k]) >= 15.0 > np.linalg.norm(result.f_h[k - 1])
    assert np.all(result.mode[k:] == 2)  # latched, also once the force fades after t = 4
    assert np.linalg.norm(result.f_h[-1]) < 1.1
    assert result.segments[-1].forced
    assert window_max(result, "v", 7.0, 8.0) < 1e-4
    metrics = segment_metrics(result)
    assert metrics[-1].switch_torque_step <= max(m.max_torque_step for m in metrics)


@pytest.mark.parametrize(
    ("robot", "locked"),
    [
        ("panda", {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}),
        ("ur5_robot", {}),
        ("../robots/two_link.urdf", {}),
    ],
)
def test_tracking_converges_on_other_arms(robot, locked):
    # Any n: a perturbed nominal model (±20 % inertial parameters, friction unknown),
    # PIM tracking of a sine on every joint, then a stop.
    s = validate(
        {
            "name": "other_arm",
            "robot": {
                "urdf": robot,
                "locked_joints": locked,
                "nominal": {"perturbation": {"mass_scale": 0.9, "random": 0.2}},
            },
            "timeline": [
                {
                    "mode": "pim",
                    "start": 0.0,
                    "end": 6.0,
                    # around the arm's home, inside its limits (the Panda's elbow is negative)
                    "reference": {"around_home": {"sin": {"amplitude": 0.2, "omega": 1.0}}},
                },
                {"mode": "ssm", "start": 6.0, "end": 8.0},
            ],
            "initial": {"q": "home"},
        },
        base=ROOT / "configs",
    )
    result = build(s).run()
    assert window_max(result, "r", 4.0, 6.0) < 1e-4  # sliding: r = ė_p + k e_p ≈ 0
    assert window_max(result, "e_p", 5.0, 6.0) < 1e-3
    assert window_max(result, "v", 7.5, 8.0) < 1e-3
    m = segment_metrics(result)
    assert m[1].switch_torque_step <= m[1].max_torque_step + 1e-12


def test_divergence_raises_with_the_partial_log():
    s = load_scenario(
        FORCE_STOP,
        ["sim.dt=0.05", "controller.R=1e9", "controller.aim.l2=1e4", "controller.aim.k=50"],
    )
    with pytest.raises(SimulationDiverged, match=r"diverged at t = .* in mode AIM") as info:
        build(s).run()
    partial = info.value.result
    assert 0 < len(partial.t) < 120
    assert not partial.complete
    assert np.isfinite(partial.q).all()


@pytest.mark.parametrize("dt", [6e-4, 1.2e-3])
def test_switches_stay_continuous_when_ticks_round_below_the_start(dt):
    # 25000 × 0.0006 = 14.999999999999998: the mode and the force must switch on the same tick,
    # or the force jump at 15 s goes straight into the torque (23.6 N·m once, at dt = 0.6 ms).
    result = build(load_scenario(default_scenario(), [f"sim.dt={dt}"])).run()
    assert [s.start for s in result.segments] == pytest.approx([0.0, 8.0, 15.0], abs=dt)
    for seg in result.segments[1:]:
        k = seg.first
        assert np.linalg.norm(result.f_h[k]) != pytest.approx(np.linalg.norm(result.f_h[k - 1]))
    metrics = segment_metrics(result)
    for m in metrics[1:]:
        assert m.switch_torque_step < 1e-9
    # the force's jump is carried on the 10 ms ramp (issue 20): N ticks of Δτ_h/N each
    jump = max(np.abs(result.tau_h[s.first] - result.tau_h[s.first - 1]).max()
               for s in result.segments[1:])  # fmt: skip
    assert max(m.max_torque_step for m in metrics) < 1.0 + jump / round(0.01 / dt)


def test_logged_acceleration_is_the_plant_at_the_logged_state(paper):
    # a[k] = ABA(q_k, v_k, τ_k + τ_h,k − F v_k) on the true model, computed here independently.
    robot = load_robot(ROOT / "robots/two_link.urdf")
    data = robot.model.createData()
    for k in (0, 7999, 8000, 12345, 19999):
        q, v = paper.q[k], paper.v[k]
        M = pin.crba(robot.model, data, q)
        nle = pin.nonLinearEffects(robot.model, data, q, v)
        a = np.linalg.solve(M, paper.tau[k] + paper.tau_h[k] - 0.3 * v - nle)
        np.testing.assert_allclose(paper.a[k], a, atol=1e-9)


@pytest.mark.parametrize(("convention", "sign"), [("paper", -1.0), ("compliant", 1.0)])
def test_admittance_sign_convention_at_steady_state(convention, sign):
    # Constant desired position and force: the arm settles at q = q_d + sign·K_d⁻¹ τ_h, so
    # eq. (6) as printed yields against the force (sign −1) and "compliant" with it.
    s = validate(
        {
            "name": "sign",
            "robot": {
                "urdf": "../robots/two_link.urdf",
                "interaction_frame": "tool",
                "nominal": {"urdf": "../robots/two_link_nominal.urdf"},
            },
            "controller": {"convention": convention, "aim": {"K_d": 16.0}},
            "timeline": [
                {
                    "mode": "aim",
                    "start": 0.0,
                    "end": 6.0,
                    "reference": [0.5, 0.4],
                    "force": [2.0, 0.0, 3.0],
                }
            ],
            "initial": {"q": [0.5, 0.4]},
        },
        base=ROOT / "configs",
    )
    result = build(s).run()
    expected = np.array([0.5, 0.4]) + sign * result.tau_h[-1] / 16.0
    np.testing.assert_allclose(result.q[-1], expected, atol=1e-4)
    assert np.abs(result.tau_h[-1]).max() > 0.5  # the displacement is not trivially zero


@pytest.mark.parametrize(
    ("config", "robot"),
    [
        ("paper_two_link", None),
        ("force_triggered_stop", None),
        ("panda_compliant", None),
        ("generic_arm", "kinova"),  # continuous joints: angles for the laws, q by integrate
        ("generic_arm", "double_pendulum_continuous"),
    ],
)
def test_the_fused_tick_is_the_components_calls_to_the_bit(config, robot, monkeypatch):
    # simulate() writes the steady ticks out (simulation._fused) when the controller and the
    # plant allow it; the same run through the components' own calls (controller.step's
    # choose + command, plant.step) must give the same log to the last bit, switches, ϕ and
    # effort clamping included.
    from ftic.resources import shipped_configs
    from ftic.scenario.schema import robot_overrides
    from ftic.sim.loop import _Tick

    modular = _Tick.modular
    calls = [0]

    def counted(self, *args):  # type: ignore[no-untyped-def]
        calls[0] += 1
        return modular(self, *args)

    monkeypatch.setattr(_Tick, "modular", counted)
    overrides = [] if robot is None else robot_overrides(robot)
    logs, modular_ticks = [], []
    for fused in (True, False):
        experiment = build(load_scenario(shipped_configs()[config], overrides))
        assert experiment.controller.fusable and experiment.plant.fusable
        if not fused:
            experiment.plant.fusable = False
        calls[0] = 0
        logs.append(experiment.run())
        modular_ticks.append(calls[0])
    fast, slow = logs
    assert len(fast.segments) >= 2
    # the fused run took its own path on most ticks; the other, the components' on every one
    assert modular_ticks[0] < 0.2 * len(fast.t), modular_ticks
    assert modular_ticks[1] == len(slow.t)
    for name in ("q", "v", "a", "tau", "tau_h", "r", "phi", "q_ref", "law", "saturated"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)


def test_progress_and_frames_come_at_their_ticks_with_the_logged_state():
    # simulate() calls progress every N/20 ticks and on_frame every frame_every ticks, after
    # the tick, with (t, q, f_h, mode, q_ref) of that tick's row: checked against the log.
    from ftic.sim.loop import simulate

    experiment = build(load_scenario(default_scenario(), ["timeline.2.end=16"]))
    x = experiment
    fractions: list[float] = []
    frames: list[tuple] = []

    def on_frame(t, q, f, mode, q_ref):  # type: ignore[no-untyped-def]
        frames.append((t, q.copy(), np.array(f, copy=True), mode, q_ref.copy()))

    log = simulate(x.controller, x.plant, x.interaction, x.force, 16.0, progress=fractions.append,
                   on_frame=on_frame, frame_every=7, chunk_every=500)  # fmt: skip
    N = len(log.t)
    every = max(N // 20, 1)
    assert fractions == [k / N for k in range(0, N, every)] + [1.0]
    assert [round(t / x.controller.dt) for t, *_ in frames] == list(range(0, N, 7))
    for t, q, f, mode, q_ref in frames:
        k = round(t / x.controller.dt)
        assert t == log.t[k]
        np.testing.assert_array_equal(q, log.q[k])
        np.testing.assert_array_equal(f, log.f_h[k])
        np.testing.assert_array_equal(q_ref, log.q_ref[k])
        assert mode == int(log.mode[k])
