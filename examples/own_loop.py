"""Drive the paper's controller from your own 1 kHz loop (no simulator, no logging).

The plant here is ftic's simulated arm; on a real robot, read q, v and the force sensor, and
send ``tau`` to the joints instead.
"""

from __future__ import annotations

import numpy as np

from ftic import build, load_scenario

experiment = build(load_scenario("paper_two_link"))  # a shipped scenario, or a YAML file
controller, plant = experiment.controller, experiment.plant
controller.warm_up(plant.q, plant.v)  # before a real-time loop: no first-use stalls in it
largest_step = 0.0
previous = None
for k in range(round(experiment.scenario.duration / controller.dt)):
    t = k * controller.dt
    f_h = experiment.force.value(t)  # the force sensor, world frame [N]
    tau_h = experiment.interaction.torque(plant.q, f_h)  # Jᵀ f_h
    tau = controller.step(t, plant.q, plant.v, tau_h, force_norm=float(np.linalg.norm(f_h[:3])))
    if previous is not None:
        largest_step = max(largest_step, float(np.abs(tau - previous).max()))
    previous = tau
    plant.step(tau + tau_h, controller.dt)  # the robot: joint torque plus the human's

print(f"final mode {controller.mode.name}, |q̇| = {np.abs(plant.v).max():.2e} rad/s")
print(f"largest torque step between ticks: {largest_step:.3f} N·m")
