"""Switch modes from your own loop on an external event: a button that toggles AIM and PIM.

The supervisor of the scenario still runs every tick (``controller.request`` only replaces its
choice of mode), so a push at or above R would still force and latch the safety stop; every
switch, however fast the presses come, keeps the torque continuous (ϕ, eq. (17)). The plant is
ftic's simulated arm; on a real robot read q, v and the force sensor, and send ``tau``.
"""

from __future__ import annotations

import numpy as np

from ftic import Mode, build, load_scenario

experiment = build(load_scenario("paper_two_link"))
controller, plant = experiment.controller, experiment.plant
# the button: pressed at these times [s]; each press toggles between AIM and PIM (the last two
# come 50 ms apart, far faster than ϕ settles)
presses = [2.0, 4.0, 6.0, 6.05]
mode = Mode.AIM
previous, steps, switched = None, [], []
for k in range(round(8.0 / controller.dt)):
    t = k * controller.dt
    if presses and t >= presses[0] - 1e-9:  # the external event
        presses.pop(0)
        mode = Mode.PIM if mode == Mode.AIM else Mode.AIM
        controller.request(mode)
    f_h = experiment.force.value(t)
    tau_h = experiment.interaction.torque(plant.q, f_h)
    law_before = controller.active
    tau = controller.step(t, plant.q, plant.v, tau_h, force_norm=float(np.linalg.norm(f_h[:3])))
    if previous is not None:
        step = float(np.abs(tau - previous).max())
        (switched if controller.active != law_before else steps).append(step)
    previous = tau
    plant.step(tau + tau_h, controller.dt)

for s in controller.switches[1:]:
    settles = f"ϕ settles in {s.settling_time:.3f} s"
    print(f"switch at {s.t:.3f} s to {s.mode.name} ({s.trigger}), {settles}")
print(f"largest torque step across switches: {max(switched):.3e} N·m")
print(f"largest torque step inside segments: {max(steps):.3f} N·m")
print(f"final mode {controller.mode.name}")
