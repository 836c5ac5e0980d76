"""The warning lines name each joint's own unit: a revolute joint's excursion is in rad and
rad/s, a prismatic one's in m and m/s; a stop's surge in the units its joints share, ``(rad or
m)`` only for mixed joints or none given (issue 24)."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ftic.analysis.metrics import excursion_warnings
from ftic.analysis.stops import surge_warnings
from ftic.outputs.run import run_limits
from ftic.robot.loading import load_robot
from urdf_chains import chain_urdf


def test_excursions_name_each_joints_unit(tmp_path: Path) -> None:
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(chain_urdf(["revolute", "prismatic"]))
    robot = load_robot(urdf, frame="tool")
    assert robot.joint_types == ("revolute", "prismatic")
    limits = run_limits(SimpleNamespace(robot=robot))  # as a run judges its excursions
    lines = excursion_warnings("SSM at 15–20 s", [0.25, 0.125], [1.5, 0.75], limits)
    by_joint = {re.search(r"joint '(\w+)'", line).group(1): line for line in lines}  # type: ignore[union-attr]
    first, second = robot.joint_names
    lo, hi = (np.asarray(x) for x in robot.position_limits)
    assert by_joint[first] == (
        f"SSM at 15–20 s: joint '{first}' went 0.25 rad past its position limits "
        f"[{lo[0]:.4g}, {hi[0]:.4g}] and 1.5 rad/s past its velocity limit "
        f"{robot.velocity_limit[0]:.4g}"
    )
    assert by_joint[second] == (
        f"SSM at 15–20 s: joint '{second}' went 0.125 m past its position limits "
        f"[{lo[1]:.4g}, {hi[1]:.4g}] and 0.75 m/s past its velocity limit "
        f"{robot.velocity_limit[1]:.4g}"
    )
    # limits without the joints' kinds keep both units
    bare = SimpleNamespace(**{**vars(limits), "types": ()})
    (line, _) = excursion_warnings("PIM at 8–15 s", [0.25, 0.0], [0.0, 0.1], bare)
    assert "0.25 (rad or m) past" in line


def test_a_surge_names_the_units_its_joints_share() -> None:
    stop = {
        "start": 15.0,
        "speed_at_command": 0.16,
        "peak_speed": 2.13,
        "surge_ratio": 13.3,
        "max_joint_distance": 1.27,
    }
    (revolute,) = surge_warnings(stop, ["revolute", "continuous"])
    assert "peak ‖q̇‖∞ 2.13 rad/s after" in revolute and revolute.endswith("up to 1.27 rad")
    (prismatic,) = surge_warnings(stop, ["prismatic"])
    assert "peak ‖q̇‖∞ 2.13 m/s after" in prismatic and prismatic.endswith("up to 1.27 m")
    for kinds in (["revolute", "prismatic"], None):
        (mixed,) = surge_warnings(stop, kinds)
        assert "2.13 (rad/s or m/s) after" in mixed and mixed.endswith("1.27 (rad or m)")
