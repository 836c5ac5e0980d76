"""Issue 8, real interaction: recorded signals, the intention supervisor, stop release, the
posture stop (Remark 2), and the shipped recorded-push scenarios."""

from __future__ import annotations

import copy
import itertools
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ftic.analysis.switches import summary, switch_report
from ftic.cli import main
from ftic.control import Mode
from ftic.control.supervisor import IntentionSupervisor, Supervisor
from ftic.errors import ConfigError
from ftic.resources import shipped_configs
from ftic.scenario import recorded
from ftic.scenario.schema import load_scenario, parse_signal, validate
from ftic.scenario.signals import Recorded, Sine
from ftic.sim.builder import build
from ftic.sim.tuning import input_gain

# --------------------------------------------------------------------------- recorded signals

SINE = Sine([0.4, 0.25], [1.3, 2.1], [0.2, -0.7], [0.1, 0.6])
H = 0.01  # sample spacing [s]
T_END = 4.0


def write_csv(path: Path, t: np.ndarray, y: np.ndarray, header: str = "t,a,b") -> Path:
    cells = ((ti, *yi) for ti, yi in zip(t, y, strict=True))
    rows = [header, *(",".join(f"{x:.17g}" for x in row) for row in cells)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture
def sampled(tmp_path: Path) -> Path:
    t = np.arange(round(T_END / H) + 1) * H
    write_csv(tmp_path / "s.csv", t, SINE(t)[0])
    np.savez(tmp_path / "s.npz", t=t, a=SINE(t)[0][:, 0], b=SINE(t)[0][:, 1])
    return tmp_path


def file_signal(base: Path, name: str = "s.csv", **extra: Any):
    body = {"path": name, "columns": ["a", "b"], **extra}
    return parse_signal({"file": body}, "x", base=base)


def test_cubic_spline_matches_the_analytic_signal_and_its_derivatives(sampled: Path) -> None:
    sig = file_signal(sampled, interpolation="cubic")
    t = np.linspace(0.5, 3.5, 997)  # off the knots, away from the natural ends
    for got, want, tol in zip(sig(t), SINE(t), (1e-8, 2e-6, 2e-3), strict=True):
        np.testing.assert_allclose(got, want, atol=tol)
    # the scalar hot path agrees with the vectorised one
    np.testing.assert_allclose(sig.stacked(1.2345), SINE.stacked(1.2345), atol=2e-3)
    # natural: s̈ = 0 at both ends
    np.testing.assert_allclose(sig(np.array([0.0, T_END]))[2], 0.0, atol=1e-12)


def test_linear_and_hold_interpolants(sampled: Path) -> None:
    t = np.linspace(0.0, T_END, 1201)
    value, dvalue, ddvalue = file_signal(sampled, interpolation="linear")(t)
    peak = np.max(np.abs(SINE.amplitude * SINE.omega**2))
    np.testing.assert_allclose(value, SINE(t)[0], atol=peak * H**2 / 8 + 1e-12)
    np.testing.assert_allclose(dvalue, SINE(t)[1], atol=peak * H)
    assert not ddvalue.any()
    hold = file_signal(sampled, interpolation="hold")
    knots = np.arange(0, 400, 7) * H
    np.testing.assert_allclose(hold(knots + 0.6 * H)[0], SINE(knots)[0], atol=1e-15)
    assert not hold(knots + 0.6 * H)[1].any()


def test_npz_gives_the_csv_signal(sampled: Path) -> None:
    t = np.linspace(0.0, T_END, 333)
    a = file_signal(sampled, "s.csv", interpolation="cubic")(t)
    b = file_signal(sampled, "s.npz", interpolation="cubic")(t)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-14)


def test_outside_the_span_holds_or_is_an_error(sampled: Path) -> None:
    held = file_signal(sampled, interpolation="cubic", outside="hold")
    s, ds, dds = held(np.array([-1.0, T_END + 2.0]))
    np.testing.assert_allclose(s, SINE(np.array([0.0, T_END]))[0], atol=1e-12)
    assert not ds.any() and not dds.any()
    strict = file_signal(sampled)  # outside: error is the default
    with pytest.raises(ValueError, match=r"t = 5 s is outside the recorded span \[0, 4\] s"):
        strict(5.0)


