"""``ftic.controller_for(model)``: the paper's controller from a ``pin.Model`` (or anything with
``.model``) and a few gains, no scenario file, driven from a loop of one's own."""

from __future__ import annotations

import types
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import ftic
from ftic import Mode
from ftic.scenario.signals import Sine

ROOT = Path(__file__).resolve().parents[2]


def test_a_loop_of_ones_own_on_a_model_from_a_urdf():
    x = ftic.build(ftic.load_scenario("paper_two_link"))  # its plant: the true arm
    plant, interaction = x.plant, x.interaction
    nominal = pin.buildModelFromUrdf(str(ROOT / "robots/two_link_nominal.urdf"))
    q0 = plant.q.copy()
    reference = Sine(amplitude=[0.2, 0.1], omega=1.0, offset=q0)
    controller = ftic.controller_for(types.SimpleNamespace(model=nominal), q_d=q0, q_ref=reference)
    controller.warm_up(plant.q, plant.v)
    taus = []
    for k in range(6000):
        t = k * controller.dt
        if k == 2000:
            controller.request(Mode.PIM)
        f_h = np.array([5.0, 0.0, 0.0]) if t < 1.0 else np.array([20.0, 0.0, 0.0]) * (t >= 4.0)
        tau_h = interaction.torque(plant.q, f_h)
        tau = controller.step(t, plant.q, plant.v, tau_h, force_norm=float(np.linalg.norm(f_h)))
        taus.append(tau.copy())
        plant.step(tau + tau_h, controller.dt)
    switches = [(round(s.t, 3), s.mode, s.trigger) for s in controller.switches]
    assert switches == [
        (0.0, Mode.AIM, "start"),
        (2.0, Mode.PIM, "request"),
        (4.0, Mode.SSM, "force ≥ R"),
    ]
    steps = np.abs(np.diff(np.array(taus), axis=0)).max(axis=1)
    assert steps[1999] < 1e-9  # no torque step at the requested switch (ϕ)
    assert steps[3999] <= 0.6  # the stop's force ramp: a tenth of the force's jump a tick
    assert np.abs(plant.v).max() < 1e-3  # stopped, 2 s after the push
    assert abs(controller.laws[1].e).max() < 0.05  # PIM tracked its reference before the stop


def test_it_refuses_what_it_cannot_run():
    model = pin.buildModelFromUrdf(str(ROOT / "robots/two_link_nominal.urdf"))
    with pytest.raises(ValueError, match="q_d has 3 components"):
        ftic.controller_for(model, q_d=np.zeros(3))
    with pytest.raises(ValueError, match=r"pin\.Model"):
        ftic.controller_for("two_link.urdf")
    continuous = pin.Model()
    continuous.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "wheel")
    with pytest.raises(ValueError, match="continuous joints"):
        ftic.controller_for(continuous)
