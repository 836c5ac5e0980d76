"""What the run figures show of the paper's claims (issue 24, item 10): the errors on log axes
(finite-time convergence is a fall to the floor), the modes shaded on torque.png and force.png
as intention.png shades them, and mode names that never overprint when switches are close."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
from matplotlib.colors import to_hex

from ftic.outputs import plots
from ftic.outputs.plots import FigureData, FigureSegment, ModeCode


def _data(bounds: list[tuple[float, float, int]], n: int = 2400) -> FigureData:
    t = np.linspace(0.0, bounds[-1][1], n, endpoint=False)
    mode = np.zeros(n, dtype=int)
    for start, end, code in bounds:
        mode[(t >= start) & (t < end)] = code
    decay = np.exp(-(t % 8.0))[:, None] * np.array([[1.0, -2.0]])
    decay[(t >= 5.0) & (t < 7.0)] = 0.0  # exactly zero once converged: masked on a log axis
    nan = np.full((n, 2), np.nan)
    e_im = np.where((mode == 0)[:, None], decay, nan)
    e_p = np.where((mode == 1)[:, None], decay, nan)
    return FigureData(
        t=t,
        mode=mode,
        v=decay,
        tau=np.sin(t)[:, None] * np.ones((1, 2)),
        phi=np.zeros((n, 2)),
        f_h=np.ones((n, 3)),
        e_im=e_im,
        e_p=e_p,
        joint_names=["joint1", "joint2"],
        segments=[FigureSegment(a, b, ModeCode(c), c == 2) for a, b, c in bounds],
    )


CLOSE = [(0.0, 8.0, 1), (8.0, 19.27, 0), (19.27, 19.34, 0), (19.34, 24.0, 2)]


def test_errors_are_on_log_axes_and_the_inputs_linear() -> None:
    scales = {}
    for stem, fig in plots.figures(_data([(0.0, 8.0, 0), (8.0, 15.0, 1), (15.0, 20.0, 2)])):
        top = fig.axes[0]
        scales[stem] = top.get_yscale(), fig.axes[1].get_yscale()
        if stem in ("aim", "pim", "ssm"):
            assert top.get_ylabel().split(" [")[0].endswith("|"), top.get_ylabel()  # |e|
            low, high = top.get_ylim()
            assert low > 0 and high / low <= 4 * 10.0**plots._DECADES
    assert scales == {
        "aim": ("log", "linear"),
        "pim": ("log", "linear"),
        "ssm": ("log", "linear"),
        "torque": ("linear", "linear"),  # the same sheet, set back to linear
        "force": ("linear", "linear"),
    }


def test_torque_and_force_shade_the_modes_in_intention_pngs_colours() -> None:
    figs = dict(plots.figures(_data(CLOSE), R=15.0))
    expected = [to_hex(plots.MODE_COLOURS[c]) for _, _, c in CLOSE]
    for ax in figs["force"].axes:
        assert [to_hex(p.get_facecolor()) for p in ax.patches] == expected
    torque = next(fig for stem, fig in plots.figures(_data(CLOSE)) if stem == "torque")
    for ax in torque.axes:
        spans = [(p.get_x(), p.get_x() + p.get_width()) for p in ax.patches]
        assert spans == [(a, b) for a, b, _ in CLOSE]
        assert [to_hex(p.get_facecolor()) for p in ax.patches] == expected


def test_close_switches_names_do_not_overprint() -> None:
    for stem, fig in plots.figures(_data(CLOSE), R=15.0):
        if stem not in ("torque", "force"):
            continue
        renderer = fig.canvas.get_renderer()
        fig.draw(renderer)
        texts = fig.axes[0].texts
        # the 0.07 s AIM before the stop is shaded only; the stop's SSM is named
        assert [x.get_text() for x in texts] == ["PIM", "AIM", "SSM"], stem
        boxes = sorted((x.get_window_extent(renderer) for x in texts), key=lambda b: b.x0)
        assert all(a.x1 < b.x0 for a, b in pairwise(boxes)), stem
        assert [to_hex(x.get_color()) for x in texts] == [
            to_hex(plots.MODE_COLOURS[c]) for c in (1, 0, 2)
        ]


def test_joints_png_draws_q_over_its_reference_and_their_distance_on_a_log_axis() -> None:
    data = _data([(0.0, 8.0, 0), (8.0, 15.0, 1), (15.0, 20.0, 2)])
    assert "joints" not in dict(plots.figures(data))  # no q in the data: not drawn
    ref = np.sin(data.t)[:, None] * np.array([[1.0, 0.5]])
    data.q = ref - 0.1 * np.exp(-data.t)[:, None]
    data.q_ref = np.where((data.mode == 2)[:, None], np.nan, ref)  # no reference in SSM
    data.position_unit = "rad"
    stems = [stem for stem, _ in plots.figures(data)]
    assert stems == ["aim", "pim", "ssm", "torque", "force", "joints"]
    fig = dict(plots.figures(data))["joints"]
    top, bottom = fig.axes
    solid = [line for line in top.lines if line.get_linestyle() == "-"]
    dashed = [line for line in top.lines if line.get_linestyle() == "--"]
    assert len(solid) == len(dashed) == 2
    assert [d.get_color() for d in dashed] == [s.get_color() for s in solid]  # a joint's colour
    np.testing.assert_allclose(dashed[1].get_ydata()[:10], data.q_ref[:10, 1])
    assert bottom.get_yscale() == "log" and bottom.get_ylabel() == "|q_ref − q| [rad]"
    assert top.get_ylabel() == "joint position q [rad]" and len(top.patches) == 3
