"""Property-based fuzzing of ``ftic run``: mutated scenarios and hostile ``--set`` values.

Every outcome must be exit 0 (done), 1 (diverged) or 2 (refused), with no traceback, and for
1 and 2 a single ``error:`` line on stderr with nothing before it. The run goes through
``main()`` in-process. Hypothesis is derandomised and bounded by example count, never by time,
so CI sees the same examples every time; minimal failing examples it found are kept as
``@example`` regression cases.

To keep each example cheap, the base scenarios are cut to 20 ticks and ``sim.max_work`` is
lowered: a mutation that asks for a long run is refused by the cap (exit 2), itself checked.
"""

from __future__ import annotations

import contextlib
import copy
import io
import tempfile
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from ftic.cli import main
from ftic.resources import shipped_configs

FAST = ("paper_two_link", "force_triggered_stop")
BASES: dict[str, dict[str, Any]] = {}
for _name in FAST:
    _path = shipped_configs()[_name]
    _data = yaml.safe_load(_path.read_text(encoding="utf-8"))
    for _key in ("urdf",):
        _data["robot"][_key] = str((_path.parent / _data["robot"][_key]).resolve())
    _nominal = _data["robot"].get("nominal", {})
    if "urdf" in _nominal:
        _nominal["urdf"] = str((_path.parent / _nominal["urdf"]).resolve())
    _data.setdefault("sim", {}).update(duration=0.02, max_work=2_000)
    BASES[_name] = _data

SETTINGS = settings(
    max_examples=1500,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# Values that have broken parsers before: wrong types, extremes, odd strings.
hostile = st.one_of(
    st.booleans(),
    st.none(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from([0, -1, 1, 2**63, -(2**63), 10**400]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e-308, 1e308, -0.0, 5e-324, 1e-12, 1e9]),
    st.text(max_size=12),
    st.sampled_from(["", "2", "nan", "inf", "\x00", "\udcff", "a\nb", "../x", "x" * 300, "ü"]),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=8),
    st.lists(st.booleans(), max_size=3),
    st.dictionaries(st.text(max_size=6), st.integers(), max_size=3),
    st.sampled_from(
        [
            {"sin": {"period": 1e-308}},
            {"sin": {"amplitude": 1e300, "omega": 1e300}},
            {"exp": {"rate": 1e3}},
            {"poly": {"coefficients": []}},
            {"piecewise": [{"until": 1.0, "signal": 0.0}]},
            {"stack": []},
            {"sum": [[1, 2], [1, 2, 3]]},
            [[1.0, 2.0], [3.0, 4.0]],
            {"joint1": 1.0},
        ]
    ),
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path of a nested structure (dict keys and list indices)."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _apply(data: dict[str, Any], path: tuple[Any, ...], action: str, value: Any) -> None:
    node: Any = data
    for part in path[:-1]:
        node = node[part]
    last = path[-1]
    if action == "delete":
        del node[last]
    elif action == "extra" and isinstance(node, dict):
        node[f"{last}_extra"] = value
    else:
        node[last] = value


def _check_outcome(code: int, out: str, err: str) -> None:
    assert code in (0, 1, 2), (code, err)
    assert "Traceback" not in err, err
    lines = err.splitlines()
    if code == 0:
        assert all(line.startswith(("warning: ", "replaced the previous")) for line in lines), err
    else:
        assert len(lines) == 1, err
        assert lines[0].startswith("error: "), err
        assert len(lines[0]) < 2000, lines[0]


def _run(args: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        full = [*args, "--out", str(Path(tmp) / "out"), "--no-figures", "--no-replay"]
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(full)
        _check_outcome(code, out.getvalue(), err.getvalue())


@SETTINGS
@given(
    base=st.sampled_from(FAST),
    choice=st.integers(min_value=0, max_value=10**6),
    action=st.sampled_from(["replace", "replace", "replace", "delete", "extra"]),
    value=hostile,
)
@example(base="paper_two_link", choice=0, action="replace", value=True)
@example(base="force_triggered_stop", choice=5328, action="replace", value=1.3407807929942597e154)
@example(base="paper_two_link", choice=324, action="replace", value=9.977511904722606e152)
def test_mutated_scenarios(base: str, choice: int, action: str, value: Any) -> None:
    data = copy.deepcopy(BASES[base])
    paths = _paths(data)
    _apply(data, paths[choice % len(paths)], action, value)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.yaml"
        try:
            text = yaml.safe_dump(data, allow_unicode=True)
        except (yaml.YAMLError, UnicodeEncodeError):  # values YAML itself cannot write
            return
        try:
            path.write_text(text, encoding="utf-8", errors="surrogateescape")
        except UnicodeEncodeError:
            return
        _run(["run", str(path)])


def _as_yaml(value: Any) -> str:
    if isinstance(value, str):
        return value
    try:
        return yaml.safe_dump(value, default_flow_style=True).strip()
    except (yaml.YAMLError, UnicodeEncodeError):
        return "x"


_keys = st.one_of(
    st.sampled_from([".".join(map(str, p)) for p in _paths(BASES["paper_two_link"])]),
    st.text(alphabet="abcdeimnrst._0123456789²", min_size=1, max_size=20),
)
_raw = st.one_of(
    st.text(max_size=20),
    st.sampled_from(
        [
            "[1",
            "{a: 1, a: 2}",
            "&x [*x]",
            "!!python/object:os.system",
            "true",
            "1e-3",
            "~",
            "[]",
            "{}",
            "9" * 5000,
            "'2'",
            "[.nan, .inf]",
            "-1",
            "1e400",
        ]
    ),
    hostile.map(_as_yaml),
)


@settings(SETTINGS, max_examples=600)
@given(key=_keys, raw=_raw)
@example(key="initial.q.²", raw="1")
@example(key="controller.aim", raw='{"\\r"}')
@example(key="str", raw="")
@example(key="timeline.0.end", raw="9" * 5000)
def test_hostile_overrides(key: str, raw: str) -> None:
    short = ["--set", "sim.duration=0.02", "--set", "sim.max_work=2000"]
    _run(["run", *short, "--set", f"{key}={raw}"])
