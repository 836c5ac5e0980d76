"""The house rules of the package's shape, read from the source (AST, nothing imported)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "src" / "ftic"
#: The modules (and packages) that call Pinocchio: the robot's loading (the ftic.robot
#: package), the plant and the interaction Jacobian, the torque composition (the paper's
#: controller and the baselines), the viewer.
PINOCCHIO = (
    "ftic.robot",
    "ftic.sim.plant",
    "ftic.control.multimodal",
    "ftic.control.baseline_controller",
    "ftic.viz.scene",
)
#: The stages a run flows through, in order: a module may import its own stage and the stages
#: ranked below it, never one above, nor a peer of the same rank (scenario and robot know
#: nothing of each other). Rank 0 is the shared infrastructure, which imports no stage.
RANK = {
    "infra": 0,
    "scenario": 1,
    "robot": 1,
    "control": 2,
    "sim": 3,
    "analysis": 4,
    "viz": 5,
    "outputs": 6,
    "study": 7,
    "cli": 8,
    "ftic": 9,  # the package's own __init__: the public names
}
#: The top-level modules: small shared infrastructure.
INFRA = ("errors", "files", "jit", "resources", "version", "_compat")
#: The imports of ftic's own code inside a function, each with its reason.
DEFERRED = {
    ("ftic.cli.run", "main"): "the output worker is forked before Pinocchio and numba load",
}


def _allowed(name: str) -> bool:
    return any(name == p or name.startswith(p + ".") for p in PINOCCHIO)


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = ("ftic", *path.relative_to(ROOT).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> tuple[set[str], bool]:
    """The ftic modules ``name`` imports (anywhere in the file), and whether it imports
    Pinocchio."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found, pinocchio = set(), False
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                pinocchio |= alias.name.split(".")[0] == "pinocchio"
                found |= {alias.name} & modules.keys()
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                base = node.module or ""
                pinocchio |= base.split(".")[0] == "pinocchio"
            else:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            found |= {base} & modules.keys()
            found |= {f"{base}.{a.name}" for a in node.names} & modules.keys()
    return found - {name}, pinocchio


def _graph() -> tuple[dict[str, set[str]], set[str]]:
    modules = _modules()
    edges, users = {}, set()
    for name, path in modules.items():
        edges[name], uses = _imports(name, path, modules)
        if uses:
            users.add(name)
    return edges, users


