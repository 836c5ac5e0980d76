"""``ftic check-gains CONFIG [--dc VALUE] [--from-run DIR] [--after S] [--json] [--strict]
[--robot R]`` (``--robot``: on another arm, as ``ftic run --robot``).

Two reports, side by side. The paper's theory: for each segment's mode, the inequalities of
(16) with both sides, Q (23), A − E (25, 28) and B (26) with their smallest eigenvalues, λ1, λ2
and the settling-time bound of (32), the condition on k1 under (17), and ϕ's transition time
at each switch (:mod:`ftic.analysis.gains`); without ``--dc``, d_c is estimated from a run of
the scenario (or the log of ``--from-run``). And the certificate
(:mod:`ftic.analysis.certificate`): per mode and joint, the range of the input gain ``G_jj`` of
``G = M⁻¹M0`` and the ``C`` the run needs, from ``ẇ`` and ``ϕ̇``, against the largest ``C`` the
gains certify (an SDP).

Exit status 0 after the report; with ``--strict``, 1 when the certificate does not hold in
some mode (for a user's CI).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ftic.analysis.certificate import CertificateUnavailable
from ftic.analysis.gains import check, report_text, result_from_log
from ftic.analysis.run_certificate import TRANSIENT, certificate, certificate_text
from ftic.cli.common import config_path, held_warnings, release
from ftic.errors import SimulationDiverged
from ftic.files import show_path
from ftic.scenario.schema import load_scenario, robot_overrides
from ftic.sim.builder import build
from ftic.sim.logfile import LogError, read_log


def evaluate(
    config: str,
    overrides: list[str],
    dc: float | None,
    from_run: Path | None,
    after: float | None = None,
) -> dict:
    path = config_path(config)
    with held_warnings() as caught:
        experiment = build(load_scenario(path, overrides))
    release(caught)
    if from_run is not None:
        log = read_log(from_run / "log.npz", nq=experiment.robot.nq)
        try:
            result = result_from_log(log, experiment)
        except LogError as exc:
            where = show_path(from_run / "log.npz")
            raise LogError(f"{where} is not a valid log of its scenario: {exc}") from None
        source = f"the run in {from_run}/"
    else:
        try:
            result = experiment.run()
        except SimulationDiverged as exc:
            result = exc.result
        source = "a run of the scenario"
    doc = check(experiment, result, dc, source)
    try:
        doc["certificate"] = certificate(experiment, result, TRANSIENT if after is None else after)
    except CertificateUnavailable as exc:  # the (16) report stands without it
        doc["certificate"] = {"holds": False, "available": False, "error": str(exc), "modes": {}}
    return doc


def plain(x: Any) -> Any:
    """``x`` for strict JSON: NumPy scalars and arrays as Python numbers and lists, NaN and
    infinities as ``null``."""
    if isinstance(x, dict):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return plain(x.tolist())
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def main(args: argparse.Namespace) -> int:
    overrides = robot_overrides(args.robot) + args.overrides
    doc = evaluate(args.config, overrides, args.dc, args.from_run, args.after)
    if args.json:
        print(json.dumps(plain(doc), indent=2, allow_nan=False))
    elif doc["certificate"].get("available", True):
        print(report_text(doc) + "\n" + certificate_text(doc["certificate"]))
    else:
        print(report_text(doc) + f"\n\ncertificate: not computed: {doc['certificate']['error']}")
    return 1 if args.strict and not doc["certificate"]["holds"] else 0
