"""Issue 25, items 7 and 9 (sweeps at scale): a sweep of many keys costs one point before its
first error, and its work is bounded; a scheduler address that is not a Dask scheduler gets one
line; a scheduler that cannot be reached stops the validation; a point whose folder is not kept
writes only what the table needs, with the same metrics."""

from __future__ import annotations

import json
import signal
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

import ftic.study.sweep_file as sweep_file
from fresh import ftic_process, until
from ftic.cli import main
from ftic.errors import ConfigError
from ftic.files import FileError
from ftic.scenario.schema import load_scenario
from ftic.study.cluster import probe_scheduler
from ftic.study.point import Task, run_point
from ftic.study.sweep_file import MAX_ASSIGNMENTS, digest, load_sweep


def _sweep(tmp_path: Path, samples: int, keys: int) -> Path:
    draw = {f"controller.aim.x{i:04d}": {"uniform": [0.0, 1.0]} for i in range(keys)}
    data = {"base": "paper_two_link", "random": {"samples": samples, "seed": 0, "draw": draw}}
    path = tmp_path / "many.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


def test_a_sweep_of_a_thousand_bad_keys_fails_at_its_first_point_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Every point draws 1,000 keys the scenario does not have: point 0's error, drawn alone
    (the old code drew all 1,000 points first, 170 KB each), in a line that names six keys."""
    drawn = []
    real = sweep_file._drawn
    monkeypatch.setattr(sweep_file, "_drawn", lambda r, i: drawn.append(i) or real(r, i))
    file = _sweep(tmp_path, samples=1000, keys=1000)
    assert main(["sweep", str(file), "--out", str(tmp_path / "out")]) == 2
    line = _one_line(capsys)
    assert drawn == [0]
    assert line.startswith(f"error: {file}: point 0 (controller.aim.x0000=")
    assert ", … and 994 more): controller.aim.x0000: unknown key 'x0000'" in line
    assert len(line) < 600
    assert not (tmp_path / "out").exists()


def test_the_points_times_keys_of_a_sweep_are_bounded(tmp_path: Path) -> None:
    keys = 1000
    samples = MAX_ASSIGNMENTS // keys + 1
    with pytest.raises(ConfigError) as info:
        load_sweep(_sweep(tmp_path, samples=samples, keys=keys))
    assert f"{samples:,} points of {keys:,} keys each are {samples * keys:,} assignments" in str(
        info.value
    )
    assert load_sweep(_sweep(tmp_path, samples=samples - 1, keys=keys)).size == samples - 1


# --------------------------------------------------------------------------- the scheduler


@pytest.fixture
def server() -> Iterator[tuple[str, list[bytes]]]:
    """A TCP server on 127.0.0.1 that sends what is put in ``greeting`` on each connection,
    then holds it open until the test ends: yields ``(address, greeting)``."""
    greeting: list[bytes] = []
    listener = socket.create_server(("127.0.0.1", 0))
    done = threading.Event()
    held: list[socket.socket] = []

    def serve() -> None:
        while not done.is_set():
            try:
                conn, _ = listener.accept()
            except OSError:
                return
            held.append(conn)
            if greeting:
                conn.sendall(greeting[0])

    threading.Thread(target=serve, daemon=True).start()
    yield f"tcp://127.0.0.1:{listener.getsockname()[1]}", greeting
    done.set()
    listener.close()
    for conn in held:
        conn.close()


def _tiny(tmp_path: Path) -> Path:
    data = {"base": "paper_two_link", "set": {"sim.duration": 0.01}}
    data["grid"] = {"controller.R": [10.0, 20.0]}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_an_ssh_server_at_the_scheduler_address_is_one_line(
    tmp_path: Path, server: tuple[str, list[bytes]], capsys: pytest.CaptureFixture[str]
) -> None:
    """Dask reads an SSH banner's first 8 bytes as a message length and allocates 2.8 EiB."""
    address, greeting = server
    greeting.append(b"SSH-2.0-OpenSSH_9.2p1 Debian-2\r\n")
    out = tmp_path / "out"
    assert main(["sweep", str(_tiny(tmp_path)), "--out", str(out), "--scheduler", address]) == 2
    line = _one_line(capsys)
    assert line == (
        f"error: the --scheduler address '{address}' is not a Dask scheduler: it sent 'SSH-2.0-' "
        "(an SSH server)"
    )
    assert not (out / "results.csv").exists()


