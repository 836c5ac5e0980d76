"""Random serial chains run ``generic_arm``: any sane URDF chain, not only the catalogued arms.

The generator draws 3 to 24 joints of mixed types (revolute, prismatic, continuous), random axes
and link offsets, a fixed joint mid-chain, physically valid inertias (solid boxes of random
size and mass, so the triangle inequality holds) and light joint damping. Its arms are about
1 m long and 6 kg heavy whatever their number of joints, as real arms are. Each chain must pass
the same checks as the catalogued arms, and a 48-joint chain must run without diverging.
Chains of a wider family (:func:`urdf_chains.wide_chain`: spinning joints, light tips, 3 to 48
joints) must pass them too; those that do not yet are listed with what fails.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.cli import main
from ftic.errors import ConfigError
from ftic.scenario.schema import load_scenario, robot_overrides
from ftic.scenario.specs import sized_signal
from ftic.sim.builder import build, scenario_robot
from ftic.sim.laws import ScenarioLaws
from ftic.sim.logfile import read_log
from ftic.sim.tuning import check_push_held, robot_tuning
from urdf_chains import check_aim, final_e_im, random_chain, wide_chain


def run_on(urdf: str, tmp_path: Path, name: str) -> dict:
    path = tmp_path / f"{name}.urdf"
    path.write_text(urdf)
    out = tmp_path / name
    code = main(
        [
            "run",
            "generic_arm",
            "--robot",
            str(path),
            "--out",
            str(out),
            "--no-figures",
            "--no-replay",
        ]
    )
    assert code == 0, name
    return json.loads((out / "metrics.json").read_text())


#: Random chains on which generic_arm does not yet meet every check (measured; strict).
CHAIN_GAPS: dict[tuple[int, int], str] = {}


@pytest.mark.parametrize(
    ("n", "seed"),
    [
        pytest.param(n, seed, marks=pytest.mark.xfail(strict=True, reason=CHAIN_GAPS[n, seed]))
        if (n, seed) in CHAIN_GAPS
        else (n, seed)
        for n, seed in [
            (3, 0),
            (3, 1),
            (3, 2),
            (5, 1),
            (7, 0),
            (7, 1),
            (7, 2),
            (12, 2),
            (12, 3),
            (12, 4),
            (12, 0),
            (24, 0),
            (24, 1),
            (24, 4),
        ]
    ],
)
def test_random_chain_runs_all_modes(n: int, seed: int, tmp_path: Path) -> None:
    run_on(random_chain(n, seed), tmp_path, f"chain{n}")
    check_all(tmp_path / f"chain{n}")


def check_all(out: Path) -> None:
    """Every check of ``tests/test_any_arm.py`` on a run's folder ``out``; AIM's final ``e_im``
    per unit of each joint's ``M_d`` (the paper's units, :func:`urdf_chains.final_e_im`), as
    there."""
    segments = json.loads((out / "metrics.json").read_text())["segments"]
    assert [s["mode"] for s in segments] == ["AIM", "PIM", "SSM", "AIM", "SSM"]
    assert segments[-1]["forced"]
    assert segments[1]["final_error"] < 1e-3, segments[1]
    assert segments[2]["final_error"] < 1e-3 and segments[4]["final_error"] < 1e-3
    inside = max(s["max_torque_step"] for s in segments)
    assert all(s["switch_torque_step"] <= inside + 1e-12 for s in segments[1:])
    assert all(max(s["position_excursion"]) == 0.0 for s in segments)
    exp = build(load_scenario(out / "scenario.yaml"))  # as the run had it
    M_d = np.diag(exp.controller.laws[0].admittance.M_d)
    log = read_log(out / "log.npz")
    check_aim(segments, final_e_im(segments, log, M_d))
    assert np.all(np.abs(log["tau"]) <= exp.robot.effort_limit * (1 + 1e-12))


#: Chains of the wider family (:func:`urdf_chains.wide_chain`) on which generic_arm does not yet
#: meet every check (measured; strict). What was measured (issue 23):
#:
#: * ``tuning: robot`` raises AIM's and PIM's relays on light joints
#:   (:func:`ftic.sim.tuning.light_scale`): with it every 3- to 12-joint chain here passes
#:   (wide 6/1, 6/2, 12/0, 12/1, 12/2 and random 12/3, 24/1 did not before), and the 24-joint
#:   chains' second AIM converges; their first AIM (0–3 s) does not;
#: * the first AIM of the 24-joint chains: ``r`` slides by 1 s, then drifts again on joints of
#:   moderate ``(M0⁻¹)_jj`` (wide 24/0's j16, 179: ``l3 = 19.6``) as the push's joint torque swings
#:   fastest (2.6–3 s, ``τ_h`` on j16 from −0.1 to −4.2 N·m in 0.3 s; measured before the
#:   impedance was fitted over the reachable states, which leaves it so); the drift
#:   ``r ≈ (ḋ − l3)/l4`` puts the disturbance rate just above the relay. A larger power in the
#:   light scale (1/3) or ``l4`` scaled with it (``s``, ``s²``) brings ‖r‖∞ down but lets the
#:   relays chatter into ``e_im`` (0.34–0.58 at AIM's end, and the second AIM fails); a relay in the
#:   inertia-weighted coordinates ``Lᵀr`` (``M0 = LLᵀ``, the input gain ``LᵀM⁻¹L`` symmetric
#:   with eigenvalues 0.94–1.12) was worse on wide 12/0 (e_im 1.08–9.15 for scales 1–100);
#: * with no model error (``robot.nominal.perturbation.random=0``) wide 12/0 and 24/0 pass every
#:   check (24/0's AIMs end with e_im 0.136 and 0.128): it is the 10 % model error's disturbance
#:   ``d ≈ M0⁻¹Δτ`` on light joints, not the gains' fit to g (``g = (M⁻¹M0)_jj`` 0.84–1.14 on
#:   wide 12/0);
#: * wide 48/0: the first tick saturates 15 joints with ``r = 0``: the admittance's own
#:   acceleration ``M_d⁻¹τ_h``, on all 48 joints at once, needs ``M0·M_d⁻¹·Jᵀf`` up to 19 times
#:   the effort margin over gravity for a push of ``PUSH_HELD`` units (baxter and tiago, which
#:   pass, 5.8; wide 24/0 1.3). An impedance 40 times the paper's (``M_d = 40``,
#:   ``B_d = 320``, ``K_d = 640``) keeps it from diverging, but PIM never converges (e_p 0.30)
#:   and even with no model error the stops speed the arm up 15–19 times. It is now refused
#:   before the run (:func:`test_a_48_joint_wide_chain_is_refused_with_the_torque_it_needs`:
#:   its first push needs 1889 N·m, 1.89 times ``j1``'s limit, at home); with the refusal's
#:   ``M_d`` way out (``controller.aim.M_d=100``) AIM runs and PIM diverges at 3.005 s;
#: * the 24-joint chains' first AIM with ``l3`` sized on the disturbance rate measured along
#:   the run's own log (an oracle): wide 24/0 passes (``e_im`` 0.298 and 0.274), the rate
#:   predicted from the nominal model with sampled 10 % errors is 0.1–4.3 times the realised
#:   one per joint and fails (0.833 / 0.413); ``docs/controllers.md`` has the numbers.
WIDE_GAPS: dict[tuple[int, int], str] = {
    (24, 0): "the first AIM never converges: ‖r‖∞ above 1e-3 at its end, e_im/M_d 2.69",
    (24, 1): "the first AIM never converges: ‖r‖∞ above 1e-3 at its end (e_im/M_d 0.133)",
    (24, 2): "the first AIM never converges: ‖r‖∞ above 1e-3 at its end (e_im/M_d 0.245)",
}


@pytest.mark.parametrize(
    ("n", "seed"),
    [
        pytest.param(n, seed, marks=pytest.mark.xfail(strict=True, reason=WIDE_GAPS[n, seed]))
        if (n, seed) in WIDE_GAPS
        else (n, seed)
        for n, seed in ((n, seed) for n in (3, 6, 12, 24) for seed in (0, 1, 2))
    ],
)
def test_a_chain_of_the_wider_family_runs_all_modes(n: int, seed: int, tmp_path: Path) -> None:
    """Random axes, joints spinning their own light link, fixed brackets, light tips, damping
    0.05, effort limits 1000: another generator's chains, as the any-arm issue drew them."""
    run_on(wide_chain(n, seed), tmp_path, f"wide{n}")
    check_all(tmp_path / f"wide{n}")


