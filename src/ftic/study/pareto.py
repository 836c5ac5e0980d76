"""Pareto comparison (``ftic compare CONFIG --scales 0.5,1,2,4,8``): each controller family over
a gain scale, error against actuator cost.

One scale ``s`` multiplies, per family (:data:`SCALED`), the gains that set its bandwidth, each
from the scenario's own value (the paper's, or the schema's default):

* ``ftic``, ``ftic_no_phi``, ``sta``: the super-twisting gains ``l1, l2, l3, l4`` of AIM, PIM and
  SSM (``controller.<mode>.l*``); the surface gain ``k`` and the admittance model are kept;
* ``adaptive``: the damping ``k_d`` and the adaptation gain Γ (``controller.baseline.kd``,
  ``.gamma``);
* ``ctc``, ``pd_gravity``: ``k_p`` and ``k_d``; ``smc``: the switching gain ``k_s`` and ``k_d``.

All the runs are one sweep (:mod:`ftic.study.sweep`, on Dask): a ``zip`` over every scaled key and
the family's own overrides (:data:`ftic.study.comparison.CONTROLLERS`), so that each point sets
every key and its row is reproduced by ``ftic run CONFIG`` with the ``--set`` options it records
(``overrides`` in ``pareto.csv``). Written into the output folder, besides the sweep's files:

* ``pareto.csv``: one row per run: ``controller``, ``scale``, ``phi``, ``overrides``, the status
  and every metric of its ``metrics.json`` (``<segment>.errors.e_a.rms``,
  ``<segment>.actuator.torque_variation``…), then per mode (:func:`mode_figures`) the error's
  RMS over all its segments (``AIM.e_a.rms`` [rad], ``AIM.e_im.rms`` [N·m], ``PIM.e_p.rms``,
  ``SSM.v.rms``), PIM's final error (``PIM.e_p.final``, its last segment's) and the costs summed
  over them (``AIM.torque_variation`` [N·m],
  ``AIM.peak_torque_above_static`` [N·m], the largest);
* ``pareto.png``: per mode's error (:data:`ERRORS`: the RMS, and PIM's final error), its front
  against the torque variation and against the peak of ``|τ − g(q)|`` (log axes where the data
  span a factor 3 or more), one line per family through its scales, the non-dominated points
  ringed;
* ``pareto.txt``: the table of the non-dominated points, per error and cost (also printed).
"""

from __future__ import annotations

import csv
import io
import math
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import yaml

from ftic.errors import ConfigError
from ftic.files import write_atomic
from ftic.scenario.schema import load_scenario, parse_yaml
from ftic.study.comparison import CONTROLLERS, scenario_phi
from ftic.study.sweep import Progress, Summary, load_sweep, points, run_sweep
from ftic.study.sweep_file import cell_text

_STA = tuple(f"controller.{m}.l{i}" for m in ("aim", "pim", "ssm") for i in (1, 2, 3, 4))
#: What a gain scale multiplies, per controller family (module docstring).
SCALED: dict[str, tuple[str, ...]] = {
    "ftic": _STA,
    "ftic_no_phi": _STA,
    "sta": _STA,
    "adaptive": ("controller.baseline.kd", "controller.baseline.gamma"),
    "ctc": ("controller.baseline.kp", "controller.baseline.kd"),
    "pd_gravity": ("controller.baseline.kp", "controller.baseline.kd"),
    "smc": ("controller.baseline.ks", "controller.baseline.kd"),
}
#: The errors a front is drawn for: (mode, error, unit, ``rms`` over the mode's segments or
#: ``final``, at the end of its last one; PIM's RMS is mostly set by ``k``, its final error says
#: whether the law converges).
ERRORS = (
    ("AIM", "e_a", "rad", "rms"),
    ("AIM", "e_im", "N·m", "rms"),
    ("PIM", "e_p", "rad", "rms"),
    ("PIM", "e_p", "rad", "final"),
    ("SSM", "v", "rad/s", "rms"),
)
#: The actuator costs a front is drawn against: (name, label).
COSTS = (
    ("torque_variation", "torque total variation Σ|Δτᵢ| [N·m]"),
    ("peak_torque_above_static", "peak |τ − g(q)| [N·m]"),
)


def parse_scales(text: str) -> list[float]:
    """``0.5,1,2`` as distinct positive scales, in order.

    Raises:
        ConfigError: not a list of numbers > 0.
    """
    try:
        scales = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigError(f"not a list of numbers: {text!r}", "--scales") from None
    if not scales or not all(math.isfinite(s) and s > 0 for s in scales):
        raise ConfigError(f"scales must be numbers > 0, got {text!r}", "--scales")
    return list(dict.fromkeys(scales))


def _get(doc: dict[str, Any], key: str) -> Any:
    node: Any = doc
    for part in key.split("."):
        node = node[part]
    return node


def _times(value: Any, s: float) -> Any:
    if isinstance(value, list):
        return [_times(v, s) for v in value]
    return float(value) * s


