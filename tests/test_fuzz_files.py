"""Property-based fuzzing of the files ftic reads (issue 25): recorded forces (CSV, NPZ), sweep
files, crafted run folders (for ``ftic export``, ``ftic check-gains --from-run``, ``ftic view``)
and URDFs; ``tests/test_fuzz.py`` fuzzes scenarios and ``--set``.

Every outcome must be exit 0, 1 (diverged) or 2 (one ``error:`` line, nothing before it), with
no traceback (``_check_outcome``). Everything goes through ``main()`` in-process, on runs of 20
ticks. Hypothesis is derandomised and bounded by example count, never by time. What is not the
parser's (a sweep's Dask cluster, the viewer's meshcat server) is replaced by a stub that
still checks what it is given, so each example costs milliseconds: about 3,000 examples here,
5,100 with ``tests/test_fuzz.py``. Minimal failing inputs found are ``@example`` cases.
"""

from __future__ import annotations

import contextlib
import copy
import io
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any
from unittest import mock

import numpy as np
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from ftic.cli import main
from ftic.cli import sweep as sweep_cli
from ftic.cli import view as view_cli
from ftic.viz.scene import log_arrays
from test_fuzz import BASES, SETTINGS, _check_outcome, _paths, hostile
from urdf_chains import chain_urdf

