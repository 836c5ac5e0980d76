"""Hostile URDFs (issue 25, item 7): each is one ``error:`` line with exit 2 from ``ftic run``,
and a :class:`~ftic.errors.RobotError` from :func:`ftic.robot.load_robot`, before any
simulation: no run folder, no ``.partial`` folder is left."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from ftic.cli import main
from ftic.errors import RobotError
from ftic.robot.loading import default_locks, load_robot
from urdf_chains import chain_urdf

BASE = chain_urdf(["revolute"] * 2)
THREE = chain_urdf(["revolute"] * 3)
LAST_JOINT_END = '<dynamics damping="0.0"/>\n  </joint>\n  <link name="tool"/>'


def _visual(shape: str, origin: str = "") -> str:
    return BASE.replace(
        '<link name="link1">',
        f'<link name="link1"><visual>{origin}<geometry>{shape}</geometry></visual>',
    )


def _mimic_last(text: str, leader: str) -> str:
    return text.replace(
        LAST_JOINT_END,
        f'<dynamics damping="0.0"/><mimic joint="{leader}"/>\n  </joint>\n  <link name="tool"/>',
    )


def _cycle() -> str:
    """j1 mimics j2 and j2 mimics j1."""
    parts = THREE.split('<dynamics damping="0.0"/>')
    assert len(parts) == 4
    return (
        parts[0]
        + '<dynamics damping="0.0"/>'
        + parts[1]
        + '<dynamics damping="0.0"/><mimic joint="j2"/>'
        + parts[2]
        + '<dynamics damping="0.0"/><mimic joint="j1"/>'
        + parts[3]
    )


CASES = {
    "esc in a joint name": (
        BASE.replace('name="j1"', 'name="j\x1b[31m1"'),
        r"control character U\+001B at line \d+, column \d+",
    ),
    "esc in a link name": (
        BASE.replace('"link1"', '"li\x1bnk1"'),
        r"control character U\+001B at line",
    ),
    "C1 control in a joint name": (
        BASE.replace('name="j1"', 'name="j\x9b1"'),
        r"joint 'j\\x9b1' of URDF .* control character U\+009B in its name",
    ),
    "DEL in a robot name": (
        BASE.replace('<robot name="chain">', '<robot name="ch\x7fain">'),
        r"robot 'ch\\x7fain' of URDF .* control character U\+007F",
    ),
    "box of 1e308": (
        _visual('<box size="1e308 1 1"/>'),
        r"link 'link1' of URDF .* visual <box> size of '1e308 1 1': expected 3 finite numbers",
    ),
    "sphere of 1e308": (_visual('<sphere radius="1e308"/>'), r"visual <sphere> radius of"),
    "cylinder of length nan": (
        _visual('<cylinder radius="0.1" length="nan"/>'),
        r"length \[nan\] is not a valid float",
    ),
    "negative box": (_visual('<box size="-1 1 1"/>'), r"visual <box> size of '-1 1 1'"),
    "mesh scale of 1e308": (
        _visual('<mesh filename="m.stl" scale="1e308 1 1"/>'),
        r"visual <mesh> scale of '1e308 1 1'",
    ),
    "visual offset of 1e308": (
        _visual('<box size="1 1 1"/>', '<origin xyz="1e308 0 0"/>'),
        r"visual <origin> xyz of '1e308 0 0'",
    ),
    "lower above upper": (
        BASE.replace('lower="-3.14" upper="3.14"', 'lower="1" upper="-1"', 1),
        r"joint 'j0' of URDF .* limits lower 1 > upper -1: expected lower ≤ upper",
    ),
    "zero axis": (
        BASE.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', 1),
        r"joint 'j0' of URDF .* has the axis \[0, 0, 0\] .*: expected a direction",
    ),
    "axis without xyz": (
        BASE.replace('<axis xyz="0 0 1"/>', "<axis/>", 1),
        r"joint 'j0' of URDF .* has the axis \[0, 0, 0\]",
    ),
    "mimic of itself": (_mimic_last(BASE, "j1"), r"joint 'j1' of URDF .* mimics itself"),
    "mimic cycle": (_cycle(), r"make a cycle: 'j1' → 'j2' → 'j1'"),
    "unknown mimic leader": (
        _mimic_last(BASE, "nope"),
        r"joint 'j1' of chain mimics joint 'nope' .* not a moving joint of chain",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_hostile_urdf_is_one_error_line_before_any_simulation(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, message = CASES[case]
    urdf = tmp_path / "hostile.urdf"
    urdf.write_text(text, encoding="utf-8")
    with pytest.raises(RobotError, match=message):
        load_robot(str(urdf))
    out = tmp_path / "out"
    assert main(["run", "generic_arm", "--robot", str(urdf), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: robot: "), lines
    assert str(urdf) in lines[0] or "of chain" in lines[0]
    assert lines[0].isprintable()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hostile.urdf"]  # no run, no .partial


def test_hostile_nominal_urdf_is_refused(tmp_path: Path) -> None:
    good, bad = tmp_path / "good.urdf", tmp_path / "nominal.urdf"
    good.write_text(BASE)
    bad.write_text(BASE.replace('lower="-3.14" upper="3.14"', 'lower="1" upper="-1"', 1))
    with pytest.raises(RobotError, match=r"nominal.urdf' has the limits lower 1 > upper -1"):
        load_robot(str(good), nominal=str(bad))


def test_default_locks_refuse_a_mimic_cycle(tmp_path: Path) -> None:
    urdf = tmp_path / "cycle.urdf"
    urdf.write_text(_cycle())
    with pytest.raises(RobotError, match="make a cycle"):
        default_locks(str(urdf))


def test_what_is_valid_still_loads(tmp_path: Path) -> None:
    """A mirrored mesh (negative scale), equal limits and a follower of an unknown leader that
    the scenario locks load; so does a finger whose leader is missing, locked as a gripper
    (example-robot-data's alex_psyonic_hands has eight)."""
    (tmp_path / "m.stl").write_bytes(b"\0" * 80 + b"\0\0\0\0")
    urdf = tmp_path / "ok.urdf"
    urdf.write_text(
        _visual('<mesh filename="m.stl" scale="-1 1 1"/>').replace(
            'lower="-3.14" upper="3.14"', 'lower="0.5" upper="0.5"', 1
        )
    )
    assert load_robot(str(urdf)).nv == 2
    urdf.write_text(_mimic_last(BASE, "nope"))
    robot = load_robot(str(urdf), locked={"j1": 0.25})
    assert robot.locked == {"j1": 0.25} and robot.nv == 1
    finger = THREE.replace('name="j2"', 'name="finger_joint"')
    urdf.write_text(_mimic_last(finger, "no_such_leader"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = load_robot(str(urdf))
    assert robot.lock_reasons == {"finger_joint": "gripper"}