def sweep_spec(
    config: Path, names: Sequence[str], scales: Sequence[float], overrides: Sequence[str]
) -> dict[str, Any]:
    """The sweep (as a sweep file's mapping) of every family of ``names`` at every scale."""
    scenario = load_scenario(config, list(overrides))
    doc = scenario.model_dump()
    fixed: dict[str, Any] = {}
    for text in overrides:
        key, _, value = text.partition("=")
        fixed[key.strip()] = parse_yaml(value, key)
    keys = list(dict.fromkeys(k for n in names for k in SCALED[n]))
    own: dict[str, dict[str, str]] = {
        n: dict(x.split("=", 1) for x in CONTROLLERS[n]) for n in names
    }
    own_keys = list(dict.fromkeys(k for n in names for k in own[n]))
    zipped: dict[str, list[Any]] = {k: [] for k in ("controller.type", *own_keys, *keys)}
    for name in names:
        for s in scales:
            for k in own_keys:
                given = own[name].get(k)
                zipped[k].append(_get(doc, k) if given is None else parse_yaml(given, k))
            for k in keys:
                base = _get(doc, k)
                zipped[k].append(_times(base, s) if k in SCALED[name] else base)
    return {
        "description": f"Pareto comparison of {', '.join(names)} over gain scales {list(scales)}",
        "base": str(Path(config).resolve()),
        "set": fixed,
        "zip": zipped,
    }


def run_pareto(
    config: Path,
    names: Sequence[str],
    scales: Sequence[float],
    out: Path,
    overrides: Sequence[str] = (),
    *,
    workers: int | None = None,
    progress: Callable[[Progress], None] | None = None,
) -> tuple[list[dict[str, Any]], Summary]:
    """Run every family of ``names`` at every scale on the sweep runner into ``out``; write
    ``pareto.csv``, ``pareto.png`` and ``pareto.txt``. Returns the rows and the sweep's summary.

    Raises:
        ConfigError: a family without a scale rule, or a point that cannot run.
    """
    unknown = [n for n in names if n not in SCALED]
    if unknown:
        raise ConfigError(f"no gain scale is defined for {unknown[0]!r}", "--controllers")
    spec = sweep_spec(config, names, scales, overrides)
    with tempfile.TemporaryDirectory(prefix="ftic-pareto-") as tmp:
        path = Path(tmp) / f"{Path(config).stem}_pareto.yaml"
        path.write_text(yaml.safe_dump(spec, sort_keys=False, allow_unicode=True), "utf-8")
        sweep = load_sweep(path)
        pts = points(sweep)
    summary = run_sweep(sweep, pts, out, workers=workers, progress=progress, figure=False)
    with (out / "results.csv").open(encoding="utf-8") as f:
        results = {int(r["index"]): r for r in csv.DictReader(f)}
    rows = []
    labels = [(n, s) for n in names for s in scales]
    for p in pts:
        name, s = labels[p.index]
        row: dict[str, Any] = {"controller": name, "scale": s}
        row["phi"] = scenario_phi(load_scenario(sweep.base, list(p.overrides)))
        row["overrides"] = " ".join(f"--set {x}" for x in p.overrides)
        result = {k: _number(v) for k, v in results.get(p.index, {}).items()}
        row.update({k: v for k, v in result.items() if k not in ("index", "folder")})
        row.update(mode_figures(result))
        rows.append(row)
    write_atomic(out / "pareto.csv", table_csv(rows).encode())
    text = front_table(rows)
    write_atomic(out / "pareto.txt", (text + "\n").encode())
    plot(rows, out / "pareto.png")
    return rows, summary


def _number(text: str) -> Any:
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def mode_figures(result: dict[str, Any]) -> dict[str, Any]:
    """Per mode (over all its segments): each error's RMS (duration-weighted) and the costs
    (``torque_variation`` summed, ``peak_torque_above_static`` the largest)."""
    labels = sorted({k.split(".")[0] for k in result if "." in k})
    out: dict[str, Any] = {}
    for mode, error, _, stat in ERRORS:
        mine = [x for x in labels if x.split("_")[0] == mode.lower()]
        if stat == "final":
            last = result.get(f"{mine[-1]}.errors.{error}.final") if mine else None
            out[f"{mode}.{error}.final"] = last if isinstance(last, float) else None
            continue
        squares = duration = 0.0
        for x in mine:
            rms, start, end = (
                result.get(f"{x}.{k}") for k in (f"errors.{error}.rms", "start", "end")
            )
            if isinstance(rms, float) and isinstance(start, float) and isinstance(end, float):
                squares += rms**2 * (end - start)
                duration += end - start
        out[f"{mode}.{error}.rms"] = math.sqrt(squares / duration) if duration > 0 else None
        if error in ("e_a", "e_p", "v"):  # once per mode
            tv = [result.get(f"{x}.actuator.torque_variation") for x in mine]
            peak = [result.get(f"{x}.actuator.peak_torque_above_static") for x in mine]
            tv_ok = [v for v in tv if isinstance(v, float)]
            peak_ok = [v for v in peak if isinstance(v, float)]
            out[f"{mode}.torque_variation"] = sum(tv_ok) if tv_ok else None
            out[f"{mode}.peak_torque_above_static"] = max(peak_ok) if peak_ok else None
    return out


