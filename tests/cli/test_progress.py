"""``ftic compare`` and ``ftic tune`` show their progress on stderr in a terminal, as ``ftic run``
does (a line rewritten in place), and print nothing of it otherwise (issue 24, item 8)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from ftic.cli import main
from ftic.cli.common import StatusLine

SHORT = ["--set", "sim.duration=9", "--set", "sim.dt=0.002"]


def terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    """stderr a terminal (capsys's stream, told so: in the test, where capsys's stream is)."""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)


def test_the_status_line_is_rewritten_in_place_and_silent_off_a_terminal(capsys, monkeypatch):
    quiet = StatusLine("comparing x")  # capsys: not a terminal
    quiet("ftic (1/2)", 0.5)
    quiet.done()
    assert capsys.readouterr().err == ""
    terminal(monkeypatch)
    line = StatusLine("comparing x")
    line("pd_gravity (1/2)", 0.25)
    line("ftic (2/2)", 1.0)  # shorter: spaces over the end of the line before
    line.done()
    err = capsys.readouterr().err
    first, second = "comparing x: pd_gravity (1/2)  25%", "comparing x: ftic (2/2) 100%"
    assert err == f"\r{first}\r{second:<{len(first)}}\n"


def test_compare_shows_each_run_as_it_goes(capsys, monkeypatch, tmp_path: Path) -> None:
    terminal(monkeypatch)
    out = tmp_path / "cmp"
    argv = ["compare", "paper_two_link", "--controllers", "ftic,pd_gravity", "--out", str(out)]
    assert main([*argv, *SHORT]) == 0
    err = capsys.readouterr().err
    for shown in (
        "\rcomparing paper_two_link: ftic (1/2)   0%",
        "\rcomparing paper_two_link: ftic (1/2) 100%",
        "\rcomparing paper_two_link: pd_gravity (2/2)  50%",
        "\rcomparing paper_two_link: pd_gravity (2/2) 100%",
        "\rcomparing paper_two_link: comparison.png",
    ):
        assert shown in err, (shown, err)
    assert err.count("\n") == 1 and err.endswith("\n")  # one line, ended once
    assert (out / "comparison.png").is_file()


def test_compare_off_a_terminal_says_nothing_on_stderr(capsys, tmp_path: Path) -> None:
    argv = ["compare", "paper_two_link", "--controllers", "ftic", "--out", str(tmp_path / "c")]
    assert main([*argv, *SHORT]) == 0
    assert capsys.readouterr().err == ""


def test_tune_shows_each_round(capsys, monkeypatch, tmp_path: Path) -> None:
    terminal(monkeypatch)
    out = tmp_path / "tuned.yaml"
    assert main(["tune", "paper_two_link", "--rounds", "2", "-o", str(out)]) in (0, 1)
    err = capsys.readouterr().err
    for shown in (
        "\rtuning paper_two_link: round 1/2: running   0%",
        "\rtuning paper_two_link: round 1/2: running 100%",
        "\rtuning paper_two_link: round 1/2: the certificate",
        "\rtuning paper_two_link: round 1/2: the smallest certified gains",
        "\rtuning paper_two_link: round 2/2: running 100%",
    ):
        assert shown in err, (shown, err)
    verdict = err.split("\n")[1]  # the progress line ended before the verdict
    assert verdict.startswith("ftic tune: ") and "\r" not in verdict
    assert out.is_file()
