"""ftic tune and the gain search of ftic.analysis.gains: (16) against the proof's own matrices, and
the
finding that the paper scenario has no self-consistent gains (docs/controllers.md)."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
import yaml

from ftic.analysis import gains
from ftic.cli.run import config_path
from ftic.cli.tune import search
from ftic.scenario.schema import load_scenario


def test_16_does_not_make_a_minus_e_positive_definite() -> None:
    # d_c = 1, l1 = 1.6 > 5^¼ = 1.495, l3 = 1.1 > 1, l2 = 0.5, l4 = 1.1 × its bound: (16) holds.
    l1, l2, l3, dc = 1.6, 0.5, 1.1, 1.0
    l4 = 1.1 * gains.l4_bound(l1, l2, l3, dc)
    assert all(c.holds for c in gains.conditions(l1, l2, l3, l4, dc))
    # By hand, the 1-3 minor of A − E(d_c): l1²(l3 − d_c)/2 − d_c² = 2.56·0.1/2 − 1 = −0.872
    ae = gains.A_matrix(l1, l2, l3, l4) - gains.E_matrix(l1, l2, dc)
    assert ae[0, 0] * ae[2, 2] - ae[0, 2] ** 2 == pytest.approx(-0.872)
    assert gains.ae_necessary(l1, l3, dc) == pytest.approx(1 + 2 / 2.56)
    rep = gains.mode_report({"l1": l1, "l2": l2, "l3": l3, "l4": l4}, dc)
    assert rep["holds"] and not rep["proof_holds"]
    assert rep["lyapunov"]["lambda_min_A_minus_E"] < 0 and rep["settling_bound"] is None


@pytest.mark.parametrize("dc", [0.5, 39.21, 465.5, 1e4])
@pytest.mark.parametrize("margin", [1.1, 1.5])
def test_tuned_gains_satisfy_16_and_the_proof_with_the_margin(dc: float, margin: float) -> None:
    g = gains.tuned(dc, margin)
    c = gains.conditions(g["l1"], g["l2"], g["l3"], g["l4"], dc)
    assert all(x.lhs >= margin * x.rhs * (1 - 1e-12) for x in c if x.rhs > 0)
    assert gains.proof_holds(g["l1"], g["l2"], g["l3"], g["l4"], margin * dc)
    rep = gains.mode_report(g, dc)
    assert rep["holds"] and rep["proof_holds"] and rep["settling_bound"] is not None
    # the smallest l3 of the search: one step lower fails (16)'s margin or the proof
    assert g["l3"] <= margin * 8.0 * dc


def test_the_paper_scenario_has_no_self_consistent_gains() -> None:
    path = config_path("paper_two_link")
    # the paper's law as printed: the force ramp of issue 20 adds its own fast ḋ to SSM's d_c
    literal = ["controller.ssm.handover=none", "controller.phi.force_ramp=0"]
    out = search(load_scenario(path, literal).to_dict(), path.parent, 1.1, rounds=2)
    first, second = out["rounds"]
    assert not out["consistent"]
    assert not first["holds"]  # the paper's own gains violate (16)
    # round 2 runs the smallest gains that satisfy (16) and the proof for round 1's d_c ...
    for mode, key in gains.MODE_KEY.items():
        g = {k: second["gains"][key][k] for k in ("l1", "l2", "l3", "l4")}
        assert g == pytest.approx(gains.tuned(first["d_c"][mode], 1.1))
        rep = gains.mode_report(g, first["d_c"][mode])
        assert rep["holds"] and rep["proof_holds"]
    # ... and its own disturbance outgrows them: d_c rises several-fold in every mode
    for mode in ("AIM", "PIM", "SSM"):
        assert second["d_c"][mode] > 4 * first["d_c"][mode]
    assert not second["holds"]
    assert out["data"] == second["data"]  # what tune writes: those gains
    # and at 1 kHz they miss the paper run's done-when numbers (AIM < 0.05, SSM < 1e-4)
    assert second["judged"]["AIM@0"] > 0.05 and second["judged"]["SSM@15"] > 1e-4
    assert second["judged"]["PIM@8"] < 1e-4


def test_tune_cli_says_so_in_one_line_and_writes_the_scenario(tmp_path) -> None:
    out = tmp_path / "tuned.yaml"
    cmd = [
        sys.executable,
        "-m",
        "ftic.cli",
        "tune",
        "paper_two_link",
        "--target",
        "16",
        "--rounds",
        "2",
        "-o",
        str(out),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    lines = [x for x in proc.stderr.splitlines() if x.startswith("ftic tune:")]
    assert len(lines) == 1 and "no self-consistent gains for (16)" in lines[0]
    text = out.read_text()
    assert text.startswith("# 'ftic tune' (margin 1.1): no self-consistent gains")
    data = yaml.safe_load(text)
    assert data["name"] == "paper_two_link" and data["timeline"][2]["mode"] == "ssm"
    assert data["controller"]["ssm"]["l3"] > 8.0 and math.isfinite(data["controller"]["aim"]["l4"])
