"""``ftic run``'s output worker (:mod:`ftic.outputs.worker`): the figures and nominal.urdf it
writes in a
second process are the files the run writes itself, and a worker that cannot do its job costs
nothing but time."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ftic.cli import main
from ftic.outputs import worker as worker_module

ARGS = ["run", "paper_two_link", "--no-replay", "--set", "timeline.2.end=16"]


def _files(folder: Path) -> dict[str, bytes]:
    """What the worker writes (the figures, nominal.urdf), by name; the other files by name
    only (log.npz's zip entries carry the time they were written)."""
    out = {}
    for f in sorted(folder.rglob("*")):
        if f.is_file():
            name = str(f.relative_to(folder))
            ours = name.startswith("figures/") or name == "nominal.urdf"
            out[name] = f.read_bytes() if ours else b""
    return out


@pytest.fixture(scope="module")
def alone(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    out = tmp_path_factory.mktemp("alone") / "run"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FTIC_WORKER", "0")
        assert main([*ARGS, "--out", str(out)]) == 0
    return _files(out)


def test_the_worker_writes_the_same_files(
    alone: dict[str, bytes], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("FTIC_WORKER", "1")
    started = []
    real = worker_module.OutputWorker.__init__

    def spy(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        started.append(kwargs)
        real(self, *args, **kwargs)

    prepared = []
    prepare = worker_module.OutputWorker.prepare

    def spy_prepare(self, names, duration):  # type: ignore[no-untyped-def]
        prepared.append((list(names), duration))
        prepare(self, names, duration)

    monkeypatch.setattr(worker_module.OutputWorker, "__init__", spy)
    monkeypatch.setattr(worker_module.OutputWorker, "prepare", spy_prepare)
    assert main([*ARGS, "--out", str(tmp_path / "run")]) == 0
    assert started == [{"figures": True}]
    # Before the run: the joints and span its figures show (the sheet it then draws on is
    # checked in test_outputs_cost); the files below are the same as without a worker.
    assert prepared == [(["joint1", "joint2"], 16.0)]
    got = _files(tmp_path / "run")
    assert sorted(got) == sorted(alone)
    assert any(name.startswith("figures/") for name in got)
    for name in alone:
        assert got[name] == alone[name], name


def test_a_worker_that_dies_leaves_the_work_to_the_run(
    alone: dict[str, bytes], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("FTIC_WORKER", "1")
    submit = worker_module.OutputWorker.submit

    def die_first(self, folder, result):  # type: ignore[no-untyped-def]
        self._process.kill()
        self._process.join()
        submit(self, folder, result)

    monkeypatch.setattr(worker_module.OutputWorker, "submit", die_first)
    assert main([*ARGS, "--out", str(tmp_path / "run")]) == 0
    got = _files(tmp_path / "run")
    assert sorted(got) == sorted(alone)
    for name in alone:
        assert got[name] == alone[name], name


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.exists() else []


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] not in ("Z", "X")
    except (FileNotFoundError, IndexError):
        return False


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_the_worker_does_not_outlive_its_run(tmp_path: Path, sig: signal.Signals) -> None:
    """Killed outright or interrupted, the run takes its worker with it (the worker ignores
    the signals and ends at its pipe's end)."""
    env = {**os.environ, "FTIC_WORKER": "1"}
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "ftic.cli", "run", "--out", str(out), "--no-replay"]
    proc = subprocess.Popen(
        [*cmd, "--set", "sim.dt=0.0002"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    chunk = tmp_path / ".run.partial" / "log.chunks" / "000000.npz"
    deadline = time.monotonic() + 120
    while not chunk.exists():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert workers, "the run started no worker"
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    deadline = time.monotonic() + 20
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(w) for w in workers)


def test_a_refused_scenario_is_one_line_with_the_worker_too(tmp_path: Path) -> None:
    env = {**os.environ, "FTIC_WORKER": "1"}
    bad = ["--set", "controller.admittance_input=force"]  # the paper's force has 3 components
    proc = subprocess.run(
        [sys.executable, "-m", "ftic.cli", "run", "--out", str(tmp_path / "o"), *bad],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: controller.admittance_input: "), lines


def test_the_worker_imports_yourdfpy_without_scipy_and_unblocks_it() -> None:
    # trimesh (under yourdfpy) imports scipy and networkx only if it can; the worker blocks
    # them for the import (two thirds of its time), then lets them be imported again. The file
    # it then writes is the run's own (test_the_worker_writes_the_same_files).
    code = (
        "import sys\n"
        "from ftic.outputs.worker import OPTIONAL, _import_yourdfpy\n"
        "_import_yourdfpy()\n"
        "assert 'yourdfpy' in sys.modules\n"
        "assert not any(name in sys.modules for name in OPTIONAL), 'blocked modules loaded'\n"
        "import scipy, networkx\n"
        "print('ok')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"
