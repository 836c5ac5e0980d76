"""Long runs stream: the loop's blocks of rows, the metrics computed from them, ``log.npz``
assembled from chunk files, and the envelope a long run keeps for its figures — each checked
against the same run held whole in memory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ftic import simulation
from ftic.experiment import build
from ftic.logfile import ChunkWriter, read_log, write_log, write_log_from_chunks
from ftic.metrics import SegmentAccumulator, segment_metrics
from ftic.outputs import run_limits
from ftic.resources import default_scenario
from ftic.scenario import load_scenario
from ftic.simulation import Result, simulate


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
            g, w = getattr(got, field), getattr(want, field)
            if isinstance(w, float):
                assert g == pytest.approx(w, rel=1e-12, abs=0.0), field
            else:
                assert g == w, field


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
