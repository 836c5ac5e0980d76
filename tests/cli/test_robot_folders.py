"""``ftic run generic_arm --robot X`` without ``--out``: one folder per arm, named with it, and a
summary and figure titles that name the arm."""

from __future__ import annotations

from pathlib import Path

import pytest

from ftic import build, load_scenario, simulate
from ftic.cli import main
from ftic.outputs.plots import figure_data, figures
from ftic.resources import shipped_configs
from ftic.scenario.schema import robot_overrides

QUICK = ["--set", "sim.duration=0.05", "--no-figures", "--no-replay"]


def folders(results: Path) -> list[str]:
    """The run folders in ``results`` (not the hidden locks beside them)."""
    return [p.name for p in results.iterdir() if not p.name.startswith(".")]


def test_two_arms_land_in_two_folders(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for robot in ("ur5", "panda"):
        assert main(["run", "generic_arm", "--robot", robot, *QUICK]) == 0
        out = capsys.readouterr().out
        assert f"generic_arm on {robot}: 0.05 s simulated in" in out
        assert f"outputs in results/generic_arm_{robot}/" in out
    assert sorted(folders(tmp_path / "results")) == [
        "generic_arm_panda",
        "generic_arm_ur5",
    ]
    for robot in ("ur5", "panda"):
        assert (tmp_path / "results" / f"generic_arm_{robot}" / "log.npz").is_file()
    # without --robot: the scenario's own name, as before
    assert main(["run", "generic_arm", *QUICK]) == 0
    assert "generic_arm: 0.05 s simulated in" in capsys.readouterr().out
    assert (tmp_path / "results" / "generic_arm" / "log.npz").is_file()


@pytest.mark.filterwarnings("ignore::UserWarning")  # matplotlib's, on a tiny run's axes
def test_figure_titles_name_the_arm():
    x = build(
        load_scenario(
            shipped_configs()["generic_arm"], [*robot_overrides("ur5"), "sim.duration=0.1"]
        )
    )
    result = simulate(x.controller, x.plant, x.interaction, x.force, x.scenario.duration)
    titles = []
    for _, fig in figures(figure_data(result, x.robot.name)):
        texts = [fig.get_suptitle(), *(ax.get_title() for ax in fig.axes)]
        titles.append(" ".join(t for t in texts if t))
    assert titles and all(t.endswith(": ur5") for t in titles), titles
    plain = [fig.get_suptitle() or fig.axes[0].get_title() for _, fig in figures(result)]
    assert not any("ur5" in t for t in plain)


def test_a_robot_file_gives_a_folder_name(tmp_path, monkeypatch, capsys):
    urdf = Path(__file__).resolve().parents[2] / "robots" / "two_link.urdf"
    monkeypatch.chdir(tmp_path)
    assert main(["run", "generic_arm", "--robot", str(urdf), *QUICK]) == 0
    assert folders(tmp_path / "results") == ["generic_arm_two_link"]
