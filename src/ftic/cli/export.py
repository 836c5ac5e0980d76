"""``ftic export DIR --to csv|hdf5|parquet [--out FILE]``: a run's log as a table.

One row per tick, columns ``t``, ``mode``, ``law``, ``q.<joint>``…, with units (see
:mod:`ftic.export` for where each format keeps them and how to read them back).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .common import held_warnings

FORMATS = ("csv", "hdf5", "parquet")  # ftic.export.FORMATS, without importing numpy for --help


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser("export", help="write a run's log.npz as CSV, HDF5 or Parquet")
    p.add_argument("folder", type=Path, help="output folder of an ftic run")
    p.add_argument(
        "--to",
        dest="fmt",
        choices=FORMATS,
        default="csv",
        help="csv (units on a commented first line), hdf5 (extra [hdf5]), parquet "
        "(extra [parquet]); default csv",
    )
    p.add_argument("--out", type=Path, help="file to write (default: DIR/log.<csv|h5|parquet>)")
    return p


def _joint_types(folder: Path) -> list[str] | None:
    """The kinds of the run's joints, from its scenario.yaml; ``None`` if it cannot be built."""
    from ..errors import FticError

    try:
        from ..experiment import scenario_robot
        from ..scenario import load_scenario

        with held_warnings():
            return list(scenario_robot(load_scenario(folder / "scenario.yaml")).joint_types)
    except (FticError, OSError, ValueError):
        return None


def main(args: argparse.Namespace) -> int:
    from ..export import export_log

    written = export_log(args.folder, args.fmt, args.out, _joint_types(args.folder))
    print(f"wrote {written}", file=sys.stderr)
    return 0
