"""Issue 25, items 7 and 12 (sweeps): arguments that used to end in a traceback give one line,
exit 2, before any folder is made; string values cannot become spreadsheet formulas."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import pytest
import yaml

from ftic.cli import main
from ftic.study.sweep import Table
from ftic.study.sweep_file import Point


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


def _sweep(tmp_path: Path, draw: dict) -> Path:
    data = {"base": "paper_two_link", "set": {"sim.duration": 0.01}}
    data["random"] = {"samples": 2, "seed": 0, "draw": draw}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_uniform_range_that_overflows_is_refused(tmp_path, capsys):
    file = _sweep(tmp_path, {"controller.R": {"uniform": [-1e308, 1e308]}})
    out = tmp_path / "out"
    assert main(["sweep", str(file), "--out", str(out), "--workers", "1"]) == 2
    line = _one_line(capsys)
    assert line == (
        f"error: {file}: random.draw.controller.R.uniform: hi − lo overflows to infinity, "
        "got [-1e+308, 1e+308]"
    )
    assert not out.exists()


@pytest.mark.parametrize("workers", ["99999999999999999999", "257", "0"])
def test_an_absurd_number_of_workers_is_a_usage_error(tmp_path, capsys, workers):
    file = _sweep(tmp_path, {"controller.R": {"uniform": [10.0, 20.0]}})
    with pytest.raises(SystemExit) as info:
        main(["sweep", str(file), "--out", str(tmp_path / "out"), "--workers", workers])
    assert info.value.code == 2
    assert "argument --workers: expected a whole number in [1, 256]" in _one_line(capsys)
    assert not (tmp_path / "out").exists()


def test_string_values_cannot_become_spreadsheet_formulas():
    values = {"robot.interaction_frame": '=HYPERLINK("http://x","y")', "name": "@cmd", "k": -1.5}
    point = Point(0, values, (), digest="ab" * 32)
    entry = {"status": "complete", "message": "", "wall_time": 1.0, "metrics": None}
    text = Table([point], {point.digest: entry}).csv_text(list(values))
    rows = list(csv.DictReader(io.StringIO(text)))
    assert rows[0]["robot.interaction_frame"] == "'" + values["robot.interaction_frame"]
    assert rows[0]["name"] == "'@cmd"
    assert rows[0]["k"] == "-1.5"  # a number is not quoted
