"""Issue 25, items 6 and 7 (recordings): an NPZ recording is judged by its members' npy
headers before anything is loaded: no npy magic, a header claiming 10¹⁵ values, or small
integers that would expand past the cap as float64 give one ``RecordingError`` line, and
reading them allocates next to nothing (measured with ``tracemalloc``)."""

from __future__ import annotations

import io
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ftic.scenario.recorded import MAX_ARRAY_BYTES, RecordingError, read_recording


def _zip(path: Path, members: dict[str, bytes], compression: int = zipfile.ZIP_STORED) -> Path:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression) as z:
        for name, data in members.items():
            z.writestr(name, data)
    path.write_bytes(buf.getvalue())
    return path


def _npy_header(shape: tuple[int, ...], descr: str = "<f8") -> bytes:
    text = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}".encode()
    text += b" " * (117 - len(text)) + b"\n"
    return b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text


def _refused(path: Path) -> str:
    tracemalloc.start()
    try:
        with pytest.raises(RecordingError) as info:
            read_recording(path, "t", ["x"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20_000_000, peak  # nothing was allocated from the headers' claims
    message = str(info.value)
    assert "\n" not in message and len(message) < 300
    return message


def test_a_member_without_npy_magic_is_one_line(tmp_path):
    path = _zip(tmp_path / "r.npz", {"t.npy": b"hello world" * 10, "x.npy": b"junk"})
    assert _refused(path).endswith("array t is not a .npy array")


def test_a_header_claiming_a_petabyte_is_refused_before_loading(tmp_path):
    huge = _npy_header((10**15,)) + bytes(80)
    path = _zip(tmp_path / "r.npz", {"t.npy": huge, "x.npy": huge})
    message = _refused(path)
    assert "array t has shape (1000000000000000,)" in message
    assert f"more than the {MAX_ARRAY_BYTES:,} bytes allowed" in message


def test_small_integers_that_expand_past_the_cap_are_refused(tmp_path):
    n = MAX_ARRAY_BYTES // 16 + 1  # float64, joined: past the cap; stored as uint8: far below it
    buf = io.BytesIO()
    np.savez_compressed(buf, t=np.arange(2.0), x=np.zeros(n, dtype=np.uint8))
    path = tmp_path / "r.npz"
    path.write_bytes(buf.getvalue())
    assert path.stat().st_size < 200_000
    assert "array x has shape" in _refused(path)


def test_a_good_npz_still_reads(tmp_path):
    buf = io.BytesIO()
    np.savez(buf, t=np.array([0.0, 0.5, 1.0]), x=np.array([[1, 2], [3, 4], [5, 6]], np.int16))
    path = tmp_path / "r.npz"
    path.write_bytes(buf.getvalue())
    t, values = read_recording(path, "t", ["x"])
    assert t.tolist() == [0.0, 0.5, 1.0]
    assert values.tolist() == [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]
