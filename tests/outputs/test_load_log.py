"""``ftic.load_log(folder)``: a run's log as a pandas DataFrame, the mode a category, the units
in ``attrs``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import ftic
from ftic.cli import main
from ftic.errors import ConfigError
from ftic.outputs.export import load_log, table
from ftic.sim.logfile import read_log

pd = pytest.importorskip("pandas", reason="pip install 'ftic[pandas]'")


def test_the_log_as_a_dataframe(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["run", "--out", str(out), "--set", "sim.duration=8.5", "--no-figures", "--no-replay"]
    assert main(args) == 0
    df = ftic.load_log(out)
    log = read_log(out / "log.npz")
    columns, units = table(log, ["revolute", "revolute"])
    assert list(df.columns) == list(columns)
    assert len(df) == 8500
    for name in ("t", "q.joint1", "tau.joint2", "e_p.joint1", "f_h.z"):
        assert np.array_equal(df[name].to_numpy(), columns[name], equal_nan=True)
    assert isinstance(df["mode"].dtype, pd.CategoricalDtype)
    assert list(df["mode"].cat.categories) == ["AIM", "PIM", "SSM"]
    assert df["mode"].iloc[0] == "AIM" and df["mode"].iloc[-1] == "PIM"
    assert (df["mode"].cat.codes.to_numpy() == log["mode"]).all()
    assert df.attrs["units"] == units and df.attrs["units"]["q.joint1"] == "rad"
    assert df.attrs["dt"] == 0.001 and df.attrs["joint_names"] == ["joint1", "joint2"]
    # the file itself, too; and a folder whose scenario.yaml is gone keeps "rad or m"
    assert list(load_log(out / "log.npz").columns) == list(columns)
    (out / "scenario.yaml").unlink()
    assert load_log(out).attrs["units"]["q.joint1"] == "rad or m"


def test_without_pandas_it_says_which_extra(run_folder: Path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ConfigError, match=r"pip install 'ftic\[pandas\]'"):
        load_log(run_folder)
