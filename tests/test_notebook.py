"""examples/tutorial.ipynb runs: its code cells, in order, as one script (no Jupyter needed),
and in a real Jupyter kernel through ``jupyter nbconvert --execute`` (the ``notebook`` extra),
where its figures are ``image/png`` outputs."""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import sys
import types
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "tutorial.ipynb"


def test_the_tutorial_notebook_runs(tmp_path: Path, monkeypatch, capsys) -> None:
    shown: list[object] = []
    try:
        import IPython.display  # noqa: F401
    except ImportError:  # run without IPython: a stand-in for what the notebook imports
        fake = types.ModuleType("IPython.display")
        fake.IFrame = lambda src, width, height: ("IFrame", src)  # type: ignore[attr-defined]
        fake.display = shown.append  # type: ignore[attr-defined]
        fake.Image = type("Image", (), {"__init__": lambda self, data: None})  # type: ignore[attr-defined]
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
    assert kinds.count("Image") == 2  # aim and force, inline as PNGs
    assert "IFrame" in kinds or ("IFrame", "tutorial_run/replay.html") in shown


def test_the_tutorial_gives_plots_in_jupyter(tmp_path: Path) -> None:
    """``jupyter nbconvert --to notebook --execute``, as a user runs it: a real kernel, whose
    outputs hold the two figures as PNG images and the replay's frame."""
    pytest.importorskip("nbconvert", reason="pip install 'ftic[notebook]'")
    pytest.importorskip("ipykernel", reason="pip install 'ftic[notebook]'")
    shutil.copy(NOTEBOOK, tmp_path / NOTEBOOK.name)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}  # Jupyter's own backend
    options = ["--ExecutePreprocessor.timeout=600", "--output", "ran.ipynb", NOTEBOOK.name]
    done = subprocess.run(
        [sys.executable, "-m", "jupyter", "nbconvert", "--to", "notebook", "--execute", *options],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    ran = json.loads((tmp_path / "ran.ipynb").read_text(encoding="utf-8"))
    outputs = [o for c in ran["cells"] if c["cell_type"] == "code" for o in c["outputs"]]
    assert not [o for o in outputs if o["output_type"] == "error"]
    pngs = [o["data"]["image/png"] for o in outputs if "image/png" in o.get("data", {})]
    assert len(pngs) == 2  # aim and force
    assert all(base64.b64decode(p).startswith(b"\x89PNG\r\n\x1a\n") for p in pngs)
    html = [o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    assert any("tutorial_run/replay.html" in "".join(h) for h in html)
    assert (tmp_path / "tutorial_run" / "replay.html").is_file()