def test_a_run_longer_than_the_recording_is_refused_at_build(sampled: Path, paper_data) -> None:
    data = copy.deepcopy(paper_data)
    data["timeline"][0]["force"] = {"file": {"path": str(sampled / "s.csv"), "columns": [1, 1, 2]}}
    with pytest.raises(ConfigError, match=r"^timeline.0.force: .*outside the recorded span"):
        build(validate(data, base=sampled))


#: What a bad number's error adds.
NUMBER = ": expected a decimal number of digits 0-9 (as -2.5e-3), no '_'"

BAD_CSV = [
    (
        "t,a,b\n0,1,2\n1,1,2\n1,3,4\n",
        "line 4: time 1 repeats the previous row's 1 (line 3); times must increase strictly",
    ),
    (
        "t,a,b\n0,1,2\n2,1,2\n1,3,4\n",
        "line 4: time 1 is before the previous row's 2 (line 3); times must increase strictly",
    ),
    ("t,a,b\n0,1,2\n1,nan,2\n", "line 3, column a: nan is NaN"),
    ("t,a,b\n0,1,2\n1,inf,2\n", "line 3, column a: inf is not finite"),
    ("t,a,b\n0,1,2\n# a comment\n\n1,2\n", "line 5: 2 cells, expected 3 as the header"),
    ("t,a,b\n0,1,2\n1,x1,2\n", "line 3, column a: 'x1' is not a number" + NUMBER),
    # issue 25: float() takes these; lines end at \n or \r\n only, not at U+2028 or \x0c
    ("t,a,b\n0,1,2\n1,1_000,2\n", "line 3, column a: '1_000' is not a number" + NUMBER),
    ("t,a,b\n0,1,2\n1,\u0663,2\n", "line 3, column a: '\u0663' is not a number" + NUMBER),
    ("t,a,b\n0,1,2\n1,\uff11,2\n", "line 3, column a: '\uff11' is not a number" + NUMBER),
    ("t,a,b\n0,1\u2028,2\n1,1,2\n2,x,2\n", "line 4, column a: 'x' is not a number" + NUMBER),
    ("t,a,b\r\n0,1,2\x0c\r\n1,1,2\r\n2,x,2\r\n", "line 4, column a: 'x' is not a number" + NUMBER),
    ("t,a,c\n0,1,2\n1,1,2\n", "no column 'b'; its columns are t, a, c"),
    ("t,a,b\n0,1,2\n", "1 rows of data, at least 2 needed"),
    ("t,a,b\n", "0 rows of data, at least 2 needed"),
]


@pytest.mark.parametrize(("text", "message"), BAD_CSV)
def test_bad_csv_is_one_line_naming_file_and_row(tmp_path: Path, text: str, message: str) -> None:
    (tmp_path / "bad.csv").write_text(text)
    with pytest.raises(ConfigError) as info:
        file_signal(tmp_path, "bad.csv")
    assert str(info.value) == f"x.file: recording 'bad.csv': {message}"


def test_bad_files_missing_too_large_not_utf8_unknown_kind(tmp_path: Path, monkeypatch) -> None:
    with pytest.raises(ConfigError, match=r"^x.file: recording .*missing.csv' not found$"):
        file_signal(tmp_path, "missing.csv")
    (tmp_path / "big.csv").write_text("t,a,b\n" + "0,1,2\n" * 100)
    monkeypatch.setattr(recorded, "MAX_FILE_BYTES", 100)
    with pytest.raises(ConfigError, match=r"big.csv' is 606 bytes, more than the 100 allowed"):
        file_signal(tmp_path, "big.csv")
    monkeypatch.undo()
    (tmp_path / "bin.csv").write_bytes(b"t,a,b\n\xff\xfe\n")
    with pytest.raises(ConfigError, match=r"recording 'bin.csv': not UTF-8 text \(byte 6\)"):
        file_signal(tmp_path, "bin.csv")
    (tmp_path / "s.json").write_text("{}")
    with pytest.raises(ConfigError, match=r"expected a .csv or .npz file"):
        file_signal(tmp_path, "s.json")
    (tmp_path / "rows.csv").write_text("t,a,b\n" + "".join(f"{i},1,2\n" for i in range(30)))
    monkeypatch.setattr(recorded, "MAX_ROWS", 20)
    with pytest.raises(ConfigError, match=r"30 rows, more than the 20 allowed"):
        file_signal(tmp_path, "rows.csv")


