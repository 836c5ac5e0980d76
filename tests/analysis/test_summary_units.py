"""The summary names each error's unit, decided by the joints' kinds where they decide it: the
error column says ``e_p [rad]``, the named errors ``rad``, the stop line ``rad``; ``rad or m``
only for mixed joints or none given (issue 24, item 10)."""

from __future__ import annotations

import re

import pytest

from ftic.analysis.metrics import segment_metrics, summary_table
from ftic.analysis.units import known_unit
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build


@pytest.mark.parametrize(
    ("unit", "kinds", "known"),
    [
        ("rad or m", ["revolute", "continuous"], "rad"),
        ("rad/s or m/s", ["prismatic"], "m/s"),
        ("N·m or N", ["revolute", "prismatic"], "N·m or N"),
        ("rad or m", None, "rad or m"),
        ("N·m", ["prismatic"], "N·m"),
    ],
)
def test_known_unit(unit, kinds, known) -> None:
    assert known_unit(unit, kinds) == known


@pytest.fixture(scope="module")
def metrics():
    overrides = ["sim.duration=16", "sim.dt=0.002"]
    return segment_metrics(build(load_scenario("paper_two_link", overrides)).run())


def test_the_summary_names_the_units_of_revolute_joints(metrics) -> None:
    text = summary_table(metrics, ["revolute", "revolute"])
    rows = {line.split()[0]: line for line in text.splitlines()[2:5]}
    assert " e_im [N·m] " in rows["AIM"] and " e_p [rad] " in rows["PIM"]
    assert " v [rad/s] " in rows["SSM"]
    assert "rad or m" not in text and "N·m or N" not in text
    named = [line.split() for line in text.splitlines() if line.startswith("  PIM ")]
    assert named[0][2:4] == ["e_p", "rad"]
    (stop,) = [line for line in text.splitlines() if line.startswith("stop at")]
    assert re.search(r"joint path up to [0-9.e+-]+ rad(,|$)", stop), stop
    assert re.search(r"peak ‖q̇‖∞ [0-9.e+-]+ rad/s \(from ", stop), stop


def test_mixed_or_unknown_joints_keep_both_units(metrics) -> None:
    for kinds in (None, ["revolute", "prismatic"]):
        text = summary_table(metrics, kinds)
        assert " e_p [rad or m] " in text and "(rad or m)" in text
        assert re.search(r"peak ‖q̇‖∞ [0-9.e+-]+ \(rad/s or m/s\) \(from ", text), text
    prismatic = summary_table(metrics, ["prismatic", "prismatic"])
    assert " e_p [m] " in prismatic
    assert re.search(r"peak ‖q̇‖∞ [0-9.e+-]+ m/s \(from .*joint path up to [0-9.e+-]+ m", prismatic)
