"""``ftic compare CONFIG [--controllers a,b,…] [--out DIR]``: one scenario, several controllers.

Runs the scenario once per controller (:data:`ftic.comparison.CONTROLLERS`; by default all of
them) and writes into ``DIR`` (default ``results/<scenario name>_compare/``) each run's folder,
``comparison.json``, ``comparison.png`` (Fig. 6 of the paper: each mode's error, the torques
around each switch), and prints a table (:mod:`ftic.comparison`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import held_warnings, release
from .run import override_option


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "compare", help="run a scenario with several controllers and compare them (Fig. 6)"
    )
    p.add_argument("config", help="scenario YAML file or the name of a shipped scenario")
    p.add_argument(
        "--controllers",
        help="comma-separated: ftic, ftic_no_phi, adaptive, ctc, pd_gravity, smc, sta "
        "(default: all)",
    )
    p.add_argument("--out", type=Path, help="output folder (default: results/<name>_compare/)")
    override_option(p)
    p.add_argument("--overwrite", action="store_true", help="write into a foreign folder")
    return p


def main(args: argparse.Namespace) -> int:
    from ..comparison import compare, parse_controllers, table
    from ..scenario import load_scenario
    from .run import config_path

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
