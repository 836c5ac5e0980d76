"""``ftic robots [--json] [--all]``: the arms ftic runs, from example-robot-data's catalogue.

One line per arm: its name (and the other names it answers to), controlled DOF, joint types, the
default interaction frame, the joints locked by default and why (gripper, wheel, mimic), the home
configuration's source, and the URDF file. ``--json`` prints the same entries as a JSON array.

Arms only, by default: floating-base robots (legged robots, humanoids…) are not arms and run
only with ``robot.fixed_base: true``; ``--all`` lists them too, marked ``floating base``, and the
models ftic refuses, with the reason. See :mod:`ftic.robot.catalogue`.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from ftic.robot.catalogue import catalogue, catalogue_json
from ftic.robot.example_data import model_files


def _locks(entry: Any, shown: int = 3) -> str:
    """The default locks, grouped by reason: ``panda_finger_joint1=0 (gripper), …``; a group of
    more than ``shown`` joints is cut (``--json`` has them all)."""
    if not entry.locked:
        return "none"
    groups: dict[str, list[str]] = {}
    for joint, position in entry.locked.items():
        groups.setdefault(entry.lock_reasons.get(joint, "?"), []).append(f"{joint}={position:.4g}")
    parts = []
    for reason, joints in groups.items():
        more = f", +{len(joints) - shown} more" if len(joints) > shown else ""
        parts.append(f"{', '.join(joints[:shown])}{more} ({reason})")
    return "; ".join(parts)


def line(entry: Any, width: int = 0) -> str:
    """One entry as one line of ``ftic robots``."""

    source = model_files().relative(entry.source)
    aliases = f" (also {', '.join(entry.aliases)})" if entry.aliases else ""
    head = f"{entry.name:<{width}}"
    if entry.error is not None:
        floating = " (a floating-base robot too)" if entry.floating_base else ""
        return f"{head}  refused{floating}: {entry.error}  source={source}{aliases}"
    mark = "  floating base (runs with robot.fixed_base: true)" if entry.floating_base else ""
    return (
        f"{head}  {entry.dof:>2} DOF{mark}  {entry.joint_summary()}  frame={entry.frame}  "
        f"locked={_locks(entry)}  home={entry.home_source}  source={source}{aliases}"
    )


def main(args: argparse.Namespace) -> int:

    entries = [e for e in catalogue() if args.all or e.is_arm]
    width = max((len(e.name) for e in entries), default=0)
    text = catalogue_json(entries) if args.json else "\n".join(line(e, width) for e in entries)
    try:
        print(text, flush=True)
    except BrokenPipeError:  # ftic robots | head: the reader is done
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    return 0
