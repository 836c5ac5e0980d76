"""``MultiModalController.warm_up()``: every law and switch path run before the loop, nothing
of it left behind (the loop's torques are a cold controller's, to the bit), and no kernel loads
inside the loop afterwards. Its cost is measured, not tested: ``benchmarks/realtime.py``."""

from __future__ import annotations

import numpy as np
import pytest

from fresh import fresh
from ftic import build, load_scenario


def readme_loop(experiment, ticks: int) -> np.ndarray:
    """The README's own loop; the torques of every tick."""
    controller, plant = experiment.controller, experiment.plant
    taus = []
    for k in range(ticks):
        t = k * controller.dt
        f_h = experiment.force.value(t)
        tau_h = experiment.interaction.torque(plant.q, f_h)
        tau = controller.step(t, plant.q, plant.v, tau_h, force_norm=np.linalg.norm(f_h[:3]))
        taus.append(tau.copy())
        plant.step(tau + tau_h, controller.dt)
    return np.array(taus)


@pytest.mark.parametrize(
    ("name", "overrides", "seconds"),
    [
        ("paper_two_link", [], 16.0),  # AIM → PIM at 8 s → SSM at 15 s
        ("force_triggered_stop", [], None),  # the stop forced by ‖f_h‖ ≥ R
        ("paper_two_link", ["controller.type=adaptive"], 9.0),  # a baseline's own state
    ],
)
def test_a_warmed_up_controller_runs_as_a_cold_one(name, overrides, seconds):
    cold, warm = (build(load_scenario(name, overrides)) for _ in range(2))
    ticks = round((seconds or cold.scenario.duration) / cold.controller.dt)
    warm.controller.warm_up(warm.plant.q, warm.plant.v)
    assert warm.controller.switches == [] and warm.controller.active == -1
    assert warm.controller.supervisor.latched_at is None
    expected, got = readme_loop(cold, ticks), readme_loop(warm, ticks)
    assert np.array_equal(expected, got)
    assert [(s.t, s.law, s.trigger) for s in warm.controller.switches] == [
        (s.t, s.law, s.trigger) for s in cold.controller.switches
    ]
    if not overrides:  # the baselines record no switches (no ϕ)
        assert len(cold.controller.switches) >= 2


LOOP = """
import numba
import numpy as np
from ftic import build, load_scenario

def kernels():
    found = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("ftic"):
            for attr, value in vars(module).items():
                if isinstance(value, numba.core.registry.CPUDispatcher):
                    found[f"{name}.{attr}"] = len(value.overloads)
    return found

x = build(load_scenario("paper_two_link"))
c, plant = x.controller, x.plant
if WARM:
    c.warm_up(plant.q, plant.v)
before = kernels()
for k in range(16_000):
    t = k * c.dt
    f_h = x.force.value(t)
    tau_h = x.interaction.torque(plant.q, f_h)
    tau = c.step(t, plant.q, plant.v, tau_h, force_norm=np.linalg.norm(f_h[:3]))
    plant.step(tau + tau_h, c.dt)
after = kernels()
out = sorted(k for k in after if after[k] != before.get(k, 0))
"""


def test_after_warm_up_no_kernel_loads_inside_the_loop():
    """In a fresh interpreter (this one has every kernel loaded): the kernels the loop's
    ``controller.step`` calls all loaded before its first tick; without ``warm_up`` the laws'
    load inside it, at the first tick and the first switch into each."""
    controller_kernels = {"ftic.control.multimodal.compose", "ftic.control.modes.admit"}
    cold = set(fresh("WARM = False\n" + LOOP))
    assert controller_kernels <= cold, cold
    warm = fresh("WARM = True\n" + LOOP)
    # the plant's own kernels load at its first step, outside controller.step
    assert not [k for k in warm if k.startswith("ftic.control")], warm
