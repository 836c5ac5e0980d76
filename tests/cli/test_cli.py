"""The ``ftic run`` command: outputs, error reporting, output-folder safety, divergence."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ftic.cli import MARKER, main
from ftic.errors import ConfigError
from ftic.outputs.run import resolved
from ftic.resources import shipped_configs
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build

SHORT = ["--set", "sim.duration=0.5"]
N_SHORT = 500  # 0.5 s / dt = 1 ms
NV = 2

#: Per-tick arrays of log.npz and their shapes, for N ticks of the two-link arm.
LOG_SHAPES = {
    "t": lambda n: (n,),
    "mode": lambda n: (n,),
    "q": lambda n: (n, NV),
    "v": lambda n: (n, NV),
    "tau": lambda n: (n, NV),
    "tau_h": lambda n: (n, NV),
    "f_h": lambda n: (n, 3),
    "r": lambda n: (n, NV),
    "phi": lambda n: (n, NV),
    "e_im": lambda n: (n, NV),
    "e_p": lambda n: (n, NV),
}


def load_log(path: Path) -> dict[str, np.ndarray]:
    """The arrays of a log.npz, its file closed (an open NpzFile warns when collected)."""
    with np.load(path) as data:
        return {name: data[name] for name in data.files}


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    """``ftic`` in a fresh interpreter, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "ftic.cli", *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def one_error_line(stderr: str) -> str:
    """The single ``error: …`` line a bad input must produce; fails on anything else."""
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    return lines[0]


# --------------------------------------------------------------------------- successful runs


@pytest.fixture(scope="module")
def short_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("short") / "out"
    assert main(["run", "--out", str(out), *SHORT, "--no-figures"]) == 0
    return out