def table_csv(rows: list[dict[str, Any]]) -> str:
    """``pareto.csv``'s text: the lead columns, the per-mode figures, then every metric."""
    lead = ["controller", "scale", "phi", "status", "overrides"]
    per_mode = [k for k in (rows[0] if rows else {}) if k[:4] in ("AIM.", "PIM.", "SSM.")]
    cols = lead + per_mode
    for row in rows:
        cols += [k for k in row if k not in cols]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(cols)
    for row in rows:
        writer.writerow([cell_text(row.get(c)) for c in cols])
    return buf.getvalue()


def non_dominated(rows: list[dict[str, Any]], error: str, cost: str) -> list[dict[str, Any]]:
    """The rows no other row beats on both ``error`` and ``cost`` (lower is better), by cost."""
    ok = [
        r
        for r in rows
        if r.get("status") == "ok"
        and isinstance(r.get(error), float)
        and isinstance(r.get(cost), float)
    ]
    front = [
        r
        for r in ok
        if not any(
            o[error] <= r[error]
            and o[cost] <= r[cost]
            and (o[error], o[cost]) != (r[error], r[cost])
            for o in ok
        )
    ]
    return sorted(front, key=lambda r: r[cost])


def _beats(o: dict[str, Any], r: dict[str, Any], error: str, cost: str) -> bool:
    """``o`` is no worse than ``r`` on both and better on one."""
    no_worse = o[error] <= r[error] and o[cost] <= r[cost]
    return no_worse and (o[error] < r[error] or o[cost] < r[cost])


def front_table(rows: list[dict[str, Any]]) -> str:
    """The non-dominated points, per error and cost, as text."""
    lines = []
    for mode, error, unit, stat in ERRORS:
        column = f"{mode}.{error}.{stat}"
        if not any(isinstance(r.get(column), float) for r in rows):
            continue
        for cost, label in COSTS:
            key = f"{mode}.{cost}"
            lines.append(f"{mode} {stat} {error} [{unit}] against {label}: non-dominated")
            for r in non_dominated(rows, column, key):
                lines.append(
                    f"  {r['controller']:<12} ×{r['scale']:<5g} ϕ {r['phi']:<3} "
                    f"{stat} {r[column]:.3e} {unit:<5}  cost {r[key]:.4g}"
                )
    return "\n".join(lines)


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    """``pareto.png``: per error (rows) and cost (columns), each family's points through its
    scales on log axes, the non-dominated ones ringed (module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [
        e for e in ERRORS if any(isinstance(r.get(".".join(e[:2] + e[3:])), float) for r in rows)
    ]
    fig, axes = plt.subplots(
        max(len(shown), 1), len(COSTS), figsize=(11, 3.3 * max(len(shown), 1)), squeeze=False
    )
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.06, top=0.95, hspace=0.5, wspace=0.25)
    families = list(dict.fromkeys(r["controller"] for r in rows))
    for i, (mode, error, unit, stat) in enumerate(shown):
        column = f"{mode}.{error}.{stat}"
        for j, (cost, label) in enumerate(COSTS):
            ax, key = axes[i, j], f"{mode}.{cost}"
            for n, name in enumerate(families):
                mine = [
                    r
                    for r in rows
                    if r["controller"] == name
                    and isinstance(r.get(column), float)
                    and isinstance(r.get(key), float)
                    and r[column] > 0
                    and r[key] > 0
                ]
                xs, ys = [r[key] for r in mine], [r[column] for r in mine]
                ax.loglog(xs, ys, "o-", color=f"C{n}", label=name, ms=4, lw=1)
                for r in mine:
                    ax.annotate(f"×{r['scale']:g}", (r[key], r[column]), fontsize=6)
            front = [r for r in non_dominated(rows, column, key) if r[column] > 0 and r[key] > 0]
            ax.loglog(
                [r[key] for r in front], [r[column] for r in front], "o", mfc="none", mec="k",
                ms=9, label="non-dominated",
            )  # fmt: skip
            ax.set_xlabel(f"{mode}: {label}")
            ax.set_ylabel(f"{stat} {error} [{unit}]")
            ax.set_title(f"{mode}: {stat} {error} against {cost}", fontsize=9)
            _narrow_axes_linear(ax)
            ax.grid(True, which="both", alpha=0.3)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _narrow_axes_linear(ax: Any) -> None:
    """An axis whose data span less than a factor 3 is drawn linear: a log axis over it only
    crowds its labels."""
    for get, set_scale in ((ax.get_xlim, ax.set_xscale), (ax.get_ylim, ax.set_yscale)):
        lo, hi = get()
        if lo > 0 and hi / lo < 3:
            set_scale("linear")
