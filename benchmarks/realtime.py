"""Per-tick cost of ``MultiModalController.step`` in the README's own 1 kHz loop, with and
without ``warm_up()``. Run: ``python benchmarks/realtime.py``.

Each run is a fresh interpreter (the first-use cost this measures is gone after one pass in a
process): it builds the scenario, optionally calls ``controller.warm_up(plant.q, plant.v)``,
then runs the README's loop over the whole scenario (its switches and, for the paper arm, its
stop) and times every ``controller.step`` on its own, in CPU time of the thread
(``time.thread_time_ns``, which a preemption by the operating system does not count) and in wall
time (``time.perf_counter_ns``, what a deadline sees). The plant's step is not timed. Runs are
interleaved (scenario × with/without warm-up, in turns, ``--rounds`` times); printed are the
min and median over the rounds of each run's p50, p99.9 and max per tick, and of the count of
ticks over 1 ms, with the three slowest ticks of the last round (time in the run: cost).
Nothing here is asserted: speed is measured, not tested.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

import numpy as np
from arms import machine  # benchmarks/arms.py, next to this file

from ftic import build, load_scenario

#: The scenarios the issue names: the paper arm (AIM → PIM → SSM at 8 s and 15 s) and the Panda.
SCENARIOS = ("paper_two_link", "panda_compliant")
LIMIT_NS = 1_000_000  # 1 ms, the period of the loop


def one_run(name: str, warm: bool) -> dict:
    """The README's loop on scenario ``name``, every ``controller.step`` timed (ns)."""
    experiment = build(load_scenario(name))
    controller, plant = experiment.controller, experiment.plant
    if warm:
        controller.warm_up(plant.q, plant.v)
    ticks = round(experiment.scenario.duration / controller.dt)
    cpu, wall = np.zeros(ticks, dtype=np.int64), np.zeros(ticks, dtype=np.int64)
    thread_ns, wall_ns, norm = time.thread_time_ns, time.perf_counter_ns, np.linalg.norm
    for k in range(ticks):
        t = k * controller.dt
        f_h = experiment.force.value(t)  # your force sensor
        tau_h = experiment.interaction.torque(plant.q, f_h)  # Jᵀ f_h
        f = float(norm(f_h[:3]))
        c0, w0 = thread_ns(), wall_ns()
        tau = controller.step(t, plant.q, plant.v, tau_h, force_norm=f)
        w1, c1 = wall_ns(), thread_ns()
        cpu[k], wall[k] = c1 - c0, w1 - w0
        plant.step(tau + tau_h, controller.dt)  # your robot's torque interface
    slowest = np.argsort(wall)[::-1][:3]
    return {
        "ticks": ticks,
        "switches": [round(s.t, 3) for s in controller.switches],
        **{f"cpu_{k}": v for k, v in _stats(cpu).items()},
        **{f"wall_{k}": v for k, v in _stats(wall).items()},
        "slowest": [(round(k * controller.dt, 3), int(wall[k]), int(cpu[k])) for k in slowest],
    }


def _stats(ns: np.ndarray) -> dict[str, float]:
    return {
        "p50": float(np.percentile(ns, 50)) / 1e3,
        "p999": float(np.percentile(ns, 99.9)) / 1e3,
        "max": float(ns.max()) / 1e3,
        "over": int(np.count_nonzero(ns > LIMIT_NS)),
    }


def fresh_run(name: str, warm: bool) -> dict:
    """:func:`one_run` in a fresh interpreter."""
    argv = [sys.executable, __file__, "--one", name] + (["--warm"] if warm else [])
    out = subprocess.run(argv, check=True, capture_output=True, text=True).stdout
    return json.loads(out.splitlines()[-1])


def report(runs: dict[tuple[str, bool], list[dict]], rounds: int) -> None:
    print(f"machine: {machine()}")
    print(
        f"{rounds} interleaved rounds, a fresh process each; µs per controller.step, min / median"
    )
    head = f"{'scenario':16} {'warm_up':8} {'clock':5} {'p50':>13} {'p99.9':>13} {'max':>17}"
    print(head + f" {'ticks > 1 ms':>13}")
    print("-" * (len(head) + 14))
    for (name, warm), results in runs.items():
        for clock in ("cpu", "wall"):

            def mm(key: str, fmt: str, clock: str = clock, results: list = results) -> str:
                values = [r[f"{clock}_{key}"] for r in results]
                return f"{min(values):{fmt}} / {statistics.median(values):{fmt}}"

            print(
                f"{name:16} {'yes' if warm else 'no':8} {clock:5} {mm('p50', '.1f'):>13} "
                f"{mm('p999', '.1f'):>13} {mm('max', '.0f'):>17} {mm('over', 'd'):>13}"
            )
        last = results[-1]
        slow = ", ".join(
            f"{t:g} s: {w / 1e3:.0f} ({c / 1e3:.0f} CPU)" for t, w, c in last["slowest"]
        )
        print(f"{'':16} slowest of the last round, wall µs: {slow}")
    print("switches (s):", {name: runs[name, True][-1]["switches"] for name in SCENARIOS})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    parser.add_argument("--warm", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one_run(args.one, args.warm)))
        return
    runs: dict[tuple[str, bool], list[dict]] = {
        (n, w): [] for n in SCENARIOS for w in (True, False)
    }
    for i in range(args.rounds):
        order = list(runs) if i % 2 == 0 else list(runs)[::-1]
        for name, warm in order:
            runs[name, warm].append(fresh_run(name, warm))
    report(runs, args.rounds)


if __name__ == "__main__":
    main()
