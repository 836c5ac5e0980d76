"""``--robot`` on ``compare``, ``check-gains`` and ``tune``, as on ``ftic run``: the scenario runs
on the arm named (a 3-joint chain here, where generic_arm's own arm, Panda, has 7 joints)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

import ftic.cli.tune as tune_cli
from ftic.cli import main
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build
from urdf_chains import chain_urdf

CHAIN = ["j0", "j1", "j2"]


@pytest.fixture
def arm3(tmp_path: Path) -> Path:
    path = tmp_path / "arm3.urdf"
    path.write_text(chain_urdf(["revolute"] * 3, axes=["0 0 1", "0 1 0", "0 1 0"]))
    return path


def test_compare_runs_every_controller_on_the_robot(
    arm3: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    argv = ["compare", "generic_arm", "--controllers", "ftic,pd_gravity"]
    assert main([*argv, "--robot", str(arm3), "--set", "sim.duration=0.05"]) == 0
    out = tmp_path / "results" / "generic_arm_arm3_compare"  # the folder names the arm
    assert f"comparison of 2 controllers in results/{out.name}/" in capsys.readouterr().out
    assert (out / "comparison.json").is_file()
    for name in ("ftic", "pd_gravity"):
        robot = build(load_scenario(out / name / "scenario.yaml")).robot
        assert robot.joint_names == CHAIN, name


def test_check_gains_reports_on_the_robot(arm3: Path, capsys: pytest.CaptureFixture[str]) -> None:
    def report(*extra: str) -> dict[str, Any]:
        assert main(["check-gains", "generic_arm", "--json", *extra]) == 0
        return json.loads(capsys.readouterr().out)

    on_chain = report("--robot", str(arm3))
    pim = next(m for m in on_chain["modes"] if m["mode"] == "PIM")
    assert len(pim["phi"]["phi0"]) == 3  # ϕ(0) per joint of the chain
    # the same as the overrides --robot stands for, written out by hand
    by_hand = report(
        "--set",
        f"robot.urdf={arm3}",
        "--set",
        "robot.interaction_frame=null",
        "--set",
        "robot.locked_joints=null",
    )
    assert on_chain["modes"] == by_hand["modes"]


def test_tune_tunes_the_scenario_on_the_robot(
    arm3: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The search (stubbed: it runs the scenario several times) is handed the scenario on the
    chain, and what ``tune`` writes reruns on it."""
    seen: list[dict[str, Any]] = []

    def search(data: dict[str, Any], *rest: Any) -> dict[str, Any]:
        seen.append(data)
        return {"data": data, "rounds": [{"data": data, "judged": {}, "C_needed": {}}],
                "certified": True}  # fmt: skip

    monkeypatch.setattr(tune_cli, "search_certificate", search)
    monkeypatch.setattr(tune_cli, "_needs", lambda last: "stubbed")
    out = tmp_path / "tuned.yaml"
    assert main(["tune", "generic_arm", "--robot", str(arm3), "-o", str(out)]) == 0
    assert len(seen) == 1
    assert Path(seen[0]["robot"]["urdf"]).resolve() == arm3.resolve()
    assert build(load_scenario(out)).robot.joint_names == CHAIN
