"""Issue 25, items 7 and 12 (sweeps): arguments that used to end in a traceback give one line,
exit 2, before any folder is made; string values cannot become spreadsheet formulas."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
import yaml

from ftic.cli import main
from ftic.cli.sweep import _Validating
from ftic.study.sweep import JOURNAL, SweepFolder, Table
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


@pytest.mark.parametrize("address", ["tls://127.0.0.1:8786", "ucx://127.0.0.1:8786", "ws://h:1"])
def test_a_scheduler_of_another_protocol_is_refused_first(tmp_path, capsys, address):
    # tls:// raised Dask's TypeError (no ssl_context), ucx:// an abstract-class TypeError. The
    # address is checked before the sweep file, so a bad file cannot hide it.
    out = tmp_path / "out"
    assert (
        main(["sweep", str(tmp_path / "missing.yaml"), "--out", str(out), "--scheduler", address])
        == 2
    )
    assert _one_line(capsys) == (
        "error: --scheduler: only tcp:// addresses are supported (tcp://host:8786), "
        f"got {address!r}"
    )
    assert not out.exists()


#: Lines of a journal that are not a point's record (6 of these raised, so that the sweep could
#: not resume until the journal was edited by hand).
_CORRUPT = [
    b"not json",
    b"\xff\xfe",
    b"[1, 2]",
    b'"a string"',
    b"null",
    b'{"digest": ["unhashable"], "status": "ok", "message": "", "wall_time": 1.0}',
    b'{"digest": "DIGEST"}',
    b'{"digest": "DIGEST", "status": "complete", "message": "", "wall_time": 1.0}',
    b'{"digest": "DIGEST", "status": "ok", "wall_time": 1.0}',
    b'{"digest": "DIGEST", "status": "ok", "message": 5, "wall_time": 1.0}',
    b'{"digest": "DIGEST", "status": "ok", "message": "", "wall_time": "fast"}',
    b'{"digest": "DIGEST", "status": "ok", "message": "", "wall_time": 1.0, "metrics": [1]}',
    b'{"digest": "DIGEST", "status": "ok", "message": "", "wall_time": 1.0, '
    b'"metrics": {"segments": [{"mode": "AIM", "e": [1, "x"]}]}}',
    b'{"digest": "DIGEST", "status": "ok", "message": "", "wall_time": 1.0, '
    b'"metrics": {"segments": 7}}',
    b"[" * 100_000,
]


def test_corrupt_journal_lines_are_skipped_and_their_points_run_again(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    good, bad = Point(0, {}, (), digest="a" * 64), Point(1, {}, (), digest="b" * 64)
    record = {"digest": good.digest, "status": "ok", "message": "", "wall_time": 1.0}
    lines = [json.dumps(record).encode()]
    lines += [line.replace(b"DIGEST", bad.digest.encode()) for line in _CORRUPT]
    (out / JOURNAL).write_bytes(b"\n".join(lines) + b"\n" + b'{"digest": "torn')
    with pytest.warns(UserWarning) as caught:
        entries = SweepFolder(out).journal()
    assert list(entries) == [good.digest]  # the bad point is not done: a resume runs it again
    (warning,) = caught
    assert str(warning.message) == (
        f"{str(out / JOURNAL)!r}: line 2 (and {len(_CORRUPT) - 1} more) is not a point's record; "
        "skipped (its point runs again)"
    )
    rows = list(csv.DictReader(io.StringIO(Table([good, bad], entries).csv_text([]))))
    assert [r["status"] for r in rows] == ["ok"]


# --------------------------------------------------------------------------- item 9: validation


def test_the_output_is_checked_before_the_points_are_validated(tmp_path, capsys):
    # Validation takes ~28 ms a point: a bad --out must not wait behind 100,000 of them (here,
    # a bad point stands for them: the old order reported it, not the output).
    data = {"base": "paper_two_link", "grid": {"sim.duration": [0.01, -1.0]}}
    file = tmp_path / "s.yaml"
    file.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    out.write_text("a file")
    assert main(["sweep", str(file), "--out", str(out)]) == 2
    assert _one_line(capsys) == f"error: output {str(out)!r} exists and is not a folder"
    assert out.read_text() == "a file"


def test_validation_shows_its_progress_and_the_time_left(capsys):
    now = [100.0]
    shown = _Validating("big", 100_000, clock=lambda: now[0])
    for done, t in [(1, 100.5), (50, 101.9), (72, 102.0), (100, 104.0), (250, 107.0)]:
        now[0] = t
        shown(done)
    shown.end()
    # nothing in the first 2 s, then a line every 5 s (stderr is not a terminal here)
    assert capsys.readouterr().err.splitlines() == [
        "big: validating the points: 72 of 100,000 (28 ms each; about 46 min left)",
        "big: validating the points: 250 of 100,000 (28 ms each; about 47 min left)",
    ]