def test_a_48_joint_wide_chain_is_refused_with_the_torque_it_needs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Wide 48/0 cannot follow generic_arm's first push even at home (every joint saturated on
    the first tick and the run diverged at 3 ms): it is refused before the run, with one line
    naming the joint, the torque AIM's admittance needs there, the effort limit and the ways
    out; the torque is checked against Pinocchio's ``M0·M_d⁻¹·Jᵀf + G − Jᵀf`` at the home."""
    path = tmp_path / "wide48.urdf"
    path.write_text(wide_chain(48, 0))
    out = tmp_path / "wide48"
    code = main(["run", "generic_arm", "--robot", str(path), "--out", str(out), "--no-figures"])
    assert code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: timeline.0.force: "), lines
    message = lines[0]
    for way_out in ("robot.locked_joints", "effort limits", "controller.aim", "push less"):
        assert way_out in message
    assert not (out / "metrics.json").exists()
    # the numbers, independently: the first AIM's push (weight·0.03·(sin 2t, sin(2t + 1),
    # cos 2t)) on every tick of [0, 3) s, at the tuning's home, with the nominal M0 and the
    # true gravity
    s = load_scenario("generic_arm", robot_overrides(str(path)))
    robot = scenario_robot(s)
    tuning = robot_tuning(robot, s)
    M_d = ScenarioLaws(s, robot, tuning).impedance[0]
    q = tuning.home_q
    M0 = pin.crba(robot.nominal, robot.nominal.createData(), q)
    M0 = np.triu(M0) + np.triu(M0, 1).T
    data = robot.model.createData()
    G = pin.computeGeneralizedGravity(robot.model, data, q)
    J = pin.computeFrameJacobian(
        robot.model, data, q, robot.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )[:3]
    t = np.arange(3000) * 1e-3
    f = tuning.scale.weight * 0.03 * np.stack([np.sin(2 * t), np.sin(2 * t + 1), np.cos(2 * t)])
    tau_h = J.T @ f
    tau = M0 @ np.linalg.solve(M_d, tau_h) + G[:, None] - tau_h
    ratio = np.abs(tau) / robot.effort_limit[:, None]
    j, k = np.unravel_index(np.argmax(ratio), ratio.shape)
    assert ratio[j, k] > 1.0
    assert f"needs {abs(tau[j, k]):.4g} N·m on joint {robot.joint_names[j]!r}" in message
    assert f"at t = {t[k]:.6g} s" in message and f"effort limit of {1000:.4g}" in message
    assert f"({abs(G[j]):.4g} of it holding gravity)" in message
    assert f"an M_d above this run's ({M_d[j, j]:.4g} on that joint)" in message
    # at or above the stop's threshold R the stop takes over: those ticks are not the push's
    force = sized_signal(s.timeline[0].force, (3, 6), "f", "the force", tuning.scale, s.base)
    args = (tuning, force, M_d, 1.0, (0.0, 3.0), 1e-3, "timeline.0.force")
    lowest = float(np.min(np.linalg.norm(f, axis=0)))
    check_push_held(*args, R=0.5 * lowest)  # every tick at or above R: nothing to refuse
    with pytest.raises(ConfigError, match="'j1'"):
        check_push_held(*args)


def test_a_48_joint_chain_runs(tmp_path: Path) -> None:
    segments = run_on(random_chain(48, 5), tmp_path, "chain48")["segments"]
    assert len(segments) == 5
    assert all(np.isfinite(s["final_error"]) for s in segments)
    # and converges: with its damping compensated implicitly the paper's gains hold it
    assert segments[1]["final_error"] < 1e-3
    assert segments[2]["final_error"] < 1e-3 and segments[4]["final_error"] < 1e-3
