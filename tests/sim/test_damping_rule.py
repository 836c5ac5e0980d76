"""The damping rule of ``tuning: robot`` (issue 22): ``l2`` left out is at least ``2ζ√(l4/g)``."""

from __future__ import annotations

import numpy as np

from ftic.scenario.schema import validate
from ftic.sim.builder import build
from ftic.sim.tuning import (
    DAMPING_ZETA,
    INPUT_GAIN_MARGIN,
    damped_l2,
    input_gain,
    robot_tuning,
)


def test_damped_l2_gives_the_damping_ratio() -> None:
    l2 = damped_l2(np.array([40.0]), np.array([0.25]))
    assert np.allclose(l2 / 2 * np.sqrt(0.25 / 40.0), DAMPING_ZETA)


def test_input_gain_is_one_on_an_exact_model(paper_data) -> None:
    data = {**paper_data, "robot": {**paper_data["robot"], "nominal": {}}}
    e = build(validate(data))
    assert np.allclose(input_gain(e.robot, np.array([0.3, 0.4])), 1.0)


def test_robot_tuning_raises_an_underdamped_l2_and_keeps_a_given_one(paper_data) -> None:
    c = paper_data["controller"]
    aim = {k: v for k, v in c["aim"].items() if k not in ("l2",)}
    tuned = {**c, "tuning": "robot", "aim": {**aim, "l4": 40.0}}
    s = validate({**paper_data, "controller": tuned})
    e = build(s)
    tuning = robot_tuning(e.robot, s)
    g = INPUT_GAIN_MARGIN * input_gain(e.robot, tuning.home_q)
    l2, l4 = e.gains["aim"]["l2"], e.gains["aim"]["l4"]
    zeta = (g * l2 + tuning.damping_j) / (2 * np.sqrt(g * l4))
    assert np.all(zeta >= DAMPING_ZETA - 1e-12)
    assert np.max(l2) > 5.0  # the paper's 5 was underdamped against l4 = 40 on this arm
    given = {**tuned, "aim": {**tuned["aim"], "l2": 5.0}}
    e = build(validate({**paper_data, "controller": given}))
    assert np.all(e.gains["aim"]["l2"] == 5.0)  # a gain the scenario gives is kept
