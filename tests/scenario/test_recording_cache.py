"""Issue 25, item 9: a recording is parsed once per process, not once per sweep point."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ftic.scenario import recorded
from ftic.scenario.recorded import RecordingError, read_recording


def test_a_recording_is_parsed_once_and_again_when_it_changes(tmp_path: Path, monkeypatch) -> None:
    parsed: list[int] = []
    parse = recorded._csv
    monkeypatch.setattr(recorded, "_csv", lambda *a: parsed.append(1) or parse(*a))
    file = tmp_path / "push.csv"
    file.write_text("t,fx\n0,1\n0.5,2\n1,3\n")
    _, v = read_recording(file, "t", ["fx"])
    v[0, 0] = 99.0  # the caller's copy: the next reader gets the file's values
    t2, v2 = read_recording(file, "t", ["fx"])
    assert len(parsed) == 1
    np.testing.assert_array_equal(t2, [0, 0.5, 1])
    np.testing.assert_array_equal(v2[:, 0], [1, 2, 3])
    read_recording(file, "t", [1])  # read another way: parsed again
    assert len(parsed) == 2
    file.write_text("t,fx\n0,1\n0.5,2\n1,4\n")  # changed: parsed again
    assert read_recording(file, "t", ["fx"])[1][2, 0] == 4.0
    assert len(parsed) == 3
    file.write_text("t,fx\n0,1\n0,2\n")  # errors are not kept: each read reports its file
    for shown in ("a.csv", "b.csv"):
        with pytest.raises(RecordingError, match=f"recording '{shown}'"):
            read_recording(file, "t", ["fx"], shown=shown)


def test_the_cache_is_bounded(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(recorded, "CACHE_BYTES", 100)
    monkeypatch.setattr(recorded, "_parsed", type(recorded._parsed)())
    for i in range(5):
        (tmp_path / f"{i}.csv").write_text(f"t,fx\n0,{i}\n1,{i}\n")  # 32 bytes parsed each
        read_recording(tmp_path / f"{i}.csv", "t", ["fx"])
    assert len(recorded._parsed) == 3
    big = tmp_path / "big.csv"
    big.write_text("t,fx\n" + "".join(f"{k},0\n" for k in range(20)))  # 320 bytes: not kept
    read_recording(big, "t", ["fx"])
    assert len(recorded._parsed) == 3
