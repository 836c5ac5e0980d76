"""Issue 25, items 3 and 4: ftic's own files beside its outputs (the lock, the sweep journal) are
never opened through a symbolic link, and no output path of a command destroys a file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ftic.cli import main
from ftic.files import FileError, FolderLock
from ftic.study.sweep import JOURNAL, SWEEP_MARKER, SweepFolder

SHORT = ["--set", "sim.duration=0.05", "--no-figures", "--no-replay"]
VICTIM = b"another user's file\n"


def refused(capsys: pytest.CaptureFixture[str], *args: str, code: int = 2) -> str:
    """Run ``main(args)`` in-process; it must exit ``code`` with one ``error:`` line only."""
    assert main(list(args)) == code
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    return lines[0]


@pytest.fixture
def victim(tmp_path: Path) -> Path:
    path = tmp_path / "victim.txt"
    path.write_bytes(VICTIM)
    return path


# --------------------------------------------------------------------------- 3. lock, journal


def test_a_symlinked_lock_file_is_refused_and_its_target_kept(tmp_path, victim, capsys):
    out = tmp_path / "out1"
    (tmp_path / ".out1.lock").symlink_to(victim)
    line = refused(capsys, "run", "--out", str(out), *SHORT)
    assert ".out1.lock" in line and "is a symbolic link: refused" in line
    assert victim.read_bytes() == VICTIM
    assert not out.exists()


def test_a_dangling_or_fifo_lock_file_is_refused(tmp_path):
    (tmp_path / ".a.lock").symlink_to(tmp_path / "nowhere")
    with pytest.raises(FileError, match="is a symbolic link: refused"), FolderLock(tmp_path / "a"):
        pass
    assert not (tmp_path / "nowhere").exists()  # O_CREAT did not create the link's target
    os.mkfifo(tmp_path / ".b.lock")
    with (
        pytest.raises(FileError, match="is not a regular file: refused"),
        FolderLock(tmp_path / "b"),
    ):
        pass


def _sweep_folder(tmp_path: Path) -> Path:
    out = tmp_path / "sweep"
    out.mkdir()
    (out / SWEEP_MARKER).write_text('{"kind": "sweep"}\n')
    return out


def test_the_journal_is_not_appended_through_a_symlink(tmp_path, victim):
    out = _sweep_folder(tmp_path)
    (out / JOURNAL).symlink_to(victim)
    with SweepFolder(out) as folder:
        with pytest.raises(FileError, match="is a symbolic link: refused"):
            folder.record({"digest": "x"})
        with pytest.raises(FileError, match="is a symbolic link: refused"):
            folder.journal()
    assert victim.read_bytes() == VICTIM


def test_the_journal_still_appends_and_reads_back(tmp_path):
    with SweepFolder(_sweep_folder(tmp_path)) as folder:
        folder.record({"digest": "a", "v": 1})
        folder.record({"digest": "b", "v": 2})
        assert folder.journal() == {"a": {"digest": "a", "v": 1}, "b": {"digest": "b", "v": 2}}


def test_a_fifo_journal_is_refused_when_read_before_any_point(tmp_path):
    out = _sweep_folder(tmp_path)
    os.mkfifo(out / JOURNAL)
    with SweepFolder(out) as folder, pytest.raises(FileError, match="is not a regular file"):
        folder.journal()  # at once: a FIFO never blocks