def test_a_server_that_waits_for_a_request_is_named(server: tuple[str, list[bytes]]) -> None:
    """An HTTP server sends nothing until asked: Dask's handshake waited for ever."""
    address, _ = server
    with pytest.raises(FileError, match=r"sent nothing within 1 s: is it a Dask scheduler\?"):
        probe_scheduler(address, timeout=1.0)


def test_a_closed_port_is_named() -> None:
    with socket.create_server(("127.0.0.1", 0)) as s:
        port = s.getsockname()[1]
    with pytest.raises(FileError, match=f"cannot connect to the --scheduler address .*:{port}': "):
        probe_scheduler(f"tcp://127.0.0.1:{port}")


@pytest.mark.parametrize("address", ["tcp://127.0.0.1", "tcp://host:port", "127.0.0.1:99999"])
def test_a_scheduler_address_without_a_port_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], address: str
) -> None:
    assert main(["sweep", str(_tiny(tmp_path)), "--scheduler", address]) == 2
    assert "--scheduler: expected tcp://host:port" in _one_line(capsys)


def test_a_scheduler_that_cannot_be_reached_is_known_before_the_points_are_validated(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The address is probed before the 300 points are validated (about 10 s), where it used to
    be tried after all of them."""
    with socket.create_server(("127.0.0.1", 0)) as s:
        port = s.getsockname()[1]
    data = {"base": "paper_two_link", "set": {"sim.duration": 0.01}}
    data["random"] = {"samples": 300, "draw": {"controller.R": {"uniform": [10.0, 20.0]}}}
    file = tmp_path / "s.yaml"
    file.write_text(yaml.safe_dump(data))
    address = f"tcp://127.0.0.1:{port}"
    assert main(["sweep", str(file), "--out", str(tmp_path / "o"), "--scheduler", address]) == 2
    err = capsys.readouterr().err
    assert "points validated" not in err
    assert err.splitlines() == [
        f"error: cannot connect to the --scheduler address '{address}': Connection refused"
    ]


# --------------------------------------------------------------------------- a point's files


def test_a_point_not_kept_writes_no_log_and_gives_the_same_metrics() -> None:
    base, overrides = "paper_two_link", ("sim.duration=0.05", "controller.R=15.0")
    task = {k: Task(base, overrides, digest(load_scenario(base, list(overrides))), k) for k in
            ("none", "all")}  # fmt: skip
    none, kept = run_point(task["none"]), run_point(task["all"])
    assert none["status"] == kept["status"] == "ok"
    assert none["files"] is None
    assert {"log.npz", "nominal.urdf", "metrics.json", "scenario.yaml"} <= set(kept["files"])
    ours, theirs = json.loads(none["metrics"]), json.loads(kept["metrics"])
    assert ours.pop("provenance")["scenario_sha256"] == theirs.pop("provenance")["scenario_sha256"]
    assert ours == theirs


# --------------------------------------------------------------------------- start-up


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from ``/proc``)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def test_the_workers_start_while_the_points_are_validated(tmp_path: Path) -> None:
    """3,000 points take half a minute to validate; the cluster's worker processes are up
    meanwhile. A SIGTERM then says that it came during the validation (nothing ran), and leaves
    no worker behind."""
    data = {"base": "paper_two_link", "set": {"sim.duration": 0.01}}
    data["random"] = {"samples": 3000, "draw": {"controller.R": {"uniform": [10.0, 20.0]}}}
    file = tmp_path / "s.yaml"
    file.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    args = ["sweep", str(file), "--out", str(out), "--workers", "2"]
    with ftic_process(args) as proc:
        started = until(proc, lambda: len(_children(proc.pid)) >= 2)
        workers = _children(proc.pid)
        assert started, "no worker processes started during the validation"
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    assert "points validated" not in err  # the workers were up before the validation ended
    assert err.splitlines()[-1] == "error: interrupted by SIGTERM while validating the points"
    assert proc.returncode == 143
    assert not (out / "results.csv").exists()
    deadline = time.monotonic() + 20  # the resource tracker exits once its pipe is closed
    while time.monotonic() < deadline and any(Path(f"/proc/{pid}").exists() for pid in workers):
        time.sleep(0.05)
    assert not [pid for pid in workers if Path(f"/proc/{pid}").exists()]
