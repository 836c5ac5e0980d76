"""Issue 25, item 11: an error line stays short whatever the input quotes (a huge CSV cell, a
2 MB header), keeping its start and end and saying how much was cut."""

from __future__ import annotations

from pathlib import Path

import yaml

from ftic.cli import main
from ftic.cli.common import MAX_LINE, one_line


def _run_with_recording(tmp_path: Path, paper_data: dict, csv: str) -> None:
    (tmp_path / "f.csv").write_text(csv)
    paper_data["timeline"][0]["force"] = {"file": {"path": "f.csv", "columns": ["fx", "fy", "fz"]}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(paper_data))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o")]) == 2


def test_a_huge_cell_gives_a_short_line(tmp_path: Path, paper_data, capsys) -> None:
    cell = "7" * 5_000_000  # a number too large for a float
    _run_with_recording(tmp_path, paper_data, f"t,fx,fy,fz\n0,0,0,0\n1,0,{cell},0\n")
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: timeline.0.force.file: recording ")
    assert len(lines[0]) < MAX_LINE + 100
    assert "line 3, column fy" in lines[0] and "characters cut]" in lines[0]
    assert lines[0].endswith("7" * 100 + " is not finite")  # the end is kept


def test_a_huge_header_gives_a_short_line(tmp_path: Path, paper_data, capsys) -> None:
    header = ",".join(f"c{i}" for i in range(300_000))
    _run_with_recording(tmp_path, paper_data, f"t,{header}\n0,{'0,' * 299_999}0\n")
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and len(lines[0]) < MAX_LINE + 100
    assert "characters cut]" in lines[0]


def test_one_line_counts_what_it_cuts() -> None:
    text = "a" * 700 + "b" * 10_000 + "c" * 300
    line = one_line(text)
    head, tail = MAX_LINE * 2 // 3, MAX_LINE // 4
    assert line.startswith("a" * head) and line.endswith("c" * tail)
    assert f"[{len(text) - head - tail:,} characters cut]" in line
    assert one_line("short\nline") == "short\\nline"
