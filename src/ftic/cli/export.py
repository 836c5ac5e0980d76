"""``ftic export DIR --to csv|hdf5|parquet [--out FILE]``: a run's log as a table.

One row per tick, columns ``t``, ``mode``, ``law``, ``q.<joint>``…, with units (see
:mod:`ftic.outputs.export` for where each format keeps them and how to read them back).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ftic.cli.common import held_warnings
from ftic.errors import FticError
from ftic.outputs.export import export_log
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import scenario_robot


def _joint_types(folder: Path) -> list[str] | None:
    """The kinds of the run's joints, from its scenario.yaml; ``None`` if it cannot be built."""

    try:
        with held_warnings():
            return list(scenario_robot(load_scenario(folder / "scenario.yaml")).joint_types)
    except (FticError, OSError, ValueError):
        return None


def main(args: argparse.Namespace) -> int:

    written = export_log(args.folder, args.fmt, args.out, _joint_types(args.folder))
    print(f"wrote {written}", file=sys.stderr)
    return 0
