"""``ftic sweep --samples N --set KEY=VALUE``: a quick trial of a sweep (issue 24, item 8). The
trial's draws are the full sweep's first ones, so a full run in the same folder resumes it."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import yaml

from ftic.cli import main
from ftic.errors import ConfigError
from ftic.study.sweep_file import expand, load_sweep

DRAWN = ("robot.nominal.perturbation.random", "robot.nominal.perturbation.seed")


def test_samples_and_set_change_the_sweep_and_keep_its_first_draws() -> None:
    full = load_sweep("paper_robustness")
    trial = load_sweep("paper_robustness", samples=3, overrides=["sim.duration=9", "sim.dt=2e-3"])
    assert (full.size, trial.size) == (64, 3)
    assert trial.spec.set == {"robot.nominal.urdf": None, "sim.duration": 9, "sim.dt": 0.002}
    first = [{k: p.values[k] for k in DRAWN} for p in expand(full)[:3]]
    assert [{k: p.values[k] for k in DRAWN} for p in expand(trial)] == first
    assert all(p.overrides[-4:-2] == ("sim.duration=9", "sim.dt=0.002") for p in expand(trial))
    again = load_sweep("paper_robustness", overrides=["robot.nominal.urdf=two_link"])
    assert again.spec.set == {"robot.nominal.urdf": "two_link"}  # the file's set replaced


@pytest.mark.parametrize(
    ("samples", "overrides", "message"),
    [
        (
            None,
            ["robot.nominal.perturbation.seed=3"],
            r"^--set 'robot\.nominal\.perturbation\.seed=3': .*paper_robustness\.yaml sweeps "
            r"robot\.nominal\.perturbation\.seed in its random\.draw",
        ),
        (None, ["sim.duration=["], r"^--set 'sim\.duration=\[': value is not valid YAML"),
        (None, ["sim.duration"], r"^--set 'sim\.duration': expected key\.path=value"),
    ],
)
def test_a_set_that_cannot_apply_is_one_line(samples, overrides, message) -> None:
    with pytest.raises(ConfigError, match=message):
        load_sweep("paper_robustness", samples=samples, overrides=overrides)


def test_samples_need_random_draws(tmp_path: Path) -> None:
    file = tmp_path / "grid.yaml"
    file.write_text(yaml.safe_dump({"grid": {"controller.phi.k1": [2, 3]}}), encoding="utf-8")
    with pytest.raises(ConfigError, match=r"^--samples 4: .*grid\.yaml has no random draws"):
        load_sweep(file, samples=4)
    with pytest.raises(ConfigError, match=r"sweeps controller\.phi\.k1 in its grid"):
        load_sweep(file, overrides=["controller.phi.k1=4"])
    assert load_sweep(file, overrides=["controller.phi.k2=4"]).size == 2


def test_ftic_sweep_runs_a_quick_trial(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "trial"
    argv = ["sweep", "paper_robustness", "--samples", "2", "--set", "sim.duration=9"]
    assert main([*argv, "--workers", "1", "--out", str(out), "--no-figure"]) == 0
    assert "paper_robustness: 2 points validated" in capsys.readouterr().err
    with open(out / "results.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert {float(r["pim.end"]) for r in rows} == {9.0}  # the runs were 9 s long
    resolved = yaml.safe_load((out / "sweep.yaml").read_text(encoding="utf-8"))
    assert resolved["random"]["samples"] == 2 and resolved["set"]["sim.duration"] == 9
    with pytest.raises(SystemExit) as usage:
        main(["sweep", "paper_robustness", "--samples", "0"])
    assert usage.value.code == 2
