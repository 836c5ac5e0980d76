"""Figures in the spirit of the paper's Figs. 2–5, drawn with matplotlib (Agg, no screen).

* ``aim.png`` (Fig. 2): impedance errors ``|e_im|`` and the control inputs during AIM;
* ``pim.png`` (Fig. 3): tracking errors ``|e_p|`` and the control inputs during PIM;
* ``ssm.png`` (Fig. 4): joint velocities ``|q̇|`` and the control inputs during SSM;
* ``torque.png`` (Fig. 5): the joint torques over the whole run with the switches marked, and the
  continuity term ``M0 ϕ`` below;
* ``force.png``: the human force's norm ``‖f_h‖`` with the stop threshold ``R`` and the forced
  stop marked, and the force's components below;
* ``joints.png``: each joint's position ``q`` over the active law's reference (AIM ``q_r``, PIM
  ``q̄_r``, dashed in the joint's colour), and below their distance ``|q_ref − q|`` on a log axis,
  over the whole run (drawn when the run's data has ``q`` and ``q_ref``).

The errors are drawn on log axes (finite-time convergence is a fall to the floor, which a linear
axis flattens into zero), at most :data:`_DECADES` decades deep. ``torque.png`` and
``force.png`` shade each segment in its mode's colour (:data:`MODE_COLOURS`, as
``intention.png``) and name the modes of the segments wide enough to hold a name, so that close
switches never overprint.

Each axis names its unit; the legend sits right of the axes, outside the data, whatever the
number of joints (the figure widens to hold it). ``fmt`` writes SVG or PDF instead of PNG.

Kept cheap, since every ``ftic run`` draws them: matplotlib is imported only by
:func:`save_figures` (importing this module does not load it); the figures are
:class:`matplotlib.figure.Figure` objects on their own Agg canvas, so pyplot's backend, its
figure registry and the user's interactive state are never touched; the layout is fixed (no
``tight_layout`` pass); and a long run is drawn from at most :data:`MAX_POINTS` points per line,
keeping each bucket's minimum and maximum so that a one-tick torque spike still shows. The
labels are plain Unicode (``eᵢₘ``, ``q̇``, ``M₀ϕ``), never mathtext: matplotlib parses a TeX-like
label again for every figure, about a tenth of their drawing time. The two axes are one sheet
(``_Sheet``), cleared and redrawn for each figure and kept for the next :func:`save_figures` of
the process, so that its ticks are built once (:func:`prepare_figures` builds them ahead of a
run); and PNGs are encoded by :mod:`ftic.outputs.png`, in a third of Pillow's time, with the same
pixels.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ftic.files import write_atomic
from ftic.outputs.png import canvas

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ftic.sim.result import Result

#: Most points drawn per line (about five per pixel column of a figure 770 pixels wide).
MAX_POINTS = 4000
DPI = 110
_SIZE = (7.0, 5.5)  # inches
#: Fixed margins (fractions of the figure) that fit tick labels of up to 7 characters, the axis
#: labels and the titles at matplotlib's default font sizes.
_MARGINS = {"left": 0.125, "right": 0.975, "bottom": 0.09, "top": 0.925, "hspace": 0.1}

#: By mode code of the log (``ftic.control.Mode``: 0 AIM, 1 PIM, 2 SSM; not imported, since
#: :mod:`ftic.control` loads Pinocchio): file stem, array, axis label, title.
_TITLES = {
    0: ("aim", "e_im", "impedance error |eᵢₘ| [N·m]", "Active interaction mode (cf. Fig. 2)"),
    1: ("pim", "e_p", "tracking error |eₚ| [rad]", "Passive interaction mode (cf. Fig. 3)"),
    2: ("ssm", "v", "joint velocity |q̇| [rad/s]", "Safety-stop mode (cf. Fig. 4)"),
}
#: The names (stems) of the figures :func:`figures` draws, in order (``intention`` is
#: :mod:`ftic.outputs.intention_plot`'s).
FIGURE_STEMS = (*(stem for stem, *_ in _TITLES.values()), "torque", "force", "joints")
#: The modes' background colours, by mode code (AIM green, PIM blue, SSM red, as
#: ``intention.png`` and the replay page colour them), and their opacity.
MODE_COLOURS = {0: "#2ca02c", 1: "#1f77b4", 2: "#d62728"}
SHADE_ALPHA = 0.12
#: Decades a log error axis shows at most below its largest value: a floor at 1e-15 would
#: squeeze the convergence into the top few pixels.
_DECADES = 9
#: A mode's name is written above a segment at least this fraction of the time axis wide (the
#: width of "SSM" at font size 8, with room): a narrower one has its colour only, so that close
#: switches' names never overprint.
_LABEL_SPAN = 0.05
_TORQUE = "joint torque τ [N·m]"
#: Figure formats :func:`save_figures` writes.
FORMATS = ("png", "svg", "pdf")
_METADATA: dict[str, dict[str, Any]] = {  # no date: the same run writes the same file
    "png": {},
    "svg": {"Date": None},
    "pdf": {"CreationDate": None},
}
_LEGEND_ROWS = 12  # legend entries per column (at font size 8, in one axes' height)
_INCH_PER_CHAR = 0.075  # width of a legend label's character at font size 8 (generous)


_MODE_NAMES = ("AIM", "PIM", "SSM")


class ModeCode(int):
    """A mode's log code that also has the name of :class:`ftic.control.Mode` (without
    importing it: that loads Pinocchio and numba)."""

    @property
    def name(self) -> str:
        return _MODE_NAMES[int(self)]


@dataclass
class FigureSegment:
    """What a figure needs of a :class:`~ftic.sim.loop.Segment`."""

    start: float
    end: float
    mode: ModeCode
    forced: bool


@dataclass
class FigureData:
    """What the figures draw of a run, as plain arrays: picklable without ftic's heavy modules,
    so the output worker (:mod:`ftic.outputs.worker`) draws from it (:func:`figure_data`)."""

    t: np.ndarray
    mode: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    phi: np.ndarray
    f_h: np.ndarray
    e_im: np.ndarray
    e_p: np.ndarray
    joint_names: list[str]
    segments: list[FigureSegment]
    #: the arm's name, which the titles end with (``""``: none)
    robot: str = ""
    #: the joints' positions as angles [rad or m], ``(N, nv)``, and the active law's reference
    #: (NaN in SSM): ``joints.png`` (``None``: not drawn)
    q: np.ndarray | None = None
    q_ref: np.ndarray | None = None
    #: the unit of ``q``: ``rad``, ``m``, or ``rad or m`` for mixed joints
    position_unit: str = "rad or m"


def figure_data(
    result: Any,
    robot: str = "",
    to_angles: Callable[[np.ndarray], np.ndarray] | None = None,
    position_unit: str = "rad or m",
) -> FigureData:
    """The arrays and segments of ``result`` (a :class:`~ftic.sim.loop.Result`) the figures
    draw; ``robot``, the arm's name, goes into their titles; ``to_angles`` turns its
    configurations into angles (continuous joints: :meth:`ftic.robot.model.Robot.to_angles`;
    without it, ``q`` is drawn only when it has one coordinate per joint)."""
    names = ("t", "mode", "v", "tau", "phi", "f_h", "e_im", "e_p")
    arrays = {k: np.asarray(getattr(result, k)) for k in names}
    segments = [
        FigureSegment(float(s.start), float(s.end), ModeCode(int(s.mode)), bool(s.forced))
        for s in result.segments
    ]
    joints = list(result.joint_names)
    q = getattr(result, "q", None)
    q_ref = getattr(result, "q_ref", None)
    if q is not None:
        q = to_angles(np.asarray(q)) if to_angles is not None else np.asarray(q)
        if q.shape[-1] != len(joints) or q_ref is None:
            q = None
    return FigureData(
        **arrays,
        joint_names=joints,
        segments=segments,
        robot=robot,
        q=q,
        q_ref=None if q is None else np.asarray(q_ref),
        position_unit=position_unit,
    )


def _titled(title: str, result: Any) -> str:
    """``title``, naming the arm of ``result`` if it knows it (:attr:`FigureData.robot`)."""
    robot = getattr(result, "robot", "")
    return f"{title}: {robot}" if robot else title


def decimate(
    x: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_points`` points per column of ``y`` that draw like all of them.

    The ``n`` samples are cut into consecutive buckets of ``k = ceil(n / (max_points // 2))``
    samples (the last one may be shorter); each bucket gives its minimum and its maximum, in time
    order, so every spike survives. With ``n ≤ max_points`` nothing is dropped.

    Args:
        x: the abscissae, ``(n,)``.
        y: the values, ``(n,)`` or ``(n, m)``.
        max_points: at most this many points (at least 2).

    Returns:
        ``(xs, ys)``, both ``(n_out, m)``: column ``j`` is the line of ``y[:, j]``.
    """
    x = np.asarray(x)
    y2 = np.asarray(y).reshape(len(x), -1)
    n, m = y2.shape
    if n <= max_points:
        return np.broadcast_to(x[:, None], (n, m)), y2
    k = -(-n // max(max_points // 2, 1))
    buckets = -(-n // k)
    # Pad the last bucket with its last row: argmin/argmax return the first occurrence of an
    # extreme, so a padded row is never chosen over the real one it copies.
    padded = np.concatenate([y2, np.repeat(y2[-1:], buckets * k - n, axis=0)])
    blocks = padded.reshape(buckets, k, m)
    lo = blocks.argmin(axis=1)
    hi = blocks.argmax(axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    offsets = (np.arange(buckets) * k)[:, None]
    idx = np.stack([first + offsets, second + offsets], axis=1).reshape(2 * buckets, m)
    return x[idx], np.take_along_axis(y2, idx, axis=0)


def _runs(sel: np.ndarray) -> list[tuple[int, int]]:
    """The ``[start, stop)`` stretches where ``sel`` holds."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], sel.astype(np.int8), [0]])))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def _select(
    t: np.ndarray, y: np.ndarray, sel: np.ndarray, max_points: int
) -> tuple[np.ndarray, np.ndarray]:
    """The lines of ``y`` over the ticks in ``sel``, decimated, with a gap between stretches."""
    runs = _runs(sel)
    total = int(sel.sum())
    m = y.shape[1]
    gap = np.full((1, m), np.nan)
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    for a, b in runs:
        budget = max(max_points * (b - a) // total, 2)
        xd, yd = decimate(t[a:b], y[a:b], budget)
        if xs:
            xs.append(gap)
            ys.append(gap)
        xs.append(xd)
        ys.append(yd)
    return np.concatenate(xs), np.concatenate(ys)


def _plot(ax: Any, xs: np.ndarray, ys: np.ndarray, names: list[str]) -> None:
    for j, name in enumerate(names):
        ax.plot(xs[:, j], ys[:, j], lw=1, label=name)


def _legend_columns(names: list[str]) -> int:
    return max(1, -(-len(names) // _LEGEND_ROWS))


def _legend_width(names: list[str]) -> float:
    """Inches the legend takes right of the axes (its columns, their handles and padding)."""
    longest = max((len(n) for n in [*names, "forced stop"]), default=1)  # force.png's too
    return _legend_columns(names) * (0.55 + _INCH_PER_CHAR * min(longest, 40)) + 0.15


def _legend(ax: Any, names: list[str]) -> None:
    """The legend right of the axes, in the figure's margin: never over the data."""
    ax.legend(
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        borderaxespad=0.0,
        fontsize=8,
        ncol=_legend_columns(names),
        frameon=False,
    )


def _width(names: list[str]) -> float:
    """Inches of a figure whose legend names ``names``: the plot area keeps its size, and the
    legend is added right of it."""
    return _SIZE[0] + _legend_width(names)


class _Sheet:
    """One figure of two stacked axes, cleared and redrawn for each PNG.

    Matplotlib builds an axes' ticks, fonts and transforms on its first draw; drawing every
    figure on the same sheet pays that once instead of once per PNG, and a sheet kept for the
    next run of the process (:data:`_SPARE`) once per process. The pixels are the same as with
    a fresh figure each time (checked in the tests).
    """

    def __init__(self, names: list[str] | None = None) -> None:
        from matplotlib.figure import Figure

        self.width = width = _width(names or [])
        self.fig = Figure(figsize=(width, _SIZE[1]), dpi=DPI, layout=None)
        canvas(self.fig)  # Agg, with PNGs written by ftic.outputs.png
        self.ax1, self.ax2 = self.fig.subplots(2, 1, sharex=True)
        margins = dict(_MARGINS)
        margins["left"] = _MARGINS["left"] * _SIZE[0] / width
        margins["right"] = (_MARGINS["right"] * _SIZE[0]) / width
        self.fig.subplots_adjust(**margins)
        for ax in (self.ax1, self.ax2):
            ax.grid(alpha=0.3)
            # A "1e6" scale above the axis goes to the margin, clear of the titles and mode names.
            ax.yaxis.get_offset_text().set_horizontalalignment("right")
        self.ax2.set_xlabel("time [s]")

    def clear(self) -> None:
        for ax in (self.ax1, self.ax2):
            for artist in [*ax.lines, *ax.texts, *ax.patches]:
                artist.remove()
            ax.set_yscale("linear")
            legend = ax.get_legend()
            if legend is not None:
                legend.remove()
            ax.set_prop_cycle(None)  # colours start again at the first
            ax.relim()  # forget the previous data limits
            ax.autoscale()
        self.ax1.set_title("", y=1.0)
        self.fig.suptitle("")


def figures(
    result: Result | FigureData,
    max_points: int = MAX_POINTS,
    *,
    R: float | None = None,
    stop: float | None = None,
) -> Iterator[tuple[str, Figure]]:
    """The figures of ``result`` with their file stems, one after another.

    Each is the same :class:`~matplotlib.figure.Figure`, redrawn: save it before asking for the
    next.

    Args:
        R: the stop threshold on ``‖f_h‖`` [N], drawn on ``force``; ``None``: not drawn.
        stop: the time [s] of the forced stop; default: the start of the segment that
            ``result.segments`` marks as forced, if any.
    """
    yield from _draw(_Sheet(list(result.joint_names)), result, max_points, R, stop)


def _draw(
    sheet: _Sheet,
    result: Result | FigureData,
    max_points: int,
    R: float | None,
    stop: float | None,
) -> Iterator[tuple[str, Figure]]:
    """:func:`figures`, on ``sheet``."""
    names = list(result.joint_names)
    t = np.asarray(result.t)
    fig, ax1, ax2 = sheet.fig, sheet.ax1, sheet.ax2
    for mode, (stem, attr, ylabel, title) in _TITLES.items():
        sel = np.asarray(result.mode) == mode
        if not sel.any():
            continue
        sheet.clear()
        size = np.abs(np.asarray(getattr(result, attr), dtype=float))
        _plot(ax1, *_select(t, size, sel, max_points), names)
        _log_axis(ax1, size[sel])  # finite-time convergence: a fall to the floor
        _plot(ax2, *_select(t, np.asarray(result.tau), sel, max_points), names)
        ax1.set_ylabel(ylabel)
        ax2.set_ylabel(_TORQUE)
        # placed, not searched for (an auto title costs a layout)
        ax1.set_title(_titled(title, result), y=1.0)
        _legend(ax1, names)
        yield stem, fig
    sheet.clear()
    _plot(ax1, *decimate(t, result.tau, max_points), names)
    _plot(ax2, *decimate(t, result.phi, max_points), names)
    for ax in (ax1, ax2):
        _shade(ax, result.segments)
        for seg in result.segments[1:]:
            ax.axvline(seg.start, color="0.5", lw=0.8, ls="--")
    _mode_names(ax1, result.segments, t)
    ax1.set_ylabel(_TORQUE)
    ax2.set_ylabel("continuity term M₀ϕ [N·m]")
    _legend(ax1, names)
    fig.suptitle(_titled("Control inputs over the run, switches dashed (cf. Fig. 5)", result))
    yield "torque", fig
    yield "force", _force(sheet, result, max_points, R, stop)
    q, q_ref = getattr(result, "q", None), getattr(result, "q_ref", None)
    if q is not None and q_ref is not None:
        yield "joints", _joints(sheet, result, np.asarray(q), np.asarray(q_ref), max_points)


def _joints(
    sheet: _Sheet, result: Any, q: np.ndarray, q_ref: np.ndarray, max_points: int
) -> Figure:
    """q over the active law's reference above, their distance on a log axis below."""
    sheet.clear()
    fig, ax1, ax2 = sheet.fig, sheet.ax1, sheet.ax2
    t = np.asarray(result.t)
    names = list(result.joint_names)
    _plot(ax1, *decimate(t, q, max_points), names)
    xs, ys = decimate(t, q_ref, max_points)
    for j, line in enumerate(list(ax1.lines)):
        ax1.plot(xs[:, j], ys[:, j], lw=1, ls="--", color=line.get_color())
    distance = np.abs(q_ref - q)
    _plot(ax2, *decimate(t, distance, max_points), names)
    _log_axis(ax2, distance)
    for ax in (ax1, ax2):
        _shade(ax, result.segments)
    _mode_names(ax1, result.segments, t)
    unit = getattr(result, "position_unit", "rad or m")
    ax1.set_ylabel(f"joint position q [{unit}]")
    ax2.set_ylabel(f"|q_ref − q| [{unit}]")
    _legend(ax1, names)
    title = "Positions q (solid) over the reference q_r / q̄_r (dashed); modes shaded"
    fig.suptitle(_titled(title, result))
    return fig


def _log_axis(ax: Any, values: np.ndarray) -> None:
    """``ax`` on a log scale over the positive ``values``, at most :data:`_DECADES` decades
    below the largest (nothing positive: left linear)."""
    positive = values[np.isfinite(values) & (values > 0)]
    if not positive.size:
        return
    ax.set_yscale("log", nonpositive="mask")
    top = float(positive.max())
    bottom = max(float(positive.min()), top * 10.0**-_DECADES)
    ax.set_ylim(bottom / 2, top * 2)


def _shade(ax: Any, segments: list[Any]) -> None:
    """Each segment's stretch of ``ax`` in its mode's colour (:data:`MODE_COLOURS`)."""
    for seg in segments:
        colour = MODE_COLOURS[int(seg.mode)]
        ax.axvspan(seg.start, seg.end, color=colour, alpha=SHADE_ALPHA, lw=0)


def _mode_names(ax: Any, segments: list[Any], t: np.ndarray) -> None:
    """The modes' names above ``ax``, in their colours, over the segments wide enough for one
    (:data:`_LABEL_SPAN`): close switches' names never overprint."""
    span = float(t[-1] - t[0]) if len(t) > 1 else 1.0
    for seg in segments:
        if seg.end - seg.start < _LABEL_SPAN * span:
            continue
        colour = MODE_COLOURS[int(seg.mode)]
        transform = ax.get_xaxis_transform()
        ax.text(seg.start, 1.01, seg.mode.name, transform=transform, fontsize=8, color=colour)


def _force(
    sheet: _Sheet, result: Result | FigureData, max_points: int, R: float | None, stop: float | None
) -> Figure:
    """‖f_h‖ with R and the forced stop above; the force's components below."""
    sheet.clear()
    fig, ax1, ax2 = sheet.fig, sheet.ax1, sheet.ax2
    t = np.asarray(result.t)
    f = np.asarray(result.f_h)
    if stop is None:
        stop = next((seg.start for seg in result.segments if seg.forced), None)
    lines = ["‖fₕ‖"]
    _plot(ax1, *decimate(t, np.linalg.norm(f[:, :3], axis=1), max_points), lines)
    if R is not None:
        ax1.axhline(R, color="C3", lw=1, ls="--", label=f"R = {R:g} N")
        lines.append("R")
    if stop is not None:
        ax1.axvline(stop, color="k", lw=1, ls=":", label="forced stop")
        ax2.axvline(stop, color="k", lw=1, ls=":")
    for ax in (ax1, ax2):
        _shade(ax, result.segments)
    for seg in result.segments[1:]:
        ax2.axvline(seg.start, color="0.5", lw=0.8, ls="--")
    _mode_names(ax1, result.segments, t)
    parts = ["fx", "fy", "fz", "mx", "my", "mz"][: f.shape[1]]
    _plot(ax2, *decimate(t, f, max_points), parts)
    ax1.set_ylabel("human force ‖fₕ‖ [N]")
    ax2.set_ylabel("components of fₕ [N" + (", N·m]" if f.shape[1] == 6 else "]"))
    _legend(ax1, lines)
    _legend(ax2, parts)
    fig.suptitle(_titled("Human force and the stop threshold R", result))
    return fig


def save_figures(
    result: Result | FigureData,
    folder: Path,
    max_points: int = MAX_POINTS,
    *,
    R: float | None = None,
    stop: float | None = None,
    fmt: str = "png",
) -> list[Path]:
    """Draw the figures of ``result`` into ``folder`` as ``<stem>.<fmt>`` (``fmt`` one of
    :data:`FORMATS`); ``R`` and ``stop`` as for :func:`figures`. Returns the files written."""
    if fmt not in FORMATS:
        raise ValueError(f"figure format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    written = []
    sheet = _take(list(result.joint_names))
    for stem, fig in _draw(sheet, result, max_points, R, stop):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=DPI, metadata=_METADATA[fmt])
        path = Path(folder) / f"{stem}.{fmt}"
        write_atomic(path, buf.getvalue())
        written.append(path)
    _give(sheet)  # only a sheet that drew them all: one that failed halfway is dropped
    return written


#: Sheets that have drawn figures in this process, by width, for the next :func:`save_figures`
#: (a few at most: one per legend width seen).
_SPARE: dict[float, _Sheet] = {}
_MAX_SPARE = 4


def _take(names: list[str]) -> _Sheet:
    """A spare sheet for figures naming ``names`` (it leaves the pool: one user at a time), or a
    new one."""
    return _SPARE.pop(_width(names), None) or _Sheet(names)


def _give(sheet: _Sheet) -> None:
    if len(_SPARE) >= _MAX_SPARE:
        _SPARE.clear()
    _SPARE[sheet.width] = sheet


def prepare_figures(names: list[str], duration: float = 1.0) -> None:
    """Draw, without writing anything, the figures of a two-tick stand-in run of the joints
    ``names`` over ``[0, duration]`` s: matplotlib's first drawing loads its fonts, and a sheet
    builds its ticks on its first draw, so that the next :func:`save_figures` of this process
    for joints of the same legend width finds both ready (:mod:`ftic.outputs.worker` does this while
    the run goes on)."""
    m = len(names)
    z = np.zeros((2, m))
    tiny = FigureData(
        t=np.array([0.0, duration]),
        mode=np.zeros(2, dtype=int),
        v=z,
        tau=z,
        phi=z,
        f_h=np.zeros((2, 3)),
        e_im=z,
        e_p=z,
        joint_names=list(names),
        segments=[FigureSegment(0.0, duration, ModeCode(0), False)],
    )
    sheet = _take(tiny.joint_names)
    for _, fig in _draw(sheet, tiny, MAX_POINTS, 1.0, None):
        fig.canvas.draw()
    _give(sheet)
