"""Cheap outputs, checked by what they do rather than by a clock (speed is in ``benchmarks/``).

* ``import ftic.outputs.plots`` loads no matplotlib (nor Pinocchio), and drawing never loads pyplot;
* decimation keeps every bucket's minimum and maximum (so spikes survive);
* the fixed layout keeps every label inside the figure, for 2 and for 7 joints;
* a sheet kept from other figures, or readied by ``prepare_figures``, draws the same PNGs as a
  new one;
* ``write_log`` writes a file ``np.load`` reads back identically, atomically, leaving no
  temporary file.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from fresh import fresh
from ftic.control import Mode
from ftic.outputs import plots
from ftic.sim.logfile import read_log, write_log
from ftic.sim.result import Result, find_segments


def _fresh(code: str) -> list[str]:
    """Run ``code`` in a new interpreter; returns the top-level names of the modules it loaded."""
    names = fresh(f"{code}\nout = loaded()")
    assert isinstance(names, list)
    return names


def test_importing_plots_loads_no_matplotlib() -> None:
    loaded = _fresh("import ftic.outputs.plots")
    assert "matplotlib" not in loaded
    assert "pinocchio" not in loaded


def test_drawing_never_loads_pyplot(tmp_path: Path) -> None:
    code = (
        "import numpy as np\n"
        "from ftic.outputs.plots import decimate, _Sheet\n"
        "s = _Sheet()\n"
        "s.ax1.plot(*decimate(np.arange(10.0), np.arange(10.0)))\n"
        f"s.fig.savefig({str(tmp_path / 'x.png')!r})\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot loaded'"
    )
    assert "matplotlib" in _fresh(code)
    assert (tmp_path / "x.png").read_bytes()[:4] == b"\x89PNG"


def test_mode_codes_match_the_controller() -> None:
    stems = {code: entry[0] for code, entry in plots._TITLES.items()}
    assert stems == {int(m): m.name.lower() for m in Mode}


def _spiky(n: int, m: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    y = np.sin(t[:, None] * (1 + np.arange(m))) + 0.01 * rng.standard_normal((n, m))
    spikes = rng.choice(n, size=40, replace=False)
    y[spikes, rng.integers(0, m, size=40)] = rng.choice([-1, 1], size=40) * rng.uniform(5, 50, 40)
    return t, y, spikes


@pytest.mark.parametrize("n", [4001, 10_000, 123_457])
def test_decimate_keeps_every_bucket_min_and_max(n: int) -> None:
    t, y, spikes = _spiky(n, 3)
    xs, ys = plots.decimate(t, y, max_points=4000)
    assert xs.shape == ys.shape and ys.shape[0] <= 4000 and ys.shape[1] == 3
    k = -(-n // 2000)
    buckets = -(-n // k)
    assert ys.shape[0] == 2 * buckets
    pairs = ys.reshape(buckets, 2, 3)
    for b in range(buckets):
        chunk = y[b * k : (b + 1) * k]
        np.testing.assert_array_equal(pairs[b].min(axis=0), chunk.min(axis=0))
        np.testing.assert_array_equal(pairs[b].max(axis=0), chunk.max(axis=0))
    assert np.all(np.diff(xs, axis=0) >= 0)  # each line still runs forward in time
    for j in range(3):  # each point is a real sample of its own column
        idx = np.searchsorted(t, xs[:, j])
        np.testing.assert_array_equal(y[idx, j], ys[:, j])
    for i in spikes:
        assert np.any(ys == y[i]), f"spike at {i} lost"


def test_decimate_leaves_short_lines_alone() -> None:
    t, y, _ = _spiky(4000, 2)
    xs, ys = plots.decimate(t, y, max_points=4000)
    np.testing.assert_array_equal(ys, y)
    np.testing.assert_array_equal(xs, np.column_stack([t, t]))
    xs1, ys1 = plots.decimate(t, y[:, 0], max_points=100)  # one line: (n,) is (n, 1)
    assert ys1.shape == (100, 1) and xs1.shape == (100, 1)


def _result(n_joints: int, n: int, scale: float) -> Result:
    """A synthetic run: AIM, PIM, SSM, AIM again; spiky torques of size ``scale``."""
    t, tau, _ = _spiky(n, n_joints)
    law = np.repeat([0, 1, 2, 0], -(-n // 4))[:n]
    small = 1e-7 * np.cos(t)[:, None] * np.ones(n_joints)
    return Result(
        t=t,
        mode=law.copy(),
        law=law,
        q=small.copy(),
        v=small * 3,
        a=small.copy(),
        tau=scale * tau,
        tau_h=tau,
        f_h=np.zeros((n, 3)),
        r=small.copy(),
        phi=-scale * tau,
        e_im=np.where(law[:, None] == 0, scale * small, np.nan),
        e_p=np.where(law[:, None] == 1, small, np.nan),
        q_ref=small.copy(),
        saturated=np.zeros((n, n_joints), dtype=bool),
        joint_names=[f"a_long_joint_name_{j + 1}" for j in range(n_joints)],
        dt=1e-3,
        segments=find_segments(law, t, [Mode.AIM, Mode.PIM, Mode.SSM], -1),
    )


@pytest.mark.parametrize(("n_joints", "scale"), [(2, 1.0), (7, -123456.0)])
def test_fixed_layout_cuts_nothing_off(n_joints: int, scale: float) -> None:
    result = _result(n_joints, 50_000, scale)
    stems = []
    for stem, fig in plots.figures(result):
        stems.append(stem)
        renderer = fig.canvas.get_renderer()
        fig.draw(renderer)
        box = fig.get_tightbbox(renderer)  # inches, every drawn artist
        width, height = fig.get_size_inches()
        assert box.x0 >= 0 and box.y0 >= 0, (stem, box)
        assert box.x1 <= width and box.y1 <= height, (stem, box)
        for ax in fig.axes:
            labels = [ax.yaxis.label, *ax.get_yticklabels()]
            assert all(lab.get_window_extent(renderer).x0 >= 0 for lab in labels), stem
            for line in ax.lines:
                assert len(line.get_xdata()) <= plots.MAX_POINTS + 2, stem  # + gaps
    assert stems == ["aim", "pim", "ssm", "torque", "force", "joints"]


@pytest.mark.parametrize("n_joints", [1, 2, 7, 17, 30])
def test_legends_sit_outside_the_data_for_any_n(n_joints: int) -> None:
    result = _result(n_joints, 3000, 1.0)
    for stem, fig in plots.figures(result, R=15.0):
        renderer = fig.canvas.get_renderer()
        fig.draw(renderer)
        width = fig.get_size_inches()[0] * fig.dpi
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is None:
                continue
            box = legend.get_window_extent(renderer)
            assert box.x0 >= ax.get_window_extent(renderer).x1, (stem, n_joints)  # right of it
            assert box.x1 <= width, (stem, n_joints)  # and on the figure
        assert fig.axes[0].get_legend() is not None, stem
        for ax in fig.axes:  # every axis names its unit
            assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel(), (stem, ax.get_ylabel())


def test_force_figure_marks_R_and_the_forced_stop() -> None:
    result = _result(2, 3000, 1.0)
    # one sheet redrawn for each figure: taken while it is the force figure
    fig = next(f for stem, f in plots.figures(result, R=15.0, stop=1.25) if stem == "force")
    ax = fig.axes[0]
    labels = [line.get_label() for line in ax.lines]
    assert "R = 15 N" in labels and "forced stop" in labels
    (r_line,) = [line for line in ax.lines if line.get_label() == "R = 15 N"]
    assert list(r_line.get_ydata()) == [15.0, 15.0]
    (stop_line,) = [line for line in ax.lines if line.get_label() == "forced stop"]
    assert list(stop_line.get_xdata()) == [1.25, 1.25]


@pytest.mark.parametrize(("fmt", "magic"), [("svg", b"<?xml"), ("pdf", b"%PDF")])
def test_save_figures_writes_svg_and_pdf(tmp_path: Path, fmt: str, magic: bytes) -> None:
    written = plots.save_figures(_result(2, 2000, 1.0), tmp_path, fmt=fmt)
    assert [p.name for p in written] == [
        f"{s}.{fmt}" for s in ("aim", "pim", "ssm", "torque", "force", "joints")
    ]
    for p in written:
        assert p.read_bytes().startswith(magic), p
    with pytest.raises(ValueError, match="figure format"):
        plots.save_figures(_result(2, 100, 1.0), tmp_path, fmt="jpg")


def test_save_figures_writes_pngs(tmp_path: Path) -> None:
    written = plots.save_figures(_result(3, 3000, 1.0), tmp_path / "figures")
    stems = ["aim", "pim", "ssm", "torque", "force", "joints"]
    assert [p.name for p in written] == [f"{stem}.png" for stem in stems]
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == sorted(
        p.name for p in written
    )
    for p in written:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _pngs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_sheet_kept_from_other_figures_draws_what_a_new_one_draws(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(plots, "_SPARE", {})  # nothing kept from other tests
    made = []
    real = plots._Sheet.__init__

    def spy(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        made.append(self)
        real(self, *args, **kwargs)

    monkeypatch.setattr(plots._Sheet, "__init__", spy)
    result = _result(2, 3000, 1.0)
    plots.save_figures(result, tmp_path / "new", R=15.0)
    # Other figures on the same sheet: other scales (a "1e5" offset), lines, marks and texts.
    other = _result(2, 5000, -123456.0)
    other.segments = other.segments[:2]
    plots.save_figures(other, tmp_path / "other", R=2.0, stop=0.5)
    plots.save_figures(result, tmp_path / "kept", R=15.0)
    assert len(made) == 1  # one sheet drew all three
    assert _pngs(tmp_path / "kept") == _pngs(tmp_path / "new")
    assert _pngs(tmp_path / "other") != _pngs(tmp_path / "new")


def test_prepared_figures_leave_the_sheet_the_next_run_draws_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    result = _result(3, 3000, 1.0)
    monkeypatch.setattr(plots, "_SPARE", {})
    plots.save_figures(result, tmp_path / "new")
    monkeypatch.setattr(plots, "_SPARE", {})
    plots.prepare_figures(result.joint_names, duration=2.0)
    (sheet,) = plots._SPARE.values()
    assert not any((tmp_path / "prepared").glob("*"))  # it wrote nothing
    plots.save_figures(result, tmp_path / "prepared")
    assert list(plots._SPARE.values()) == [sheet]  # taken, used, given back
    assert _pngs(tmp_path / "prepared") == _pngs(tmp_path / "new")
    plots.save_figures(_result(13, 3000, 1.0), tmp_path / "wider")  # two legend columns: wider
    assert len(plots._SPARE) == 2 and sheet in plots._SPARE.values()


def test_write_log_round_trips_atomically(tmp_path: Path) -> None:
    result = _result(2, 5000, 1.0)
    path = tmp_path / "run" / "log.npz"
    path.parent.mkdir()
    path.write_bytes(b"the previous log")
    write_log(path, result.arrays(), result.joint_names, result.dt)
    assert sorted(os.listdir(path.parent)) == ["log.npz"]  # no temporary file left
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask
    with np.load(path, allow_pickle=False) as data:
        assert sorted(data.files) == sorted([*result.ARRAYS, "joint_names", "dt"])
        for name in result.ARRAYS:
            np.testing.assert_array_equal(data[name], getattr(result, name), err_msg=name)
            assert data[name].dtype == getattr(result, name).dtype, name
        assert list(data["joint_names"]) == result.joint_names
        assert float(data["dt"]) == result.dt
    log = read_log(path, nq=2)
    np.testing.assert_array_equal(log["tau"], result.tau)


def test_write_log_failure_keeps_the_old_log(tmp_path: Path) -> None:
    path = tmp_path / "log.npz"
    path.write_bytes(b"the previous log")
    arrays = {"t": np.arange(3.0), "q": np.array([object()] * 3)}  # objects are never pickled
    with pytest.raises(ValueError):
        write_log(path, arrays, ["j"], 1e-3)
    assert sorted(os.listdir(tmp_path)) == ["log.npz"]
    assert path.read_bytes() == b"the previous log"
