"""The module paths of ftic before its stage folders, kept working for one release.

Until 0.2, ftic was a flat package: ``ftic.experiment``, ``ftic.simulation``, ``ftic.metrics``…
Each such path still imports, with a :class:`DeprecationWarning` that names the new one
(:data:`MOVED`; the table is ``docs/architecture.md``'s too). A path whose module moved whole
is that module itself (``ftic.simulation is ftic.sim.loop``); a path whose module was split (for
example ``ftic.dynamics``, into the plant and the robot's statics) is a module that finds each
name in the new ones. Three old modules became packages of the same name (``ftic.scenario``,
``ftic.outputs``, ``ftic.viz``): their old names load on first access (:func:`lazy_attribute`).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import types
import warnings
from collections.abc import Sequence
from typing import Any

#: Each old module path, and the module(s) its names now live in (the first is the main one).
MOVED: dict[str, tuple[str, ...]] = {
    "ftic.signals": ("ftic.scenario.signals",),
    "ftic.signal_specs": ("ftic.scenario.specs",),
    "ftic.recorded": ("ftic.scenario.recorded",),
    "ftic.robot_files": ("ftic.robot.example_data",),
    "ftic.catalogue": ("ftic.robot.catalogue",),
    "ftic.urdf_text": ("ftic.robot.urdf_text",),
    "ftic.urdf_write": ("ftic.robot.urdf_write",),
    "ftic.control.angles": ("ftic.robot.angles",),
    "ftic.supervisor": ("ftic.control.supervisor",),
    "ftic.dynamics": ("ftic.sim.plant", "ftic.robot.statics"),
    "ftic.simulation": ("ftic.sim.loop",),
    "ftic.experiment": ("ftic.sim.builder", "ftic.sim.laws", "ftic.sim.tuning"),
    "ftic.logfile": ("ftic.sim.logfile",),
    "ftic.warm": ("ftic.sim.warm",),
    "ftic.metrics": ("ftic.analysis.metrics",),
    "ftic.stops": ("ftic.analysis.stops",),
    "ftic.switches": ("ftic.analysis.switches",),
    "ftic.gains": ("ftic.analysis.gains",),
    "ftic.export": ("ftic.outputs.export",),
    "ftic.worker": ("ftic.outputs.worker",),
    "ftic.plots": ("ftic.outputs.plots",),
    "ftic.png": ("ftic.outputs.png",),
    "ftic.intention_plot": ("ftic.outputs.intention_plot",),
    "ftic.provenance": ("ftic.outputs.provenance", "ftic.analysis.units"),
    "ftic.replay_page": ("ftic.viz.replay",),
    "ftic.live_viewer": ("ftic.viz.live",),
    "ftic.meshcat_server": ("ftic.viz.server",),
    "ftic.mesh_files": ("ftic.viz.meshes",),
    "ftic.comparison": ("ftic.study.comparison",),
    "ftic.sweep": ("ftic.study.sweep",),
    "ftic.sweep_file": ("ftic.study.sweep_file",),
    "ftic.sweep_plot": ("ftic.study.sweep_plot",),
}


def lazy_attribute(owner: str, name: str, modules: Sequence[str]) -> Any:
    """``name`` of the first of ``modules`` (full dotted names) that has it: the
    ``__getattr__`` of the module ``owner``, whose old names load their module on first
    access only."""
    if not name.startswith("__"):
        for module in modules:
            found = importlib.import_module(module)
            if hasattr(found, name):
                return getattr(found, name)
    raise AttributeError(f"module {owner!r} has no attribute {name!r}")


class _Moved(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old path of :data:`MOVED`, and loads it as its new module(s)."""

    def find_spec(self, fullname: str, path: Any, target: Any = None) -> Any:
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        targets = MOVED[spec.name]
        warnings.warn(
            f"{spec.name} moved to {targets[0]} (the old path goes in ftic 0.3)",
            DeprecationWarning,
            stacklevel=2,
        )
        if len(targets) == 1:
            return importlib.import_module(targets[0])
        module = types.ModuleType(spec.name, f"{spec.name}: its names now live in {targets}")
        module.__getattr__ = lambda name: lazy_attribute(spec.name, name, targets)  # type: ignore[method-assign]
        return module

    def exec_module(self, module: types.ModuleType) -> None:
        pass

    def get_code(self, fullname: str) -> types.CodeType | None:
        """The new module's code, for ``python -m`` of an old path (``python -m ftic.warm``)."""
        spec = importlib.util.find_spec(MOVED[fullname][0])
        if spec is None or not isinstance(spec.loader, importlib.abc.InspectLoader):
            return None
        return spec.loader.get_code(spec.name)


def install() -> None:
    """Make the old paths importable (once; called by ``import ftic``)."""
    if not any(isinstance(f, _Moved) for f in sys.meta_path):
        sys.meta_path.append(_Moved())