FILE_SETTINGS = settings(
    SETTINGS,
    max_examples=100,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
SHORT = ["--no-figures", "--no-replay"]


def _main(args: list[str], said: str | None = None) -> None:
    """``main(args)`` must end as :func:`test_fuzz._check_outcome` says; lines matching the
    regular expression ``said`` (a command's own report on stderr) are allowed on exit 0."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    text = err.getvalue()
    if code == 0 and said is not None:
        text = "".join(line for line in text.splitlines(True) if not re.match(said, line))
    _check_outcome(code, out.getvalue(), text)


@contextlib.contextmanager
def _folder() -> Iterator[Path]:
    with tempfile.TemporaryDirectory() as tmp:
        yield Path(tmp)


def _scenario(folder: Path, force: Any) -> Path:
    data = copy.deepcopy(BASES["paper_two_link"])
    data["timeline"][0]["force"] = force
    path = folder / "s.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True), encoding="utf-8")
    return path


def _run(scenario: Path, *extra: str) -> None:
    _main(["run", str(scenario), "--out", str(scenario.parent / "out"), *SHORT, *extra])


# --------------------------------------------------------------------------- recorded CSV

CSV = "t,fx,fy,fz\n0,0,0,0\n0.01,1.5,0,-2\n0.02,2,1e-3,0\n0.05,0,0,0\n"
_pieces = st.one_of(
    st.text(max_size=6),
    st.sampled_from(
        [
            ",",
            "\n",
            "\r\n",
            "\r",
            "\u2028",
            "\x0c",
            "#",
            "_",
            "1_000",
            "\u0663",
            "\uff11",
            "nan",
            "inf",
            "-inf",
            "1e400",
            "1e-400",
            "9" * 400,
            "\x00",
            "\ufeff",
            " ",
            '"1"',
            "0x10",
            "t",
            "fx",
            "-0",
            "+.5",
            "5.",
            "e5",
            "1e",
            "--1",
        ]
    ),
)
_edit = st.tuples(st.integers(0, 10**4), st.sampled_from(["insert", "replace", "delete"]), _pieces)
_csv_specs = st.sampled_from(
    [
        {},
        {"interpolation": "hold"},
        {"interpolation": "cubic"},
        {"outside": "hold"},
        {"header": False, "time": 0, "columns": [1, 2, 3]},
        {"columns": ["fx", "fx", "fz"]},
        {"columns": "fx"},
        {"time": "fx"},
    ]
)


def _edited(text: str, edits: list[tuple[int, str, str]]) -> str:
    for position, action, piece in edits:
        i = position % (len(text) + 1)
        if action == "insert":
            text = text[:i] + piece + text[i:]
        elif action == "replace":
            text = text[:i] + piece + text[i + len(piece) :]
        else:
            text = text[:i] + text[i + len(piece) + 1 :]
    return text


@settings(FILE_SETTINGS, max_examples=1200)
@given(edits=st.lists(_edit, max_size=4), spec=_csv_specs, key=st.sampled_from(["", "path"]))
@example(edits=[], spec={}, key="")
@example(edits=[(20, "insert", "1_000")], spec={}, key="")
@example(edits=[(11, "insert", "\u2028")], spec={}, key="")
def test_fuzzed_csv_recordings(edits: list, spec: dict, key: str) -> None:
    text = _edited(CSV, edits)
    with _folder() as folder:
        (folder / "f.csv").write_bytes(text.encode("utf-8", "surrogatepass"))
        force = {"file": {"path": "f.csv", "columns": ["fx", "fy", "fz"], **spec}}
        if key:  # a path that is not a file: the folder itself
            force["file"]["path"] = "."
        _run(_scenario(folder, force))


# --------------------------------------------------------------------------- recorded NPZ

_dtypes = st.sampled_from(
    ["<f8", ">f8", "<f4", "<f2", "<i8", "|u1", "|b1", "<c16", "<U3", "<M8[s]", "<m8[s]", "|V8"]
)
_shapes = st.sampled_from([(4,), (4, 3), (0,), (1,), (4, 1), (3, 4), (4, 3, 1), (), (5,), (2,)])


@st.composite
def _arrays(draw: Any) -> np.ndarray:
    dtype, shape = np.dtype(draw(_dtypes)), draw(_shapes)
    size = int(np.prod(shape))
    values = draw(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=size,
                           max_size=size))  # fmt: skip
    raw = np.array(values, dtype=float).reshape(shape)
    with np.errstate(all="ignore"):  # float16 overflows, as a file may
        if dtype.kind in "fc":
            return raw.astype(dtype)
        if dtype.kind in "iub":
            return np.nan_to_num(raw, posinf=0, neginf=0).clip(-100, 100).astype(dtype)
    return np.zeros(shape, dtype=dtype)


GOOD_T = np.array([0.0, 0.01, 0.02, 0.05])
GOOD_F = np.array([[0.0, 0, 0], [1.5, 0, -2], [2, 1e-3, 0], [0, 0, 0]])


@settings(FILE_SETTINGS, max_examples=500)
@given(
    t=st.one_of(st.just(GOOD_T), _arrays()),
    f=st.one_of(st.just(GOOD_F), _arrays()),
    corrupt=st.one_of(st.none(), st.tuples(st.integers(0, 10**5), st.integers(0, 255))),
    cut=st.one_of(st.none(), st.integers(0, 10**5)),
    columns=st.sampled_from(["f", ["f"], ["f", "f", "f"], "t", "missing"]),
)
@example(t=GOOD_T, f=GOOD_F, corrupt=None, cut=None, columns="f")
# found by this test: "zip file version 6.4" in the central directory (NotImplementedError)
@example(t=GOOD_T, f=GOOD_F, corrupt=(500, 64), cut=None, columns="f")
def test_fuzzed_npz_recordings(t: Any, f: Any, corrupt: Any, cut: Any, columns: Any) -> None:
    buffer = io.BytesIO()
    np.savez(buffer, t=t, f=f)
    data = bytearray(buffer.getvalue())
    if corrupt is not None:
        data[corrupt[0] % len(data)] = corrupt[1]
    if cut is not None:
        data = data[: cut % (len(data) + 1)]
    with _folder() as folder:
        (folder / "f.npz").write_bytes(bytes(data))
        _run(_scenario(folder, {"file": {"path": "f.npz", "time": "t", "columns": columns}}))


# --------------------------------------------------------------------------- sweep files

SWEEP = {
    "description": "fuzz",
    "base": "paper_two_link",
    "set": {"sim.duration": 0.02, "sim.max_work": 2000},
    "grid": {"controller.aim.k": [2.0]},
    "random": {"samples": 2, "seed": 0, "draw": {"seed": {"integers": [0, 10]}}},
}


def _stub_run_sweep(sweep: Any, pts: list, out: Path, **kwargs: Any) -> Any:
    """The points as a sweep would get them, without a cluster."""
    assert isinstance(pts, list)
    return SimpleNamespace(total=len(pts), skipped=0, ok=0, diverged=0, error=0, elapsed=0.0,
                           workers=0)  # fmt: skip


def _few_points(real: Any) -> Any:
    def points(sweep: Any, on_point: Any = None) -> list:
        if sweep.size > 2:  # validating is 28 ms a point: the file's parser is the target here
            return []
        return real(sweep, on_point)

    return points


@settings(FILE_SETTINGS, max_examples=400)
@given(
    choice=st.integers(0, 10**6),
    action=st.sampled_from(["replace", "replace", "delete", "extra"]),
    value=st.one_of(
        hostile,
        st.sampled_from(
            [
                {"uniform": [-1e308, 1e308]},
                {"uniform": [1, 0]},
                {"integers": [0, 10**30]},
                {"choice": []},
                {"normal": [0, -1]},
                {"zip": {}},
                [[]],
                10**12,
                "../../etc",
                {"a": {"b": {"c": {}}}},
                "=HYPERLINK(1)",
            ]
        ),
    ),
)
@example(choice=0, action="replace", value=True)
def test_fuzzed_sweep_files(choice: int, action: str, value: Any) -> None:
    data = copy.deepcopy(SWEEP)
    paths = _paths(data)
    path = paths[choice % len(paths)]
    node: Any = data
    for part in path[:-1]:
        node = node[part]
    if action == "delete":
        del node[path[-1]]
    elif action == "extra" and isinstance(node, dict):
        node[f"{path[-1]}_extra"] = value
    else:
        node[path[-1]] = value
    try:
        text = yaml.safe_dump(data, allow_unicode=True)
    except (yaml.YAMLError, UnicodeEncodeError):
        return
    with _folder() as folder:
        file = folder / "sweep.yaml"
        try:
            file.write_text(text, encoding="utf-8")
        except UnicodeEncodeError:
            return
        with (
            mock.patch.object(sweep_cli, "run_sweep", _stub_run_sweep),
            mock.patch.object(sweep_cli, "points", _few_points(sweep_cli.points)),
        ):
            _main(
                ["sweep", str(file), "--out", str(folder / "out"), "--no-figure"],
                said=r".*: \d+ points validated in ",
            )


# --------------------------------------------------------------------------- run folders

_RUN: dict[str, Any] = {}


def _good_run() -> tuple[dict[str, np.ndarray], str]:
    """The log and scenario.yaml of a 20-tick paper run (made once)."""
    if not _RUN:
        with _folder() as folder:
            out = folder / "run"
            args = ["run", "paper_two_link", "--out", str(out), *SHORT]
            with (
                contextlib.redirect_stderr(io.StringIO()),
                contextlib.redirect_stdout(io.StringIO()),
            ):
                assert main([*args, "--set", "sim.duration=0.02"]) == 0
            with np.load(out / "log.npz") as z:
                _RUN["log"] = {k: z[k] for k in z.files}
            _RUN["scenario"] = (out / "scenario.yaml").read_text(encoding="utf-8")
    return _RUN["log"], _RUN["scenario"]


class _Viewer:
    def close(self) -> None:
        pass


def _stub_replay_live(robot: Any, log: Any, *args: Any, **kwargs: Any) -> _Viewer:
    """What the live viewer checks of a log, without a meshcat server."""
    log_arrays(robot, log)
    return _Viewer()


@settings(FILE_SETTINGS, max_examples=300)
@given(
    key=st.integers(0, 100),
    action=st.sampled_from(["replace", "replace", "delete", "extra"]),
    value=st.one_of(_arrays(), st.just(np.array(["a", "b"])), st.just(np.zeros((10**3, 0)))),
    scenario_edit=st.one_of(st.none(), st.tuples(st.integers(0, 10**4), _pieces)),
    corrupt=st.one_of(
        st.none(),
        st.tuples(st.sampled_from(["any", "central"]), st.integers(0, 10**5), st.integers(0, 255)),
    ),
)
@example(key=0, action="replace", value=np.zeros(()), scenario_edit=None, corrupt=None)
# found by test_fuzzed_npz_recordings: "zip file version 6.4" (NotImplementedError) in read_log
@example(key=0, action="extra", value=np.zeros(()), scenario_edit=None, corrupt=("central", 6, 64))
def test_fuzzed_run_folders(
    key: int, action: str, value: Any, scenario_edit: Any, corrupt: Any
) -> None:
    """Each crafted folder goes through export, check-gains --from-run and view."""
    log, scenario = _good_run()
    log = dict(log)
    name = sorted(log)[key % len(log)]
    if action == "delete":
        del log[name]
    elif action == "extra":
        log[f"{name}_extra"] = value
    else:
        log[name] = value
    if scenario_edit is not None:
        scenario = _edited(scenario, [(scenario_edit[0], "insert", scenario_edit[1])])
    with _folder() as folder:
        run = folder / "run"
        run.mkdir()
        np.savez(run / "log.npz", **log)
        if corrupt is not None:  # a byte of the archive, or of its central directory
            data = bytearray((run / "log.npz").read_bytes())
            start = data.find(b"PK\x01\x02") if corrupt[0] == "central" else 0
            data[(start + corrupt[1]) % len(data)] = corrupt[2]
            (run / "log.npz").write_bytes(bytes(data))
        (run / "scenario.yaml").write_bytes(scenario.encode("utf-8", "surrogatepass"))
        _main(["export", str(run), "--out", str(folder / "log.csv")], said="wrote ")
        _main(["check-gains", str(run / "scenario.yaml"), "--from-run", str(run)])
        with (
            mock.patch.object(view_cli, "spawn_server", lambda: None),
            mock.patch.object(view_cli, "replay_live", _stub_replay_live),
            mock.patch.object(view_cli, "wait_then_close", lambda viewer: None),
        ):
            _main(["view", str(run), "--no-wait"])


# --------------------------------------------------------------------------- URDFs

URDF = chain_urdf(["revolute", "revolute"]).replace(
    '<link name="link1">',
    '<link name="link1"><visual><origin xyz="0.1 0 0"/><geometry><box size="0.1 0.1 0.1"/>'
    '</geometry><material name="m"><color rgba="1 0 0 1"/></material></visual>',
)
_urdf_pieces = st.one_of(
    _pieces,
    st.sampled_from(
        [
            '"',
            "<",
            ">",
            "/>",
            "</joint>",
            '<mimic joint="j0"/>',
            '<mimic joint="j1"/>',
            '<mimic joint="x"/>',
            "1e308",
            "-1",
            "nan",
            "\x1b",
            "\x9b",
            "&amp;",
            "&x;",
            '<!DOCTYPE r [<!ENTITY x "y">]>',
            'type="continuous"',
            'type="floating"',
            'type="fixed"',
            'lower="1" upper="-1"',
            '<mesh filename="/etc/passwd"/>',
            '<mesh filename="package://x/y.stl" scale="1e308 1 1"/>',
            "<inertial/>",
            '<mass value="-1"/>',
            'name="link0"',
            'link="nowhere"',
            "<link/>",
            "<robot>",
        ]
    ),
)


@settings(FILE_SETTINGS, max_examples=600)
@given(edits=st.lists(st.tuples(st.integers(0, 10**5), st.sampled_from(["insert", "replace",
                                                                        "delete"]),
                                _urdf_pieces), max_size=3))  # fmt: skip
@example(edits=[])
@example(edits=[(400, "insert", "\x1b")])
# issue 25's hostile URDFs, as edits of URDF (each a traceback before): an ESC in joint j1's
# name, a box of 1e308, lower > upper, a mimic of itself
@example(edits=[(801, "insert", "\x1b")])
@example(edits=[(546, "replace", "1e308")])
@example(edits=[(374, "replace", 'lower="1" upper="-1"')])
@example(edits=[(984, "insert", '<mimic joint="j1"/>')])
# found by this test (random seed): a zero axis made M(q) singular, numpy's LinAlgError
@example(edits=[(358, "replace", "0")])
def test_fuzzed_urdfs(edits: list) -> None:
    text = _edited(URDF, edits)
    with _folder() as folder:
        urdf = folder / "arm.urdf"
        urdf.write_bytes(text.encode("utf-8", "surrogatepass"))
        _main(["run", "generic_arm", "--robot", str(urdf), "--out", str(folder / "out"),
               "--set", "sim.duration=0.02", "--set", "sim.max_work=2000", *SHORT])  # fmt: skip


def test_the_fuzzed_files_total_at_least_5000_examples() -> None:
    """Issue 25's bar: at least 5,000 examples in CI, with ``tests/test_fuzz.py``'s."""
    import test_fuzz

    tests = [
        test_fuzzed_csv_recordings,
        test_fuzzed_npz_recordings,
        test_fuzzed_sweep_files,
        test_fuzzed_run_folders,
        test_fuzzed_urdfs,
        test_fuzz.test_mutated_scenarios,
        test_fuzz.test_hostile_overrides,
    ]
    total = sum(t._hypothesis_internal_use_settings.max_examples for t in tests)
    assert total >= 5000, total
