"""Hostile input: every case is one ``error:`` line and exit 2 (or 130/143), and loses nothing.

The groups follow the hardening issue: YAML bombs (1), interrupted and failed reruns (4),
tracebacks turned into errors (6), warnings before the error line (7), loose types (8),
unbounded work (10) and concurrent runs (11). The replay page (2, 3, 5, 12) is tested in
``test_viz.py`` and impossible physics (9) in ``test_robot.py``.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from ftic.cli import MARKER, main
from ftic.files import FolderLock
from ftic.outputs import run as outputs
from ftic.sim.logfile import read_chunks, read_log

SHORT = ["--set", "sim.duration=0.05", "--no-figures", "--no-replay"]


def ftic(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ftic.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def refused(capsys: pytest.CaptureFixture[str], *args: str, code: int = 2) -> str:
    """Run ``main(args)`` in-process; it must exit ``code`` with one ``error:`` line only."""
    assert main(list(args)) == code
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    assert len(lines[0]) < 600, lines[0]
    return lines[0]


@pytest.fixture
def scenario(paper_data: dict, tmp_path: Path):
    """Write a variant of the paper scenario: ``scenario(**changes)`` or ``scenario(text=…)``."""

    def write(text: str | None = None, **changes: Any) -> str:
        path = tmp_path / "hostile.yaml"
        if text is None:
            data = {**paper_data, **changes}
            text = yaml.safe_dump(data, sort_keys=False)
        path.write_text(text, encoding="utf-8")
        return str(path)

    return write


def _previous_run(tmp_path: Path) -> tuple[Path, bytes]:
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), *SHORT]) == 0
    return out, (out / "log.npz").read_bytes()


# --------------------------------------------------------------------------- 1. YAML bombs


def test_alias_bomb_is_refused_at_once(scenario, tmp_path: Path) -> None:
    levels = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        levels.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    text = "description:\n" + "".join(f"  {line}\n" for line in levels) + "name: bomb\n"
    proc = ftic("run", scenario(text=text), "--out", str(tmp_path / "o"), timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        "error: hostile.yaml: line 2: YAML anchors and aliases (&name, *name) are not allowed "
        "in scenarios; write the values out"
    ]


def test_recursive_alias_is_refused(scenario, capsys) -> None:
    line = refused(capsys, "run", scenario(text="name: &a [*a]\n"))
    assert "anchors and aliases" in line


def test_alias_in_an_override_is_refused(capsys) -> None:
    line = refused(capsys, "run", "--set", "description=[&x a, *x]")
    assert "anchors and aliases" in line


def test_long_input_is_quoted_short(scenario, capsys) -> None:
    line = refused(capsys, "run", scenario(text="name: x\nseed: [" + "1, " * 5000 + "1]\n"))
    assert line.startswith("error: seed: Input should be a valid integer (got [1, 1, 1")
    assert "..." in line


# --------------------------------------------------------------------------- 4. reruns


def test_failed_write_keeps_the_previous_run(tmp_path: Path, capsys, monkeypatch) -> None:
    out, before = _previous_run(tmp_path)
    capsys.readouterr()

    def full_disk(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("ftic.outputs.run.save_metrics", full_disk)
    line = refused(capsys, "run", "--out", str(out), *SHORT)
    assert line == (  # the user's path, not the staging folder's (issue 25, item 12)
        f"error: cannot write {str(out / 'metrics.json')!r}: No space left on device (partial "
        f"outputs in {str(tmp_path / '.run.partial')!r}; the previous run in {str(out)!r} is kept)"
    )
    assert (out / "log.npz").read_bytes() == before
    assert json.loads((out / MARKER).read_text())["status"] == "complete"


def test_interrupt_while_writing_keeps_the_previous_run(tmp_path: Path, capsys, monkeypatch):
    out, before = _previous_run(tmp_path)
    capsys.readouterr()

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr("ftic.outputs.run.save_metrics", interrupted)
    line = refused(capsys, "run", "--out", str(out), *SHORT, code=130)
    assert line.startswith("error: interrupted by SIGINT while writing the outputs")
    assert (out / "log.npz").read_bytes() == before
    assert not (tmp_path / ".run.partial" / MARKER).exists()  # never marked complete


def test_divergence_over_a_complete_run_keeps_it(tmp_path: Path, capsys) -> None:
    out, before = _previous_run(tmp_path)
    capsys.readouterr()
    line = refused(
        capsys,
        "run",
        "--out",
        str(out),
        "--set",
        "controller.aim.l1=1e9",
        "--set",
        "limits.effort=ignore",
        *SHORT,
        code=1,
    )
    partial = tmp_path / ".run.partial"
    assert line == (
        "error: simulation diverged at t = 0.0020 s in mode AIM; partial log written to "
        f"{partial}/log.npz; the previous run in {out}/ is kept"
    )
    assert (out / "log.npz").read_bytes() == before
    assert read_log(partial / "log.npz")["t"].shape == (2,)
    assert json.loads((partial / MARKER).read_text())["status"] == "diverged"


def _start_long_run(out: Path) -> subprocess.Popen[str]:
    """A paper run of many seconds of CPU, started in a fresh interpreter."""
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "ftic.cli",
            "run",
            "--out",
            str(out),
            "--no-figures",
            "--no-replay",
            "--set",
            "sim.dt=0.0002",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(path: Path, proc: subprocess.Popen[str], timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run never started"
        time.sleep(0.05)
    time.sleep(0.5)  # into the simulation loop


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_keeps_the_previous_run_and_a_partial_log(
    tmp_path: Path, sig: signal.Signals, code: int
) -> None:
    out, before = _previous_run(tmp_path)
    proc = _start_long_run(out)
    partial = tmp_path / ".run.partial"
    _wait_for(partial / "log.chunks" / "000000.npz", proc)  # well into the simulation loop
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("error: interrupted at t = "), err
    assert lines[0].endswith(
        f"by {sig.name}; partial log in {partial}/log.npz; the previous run in {out}/ is kept"
    )
    assert (out / "log.npz").read_bytes() == before
    log = read_log(partial / "log.npz")
    assert 0 < len(log["t"]) < 100_000
    assert json.loads((partial / MARKER).read_text())["status"] == "interrupted"


def test_sigkill_keeps_the_previous_run(tmp_path: Path) -> None:
    out, before = _previous_run(tmp_path)
    proc = _start_long_run(out)
    _wait_for(tmp_path / ".run.partial", proc)
    chunks = tmp_path / ".run.partial" / "log.chunks"
    _wait_for(chunks / "000001.npz", proc)  # two seconds of simulated time are on disk
    proc.kill()
    proc.communicate(timeout=60)
    assert (out / "log.npz").read_bytes() == before
    assert json.loads((out / MARKER).read_text())["status"] == "complete"
    log = read_chunks(chunks)  # what the killed run leaves: its log up to the last chunk
    n = len(log["t"])
    assert n >= 10_000 and n % 5_000 == 0  # whole chunks of 1 s at dt = 0.2 ms
    assert np.allclose(np.diff(log["t"]), 0.0002)
    assert log["q"].shape == (n, 2) and np.isfinite(log["q"]).all()
    # and the next run takes over the stale partial folder
    assert main(["run", "--out", str(out), *SHORT]) == 0


# --------------------------------------------------------------------------- 6. tracebacks


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--set", "seed=" + "9" * 5000], "error: --set 'seed=99999"),
        (["--set", "initial.q.²=1"], "error: --set initial.q.²: 'initial.q.²' is not an index"),
        (["--set", "seed=-1"], "error: seed: Input should be greater than or equal to 0"),
        (["--set", "name=a\x00b"], "error: --set 'name=a\\x00b': value is not valid YAML"),
        (["--set", 'name="a\\0b"'], "error: name: Value error, name 'a\\x00b' must be a plain"),
        (["--set", "name=a\udcffb"], "error: --set 'name=a\\udcffb': the value cannot be read"),
        (["--set", 'name="a\\nb"'], "error: name: Value error, name 'a\\nb' must be a plain"),
        (["--set", "name=" + "x" * 300], "error: name: Value error, name 'xxxxxx"),
        (["--out", "x" * 300], "error: cannot create output folder 'xxxxxxx"),
    ],
    ids=[
        "5000-digits",
        "superscript-index",
        "negative-seed",
        "nul",
        "nul-escape",
        "surrogate",
        "newline",
        "long-name",
        "long-out",
    ],
)
def test_tracebacks_become_error_lines(
    capsys, tmp_path: Path, monkeypatch, args: list[str], expected: str
) -> None:
    monkeypatch.chdir(tmp_path)
    line = refused(capsys, "run", *args, *SHORT)
    assert line.startswith(expected), line


def test_deep_nesting_is_refused(scenario, capsys) -> None:
    line = refused(capsys, "run", scenario(text="name: " + "[" * 1000 + "]" * 1000 + "\n"))
    assert "nested deeper than 64 levels" in line or "maximum nesting depth" in line


def test_symlink_loop_and_long_path_as_config(tmp_path: Path, capsys) -> None:
    loop = tmp_path / "loop.yaml"
    loop.symlink_to(loop)
    assert refused(capsys, "run", str(loop)).startswith("error: cannot read scenario file")
    long = tmp_path / ("y" * 300 + ".yaml")
    assert "scenario file" in refused(capsys, "run", str(long))


def _view_folder(tmp_path: Path, log: bytes | dict[str, Any] | None) -> Path:
    folder = tmp_path / "view"
    assert main(["run", "--out", str(folder), *SHORT]) == 0
    if isinstance(log, dict):
        np.savez(folder / "log.npz", **log)
    elif log is not None:
        (folder / "log.npz").write_bytes(log)
    return folder


@pytest.mark.parametrize(
    ("log", "message"),
    [
        (b"", "BadZipFile"),
        (b"PK\x03\x04garbage", "BadZipFile"),
        ("truncated", "BadZipFile"),
        ("corrupt", "error"),
        ({"t": np.zeros((3, 2)), "q": np.zeros((3, 2))}, "t has shape (3, 2)"),
        ({"t": np.array(1.0), "q": np.zeros((1, 2))}, "t has shape ()"),
        ({"t": np.arange(3.0)[::-1].copy(), "q": np.zeros((3, 2))}, "t is not increasing"),
        ({"t": np.array([0.0, 1e9]), "q": np.zeros((2, 2))}, "t spans 1e+09 s"),
        ({"t": np.arange(3.0), "q": np.zeros((3, 5))}, "expected (3, 2)"),
        ({"t": np.arange(3.0), "q": np.zeros((3, 2), dtype=complex)}, "q has dtype complex128"),
        ({"t": np.arange(3.0), "q": np.zeros((3, 2)), "mode": np.zeros(3)}, "mode has dtype"),
        ({"t": np.arange(3.0), "q": np.array([[None] * 2] * 3)}, "Python objects"),
        ({"t": np.array([0.0, np.nan]), "q": np.zeros((2, 2))}, "t is not finite"),
    ],
    ids=[
        "empty",
        "garbage",
        "truncated",
        "corrupt",
        "2d-t",
        "0d-t",
        "decreasing",
        "1e9",
        "shape",
        "complex",
        "float-mode",
        "objects",
        "nan",
    ],
)
def test_view_refuses_bad_logs(tmp_path: Path, capsys, log: Any, message: str) -> None:
    folder = _view_folder(tmp_path, None if isinstance(log, str) else log)
    path = folder / "log.npz"
    if log == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    elif log == "corrupt":  # flip bytes inside the compressed data, keep the zip directory
        data = bytearray(path.read_bytes())
        for i in range(200, min(len(data) // 2, 2000)):
            data[i] ^= 0x5A
        path.write_bytes(bytes(data))
    capsys.readouterr()
    line = refused(capsys, "view", str(folder), "--zmq-url", "tcp://127.0.0.1:9")
    assert str(path) in line and message in line, line


# --------------------------------------------------------------------------- 7. warnings


@pytest.mark.parametrize(
    "force",
    [{"sin": {"period": 1e-308}}, {"exp": {"amplitude": 1.0, "rate": 1000.0}}],
    ids=["tiny-period", "overflowing-exp"],
)
def test_overflowing_signals_are_refused_before_running(scenario, paper_data, capsys, force):
    timeline = paper_data["timeline"]
    timeline[0]["force"] = {"stack": [force, 0.0, 0.0]}
    line = refused(capsys, "run", scenario(timeline=timeline), *SHORT[2:])
    assert line.startswith("error: timeline.0.force"), line


def test_huge_perturbation_gives_no_numpy_warning(capsys) -> None:
    refused(
        capsys,
        "run",
        "--set",
        "robot.nominal={perturbation: {mass_scale: 1e308}}",
        "--set",
        "robot.nominal.perturbation.inertia_scale=1e308",
        *SHORT,
    )


# --------------------------------------------------------------------------- 8. loose types


@pytest.mark.parametrize(
    ("override", "path"),
    [
        ("sim.dt=true", "sim.dt"),
        ("controller.aim.k='2'", "controller.aim.k"),
        ("initial.q=[true, false]", "initial.q"),
        ("robot.locked_joints={joint2: true}", "robot.locked_joints.joint2"),
        ("sim.substeps=1.0", "sim.substeps"),
        ("controller.R='15'", "controller.R"),
    ],
)
def test_booleans_and_strings_are_not_numbers(capsys, override: str, path: str) -> None:
    assert refused(capsys, "run", "--set", override, *SHORT).startswith(f"error: {path}")


# --------------------------------------------------------------------------- 10. work limits


@pytest.mark.parametrize(
    "overrides",
    [["sim.substeps=10000"], ["sim.dt=1e-5"]],
    ids=["substeps", "tiny-dt"],
)
def test_unbounded_work_is_refused_and_can_be_allowed(capsys, overrides: list[str]) -> None:
    args = [a for o in overrides for a in ("--set", o)]
    line = refused(capsys, "run", *args, "--no-figures")
    assert line.startswith("error: sim.max_work: this run would cost about ")
    assert "raise sim.max_work if you mean it" in line
    from ftic.resources import default_scenario
    from ftic.scenario.schema import load_scenario

    load_scenario(default_scenario(), [*overrides, "sim.max_work=1e12"])  # allowed on request


def test_huge_signal_and_timeline_are_refused_quickly(scenario, paper_data, capsys) -> None:
    timeline = paper_data["timeline"]
    timeline[0]["force"] = {"sum": [[0.0, 0.0, 1.0] for _ in range(10_000)]}
    line = refused(capsys, "run", scenario(timeline=timeline))
    assert line.startswith("error: timeline.0.force: a signal may have at most 1,000 terms")
    terms = "{sum: [" + ", ".join(["[0, 0, 1]"] * 100_000) + "]}"  # 1 MB: only through --set
    line = refused(capsys, "run", "--set", f"timeline.0.force={terms}")
    assert line.startswith("error: timeline.0.force: a signal may have at most 1,000 terms")
    many = [{"mode": "ssm", "start": i * 0.01, "end": (i + 1) * 0.01} for i in range(10_000)]
    line = refused(capsys, "run", scenario(timeline=many))
    assert line.startswith("error: timeline: 10,000 segments, more than the 1,000")


def test_huge_file_dev_zero_and_fifo_are_refused(tmp_path: Path, capsys) -> None:
    big = tmp_path / "big.yaml"
    with big.open("wb") as f:
        f.truncate(50_000_000)
    assert "more than the 1,000,000 allowed" in refused(capsys, "run", str(big))
    assert "is not a regular file" in refused(capsys, "run", "/dev/zero")
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    assert "is not a regular file" in refused(capsys, "run", str(fifo))  # and does not block


# --------------------------------------------------------------------------- 11. concurrency


def test_a_second_run_on_a_locked_folder_fails_at_once(tmp_path: Path, capsys) -> None:
    out, before = _previous_run(tmp_path)
    capsys.readouterr()
    with FolderLock(out):  # as a running ftic holds it
        line = refused(capsys, "run", "--out", str(out), *SHORT)
    assert line == (
        f"error: output folder {str(out)!r} is in use by another ftic run (pid {os.getpid()}); "
        "wait for it or choose another --out"
    )
    assert (out / "log.npz").read_bytes() == before


def test_the_lock_is_released_after_a_run(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), *SHORT]) == 0
    with outputs.RunFolder(out):  # would raise if the lock were still held
        pass


# --------------------------------------------------------------------------- 9. physics


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('<mass value="1.4"/>', '<mass value="-1.4"/>', "expected a finite mass"),
        ('<mass value="1.4"/>', '<mass value="nan"/>', "link2"),
        ('iyy="0.1" iyz="0" izz="0.1"', 'iyy="-0.1" iyz="0" izz="0.1"', "link2"),
    ],
    ids=["negative-mass", "nan-mass", "negative-inertia"],
)
def test_impossible_true_model_is_one_line_and_nothing_else(
    paper_data: dict, tmp_path: Path, capfd, old: str, new: str, message: str
) -> None:
    text = Path(paper_data["robot"]["urdf"]).read_text()
    assert old in text
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace(old, new, 1))
    paper_data["robot"]["urdf"] = str(bad)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(paper_data))
    assert main(["run", str(path), "--out", str(tmp_path / "o"), *SHORT]) == 2
    err = capfd.readouterr().err  # the file descriptor: urdfdom's C++ output would show here
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: robot: "), err
    assert message in lines[0], lines[0]
    assert not (tmp_path / "o").exists()


def test_a_full_disk_while_streaming_the_log_is_one_line(tmp_path: Path, capsys, monkeypatch):
    out, before = _previous_run(tmp_path)
    capsys.readouterr()

    def full_disk(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("ftic.sim.logfile.write_atomic", full_disk)  # the chunks of a running log
    line = refused(capsys, "run", "--out", str(out), "--set", "sim.duration=1.5", *SHORT[2:])
    chunk = out / "log.chunks" / "000000.npz"
    assert line == (
        f"error: cannot write {str(chunk)!r}: No space left on device (partial outputs in "
        f"{str(tmp_path / '.run.partial')!r}; the previous run in {str(out)!r} is kept)"
    )
    assert (out / "log.npz").read_bytes() == before
