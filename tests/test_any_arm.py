"""Every catalogued arm runs ``configs/generic_arm.yaml``: all three modes, within its limits.

For each arm ``ftic robots`` lists, ``ftic run generic_arm --robot NAME`` must exit 0 and:

* PIM's final tracking error is below 1e-3 (rad or m);
* every stop (the timed one and the forced, latched one) ends with ``|q̇|`` below 1e-3;
* the torque step across each switch is no larger than the largest step inside the segments;
* no joint leaves its position limits, and no applied torque exceeds its effort limit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ftic.catalogue import arms
from ftic.cli import main
from ftic.experiment import build
from ftic.logfile import read_log
from ftic.scenario import load_scenario

#: Arms on which generic_arm does not yet meet every check, and why (measured; see the
#: closing note of the any-arm issue). Strict: a fix makes the test fail until it is removed.
KNOWN_GAPS = {
    "allegro_left_hand": "a hand: light, very high-friction fingers; PIM ends at 2.3e-3 rad",
    "allegro_right_hand": "a hand: light, very high-friction fingers; PIM ends at 2.3e-3 rad",
    "hextilt": "flying arm with 0.3 N·m effort limits; the timed stop ends at 2.9e-3 rad/s",
    "pr2": "the torso lift is in the pushed chain; the push reaches poses a 30 N·m shoulder "
    "cannot hold (the forced stop ends at 0.39 rad/s)",
    "tiago": "near-co-axial wrist joints at home (damping rate 4e3/s): PIM ends at 1.4e-3",
    "tiago_pro": "near-co-axial wrist joints at home: the timed stop ends at 1.4e-3 rad/s",
}
ARMS = [
    pytest.param(name, marks=pytest.mark.xfail(reason=KNOWN_GAPS[name], strict=True))
    if name in KNOWN_GAPS
    else name
    for name in sorted(entry.name for entry in arms())
]


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("arms")


@pytest.mark.parametrize("name", ARMS)
def test_generic_arm_runs_on(name: str, runs: Path) -> None:
    out = runs / name
    code = main(
        ["run", "generic_arm", "--robot", name, "--out", str(out), "--no-figures", "--no-replay"]
    )
    assert code == 0, name
    doc = json.loads((out / "metrics.json").read_text())
    segments = doc["segments"]
    assert [s["mode"] for s in segments] == ["AIM", "PIM", "SSM", "AIM", "SSM"], segments
    assert segments[-1]["forced"], "the push must force the stop"
    pim = segments[1]
    assert pim["final_error"] < 1e-3, pim
    for stop in (segments[2], segments[4]):
        assert stop["final_error"] < 1e-3, stop
    inside = max(s["max_torque_step"] for s in segments)
    for s in segments[1:]:
        assert s["switch_torque_step"] <= inside + 1e-12, s
    for s in segments:
        assert max(s["position_excursion"]) == 0.0, s
    log = read_log(out / "log.npz")
    limit = build(load_scenario(out / "scenario.yaml")).robot.effort_limit  # as the run had it
    assert np.all(np.abs(log["tau"]) <= limit * (1 + 1e-12)), name
