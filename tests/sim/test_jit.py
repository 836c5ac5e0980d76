"""ftic's kernels (:mod:`ftic.jit`): every one is cached under a key that covers every kernel
file, so that an edit in one file never leaves a kernel of another, which inlines it, running
the old code from numba's disk cache."""

from __future__ import annotations

import importlib
import os
import pkgutil
import shutil
import subprocess
import sys
from pathlib import Path

import numba

import ftic
from ftic import jit

PACKAGE = Path(ftic.__file__).resolve().parent


def _kernels() -> list[object]:
    """Every kernel of ftic's modules (imported here)."""
    found = {}
    for info in pkgutil.walk_packages(ftic.__path__, "ftic."):
        if info.name.endswith("__main__"):  # running it is the command line
            continue
        module = importlib.import_module(info.name)
        for value in vars(module).values():
            if isinstance(value, numba.core.registry.CPUDispatcher):
                if value.py_func.__module__.startswith("ftic."):
                    found[id(value)] = value
    return list(found.values())


def test_every_kernel_lives_in_a_file_its_cache_key_covers() -> None:
    covered = {p.resolve() for pattern in jit.SOURCES for p in PACKAGE.glob(pattern)}
    kernels = _kernels()
    assert len(kernels) > 20
    for k in kernels:
        assert Path(k.py_func.__code__.co_filename).resolve() in covered, k.py_func.__qualname__
        assert isinstance(k._cache, jit._SourcesCache), k.py_func.__qualname__


def test_the_key_changes_with_any_kernel_file(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    before = jit.sources_digest()
    assert before == jit.sources_digest.__wrapped__()  # the cached value is the files' digest
    target = (PACKAGE / "control" / "modes.py").resolve()
    real = Path.read_bytes

    def edited(self: Path) -> bytes:
        data = real(self)
        return data + b"\n# an edit\n" if self.resolve() == target else data

    monkeypatch.setattr(Path, "read_bytes", edited)
    assert jit.sources_digest.__wrapped__() != before


def test_a_kernel_sees_an_edit_of_the_kernel_it_inlines_from_another_file(tmp_path: Path) -> None:
    # sim.loop.stage_on inlines sim.plant.rk4_stage. Edit rk4_stage's half step in a copy of
    # the package: a fresh process must compute with the new code, not load stage_on as it was
    # compiled (numba alone keys it by loop.py, which did not change).
    shutil.copytree(PACKAGE, tmp_path / "ftic", ignore=shutil.ignore_patterns("__pycache__"))
    code = (
        "import numpy as np\n"
        "from ftic.sim.plant import QS, QT, V\n"
        "from ftic.sim.loop import stage_on\n"
        "T = np.zeros((QT + 3, 1))\n"
        "T[V] = 1.0\n"
        "stage_on(1, 0.1, T, np.ones(1))\n"
        "print(repr(float(T[QT + QS, 0])))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(tmp_path)

    def run() -> float:
        done = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
        )
        assert done.returncode == 0, done.stderr
        return float(done.stdout.strip().splitlines()[-1])

    assert run() == 0.05  # q + h/2 · v
    assert list((tmp_path / "ftic" / "sim" / "__pycache__").glob("loop.stage_on*.nbi"))  # cached
    dynamics = tmp_path / "ftic" / "sim" / "plant.py"
    text = dynamics.read_text("utf-8")
    assert text.count("hh = 0.5 * h") == 1
    dynamics.write_text(text.replace("hh = 0.5 * h", "hh = 0.25 * h"), "utf-8")
    assert run() == 0.025
