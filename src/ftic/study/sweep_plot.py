"""``sweep.png``: a sweep's key metrics against each swept axis (:mod:`ftic.study.sweep`)."""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

from ftic.files import write_atomic
from ftic.outputs.png import canvas
from ftic.study.sweep_file import cell_text, is_number

# --------------------------------------------------------------------------- the figure

#: Most boxes drawn against an axis of values (grid, zip, robots, choices), and the bins of a
#: continuous one (random uniform and integer draws).
MAX_BOXES = 48
BINS = 8


def key_metrics(rows: list[dict[str, Any]]) -> list[str]:
    """The columns ``sweep.png`` draws: each segment's final error (``pim.final_error``: the
    mode's own error at the segment's end, ``ssm.final_error``: ``|q̇|``…), in table order."""
    seen: dict[str, None] = {}
    for row in rows:
        for k in row:
            if k.endswith(".final_error"):
                seen[k] = None
    return list(seen)


#: The unit of each segment's ``final_error``, by the mode its column label starts with.
UNIT = {"aim": "N·m", "pim": "rad", "ssm": "rad/s"}


def metric_label(metric: str) -> str:
    """``pim.final_error`` as ``pim.final_error [rad]`` (the mode's error's unit)."""
    unit = UNIT.get(metric.split(".")[0].split("_")[0])
    return metric if unit is None else f"{metric} [{unit}]"


def physical_axes(axes: list[str]) -> list[str]:
    """The swept axes a metric is drawn against: all but the random seeds (``….seed``), which
    are labels of a draw, not quantities."""
    return [a for a in axes if not a.endswith(".seed") and a != "seed"]


def _numeric(values: list[Any]) -> bool:
    return all(is_number(v) for v in values)


def save_figure(
    path: Path,
    rows: list[dict[str, Any]],
    axes: list[str],
    title: str,
    continuous: tuple[str, ...] = (),
) -> None:
    """Draw ``sweep.png``: each key metric (rows, with its unit; a log axis where it spans a
    decade or more) against each swept axis (columns; not a random seed), for the points that
    ran to the end: one box per value of the axis, across the points that share it (the random
    draws of a grid cell…); for a ``continuous`` axis (a uniform or integer draw), the points and
    one box per bin of :data:`BINS`."""
    from matplotlib.figure import Figure

    ok = [r for r in rows if r.get("status") == "ok"]
    metrics = key_metrics(ok) or ["(no metrics)"]
    columns = physical_axes(axes) or ["(all points)"]
    width = 3.6 * len(columns) + 1.0
    fig = Figure(figsize=(width, 2.6 * len(metrics) + 0.8), dpi=100)
    canvas(fig)  # Agg, with PNGs written by ftic.outputs.png
    grid = fig.subplots(len(metrics), len(columns), squeeze=False)
    for i, metric in enumerate(metrics):
        for j, axis in enumerate(columns):
            ax = grid[i][j]
            pairs = [
                (r.get(axis, 0), r[metric])
                for r in ok
                if is_number(r.get(metric)) and math.isfinite(r[metric])
            ]
            if not pairs:
                ax.text(0.5, 0.5, "no finished points", ha="center", va="center")
            else:
                _panel(ax, pairs, axis in continuous)
            if i == len(metrics) - 1:
                ax.set_xlabel(axis, fontsize=8)
            if j == 0:
                ax.set_ylabel(metric_label(metric), fontsize=8)
            ax.tick_params(labelsize=7)
    fig.suptitle(f"{title}: {len(ok)} of {len(rows)} points ran to the end", fontsize=10)
    fig.subplots_adjust(
        left=0.9 / width, right=0.98, bottom=0.08, top=0.92, hspace=0.35, wspace=0.3
    )
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    write_atomic(path, buf.getvalue())


def _label(x: Any) -> str:
    return f"{x:.4g}" if isinstance(x, float) else cell_text(x)[:16]


def _panel(ax: Any, pairs: list[tuple[Any, float]], continuous: bool) -> None:
    xs = [x for x, _ in pairs]
    ys = [y for _, y in pairs]
    if min(ys) > 0 and max(ys) / min(ys) > 10:  # errors that span a decade or more
        ax.set_yscale("log")
    distinct = list(dict.fromkeys(cell_text(x) for x in xs))
    numeric = _numeric(xs)
    if not (continuous and numeric and min(xs) < max(xs)):
        values = sorted(dict.fromkeys(xs)) if numeric else list(dict.fromkeys(xs))
        values = values[:MAX_BOXES]
        boxes = [[y for x, y in pairs if cell_text(x) == cell_text(v)] for v in values]
        ax.boxplot(boxes)
        ax.set_xticks(range(1, len(values) + 1), [_label(v) for v in values])
        return
    bins = min(BINS, len(distinct))
    lo, hi = min(xs), max(xs)
    width = (hi - lo) / bins
    groups: list[list[float]] = [[] for _ in range(bins)]
    for x, y in pairs:
        groups[min(int((x - lo) / width), bins - 1)].append(y)
    centres = [lo + width * (k + 0.5) for k in range(bins)]
    used = [k for k in range(bins) if groups[k]]
    ax.boxplot(
        [groups[k] for k in used],
        positions=[centres[k] for k in used],
        widths=width * 0.7,
        manage_ticks=False,
    )
    ax.scatter(xs, ys, s=6, alpha=0.5, color="tab:blue")
    ax.set_xlim(lo - width / 2, hi + width / 2)