def test_bad_npz(tmp_path: Path) -> None:
    t = np.arange(5.0)
    np.savez(tmp_path / "nan.npz", t=t, a=np.array([0, 1, np.nan, 3, 4.0]), b=t)
    with pytest.raises(ConfigError, match=r"recording 'nan.npz': row 2 of a is NaN$"):
        file_signal(tmp_path, "nan.npz")
    np.savez(tmp_path / "short.npz", t=t, a=t[:4], b=t)
    with pytest.raises(ConfigError, match=r"array a has shape \(4, 1\), expected \(5,\)"):
        file_signal(tmp_path, "short.npz")
    np.savez(tmp_path / "dup.npz", t=np.array([0, 1, 1, 2.0]), a=t[:4], b=t[:4])
    with pytest.raises(ConfigError, match=r"row 2: time 1 repeats the previous row's 1 \(row 1\)"):
        file_signal(tmp_path, "dup.npz")
    np.savez(tmp_path / "text.npz", t=t, a=np.array(list("abcde")), b=t)
    with pytest.raises(ConfigError, match=r"array a holds <U1, expected numbers"):
        file_signal(tmp_path, "text.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match=r"not a readable .npz archive"):
        file_signal(tmp_path, "junk.npz")


def test_bad_file_signal_keys(tmp_path: Path) -> None:
    cases = [
        ({"path": "s.csv", "columns": ["a"], "colour": 1}, "x.file.colour: unknown key"),
        ({"path": "s.csv", "columns": ["a"], "interpolation": "quintic"}, "x.file.interpolation"),
        ({"path": "s.csv"}, "x.file.columns: required key is missing"),
        ({"path": "s.csv", "columns": [True]}, "x.file.columns.0: expected a column name"),
        ({"path": "s.csv", "columns": ["a"], "header": False}, "header is false"),
    ]
    write_csv(tmp_path / "s.csv", np.arange(3.0), np.zeros((3, 2)))
    for body, message in cases:
        with pytest.raises(ConfigError, match=message):
            parse_signal({"file": body}, "x", base=tmp_path)


def test_cli_reports_a_bad_recording_on_one_line(tmp_path: Path, paper_data, capsys) -> None:
    import yaml

    (tmp_path / "f.csv").write_text("t,fx,fy,fz\n0,0,0,0\n1,0,zero,0\n")
    paper_data["timeline"][0]["force"] = {"file": {"path": "f.csv", "columns": ["fx", "fy", "fz"]}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(paper_data))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "error: timeline.0.force.file: recording 'f.csv': line 3, column fy: 'zero' is not a number"
        + NUMBER
    )


def test_recorded_signal_checks_its_arrays() -> None:
    with pytest.raises(ValueError, match="increase strictly"):
        Recorded([0.0, 1.0, 1.0], [[0.0], [1.0], [2.0]])
    with pytest.raises(ValueError, match="finite"):
        Recorded([0.0, 1.0], [[0.0], [np.nan]])


# --------------------------------------------------------------------------- intention supervisor

DT = 1e-3


def intention(**kw: Any) -> IntentionSupervisor:
    args = {"engage": 5.0, "release": 2.0, "dwell_engage": 0.1, "dwell_release": 0.3}
    return IntentionSupervisor([0.0], aim=1, R=15.0, stop=2, **{**args, **kw})


def drive(sup: Any, force: np.ndarray) -> np.ndarray:
    return np.array([sup.select(k * DT, float(f)) for k, f in enumerate(force)])


def test_engage_and_release_after_their_dwell_times() -> None:
    force = np.r_[np.zeros(100), np.full(1000, 6.0), np.full(1000, 1.0)]
    laws = drive(intention(), force)
    # above 5 N from tick 100: AIM at tick 200 (0.1 s later); below 2 N from tick 1100: back
    # to the task at tick 1400 (0.3 s later)
    assert np.flatnonzero(np.diff(laws)).tolist() == [199, 1399]
    assert laws[200] == 1 and laws[1400] == 0


def test_a_push_shorter_than_the_dwell_does_not_engage() -> None:
    force = np.r_[np.zeros(100), np.full(99, 9.0), np.zeros(500)]  # 99 ticks: 0.098 s above
    assert not drive(intention(), force).any()


