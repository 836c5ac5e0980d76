"""``ftic check-gains CONFIG [--dc VALUE] [--from-run DIR] [--json]``: the paper's theory.

For each segment's mode: the inequalities of (16) with both sides, Q (23), A − E (25, 28) and
B (26) with their smallest eigenvalues, λ1, λ2 and the settling-time bound of (32), the
condition on k1 under (17), and ϕ's transition time at each switch (:mod:`ftic.analysis.gains`).
Without ``--dc``, d_c is estimated from a run of the scenario (or the log of ``--from-run``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ftic.analysis.gains import check, report_text, result_from_log
from ftic.cli.common import held_warnings, release
from ftic.cli.run import config_path
from ftic.errors import SimulationDiverged
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build
from ftic.sim.logfile import read_log


def evaluate(config: str, overrides: list[str], dc: float | None, from_run: Path | None) -> dict:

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

    doc = evaluate(args.config, args.overrides, args.dc, args.from_run)
    print(json.dumps(doc, indent=2) if args.json else report_text(doc))
    return 0
