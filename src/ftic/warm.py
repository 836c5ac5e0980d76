"""Compile the kernels ahead of a first run: ``python -m ftic.warm``.

Runs the paper's scenario for a few ticks, which compiles (or loads from numba's disk cache)
every kernel a run of a vector-space arm uses (:mod:`ftic.jit`), and prints how long it took.
"""

from __future__ import annotations

import time


def warm_up() -> float:
    """Seconds to build the paper's scenario and run 20 ticks of it."""
    from .experiment import build
    from .resources import default_scenario
    from .scenario import load_scenario
    from .simulation import simulate

    t0 = time.perf_counter()
    x = build(load_scenario(default_scenario()))
    simulate(x.controller, x.plant, x.interaction, x.force, 20 * x.controller.dt)
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"kernels ready in {warm_up():.2f} s")
