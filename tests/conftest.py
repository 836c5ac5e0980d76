"""Shared fixtures: the paper's scenario as a file, as raw data, and a way to write variants."""

from __future__ import annotations

import copy
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from ftic.resources import default_scenario

# ftic run's output worker (a second process per run, ftic.outputs.worker) is tested in
# tests/outputs/test_worker.py; elsewhere each run writes its outputs itself, so hundreds of runs
# do not
# each start an interpreter on this 2-core machine.
os.environ.setdefault("FTIC_WORKER", "0")

PAPER = default_scenario()
_PAPER_DATA = yaml.safe_load(PAPER.read_text(encoding="utf-8"))


@pytest.fixture
def paper_path() -> Path:
    """The shipped paper scenario (``configs/paper_two_link.yaml``)."""
    return PAPER


@pytest.fixture
def paper_data() -> dict[str, Any]:
    """A fresh copy of the paper scenario's raw data, URDF paths made absolute.

    Absolute paths let a variant be written to, and validated from, any folder.
    """
    data = copy.deepcopy(_PAPER_DATA)
    robot = data["robot"]
    robot["urdf"] = str((PAPER.parent / robot["urdf"]).resolve())
    robot["nominal"]["urdf"] = str((PAPER.parent / robot["nominal"]["urdf"]).resolve())
    return data


@pytest.fixture
def write_scenario(tmp_path: Path) -> Callable[[Any, str], Path]:
    """Write data (dumped as YAML) or text (verbatim) to ``tmp_path/<name>``; returns the path."""

    def write(content: Any, name: str = "scenario.yaml") -> Path:
        path = tmp_path / name
        text = content if isinstance(content, str) else yaml.safe_dump(content, sort_keys=False)
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder of a short ``ftic run`` of the paper's scenario (0.5 s; no figures, no
    replay), one per test module."""
    from ftic.cli import main

    out = tmp_path_factory.mktemp("short") / "run"
    args = ["run", "--out", str(out), "--set", "sim.duration=0.5", "--no-figures", "--no-replay"]
    assert main(args) == 0
    return out
