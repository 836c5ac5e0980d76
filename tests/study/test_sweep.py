"""``ftic sweep``: sweep files, point expansion, a real Dask cluster, resuming, determinism.

Kept cheap: points of 0.3 s of simulated time, a handful of them, and one local cluster for the
module (started by the ``local`` fixture, which the cluster tests compare against).
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from fresh import fresh, ftic_process, stop, until
from ftic.cli import main
from ftic.errors import ConfigError
from ftic.scenario.schema import apply_override
from ftic.study.sweep import (
    JOURNAL,
    SweepFolder,
    Task,
    expand,
    flatten,
    load_sweep,
    points,
    run_point,
    run_sweep,
    value_text,
    write_parquet,
)

#: Every point: 0.3 s of the paper's scenario, effort limits off (so that l1 = 1e9 diverges).
FIXED = {"sim.duration": 0.3, "limits.effort": "ignore"}
#: 2 grid values × 2 random draws; the l1 = 1e9 points diverge within 2 ticks.
SWEEP = {
    "base": "paper_two_link",
    "set": FIXED,
    "grid": {"controller.aim.l1": [3.0, 1.0e9]},
    "random": {
        "samples": 2,
        "seed": 7,
        "draw": {"controller.phi.k1": {"uniform": [2.0, 8.0]}},
    },
}


def write(path: Path, data: Any) -> Path:
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def read_table(path: Path, drop: tuple[str, ...] = ("wall_time",)) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return [{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(f)]


def journal(out: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (out / JOURNAL).read_text().splitlines()]


@pytest.fixture(scope="module")
def local(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The 4-point sweep run on a local cluster of 2 workers, every folder kept: (file, out)."""
    root = tmp_path_factory.mktemp("local")
    file = write(root / "small.yaml", SWEEP)
    out = root / "out"
    assert main(["sweep", str(file), "--out", str(out), "--workers", "2", "--keep", "all"]) == 0
    return file, out


# --------------------------------------------------------------------------- the file and points


def test_points_are_robot_grid_zip_then_random_draws(tmp_path: Path) -> None:
    file = write(
        tmp_path / "s.yaml",
        {
            "base": "paper_two_link",
            "set": {"sim.duration": 0.3},
            "grid": {"controller.phi.k1": [2, 5], "controller.convention": ["paper", "compliant"]},
            "zip": {"timeline.0.end": [7.0, 9.0], "timeline.1.start": [7.0, 9.0]},
            "random": {"samples": 3, "seed": 1, "draw": {"controller.R": {"integers": [12, 20]}}},
        },
    )
    pts = expand(load_sweep(file))
    assert len(pts) == 2 * 2 * 2 * 3
    assert [p.index for p in pts] == list(range(24))
    first, last = pts[0], pts[-1]
    assert first.values["controller.phi.k1"] == 2 and last.values["controller.phi.k1"] == 5
    assert last.values["controller.convention"] == "compliant"
    # zip axes move together; the random draws move fastest and repeat in every grid cell
    assert all(p.values["timeline.0.end"] == p.values["timeline.1.start"] for p in pts)
    draws = [p.values["controller.R"] for p in pts]
    assert draws[:3] == draws[3:6] == draws[-3:]
    assert all(isinstance(r, int) and 12 <= r <= 20 for r in draws)
    assert first.overrides == (
        "sim.duration=0.3",
        "controller.phi.k1=2",
        'controller.convention="paper"',
        "timeline.0.end=7.0",
        "timeline.1.start=7.0",
        f"controller.R={draws[0]}",
    )


def test_draws_do_not_depend_on_the_number_of_samples(tmp_path: Path) -> None:
    def draws(samples: int) -> list[float]:
        data = {**SWEEP, "random": {**SWEEP["random"], "samples": samples}}
        data.pop("grid")
        pts = expand(load_sweep(write(tmp_path / f"s{samples}.yaml", data)))
        return [p.values["controller.phi.k1"] for p in pts]

    few, more = draws(3), draws(10)
    assert more[:3] == few  # a sweep grown to more samples keeps (and resumes) the first ones
    assert len(set(more)) == 10 and all(2.0 <= k < 8.0 for k in more)