@pytest.fixture(scope="module")
def full_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The default scenario, whole, with figures (about 3 s: done once)."""
    out = tmp_path_factory.mktemp("full") / "out"
    assert main(["run", "--out", str(out)]) == 0
    return out


def test_short_run_writes_the_documented_log(short_run: Path) -> None:
    assert (short_run / MARKER).is_file()
    log = load_log(short_run / "log.npz")
    for name, shape in LOG_SHAPES.items():
        assert log[name].shape == shape(N_SHORT), name
        if name != "e_p":
            assert np.all(np.isfinite(log[name])), name
    assert np.issubdtype(log["mode"].dtype, np.integer)
    assert set(log["mode"].tolist()) == {0}  # [0, 0.5) is AIM
    assert log["joint_names"].tolist() == ["joint1", "joint2"]
    np.testing.assert_allclose(log["t"], np.arange(N_SHORT) * 1e-3)
    assert np.all(np.isnan(log["e_p"]))  # no PIM in [0, 0.5)
    np.testing.assert_allclose(log["f_h"][:, 0], 5 * np.sin(0.2 * log["t"]), atol=1e-12)
    assert not (short_run / "figures").exists()  # --no-figures


def test_short_run_writes_metrics_per_segment(short_run: Path) -> None:
    doc = json.loads((short_run / "metrics.json").read_text())
    assert doc["scenario"] == "paper_two_link"
    assert doc["complete"] is True
    assert doc["dt"] == 0.001
    assert doc["duration"] == pytest.approx(0.5)
    [seg] = doc["segments"]
    assert (seg["mode"], seg["start"], seg["end"], seg["error"]) == ("AIM", 0.0, 0.5, "e_im")
    assert seg["forced"] is False
    assert seg["switch_torque_step"] is None
    assert seg["rms_error"] > 0


def test_resolved_scenario_round_trips(short_run: Path, tmp_path: Path) -> None:
    s = load_scenario(short_run / "scenario.yaml")
    original = load_scenario(Path(shipped_configs()["paper_two_link"]), ["sim.duration=0.5"])
    # the file is the scenario with what the robot decided filled in (gains per joint, locks…)
    assert s.to_dict() == resolved(build(original))
    assert s.to_dict()["controller"]["aim"]["l1"] == [3.0, 3.0]
    assert s.duration == 0.5
    assert s.robot.urdf == "two_link"  # a shipped name: runs from anywhere
    # ...and running it gives the same log, bit for bit
    argv = ["run", str(short_run / "scenario.yaml"), "--out", str(tmp_path / "again")]
    assert main([*argv, "--no-figures"]) == 0
    first, again = load_log(short_run / "log.npz"), load_log(tmp_path / "again" / "log.npz")
    for name in LOG_SHAPES:
        np.testing.assert_array_equal(again[name], first[name], err_msg=name)


def test_full_default_run_writes_figures(full_run: Path) -> None:
    figures = full_run / "figures"
    assert sorted(p.name for p in figures.iterdir()) == [
        "aim.png",
        "force.png",
        "joints.png",
        "pim.png",
        "ssm.png",
        "torque.png",
    ]
    for png in figures.iterdir():
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    log = load_log(full_run / "log.npz")
    assert log["t"].shape == (20000,)
    assert [int(m) for m in np.unique(log["mode"])] == [0, 1, 2]
    doc = json.loads((full_run / "metrics.json").read_text())
    assert [(s["mode"], s["start"], s["end"]) for s in doc["segments"]] == [
        ("AIM", 0.0, 8.0),
        ("PIM", 8.0, 15.0),
        ("SSM", 15.0, 20.0),
    ]


def test_summary_is_printed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(["run", "--out", str(tmp_path / "o"), "--set", "sim.duration=0.1", "--no-figures"])
        == 0
    )
    out, err = capsys.readouterr()
    assert out.splitlines()[2].split()[:3] == ["AIM", "0.00", "0.10"]
    assert "paper_two_link: 0.1 s simulated in" in out
    assert f"outputs in {tmp_path / 'o'}/" in out
    assert err == ""


@pytest.mark.parametrize("name", sorted(shipped_configs()))
def test_every_shipped_config_runs(name: str, tmp_path: Path) -> None:
    # by name, as `ftic run <name>` finds shipped scenarios
    assert (
        main(["run", name, "--out", str(tmp_path), "--set", "sim.duration=0.2", "--no-figures"])
        == 0
    )
    assert load_log(tmp_path / "log.npz")["t"].shape == (
        round(0.2 / load_scenario(shipped_configs()[name]).sim.dt),
    )


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--set", "controller.aim.l3=-1"],
            "error: controller.aim.l3: must be > 0, got [-1.0, -1.0]",
        ),
        (
            ["--set", "controller.aim.colour=red"],
            "error: controller.aim.colour: unknown key 'colour'; valid keys here: "
            "l1, l2, l3, l4, handover, k, M_d, B_d, K_d",
        ),
        (
            ["--set", "timeline.4.end=1"],
            "error: --set timeline.4.end: 'timeline.4' is not an index of a list of 3 items",
        ),
        (["--set", "sim.dt"], "error: --set 'sim.dt': expected key.path=value"),
        (
            ["--set", "sim.dt=[1"],
            "error: --set 'sim.dt=[1': value is not valid YAML (did not find expected ',' or ']')",
        ),
        (
            ["--set", "timeline.0.mode=xim"],
            "error: timeline.0.mode: got 'xim', expected one of 'aim', 'pim' or 'ssm'",
        ),
        (
            ["--set", "robot.interaction_frame=hand"],
            "error: robot.interaction_frame: unknown frame 'hand'; frames of two_link are: "
            "universe, base_link, joint1, "
            "link1, joint2, link2, tool_joint, tool",
        ),
    ],
)
def test_bad_input_is_one_error_line(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert main(["run", "--out", str(out), *args]) == 2
    captured = capsys.readouterr()
    assert one_error_line(captured.err) == message
    assert captured.out == ""
    assert not out.exists()  # nothing is written for a bad scenario


def test_unknown_scenario_name_lists_the_shipped_ones(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "paper_three_link"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert line == (
        "error: scenario 'paper_three_link' not found: expected a YAML file or one of the "
        "shipped scenarios: " + ", ".join(shipped_configs())
    )


def test_missing_config_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    proc = run_cli("run", str(missing))
    assert proc.returncode == 2
    assert one_error_line(proc.stderr) == f"error: scenario file {str(missing)!r} not found"
    assert proc.stdout == ""


def test_bad_gain_from_the_command_line(tmp_path: Path) -> None:
    proc = run_cli("run", "--out", str(tmp_path / "o"), "--set", "controller.aim.l3=-1")
    assert proc.returncode == 2
    assert one_error_line(proc.stderr) == "error: controller.aim.l3: must be > 0, got [-1.0, -1.0]"


def test_python_tag_from_the_command_line(write_scenario, tmp_path: Path) -> None:
    marker = tmp_path / "executed"
    path = write_scenario(f'name: !!python/object/apply:os.system ["touch {marker}"]\n')
    proc = run_cli("run", str(path), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    line = one_error_line(proc.stderr)
    assert line.startswith("error: scenario.yaml at line 1: could not determine a constructor")
    assert not marker.exists()


def test_debug_shows_the_traceback(tmp_path: Path) -> None:
    proc = run_cli("--debug", "run", "--out", str(tmp_path / "o"), "--set", "controller.aim.l3=-1")
    assert proc.returncode == 1  # the interpreter's code for an uncaught exception
    assert proc.stderr.startswith("Traceback (most recent call last):")
    last = proc.stderr.strip().splitlines()[-1]
    assert last == "ftic.errors.ConfigError: controller.aim.l3: must be > 0, got [-1.0, -1.0]"


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_lets_the_exception_propagate(where: str, tmp_path: Path) -> None:
    args = ["run", "--out", str(tmp_path / "o"), "--set", "controller.aim.l3=-1"]
    argv = ["--debug", *args] if where == "before" else [*args, "--debug"]
    with pytest.raises(ConfigError) as info:
        main(argv)
    assert info.value.path == "controller.aim.l3"


# --------------------------------------------------------------------------- output folder safety


def test_foreign_folder_is_refused_and_left_alone(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    (out / "log.npz").write_bytes(b"my own data")
    assert main(["run", "--out", str(out), *SHORT, "--no-figures"]) == 2
    assert one_error_line(capsys.readouterr().err) == (
        f"error: output folder {str(out)!r} is not empty and was not written by ftic; "
        "choose another --out or pass --overwrite"
    )
    assert sorted(p.name for p in out.iterdir()) == ["log.npz", "notes.txt"]
    assert (out / "notes.txt").read_text() == "my notes"
    assert (out / "log.npz").read_bytes() == b"my own data"


def test_overwrite_writes_into_a_foreign_folder(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    assert main(["run", "--out", str(out), *SHORT, "--no-figures", "--overwrite"]) == 0
    assert (out / "notes.txt").read_text() == "my notes"  # files ftic does not write stay
    assert load_log(out / "log.npz")["t"].shape == (N_SHORT,)
    # The folder stays the user's: no marker, so ftic never swaps it whole, and a rerun needs
    # --overwrite again.
    assert not (out / MARKER).exists()
    assert main(["run", "--out", str(out), *SHORT, "--no-figures"]) == 2
    assert main(["run", "--out", str(out), *SHORT, "--no-figures", "--overwrite"]) == 0
    assert (out / "notes.txt").read_text() == "my notes"


def test_empty_existing_folder_is_used(tmp_path: Path) -> None:
    out = tmp_path / "empty"
    out.mkdir()
    assert main(["run", "--out", str(out), "--set", "sim.duration=0.1", "--no-figures"]) == 0
    assert (out / "log.npz").is_file()


def test_rerun_replaces_a_previous_ftic_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--set", "sim.duration=0.1", "--no-figures"]) == 0
    capsys.readouterr()
    assert main(["run", "--out", str(out), "--set", "sim.duration=0.2", "--no-figures"]) == 0
    assert capsys.readouterr().err == f"replaced the previous run in {out}/\n"
    assert load_log(out / "log.npz")["t"].shape == (200,)
    assert json.loads((out / "metrics.json").read_text())["duration"] == pytest.approx(0.2)


def test_rerun_leaves_no_stale_outputs(tmp_path: Path) -> None:
    # A first run with figures, a second without: the old figures must not sit beside the new log.
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--set", "sim.duration=0.1"]) == 0
    assert sorted(p.name for p in (out / "figures").iterdir()) == [
        "aim.png",
        "force.png",
        "joints.png",
        "torque.png",
    ]
    user_note = out / "figures" / "notes.txt"  # not ours: stays
    user_note.write_text("mine")
    assert main(["run", "--out", str(out), "--set", "sim.duration=0.1", "--no-figures"]) == 0
    assert [p.name for p in (out / "figures").iterdir()] == ["notes.txt"]
    assert user_note.read_text() == "mine"


def test_rerun_drops_derived_files_and_keeps_the_users(tmp_path: Path) -> None:
    # Issue 25 item 5: an export of the old run disagrees with the new log, so it goes; a figure
    # the user copied under a name of their own is theirs, so it stays.
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--set", "sim.duration=0.1"]) == 0
    assert main(["export", str(out)]) == 0
    assert (out / "log.csv").is_file()
    mine = out / "figures" / "mine.png"
    mine.write_bytes((out / "figures" / "torque.png").read_bytes())
    (out / "figures" / "pim.svg").write_text("an old run's figure")
    assert main(["run", "--out", str(out), "--set", "sim.duration=0.2"]) == 0
    assert not (out / "log.csv").exists()  # it would disagree with the new log.npz
    assert not (out / "figures" / "pim.svg").exists()
    assert mine.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (out / "figures").iterdir()) == [
        "aim.png",
        "force.png",
        "joints.png",
        "mine.png",
        "torque.png",
    ]


def test_usage_errors_are_one_line() -> None:
    proc = run_cli("run", "--bogus")
    assert proc.returncode == 2
    assert (
        one_error_line(proc.stderr) == "error: unrecognized arguments: --bogus (see 'ftic --help')"
    )


def test_output_that_is_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "result.txt"
    target.write_text("keep")
    assert main(["run", "--out", str(target), *SHORT]) == 2
    assert one_error_line(capsys.readouterr().err) == (
        f"error: output {str(target)!r} exists and is not a folder"
    )
    assert target.read_text() == "keep"


def test_output_folder_that_cannot_be_created(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("keep")
    bad = tmp_path / "file" / "sub"
    proc = run_cli("run", "--out", str(bad), "--set", "sim.duration=0.1")
    assert proc.returncode == 2
    assert one_error_line(proc.stderr) == (
        f"error: cannot create output folder {str(bad)!r}: Not a directory"
    )
    assert (tmp_path / "file").read_text() == "keep"


# --------------------------------------------------------------------------- divergence

#: A super-twisting gain of 1e9 blows the arm up within a few ticks of AIM (with the effort
#: limits ignored: clamped at them, the arm would survive it).
DIVERGE = [
    "--set",
    "controller.aim.l1=1e9",
    "--set",
    "limits.effort=ignore",
    *SHORT,
    "--no-figures",
]


def test_divergence_exits_1_with_a_partial_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "boom"
    assert main(["run", "--out", str(out), *DIVERGE]) == 1
    err = capsys.readouterr().err
    assert err == (
        f"error: simulation diverged at t = 0.0020 s in mode AIM; partial log written to "
        f"{out}/log.npz\n"
    )
    log = load_log(out / "log.npz")
    assert log["t"].shape == (2,)  # ticks 0 and 1 of the 500 planned
    assert log["q"].shape == (2, NV)
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["complete"] is False
    assert doc["duration"] == pytest.approx(0.002)


def test_divergence_from_the_command_line(tmp_path: Path) -> None:
    proc = run_cli("run", "--out", str(tmp_path / "boom"), *DIVERGE)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    assert proc.stderr.splitlines()[-1].startswith(
        "error: simulation diverged at t = 0.0020 s in mode AIM"
    )
    assert load_log(tmp_path / "boom" / "log.npz")["t"].shape[0] < N_SHORT


def test_divergence_names_the_mode_it_happened_in(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # a short AIM -> PIM -> SSM timeline whose PIM gain blows up right after the switch
    timeline = [
        "timeline.0.end=0.2",
        "timeline.1.start=0.2",
        "timeline.1.end=0.4",
        "timeline.2.start=0.4",
        "timeline.2.end=0.6",
        "controller.pim.l1=1e9",
        "limits.effort=ignore",
    ]
    argv = ["run", "--out", str(tmp_path / "boom"), "--no-figures"]
    for a in timeline:
        argv += ["--set", a]
    assert main(argv) == 1
    log = load_log(tmp_path / "boom" / "log.npz")
    assert log["mode"][-1] == 1  # the log itself says PIM was active
    assert "in mode PIM" in capsys.readouterr().err


def test_a_run_never_replaces_its_own_input(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--set", "sim.duration=0.1", "--no-figures"]) == 0
    scenario = out / "scenario.yaml"
    before = scenario.read_bytes()
    capsys.readouterr()
    assert main(["run", str(scenario), "--out", str(out), "--set", "sim.duration=0.2"]) == 2
    assert "is an output of the run folder" in capsys.readouterr().err
    assert scenario.read_bytes() == before


def test_summary_reports_the_time_actually_simulated(tmp_path: Path, capsys) -> None:
    # 1.5 ms at dt = 1 ms takes 2 ticks: the summary says 0.002 s, not 0.0015 s.
    args = ["run", "--out", str(tmp_path / "r"), "--no-figures", "--no-replay"]
    assert main([*args, "--set", "sim.duration=0.0015"]) == 0
    assert "paper_two_link: 0.002 s simulated" in capsys.readouterr().out
    assert load_log(tmp_path / "r" / "log.npz")["t"].shape == (2,)


@pytest.mark.parametrize("fmt", ["svg", "pdf"])
def test_figure_format(tmp_path: Path, fmt: str) -> None:
    out = tmp_path / "run"
    args = ["run", "--out", str(out), "--set", "sim.duration=0.1", "--no-replay"]
    assert main([*args, "--figure-format", fmt]) == 0
    names = sorted(p.name for p in (out / "figures").iterdir())
    assert names == [f"aim.{fmt}", f"force.{fmt}", f"joints.{fmt}", f"torque.{fmt}"]


def test_a_closed_stdout_ends_quietly() -> None:
    # `ftic list | head -0`: the reader is gone before ftic writes; no error line, exit 0
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "ftic.cli", "list"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    proc.stdout.close()  # before the interpreter has even started ftic
    _, err = proc.communicate(timeout=120)
    assert err == "" and proc.returncode == 0, (proc.returncode, err)
