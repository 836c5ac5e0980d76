"""Tick cost of ``generic_arm`` on every catalogued arm, against its Pinocchio floor.

Run: ``python benchmarks/arms.py`` (or ``python benchmarks/run.py --arms``).

For each arm of :func:`ftic.robot.catalogue.arms` (its main name, not the aliases) it builds the
shipped
``generic_arm`` scenario on that arm (as ``ftic run generic_arm --robot NAME`` does) and times
``ftic.sim.loop.simulate`` itself over the first ``--arm-ticks`` ticks (AIM, the human pushing):
µs per tick is ``(T(N ticks) − T(1 tick)) / (N − 1)``, which takes out the loop's fixed setup.

**The floor** is the Pinocchio calls a tick makes, timed in the same process right after it on
the same arm and state: one ``pin.computeFrameJacobian`` on the true model at the interaction
frame (``τ_h = Jᵀ f_h``), one ``pin.rnea`` on the nominal model (the controller), and the plant's
integrator per substep: four ``pin.aba`` for RK4, one ``pin.aba`` for Euler, or one ``pin.crba``
+ one ``pin.nonLinearEffects`` + one ``np.linalg.solve`` for the implicit integrator. Not counted
in it: the implicit integrator's second solve (the reported acceleration), the ``pin.integrate``
calls of a model with continuous joints (``nq > nv``), a ``pin.crba`` on a mode switch.

**Measurement.** The machine is shared and noisy, so: CPU time of this thread
(``time.thread_time``), garbage collector off while timing, one process, repeats interleaved
over the arms (every arm is timed once per round, tick then floor or floor then tick by turns),
a first round discarded as warm-up, and min and median over the rounds. The ratio is
tick / floor per round (the two timed side by side), its min and median over the rounds.
Absolute µs belong to the machine named in the header; the ratios travel better.
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ftic.resources import shipped_configs
from ftic.robot.catalogue import arms
from ftic.scenario.schema import load_scenario, robot_overrides
from ftic.sim.builder import Experiment, build
from ftic.sim.loop import simulate


def machine() -> str:
    """The machine the absolute figures belong to."""
    cpu = platform.processor() or platform.machine() or "unknown CPU"
    return (
        f"{cpu}, {os.cpu_count()} CPUs, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, Pinocchio {pin.__version__}, NumPy {np.__version__}"
    )


@dataclass
class Case:
    """One arm: its built experiment, initial state, and the timings collected."""

    name: str
    experiment: Experiment
    q0: np.ndarray
    v0: np.ndarray
    tick: list[float] = field(default_factory=list)  # µs per tick, one per round
    floor: list[float] = field(default_factory=list)  # µs per floor, one per round
    error: str | None = None

    @property
    def n(self) -> int:
        return self.experiment.plant.model.nv

    @property
    def integrator(self) -> str:
        plant = self.experiment.plant
        return plant.integrator if plant.substeps == 1 else f"{plant.integrator}×{plant.substeps}"

    @property
    def ratio(self) -> list[float]:
        return [t / f for t, f in zip(self.tick, self.floor, strict=True)]


def floor_call(experiment: Experiment) -> Callable[[], None]:
    """The Pinocchio calls of one tick, on the arm's own models and fresh ``Data``."""
    robot, plant = experiment.robot, experiment.plant
    model, nominal = robot.model, robot.nominal
    data, data_nominal, data_plant = model.createData(), nominal.createData(), model.createData()
    frame = experiment.interaction.frame_id
    q = plant.q.copy()
    v = np.full(model.nv, 0.01)
    a = np.zeros(model.nv)
    tau = np.zeros(model.nv)
    h = experiment.controller.dt / plant.substeps
    hD = np.diag(h * np.asarray(robot.friction, dtype=float))
    substeps = range(plant.substeps)
    jacobian, rnea, aba = pin.computeFrameJacobian, pin.rnea, pin.aba
    crba, nle, solve = pin.crba, pin.nonLinearEffects, np.linalg.solve
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def common() -> None:
        jacobian(model, data, q, frame, world)
        rnea(nominal, data_nominal, q, v, a)

    def rk4() -> None:
        common()
        for _ in substeps:
            aba(model, data_plant, q, v, tau)
            aba(model, data_plant, q, v, tau)
            aba(model, data_plant, q, v, tau)
            aba(model, data_plant, q, v, tau)

    def euler() -> None:
        common()
        for _ in substeps:
            aba(model, data_plant, q, v, tau)

    def implicit() -> None:
        common()
        for _ in substeps:
            M = crba(model, data_plant, q)
            f = nle(model, data_plant, q, v)
            solve(M + hD, f)

    return {"rk4": rk4, "euler": euler, "implicit": implicit}[plant.integrator]


