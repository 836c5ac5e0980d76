"""ftic.analysis.gains against hand-computed bounds of (16)–(32); ftic.analysis.stops against hand
computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftic.analysis import gains, stops


def test_a_gain_set_that_satisfies_16() -> None:
    # l1 = 10, l2 = 1, l3 = 20, l4 = 30, d_c = 5, by hand:
    # 5^¼·5^½ = 5^¾ = 3.3437; l4 bound = (8·20 + 22·5 + 9·100)/(80 − 20) = 1170/60 = 19.5
    c = gains.conditions(10, 1, 20, 30, 5)
    assert [x.holds for x in c] == [True, True, True, True]
    assert c[0].rhs == pytest.approx(5**0.75)
    assert c[2].rhs == 5
    assert c[3].rhs == pytest.approx(19.5)
    rep = gains.mode_report({"l1": 10, "l2": 1, "l3": 20, "l4": 30}, 5.0, r0=0.5, rho0=1.0)
    assert rep["holds"]
    # Q (23) by hand: ½[[4·20 + 100, 10, −10], [10, 60 + 1, −1], [−10, −1, 2]]
    Q = 0.5 * np.array([[180.0, 10, -10], [10, 61, -1], [-10, -1, 2]])
    assert np.allclose(rep["lyapunov"]["Q"], Q)
    theta = np.array([math.sqrt(0.5), 0.5, 1.0])
    assert rep["V0"] == pytest.approx(theta @ Q @ theta)
    ly = rep["lyapunov"]
    lam2 = ly["lambda_min_B"] / ly["lambda_max_Q"]
    assert ly["lambda2"] == pytest.approx(lam2)
    T = 2 / ly["lambda2"] * math.log(1 + ly["lambda2"] * math.sqrt(rep["V0"]) / ly["lambda1"])
    assert rep["settling_bound"] == pytest.approx(T)
    assert ly["lambda1"] > 0 and ly["lambda2"] > 0


def test_the_papers_gains_fail_16() -> None:
    # l1 = 3, l2 = 5, l3 = 8, l4 = 4: at d_c = 0 the l4 bound is (8·25·8 + 9·9·25)/32 = 113.28
    c = gains.conditions(3, 5, 8, 4, 0.0)
    assert c[3].rhs == pytest.approx(3625 / 32) and not c[3].holds
    assert [x.holds for x in c[:3]] == [True, True, True]
    # l1 > 5^¼ d_c^½ fails from d_c = 9/√5 = 4.025 on, l3 > d_c from 8 on
    assert gains.conditions(3, 5, 8, 4, 4.0)[0].holds
    assert not gains.conditions(3, 5, 8, 4, 4.05)[0].holds
    c = gains.conditions(3, 5, 8, 4, 8.0)
    assert not c[2].holds and c[3].rhs == math.inf
    rep = gains.mode_report({"l1": 3, "l2": 5, "l3": 8, "l4": 4}, 100.0)
    assert not rep["holds"] and rep["settling_bound"] is None
    assert not gains.phi_condition(5.0, rep["lyapunov"]["lambda1"], 1.0).holds


def test_worst_case_of_a_minus_e_is_at_an_end_of_the_interval() -> None:
    l1, l2, l3, l4, dc = 4.0, 2.0, 9.0, 30.0, 3.0
    worst = gains.lyapunov(l1, l2, l3, l4, dc).lambda_min_A_minus_E
    A = gains.A_matrix(l1, l2, l3, l4)
    grid = [np.linalg.eigvalsh(A - gains.E_matrix(l1, l2, d))[0] for d in np.linspace(-dc, dc, 101)]
    assert worst == pytest.approx(min(grid))


def test_tuned_gains_satisfy_16_with_the_margin() -> None:
    for dc in (1.0, 50.0, 900.0):
        g = gains.tuned(dc, margin=1.2)
        c = gains.conditions(g["l1"], g["l2"], g["l3"], g["l4"], dc)
        assert all(x.holds for x in c)
        assert all(x.lhs >= 1.2 * x.rhs * (1 - 1e-12) for x in c if x.rhs > 0)


def _log():
    # 10 ticks of 0.1 s; joint 0 moves at 1, −1, then stops; joint 1 drifts at 0.5 for 3 ticks
    t = np.arange(10) * 0.1 + 15.0
    v = np.zeros((10, 2))
    v[:3, 0] = [1.0, -1.0, 0.5]
    v[:3, 1] = 0.5
    v[5, 1] = 2e-3  # a late blip above the 1e-3 tolerance
    return t, v


def test_stop_figures_by_hand() -> None:
    t, v = _log()
    # stays below 1e-3 from tick 6 on: 0.6 s after the command
    assert stops.stopping_time(t, v) == pytest.approx(0.6)
    assert stops.stopping_time(t, v, tol=0.6) == pytest.approx(0.2)
    assert stops.stopping_time(t, np.ones((3, 2))) is None
    # ∫|q̇| dt: joint 0 (1 + 1 + 0.5)·0.1 = 0.25, joint 1 (1.5 + 0.002)·0.1 = 0.1502
    assert np.allclose(stops.joint_stopping_distance(v, 0.1), [0.25, 0.1502])
    assert stops.peak_speed(v) == 1.0
    p = np.array([[0, 0, 0], [3, 4, 0], [3, 4, 0], [3, 4, 12]], dtype=float)
    assert stops.path_length(p) == pytest.approx(5 + 13 - 1)  # 5 then 12
    f = stops.stop_figures(t, v, 0.1, positions=p, forced=True)
    assert f.max_joint_distance == pytest.approx(0.25) and f.speed_at_command == 1.0
    assert f.path_length == pytest.approx(17.0) and f.forced


def test_window_max_by_hand() -> None:
    t = np.arange(20) * 0.1  # a segment [0, 2) s
    err = np.zeros((20, 2))
    err[2, 1] = -3.0  # early
    err[15, 0] = 0.4  # in the last second (t = 1.5)
    err[9, 0] = np.nan
    w = stops.window_max(t, err, end=2.0)
    assert w["segment"] == 3.0 and w["last_window"] == pytest.approx(0.4)


def test_phi_warning_when_settling_outlasts_the_segment() -> None:
    # k1 = k2 = 0.5, |ϕ0| = 94.4: ln(1 + 94.4)/0.5 = 9.12 s > the 5 s of SSM
    assert stops.phi_settling([-2.9, 94.4], 0.5, 0.5) == pytest.approx(math.log(95.4) / 0.5)
    warn = stops.phi_warnings([(15.0, np.array([-2.9, 94.4]), 20.0)], 0.5, 0.5)
    assert len(warn) == 1 and "t = 15 s" in warn[0]
    assert stops.phi_warnings([(15.0, np.array([-2.9, 94.4]), 20.0)], 5.0, 5.0) == []


def test_a_surge_warns_beyond_the_noise_of_the_command_tick() -> None:
    SURGE_NOISE, surge_warnings = stops.SURGE_NOISE, stops.surge_warnings
    figures = {"start": 6.0, "speed_at_command": 0.2942, "max_joint_distance": 0.05}
    # Panda's stop: 2e-4 rad/s over the tick the command lands in is not a surge
    assert surge_warnings({**figures, "peak_speed": 0.2944, "surge_ratio": 1.001}) == []
    assert surge_warnings({**figures, "peak_speed": 0.2942 + SURGE_NOISE}) == []
    # recorded_push's: 0.231 -> 0.246 rad/s is one
    (line,) = surge_warnings(
        {**figures, "speed_at_command": 0.2313, "peak_speed": 0.2464, "surge_ratio": 1.065}
    )
    assert line.startswith("the stop at t = 6 s sped the arm up: peak ‖q̇‖∞ 0.246 (rad/s or m/s)")
    assert "(1.06×)" in line
