"""Speed as ratios to Pinocchio's own cost. Run: ``python benchmarks/run.py``.

Prints, for the paper's two-link arm and a 7-DOF Panda (example-robot-data, fingers locked),
each measured in this process against the Pinocchio calls it makes (CPU time of the thread,
interleaved rounds, min and median of the per-round ratio): one ``MultiModalController.step``
in each mode against one nominal ``pin.rnea``, and one plant step against its ABA calls. Then
the share of a full ``ftic run`` of the paper scenario spent writing outputs, and the peak
memory of 60 s and 600 s paper runs. Then, for every catalogued arm
(``ftic.robot.catalogue.arms()``), the cost of one tick of ``generic_arm`` and its ratio to the
Pinocchio calls the tick makes, and how both grow with the number of joints n
(``benchmarks/arms.py``, which says how it measures; about 30 s on a 2-core machine).
``--arms`` runs only that second part. Nothing here is asserted: speed is measured, not tested.
"""

from __future__ import annotations

import argparse
import statistics

import arms  # benchmarks/arms.py, next to this file
import numpy as np
import pinocchio as pin

from ftic.resources import default_scenario
from ftic.scenario.schema import load_scenario, validate
from ftic.sim.builder import build


def ratio_pairs(experiment, repeat: int) -> dict[str, tuple]:
    """``(ours, floor)`` pairs of functions to time against each other.

    * Each mode's controller steps over the states of a real run of the scenario (its first
      segment of that mode, entered untimed, then every tick), against one nominal
      ``pin.rnea`` per tick on the same states.
    * The plant step against its Pinocchio calls (4 ABA for RK4, 1 for Euler).
    """
    ctrl, plant = experiment.controller, experiment.plant
    q0, v0 = plant.q.copy(), plant.v.copy()
    log = experiment.run()
    plant.q, plant.v = q0, v0
    data = ctrl.model.createData()
    f_norm = np.linalg.norm(log.f_h[:, :3], axis=1)
    pairs = {}
    for seg in log.segments:
        name = f"controller {seg.mode.name} / RNEA"
        if name in pairs or seg.stop - seg.first < 3:
            continue
        ticks = range(seg.first + 1, min(seg.stop, seg.first + 1 + repeat))
        states = [
            (float(log.t[k]), log.q[k], log.v[k], log.tau_h[k], float(f_norm[k])) for k in ticks
        ]
        accelerations = [np.zeros(ctrl.model.nv) for _ in ticks]

        def steps(seg=seg, states=states):
            ctrl.reset()
            k = seg.first
            ctrl.step(float(log.t[k]), log.q[k], log.v[k], log.tau_h[k], law=seg.law)
            for t, q, v, tau_h, fn in states:
                ctrl.step(t, q, v, tau_h, force_norm=fn, law=seg.law)

        def rneas(seg=seg, states=states, accelerations=accelerations):
            ctrl.step(*states[0][:4], law=seg.law)  # the same untimed call as steps() makes
            for (_, q, v, _, _), a in zip(states, accelerations, strict=True):
                pin.rnea(ctrl.model, data, q, v, a)

        pairs[name] = (steps, rneas)
    model, pdata = plant.model, plant.model.createData()
    n = model.nv
    tau = np.zeros(n)
    q, v = q0.copy(), np.full(n, 0.01)

    def plant_steps() -> None:
        for _ in range(repeat):
            plant.q, plant.v = q, v
            plant.step(tau, ctrl.dt)

    def abas() -> None:
        calls = 4 * plant.substeps if plant.integrator == "rk4" else plant.substeps
        for _ in range(repeat):
            for _ in range(calls):
                pin.aba(model, pdata, q, v, tau)

    if plant.integrator in ("rk4", "euler"):
        pairs[f"plant ({plant.integrator}) / ABA calls"] = (plant_steps, abas)
    return pairs


def measure_ratios(cases: dict, repeat: int, rounds: int) -> None:
    """Interleaved rounds (ours then floor, or floor then ours, by turns); a warm-up round
    discarded; min and median of the per-round ratio."""
    pairs = {name: ratio_pairs(build(scenario), repeat) for name, scenario in cases.items()}
    ratios: dict[tuple[str, str], list[float]] = {}
    for r in range(rounds + 1):
        for name, group in pairs.items():
            for label, (ours, floor) in group.items():
                if r % 2:
                    f = arms.cpu_us(floor, 1)
                    o = arms.cpu_us(ours, 1)
                else:
                    o = arms.cpu_us(ours, 1)
                    f = arms.cpu_us(floor, 1)
                if r:
                    ratios.setdefault((name, label), []).append(o / f)
    print(f"{'robot':<18} {'what':<30} {'ratio min':>9} {'median':>7}")
    for (name, label), values in ratios.items():
        print(f"{name:<18} {label:<30} {min(values):>9.2f} {statistics.median(values):>7.2f}")


