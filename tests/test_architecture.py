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
    "ftic.dynamics",
    "ftic.control.multimodal",
    "ftic.control.baseline_controller",
    "ftic.viz",
)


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
