"""``ftic compare CONFIG [--controllers a,b,…] [--phi on|off] [--out DIR] [--scales S,…]
[--workers N] [--robot R]``: one scenario, several controllers (on another arm with
``--robot``, as ``ftic run --robot``).

Runs the scenario once per controller (:data:`ftic.study.comparison.CONTROLLERS`; by default all of
them) and writes into ``DIR`` (default ``results/<scenario name>_compare/``) each run's folder,
``comparison.json``, ``comparison.png`` (Fig. 6 of the paper: each mode's error, the torques
around each switch), and prints a table (:mod:`ftic.study.comparison`). Every law runs with ϕ
at its switches as the scenario says, or as ``--phi`` says for all (``ftic_no_phi`` never has
it); the table and ``comparison.json`` say which. In a terminal, progress goes to stderr as
``ftic run``'s does.

With ``--scales``, runs each controller family at each gain scale instead, on the sweep runner
(Dask), and writes ``pareto.csv``, ``pareto.png`` and ``pareto.txt`` into ``DIR`` (default
``results/<scenario name>_pareto/``), printing the non-dominated points
(:mod:`ftic.study.pareto`).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from ftic.cli.common import StatusLine, held_warnings, release
from ftic.cli.run import config_path
from ftic.scenario.schema import load_scenario, robot_overrides
from ftic.study.comparison import compare, parse_controllers, phi_overrides, table
from ftic.study.pareto import parse_scales, run_pareto


def main(args: argparse.Namespace) -> int:

    names = parse_controllers(args.controllers)
    args.overrides = [*robot_overrides(args.robot), *args.overrides, *phi_overrides(args.phi)]
    path = config_path(args.config)
    with held_warnings() as caught:
        scenario = load_scenario(path, args.overrides)  # refuse bad input before any run
    release(caught)
    # with --robot the default folder names the arm, as ftic run's does
    label = scenario.name if args.robot is None else f"{scenario.name}_{_arm(args.robot)}"
    if args.scales is not None:
        return _pareto(args, names, path, label)
    out = args.out if args.out is not None else Path("results") / f"{label}_compare"
    status = StatusLine(f"comparing {label}")  # in a terminal, as ftic run
    with held_warnings() as caught:
        try:
            runs = compare(path, names, out, args.overrides, args.overwrite, status)
        finally:
            status.done()
    release(caught)
    print(table(runs))
    print(f"comparison of {len(runs)} controllers in {out}/ (comparison.json, comparison.png)")
    return 0


def _pareto(args: argparse.Namespace, names: list[str], path: Path, name: str) -> int:
    scales = parse_scales(args.scales)
    out = args.out if args.out is not None else Path("results") / f"{name}_pareto"
    with held_warnings() as caught:
        rows, summary = run_pareto(path, names, scales, out, args.overrides, workers=args.workers)
    release(caught)
    print((out / "pareto.txt").read_text("utf-8"), end="")
    failed = summary.diverged + summary.error
    print(
        f"{len(rows)} runs ({len(names)} controllers × {len(scales)} scales, {failed} failed) in "
        f"{out}/ (pareto.csv, pareto.png, pareto.txt)",
        file=sys.stdout,
    )
    return 0


def _arm(robot: str) -> str:
    """``--robot``'s name for a folder: a catalogue name as given, a URDF file's stem."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", Path(robot).stem).strip("._") or "robot"
