"""``ftic sweep FILE [--out DIR] [--scheduler ADDRESS] [--workers N] [--keep …] [--robot R …]
[--samples N] [--set KEY=VALUE …]``.

Runs every point of a sweep file (see :mod:`ftic.study.sweep`) on a Dask cluster: a local one, one
single-threaded worker process per core (or ``--workers``), or the running cluster at
``--scheduler tcp://host:8786``. Every point is validated first: a bad one is one ``error: …``
line (exit 2) naming the file, the point and the key, and nothing runs.

Writes into ``DIR`` (default ``results/<sweep name>/``): ``results.csv`` (rewritten as points
finish), ``results.parquet`` (with pyarrow), ``sweep.yaml``, ``sweep.png`` and, per ``--keep``,
``points/<folder>/``. A point that diverges or fails is a row with its status; the sweep goes
on. Rerunning a killed sweep skips the points already done. Progress goes to stderr.

Exit codes: 0 every point has a row (whatever its status); 2 bad input or an unusable folder or
scheduler; 130 / 143 interrupted (the points done are kept: rerun to resume).

A quick trial: ``--samples N`` draws N random points instead of the file's count (the full
sweep's first N: rerun without it into the same folder and they are not run again), ``--set
KEY=VALUE`` fixes a value for every point (``--set sim.duration=9``); ``sweep.yaml`` records
both.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ftic.cli.common import exit_code, held_warnings, print_error, release, signal_name
from ftic.errors import ConfigError
from ftic.study.sweep import (
    SweepFolder,
    Workers,
    check_scheduler,
    load_sweep,
    points,
    probe_scheduler,
    run_sweep,
)


class _Printer:
    """Progress on stderr: one line rewritten in place on a terminal, else a line every 5 s."""

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.last = 0.0
        self.text = ""

    def __call__(self, state: Any) -> None:
        text = state.line()
        now = time.monotonic()
        finished = state.skipped + state.done == state.total
        if self.tty:
            print(f"\r{text:<78}", end="\n" if finished else "", file=sys.stderr, flush=True)
        elif finished or (text != self.text and now - self.last >= 5.0):
            print(text, file=sys.stderr, flush=True)
            self.last = now
        self.text = text


class _Validating:
    """Progress of the validation on stderr, from 2 s on: the points checked and the time left,
    a line every 5 s (rewritten in place every 0.5 s on a terminal)."""

    def __init__(self, name: str, total: int, clock: Callable[[], float] = time.monotonic):
        self.name, self.total, self.clock = name, total, clock
        self.tty = sys.stderr.isatty()
        self.start = clock()
        self.due = self.start + 2.0
        self.shown = False

    def __call__(self, done: int) -> None:
        now = self.clock()
        if now < self.due or done >= self.total:
            return
        each = (now - self.start) / done
        left = each * (self.total - done)
        text = (
            f"{self.name}: validating the points: {done:,} of {self.total:,} "
            f"({each * 1e3:.0f} ms each; about {_duration(left)} left)"
        )
        if self.tty:
            print(f"\r{text:<78}", end="", file=sys.stderr, flush=True)
        else:
            print(text, file=sys.stderr, flush=True)
        self.shown = True
        self.due = now + (0.5 if self.tty else 5.0)

    def end(self) -> None:
        """End the line rewritten in place, if any."""
        if self.tty and self.shown:
            print(file=sys.stderr, flush=True)


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _validated(sweep: Any, pool: Workers) -> list[Any]:
    """The sweep's points, validated with progress. The cluster starts once the first point is
    valid, and its workers start while the others are validated; a cluster that could not start
    stops the validation at once (a scheduler that cannot be reached is known in seconds)."""
    started = time.perf_counter()
    shown = _Validating(sweep.name, sweep.size)

    def on_point(done: int) -> None:
        pool.start()
        pool.check()
        shown(done)

    with held_warnings() as caught:
        try:
            pts = points(sweep, on_point)
        finally:
            shown.end()
    release(caught)
    print(
        f"{sweep.name}: {len(pts)} points validated in {time.perf_counter() - started:.1f} s",
        file=sys.stderr,
        flush=True,
    )
    return pts


def main(args: argparse.Namespace) -> int:

    if args.scheduler is not None and args.workers is not None:
        raise ConfigError(
            "--workers sets the size of the local cluster; a cluster at --scheduler has its own"
        )
    check_scheduler(args.scheduler)
    sweep = load_sweep(args.file, args.robot, args.samples, args.overrides)
    out: Path = args.out if args.out is not None else Path("results") / sweep.name
    SweepFolder.check(out)  # the cheap arguments first: validating can take minutes
    if args.scheduler is not None:
        probe_scheduler(args.scheduler)  # under a second when it answers
    pts: list[Any] | None = None
    try:
        with Workers(args.scheduler, args.workers, start=False) as pool:
            pts = _validated(sweep, pool)
            summary = run_sweep(
                sweep,
                pts,
                out,
                keep=args.keep,
                progress=_Printer(),
                figure=not args.no_figure,
                pool=pool,
            )
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", None)
        if pts is None:
            print_error(f"interrupted by {signal_name(signum)} while validating the points")
        else:
            print_error(
                f"interrupted by {signal_name(signum)}; the points done are in "
                f"{out}/results.csv: rerun the same command to resume"
            )
        return exit_code(signum)
    resumed = f" ({summary.skipped} done before)" if summary.skipped else ""
    plural = "s" if summary.workers != 1 else ""
    where = f"on {summary.workers} worker{plural}" if summary.workers else "(nothing left to run)"
    print(
        f"{sweep.name}: {summary.total} points{resumed}: {summary.ok} ok, {summary.diverged} "
        f"diverged, {summary.error} error; {summary.elapsed:.1f} s {where}; "
        f"results in {out}/results.csv"
    )
    return 0
