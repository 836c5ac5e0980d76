"""Long runs stream: the loop's blocks of rows, the metrics computed from them, ``log.npz``
assembled from chunk files, and the envelope a long run keeps for its figures — each checked
against the same run held whole in memory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ftic.analysis.metrics import SegmentAccumulator, segment_metrics
from ftic.outputs.run import run_limits
from ftic.resources import default_scenario
from ftic.scenario.schema import load_scenario
from ftic.sim import loop as simulation
from ftic.sim.builder import build
from ftic.sim.logfile import ChunkWriter, read_log, write_log, write_log_from_chunks
from ftic.sim.loop import Result, simulate


def _run(**kwargs):
    x = build(load_scenario(default_scenario()))
    return x, simulate(x.controller, x.plant, x.interaction, x.force, 20.0, **kwargs)


@pytest.fixture(scope="module")
def whole() -> tuple:
    return _run()


@pytest.fixture(scope="module")
def streamed(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    folder = tmp_path_factory.mktemp("chunks")
    blocks: list[dict[str, np.ndarray]] = []
    writer = ChunkWriter(folder)
    x = build(load_scenario(default_scenario()))
    ctrl = x.controller
    acc = SegmentAccumulator(
        [law.mode for law in ctrl.laws], ctrl.supervisor.stop, ctrl.dt, limits=run_limits(x)
    )

    def take(rows: dict[str, np.ndarray]) -> None:
        blocks.append({k: v.copy() for k, v in rows.items()})  # the buffer is reused
        writer.write(rows)
        acc.add(rows)

    result = simulate(
        ctrl, x.plant, x.interaction, x.force, 20.0, on_chunk=take, chunk_every=137, keep_bytes=0
    )
    return x, result, blocks, folder, acc.result()


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def test_the_blocks_are_the_whole_run_bit_for_bit(whole: tuple, streamed: tuple) -> None:
    _, full = whole
    _, _, blocks, _, _ = streamed
    assert len(blocks) == -(-20_000 // 137)  # every 137 ticks, and the rest at the end
    for name in Result.ARRAYS:
        joined = np.concatenate([b[name] for b in blocks])
        assert _same(joined.astype(float), getattr(full, name).astype(float)), name


def test_metrics_from_the_stream_equal_those_of_the_whole_run(
    whole: tuple, streamed: tuple
) -> None:
    x, full = whole
    _, _, _, _, metrics = streamed
    expected = segment_metrics(full, limits=run_limits(x))
    assert [m.mode for m in metrics] == ["AIM", "PIM", "SSM"]
    for got, want in zip(metrics, expected, strict=True):
        for field in vars(want):
            _close(getattr(got, field), getattr(want, field), field)
    stop = metrics[2].stop
    assert stop is not None and metrics[0].stop is None
    assert stop["stopping_time"] == metrics[2].convergence_time  # in SSM, r = q̇


def _close(got: object, want: object, where: str) -> None:
    """Equal, floats to 1e-12 (sums over blocks round differently), NaN equal to NaN."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and got.keys() == want.keys(), where
        for key in want:
            _close(got[key], want[key], f"{where}.{key}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _close(g, w, f"{where}[{i}]")
    elif isinstance(want, float) and not isinstance(want, bool):
        assert (_nan(got) and _nan(want)) or got == pytest.approx(want, rel=1e-12), where
    else:
        assert got == want, where


def _nan(x: object) -> bool:
    return isinstance(x, float) and x != x


def test_log_npz_assembled_from_chunks_equals_the_one_written_whole(
    whole: tuple, streamed: tuple, tmp_path: Path
) -> None:
    _, full = whole
    _, result, _, folder, _ = streamed
    write_log(tmp_path / "whole.npz", full.arrays(), full.joint_names, full.dt)
    write_log_from_chunks(tmp_path / "chunks.npz", folder, Result.ARRAYS, result.joint_names, 1e-3)
    a, b = read_log(tmp_path / "whole.npz"), read_log(tmp_path / "chunks.npz")
    assert list(a) == list(b)
    for name in a:
        assert a[name].dtype == b[name].dtype, name
        assert (
            _same(np.asarray(a[name], float), np.asarray(b[name], float))
            if a[name].dtype.kind in "fib"
            else np.array_equal(a[name], b[name])
        ), name


def test_the_envelope_keeps_every_extreme_and_each_switch(whole: tuple, streamed: tuple) -> None:
    _, full = whole
    _, env, _, _, _ = streamed
    assert env.bin == 2 and env.ticks == 20_000
    for name in ("q", "v", "tau", "phi"):
        assert np.array_equal(np.nanmin(env.__dict__[name], 0), np.nanmin(getattr(full, name), 0))
        assert np.array_equal(np.nanmax(env.__dict__[name], 0), np.nanmax(getattr(full, name), 0))
    # bins never straddle a switch: each envelope row pair has one mode, and the modes change
    # at the run's switch times
    changes = env.t[1:][np.diff(env.mode) != 0]
    assert np.allclose(changes, [8.0, 15.0])
    assert [(s.law, s.first, s.stop) for s in env.segments] == [
        (s.law, s.first, s.stop) for s in full.segments
    ]
    # the replay frames are ticks of the run, every 1/30 s or finer
    idx = np.round(env.frames["t"] / 1e-3).astype(int)
    assert np.all(np.diff(idx) == 33)
    assert np.array_equal(env.frames["q"], full.q[idx])


def test_what_a_long_run_keeps_does_not_grow_with_its_length(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(simulation, "ENVELOPE_BINS", 50)
    sizes = []
    for duration in (4.0, 16.0):
        x = build(load_scenario(default_scenario()))
        r = simulate(
            x.controller, x.plant, x.interaction, x.force, duration, chunk_every=1000, keep_bytes=0
        )
        sizes.append(len(r.t))
        assert r.ticks == round(duration / 1e-3)
    # 50 bins of two rows, plus at most two more per block of 1000 ticks and per switch
    assert sizes[1] <= 2 * 50 + 2 * (16 + 3)
    assert sizes[1] < 1.2 * sizes[0] + 40


def test_the_paper_stop_figures_show_the_surge_and_a_slow_phi_warns(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The paper's literal stop first drives the arm (ϕ carries the PIM force's feed-through and
    the PIM's integral): the figures must say so, against the log itself, with a warning;
    ϕ gains of 0.5 warn at both switches."""
    import json

    from ftic.cli import main

    args = ["run", "paper_two_link", "--no-figures", "--no-replay"]
    literal = ["--set", "controller.ssm.handover=none", "--set", "controller.phi.force_ramp=0"]
    assert main([*args, "--out", str(tmp_path / "a"), *literal]) == 0
    err = capsys.readouterr().err
    assert err.count("warning: the stop at t = 15 s sped the arm up") == 1, err
    doc = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert len(doc["warnings"]) == 1 and "13.6×" in doc["warnings"][0]
    ssm = doc["segments"][2]
    log = read_log(tmp_path / "a" / "log.npz")
    sl = slice(15_000, 20_000)
    v = log["v"][sl]
    digits = 1e-3  # metrics.json rounds to 4 significant digits (times to the tick)
    assert ssm["stop"]["peak_speed"] == pytest.approx(np.abs(v).max(), rel=digits)
    assert ssm["stop"]["peak_speed"] > 2.0  # the surge: 2.13 rad/s from 0.16 at the command
    ratio = ssm["stop"]["peak_speed"] / ssm["stop"]["speed_at_command"]
    assert ssm["stop"]["surge_ratio"] == pytest.approx(ratio, rel=digits)
    assert ssm["stop"]["joint_distance"] == pytest.approx(list(np.abs(v).sum(0) * 1e-3), rel=digits)
    assert ssm["stop"]["stopping_time"] == ssm["convergence_time"]
    assert 0.5 < ssm["stop"]["path_length"] < 2.0
    tail = np.abs(log["e_p"][14_000:15_000]).max()  # PIM's last second
    assert doc["segments"][1]["max_error_last_second"] == pytest.approx(tail, rel=digits)
    assert doc["segments"][1]["phi_settling_time"] == pytest.approx(0.72, abs=0.01)
    capsys.readouterr()
    slow = ["--set", "controller.phi.k1=0.5", "--set", "controller.phi.k2=0.5"]
    assert main([*args, "--out", str(tmp_path / "b"), *slow, *literal]) == 0
    err = capsys.readouterr().err
    assert err.count("warning: ϕ of the switch at t = ") == 2, err
    # and the stop, driven by the slow ϕ, carries joint 2 past its limit (max |q2| − π)
    beyond = np.abs(read_log(tmp_path / "b" / "log.npz")["q"][15_000:, 1]).max() - 3.14159
    excursion = f"SSM at 15–20 s: joint 'joint2' went {beyond:.3g} rad past its position"
    assert f"warning: {excursion}" in err
    assert len(json.loads((tmp_path / "b" / "metrics.json").read_text())["warnings"]) == 4
