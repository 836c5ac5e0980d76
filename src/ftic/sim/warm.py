"""Compile the kernels ahead of a first run: ``python -m ftic.sim.warm``.

Runs a few ticks of the paper's scenario, of the same with the implicit integrator, and of the
shipped ``generic_arm`` scenario on example-robot-data's continuous double pendulum, which
compiles (or loads from numba's disk cache) every kernel a run uses (:mod:`ftic.jit`): RK4 and
implicit steps, in a vector space and with continuous joints. Prints how long it took.
"""

from __future__ import annotations

import time

from ftic.resources import shipped_configs
from ftic.scenario.schema import load_scenario, robot_overrides
from ftic.sim.builder import build
from ftic.sim.loop import simulate

#: The runs that reach every kernel: (scenario, robot or ``None``, overrides).
RUNS: tuple[tuple[str, str | None, tuple[str, ...]], ...] = (
    ("paper_two_link", None, ()),
    ("paper_two_link", None, ("sim.integrator=implicit",)),
    ("generic_arm", "double_pendulum_continuous", ()),
)


def warm_up() -> float:
    """Seconds to build the :data:`RUNS` and run 20 ticks of each."""

    t0 = time.perf_counter()
    for name, robot, overrides in RUNS:
        x = build(load_scenario(shipped_configs()[name], robot_overrides(robot) + list(overrides)))
        simulate(x.controller, x.plant, x.interaction, x.force, 20 * x.controller.dt)
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"kernels ready in {warm_up():.2f} s")
