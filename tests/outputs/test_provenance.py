"""ftic.outputs.provenance: what metrics.json needs to describe itself."""

from __future__ import annotations

import dataclasses
import datetime as dt
import importlib.metadata
import math
import platform
import re

import pinocchio as pin
import pytest

from ftic.analysis.metrics import SegmentMetrics
from ftic.analysis.units import (
    ACTUATOR_UNITS,
    ERROR_UNITS,
    NAMED_ERROR_UNITS,
    STOP_UNITS,
    TIME_FIELDS,
    UNITS,
    rounded,
    rounded_segment,
    segment_units,
)
from ftic.outputs.provenance import provenance, scenario_hash
from ftic.outputs.run import resolved
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import build


def test_units_cover_every_segment_metrics_field() -> None:
    fields = [f.name for f in dataclasses.fields(SegmentMetrics)]
    assert sorted(UNITS) == sorted(fields)
    assert {({**UNITS, **STOP_UNITS, **NAMED_ERROR_UNITS})[f] for f in TIME_FIELDS} == {"s"}
    assert {"peak_torque_above_static", "torque_variation", "torque_rate_energy"} <= set(
        ACTUATOR_UNITS
    )
    assert "N·m" in UNITS["max_torque_step"] and "N·m" in UNITS["switch_torque_step"]
    assert segment_units("e_im")["final_error"] == "N·m or N"
    assert segment_units("e_p")["rms_error"] == "rad or m"
    assert segment_units("v")["final_error"] == "rad/s or m/s"
    assert set(ERROR_UNITS) == {"e_im", "e_p", "v"}
    assert segment_units("e_p")["max_error"] == "rad or m"
    assert STOP_UNITS["stopping_time"] == "s" and STOP_UNITS["path_length"] == "m"


def test_times_round_to_the_tick_and_errors_to_four_digits() -> None:
    assert repr(rounded(2.088000000000001, "end", 0.001)) == "2.088"
    assert rounded(0.1 + 0.2, "start", 0.1) == 0.3
    assert rounded(1.0004, "convergence_time", 0.002) == 1.0
    assert rounded(1.23456789e-5, "rms_error", 0.001) == 1.235e-05
    assert rounded(123456.0, "max_torque_step", 0.001) == 123500.0
    assert rounded([0.123456, 0.0], "position_excursion", 0.001) == [0.1235, 0.0]
    for kept in (None, True, "AIM"):
        assert rounded(kept, "mode", 0.001) is kept
    assert math.isinf(rounded(math.inf, "final_error", 0.001))
    with pytest.raises(ValueError, match="dt must be"):
        rounded(1.0, "end", 0.0)
    segment = SegmentMetrics(
        "AIM", 0.0, 2.088000000000001, False, 1e-3, None, "e_im", 0.123456789, 1.0, None, 0.39312345
    )
    out = rounded_segment(dataclasses.asdict(segment), 0.001)
    assert out["end"] == 2.088 and out["final_error"] == 0.1235 and out["max_torque_step"] == 0.3931
    assert out["convergence_time"] is None and out["mode"] == "AIM"
    stop = {
        "stopping_time": 2.0880000000000001,
        "path_length": 0.123456,
        "joint_distance": [1.23],
    }
    assert rounded(stop, "stop", 0.001) == {
        "stopping_time": 2.088,
        "path_length": 0.1235,
        "joint_distance": [1.23],
    }


def test_provenance_names_versions_date_command_and_scenario() -> None:
    scenario = resolved(build(load_scenario("paper_two_link")))
    p = provenance(["ftic", "run", "my file.yaml"], scenario)
    assert p["ftic"] == importlib.metadata.version("ftic")
    assert p["pinocchio"] == pin.__version__
    assert p["python"] == platform.python_version()
    assert p["command"] == "ftic run 'my file.yaml'"
    when = dt.datetime.strptime(p["date"], "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=dt.UTC)
    assert abs((dt.datetime.now(dt.UTC) - when).total_seconds()) < 60
    assert re.fullmatch(r"sha256:[0-9a-f]{64}", p["scenario_sha256"])
    assert p["scenario_sha256"] == scenario_hash(dict(reversed(list(scenario.items()))))
    other = resolved(build(load_scenario("paper_two_link", ["controller.R=16"])))
    assert scenario_hash(other) != p["scenario_sha256"]