#: Run in a fresh interpreter: ``ftic run ARGS``, then print the seconds from the end of the
#: simulation (``outputs.stream_run`` returning) to the end of ``main`` — the log, metrics,
#: figures, replay page and nominal.urdf, waiting for the output worker if there is one — the
#: whole run's seconds from the interpreter's start, and the CPU seconds of this process and its
#: children.
_SHARE = """
import os, sys, time
t0 = time.perf_counter()
from ftic import outputs
from ftic.cli import main
ended = [0.0]
stream = outputs.stream_run
def timed(*args, **kwargs):
    try:
        return stream(*args, **kwargs)
    finally:
        ended[0] = time.perf_counter()
outputs.stream_run = timed
main(sys.argv[1:])
t1 = time.perf_counter()
cpu = os.times()
print(t1 - ended[0], t1 - t0, cpu.user + cpu.system + cpu.children_user + cpu.children_system)
"""


def output_share(runs: int = 5) -> None:
    """Share of a full ``ftic run`` of the paper scenario (wall clock from the interpreter's
    start, fresh processes) spent on its outputs after the simulation, with and without the
    replay page, and with and without the output worker (``FTIC_WORKER=0``): ``runs`` runs of
    each, interleaved, and the min and median of the share (and of the run's seconds)."""
    import os
    import subprocess
    import sys
    import tempfile

    configs = [(w, extra) for w in ("1", "0") for extra in ([], ["--no-replay"])]
    shares: dict[int, list[tuple[float, float, float]]] = {i: [] for i in range(len(configs))}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(runs):
            for i, (worker, extra) in enumerate(configs):
                args = ["run", "paper_two_link", "--out", f"{tmp}/run", "--overwrite", *extra]
                env = {**os.environ, "FTIC_WORKER": worker}
                proc = subprocess.run(
                    [sys.executable, "-c", _SHARE, *args],
                    capture_output=True,
                    text=True,
                    check=True,
                    env=env,
                )
                spent, total, cpu = map(float, proc.stdout.split()[-3:])
                shares[i].append((spent / total, total, cpu))
    print(f"output share of a full paper run, {runs} fresh runs each: min / median")
    for i, (worker, extra) in enumerate(configs):
        share = [s for s, _, _ in shares[i]]
        total = [t for _, t, _ in shares[i]]
        cpu = [c for _, _, c in shares[i]]
        print(
            f"  {' '.join(extra) or 'with replay':<12} "
            f"{'(output worker)' if worker == '1' else '(no worker)   '}: "
            f"{100 * min(share):3.0f} % / {100 * statistics.median(share):3.0f} %   "
            f"of {min(total):.2f} / {statistics.median(total):.2f} s in all "
            f"({statistics.median(cpu):.2f} s CPU)"
        )


def peak_rss(durations: tuple[float, ...] = (60.0, 600.0)) -> None:
    """Peak resident memory of ``ftic run paper_two_link --no-replay`` with the stop segment
    stretched to the given durations (fresh processes)."""
    import subprocess
    import sys
    import tempfile

    code = (
        "import resource, sys; from ftic.cli import main; main(sys.argv[1:]); "
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for duration in durations:
            args = ["run", "paper_two_link", "--out", f"{tmp}/r", "--no-replay", "--no-figures"]
            args += ["--set", f"timeline.2.end={duration}"]
            proc = subprocess.run(
                [sys.executable, "-c", code, *args], capture_output=True, text=True, check=True
            )
            kb = int(proc.stdout.strip().splitlines()[-1])
            print(f"peak RSS, {duration:.0f} s paper run (no figures, no replay): {kb >> 10} MB")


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
    parser.add_argument("--rounds", type=int, default=7, help="interleaved rounds")
    parser.add_argument(
        "--arms", action="store_true", help="only the per-arm tick cost (benchmarks/arms.py)"
    )
    parser.add_argument("--no-rss", action="store_true", help="skip the 60 s / 600 s runs")
    parser.add_argument(
        "--share-runs", type=int, default=5, help="fresh paper runs per output-share figure"
    )
    arms.add_arguments(parser)
    args = parser.parse_args()
    if not args.arms:
        print(f"machine: {arms.machine()}")
        paper, panda = load_scenario(default_scenario()), panda_scenario()
        measure_ratios(
            {"two_link (paper)": paper, "panda (7-DOF)": panda}, args.repeat, args.rounds
        )
        print()
        ticks = []
        for name, scenario in (
            ("two_link (paper)", load_scenario(default_scenario())),
            ("panda (7-DOF)", panda_scenario()),
        ):
            x = build(scenario)
            ticks.append(arms.Case(name, x, x.plant.q.copy(), x.plant.v.copy()))
        arms.measure(ticks, args.arm_rounds, max(args.arm_ticks, 2))
        arms.report(ticks, args.arm_rounds, max(args.arm_ticks, 2))
        print()
        output_share(args.share_runs)
        if not args.no_rss:
            peak_rss()
        print()
    arms.run(args)


if __name__ == "__main__":
    main()
