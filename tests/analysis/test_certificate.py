"""The certificate (ftic.analysis.certificate, ftic.analysis.run_certificate.certificate): the
SDP's P checked without the LMI's matrices, the run-side quantities checked against the log's
own dynamics, the CLI as a user calls it, and tune ending certified (docs/controllers.md, "A
certificate that holds")."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from ftic.analysis import certificate as cert
from ftic.analysis import gains, run_certificate
from ftic.cli.common import config_path
from ftic.cli.tune import judged
from ftic.scenario import load_scenario
from ftic.scenario.schema import validate
from ftic.sim.builder import build

PAPER = cert.Gains(3.0, 5.0, 8.0, 4.0)
#: joint 2 of the paper arm: G_22 over the paper run
G2 = (0.2138, 0.3579)


def vdot(P: np.ndarray, l: cert.Gains, g: float, r: np.ndarray, rho: np.ndarray, delta: float):
    """V̇ = ∇V · (ṙ, ρ̇) from the scalar sliding dynamics, written out with NumPy:
    ṙ = −g(l1|r|^½ sgn r + l2 r + ρ), ρ̇ = l3 sgn r + l4 r + δ, V = ζᵀPζ, ζ = (|r|^½ sgn r, r, ρ)."""
    s = np.sqrt(np.abs(r)) * np.sign(r)
    zeta = np.stack([s, r, rho])
    Pz = P @ zeta.reshape(3, -1)
    r_dot = -g * (l.l1 * s + l.l2 * r + rho)
    rho_dot = l.l3 * np.sign(r) + l.l4 * r + delta
    dV_dr = 2 * (Pz[0] / (2 * np.sqrt(np.abs(r))) + Pz[1])
    dV_drho = 2 * Pz[2]
    return dV_dr * r_dot + dV_drho * rho_dot


def grid() -> tuple[np.ndarray, np.ndarray]:
    r = np.concatenate([-np.logspace(-8, 2, 120), np.logspace(-8, 2, 120)])
    rho = np.concatenate([-np.logspace(-6, 3, 90), [0.0], np.logspace(-6, 3, 90)])
    R, RHO = np.meshgrid(r, rho)
    return R.ravel(), RHO.ravel()


def test_paper_gains_certify_the_issue_hand_numbers() -> None:
    # the issue's hand search: 5.56 at g = 1, 0.90 on [0.26, 0.51], 34.7 at six times the gains
    assert cert.largest_C(PAPER, 1.0, 1.0)[0] == pytest.approx(5.56, rel=0.02)
    assert cert.largest_C(PAPER, 0.26, 0.51)[0] == pytest.approx(0.90, rel=0.02)
    assert cert.largest_C(PAPER.scaled(6), 0.26, 0.51)[0] == pytest.approx(34.7, rel=0.02)
    # C < l3 is necessary: never certified beyond it
    assert cert.solve(PAPER, 1.0, 1.0, PAPER.l3) is None
    # the standard STA (l2 = l4 = 0) has no P of this form: ζ2 = r has no dissipation of its own
    assert cert.solve(cert.Gains(3.0, 0.0, 8.0, 0.0), 1.0, 1.0, 0.0) is None


def test_certified_P_makes_vdot_negative_on_a_grid_at_both_vertices_and_between() -> None:
    l = PAPER.scaled(6)
    C_cert, _ = cert.largest_C(l, *G2)
    C = 0.9 * C_cert
    sol = cert.solve(l, *G2, C)
    assert sol is not None and sol.verified
    R, RHO = grid()
    for g in (G2[0], 0.5 * (G2[0] + G2[1]), G2[1]):
        for delta in (-C, 0.0, C):
            vd = vdot(sol.P, l, g, R, RHO, delta)
            assert np.all(vd < 0), (g, delta, R[np.argmax(vd)], RHO[np.argmax(vd)])
    # the rates the bound uses hold on the grid: V̇ ≤ −a V^½ − b V (a little slack for rounding)
    z = np.stack([np.sqrt(np.abs(R)) * np.sign(R), R, RHO])
    V = np.einsum("in,ij,jn->n", z, sol.P, z)
    for g in G2:
        for delta in (-C, C):
            vd = vdot(sol.P, l, g, R, RHO, delta)
            assert np.all(vd <= -(sol.a * np.sqrt(V) + sol.b * V) * (1 - 1e-6) + 1e-12)


def test_uncertified_C_has_a_state_where_vdot_is_positive() -> None:
    # The paper's gains on joint 2's range: certified only up to C ≈ 1.3. Take the P for C just
    # below, and a C three times above: the LMI has no P there, and for this P a grid state
    # with V̇ > 0 exists (at the worst sign of δ), so the failure is real, not the solver's.
    C_cert, _ = cert.largest_C(PAPER, *G2)
    assert 1.0 < C_cert < 1.6
    sol = cert.solve(PAPER, *G2, 0.95 * C_cert)
    assert sol is not None
    assert cert.solve(PAPER, *G2, 3 * C_cert) is None
    R, RHO = grid()
    worst = max(
        float(np.max(vdot(sol.P, PAPER, g, R, RHO, d * 3 * C_cert)))
        for g in G2
        for d in (-1.0, 1.0)
    )
    assert worst > 0
    # and at the C it was found for, none
    assert all(
        np.all(vdot(sol.P, PAPER, g, R, RHO, d * 0.95 * C_cert) < 0) for g in G2 for d in (-1, 1)
    )


def test_smallest_scale_is_the_smallest() -> None:
    s, sol = cert.smallest_scale(PAPER, *G2, 20.0)
    assert sol.verified and cert.largest_C(PAPER.scaled(s), *G2)[0] >= 20.0 * (1 - cert.RTOL)
    assert cert.solve(PAPER.scaled(s * (1 - 3 * cert.RTOL)), *G2, 20.0) is None


@pytest.fixture(scope="module")
def paper_run():
    experiment = build(load_scenario(config_path("paper_two_link")))
    return experiment, experiment.run()


def test_w_and_rho_reproduce_the_logged_sliding_dynamics(paper_run) -> None:
    # Independent of the certificate: with w, z and ϕ from the log, the sliding variable must
    # obey ṙ = −G(l1|r|^½ sgn r + l2 r + ρ) tick by tick (the full matrix G here).
    import pinocchio as pin

    experiment, result = paper_run
    robot = experiment.robot
    for seg in result.segments:
        d = run_certificate.sliding_data(experiment, result, seg)
        sl = slice(seg.first, seg.stop)
        q, r = result.q[sl], result.r[sl]
        mdata, ndata = robot.model.createData(), robot.nominal.createData()
        res, scale = [], []
        for k in range(0, len(r) - 1, 7):
            M = pin.crba(robot.model, mdata, q[k])
            M0 = pin.crba(robot.nominal, ndata, q[k])
            M, M0 = np.triu(M) + np.triu(M, 1).T, np.triu(M0) + np.triu(M0, 1).T
            G = np.linalg.solve(M, M0)
            u = 3.0 * np.sqrt(np.abs(r[k])) * np.sign(r[k]) + 5.0 * r[k] + d["rho"][k]
            measured = (r[k + 1] - r[k]) / result.dt
            res.append(np.abs(measured + G @ u).max())
            scale.append(np.abs(measured).max() + np.abs(G @ u).max())
        # within a tick's discretisation: the residual is a few % of ṙ's size at most
        assert max(res) < 0.05 * max(scale) + 0.05, (seg.mode.name, max(res), max(scale))


def test_paper_gains_the_certificate_fails(paper_run) -> None:
    experiment, result = paper_run
    doc = run_certificate.certificate(experiment, result)
    lumped = {m["mode"]: m["d_c_estimated"] for m in gains.check(experiment, result)["modes"]}
    assert not doc["holds"] and doc["per"] == "joint"
    for mode in ("AIM", "PIM", "SSM"):
        m = doc["modes"][mode]
        assert 0.2 < m["g_min"] < m["g_max"] < 0.6
        # C is measured from ẇ and ϕ̇: the lumped d_c of (16), which holds the command, is
        # several times larger
        assert m["C_needed"] < lumped[mode] / 3
    for mode in ("AIM", "PIM"):
        m = doc["modes"][mode]
        assert not m["holds"] and m["binding_joint"] == "joint2"
        assert m["C_certified"] < m["C_needed"]
    # the safe stop hands the integral over: what is left for the stop's term to learn is small,
    # and the paper's stop gains are certified for it
    assert doc["modes"]["SSM"]["holds"]
    # the ẇ figures of the issue, after the first 0.5 s: AIM 11, PIM 25-27 (joint 2)
    assert doc["modes"]["AIM"]["C_needed"] == pytest.approx(11.0, rel=0.05)
    assert 24 < doc["modes"]["PIM"]["C_needed"] < 28


def test_the_literal_stop_is_not_certified_at_the_paper_gains() -> None:
    path = config_path("paper_two_link")
    literal = ["controller.ssm.handover=none", "controller.phi.force_ramp=0"]
    experiment = build(load_scenario(path, literal))
    result = experiment.run()
    m = run_certificate.certificate(experiment, result)["modes"]["SSM"]
    assert not m["holds"] and m["C_certified"] < m["C_needed"]


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ftic.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_check_gains_json_and_strict_as_a_user_calls_them() -> None:
    proc = _cli("check-gains", "paper_two_link", "--json", "--strict")
    assert proc.returncode == 1, proc.stderr
    doc = json.loads(proc.stdout)
    assert {"modes", "holds", "proof_holds", "phi", "certificate"} <= set(doc)
    assert doc["holds"] is False  # (16), the paper's conditions, reported as before
    c = doc["certificate"]
    assert c["holds"] is False
    for m in c["modes"].values():
        assert isinstance(m["holds"], bool)
        assert {"C_certified", "C_needed", "g_min", "g_max"} <= set(m)
    assert not all(m["holds"] for m in c["modes"].values())


def test_check_gains_without_strict_exits_0(capsys) -> None:
    from ftic.cli import main

    assert main(["check-gains", "paper_two_link"]) == 0
    out = capsys.readouterr().out
    assert "certificate does NOT hold" in out and "what it does not cover" in out


def test_tune_ends_certified_and_its_run_meets_the_bounds(tmp_path) -> None:
    out = tmp_path / "tuned.yaml"
    proc = _cli("tune", "paper_two_link", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "the certificate holds for the tuned run" in proc.stderr
    data = yaml.safe_load(out.read_text())
    assert data["name"] == "paper_two_link"
    check = _cli("check-gains", str(out), "--json", "--strict")
    assert check.returncode == 0, check.stderr
    c = json.loads(check.stdout)["certificate"]
    assert c["holds"] and all(m["holds"] for m in c["modes"].values())
    # the certified gains' run: the measured perturbation (ẇ once ϕ settled) is below the C
    # certified, joint by joint
    for m in c["modes"].values():
        for x in m["joints"]:
            assert x["C_needed"] <= x["C_certified"]
            assert math.isfinite(x["settling_bound"])
    experiment = build(load_scenario(out))
    result = experiment.run()
    errs = judged(result)
    assert errs["AIM@0"] < 0.05 and errs["PIM@8"] < 1e-4 and errs["SSM@15"] < 1e-4


def test_half_the_paper_gains_fail_the_certificate_and_the_run_misbehaves() -> None:
    # Sufficient, not necessary: the paper's own gains converge uncertified. At half of them
    # the certificate fails by a wide margin in PIM, and the run misses the README's bound there
    # (e_p 0.20 rad over the last second, against 1e-4). The stop fails the certificate too; with
    # the hand-over it still meets its bound, with the literal law it misses it (|q̇| 2.9e-4).
    path = config_path("paper_two_link")
    for literal in (False, True):
        data = load_scenario(path).to_dict()
        for key in ("aim", "pim", "ssm"):
            data["controller"][key].update(l1=1.5, l2=2.5, l3=4.0, l4=2.0)
        if literal:
            data["controller"]["ssm"]["handover"] = "none"
            data["controller"]["phi"]["force_ramp"] = 0.0
        experiment = build(validate(data, path.parent))
        result = experiment.run()
        doc = run_certificate.certificate(experiment, result)
        pim, ssm = doc["modes"]["PIM"], doc["modes"]["SSM"]
        assert not pim["holds"] and pim["C_needed"] > 10 * pim["C_certified"]
        assert not ssm["holds"] and ssm["C_needed"] > 4 * ssm["C_certified"]
        errs = judged(result)
        assert errs["PIM@8"] > 0.1
        assert (errs["SSM@15"] > 1e-4) == literal
