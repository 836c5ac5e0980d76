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
