"""``ftic compare CONFIG [--controllers a,b,…] [--out DIR]``: one scenario, several controllers.

Runs the scenario once per controller (:data:`ftic.study.comparison.CONTROLLERS`; by default all of
them) and writes into ``DIR`` (default ``results/<scenario name>_compare/``) each run's folder,
``comparison.json``, ``comparison.png`` (Fig. 6 of the paper: each mode's error, the torques
around each switch), and prints a table (:mod:`ftic.study.comparison`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ftic.cli.common import held_warnings, release
from ftic.cli.run import config_path
from ftic.scenario.schema import load_scenario
from ftic.study.comparison import compare, parse_controllers, table


def main(args: argparse.Namespace) -> int:

    names = parse_controllers(args.controllers)
    path = config_path(args.config)
    with held_warnings() as caught:
        scenario = load_scenario(path, args.overrides)  # refuse bad input before any run
    release(caught)
    out = args.out if args.out is not None else Path("results") / f"{scenario.name}_compare"
    with held_warnings() as caught:
        runs = compare(path, names, out, args.overrides, args.overwrite)
    release(caught)
    print(table(runs))
    print(f"comparison of {len(runs)} controllers in {out}/ (comparison.json, comparison.png)")
    return 0
