"""``ftic check-gains CONFIG [--dc VALUE] [--from-run DIR] [--json]``: the paper's theory.

For each segment's mode: the inequalities of (16) with both sides, Q (23), A − E (25, 28) and
B (26) with their smallest eigenvalues, λ1, λ2 and the settling-time bound of (32), the
condition on k1 under (17), and ϕ's transition time at each switch (:mod:`ftic.gains`).
Without ``--dc``, d_c is estimated from a run of the scenario (or the log of ``--from-run``).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from .common import checked, held_warnings, release
from .run import override_option

_dc = checked(float, lambda x: x >= 0 and math.isfinite(x), "a number ≥ 0")


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser("check-gains", help="check a scenario's gains against eqs. (16)-(32)")
    p.add_argument("config", help="scenario YAML file or the name of a shipped scenario")
    p.add_argument("--dc", type=_dc, help="bound d_c on |ḋ| [rad/s³] (default: estimated)")
    p.add_argument("--from-run", type=Path, help="estimate d_c from this run folder's log.npz")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    override_option(p)
    return p


def evaluate(config: str, overrides: list[str], dc: float | None, from_run: Path | None) -> dict:
    from ..errors import SimulationDiverged
    from ..experiment import build
    from ..gains import check, result_from_log
    from ..logfile import read_log
    from ..scenario import load_scenario
    from .run import config_path

    path = config_path(config)
    with held_warnings() as caught:
        experiment = build(load_scenario(path, overrides))
    release(caught)
    if from_run is not None:
        log = read_log(from_run / "log.npz", nq=experiment.robot.nq)
        result = result_from_log(log, experiment)
        source = f"the run in {from_run}/"
    else:
        try:
            result = experiment.run()
        except SimulationDiverged as exc:
            result = exc.result
        source = "a run of the scenario"
    return check(experiment, result, dc, source)


def main(args: argparse.Namespace) -> int:
    from ..gains import report_text

    doc = evaluate(args.config, args.overrides, args.dc, args.from_run)
    print(json.dumps(doc, indent=2) if args.json else report_text(doc))
    return 0
