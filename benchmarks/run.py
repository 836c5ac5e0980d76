"""Timing of the controller step and of whole runs. Run: ``python benchmarks/run.py``.

Prints, for the paper's two-link arm and a 7-DOF Panda (example-robot-data, fingers locked):
the cost of one ``MultiModalController.step`` in each mode and of one plant step, and the
real-time factor of the paper scenario (20 s at 1 kHz). Then, for every catalogued arm
(``ftic.catalogue.arms()``), the cost of one tick of ``generic_arm`` and its ratio to the
Pinocchio calls the tick makes, and how both grow with the number of joints n
(``benchmarks/arms.py``, which says how it measures; about 30 s on a 2-core machine).
``--arms`` runs only that second part. Nothing here is asserted: speed is measured, not tested.
"""

from __future__ import annotations

import argparse
import time

import arms  # benchmarks/arms.py, next to this file
import numpy as np

from ftic.experiment import build
from ftic.resources import default_scenario
from ftic.scenario import load_scenario, validate


def per_call(fn, repeat: int) -> float:
    """Best-of-5 mean time of ``fn()`` [µs]."""
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best * 1e6


def controller_costs(experiment, repeat: int) -> dict[str, float]:
    ctrl, plant = experiment.controller, experiment.plant
    n = plant.model.nv
    q, v = plant.q.copy(), np.full(n, 0.01)
    tau_h = np.full(n, 0.1)
    out = {}
    for index, law in enumerate(ctrl.laws[:-1]):
        ctrl.reset()
        clock = [float(experiment.scenario.timeline[index].start)]

        def step(index=index, clock=clock):
            clock[0] += ctrl.dt
            ctrl.step(clock[0], q, v, tau_h, force_norm=0.0, law=index)

        step()  # enter the law
        out[law.mode.name] = per_call(step, repeat)
    return out


def panda_scenario():
    return validate(
        {
            "name": "panda_bench",
            "robot": {
                "urdf": "panda",
                "locked_joints": {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
                "nominal": {"perturbation": {"random": 0.2}},
            },
            "timeline": [
                {
                    "mode": "aim",
                    "start": 0.0,
                    "end": 4.0,
                    "reference": {"around_home": {"sin": {"amplitude": 0.2, "omega": 1.0}}},
                    "force": {"sin": {"amplitude": [3.0, 0.0, 2.0], "omega": 0.5}},
                },
                {
                    "mode": "pim",
                    "start": 4.0,
                    "end": 8.0,
                    "reference": {"around_home": {"sin": {"amplitude": 0.2, "omega": 1.0}}},
                },
                {"mode": "ssm", "start": 8.0, "end": 10.0},
            ],
            "initial": {"q": "home"},
        }
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2000, help="calls per timing")
    parser.add_argument(
        "--arms", action="store_true", help="only the per-arm tick cost (benchmarks/arms.py)"
    )
    arms.add_arguments(parser)
    args = parser.parse_args()
    if not args.arms:
        paper_and_panda(args)
        print()
    arms.run(args)


def paper_and_panda(args: argparse.Namespace) -> None:
    warm_up = build(load_scenario(default_scenario()))
    controller_costs(warm_up, args.repeat)  # the first timings of a process run slow: discard
    cases = {
        "two_link (paper)": load_scenario(default_scenario()),
        "panda (7-DOF)": panda_scenario(),
    }
    print(
        f"{'robot':<18} {'AIM µs':>8} {'PIM µs':>8} {'SSM µs':>8} {'plant µs':>9} "
        f"{'run s':>7} {'sim s':>6} {'× real time':>11} {'µs/tick':>8}"
    )
    for name, scenario in cases.items():
        costs = controller_costs(build(scenario), args.repeat)
        experiment = build(scenario)
        plant = experiment.plant
        tau = np.zeros(plant.model.nv)
        plant_us = per_call(lambda p=plant, u=tau: p.step(u, 1e-3), args.repeat // 4)
        experiment = build(scenario)
        t0 = time.perf_counter()
        result = experiment.run()
        wall = time.perf_counter() - t0
        sim = scenario.duration
        print(
            f"{name:<18} {costs['AIM']:>8.1f} {costs['PIM']:>8.1f} {costs['SSM']:>8.1f} "
            f"{plant_us:>9.1f} {wall:>7.3f} {sim:>6.1f} {sim / wall:>11.1f} "
            f"{1e6 * wall / len(result.t):>8.1f}"
        )


if __name__ == "__main__":
    main()
