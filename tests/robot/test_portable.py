"""Portable results: a run folder's ``scenario.yaml`` names shipped robots and writes other
files relative to the folder, so the folder reruns after it is moved."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import yaml

from ftic.cli import main
from ftic.outputs.run import resolved
from ftic.resources import data_dir
from ftic.robot import resolve_urdf, shipped_robot
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build

SHORT = ["--set", "sim.duration=0.3", "--no-figures", "--no-replay"]


def test_shipped_robot_files_have_names() -> None:
    assert shipped_robot("two_link") == data_dir() / "robots" / "two_link.urdf"
    assert resolve_urdf("two_link_nominal")[0] == data_dir() / "robots" / "two_link_nominal.urdf"
    for not_a_name in ("two_link.urdf", "../two_link", "", "nope"):
        assert shipped_robot(not_a_name) is None


def test_resolved_names_shipped_robots_and_makes_files_relative(tmp_path: Path) -> None:
    d = resolved(build(load_scenario("paper_two_link")))
    assert d["robot"]["urdf"] == "two_link"
    assert d["robot"]["nominal"]["urdf"] == "two_link_nominal"
    arms = tmp_path / "arms"
    arms.mkdir()
    shutil.copy(data_dir() / "robots" / "two_link.urdf", arms / "mine.urdf")
    scenario = load_scenario("paper_two_link", [f"robot.urdf={arms / 'mine.urdf'}"])
    folder = tmp_path / "results" / "run"
    d = resolved(build(scenario), folder)
    assert d["robot"]["urdf"] == "../../arms/mine.urdf"
    folder.mkdir(parents=True)
    (folder / "scenario.yaml").write_text(yaml.safe_dump(d, sort_keys=False))
    again = load_scenario(folder / "scenario.yaml")
    assert Path(again.to_dict()["robot"]["urdf"]) == (arms / "mine.urdf").resolve()


def test_a_moved_run_folder_reruns(tmp_path: Path, capsys) -> None:
    first = tmp_path / "a" / "run"
    assert main(["run", "--out", str(first), *SHORT]) == 0
    text = (first / "scenario.yaml").read_text()
    assert str(data_dir()) not in text  # no absolute path into this installation
    moved = tmp_path / "elsewhere" / "deeper" / "run"
    moved.parent.mkdir(parents=True)
    shutil.move(first, moved)
    again = tmp_path / "again"
    assert main(["run", str(moved / "scenario.yaml"), "--out", str(again), *SHORT[2:]]) == 0
    capsys.readouterr()

    def numbers(folder: Path) -> tuple[dict, str]:
        doc = json.loads((folder / "metrics.json").read_text())
        return doc, doc.pop("provenance")["scenario_sha256"]  # its date and command differ

    assert numbers(again) == numbers(moved)  # the same numbers, from the same scenario
    assert (again / "scenario.yaml").read_text() == (moved / "scenario.yaml").read_text()


def test_a_run_folder_moved_without_its_robot_file_reruns(tmp_path: Path, capsys) -> None:
    """``--robot PATH``: ``scenario.yaml`` names the file relative to the folder and absolute
    (``urdf_absolute``); the folder moved alone to another depth reruns from the absolute path,
    to the same numbers. A folder moved with its robot file still takes the relative path."""
    arms = tmp_path / "venv" / "share" / "arms"
    arms.mkdir(parents=True)
    shutil.copy(data_dir() / "robots" / "two_link.urdf", arms / "mine.urdf")
    first = tmp_path / "results" / "run"
    argv = ["run", "generic_arm", "--robot", str(arms / "mine.urdf"), "--set", "sim.duration=0.3"]
    assert main([*argv, "--out", str(first), *SHORT[2:]]) == 0
    d = yaml.safe_load((first / "scenario.yaml").read_text())
    assert d["robot"]["urdf"] == "../../venv/share/arms/mine.urdf"
    assert d["robot"]["urdf_absolute"] == str((arms / "mine.urdf").resolve())
    moved = tmp_path / "elsewhere" / "much" / "deeper" / "run"
    moved.parent.mkdir(parents=True)
    shutil.move(first, moved)
    assert not (moved / d["robot"]["urdf"]).exists()  # the relative path now leads nowhere
    again = tmp_path / "again"
    assert main(["run", str(moved / "scenario.yaml"), "--out", str(again), *SHORT[2:]]) == 0
    capsys.readouterr()
    doc, other = (json.loads((f / "metrics.json").read_text()) for f in (moved, again))
    assert doc["segments"] == other["segments"]
    # a copy of the file where the relative path leads: it wins over the absolute one
    copy = tmp_path / "elsewhere" / "much" / "venv" / "share" / "arms"
    copy.mkdir(parents=True)
    (copy / "mine.urdf").write_text((arms / "mine.urdf").read_text())
    assert load_scenario(moved / "scenario.yaml").to_dict()["robot"]["urdf"] == str(
        (copy / "mine.urdf").resolve()
    )
