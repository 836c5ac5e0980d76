"""``ftic tune CONFIG [--target certificate|16] [--margin M] [--rounds N] [--after S] [-o FILE]
[--robot R]`` (``--robot``: tuned for another arm, as ``ftic run --robot``; the scenario written
names that arm).

**Target ``certificate``** (the default; :mod:`ftic.analysis.certificate`). Runs the scenario,
measures per mode and joint the range of ``G_jj`` and the ``C`` the run needs
(:func:`ftic.analysis.run_certificate.certificate`), and scales each joint's four STA gains of
the scenario by the smallest factor that the certificate certifies for ``margin × C`` on that
range (:func:`ftic.analysis.certificate.smallest_scale`), at least ``--min-scale`` (default 1: the
certificate promises convergence in some time, not good tracking at 1 kHz; on UR5 the smallest
certified gains, 0.05 times the scenario's, tracked 30 times worse) and never lower than the
round before (a lower scale
raised the ``C`` needed: on Panda the rounds otherwise alternate); re-runs with them and repeats
until the run is certified and the ``C`` it needs moved by less than :data:`STILL` since the
round before. Writes the scenario (``-o FILE`` or stdout; per-joint gains as lists) and exits 0
when it ends certified, 1 otherwise (with the last round written).

**Target ``16``**, the paper's conditions: estimates d_c per mode from a run, chooses the
smallest STA gains of :func:`ftic.analysis.gains.tuned` for it ((16) with the margin, and ``Q``,
``A −
E``, ``B`` positive definite), re-runs with them and repeats, with ``d_c`` never lowered, until
(16) and the proof's matrices hold for the d_c of the tuned run itself. The lumped disturbance
contains ``(M⁻¹M0 − I)(a + ϕ)``, the model's error times the command, so d_c grows with the
gains; when it outgrows them in every round the scenario has no self-consistent gains
(``docs/controllers.md``, "Tuning to (16)"): tune says so in one line, still writes the first
round's gains (the smallest that satisfy (16) for the d_c of the scenario's own gains) with the
facts in the header, and exits with status 1.

In a terminal, each round's progress goes to stderr (its run, then the check), as ``ftic
run``'s does.
"""

from __future__ import annotations

import argparse
import copy
import sys
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ftic.analysis.certificate import smallest_scale
from ftic.analysis.gains import MODE_KEY, check, tuned
from ftic.analysis.metrics import window_max
from ftic.analysis.run_certificate import GAIN_KEYS, TRANSIENT, certificate, joint_gains
from ftic.cli.arguments import MARGIN
from ftic.cli.common import StatusLine, config_path, held_warnings, release
from ftic.errors import SimulationDiverged
from ftic.files import check_output_file, write_atomic
from ftic.scenario.schema import load_scenario, robot_overrides, validate
from ftic.sim.builder import build

#: ``--target certificate``: the run's needed ``C`` has stopped moving when every joint's moved
#: by less than this fraction since the round before.
STILL = 0.1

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


def _run_round(data: dict, base: Path, status: StatusLine | None, label: str) -> tuple[Any, Any]:
    """One round's experiment and its result (a diverged run's too), its progress shown on
    ``status`` as ``label: running 40%``."""
    experiment = build(validate(data, base))
    shown = None if status is None else partial(status, f"{label}: running")
    try:
        result = experiment.run(progress=shown)
    except SimulationDiverged as exc:
        result = exc.result
    return experiment, result


def _say(status: StatusLine | None, label: str) -> None:
    if status is not None:
        status(label)


def search(
    data: dict, base: Path, margin: float, rounds: int, status: StatusLine | None = None
) -> dict[str, Any]:
    """The rounds of tuning: ``{"consistent", "data", "rounds"}``, each round with the gains it
    ran, the d_c per mode its run gives, the check's verdicts and the judged errors (progress
    on ``status``)."""
    data = copy.deepcopy(data)
    dcs: dict[str, float] = {}
    history: list[dict[str, Any]] = []
    for i in range(rounds):
        label = f"round {i + 1}/{rounds}"
        experiment, result = _run_round(data, base, status, label)
        _say(status, f"{label}: (16) and the proof's matrices")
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


def _per_joint(values: list[float]) -> float | list[float]:
    """One number when every joint has it, else the list (the scenario's per-joint form)."""
    rounded = [float(f"{v:.6g}") for v in values]
    return rounded[0] if len(set(rounded)) == 1 else rounded