def _cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}

    def visit(node: str, stack: list[str]) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges[node]):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if not state.get(nxt) and (found := visit(nxt, stack)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if not state.get(node) and (found := visit(node, [])):
            return found
    return None


def test_no_module_imports_back_into_a_cycle():
    # counting imports inside functions too: a lazy import is still a dependency
    edges, _ = _graph()
    assert _cycle(edges) is None, " → ".join(_cycle(edges) or [])


def test_only_the_robot_the_dynamics_the_torque_composition_and_the_viewer_call_pinocchio():
    _, users = _graph()
    assert sorted(u for u in users if not _allowed(u)) == []
    assert all(any(_allowed(u) and u.startswith(p) for u in users) for p in PINOCCHIO)


def test_the_checks_see_a_cycle_and_a_pinocchio_import(tmp_path):
    # the two checks above can fail: a made-up graph with a cycle, and a made-up module
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None
    probe = tmp_path / "x.py"
    probe.write_text("import pinocchio as pin\nfrom . import y\nfrom .z import w\n")
    modules = {"ftic.x": probe, "ftic.y": probe, "ftic.z": probe}
    found, pinocchio = _imports("ftic.x", probe, modules)
    assert pinocchio and found == {"ftic.y", "ftic.z"}


def _stage(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "ftic"
    if parts[1] in INFRA:
        return "infra"
    return parts[1]


def test_every_module_sits_in_a_stage_or_is_infrastructure():
    top = sorted(p.stem for p in ROOT.glob("*.py") if p.name not in ("__init__.py", "__main__.py"))
    assert top == sorted(INFRA)
    assert len(top) <= 8
    stages = sorted(p.name for p in ROOT.iterdir() if p.is_dir() and p.name != "__pycache__")
    assert stages == sorted(s for s in RANK if s not in ("infra", "ftic"))


def _upward(edges: dict[str, set[str]]) -> list[str]:
    bad = []
    for a, targets in edges.items():
        for b in targets:
            sa, sb = _stage(a), _stage(b)
            if sa != sb and not RANK[sb] < RANK[sa]:
                bad.append(f"{a} ({sa}) imports {b} ({sb})")
    return sorted(bad)


def test_imports_run_down_the_stages_only():
    edges, _ = _graph()
    assert _upward(edges) == []


def test_the_stage_check_sees_an_upward_and_a_sideways_import():
    assert _upward({"ftic.control.modes": {"ftic.sim.plant"}}) == [
        "ftic.control.modes (control) imports ftic.sim.plant (sim)"
    ]
    assert _upward({"ftic.robot.model": {"ftic.scenario.signals"}}) != []
    assert _upward({"ftic.errors": {"ftic.robot.model"}}) != []
    assert _upward({"ftic.sim.plant": {"ftic.robot.model", "ftic.errors", "ftic.sim.loop"}}) == []


def _deferred(path: Path, name: str) -> set[tuple[str, str]]:
    """(module, function) of each import of ftic's own code inside a function of ``path``."""
    found = set()
    for f in ast.walk(ast.parse(path.read_text())):
        if isinstance(f, ast.FunctionDef | ast.AsyncFunctionDef):
            for node in ast.walk(f):
                if isinstance(node, ast.ImportFrom) and (
                    node.level or (node.module or "").split(".")[0] == "ftic"
                ):
                    found.add((name, f.name))
                if isinstance(node, ast.Import) and any(
                    a.name.split(".")[0] == "ftic" for a in node.names
                ):
                    found.add((name, f.name))
    return found


def test_imports_of_ftic_inside_functions_are_few_and_each_has_its_reason():
    found: set[tuple[str, str]] = set()
    for name, path in _modules().items():
        found |= _deferred(path, name)
    assert found == set(DEFERRED)
    assert len(DEFERRED) <= 10


def test_the_deferred_check_sees_an_import_in_a_function(tmp_path):
    probe = tmp_path / "x.py"
    probe.write_text("def f():\n    from ftic.sim import loop\n\ndef g():\n    import numpy\n")
    assert _deferred(probe, "ftic.x") == {("ftic.x", "f")}


#: A function longer than this says why in its docstring ("Long by design: …").
MAX_LINES = 80


def _long(path: Path) -> list[str]:
    out = []
    for f in ast.walk(ast.parse(path.read_text())):
        if isinstance(f, ast.FunctionDef | ast.AsyncFunctionDef):
            lines = f.end_lineno - f.lineno + 1  # type: ignore[operator]
            if lines > MAX_LINES and "Long by design" not in (ast.get_docstring(f) or ""):
                out.append(f"{path.name}:{f.name} ({lines} lines)")
    return out


def test_no_function_is_long_without_its_reason(tmp_path):
    assert [x for path in ROOT.rglob("*.py") for x in _long(path)] == []
    probe = tmp_path / "x.py"
    probe.write_text("def f():\n" + "    x = 1\n" * MAX_LINES)
    assert _long(probe) == ["x.py:f (81 lines)"]


def test_the_builder_reads_as_a_short_list():
    tree = ast.parse((ROOT / "sim" / "builder.py").read_text())
    build = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "build")
    assert build.end_lineno - build.lineno + 1 <= 60  # type: ignore[operator]


def test_the_tests_mirror_the_package():
    tests = Path(__file__).resolve().parent
    folders = {p.name for p in tests.iterdir() if p.is_dir() and p.name != "__pycache__"}
    assert folders <= set(RANK) - {"infra", "ftic"}, folders
    for folder in folders:
        for test in (tests / folder).glob("test_*.py"):
            assert (ROOT / folder).is_dir(), test
