"""ftic: Finite-Time Interactive Control of robot arms (Yang & Sun, Sensors 2022) on Pinocchio.

Typical use::

    from ftic import load_scenario, build
    experiment = build(load_scenario("paper_two_link"))
    result = experiment.run()

``import ftic`` is cheap: the public names below load their modules (Pinocchio, NumPy,
pydantic…) on first access (PEP 562), so ``ftic --help`` and ``import ftic.errors`` stay fast.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ftic import _compat
from ftic.errors import ConfigError, FticError, RobotError, SimulationDiverged

if TYPE_CHECKING:
    from ftic.analysis.metrics import segment_metrics, summary_table
    from ftic.control import Mode, MultiModalController
    from ftic.control.factory import controller_for
    from ftic.outputs.export import load_log
    from ftic.robot import Perturbation, Robot, load_robot
    from ftic.scenario.schema import Scenario, load_scenario
    from ftic.sim.builder import Experiment, build
    from ftic.sim.loop import simulate
    from ftic.sim.result import Result

    __version__: str

#: Each lazily loaded public name, by the module that defines it.
_LAZY = {
    "Mode": "control",
    "MultiModalController": "control",
    "controller_for": "control.factory",
    "Experiment": "sim.builder",
    "build": "sim.builder",
    "Perturbation": "robot",
    "Robot": "robot",
    "load_robot": "robot",
    "Scenario": "scenario.schema",
    "load_scenario": "scenario.schema",
    "load_log": "outputs.export",
    "Result": "sim.result",
    "simulate": "sim.loop",
    "segment_metrics": "analysis.metrics",
    "summary_table": "analysis.metrics",
}

__all__ = [
    "ConfigError",
    "Experiment",
    "FticError",
    "Mode",
    "MultiModalController",
    "Perturbation",
    "Result",
    "Robot",
    "RobotError",
    "Scenario",
    "SimulationDiverged",
    "build",
    "controller_for",
    "load_log",
    "load_robot",
    "load_scenario",
    "segment_metrics",
    "simulate",
    "summary_table",
]


def __getattr__(name: str) -> Any:
    """Load a public name (or a submodule, as ``ftic.robot``) on first access, then keep it."""
    if name == "__version__":
        value: Any = importlib.import_module(".version", __name__).version()
    elif name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    elif not name.startswith("_"):
        try:
            value = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise  # the submodule exists but one of its imports is missing
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


_compat.install()


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | {"__version__"})
