"""Issue 25, item 2: ``Plant.step`` refuses arrays of the wrong shape or dtype once, at the API
boundary, instead of reading past their end; ``Plant.advance`` (the loop's) checks nothing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ftic.robot import load_robot
from ftic.sim.plant import INTEGRATORS, Plant

ROBOTS = Path(__file__).resolve().parents[2] / "robots"


@pytest.fixture(scope="module")
def arm():
    return load_robot(ROBOTS / "two_link.urdf", frame="tool")


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_a_short_view_is_refused_not_read_past_its_end(arm, integrator):
    plant = Plant(arm, integrator, q0=np.array([0.2, 0.4]))
    q0, v0 = plant.q.copy(), plant.v.copy()
    big = np.full(1000, 50.0)
    with pytest.raises(
        ValueError, match=r"^tau must be a real array of shape \(2,\), got shape \(1,\)"
    ):
        plant.step(big[:1], 1e-3)
    with pytest.raises(ValueError, match=r"^tau_h must be a real array of shape \(2,\)"):
        plant.step(np.zeros(2), 1e-3, big[:3])
    with pytest.raises(ValueError, match=r"^tau must be a real array of shape \(2,\), got dtype"):
        plant.step(np.array(["1", "2"]), 1e-3)
    for dt in (0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(ValueError, match=r"^dt must be a finite number of seconds > 0"):
            plant.step(np.zeros(2), dt)
    assert plant.q.tolist() == q0.tolist() and plant.v.tolist() == v0.tolist()  # untouched


def test_converted_inputs_step_as_float_arrays_and_advance_is_step(arm):
    a = Plant(arm, q0=np.array([0.2, 0.4]))
    b = Plant(arm, q0=np.array([0.2, 0.4]))
    c = Plant(arm, q0=np.array([0.2, 0.4]))
    strided = np.zeros(4)
    strided[::2] = [3.0, -1.0]
    a.step(strided[::2], 1e-3, [1, 2])
    b.step(np.array([3.0, -1.0]), 1e-3, np.array([1.0, 2.0]))
    c.advance(np.array([3.0, -1.0]), 1e-3, np.array([1.0, 2.0]))
    assert a.q.tolist() == b.q.tolist() == c.q.tolist()
    assert a.v.tolist() == b.v.tolist() == c.v.tolist()
    assert b.q.tolist() != [0.2, 0.4]  # it did move