def test_chatter_right_at_a_threshold_does_not_switch() -> None:
    k = np.arange(3000)
    # ‖f‖ alternates 5 ± 0.01 N every 10 ms for 3 s: above engage half of the time, never 0.1 s
    at_engage = 5.0 + 0.01 * np.where((k // 10) % 2 == 0, 1.0, -1.0)
    assert not drive(intention(), at_engage).any()
    sup = intention()
    drive(sup, np.full(200, 8.0))  # engaged
    assert sup.engaged
    # now chattering right at release (2 N) for 3 s: never 0.3 s below it, AIM is kept
    at_release = 2.0 + 0.01 * np.where((k // 50) % 2 == 0, 1.0, -1.0)
    assert (np.array([sup.select(0.2 + i * DT, f) for i, f in enumerate(at_release)]) == 1).all()


def test_hysteresis_a_force_between_the_thresholds_keeps_the_mode() -> None:
    force = np.r_[np.full(300, 6.0), np.full(2000, 3.5)]  # 3.5 N: below engage, above release
    laws = drive(intention(), force)
    assert (laws[200:] == 1).all()
    assert not drive(intention(), np.full(2000, 3.5)).any()


def test_stop_latches_at_R_and_releases() -> None:
    sup = intention()
    assert sup.select(0.0, 15.0) == 2 and sup.latched_at == 0.0 and sup.trigger == "force ≥ R"
    assert sup.select(1.0, 0.0) == 2  # latched
    sup.release()
    assert sup.select(1.001, 0.0) == 0 and sup.trigger == "released"
    assert sup.select(1.002, 20.0) == 2  # a force still ≥ R latches again
    timed = intention(release_after=0.5)
    timed.select(0.0, 16.0)
    assert timed.select(0.499, 0.0) == 2 and timed.select(0.5, 0.0) == 0
    assert timed.trigger == "timed release"
    assert timed.select(0.6, None) == 0  # no measurement: nothing changes


def test_timeline_supervisor_release_and_trigger() -> None:
    sup = Supervisor([0.0, 1.0], R=10.0, stop=2)
    assert sup.select(0.0, 0.0) == 0 and sup.trigger == "start"
    assert sup.select(1.0, 0.0) == 1 and sup.trigger == "timeline"
    assert sup.select(1.5, 11.0) == 2 and sup.latched_at == 1.5
    sup.release()
    assert sup.select(1.6, 0.0) == 1 and sup.trigger == "released"
    sup.select(1.7, 12.0)
    sup.reset()
    assert sup.latched_at is None and sup.select(0.5, 0.0) == 0


# --------------------------------------------------------------------------- with the controller


def _steps(tau: np.ndarray) -> np.ndarray:
    return np.abs(np.diff(tau, axis=0)).max(axis=1)


def test_rapid_aim_pim_aim_faster_than_phi_settles(paper_data) -> None:
    # the intention supervisor without dwell, on a force that engages, lets go for 30 ms and
    # engages again: three switches within 60 ms, each long before the previous ϕ settles
    data = copy.deepcopy(paper_data)
    data["timeline"] = [
        {
            "mode": "pim",
            "start": 0.0,
            "end": 1.5,
            "reference": data["timeline"][1]["reference"],
            "force": {
                "piecewise": [
                    {"until": 0.5, "signal": [0.0, 0.0, 0.0]},
                    {"until": 0.53, "signal": [8.0, 0.0, 0.0]},
                    {"until": 0.56, "signal": [0.0, 0.0, 0.0]},
                    {"signal": [0.0, 0.0, 8.0]},
                ]
            },
        }
    ]
    data["supervisor"] = {
        "type": "intention",
        "engage": 5.0,
        "release": 2.0,
        "dwell_engage": 0.0,
        "dwell_release": 0.0,
    }
    data["initial"] = {"q": [0.3, 0.0]}
    e = build(validate(data))
    r = e.run()
    switches = e.controller.switches[1:]
    assert [(round(s.t, 3), s.mode) for s in switches] == [
        (0.5, Mode.AIM),
        (0.53, Mode.PIM),
        (0.56, Mode.AIM),
    ]
    for a, b in itertools.pairwise(switches):
        assert b.t - a.t < a.settling_time  # ϕ had not settled at the next switch
    steps = _steps(r.tau)
    for s in switches:
        assert steps[round(s.t / r.dt) - 1] < 1e-9
    assert steps.max() > 1e-3  # the check could fail: the torque does move


def test_release_restarts_bumpless(paper_data) -> None:
    force_stop = load_scenario("force_triggered_stop", ["supervisor.release_after=2.0"])
    e = build(force_stop)
    r = e.run()
    report = switch_report(r, e.controller)
    assert [(x.mode, x.trigger) for x in report] == [
        ("AIM", "start"),
        ("SSM", "force ≥ R"),
        ("AIM", "timed release"),
    ]
    assert report[1].start == pytest.approx(3.0, abs=1.5e-3)
    assert report[2].start == pytest.approx(report[1].start + 2.0, abs=1.5e-3)
    assert report[2].switch_torque_step < 1e-9 < report[2].max_torque_step
    # the same by hand: the API release, from a user's loop
    e = build(load_scenario("force_triggered_stop"))
    ctrl, plant = e.controller, e.plant
    taus = []
    for k in range(6000):
        t = k * ctrl.dt
        if k == 5000:
            ctrl.supervisor.release()
        f = e.force.value(t)
        tau_h = e.interaction.torque(plant.q, f)
        taus.append(ctrl.step(t, plant.q, plant.v, tau_h, force_norm=float(np.linalg.norm(f))))
        plant.step(taus[-1] + tau_h, ctrl.dt)
    assert [(s.mode, s.trigger) for s in ctrl.switches][-1] == (Mode.AIM, "released")
    assert ctrl.switches[-1].t == pytest.approx(5.0)
    assert _steps(np.array(taus))[4999] < 1e-9


def test_posture_stop_converges_and_holds(paper_data) -> None:
    data = copy.deepcopy(paper_data)
    data["controller"]["ssm"]["posture"] = [0.2, 0.9]
    data["controller"]["ssm"]["k"] = 3.0
    e = build(validate(data))
    r = e.run()
    ssm = next(s for s in r.segments if s.mode == Mode.SSM)
    q, v = r.q[ssm.first : ssm.stop], r.v[ssm.first : ssm.stop]
    assert np.abs(q[0] - [0.2, 0.9]).max() > 0.1  # it had to move there
    tail = r.t[ssm.first : ssm.stop] > ssm.end - 1.0
    assert np.abs(q[tail] - [0.2, 0.9]).max() < 1e-3 and np.abs(v[tail]).max() < 1e-3
    # finite time for the sliding variable r = ė + k·e
    assert np.abs(r.r[ssm.first : ssm.stop][tail]).max() < 1e-3
    assert _steps(r.tau)[ssm.first - 1] < 1e-9
    # without a posture the arm stops where it is (the paper's run is unchanged)
    plain = build(validate(copy.deepcopy(paper_data)))
    assert type(plain.controller.laws[2]).__name__ == "SafetyStop"


# --------------------------------------------------------------------------- scenario checks


@pytest.mark.parametrize(
    ("supervisor", "message"),
    [
        ({"engage": 5.0}, "supervisor.engage: engage is a setting of the intention supervisor"),
        ({"type": "intention", "release": 2.0}, "supervisor.engage: required key is missing"),
        ({"type": "intention", "engage": 3.0, "release": 3.0}, "supervisor.release: release 3"),
        ({"type": "intention", "engage": 16.0, "release": 2.0}, "must be below R = 15"),
        ({"type": "intention", "engage": 5, "release": 2, "dwell_engage": -1}, "dwell_engage"),
        ({"type": "mood"}, "supervisor.type: got 'mood'"),
        ({"type": "intention", "engage": 5.0, "release": 2.0}, "timeline.0.mode: with super"),
    ],
)
def test_supervisor_settings_are_checked(paper_data, supervisor, message) -> None:
    with pytest.raises(ConfigError, match=message):
        validate({**paper_data, "supervisor": supervisor})


# --------------------------------------------------------------------------- the shipped runs


def expected_switches(t, norm, engage, release, dwell_engage, dwell_release):
    """An independent reading of the issue's rule on the logged force: the first tick at which
    ‖f_h‖ has stayed above engage (below release) for the dwell time, hysteresis applied."""
    out, held, since = [], False, None
    for tk, f in zip(t, norm, strict=True):
        toward = f < release if held else f > engage
        since = (since if since is not None else tk) if toward else None
        if since is not None and tk - since >= (dwell_release if held else dwell_engage) - 1e-9:
            held, since = not held, None
            out.append((round(float(tk), 6), "AIM" if held else "PIM"))
    return out


@pytest.fixture(scope="module", params=["recorded_push", "recorded_push_panda"])
def recorded_run(request):
    e = build(load_scenario(request.param))
    return request.param, e, e.run()


def test_recorded_push_meets_the_done_when_checks(recorded_run, tmp_path: Path) -> None:
    name, e, r = recorded_run
    sup = e.controller.supervisor
    report = switch_report(r, e.controller)
    s = summary(report)
    norm = np.linalg.norm(r.f_h[:, :3], axis=1)
    latched = s["latched_at"]
    assert latched is not None and report[-1].forced and report[-1].mode == "SSM"
    assert norm[round(latched / r.dt)] >= sup.R > norm[: round(latched / r.dt)].max()
    assert report[-1].end == pytest.approx(e.scenario.duration)  # latched to the end
    before = r.t < latched - 1e-9
    want = expected_switches(r.t[before], norm[before], sup.engage, sup.release_threshold, 0.1, 0.3)
    got = [(round(x.start, 6), x.mode) for x in report[1:] if not x.forced]
    assert got == want
    assert s["aim_pim_switches"] >= 3
    assert {x.trigger for x in report[1:-1]} == {"engage", "release"}
    assert s["largest_step_across"] <= s["largest_step_inside"]
    assert s["largest_step_across"] < 1e-9  # ϕ takes the whole jump
    # the damping rule (issue 22): every AIM stretch long enough converges, ζ ≥ 0.7 at the
    # smallest input gain the run visits
    aim = [x for x in report if x.mode == "AIM" and x.end - x.start > 2.5]
    assert aim
    for x in aim:
        end = round(x.end / r.dt) - 1
        assert np.abs(r.e_im[end]).max() < 0.2, (x.start, r.e_im[end])
    g = np.min([input_gain(e.robot, q) for q in r.q[:: round(0.1 / r.dt)]], axis=0)
    for mode in ("aim", "pim"):
        gains = e.gains[mode]
        assert np.all(gains["l2"] / 2 * np.sqrt(g / gains["l4"]) >= 0.7), mode
    if name == "recorded_push":
        from ftic.outputs.intention_plot import save_intention_figure

        png = save_intention_figure(r, tmp_path / "intention.png", e.controller)
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_shipped_recordings_load_from_the_configs_folder() -> None:
    assert (shipped_configs()["recorded_push"].parent / "data" / "push.csv").is_file()


def test_pim_tracks_a_recorded_cubic_reference_as_the_analytic_one(tmp_path, paper_data) -> None:
    # the paper's PIM trajectory sampled at 50 Hz into a file: tracking it through the natural
    # spline (its q̇, q̈ feed eq. (14)) ends as close as tracking the closed form
    t = np.arange(0, 401) * 0.02
    ref = np.c_[0.3 * np.cos(np.pi * t / 6), 0.3 * np.sin(np.pi * t / 6)]
    write_csv(tmp_path / "ref.csv", t, ref, header="t,q1,q2")
    runs = []
    for reference in (
        paper_data["timeline"][1]["reference"],
        {"file": {"path": "ref.csv", "columns": ["q1", "q2"], "interpolation": "cubic"}},
    ):
        data = copy.deepcopy(paper_data)
        data["timeline"] = [{"mode": "pim", "start": 0.0, "end": 6.0, "reference": reference}]
        data["initial"] = {"q": [0.3, 0.0]}
        runs.append(build(validate(data, base=tmp_path)).run())
    analytic, spline = (np.abs(r.e_p[-500:]).max() for r in runs)
    assert analytic < 1e-4 and spline < 1e-4
    np.testing.assert_allclose(runs[1].q[-1], runs[0].q[-1], atol=1e-5)


def test_ftic_run_reports_what_triggered_each_segment(tmp_path: Path) -> None:
    """metrics.json gives the segments that happened with their triggers and ϕ transitions;
    the figures include the force against the thresholds."""
    import json

    from ftic.cli import main

    out = tmp_path / "run"
    assert main(["run", "recorded_push", "--out", str(out), "--no-replay"]) == 0
    segments = json.loads((out / "metrics.json").read_text())["segments"]
    triggers = [s["trigger"] for s in segments]
    assert triggers[0] == "start" and triggers[-1] == "force ≥ R"
    assert triggers.count("engage") >= 3 and triggers.count("release") >= 3
    assert all(s["phi_settling_time"] is not None for s in segments[1:])
    assert (out / "figures" / "intention.png").stat().st_size > 10_000
