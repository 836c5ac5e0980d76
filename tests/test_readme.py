"""The README's Python example runs as written and does what the text says."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def test_readme_api_example_runs(monkeypatch):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    (example,) = [b for b in blocks if "controller.step" in b]
    monkeypatch.chdir(ROOT)  # its paths are relative to the repository, as for a reader there
    scope: dict = {}
    exec(compile(example, "README.md", "exec"), scope)  # our own README's code, not user input
    plant, controller = scope["plant"], scope["controller"]
    assert controller.mode.name == "SSM"
    assert np.abs(plant.v).max() < 1e-4  # stopped at the end of the paper's scenario
    assert scope["experiment"].scenario.name == "paper_two_link"


def test_the_readme_quotes_speed_ratios_and_leaves_the_notes_to_docs():
    """The README's Speed section quotes ratios and names the machine behind its absolute
    figures; every min / median pair it quotes is one of docs/performance.md's measurements,
    where the development notes on speed live (not in the README)."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    notes = (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
    speed = readme.split("\n## Speed\n", 1)[1].split("\n## ", 1)[0]
    assert "x86_64" in speed and "Pinocchio 4.1.0" in speed and "docs/performance.md" in speed
    pairs = re.findall(r"\d\.\d\d / \d\.\d\d", speed)
    assert len(pairs) >= 2 and all(p in notes for p in pairs), pairs
    for note in ('inline="always"', "jit.SOURCES", "gc.freeze()", "OutputWorker.prepare"):
        assert note in notes and note not in readme, note