#: Synthetic chains timed after the catalogued arms: ``(joints, seed)`` of
#: ``tests/urdf_chains.random_chain`` (random axes and link offsets, mixed revolute, prismatic and
#: continuous joints, about 1 m and 6 kg whatever the number of joints).
CHAINS = ((14, 0), (28, 0))


def chain_cases(chains: tuple[tuple[int, int], ...] = CHAINS) -> list[Case]:
    """``generic_arm`` on each synthetic chain (its URDF written to a temporary folder)."""
    import sys
    import tempfile

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from urdf_chains import random_chain

    config = shipped_configs()["generic_arm"]
    cases = []
    folder = Path(tempfile.mkdtemp(prefix="ftic-chains-"))
    for n, seed in chains:
        urdf = folder / f"chain{n}_{seed}.urdf"
        urdf.write_text(random_chain(n, seed))
        name = f"chain {n} (seed {seed})"
        try:
            experiment = build(load_scenario(config, robot_overrides(str(urdf))))
        except Exception as exc:  # a benchmark reports, it does not stop
            print(f"{name}: does not build ({type(exc).__name__}: {exc})")
            continue
        plant = experiment.plant
        cases.append(Case(name, experiment, plant.q.copy(), plant.v.copy()))
    return cases


def prepare(names: list[str] | None = None) -> list[Case]:
    """Build ``generic_arm`` on each arm (all of :func:`arms` unless ``names``), then on the
    synthetic :data:`CHAINS` (unless ``names``)."""
    config = shipped_configs()["generic_arm"]
    cases = []
    for entry in arms():
        if names is not None and entry.name not in names:
            continue
        try:
            experiment = build(load_scenario(config, robot_overrides(entry.name)))
        except Exception as exc:  # a benchmark reports, it does not stop
            print(f"{entry.name}: does not build ({type(exc).__name__}: {exc})")
            continue
        plant = experiment.plant
        cases.append(Case(entry.name, experiment, plant.q.copy(), plant.v.copy()))
    for name in sorted(set(names or ()) - {e.name for e in arms()}):
        print(f"{name}: not the main name of a catalogued arm (ftic robots lists them)")
    if names is None:
        cases += chain_cases()
    return cases


def _run(case: Case, ticks: int) -> float:
    """CPU seconds of ``simulate`` over ``ticks`` ticks from the initial state."""
    x = case.experiment
    x.plant.q, x.plant.v = case.q0.copy(), case.v0.copy()
    x.controller.reset()
    duration = ticks * x.controller.dt
    gc.disable()
    try:
        t0 = time.thread_time()
        simulate(x.controller, x.plant, x.interaction, x.force, duration)
        return time.thread_time() - t0
    finally:
        gc.enable()


def _tick_us(case: Case, ticks: int) -> float:
    one = _run(case, 1)
    return 1e6 * (_run(case, ticks) - one) / (ticks - 1)


def cpu_us(fn: Callable[[], None], calls: int) -> float:
    """CPU time of this thread per call of ``fn`` [µs], garbage collector off."""
    gc.disable()
    try:
        t0 = time.thread_time()
        for _ in range(calls):
            fn()
        return 1e6 * (time.thread_time() - t0) / calls
    finally:
        gc.enable()


def measure(cases: list[Case], rounds: int, ticks: int) -> None:
    """Interleaved rounds over the arms; the first round is a discarded warm-up."""
    floors = {case.name: floor_call(case.experiment) for case in cases}
    for r in range(rounds + 1):
        for case in cases:
            if case.error is not None:
                continue
            try:
                if r % 2:
                    floor = cpu_us(floors[case.name], ticks)
                    tick = _tick_us(case, ticks)
                else:
                    tick = _tick_us(case, ticks)
                    floor = cpu_us(floors[case.name], ticks)
            except Exception as exc:  # a diverging run is reported
                case.error = f"{type(exc).__name__}: {exc}".splitlines()[0][:80]
                continue
            if r > 0:
                case.tick.append(tick)
                case.floor.append(floor)


