"""``ftic tune CONFIG [--margin M] [--rounds N] [-o FILE]``: gains that satisfy (16) with a margin.

Estimates d_c per mode from a run, chooses the smallest STA gains of
:func:`ftic.analysis.gains.tuned`
for it ((16) with the margin, and ``Q``, ``A − E``, ``B`` positive definite), re-runs with them
and repeats, with ``d_c`` never lowered, until (16) and the proof's matrices hold for the d_c of
the tuned run itself. The lumped disturbance contains ``(M⁻¹M0 − I)(a + ϕ)``, the model's error
times the command, so d_c grows with the gains; when it outgrows them in every round the
scenario has no self-consistent gains (``docs/controllers.md``, "Tuning to (16)"): tune says so
in one line, still writes the first round's gains (the smallest that satisfy (16) for the d_c
of the scenario's own gains) with the facts in the header, and exits with status 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ftic.analysis.gains import MODE_KEY, check, tuned
from ftic.analysis.metrics import window_max

#: Rounds of run → estimate → tune.
from ftic.cli.common import held_warnings, release
from ftic.cli.run import config_path
from ftic.errors import SimulationDiverged
from ftic.scenario.schema import load_scenario, validate
from ftic.sim.builder import build

#: The error judged over the last second of each mode (``tests/sim/test_simulation.py``).
JUDGED = {"AIM": "e_im", "PIM": "e_p", "SSM": "v"}


def judged(result: Any) -> dict[str, float]:
    """Per segment ``MODE@start``: the judged error's maximum over the segment's last second."""

    return {
        f"{seg.mode.name}@{seg.start:g}": float(
            window_max(result, JUDGED[seg.mode.name], seg.end - 1.0, seg.end + 1e-9)
        )
        for seg in result.segments
    }


def search(data: dict, base: Path, margin: float, rounds: int) -> dict[str, Any]:
    """The rounds of tuning: ``{"consistent", "data", "rounds"}``, each round with the gains it
    ran, the d_c per mode its run gives, the check's verdicts and the judged errors."""
    import copy

    data = copy.deepcopy(data)
    dcs: dict[str, float] = {}
    history: list[dict[str, Any]] = []
    for _ in range(rounds):
        experiment = build(validate(data, base))
        try:
            result = experiment.run()
        except SimulationDiverged as exc:
            result = exc.result
        doc = check(experiment, result)
        history.append(
            {
                "gains": {k: dict(data["controller"][k]) for k in ("aim", "pim", "ssm")},
                "d_c": {m["mode"]: m["d_c_estimated"] for m in doc["modes"]},
                "holds": bool(doc["holds"]),
                "proof_holds": bool(doc["proof_holds"]),
                "complete": bool(result.complete),
                "judged": judged(result),
                "data": copy.deepcopy(data),
            }
        )
        if doc["holds"] and doc["proof_holds"] and result.complete:
            return {"consistent": True, "data": data, "rounds": history}
        for m in doc["modes"]:
            key = MODE_KEY[m["mode"]]
            dcs[key] = max(dcs.get(key, 0.0), m["d_c_estimated"])
        for key, dc in dcs.items():
            l2 = min(float(data["controller"][key].get("l2", 0.5)), 0.5)
            data["controller"][key].update(tuned(dc, margin, l2=l2))
    best = history[1]["data"] if len(history) > 1 else data
    return {"consistent": False, "data": best, "rounds": history}


def _dc_trail(history: list[dict[str, Any]]) -> str:
    modes = list(history[0]["d_c"])
    return "; ".join(
        f"{mode} " + " → ".join(f"{h['d_c'].get(mode, float('nan')):.4g}" for h in history)
        for mode in modes
    )


def main(args: argparse.Namespace) -> int:
    import yaml

    path = config_path(args.config)
    with held_warnings() as caught:
        scenario = load_scenario(path)
    release(caught)
    out = search(scenario.to_dict(), path.parent, args.margin, args.rounds)
    hist = out["rounds"]
    text = yaml.safe_dump(out["data"], sort_keys=False, allow_unicode=True)
    if out["consistent"]:
        last = hist[-1]
        note = ", ".join(f"{k} d_c = {v:.4g}" for k, v in last["d_c"].items())
        errs = ", ".join(f"{k}: {v:.3g}" for k, v in last["judged"].items())
        header = (
            f"# tuned by 'ftic tune' (margin {args.margin:g}): (16), Q, A − E, B hold for {note}\n"
            f"# judged errors over each mode's last second: {errs}\n"
        )
        status, line = 0, f"(16) holds for the tuned run ({note}); last-second errors {errs}"
    else:
        run = hist[1] if len(hist) > 1 else hist[-1]
        errs = ", ".join(f"{k}: {v:.3g}" for k, v in run["judged"].items())
        trail = _dc_trail(hist)
        line = (
            f"no self-consistent gains for (16): d_c grows with the gains over {len(hist)} "
            f"rounds ({trail}), because the lumped disturbance contains (M⁻¹M0 − I)(a + ϕ); "
            "see docs/controllers.md, 'Tuning to (16)'"
        )
        header = (
            f"# 'ftic tune' (margin {args.margin:g}): {line}\n"
            "# These are the smallest gains that satisfy (16) and make Q, A − E, B positive\n"
            "# definite for the d_c of the scenario's own gains; their own run has larger d_c\n"
            f"# ({', '.join(f'{k} {v:.4g}' for k, v in run['d_c'].items())}), so (16) fails "
            f"there. Judged errors over each mode's last second: {errs}\n"
        )
        status = 1
    if args.output is None:
        sys.stdout.write(header + text)
    else:
        args.output.write_text(header + text)
    print(
        f"ftic tune: {line}" + (f" (wrote {args.output})" if args.output else ""), file=sys.stderr
    )
    return status
