"""Issue 25, items 1 and 2: a bad sample at ``MultiModalController.step`` never poisons the
controller, a non-finite force stops the arm, and wrong shapes or dtypes are refused.

The reference of every check is a twin built from the same scenario that never saw the bad
sample, run through the same API; finiteness is checked element by element with ``math``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftic.control import Mode
from ftic.resources import shipped_configs
from ftic.scenario import load_scenario
from ftic.sim.builder import build

TICKS = 300
BAD_TICK = 120


def experiment(config="paper_two_link"):
    return build(load_scenario(shipped_configs()[config]))


def closed_loop(ex, bad=None):
    """``TICKS`` ticks of the experiment through the public API (``controller.step``,
    ``plant.step``); at ``BAD_TICK`` the sample ``bad(t, q, v, tau_h)`` is offered first and
    must be refused. Returns the torques and the refusal message (``None``: nothing refused)."""
    c, plant, dt = ex.controller, ex.plant, ex.controller.dt
    torques, refused = [], None
    for k in range(TICKS):
        t = k * dt
        f = np.asarray(ex.force(np.array([t]))[0][0], dtype=float)
        tau_h = ex.interaction.torque(plant.q.copy(), f)
        fn = math.sqrt(sum(x * x for x in f[:3]))
        if bad is not None and k == BAD_TICK:
            with pytest.raises(ValueError) as info:
                c.step(*bad(t, plant.q.copy(), plant.v.copy(), tau_h.copy()), force_norm=fn)
            refused = str(info.value)
        tau = c.step(t, plant.q.copy(), plant.v.copy(), tau_h, force_norm=fn)
        torques.append([float(x) for x in tau])
        plant.step(tau, dt, tau_h)
    return torques, refused


def _with(index, value):
    def bad(t, q, v, tau_h):
        sample = [q, v, tau_h]
        sample[index][1] = value
        return (t, *sample)

    return bad


@pytest.fixture(scope="module")
def clean():
    return closed_loop(experiment())[0]


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize(("index", "name"), [(0, "q"), (1, "v"), (2, "tau_h")])
def test_a_non_finite_sample_is_refused_and_leaves_no_trace(clean, index, name, value):
    torques, refused = closed_loop(experiment(), _with(index, value))
    assert refused is not None and refused.startswith(f"{name}[1] = ")
    assert "not finite" in refused
    assert all(math.isfinite(x) for row in torques for x in row)
    assert torques == clean  # to the bit: as if the bad sample never came


def test_a_non_finite_time_is_refused(clean):
    torques, refused = closed_loop(experiment(), lambda t, q, v, tau_h: (math.nan, q, v, tau_h))
    assert refused is not None and refused.startswith("t must be a finite time")
    assert torques == clean


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_a_non_finite_force_norm_latches_the_stop(value):
    ex = experiment()
    c, dt = ex.controller, ex.controller.dt
    assert c.supervisor.R > 10.0  # the paper's threshold, far above the 0 N sample below
    q, v, zero = ex.plant.q.copy(), ex.plant.v.copy(), np.zeros(2)
    for k in range(10):
        c.step(k * dt, q, v, zero, force_norm=0.0)
    assert c.mode is Mode.AIM
    for k in range(10, 110):  # a failed sensor: NaN for 100 ticks, then clean zeros
        tau = c.step(k * dt, q, v, zero, force_norm=value)
        assert c.mode is Mode.SSM
        assert all(math.isfinite(x) for x in tau)
    assert c.supervisor.latched_at == pytest.approx(10 * dt)
    assert [s.trigger for s in c.switches][-1] == c.supervisor.trigger
    for k in range(110, 150):  # the stop stays latched on clean samples: released by hand
        assert all(math.isfinite(x) for x in c.step(k * dt, q, v, zero, force_norm=0.0))
        assert c.mode is Mode.SSM


def test_a_nan_force_norm_stops_even_with_the_threshold_disabled():
    scenario = load_scenario(shipped_configs()["paper_two_link"], ["controller.R=.inf"])
    c = build(scenario).controller
    assert c.supervisor.R == math.inf
    q, v, zero = np.zeros(2), np.zeros(2), np.zeros(2)
    c.step(0.0, q, v, zero, force_norm=1e9)
    assert c.mode is Mode.AIM  # any finite force passes with R = inf
    c.step(c.dt, q, v, zero, force_norm=math.nan)
    assert c.mode is Mode.SSM


def test_the_intention_supervisor_stops_on_a_nan_force_too():
    ex = experiment("recorded_push")
    c = ex.controller
    q, v, zero = ex.plant.q.copy(), ex.plant.v.copy(), np.zeros(ex.plant.model.nv)
    c.step(0.0, q, v, zero, force_norm=0.0)
    assert c.mode is not Mode.SSM
    c.step(c.dt, q, v, zero, force_norm=math.nan)
    assert c.mode is Mode.SSM and c.supervisor.latched_at is not None


# Item 2: shapes and dtypes, refused at the API boundary


def test_a_short_view_is_refused_not_read_past_its_end():
    c = experiment().controller
    big = np.arange(1.0, 1001.0)
    q, v = np.zeros(2), np.zeros(2)
    with pytest.raises(ValueError, match=r"^tau_h must be a real array of shape \(2,\), got "):
        c.step(0.0, q, v, big[:1], force_norm=0.0)
    with pytest.raises(ValueError, match=r"^q must be a real array of shape \(2,\)"):
        c.step(0.0, big[:3], v, q, force_norm=0.0)
    with pytest.raises(ValueError, match=r"^v must be a real array of shape \(2,\)"):
        c.step(0.0, q, np.zeros((2, 1)), q, force_norm=0.0)
    with pytest.raises(ValueError, match=r"^q must be a real array of shape \(2,\), got dtype"):
        c.step(0.0, q.astype(complex), v, q, force_norm=0.0)
    assert c.active == -1 and not c.switches  # nothing was entered


def test_other_real_dtypes_and_strided_views_give_the_float_result():
    rng = np.random.default_rng(25)
    q32 = rng.normal(size=2).astype(np.float32)
    q, v, tau_h = q32.astype(float), rng.normal(size=2), rng.normal(size=2)
    reference = experiment().controller.step(0.0, q, v, tau_h, force_norm=0.0)
    strided = np.zeros(4)
    strided[::2] = v
    c = experiment().controller
    got = c.step(0.0, q32, strided[::2], list(tau_h), force_norm=0.0)
    assert [float(x) for x in got] == [float(x) for x in reference]
    ints = experiment().controller.step(0.0, [1, 2], np.array([0, 0]), (0, 0), force_norm=0.0)
    twin = experiment().controller.step(0.0, np.array([1.0, 2.0]), np.zeros(2), np.zeros(2))
    assert [float(x) for x in ints] == [float(x) for x in twin]
