"""Every script in examples/ runs and prints what it promises."""

from __future__ import annotations

import ast
import re
import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


def test_there_are_examples():
    assert {p.name for p in EXAMPLES} >= {"button_loop.py", "own_loop.py", "panda_perturbed.py"}


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, capsys):
    runpy.run_path(str(path), run_name="__main__")
    out = capsys.readouterr().out
    if path.name == "own_loop.py":
        speed = float(re.search(r"\|q̇\| = (\S+) rad/s", out).group(1))
        step = float(re.search(r"largest torque step between ticks: (\S+) N·m", out).group(1))
        assert "final mode SSM" in out
        # 0.6 N·m a tick (issue 2), but over the 10 ms force ramp at 15 s a tenth of the force's
        # 25.5 N·m jump (issue 20): 2.55 N·m
        assert speed < 1e-4 and step < 2.6
    elif path.name == "button_loop.py":
        across = float(re.search(r"across switches: (\S+) N·m", out).group(1))
        inside = float(re.search(r"inside segments: (\S+) N·m", out).group(1))
        assert out.count("(request)") == 4 and "final mode AIM" in out
        assert across < 1e-9 < inside
    else:
        rows = [line.split() for line in out.splitlines() if line[:3] in ("AIM", "PIM", "SSM")]
        assert [r[0] for r in rows] == ["AIM", "PIM", "SSM"]
        assert all(r[3] != "never" for r in rows)  # every segment converged


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_need_only_top_level_names(path):
    """What a user copies from an example imports from ``ftic`` itself, not its stage modules
    (issue 24): ``from ftic import build, load_scenario, …``."""
    tree = ast.parse(path.read_text())
    deep = [
        node.module
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("ftic.")
    ]
    deep += [
        alias.name
        for node in ast.walk(tree)
        if isinstance(node, ast.Import)
        for alias in node.names
        if alias.name.startswith("ftic.")
    ]
    assert deep == []
