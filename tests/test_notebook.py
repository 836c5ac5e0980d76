"""examples/tutorial.ipynb runs: its code cells, in order, as one script (no Jupyter needed)."""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "tutorial.ipynb"


def test_the_tutorial_notebook_runs(tmp_path: Path, monkeypatch, capsys) -> None:
    shown: list[object] = []
    try:
        import IPython.display  # noqa: F401
    except ImportError:  # run without IPython: a stand-in for what the notebook imports
        fake = types.ModuleType("IPython.display")
        fake.IFrame = lambda src, width, height: ("IFrame", src)  # type: ignore[attr-defined]
        fake.display = shown.append  # type: ignore[attr-defined]
        monkeypatch.setitem(sys.modules, "IPython", types.ModuleType("IPython"))
        monkeypatch.setitem(sys.modules, "IPython.display", fake)
    else:
        monkeypatch.setattr("IPython.display.display", shown.append)
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    cells = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]
    assert all(not c["outputs"] for c in nb["cells"] if c["cell_type"] == "code")  # kept clean
    monkeypatch.chdir(tmp_path)
    scope: dict = {"__name__": "__main__"}
    for i, source in enumerate(cells):
        exec(compile(source, f"tutorial.ipynb cell {i}", "exec"), scope)  # our own notebook
    out = capsys.readouterr().out
    assert "panda 7 joints" in out and "ur5 6 joints" in out
    assert "pd_gravity" in out
    assert (tmp_path / "tutorial_run" / "replay.html").is_file()
    kinds = [type(x).__name__ for x in shown]
    assert kinds.count("Figure") == 2  # aim and force, inline
    assert "IFrame" in kinds or ("IFrame", "tutorial_run/replay.html") in shown
