"""``ftic robots [--json] [--all]``: the arms ftic runs, from example-robot-data's catalogue.

A table, one row per arm, as wide as the terminal (``COLUMNS``, else 100 columns when the output
is not a terminal; at least 80): its name, controlled DOF, joint types (``7R``, ``13R 1P 4C``),
the default interaction frame, the joints locked by default counted by reason (gripper, wheel,
mimic…), and where the home configuration comes from. A field too long for its column is
abridged with ``…``; the URDF file and the other names an arm answers to come when the
terminal is wide enough. ``--json`` prints every field in full, as a JSON array.

Arms only, by default: floating-base robots (legged robots, humanoids…) are not arms and run
only with ``robot.fixed_base: true``; ``--all`` lists them too, marked ``*``, and the models
ftic refuses, with the reason. See :mod:`ftic.robot.catalogue`.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from collections import Counter
from itertools import product
from typing import Any

from ftic.robot.catalogue import catalogue, catalogue_json
from ftic.robot.example_data import model_files

HEADERS = ("arm", "DOF", "joints", "frame", "locked", "home", "also", "source")
"""The table's columns; the last three give way first (``also``: the other names)."""

FLEXIBLE = ("frame", "locked", "home")
"""The columns abridged to fit, down to ``MIN_WIDTH``."""

MIN_WIDTH = 9
GAP = "  "
LETTERS = {"revolute": "R", "prismatic": "P", "continuous": "C"}
MOVES = (
    (", moved off a singularity", " +s"),
    (", moved until gravity is within half the effort limits", " +g"),
)
LEGEND = (
    "joints: R revolute, P prismatic, C continuous",
    "home: an SRDF state or mid-range; +s moved off a singularity, +g until gravity",
    "      is within half the effort limits",
    "'ftic robots --json' has every field in full (the joints, source and aliases)",
)
FLOATING = "*"
FLOATING_LEGEND = "* a floating-base robot: runs with robot.fixed_base: true"


def _joints(entry: Any) -> str:
    """``7R``, ``13R 1P 4C``."""
    counts = Counter(entry.joint_types)
    return " ".join(f"{counts[k]}{letter}" for k, letter in LETTERS.items() if counts[k])


def _locks(entry: Any) -> str:
    """The default locks counted by reason: ``2 gripper`` (a mimic of a locked joint counts
    with it; ``--json`` names each joint and its reason)."""

    def reason(joint: str) -> str:
        why = entry.lock_reasons.get(joint, "?")
        driver = why.removeprefix("mimic of ") if why.startswith("mimic of ") else None
        if driver in entry.locked and not entry.lock_reasons.get(driver, "").startswith("mimic"):
            return str(entry.lock_reasons[driver])
        return why.split(" of ")[0]

    reasons = Counter(reason(joint) for joint in entry.locked)
    return ", ".join(f"{n} {why}" for why, n in reasons.items()) or "none"


def _home(entry: Any) -> str:
    """``'default'`` (an SRDF state), ``mid-range +s`` (the legend says what marks mean)."""
    how = entry.home_source
    if how.startswith("SRDF ") and " state " in how:
        how = how.split(" state ", 1)[1]
    how = how.replace("middle of the joint limits", "mid-range")
    for words, mark in MOVES:
        how = how.replace(words, mark)
    return how


def row(entry: Any) -> dict[str, str]:
    """One arm's fields, as the table shows them in full."""
    cells = {"arm": entry.name, "also": ", ".join(entry.aliases)}
    cells["source"] = model_files().relative(entry.source)
    if entry.error is not None:
        floating = " (a floating-base robot too)" if entry.floating_base else ""
        cells["DOF"] = "-"
        cells["joints"] = f"refused{floating}: {entry.error}"
        return cells
    cells.update(DOF=str(entry.dof), joints=_joints(entry), frame=entry.frame or "")
    cells.update(locked=_locks(entry), home=_home(entry))
    if entry.floating_base:
        cells["arm"] += " " + FLOATING
    return cells


def abridge(text: str, width: int) -> str:
    """``text`` cut to ``width`` characters, the cut marked ``…``."""
    return text if len(text) <= width else text[: max(width - 1, 0)] + "…"


def _widths(rows: list[dict[str, str]], width: int) -> dict[str, int]:
    """Each shown column's width: the optional columns dropped, then the flexible ones
    narrowed until a row fits ``width``, so as to abridge the fewest cells."""
    shaped = [r for r in rows if r.get("DOF") != "-"]  # a refusal runs over the row
    natural = {h: max([len(h)] + [len(r.get(h, "")) for r in shaped]) for h in HEADERS}
    shown = [h for h in HEADERS if natural[h] > len(h) or h not in ("also", "source")]
    for optional in ("source", "also"):
        total = sum(natural[h] for h in shown) + len(GAP) * (len(shown) - 1)
        if total > width and optional in shown:
            shown.remove(optional)
    widths = {h: natural[h] for h in shown}
    fixed = sum(w for h, w in widths.items() if h not in FLEXIBLE)
    budget = width - fixed - len(GAP) * (len(shown) - 1)
    if budget >= sum(natural[h] for h in FLEXIBLE):
        return widths
    lengths = {h: [len(r.get(h, "")) for r in shaped] for h in FLEXIBLE}
    best: tuple[int, int, tuple[int, ...]] | None = None
    spans = [range(min(MIN_WIDTH, natural[h]), natural[h] + 1) for h in FLEXIBLE]
    for choice in product(*spans):  # fewest abridged cells, then the widest frame column
        if sum(choice) > budget:
            continue
        cut = sum(n > w for h, w in zip(FLEXIBLE, choice, strict=True) for n in lengths[h])
        if best is None or (cut, -choice[0]) < best[:2]:
            best = (cut, -choice[0], choice)
    chosen = best[2] if best else tuple(min(MIN_WIDTH, natural[h]) for h in FLEXIBLE)
    widths.update(zip(FLEXIBLE, chosen, strict=True))
    return widths


def table(entries: list[Any], width: int) -> str:
    """The entries as a table of at most ``width`` columns (``ftic robots``)."""
    rows = [row(e) for e in entries]
    widths = _widths(rows, width)
    last = list(widths)[-1]

    def render(cells: dict[str, str]) -> str:
        if cells.get("DOF") == "-":  # refused: the reason over the rest of the row
            head = f"{cells['arm']:<{widths['arm']}}{GAP}{'-':>{widths['DOF']}}{GAP}"
            return head + abridge(cells["joints"], width - len(head))
        parts = []
        for h, w in widths.items():
            text = abridge(cells.get(h, ""), w)
            parts.append(f"{text:>{w}}" if h == "DOF" else text if h == last else f"{text:<{w}}")
        return GAP.join(parts).rstrip()

    lines = [render({h: h for h in widths})] + [render(r) for r in rows]
    legend = LEGEND if all(not e.floating_base for e in entries) else (FLOATING_LEGEND, *LEGEND)
    return "\n".join(lines + [""] + [abridge(line, width) for line in legend])


def terminal_width() -> int:
    """The terminal's width (``COLUMNS`` first), 100 when not a terminal, at least 80."""
    return max(80, shutil.get_terminal_size((100, 24)).columns)


def main(args: argparse.Namespace) -> int:

    entries = [e for e in catalogue() if args.all or e.is_arm]
    text = catalogue_json(entries) if args.json else table(entries, terminal_width())
    try:
        print(text, flush=True)
    except BrokenPipeError:  # ftic robots | head: the reader is done
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    return 0
