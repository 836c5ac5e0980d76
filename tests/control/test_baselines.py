"""Baseline controllers (controller.type), the adaptive law's regressor, and ftic compare."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.cli import main
from ftic.control.baseline_controller import inertial_parameters
from ftic.robot import load_robot
from ftic.scenario.schema import validate
from ftic.sim.builder import build

ROBOTS = Path(__file__).resolve().parents[2] / "robots"


@pytest.mark.parametrize("name", [str(ROBOTS / "two_link.urdf"), "panda", "ur5"])
def test_regressor_reproduces_rnea_and_the_slotine_li_term(name: str) -> None:
    m = load_robot(name).nominal
    d = m.createData()
    theta = inertial_parameters(m)
    rng = np.random.default_rng(1)
    zero = np.zeros(m.nv)
    for _ in range(3):
        q = pin.randomConfiguration(m)
        v, vr, a = rng.normal(size=(3, m.nv))
        Y = pin.computeJointTorqueRegressor(m, d, q, v, a).copy()
        assert np.abs(Y @ theta - pin.rnea(m, d, q, v, a)).max() < 1e-9
        # the polarisation of baseline_controller: M a + C(q, v) v_r + G, exactly
        Ysl = pin.computeJointTorqueRegressor(m, d, q, zero, a).copy()
        Ysl += 0.25 * pin.computeJointTorqueRegressor(m, d, q, v + vr, zero)
        Ysl -= 0.25 * pin.computeJointTorqueRegressor(m, d, q, v - vr, zero)
        C = pin.computeCoriolisMatrix(m, d, q, v).copy()
        expected = pin.crba(m, d, q) @ a + C @ vr + pin.computeGeneralizedGravity(m, d, q)
        assert np.abs(Ysl @ theta - expected).max() < 1e-9
        # the naive Y(q, q̇, q̈_r) gives C(q, q̇) q̇ instead: not the same
        assert np.abs(Y @ theta - expected).max() > 1e-6


def _pim_only(paper_data: dict, controller_type: str, **controller: object) -> dict:
    """Two-link arm with an exact-structure model (no friction), nominal masses off by 30 %,
    one PIM segment of 6 s, no human force."""
    data = paper_data
    nominal = str(ROBOTS / "two_link_nominal.urdf")
    data["robot"] = {
        "urdf": nominal,
        "nominal": {"perturbation": {"mass_scale": 0.7}},
        "interaction_frame": "tool",
    }
    seg = data["timeline"][1]
    seg.update(start=0.0, end=6.0)
    seg.pop("force")
    data["timeline"] = [seg]
    data["controller"]["type"] = controller_type
    data["controller"].update(controller)
    return data


def _run(data: dict):
    exp = build(validate(data))
    return exp, exp.run()


def test_adaptive_drives_the_error_to_zero_with_a_bounded_estimate(paper_data) -> None:
    exp, res = _run(_pim_only(paper_data, "adaptive"))
    e = np.abs(res.e_p).max(axis=1)
    assert e[-1] < 1e-4 < e[0]
    assert np.abs(res.e_p[-1000:]).max() < 2e-4
    theta, theta0 = exp.controller.theta, exp.controller.theta0
    assert np.all(np.isfinite(theta))
    assert np.linalg.norm(theta - theta0) < 10 * np.linalg.norm(theta0)
    assert np.linalg.norm(theta - theta0) > 0  # it did adapt


def test_without_adaptation_the_same_law_keeps_an_error(paper_data) -> None:
    # gamma = 0: the nominal (30 % light) model stays: the error does not go to zero
    _, res = _run(_pim_only(paper_data, "adaptive", baseline={"gamma": 0.0}))
    assert np.abs(res.e_p[-1]).max() > 1e-3


@pytest.mark.parametrize(
    ("kind", "tol"), [("ctc", 1e-4), ("smc", 1e-4), ("sta", 1e-4), ("pd_gravity", 5e-2)]
)
def test_baselines_converge_on_an_exact_model(paper_data, kind: str, tol: float) -> None:
    data = _pim_only(paper_data, kind)
    data["robot"]["nominal"] = {}  # exact: ctc and smc are then exact feedback linearisations
    _, res = _run(data)
    assert np.abs(res.e_p[-1]).max() < tol < np.abs(res.e_p[0]).max()


def test_sta_is_the_paper_law_without_l2_l4_and_phi_off_has_no_phi(paper_data) -> None:
    exp = build(validate({**paper_data, "controller": {**paper_data["controller"], "type": "sta"}}))
    assert all(
        np.all(exp.gains[m]["l2"] == 0) and np.all(exp.gains[m]["l4"] == 0) for m in exp.gains
    )
    data = {**paper_data, "controller": {**paper_data["controller"], "phi": False}}
    exp = build(validate(data))
    res = exp.run()
    assert np.all(res.phi == 0)
    # without ϕ the torque jumps at the switches (Fig. 6's point)
    assert np.abs(res.tau[8000] - res.tau[7999]).max() > 5


def test_unknown_controller_type_is_one_error_line(write_scenario, paper_data, capsys) -> None:
    paper_data["controller"]["type"] = "lqr"
    assert main(["run", str(write_scenario(paper_data, "s.yaml")), "--no-figures"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: controller.type: ")
    assert "adaptive" in err[0] and "smc" in err[0]


def test_compare_writes_json_png_and_runs(tmp_path: Path, paper_path: Path, capsys) -> None:
    out = tmp_path / "cmp"
    assert (
        main(["compare", str(paper_path), "--controllers", "ftic,ftic_no_phi", "--out", str(out)])
        == 0
    )
    doc = json.loads((out / "comparison.json").read_text())
    segs = {k: v["segments"] for k, v in doc["controllers"].items()}
    assert set(segs) == {"ftic", "ftic_no_phi"}
    step = "switch_torque_step"
    assert segs["ftic"][1][step] < 1e-9 < 5 < segs["ftic_no_phi"][1][step]
    assert segs["ftic"][2]["stop"]["stopping_time"] is not None
    assert (
        doc["controllers"]["ftic"]["phi"] == "on"
        and doc["controllers"]["ftic_no_phi"]["phi"] == "off"
    )
    # the same AIM numbers under the same names as the run's metrics.json
    run = json.loads((out / "ftic" / "metrics.json").read_text())["segments"][0]
    assert set(segs["ftic"][0]["errors"]) == {"e_a", "e_im"}
    assert segs["ftic"][0]["errors"] == run["errors"]
    assert segs["ftic"][0]["actuator"] == run["actuator"]
    assert (
        run["errors"]["e_a"]["unit"] == "rad or m" and run["errors"]["e_im"]["unit"] == "N·m or N"
    )
    assert (out / "comparison.png").stat().st_size > 0 and (out / "ftic" / "log.npz").exists()
    assert "ftic_no_phi" in capsys.readouterr().out
    assert main(["compare", str(paper_path), "--controllers", "ftic,foo"]) == 2
    assert "error: --controllers: unknown controller 'foo'" in capsys.readouterr().err


@pytest.mark.parametrize("kind", ["adaptive", "ctc"])
def test_every_baseline_runs_with_or_without_phi(paper_data, kind: str) -> None:
    """Like with like: a baseline takes ϕ of (17) at its switches as the paper's law does."""
    c = paper_data["controller"]
    steps = {}
    for phi in (True, False):
        data = {
            **paper_data,
            "controller": {**c, "type": kind, "phi": {**c["phi"], "enabled": phi}},
        }
        data["sim"] = {**paper_data["sim"], "duration": 8.2}
        _, res = _run(data)
        # the switch at 8 s: the force's own jump rides the 10 ms ramp, the rest is ϕ
        steps[phi] = np.abs(res.tau[8000] - res.tau[7999]).max()
        assert (np.abs(res.phi[8000:]).max() > 0) == phi
    assert steps[True] < 1.0 < 5.0 < steps[False]


def test_adaptive_friction_columns_and_sigma_modification(paper_data) -> None:
    exp, _ = _run(_pim_only(copy.deepcopy(paper_data), "adaptive", baseline={"friction": True}))
    ctrl = exp.controller
    assert ctrl.theta.size == ctrl.theta0.size == 10 * 2 + 2  # a friction column per joint
    assert np.all(ctrl.theta0[-2:] == 0.0) and np.any(ctrl.theta[-2:] != 0.0)  # it learns them
    # σ-modification keeps θ̂ near θ̂(0): a large σ, a small drift
    free, _ = _run(_pim_only(copy.deepcopy(paper_data), "adaptive"))
    held, _ = _run(_pim_only(copy.deepcopy(paper_data), "adaptive", baseline={"sigma": 50.0}))
    drift = [np.linalg.norm(e.controller.theta - e.controller.theta0) for e in (free, held)]
    assert drift[1] < 0.5 * drift[0]
