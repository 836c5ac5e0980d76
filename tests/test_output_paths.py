"""Issue 25, items 3 and 4: ftic's own files beside its outputs (the lock, the sweep journal) are
never opened through a symbolic link, and no output path of a command destroys a file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ftic.cli import main
from ftic.files import FileError, FolderLock
from ftic.resources import shipped_configs
from ftic.sim.logfile import read_log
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
        a = {"digest": "a", "status": "ok", "message": "", "wall_time": 1.0}
        b = {"digest": "b", "status": "error", "message": "bad", "wall_time": None}
        folder.record(a)
        folder.record(b)
        assert folder.journal() == {"a": a, "b": b}


def test_a_fifo_journal_is_refused_when_read_before_any_point(tmp_path):
    out = _sweep_folder(tmp_path)
    os.mkfifo(out / JOURNAL)
    with SweepFolder(out) as folder, pytest.raises(FileError, match="is not a regular file"):
        folder.journal()  # at once: a FIFO never blocks


# --------------------------------------------------------------------------- 4. output paths


@pytest.mark.parametrize("name", ["log.npz", "scenario.yaml", "metrics.json", ".ftic-run"])
def test_export_never_replaces_the_runs_own_files(run_folder, capsys, name):
    before = (run_folder / name).read_bytes()
    line = refused(
        capsys, "export", str(run_folder), "--to", "csv", "--out", str(run_folder / name)
    )
    assert "is an input of this command" in line
    assert (run_folder / name).read_bytes() == before
    assert "q" in read_log(run_folder / "log.npz")  # the run's log still reads back


def test_export_refuses_a_link_a_fifo_and_a_path_under_a_file(run_folder, tmp_path, victim, capsys):
    link = tmp_path / "table.csv"
    link.symlink_to(victim)
    assert "is a symbolic link: refused" in refused(
        capsys, "export", str(run_folder), "--to", "csv", "--out", str(link)
    )
    assert victim.read_bytes() == VICTIM
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    assert "is not a regular file: refused" in refused(
        capsys, "export", str(run_folder), "--to", "csv", "--out", str(fifo)
    )
    line = refused(capsys, "export", str(run_folder), "--to", "csv", "--out", str(victim / "t.csv"))
    assert "is not a folder" in line
    out = tmp_path / "new" / "table.csv"  # and a plain new path still works
    assert main(["export", str(run_folder), "--to", "csv", "--out", str(out)]) == 0
    assert out.read_text().splitlines()[1].startswith("t,mode,law,")


def test_compare_refuses_a_folder_it_did_not_make_before_any_run(tmp_path, capsys):
    out = tmp_path / "cmp"
    out.mkdir()
    (out / "comparison.json").write_text("the user's\n")
    line = refused(capsys, *_compare_args(out))
    assert "is not empty and was not written by ftic compare" in line
    assert (out / "comparison.json").read_text() == "the user's\n"
    assert sorted(p.name for p in out.iterdir()) == ["comparison.json"]  # no run was made


def _compare_args(out: Path, *extra: str) -> list[str]:
    return ["compare", "paper_two_link", "--controllers", "ftic", "--out", str(out),
            "--set", "sim.duration=0.05", *extra]  # fmt: skip


def test_compare_refuses_links_and_writes_again_into_its_own_folder(tmp_path, victim, capsys):
    out = tmp_path / "cmp"
    assert main(_compare_args(out)) == 0
    first = (out / "comparison.json").read_bytes()
    assert (out / ".ftic-compare").is_file() and (out / "ftic" / "log.npz").is_file()
    assert main(_compare_args(out)) == 0  # its own folder: no --overwrite needed
    assert (out / "comparison.json").read_bytes() == first
    (out / "comparison.json").unlink()
    (out / "comparison.json").symlink_to(victim)
    capsys.readouterr()
    line = refused(capsys, *_compare_args(out))
    assert "comparison.json" in line and "is a symbolic link: refused" in line
    assert victim.read_bytes() == VICTIM
    link = tmp_path / "cmp_link"
    link.symlink_to(out)
    assert "is a symbolic link: refused" in refused(capsys, *_compare_args(link))


def test_tune_checks_its_output_before_any_round(tmp_path, victim, capsys):
    link = tmp_path / "tuned.yaml"
    link.symlink_to(victim)
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    config = shipped_configs()["paper_two_link"]
    cases = {
        str(link): "is a symbolic link: refused",
        str(fifo): "is not a regular file: refused",  # and does not hang
        str(victim / "tuned.yaml"): "is not a folder",
        str(config): "is an input of this command",
    }
    for out, message in cases.items():
        line = refused(capsys, "tune", str(config), "--rounds", "2", "-o", out)
        assert message in line, line
    assert victim.read_bytes() == VICTIM


# --------------------------------------------------------------------------- 12. --out, full disk


def test_a_symlinked_out_is_refused_and_the_run_it_points_to_kept(tmp_path, capsys):
    """The swap would replace the link with a folder and orphan the run at its target."""
    target = tmp_path / "target"
    assert main(["run", "paper_two_link", "--out", str(target), *SHORT]) == 0
    before = (target / "log.npz").read_bytes()
    link = tmp_path / "link"
    link.symlink_to(target)
    capsys.readouterr()
    line = refused(capsys, "run", "paper_two_link", "--out", str(link), *SHORT)
    assert line == (
        f"error: output folder {str(link)!r} is a symbolic link: a run replaces its folder whole, "
        "which would replace the link and leave the run it points to; give --out the folder "
        f"itself ({str(target)!r})"
    )
    assert link.is_symlink() and (target / "log.npz").read_bytes() == before
    for dangling in (tmp_path / "dangling",):
        dangling.symlink_to(tmp_path / "nowhere")
        refused(capsys, "run", "paper_two_link", "--out", str(dangling), *SHORT)
        assert dangling.is_symlink() and not (tmp_path / "nowhere").exists()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == [".target.lock"]


@pytest.mark.parametrize("out", [".", "./", "..", "sub/..", "/"])
def test_out_dot_is_refused_with_what_to_do(tmp_path, capsys, monkeypatch, out):
    """A run is staged beside its folder and swapped in: the current folder cannot be swapped
    (it was refused as "not empty" because of its own lock file)."""
    monkeypatch.chdir(tmp_path)
    line = refused(capsys, "run", "paper_two_link", "--out", out, *SHORT)
    assert line.startswith(f"error: output folder {str(Path(out))!r} names no folder of its own")
    assert line.endswith("give --out a folder name (e.g. --out run1)")
    assert list(tmp_path.iterdir()) == []  # no lock file, no staging folder


def test_a_full_disk_while_exporting_names_the_export(run_folder, tmp_path, capsys, monkeypatch):
    """It said only "No space left on device"; the temporary file is removed."""
    import errno

    from ftic.files import atomic_file

    def full(*args: object) -> bytes:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))  # as a full disk: no file name

    with pytest.raises(OSError) as info, atomic_file(tmp_path / "x.bin") as f:
        f.write(b"x")
        full()
    assert info.value.filename == str(tmp_path / "x.bin")  # not the temporary file, not none
    assert list(tmp_path.iterdir()) == []
    target = tmp_path / "exported.csv"
    monkeypatch.setattr("ftic.outputs.export._csv_bytes", full)
    line = refused(capsys, "export", str(run_folder), "--out", str(target))
    assert line == f"error: cannot write {str(target)!r}: No space left on device"
    assert list(tmp_path.iterdir()) == []


def test_a_failed_swap_still_names_the_staging_folder(tmp_path, capsys, monkeypatch):
    """The renaming of staged paths into --out leaves alone the message that says where the
    outputs are because they could not be moved."""
    import errno

    out = tmp_path / "run"
    assert main(["run", "paper_two_link", "--out", str(out), *SHORT]) == 0
    capsys.readouterr()

    def no_swap(*args: object) -> None:
        raise OSError(errno.EXDEV, os.strerror(errno.EXDEV))

    monkeypatch.setattr("ftic.outputs.run.exchange", no_swap)
    line = refused(capsys, "run", "paper_two_link", "--out", str(out), *SHORT)
    staging = tmp_path / ".run.partial"
    assert line == (
        f"error: cannot move the outputs into {str(out)!r}: {os.strerror(errno.EXDEV)}; "
        f"they are in {str(staging)!r}"
    )
    assert (staging / "log.npz").is_file() and (out / "log.npz").is_file()