def search_certificate(
    data: dict,
    base: Path,
    margin: float,
    rounds: int,
    after: float,
    min_scale: float = 1.0,
    status: StatusLine | None = None,
) -> dict[str, Any]:
    """The rounds of tuning to the certificate: ``{"certified", "data", "rounds"}``, each round
    with the gains it ran, per mode the needed ``C`` and the certified ``C`` per joint, the
    verdicts, the scales chosen for the next round and the judged errors (progress on
    ``status``)."""
    data = copy.deepcopy(data)
    history: list[dict[str, Any]] = []
    base_gains: dict[str, dict[str, np.ndarray]] | None = None
    for i in range(rounds):
        label = f"round {i + 1}/{rounds}"
        experiment, result = _run_round(data, base, status, label)
        n = experiment.robot.nv
        if base_gains is None:  # the scenario's own gains: the scale is relative to them
            base_gains = {
                key: {k: np.broadcast_to(np.asarray(g[k], float), (n,)).copy() for k in GAIN_KEYS}
                for key, g in experiment.gains.items()
            }
        _say(status, f"{label}: the certificate")
        cert = certificate(experiment, result, after)
        needs = {mode: [x["C_needed"] for x in m["joints"]] for mode, m in cert["modes"].items()}
        entry: dict[str, Any] = {
            "gains": {k: dict(data["controller"].get(k, {})) for k in ("aim", "pim", "ssm")},
            "C_needed": needs,
            "C_certified": {
                mode: [x["C_certified"] for x in m["joints"]] for mode, m in cert["modes"].items()
            },
            "holds": bool(cert["holds"] and result.complete),
            "complete": bool(result.complete),
            "judged": judged(result),
            "data": copy.deepcopy(data),
        }
        history.append(entry)
        if entry["holds"] and len(history) > 1:
            before = history[-2]["C_needed"]
            moved = [
                abs(c - b) / b
                for mode, cs in needs.items()
                for c, b in zip(cs, before.get(mode, cs), strict=True)
                if b > 0 and np.isfinite(b) and np.isfinite(c)
            ]
            if moved and max(moved) < STILL:
                return {"certified": True, "data": data, "rounds": history}
        scales: dict[str, list[float]] = {}
        _say(status, f"{label}: the smallest certified gains")
        for mode, m in cert["modes"].items():
            key = MODE_KEY[mode]
            spec = data["controller"].setdefault(key, {})
            new: dict[str, list[float]] = {k: [] for k in GAIN_KEYS}
            scales[mode] = []
            for j, x in enumerate(m["joints"]):
                base_j = joint_gains(base_gains[key], j, n)
                need = x["C_needed"]
                found = None
                if np.isfinite(need):
                    found = smallest_scale(base_j, x["g_min"], x["g_max"], margin * need)
                s = found[0] if found is not None else float("nan")
                s = max(s, min_scale)  # the certificate is slow to promise: keep the user's
                if history[0] is not entry:  # never lowered: a lower scale raised the C needed
                    s = max(s, history[-2]["scales"][mode][j])
                scales[mode].append(s)
                chosen = base_j.scaled(s) if np.isfinite(s) else joint_gains(spec, j, n)
                for k in GAIN_KEYS:
                    new[k].append(getattr(chosen, k))
            for k in GAIN_KEYS:
                spec[k] = _per_joint(new[k])
        entry["scales"] = scales
    done = [h for h in history if h["holds"]]
    if done:
        return {"certified": True, "data": done[-1]["data"], "rounds": history}
    return {"certified": False, "data": history[-1]["data"], "rounds": history}


def _needs(entry: dict[str, Any]) -> str:
    return "; ".join(
        f"{mode} C needed {', '.join(f'{c:.3g}' for c in cs)} vs certified "
        f"{', '.join(f'{c:.3g}' for c in entry['C_certified'][mode])}"
        for mode, cs in entry["C_needed"].items()
    )


def main_certificate(args: argparse.Namespace, scenario: Any, path: Path) -> int:
    margin = MARGIN if args.margin is None else args.margin
    after = TRANSIENT if args.after is None else args.after
    progress = StatusLine(f"tuning {scenario.name}")  # in a terminal, as ftic run
    try:
        out = search_certificate(
            scenario.to_dict(), path.parent, margin, args.rounds, after, args.min_scale, progress
        )
    finally:
        progress.done()
    hist = out["rounds"]
    last = next(h for h in reversed(hist) if h["data"] == out["data"])
    errs = ", ".join(f"{k}: {v:.3g}" for k, v in last["judged"].items())
    trail = " → ".join("/".join(f"{max(cs):.3g}" for cs in h["C_needed"].values()) for h in hist)
    if out["certified"]:
        line = (
            f"the certificate holds for the tuned run after {len(hist)} rounds "
            f"({_needs(last)}); largest C needed per mode over the rounds {trail}; last-second "
            f"errors {errs}"
        )
        status = 0
    else:
        line = (
            f"no certified gains after {len(hist)} rounds ({_needs(last)}); largest C needed "
            f"per mode over the rounds {trail}; last-second errors {errs}"
        )
        status = 1
    header = f"# 'ftic tune' (certificate, margin {margin:g}, after {after:g} s): {line}\n"
    text = yaml.safe_dump(out["data"], sort_keys=False, allow_unicode=True)
    _write_tuned(args.output, header + text, line)
    return status


def _dc_trail(history: list[dict[str, Any]]) -> str:
    modes = list(history[0]["d_c"])
    return "; ".join(
        f"{mode} " + " → ".join(f"{h['d_c'].get(mode, float('nan')):.4g}" for h in history)
        for mode in modes
    )


def main(args: argparse.Namespace) -> int:
    path = config_path(args.config)
    if args.output is not None:  # before any round: a link, a FIFO, the config, no write access
        check_output_file(args.output, [path], "output")
    with held_warnings() as caught:
        scenario = load_scenario(path, robot_overrides(args.robot))
    release(caught)
    if args.target == "certificate":
        return main_certificate(args, scenario, path)
    args.margin = 1.1 if args.margin is None else args.margin
    progress = StatusLine(f"tuning {scenario.name}")
    try:
        out = search(scenario.to_dict(), path.parent, args.margin, args.rounds, progress)
    finally:
        progress.done()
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
    _write_tuned(args.output, header + text, line)
    return status


def _write_tuned(output: Path | None, text: str, line: str) -> None:
    """The tuned scenario to ``output`` (atomically; stdout for ``None``), and ``line`` on
    stderr."""
    if output is None:
        sys.stdout.write(text)
    else:
        write_atomic(output, text.encode())
    print(f"ftic tune: {line}" + (f" (wrote {output})" if output else ""), file=sys.stderr)
