"""``ftic compare --scales``: the Pareto comparison on the sweep runner, and its rows reproduced by
``ftic run`` with the overrides they record."""

from __future__ import annotations

import csv
import json
import shlex
from pathlib import Path

import pytest

from ftic.cli import main
from ftic.errors import ConfigError
from ftic.study.pareto import SCALED, non_dominated, parse_scales, sweep_spec


def test_scales_parse_and_refuse_nonsense() -> None:
    assert parse_scales("0.5, 1,2,2") == [0.5, 1.0, 2.0]
    for bad in ("", "a", "0,1", "-1"):
        with pytest.raises(ConfigError):
            parse_scales(bad)
    assert set(SCALED) >= {"ftic", "adaptive", "ctc", "pd_gravity", "smc", "sta"}


def test_a_scale_multiplies_the_family_gains_only(paper_path: Path) -> None:
    spec = sweep_spec(paper_path, ["ftic", "adaptive"], [1.0, 3.0], ["sim.duration=1"])
    z = spec["zip"]
    assert z["controller.type"] == ["ftic", "ftic", "adaptive", "adaptive"]
    assert z["controller.aim.l2"] == [5.0, 15.0, 5.0, 5.0]  # the paper's l2, scaled for ftic
    assert z["controller.baseline.kd"] == [20.0, 20.0, 20.0, 60.0]  # the default k_d, for adaptive
    assert spec["set"] == {"sim.duration": 1}


def test_non_dominated_points() -> None:
    rows = [
        {"status": "ok", "e": 1.0, "c": 1.0},
        {"status": "ok", "e": 0.5, "c": 2.0},
        {"status": "ok", "e": 0.9, "c": 3.0},  # beaten by the second
        {"status": "diverged", "e": 0.1, "c": 0.1},
    ]
    assert [r["c"] for r in non_dominated(rows, "e", "c")] == [1.0, 2.0]


def test_pareto_csv_rows_are_reproduced_by_ftic_run(
    tmp_path: Path, paper_path: Path, capsys
) -> None:
    out = tmp_path / "par"
    args = ["compare", str(paper_path), "--controllers", "ftic,adaptive", "--scales", "1,2"]
    args += ["--out", str(out), "--workers", "1", "--set", "sim.duration=9"]
    assert main(args) == 0
    assert "non-dominated" in capsys.readouterr().out
    with (out / "pareto.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [(r["controller"], float(r["scale"])) for r in rows] == [
        ("ftic", 1.0),
        ("ftic", 2.0),
        ("adaptive", 1.0),
        ("adaptive", 2.0),
    ]
    assert [r["phi"] for r in rows] == ["on"] * 4  # like with like: every law with ϕ
    for r in rows:
        assert r["status"] == "ok"
        assert float(r["AIM.torque_variation"]) > 0 and float(r["AIM.e_a.rms"]) > 0
        assert float(r["PIM.e_p.rms"]) > 0
    assert (out / "pareto.png").stat().st_size > 0 and (out / "pareto.txt").is_file()
    row = rows[3]  # adaptive ×2: its recorded overrides, through ftic run
    run = tmp_path / "run"
    cmd = ["run", str(paper_path), *shlex.split(row["overrides"]), "--out", str(run)]
    assert main([*cmd, "--no-figures", "--no-replay"]) == 0
    aim = json.loads((run / "metrics.json").read_text())["segments"][0]
    assert aim["errors"]["e_a"]["rms"] == float(row["aim.errors.e_a.rms"])
    assert aim["actuator"]["torque_variation"] == float(row["aim.actuator.torque_variation"])