@pytest.mark.parametrize(
    "value", [0.1, 1e-05, 1e300, math.inf, -math.inf, 3, True, None, "tool", [1, 2.5], {"a": 1}]
)
def test_values_are_written_as_overrides_that_read_back_exactly(value: Any) -> None:
    text = value_text(value)
    assert "\n" not in text
    data: dict[str, Any] = {}
    apply_override(data, f"a.b={text}")  # as ftic run --set reads it
    back = data["a"]["b"]
    assert back == value and type(back) is type(value)


def test_metrics_flatten_to_segment_columns() -> None:
    doc = {
        "segments": [
            {"mode": "AIM", "error": "e_im", "final_error": 1.0, "position_excursion": [0, 2.0]},
            {
                "mode": "SSM",
                "error": "v",
                "final_error": 2.0,
                "convergence_time": None,
                "stop": {"surge_ratio": 1.5, "joint_distance": [0.1, 0.3]},
            },
            {"mode": "AIM", "error": "e_im", "final_error": 3.0},
        ]
    }
    assert flatten(doc) == {
        "aim.final_error": 1.0,
        "aim.position_excursion": 2.0,  # per joint: the largest
        "ssm.final_error": 2.0,
        "ssm.convergence_time": None,
        "ssm.stop.surge_ratio": 1.5,  # a stop's figures, one column each
        "ssm.stop.joint_distance": 0.3,  # the largest travel of a joint
        "aim_2.final_error": 3.0,
    }


def test_the_shipped_robustness_sweep_is_64_draws_of_the_perturbation() -> None:
    sweep = load_sweep("paper_robustness")
    pts = points(sweep)  # every point loads and builds
    assert len(pts) == 64
    sizes = [p.values["robot.nominal.perturbation.random"] for p in pts]
    assert all(0.0 <= r < 0.4 for r in sizes) and max(sizes) > 0.3 and min(sizes) < 0.1
    assert len({p.values["robot.nominal.perturbation.seed"] for p in pts}) == 64
    assert "robot.nominal.urdf=null" in pts[0].overrides
    assert len({p.digest for p in pts}) == 64


# --------------------------------------------------------------------------- bad files


def _error(tmp_path: Path, capsys: pytest.CaptureFixture[str], data: Any) -> tuple[str, Path]:
    file = write(tmp_path / "bad.yaml", data)
    out = tmp_path / "out"
    assert main(["sweep", str(file), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {file}: "), lines
    assert not out.exists()  # nothing ran, no folder
    return lines[0].removeprefix(f"error: {file}: "), file


#: A sweep of one point, to break.
BASE = {"base": "paper_two_link", "set": FIXED}


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"grd": {}}, "grd: unknown key 'grd'; valid keys here: description, base, robot, set,"),
        ({"grid": {"controller.phi.k3": [1.0]}}, "point 0 (controller.phi.k3=1.0): "),
        ({"grid": {"controller.aim.l1": []}}, "grid.controller.aim.l1: expected a non-empty list"),
        ({"grid": {"sim.duration": [1.0]}}, "grid.sim.duration: sim.duration is given in both"),
        ({"grid": {"controller..k1": [1.0]}}, "grid.controller..k1: 'controller..k1' is not a"),
        ({"zip": {"timeline.0.end": [7, 9], "timeline.1.start": [7]}}, "zip: zip axes move"),
        (
            {"random": {"samples": 2, "draw": {"controller.R": {"uniform": [20, 10]}}}},
            "random.draw.controller.R.uniform: expected finite lo < hi, got [20, 10]",
        ),
        (
            {"random": {"samples": 2, "draw": {"controller.R": {"normal": [0, 1]}}}},
            "random.draw.controller.R: a draw is one of {uniform: [lo, hi]}",
        ),
        ({"random": {"samples": 0, "draw": {"controller.R": {"choice": [1]}}}}, "random.samples:"),
        ({"robot": ["no_such_arm"]}, "point 0 (robot=\"no_such_arm\"): robot: robot 'no_such_arm'"),
        (
            {"grid": {"controller.phi.k1": [5, 5.0]}},
            "points 0 (controller.phi.k1=5) and 1 (controller.phi.k1=5.0) are the same scenario",
        ),
        ({"base": "no_such_scenario"}, "base: scenario 'no_such_scenario' not found"),
        ({"base": "nowhere/s.yaml"}, "base: scenario file "),
    ],
)
def test_bad_sweep_files_name_the_point_and_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: dict[str, Any], expected: str
) -> None:
    message, _ = _error(tmp_path, capsys, BASE | change)
    assert message.startswith(expected), message


