"""``ftic tune CONFIG [--margin M] [-o FILE]``: gains that satisfy (16) with a margin.

Estimates d_c per mode from a run, chooses the STA gains of :func:`ftic.gains.tuned` for it,
re-runs with them and repeats (d_c grows with the gains: the disturbance includes the model's
error times the command) until (16) holds for the d_c of the tuned run itself, at most
:data:`ROUNDS` times. Writes the scenario, everything else kept, to FILE or stdout.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from . import held_warnings, release

#: Rounds of estimate → tune → run.
ROUNDS = 12


def _margin(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 1, got {text!r}") from None
    if not value > 1 or value > 100:
        raise argparse.ArgumentTypeError(f"expected a number in (1, 100], got {text!r}")
    return value


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser("tune", help="write a scenario whose gains satisfy eq. (16)")
    p.add_argument("config", help="scenario YAML file or the name of a shipped scenario")
    p.add_argument(
        "--margin", type=_margin, default=1.1, help="factor over each bound (default 1.1)"
    )
    p.add_argument("-o", "--output", type=Path, help="write the scenario here (default: stdout)")
    return p


def main(args: argparse.Namespace) -> int:
    import yaml

    from ..errors import FticError, SimulationDiverged
    from ..experiment import build
    from ..gains import MODE_KEY, check, tuned
    from ..scenario import load_scenario, validate
    from .run import config_path

    path = config_path(args.config)
    with held_warnings() as caught:
        scenario = load_scenario(path)
    release(caught)
    data = scenario.to_dict()
    dcs: dict[str, float] = {}
    doc: dict = {}
    for _ in range(ROUNDS):
        s = validate(data, path.parent)
        experiment = build(s)
        try:
            result = experiment.run()
        except SimulationDiverged as exc:
            result = exc.result
        doc = check(experiment, result)
        if doc["holds"] and result.complete:
            break
        for m in doc["modes"]:
            key = MODE_KEY[m["mode"]]
            dcs[key] = max(dcs.get(key, 0.0), m["d_c_estimated"])
        for key, dc in dcs.items():
            data["controller"][key].update(tuned(dc, args.margin, l2=0.5))
    else:
        raise FticError(f"no gains found in {ROUNDS} rounds: d_c keeps growing with the gains")
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    note = ", ".join(f"{m['mode']} d_c = {m['d_c']:.4g}" for m in doc["modes"])
    header = f"# tuned by 'ftic tune' (margin {args.margin:g}): (16) holds for {note}\n"
    if args.output is None:
        sys.stdout.write(header + text)
    else:
        args.output.write_text(header + text)
        print(f"wrote {args.output} ({note})", file=sys.stderr)
    return 0
