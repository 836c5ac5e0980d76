"""A sweep as a user runs it, end to end. Run: ``python benchmarks/sweep_command.py`` (about a
minute on 2 cores).

Times ``ftic sweep paper_robustness --samples 16 --workers W`` (16 points of the paper's 20 s
scenario, each with its random model error; the figure and the tables included) on 1 and on 2
workers, in interleaved rounds (``--rounds``, default 3), as wall time from the command's start
to its exit: Python's start-up, the validation, the cluster's start and close and the outputs
are all in it, which is what a user waits for. Prints each run, then the min and median per
worker count and the speed-up of 2 workers over 1 (min over min, median over median), with the
load average before and after: on a machine whose cores are busy with other work no worker
count scales, and the load average says so.

Nothing is asserted.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sweep import machine  # benchmarks/sweep.py

#: ``ftic`` as the command line runs it, from this interpreter.
FTIC = [sys.executable, "-c", "import sys; from ftic.cli import main; sys.exit(main())"]


def run(workers: int, samples: int, root: Path) -> float:
    """Seconds of wall time of one ``ftic sweep`` on ``workers`` workers."""
    out = root / f"w{workers}-{time.monotonic_ns()}"
    command = [*FTIC, "sweep", "paper_robustness", "--samples", str(samples)]
    command += ["--workers", str(workers), "--out", str(out)]
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=16, help="points of the sweep")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds")
    args = parser.parse_args()
    print(f"machine: {machine()}; load average {os.getloadavg()[0]:.2f}")
    times: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="ftic-bench-sweep-command-") as tmp:
        run(1, 2, Path(tmp))  # the kernels' cache and the OS's file cache, once
        for i in range(args.rounds):
            for w in (1, 2) if i % 2 == 0 else (2, 1):
                times[w].append(run(w, args.samples, Path(tmp)))
                print(f"round {i + 1}: {w} worker(s): {times[w][-1]:.2f} s", flush=True)
    lo = {w: min(t) for w, t in times.items()}
    mid = {w: statistics.median(t) for w, t in times.items()}
    for w in (1, 2):
        print(f"{w} worker(s): min {lo[w]:.2f} s, median {mid[w]:.2f} s")
    print(
        f"speed-up of 2 workers over 1: {lo[1] / lo[2]:.2f}x (min), {mid[1] / mid[2]:.2f}x "
        f"(median); load average after: {os.getloadavg()[0]:.2f}"
    )


if __name__ == "__main__":
    main()