def test_a_bad_point_names_the_scenario_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = {**SWEEP, "grid": {"controller.phi.k2": [5.0, -1.0]}}
    message, _ = _error(tmp_path, capsys, data)
    assert message.startswith("point 2 (controller.phi.k2=-1.0, controller.phi.k1=")
    assert message.endswith("controller.phi.k2: Input should be greater than 0 (got -1.0)")


def test_sweep_files_refuse_yaml_aliases(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = "base: paper_two_link\nset: &a {sim.duration: 0.3}\ngrid: {controller.phi.k1: *a}\n"
    message, _ = _error(tmp_path, capsys, text)
    assert "YAML anchors and aliases" in message


def test_workers_and_scheduler_exclude_each_other(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["sweep", "paper_robustness", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]
    assert main(args) == 2
    assert capsys.readouterr().err.startswith("error: --workers sets the size of the local")


def test_sweep_help_loads_no_heavy_module() -> None:
    code = (
        "import contextlib, io\n"
        "from ftic.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        main(['sweep', '--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "out = sorted(set(loaded()) & {'dask', 'distributed', 'numpy', 'yaml', 'pydantic'})\n"
    )
    assert fresh(code) == []


# --------------------------------------------------------------------------- a local sweep


def test_a_sweep_writes_one_row_per_point_and_goes_on_past_divergence(
    local: tuple[Path, Path],
) -> None:
    _, out = local
    rows = read_table(out / "results.csv", drop=())
    assert [r["index"] for r in rows] == ["0", "1", "2", "3"]
    assert [r["status"] for r in rows] == ["ok", "ok", "diverged", "diverged"]
    assert rows[2]["message"] == "simulation diverged at t = 0.0020 s in mode AIM"
    assert list(rows[0])[:7] == [
        "index",
        "folder",
        "controller.aim.l1",
        "controller.phi.k1",
        "status",
        "message",
        "wall_time",
    ]
    assert float(rows[0]["aim.final_error"]) > 0 and float(rows[0]["wall_time"]) > 0
    assert rows[0]["controller.phi.k1"] == rows[2]["controller.phi.k1"]  # the same draw
    for row in rows:
        assert (out / "points" / row["folder"] / "metrics.json").is_file()
    assert (out / "sweep.png").read_bytes().startswith(b"\x89PNG")
    resolved = yaml.safe_load((out / "sweep.yaml").read_text())
    assert resolved["grid"] == SWEEP["grid"] and resolved["random"]["samples"] == 2
    again = points(load_sweep(out / "sweep.yaml"))  # the resolved sweep gives the same points
    assert [p.folder for p in again] == [r["folder"] for r in rows]
    try:
        import pyarrow.parquet as pq
    except ImportError:
        assert not (out / "results.parquet").exists()
    else:
        assert pq.read_table(out / "results.parquet").num_rows == 4


def test_parquet_is_written_only_with_pyarrow(tmp_path: Path) -> None:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        assert write_parquet(tmp_path / "r.parquet", [{"a": 1.0}], ["a"]) is False
        assert not (tmp_path / "r.parquet").exists()
    else:
        assert write_parquet(tmp_path / "r.parquet", [{"a": 1.0}, {"a": "x"}], ["a"]) is True


def test_a_point_gives_the_metrics_of_ftic_run(local: tuple[Path, Path], tmp_path: Path) -> None:
    """Bit for bit: the --set overrides a user would type from the table give the same file."""
    _, out = local
    rows = read_table(out / "results.csv")
    fixed = [f"{k}={v}" for k, v in FIXED.items()]
    for row, code in ((rows[1], 0), (rows[3], 1)):  # one that runs to the end, one that diverges
        swept = [f"{k}={row[k]}" for k in ("controller.aim.l1", "controller.phi.k1")]
        sets = [arg for o in fixed + swept for arg in ("--set", o)]
        run_out = tmp_path / row["folder"]
        assert main(["run", "--out", str(run_out), "--no-figures", "--no-replay", *sets]) == code
        point = out / "points" / row["folder"] / "metrics.json"
        ours, theirs = (json.loads(p.read_text()) for p in (point, run_out / "metrics.json"))
        # the same numbers, bit for bit; the provenance differs by its date and command only
        assert (
            ours.pop("provenance")["scenario_sha256"] == theirs.pop("provenance")["scenario_sha256"]
        )
        assert ours == theirs


def test_a_finished_sweep_reruns_nothing(
    local: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    file, out = local
    before = (out / JOURNAL).read_bytes()
    assert main(["sweep", str(file), "--out", str(out), "--keep", "all"]) == 0
    assert "4 points (4 done before)" in capsys.readouterr().out
    assert (out / JOURNAL).read_bytes() == before


def test_a_folder_that_is_not_a_sweeps_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = write(tmp_path / "s.yaml", SWEEP)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    assert main(["sweep", str(file), "--out", str(tmp_path / "mine")]) == 2
    assert "is not empty and is not a sweep's" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["notes.txt"]


# --------------------------------------------------------------------------- a real cluster


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[str]:
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1; yields the address."""
    dask = str(Path(sys.executable).with_name("dask"))
    address = f"tcp://127.0.0.1:{_free_port()}"
    port = address.rsplit(":", 1)[1]
    common = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    procs = [
        subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard"],
            start_new_session=True,
            **common,  # type: ignore[call-overload]
        )
    ]
    worker = [dask, "worker", address, "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"]
    try:
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [*worker, "--local-directory", str(tmp_path)],
                    start_new_session=True,
                    **common,  # type: ignore[call-overload]
                )
            )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for proc in reversed(procs):
            stop(proc)


def test_a_running_cluster_gives_the_local_table(
    local: tuple[Path, Path], dask_cluster: str, tmp_path: Path
) -> None:
    file, out = local
    remote = tmp_path / "remote"
    assert main(["sweep", str(file), "--out", str(remote), "--scheduler", dask_cluster]) == 0
    assert read_table(remote / "results.csv") == read_table(out / "results.csv")
    ran_on = {e["worker"] for e in journal(remote)}
    assert len(ran_on) == 2 and f"{socket.gethostname()}:{os.getpid()}" not in ran_on


# --------------------------------------------------------------------------- resuming


def test_a_killed_sweep_resumes_without_running_a_point_twice(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = {
        "base": "paper_two_link",
        "set": {"sim.duration": 1.5},
        "grid": {"controller.phi.k1": [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]},
    }
    file = write(tmp_path / "resume.yaml", data)
    out = tmp_path / "out"
    args = ["sweep", str(file), "--out", str(out), "--workers", "1", "--keep", "none"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "ftic.cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its workers are in its process group, killed with it
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / JOURNAL).is_file() and len((out / JOURNAL).read_bytes().splitlines()) >= 2:
                break
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        stop(proc)
        proc.wait()
    done_before = len(journal(out))
    assert 2 <= done_before < 8, "the sweep should be killed mid-way"
    assert main(args) == 0
    assert f"8 points ({done_before} done before)" in capsys.readouterr().out
    entries = journal(out)
    digests = [e["digest"] for e in entries]
    assert len(digests) == len(set(digests)) == 8  # every point once, none twice
    rows = read_table(out / "results.csv")
    assert [r["index"] for r in rows] == [str(i) for i in range(8)]
    assert all(r["status"] == "ok" for r in rows)
    assert not (out / "points").exists()  # --keep none


def test_value_text_refuses_what_it_cannot_write() -> None:
    with pytest.raises(ConfigError, match="mapping keys must be strings"):
        value_text({1: 2})


# --------------------------------------------------------------------------- a worker that dies


def test_a_point_whose_worker_dies_is_retried_once_then_recorded(tmp_path: Path) -> None:
    file = write(tmp_path / "die.yaml", {**BASE, "grid": {"controller.phi.k1": [2.0, 3.0, 4.0]}})
    sweep = load_sweep(file)
    pts = points(sweep)
    doomed = pts[1].digest

    def task(t: Task) -> dict[str, Any]:  # pickled by value: a worker runs it as it is here
        if t.digest == doomed:
            os._exit(1)  # the worker process dies mid-task, as if killed
        return run_point(t)

    out = tmp_path / "out"
    summary = run_sweep(sweep, pts, out, workers=2, keep="none", figure=False, task=task)
    assert (summary.ok, summary.error) == (2, 1)
    rows = read_table(out / "results.csv")
    assert [r["status"] for r in rows] == ["ok", "error", "ok"]
    assert rows[1]["message"].startswith("its worker died twice (retried once)")
    (lost,) = [e for e in journal(out) if e["digest"] == doomed]
    assert lost["lost"] is True  # so that a rerun tries it again
    assert doomed not in SweepFolder(out).journal()


def test_the_readme_sweep_example_is_a_valid_sweep(tmp_path: Path) -> None:
    text = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    (example,) = [b for b in re.findall(r"```yaml\n(.*?)```", text, flags=re.S) if "zip:" in b]
    data = yaml.safe_load(example)
    assert len(expand(load_sweep(write(tmp_path / "readme.yaml", data)))) == 3 * 2 * 2 * 32
    data["random"]["samples"] = 1  # every point of one draw loads and builds
    assert len(points(load_sweep(write(tmp_path / "one.yaml", data)))) == 12


def test_a_robot_axis_is_ftic_run_robot(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    robots = Path(__file__).resolve().parents[2] / "robots"
    (tmp_path / "arms").mkdir()
    for name in ("two_link.urdf", "two_link_nominal.urdf"):
        (tmp_path / "arms" / name).write_bytes((robots / name).read_bytes())
    data = {**BASE, "robot": ["arms/two_link.urdf", "arms/two_link_nominal.urdf"]}
    file = write(tmp_path / "arms.yaml", data)
    monkeypatch.chdir(robots)  # paths in the file are relative to the file, not to here
    sweep = load_sweep(file)
    pts = points(sweep)
    assert sweep.axes() == ["robot"] and len({p.digest for p in pts}) == 2
    urdf = str(tmp_path / "arms" / "two_link_nominal.urdf")
    assert pts[1].values == {"robot": urdf}
    assert pts[1].overrides[:3] == (
        f'robot.urdf="{urdf}"',
        "robot.interaction_frame=null",
        "robot.locked_joints=null",
    )
    # --robot replaces the file's axis; its paths are relative to the current folder
    assert [p.values["robot"] for p in expand(load_sweep(file, ["two_link.urdf"]))] == [
        str(robots / "two_link.urdf")
    ]


def test_sigterm_stops_a_sweep_with_its_table_written(tmp_path: Path) -> None:
    data = {"base": "paper_two_link", "set": {"sim.duration": 1.5}}
    data["grid"] = {"controller.phi.k1": [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]}
    file = write(tmp_path / "term.yaml", data)
    out = tmp_path / "out"
    args = ["sweep", str(file), "--out", str(out), "--workers", "1"]
    with ftic_process(args) as proc:
        until(proc, lambda: (out / JOURNAL).is_file() and b"\n" in (out / JOURNAL).read_bytes())
        proc.send_signal(signal.SIGTERM)  # the ftic process only, as a user's kill would
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143
    assert err.splitlines()[-1] == (
        f"error: interrupted by SIGTERM; the points done are in {out}/results.csv: "
        "rerun the same command to resume"
    )
    done = len(journal(out))
    assert 1 <= done < 8
    assert len(read_table(out / "results.csv")) == done  # the table holds every point done
