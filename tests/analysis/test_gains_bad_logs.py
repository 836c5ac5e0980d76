"""Issue 25, item 7: ``ftic check-gains --from-run`` of a crafted log is one line, exit 2."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ftic.cli import main


def _crafted(run: Path, folder: Path, change: Callable[[dict[str, np.ndarray]], Any]) -> Path:
    shutil.copytree(run, folder)
    with np.load(run / "log.npz") as z:
        arrays = {k: z[k] for k in z.files}
    change(arrays)
    np.savez(folder / "log.npz", **arrays)
    return folder


def _nan_q(arrays: dict[str, np.ndarray]) -> None:
    arrays["q"] = arrays["q"].copy()
    arrays["q"][3, 0] = np.nan


@pytest.mark.parametrize(
    ("case", "change", "message"),
    [  # raised IndexError, LinAlgError and TypeError
        (
            "law",
            lambda a: a.update(law=np.full_like(a["law"], 99)),
            "law holds 99, expected 0 to 3",
        ),
        ("negative_law", lambda a: a.update(law=np.full_like(a["law"], -5)), "law holds -5"),
        ("nan_q", _nan_q, "q is not finite at row 3 (t = 0.003 s)"),
        ("no_a", lambda a: a.pop("a"), "it has no 'a' array"),
        ("no_law_v", lambda a: [a.pop("law"), a.pop("v")], "it has no 'law', 'v' arrays"),
    ],
)
def test_a_bad_log_is_one_line(run_folder, tmp_path, capsys, case, change, message) -> None:
    folder = _crafted(run_folder, tmp_path / case, change)
    assert main(["check-gains", str(folder / "scenario.yaml"), "--from-run", str(folder)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    where = str(folder / "log.npz")
    assert line.startswith(f"error: {where!r} is not a valid log of its scenario: ")
    assert message in line


def test_a_float16_log_is_read_as_float64(run_folder, tmp_path, capsys) -> None:
    # Pinocchio refused float16 q with a traceback.
    folder = _crafted(run_folder, tmp_path / "f16", lambda a: a.update(q=a["q"].astype(np.float16)))
    assert main(["check-gains", str(folder / "scenario.yaml"), "--from-run", str(folder)]) == 0
    assert "d_c" in capsys.readouterr().out
