"""``ftic export DIR --to csv|hdf5|parquet``: one row per tick, units kept, arrays reproduced."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from ftic.cli import main
from ftic.outputs.export import read_csv_units, table
from ftic.sim.logfile import read_log


@pytest.fixture(scope="module")
def run(run_folder: Path) -> Path:
    return run_folder


def _expected(run: Path) -> dict[str, np.ndarray]:
    columns, _ = table(read_log(run / "log.npz"), ["revolute", "revolute"])
    return columns


def test_csv_reads_back_with_pandas_or_numpy(run: Path, capsys) -> None:
    assert main(["export", str(run), "--to", "csv"]) == 0
    path = run / "log.csv"
    assert capsys.readouterr().err == f"wrote {path}\n"
    log = read_log(run / "log.npz")
    expected = _expected(run)
    assert list(expected)[:5] == ["t", "mode", "law", "q.joint1", "q.joint2"]
    try:
        import pandas as pd
    except ImportError:
        pd = None
    if pd is not None:
        frame = pd.read_csv(path, skiprows=1)
        assert list(frame.columns) == list(expected)
        assert len(frame) == len(log["t"])
        for name, col in expected.items():
            np.testing.assert_array_equal(frame[name].to_numpy(), col, err_msg=name)
        q = frame[["q.joint1", "q.joint2"]].to_numpy()
        np.testing.assert_array_equal(q, log["q"])
    data = np.genfromtxt(path, delimiter=",", skip_header=2)
    np.testing.assert_array_equal(data[:, 0], log["t"])
    np.testing.assert_array_equal(data[:, 3:5], log["q"])
    units = read_csv_units(path)
    assert units["t"] == "s" and units["q.joint1"] == "rad" and units["v.joint2"] == "rad/s"
    assert units["tau.joint1"] == "N·m" and units["e_im.joint1"] == "N·m"
    assert units["f_h.x"] == "N" and units["mode"] == ""


def test_hdf5_keeps_units_as_attributes(run: Path, tmp_path: Path) -> None:
    h5py = pytest.importorskip("h5py")
    out = tmp_path / "log.h5"
    assert main(["export", str(run), "--to", "hdf5", "--out", str(out)]) == 0
    expected = _expected(run)
    with h5py.File(out, "r") as f:
        assert list(f.attrs["columns"]) == list(expected)
        for name, col in expected.items():
            np.testing.assert_array_equal(f[name][()], col, err_msg=name)
        assert f["tau.joint1"].attrs["unit"] == "N·m"


def test_parquet_keeps_units_in_field_metadata(run: Path, tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "log.parquet"
    assert main(["export", str(run), "--to", "parquet", "--out", str(out)]) == 0
    t = pq.read_table(out)
    expected = _expected(run)
    assert t.column_names == list(expected)
    for name, col in expected.items():
        np.testing.assert_array_equal(t[name].to_numpy(), col, err_msg=name)
    assert t.schema.field("q.joint1").metadata == {b"unit": b"rad"}


@pytest.mark.parametrize(
    ("fmt", "module", "extra"), [("hdf5", "h5py", "hdf5"), ("parquet", "pyarrow", "parquet")]
)
def test_a_missing_extra_is_one_line(run: Path, fmt, module, extra, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, module, None)  # import fails
    assert main(["export", str(run), "--to", fmt]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("error: ") and f"pip install 'ftic[{extra}]'" in line


def test_a_bad_log_is_one_line(tmp_path: Path, capsys) -> None:
    (tmp_path / "log.npz").write_bytes(b"not a zip")
    assert main(["export", str(tmp_path)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"error: {str(tmp_path / 'log.npz')!r}") or "log.npz" in line
    assert not (tmp_path / "log.csv").exists()


def _crafted(run: Path, folder: Path, change) -> Path:
    """A copy of ``run`` whose log's arrays ``change`` edited."""
    shutil.copytree(run, folder, ignore=shutil.ignore_patterns("log.csv"))  # another test's
    with np.load(run / "log.npz") as z:
        arrays = {k: z[k] for k in z.files}
    change(arrays)
    np.savez(folder / "log.npz", **arrays)
    return folder


@pytest.mark.parametrize(
    ("case", "change", "message"),
    [
        ("short", lambda a: a.update(joint_names=np.array(["j1"])), "has length 1, expected 2"),
        ("long", lambda a: a.update(joint_names=np.array(list("abc"))), "has length 3, expected 2"),
        ("missing", lambda a: a.pop("joint_names"), "it has no 'joint_names' array"),
        ("shaped", lambda a: a.update(joint_names=np.full((1, 2), "j")), "has shape (1, 2)"),
    ],
)
def test_joint_names_of_the_wrong_length_or_shape_are_one_line(
    run: Path, tmp_path: Path, capsys, case, change, message
) -> None:
    # Issue 25 item 7: too short dropped columns silently (or raised from zip); missing raised a
    # KeyError.
    folder = _crafted(run, tmp_path / case, change)
    assert main(["export", str(folder)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"error: {str(folder / 'log.npz')!r} is not a valid ftic log: ")
    assert message in line
    assert not (folder / "log.csv").exists()


def test_big_endian_arrays_export_to_parquet(run: Path, tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")

    def swap(arrays: dict[str, np.ndarray]) -> None:
        for k, v in arrays.items():
            if v.dtype.kind in "fi":
                arrays[k] = v.astype(v.dtype.newbyteorder(">"))

    folder = _crafted(run, tmp_path / "big_endian", swap)
    assert main(["export", str(folder), "--to", "parquet"]) == 0  # Arrow raised on them
    frame = pq.read_table(folder / "log.parquet")
    expected = _expected(run)
    assert frame.column_names == list(expected)
    for name, col in expected.items():
        np.testing.assert_array_equal(frame[name].to_numpy(), col, err_msg=name)


def test_continuous_joints_and_wrenches_get_their_own_columns() -> None:
    n = 4
    log = {
        "t": np.arange(n) * 0.1,
        "q": np.zeros((n, 3)),
        "v": np.zeros((n, 2)),
        "f_h": np.zeros((n, 6)),
        "joint_names": np.array(["slide", "wheel"]),
    }
    columns, units = table(log, ["prismatic", "continuous"])
    assert list(columns) == [
        "t",
        "q.slide",
        "q.wheel.cos",
        "q.wheel.sin",
        "v.slide",
        "v.wheel",
        "f_h.fx",
        "f_h.fy",
        "f_h.fz",
        "f_h.mx",
        "f_h.my",
        "f_h.mz",
    ]
    assert units["q.slide"] == "m" and units["v.wheel"] == "rad/s" and units["f_h.mz"] == "N·m"
    assert table(log)[1]["v.slide"] == "rad/s or m/s"


def test_the_cli_lists_the_formats_export_writes() -> None:
    from ftic.cli import arguments as cli_export
    from ftic.outputs.export import FORMATS

    assert cli_export.FORMATS == FORMATS
