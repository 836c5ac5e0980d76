"""Sweep scaling. Run: ``python benchmarks/sweep.py`` (about 2-3 minutes on 2 cores).

Runs the 64 points of ``sweeps/paper_robustness.yaml`` (the paper's 20 s scenario, a random
nominal-model error each) through :func:`ftic.study.sweep.run_sweep` on a local cluster of 1 worker,
then of 2 workers (``--order 2,1`` for the other order; ``--rounds R`` repeats both,
interleaved, and keeps the fastest of each), and prints:

* each run's time from the first point submitted to the last result (cluster start-up and
  worker warm-up apart, printed on their own), and the speed-up of 2 workers over 1;
* each point's wall and CPU time on its worker: wall above CPU means the cores were shared
  with other work (then no worker count scales);
* the per-point scheduling overhead: the time a worker slot spends on a point beyond the point
  itself, ``(elapsed × workers − Σ point wall times) / points``, for the same runs, and for 64
  points of 10 ms of simulation, where the overhead is nearly all there is.

Nothing is asserted; absolute times depend on the machine (printed) and on its load (the load
average is printed before and after): the ratios are the figures to compare.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from ftic.study.sweep import Point, Summary, Sweep, load_sweep, points, run_sweep


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{platform.machine()}, {len(os.sched_getaffinity(0))} cores ({model}), "
        f"Python {platform.python_version()}"
    )


def run(sweep: Sweep, pts: list[Point], workers: int, root: Path) -> Summary:
    out = root / f"w{workers}-{time.monotonic_ns()}"
    return run_sweep(sweep, pts, out, workers=workers, keep="none", figure=False)


def overhead(s: Summary) -> float:
    """Seconds per point a worker slot spends beyond the point's own wall time."""
    return (s.elapsed * s.workers - sum(s.task_times)) / len(s.task_times)


def report(label: str, s: Summary) -> None:
    wall, cpu = statistics.mean(s.task_times), statistics.mean(s.cpu_times)
    print(
        f"{label:<24} {s.workers} worker(s): {len(s.task_times)} points in {s.elapsed:6.2f} s "
        f"(start-up {s.startup:4.1f} s); per point on its worker {wall * 1e3:6.1f} ms wall, "
        f"{cpu * 1e3:6.1f} ms CPU; overhead {overhead(s) * 1e3:5.1f} ms per point"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=64, help="use the first N points")
    parser.add_argument("--order", default="1,2", help="worker counts, in the order run")
    parser.add_argument(
        "--rounds", type=int, default=1, help="interleaved rounds; the fastest of each is kept"
    )
    args = parser.parse_args()
    print(f"machine: {machine()}; load average {os.getloadavg()[0]:.2f}")
    sweep = load_sweep("paper_robustness")
    t0 = time.perf_counter()
    pts = points(sweep)[: args.points]
    print(f"validated {len(pts)} points in {time.perf_counter() - t0:.2f} s")
    orders = [int(w) for w in args.order.split(",")]
    with tempfile.TemporaryDirectory(prefix="ftic-bench-sweep-") as tmp:
        root = Path(tmp)
        results: dict[int, Summary] = {}
        for _ in range(args.rounds):
            for w in orders:
                s = run(sweep, pts, w, root)
                report("paper_robustness (20 s)", s)
                if w not in results or s.elapsed < results[w].elapsed:
                    results[w] = s
        if 1 in results and 2 in results:
            print(
                f"speed-up, 2 workers over 1: {results[1].elapsed / results[2].elapsed:.2f}x "
                f"(ideal 2; the time per point on its worker went from "
                f"{statistics.mean(results[1].task_times) * 1e3:.0f} to "
                f"{statistics.mean(results[2].task_times) * 1e3:.0f} ms)"
            )
        short = Sweep(
            sweep.path,
            sweep.name,
            sweep.spec.model_copy(update={"set": {**sweep.spec.set, "sim.duration": 0.01}}),
            sweep.base,
            sweep.robots,
        )
        tiny = points(short)[: args.points]
        report("10 ms points", run(short, tiny, 2, root))
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
