"""The module paths of ftic before its stage folders still import, for one release, each with a
DeprecationWarning naming its new home (:mod:`ftic._compat`)."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from ftic._compat import MOVED


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_imports_with_a_warning_naming_the_new_one(old: str) -> None:
    sys.modules.pop(old, None)
    targets = MOVED[old]
    with pytest.warns(DeprecationWarning, match=f"{old} moved to {targets[0]}"):
        module = importlib.import_module(old)
    if len(targets) == 1:
        assert module is importlib.import_module(targets[0])
        return
    for target in targets:  # a split module finds each of its names where it went
        new = importlib.import_module(target)
        public = [n for n in vars(new) if not n.startswith("_") and n not in ("annotations",)]
        name = next(n for n in public if getattr(new, n).__class__.__name__ in ("type", "function"))
        assert getattr(module, name) is getattr(new, name)
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018


def test_the_old_names_of_the_packages_that_kept_their_name_load_on_access() -> None:
    from ftic.outputs import RunFolder, stream_run
    from ftic.outputs.run import RunFolder as run_folder
    from ftic.scenario import load_scenario, robot_overrides
    from ftic.scenario.schema import load_scenario as schema_load
    from ftic.viz import Scene
    from ftic.viz.scene import Scene as scene

    assert RunFolder is run_folder and callable(stream_run)
    assert load_scenario is schema_load and callable(robot_overrides)
    assert Scene is scene
    with pytest.raises(ImportError, match="no_such_name"):
        from ftic.scenario import no_such_name  # noqa: F401


def test_python_m_runs_an_old_path() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "ftic.warm"], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("kernels ready in ")
