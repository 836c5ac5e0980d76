"""Start-up stays cheap: ``import ftic`` and ``ftic --help`` load no heavy module.

Not a timing test (speed is measured in ``benchmarks/``): each check runs in a fresh
interpreter and looks at ``sys.modules``.
"""

from __future__ import annotations

import importlib.metadata

import pytest

import ftic
from fresh import fresh

#: Modules that cost tens to hundreds of milliseconds to import.
HEAVY = ("pinocchio", "pydantic", "matplotlib", "meshcat", "numpy", "cvxpy", "scipy")


def _fresh(code: str) -> dict[str, object]:
    """Run ``code`` in a new interpreter; it binds ``out`` (JSON), printed on stdout."""
    result = fresh(code)
    assert isinstance(result, dict)
    return result


def _loaded(prefixes: tuple[str, ...]) -> str:
    """Python source: the loaded modules among ``prefixes`` (top-level names)."""
    return f"sorted({{m.split('.')[0] for m in sys.modules}} & set({list(prefixes)!r}))"


def test_import_ftic_loads_no_heavy_module() -> None:
    out = _fresh(f"import ftic\nout = {{'heavy': {_loaded(HEAVY)}}}")
    assert out["heavy"] == []


@pytest.mark.parametrize(
    "argv",
    [
        ["--help"],
        ["run", "--help"],
        ["view", "--help"],
        ["robots", "--help"],
        [],  # usage error: no command
        ["run", "--no-such-option"],
        ["no-such-command"],
    ],
)
def test_cli_help_and_usage_errors_load_no_heavy_module(argv: list[str]) -> None:
    code = (
        "import contextlib, io\n"
        "from ftic.cli import main\n"
        "sink = io.StringIO()\n"
        "with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):\n"
        "    try:\n"
        f"        code = main({argv!r})\n"
        "    except SystemExit as exc:\n"
        "        code = exc.code\n"
        f"out = {{'code': code, 'heavy': {_loaded((*HEAVY, 'yaml'))}}}"
    )
    out = _fresh(code)
    assert out["code"] == (0 if "--help" in argv else 2)
    assert out["heavy"] == []


def test_public_names_resolve_on_first_access() -> None:
    out = _fresh(
        "import ftic\n"
        "before = sorted(n for n in ftic.__all__ if n in vars(ftic))\n"
        "from ftic import build, load_scenario\n"
        "from ftic.sim.builder import build as b\n"
        "from ftic.scenario import load_scenario as ls\n"
        "out = {'same': build is b and load_scenario is ls, 'before': before,\n"
        "       'all': all(getattr(ftic, n) is not None for n in ftic.__all__),\n"
        "       'dir': sorted(set(ftic.__all__) - set(dir(ftic)))}"
    )
    assert out["same"] is True
    assert out["all"] is True
    assert out["dir"] == []  # dir(ftic) lists every public name, loaded or not
    # only the cheap exceptions are bound before first access
    assert out["before"] == ["ConfigError", "FticError", "RobotError", "SimulationDiverged"]


def test_public_names_are_the_defining_modules_objects() -> None:
    from ftic.analysis.metrics import segment_metrics, summary_table
    from ftic.control import Mode, MultiModalController
    from ftic.robot import Perturbation, Robot, load_robot
    from ftic.scenario.schema import Scenario, load_scenario
    from ftic.sim.builder import Experiment, build
    from ftic.sim.loop import simulate
    from ftic.sim.result import Result

    expected = {
        "Mode": Mode,
        "MultiModalController": MultiModalController,
        "Experiment": Experiment,
        "build": build,
        "Perturbation": Perturbation,
        "Robot": Robot,
        "load_robot": load_robot,
        "Scenario": Scenario,
        "load_scenario": load_scenario,
        "Result": Result,
        "simulate": simulate,
        "segment_metrics": segment_metrics,
        "summary_table": summary_table,
    }
    for name, obj in expected.items():
        assert getattr(ftic, name) is obj, name
    assert set(expected) <= set(ftic.__all__)
    assert set(ftic.__all__) <= set(dir(ftic))


def test_submodules_and_unknown_names() -> None:
    out = _fresh(
        "import ftic\n"
        "robot = ftic.robot.__name__\n"
        "try:\n"
        "    ftic.no_such_name\n"
        "    missing = 'no error'\n"
        "except AttributeError as exc:\n"
        "    missing = str(exc)\n"
        "out = {'robot': robot, 'missing': missing, 'has': hasattr(ftic, 'no_such_name')}"
    )
    assert out["robot"] == "ftic.robot"
    assert out["missing"] == "module 'ftic' has no attribute 'no_such_name'"
    assert out["has"] is False


def test_version_comes_from_package_metadata() -> None:
    assert ftic.__version__ == importlib.metadata.version("ftic")
    assert "__version__" in dir(ftic)
