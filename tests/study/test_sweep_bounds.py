"""Issue 25, item 7 (sweeps): arguments that used to end in a traceback give one line, exit 2,
before any folder is made."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from ftic.cli import main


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