def _fit(n: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least squares ``y ≈ a + b·n``: ``a``, ``b`` and the exponent ``p`` of ``y ∝ n^p``."""
    b, a = np.polyfit(n, y, 1)
    p = np.polyfit(np.log(n), np.log(y), 1)[0]
    return float(a), float(b), float(p)


def report(cases: list[Case], rounds: int, ticks: int) -> None:
    """The per-arm table and the growth-with-n summary."""
    print(f"machine: {machine()}")
    print(
        f"generic_arm, first {ticks} ticks (AIM) of ftic.sim.loop.simulate; "
        f"{rounds} interleaved rounds after a warm-up; CPU time; min/median over rounds"
    )
    print(
        f"{'arm':<27} {'n':>3} {'integrator':<10} {'tick µs min/med':>16} "
        f"{'floor µs min/med':>17} {'ratio min/med':>14}"
    )
    done = [c for c in cases if c.tick]
    for c in cases:
        if not c.tick:
            print(f"{c.name:<27} {c.n:>3} {c.integrator:<10} {c.error}")
            continue
        print(
            f"{c.name:<27} {c.n:>3} {c.integrator:<10} "
            f"{min(c.tick):>7.1f} /{statistics.median(c.tick):>7.1f} "
            f"{min(c.floor):>8.1f} /{statistics.median(c.floor):>7.1f} "
            f"{min(c.ratio):>6.2f} /{statistics.median(c.ratio):>6.2f}"
        )
        if c.error is not None:
            print(f"{'':<27}     (later round: {c.error})")
    if len({c.n for c in done}) < 2:
        return
    print()
    print("growth with n (per n: median over its arms of each arm's min)")
    print(f"{'n':>3} {'arms':>4} {'tick µs':>8} {'floor µs':>9} {'tick−floor':>10} {'ratio':>6}")
    for n in sorted({c.n for c in done}):
        group = [c for c in done if c.n == n]
        tick = statistics.median(min(c.tick) for c in group)
        floor = statistics.median(min(c.floor) for c in group)
        print(
            f"{n:>3} {len(group):>4} {tick:>8.1f} {floor:>9.1f} {tick - floor:>10.1f} "
            f"{statistics.median(min(c.ratio) for c in group):>6.2f}"
        )
    n = np.array([c.n for c in done], dtype=float)
    series = {
        "tick": np.array([min(c.tick) for c in done]),
        "floor": np.array([min(c.floor) for c in done]),
        "tick − floor": np.array([min(c.tick) - min(c.floor) for c in done]),
    }
    print(f"least squares over the {len(done)} arms (each arm's min), µs ≈ a + b·n:")
    for label, y in series.items():
        a, b, p = _fit(n, y)
        print(f"  {label:<13} a = {a:6.1f} µs   b = {b:5.2f} µs/joint   (log-log slope {p:.2f})")
    for integrator in sorted({c.integrator for c in done}):
        group = [c for c in done if c.integrator == integrator]
        if len({c.n for c in group}) < 2:
            continue
        ng = np.array([c.n for c in group], dtype=float)
        a, b, _ = _fit(ng, np.array([min(c.tick) for c in group]))
        af, bf, _ = _fit(ng, np.array([min(c.floor) for c in group]))
        print(
            f"  {integrator + ' only':<13} tick a = {a:5.1f}, b = {b:5.2f} µs/joint; "
            f"floor a = {af:5.1f}, b = {bf:5.2f} µs/joint ({len(group)} arms)"
        )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--arm-ticks", type=int, default=500, help="ticks per timing of an arm (default 500)"
    )
    parser.add_argument(
        "--arm-rounds", type=int, default=7, help="interleaved rounds over the arms (default 7)"
    )
    parser.add_argument(
        "--arm", action="append", metavar="NAME", help="only this arm (repeatable; main names)"
    )


def run(args: argparse.Namespace) -> None:
    cases = prepare(args.arm)
    measure(cases, args.arm_rounds, max(args.arm_ticks, 2))
    report(cases, args.arm_rounds, max(args.arm_ticks, 2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    run(parser.parse_args())


if __name__ == "__main__":
    main()
