"""The scenario schema, its error messages, ``--set`` overrides and the signal parser."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from ftic.errors import ConfigError, FrameNotFound, RobotError
from ftic.files import brief
from ftic.scenario.schema import apply_override, load_scenario, validate
from ftic.scenario.specs import SIGNAL_KINDS, parse_signal, per_joint, spd_matrix
from ftic.sim.builder import build

JOINTS = ["joint1", "joint2"]


def _walk(data: Any, dotted: str) -> tuple[Any, str | int]:
    parts: list[str | int] = [int(p) if p.isdigit() else p for p in dotted.split(".")]
    node = data
    for p in parts[:-1]:
        node = node[p]
    return node, parts[-1]


def set_at(data: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    node, last = _walk(data, dotted)
    node[last] = value
    return data


def delete_at(data: dict[str, Any], dotted: str) -> dict[str, Any]:
    node, last = _walk(data, dotted)
    del node[last]
    return data


def config_error(data: Any, *, at_build: bool = False) -> ConfigError:
    """The :class:`ConfigError` that validating (and, if asked, building) ``data`` raises."""
    with pytest.raises(ConfigError) as info:
        s = validate(data)
        if at_build:
            build(s)
    return info.value


# --------------------------------------------------------------------------- the shipped scenario


def test_paper_scenario_validates_and_builds(paper_path: Path) -> None:
    s = load_scenario(paper_path)
    assert [seg.mode for seg in s.timeline] == ["aim", "pim", "ssm"]
    assert [(seg.start, seg.end) for seg in s.timeline] == [(0, 8), (8, 15), (15, 20)]
    assert s.duration == 20.0
    assert s.base == paper_path.parent.resolve()
    exp = build(s)
    assert exp.robot.joint_names == JOINTS
    assert exp.robot.frame == "tool"


# --------------------------------------------------------------------------- unknown keys, types


def test_unknown_top_level_key_lists_valid_keys(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "colour", "red"))
    assert err.path == "colour"
    assert str(err) == (
        "colour: unknown key 'colour'; valid keys here: "
        "name, description, seed, robot, controller, timeline, supervisor, initial, limits, sim"
    )


@pytest.mark.parametrize(
    ("dotted", "valid"),
    [
        ("controller.aim.l5", "l1, l2, l3, l4, handover, k, M_d, B_d, K_d"),
        ("controller.phi.k3", "k1, k2, enabled, absorb, settle, force_ramp"),
        ("timeline.1.speed", "mode, start, end, reference, force"),
        ("sim.steps", "dt, substeps, integrator, duration, max_work"),
    ],
)
def test_unknown_nested_key_lists_valid_keys(paper_data: dict, dotted: str, valid: str) -> None:
    err = config_error(set_at(paper_data, dotted, 1))
    key = dotted.rsplit(".", 1)[1]
    assert err.path == dotted
    assert str(err) == f"{dotted}: unknown key {key!r}; valid keys here: {valid}"


def test_unknown_key_in_optional_section_lists_its_keys(paper_data: dict) -> None:
    paper_data["robot"]["nominal"] = {"perturbation": {"mass": 1.1}}
    err = config_error(paper_data)
    assert err.path == "robot.nominal.perturbation.mass"
    assert "unknown key 'mass'; valid keys here: mass_scale, com_scale, inertia_scale" in str(err)


def test_base_is_not_a_user_key(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "base", "/tmp"))
    assert str(err) == "base: unknown key 'base'"


@pytest.mark.parametrize(
    ("dotted", "value", "message"),
    [
        (
            "controller.R",
            "big",
            "Input should be a valid number (got 'big')",
        ),
        (
            "sim.substeps",
            1.5,
            "Input should be a valid integer (got 1.5)",
        ),
        ("timeline", {"mode": "aim"}, "Input should be a valid list (got {'mode': 'aim'})"),
        ("controller.R", -1.0, "Input should be greater than 0 (got -1.0)"),
    ],
)
def test_wrong_type_names_path_and_value(
    paper_data: dict, dotted: str, value: Any, message: str
) -> None:
    err = config_error(set_at(paper_data, dotted, value))
    assert err.path == dotted
    assert str(err) == f"{dotted}: {message}"


@pytest.mark.parametrize("dotted", ["robot", "timeline", "robot.urdf", "timeline.0.mode"])
def test_missing_required_key(paper_data: dict, dotted: str) -> None:
    err = config_error(delete_at(paper_data, dotted))
    assert err.path == dotted
    assert str(err) == f"{dotted}: required key is missing"


def test_unknown_mode_lists_the_modes(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "timeline.1.mode", "xim"))
    assert str(err) == "timeline.1.mode: got 'xim', expected one of 'aim', 'pim' or 'ssm'"


def test_name_must_be_a_plain_file_name(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "name", "../escape"))
    assert err.path == "name"
    assert "name '../escape' must be a plain file name (no slashes," in str(err)


# --------------------------------------------------------------------------- the timeline


def test_overlapping_segments(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "timeline.1.start", 7.5))
    assert str(err) == (
        "timeline.1.start: start 7.5 overlaps the previous segment, which ends at 8.0; "
        "segments must be contiguous"
    )


def test_gapped_segments(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "timeline.2.start", 16.0))
    assert str(err) == (
        "timeline.2.start: start 16.0 leaves a gap after the previous segment, which ends at "
        "15.0; segments must be contiguous"
    )


def test_first_segment_must_start_at_zero(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "timeline.0.start", 1.0))
    assert str(err) == "timeline.0.start: the first segment must start at 0, got 1.0"


@pytest.mark.parametrize("end", [8.0, 7.0])
def test_end_must_be_after_start(paper_data: dict, end: float) -> None:
    err = config_error(set_at(paper_data, "timeline.1.end", end))
    assert err.path == "timeline.1.end"
    assert str(err) == f"timeline.1.end: end {end} must be finite and after start 8.0"


def test_ssm_segment_takes_no_reference(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "timeline.2.reference", [0.0, 0.0]))
    assert str(err) == "timeline.2.reference: an ssm segment takes no reference"


@pytest.mark.parametrize(("index", "mode"), [(0, "aim"), (1, "pim")])
def test_aim_and_pim_segments_need_a_reference(paper_data: dict, index: int, mode: str) -> None:
    err = config_error(delete_at(paper_data, f"timeline.{index}.reference"))
    assert str(err) == f"timeline.{index}.reference: an {mode} segment needs a reference"


def test_duration_past_the_timeline_end(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "sim.duration", 25.0))
    assert str(err) == "sim.duration: duration 25.0 runs past the timeline's end 20.0"


def test_duration_defaults_to_the_timeline_end_and_may_be_shorter(paper_data: dict) -> None:
    assert validate(paper_data).duration == 20.0
    assert validate(set_at(paper_data, "sim.duration", 0.5)).duration == 0.5


def test_dt_longer_than_the_run(paper_data: dict) -> None:
    set_at(paper_data, "sim.duration", 0.5)
    err = config_error(set_at(paper_data, "sim.dt", 1.0))
    assert str(err) == "sim.dt: dt 1.0 is longer than the run (0.5 s)"


# ------------------------------------------------------------------------- signals in the timeline


def test_unknown_signal_kind_lists_the_kinds(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "timeline.0.force", {"tan": {"omega": 1.0}}))
    assert err.path == "timeline.0.force"
    assert str(err) == (
        "timeline.0.force: unknown signal kind 'tan'; valid kinds: "
        "constant, sin, cos, exp, poly, sum, stack, piecewise, scale, around_home, weight, file"
    )
    assert ", ".join(SIGNAL_KINDS) in str(err)


@pytest.mark.parametrize(
    "body", [{"omega": 1.0, "period": 6.0}, {"amplitude": 2.0}], ids=["both", "neither"]
)
def test_sin_needs_exactly_one_of_omega_and_period(paper_data: dict, body: dict) -> None:
    err = config_error(set_at(paper_data, "timeline.0.reference.stack.1", {"sin": body}))
    assert err.path == "timeline.0.reference.stack.1.sin"
    assert str(err).endswith(": give exactly one of omega [rad/s] or period [s]")


def test_signal_parameter_typo_lists_valid_keys(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "timeline.1.force", {"cos": {"omga": 1.0}}))
    assert str(err) == (
        "timeline.1.force.cos.omga: unknown key 'omga'; "
        "valid keys here: amplitude, omega, period, phase, offset"
    )


@pytest.mark.parametrize(("dim", "ok"), [(2, False), (3, True), (4, False), (6, True)])
def test_force_has_3_or_6_components(paper_data: dict, dim: int, ok: bool) -> None:
    for i in range(3):  # one kind of force over the whole run
        set_at(paper_data, f"timeline.{i}.force", [1.0] * dim)
    if ok:
        assert build(validate(paper_data)).force.dim == dim
    else:
        err = config_error(paper_data, at_build=True)
        assert str(err) == f"timeline.0.force: the force has {dim} components, expected 3 or 6"


def test_forces_may_not_mix_3_and_6_components(paper_data: dict) -> None:
    set_at(paper_data, "timeline.1.force", [0.0] * 6)
    err = config_error(paper_data, at_build=True)
    assert str(err) == ("timeline: forces mix 3-D forces and 6-D wrenches ([3, 6]); use one kind")


def test_reference_of_the_wrong_size(paper_data: dict) -> None:
    set_at(paper_data, "timeline.1.reference", [0.1, 0.2, 0.3])
    err = config_error(paper_data, at_build=True)
    assert str(err) == "timeline.1.reference: the reference has 3 components, expected 2"


# --------------------------------------------------------------------------- robot-dependent values


def test_negative_gain_is_refused_at_build(paper_data: dict) -> None:
    s = validate(set_at(paper_data, "controller.aim.l3", -1))  # structure is fine
    with pytest.raises(ConfigError) as info:
        build(s)
    assert info.value.path == "controller.aim.l3"
    assert str(info.value) == "controller.aim.l3: must be > 0, got [-1.0, -1.0]"


def test_per_joint_gain_of_wrong_length_names_the_joints(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "controller.pim.l1", [1.0, 2.0, 3.0]), at_build=True)
    assert str(err) == (
        "controller.pim.l1: expected a scalar, 2 values (one per joint: joint1, joint2) or a "
        "mapping by joint name, got [1.0, 2.0, 3.0]"
    )


def test_per_joint_mapping_with_an_unknown_joint(paper_data: dict) -> None:
    err = config_error(
        set_at(paper_data, "controller.aim.k", {"joint1": 1.0, "elbow": 2.0}), at_build=True
    )
    assert err.path == "controller.aim.k.elbow"
    assert str(err) == "controller.aim.k.elbow: unknown joint 'elbow'; joints are: joint1, joint2"


def test_per_joint_mapping_missing_a_joint(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "initial.q", {"joint2": 0.1}), at_build=True)
    assert str(err) == "initial.q: missing joints joint1"


def test_non_finite_gain_is_refused(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "controller.ssm.l1", math.inf), at_build=True)
    assert str(err) == "controller.ssm.l1: values must be finite, got [inf, inf]"


def test_non_positive_definite_impedance_names_the_eigenvalue(paper_data: dict) -> None:
    err = config_error(
        set_at(paper_data, "controller.aim.M_d", [[1.0, 0.0], [0.0, -0.5]]), at_build=True
    )
    assert str(err) == "controller.aim.M_d: must be positive definite, smallest eigenvalue is -0.5"


def test_indefinite_symmetric_impedance_names_the_eigenvalue(paper_data: dict) -> None:
    # eigenvalues of [[1, 2], [2, 1]] are 3 and -1
    err = config_error(
        set_at(paper_data, "controller.aim.K_d", [[1.0, 2.0], [2.0, 1.0]]), at_build=True
    )
    assert str(err) == "controller.aim.K_d: must be positive definite, smallest eigenvalue is -1"


def test_non_symmetric_matrix(paper_data: dict) -> None:
    err = config_error(
        set_at(paper_data, "controller.aim.B_d", [[8.0, 1.0], [0.0, 8.0]]), at_build=True
    )
    assert str(err) == "controller.aim.B_d: matrix must be symmetric"


def test_ragged_matrix(paper_data: dict) -> None:
    err = config_error(set_at(paper_data, "controller.aim.B_d", [[8.0, 0.0], [8.0]]), at_build=True)
    assert str(err) == (
        "controller.aim.B_d: expected a 2×2 matrix (rows of 2 numbers), got [[8.0, 0.0], [8.0]]"
    )


def test_unknown_interaction_frame_lists_the_frames(paper_data: dict) -> None:
    with pytest.raises(FrameNotFound) as info:
        build(validate(set_at(paper_data, "robot.interaction_frame", "hand")))
    msg = str(info.value)
    assert info.value.path == "robot.interaction_frame"
    assert msg.startswith("robot.interaction_frame: unknown frame 'hand'; frames of two_link are: ")
    frames = msg.split("are: ", 1)[1].split(", ")
    assert {"tool", "link1", "link2"} <= set(frames)
    assert "hand" not in frames


def test_unknown_robot_lists_the_choices(paper_data: dict) -> None:
    with pytest.raises(RobotError) as info:
        build(validate(set_at(paper_data, "robot.urdf", "no_such_robot")))
    msg = str(info.value)
    assert msg.startswith(
        "robot: robot 'no_such_robot' not found: expected a URDF file or one of "
        "example-robot-data's robots: "
    )
    assert {"panda", "ur5_robot"} <= set(msg.split("robots: ", 1)[1].split(", "))
    with pytest.raises(RobotError) as info:
        build(validate(set_at(paper_data, "robot.urdf", "ur6")))
    assert "robot 'ur6' not found: did you mean ur5 or ur3? expected" in str(info.value)


def test_a_missing_urdf_file_is_a_file_not_found(paper_data: dict, tmp_path: Path) -> None:
    """A path is a file that is not there, said with the whole path looked for, no names."""
    with pytest.raises(RobotError) as info:
        build(validate(set_at(paper_data, "robot.urdf", "missing/arm.urdf"), base=tmp_path))
    msg = str(info.value)
    assert msg == (
        f"robot: URDF file 'missing/arm.urdf' not found (looked for "
        f"{str(tmp_path / 'missing/arm.urdf')!r}): expected the path of an existing URDF file, "
        "or a robot name ('ftic robots' lists them)"
    )


def test_nominal_urdf_and_perturbation_are_exclusive(paper_data: dict) -> None:
    paper_data["robot"]["nominal"]["perturbation"] = {"mass_scale": 1.1}
    err = config_error(paper_data)
    assert str(err) == "robot.nominal: give either urdf or perturbation, not both"


def test_nominal_perturbation_alone_builds(paper_data: dict) -> None:
    paper_data["robot"]["nominal"] = {"perturbation": {"mass_scale": 1.5}}
    robot = build(validate(paper_data)).robot
    true_mass = robot.model.inertias[1].mass
    assert robot.nominal.inertias[1].mass == pytest.approx(1.5 * true_mass)


# --------------------------------------------------------------------------- YAML files


def test_duplicate_yaml_key_names_key_and_line(write_scenario) -> None:
    path = write_scenario("name: a\nsim:\n  dt: 0.001\n  dt: 0.002\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert str(info.value) == "scenario.yaml: duplicate key 'dt' at line 4"


def test_unhashable_yaml_key_is_a_config_error(write_scenario) -> None:
    path = write_scenario("name: a\n[1, 2]: x\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert str(info.value) == "scenario.yaml: a key must be a plain value, got a list at line 2"


def test_python_tag_is_refused_and_not_executed(write_scenario, tmp_path: Path) -> None:
    marker = tmp_path / "executed"
    path = write_scenario(f'name: !!python/object/apply:os.system ["touch {marker}"]\n')
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert str(info.value) == (
        "scenario.yaml at line 1: could not determine a constructor for the tag "
        "'tag:yaml.org,2002:python/object/apply:os.system' (only plain YAML data is allowed)"
    )
    assert not marker.exists()


def test_invalid_yaml_names_the_line(write_scenario) -> None:
    path = write_scenario("name: a\nseed: 0\ntimeline: [1, 2\nsim: {}\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert str(info.value) == (
        "scenario.yaml at line 4, column 4: invalid YAML: did not find expected ',' or ']'"
    )


@pytest.mark.parametrize("text", ["", "# nothing here\n"], ids=["empty", "comments"])
def test_empty_file(write_scenario, text: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_scenario(write_scenario(text))
    assert str(info.value) == "robot: required key is missing"


@pytest.mark.parametrize(("text", "kind"), [("- a\n- b\n", "list"), ("hello\n", "str")])
def test_scenario_must_be_a_mapping(write_scenario, text: str, kind: str) -> None:
    path = write_scenario(text)
    with pytest.raises(ConfigError) as info:
        load_scenario(path, ["sim.dt=0.01"])  # overrides do not crash on a non-mapping
    assert str(info.value) == f"a scenario is a mapping of keys, got {kind}"


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert str(info.value) == f"scenario file {str(path)!r} not found"


def test_relative_urdf_is_relative_to_the_scenario_file(paper_data: dict, tmp_path: Path) -> None:
    robots = Path(paper_data["robot"]["urdf"]).parent
    sub = tmp_path / "cfg"
    sub.mkdir()
    (sub / "arm.urdf").write_text((robots / "two_link.urdf").read_text())
    paper_data["robot"]["urdf"] = "arm.urdf"
    (sub / "s.yaml").write_text(yaml.safe_dump(paper_data))
    s = load_scenario(sub / "s.yaml")
    assert s.to_dict()["robot"]["urdf"] == str((sub / "arm.urdf").resolve())
    assert build(s).robot.urdf == sub / "arm.urdf"


# --------------------------------------------------------------------------- --set overrides


def test_override_nested_key(paper_path: Path) -> None:
    s = load_scenario(paper_path, ["controller.phi.k1=12.5", "controller.aim.l2=7"])
    assert s.controller.phi.k1 == 12.5
    assert s.controller.aim.l2 == 7.0
    assert s.controller.phi.k2 == 5.0  # siblings untouched


def test_override_list_items_by_index(paper_path: Path) -> None:
    s = load_scenario(paper_path, ["timeline.0.end=9", "timeline.1.start=9"])
    assert [(seg.start, seg.end) for seg in s.timeline] == [(0, 9), (9, 15), (15, 20)]


def test_override_is_validated(paper_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_scenario(paper_path, ["timeline.0.end=9"])
    assert str(info.value) == (
        "timeline.1.start: start 8.0 overlaps the previous segment, which ends at 9.0; "
        "segments must be contiguous"
    )


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        (
            "timeline.3.end=9",
            "--set timeline.3.end: 'timeline.3' is not an index of a list of 3 items",
        ),
        (
            "timeline.x.end=9",
            "--set timeline.x.end: 'timeline.x' is not an index of a list of 3 items",
        ),
        (
            "timeline.-1.end=9",
            "--set timeline.-1.end: 'timeline.-1' is not an index of a list of 3 items",
        ),
    ],
)
def test_override_bad_index(paper_data: dict, assignment: str, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        apply_override(paper_data, assignment)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        ("name.first=x", "--set name.first: 'name' is a value, not a section"),
        ("controller.R.x.y=1", "--set controller.R.x.y: 'controller.R' is a value, not a section"),
        (
            "timeline.0.mode.x=1",
            "--set timeline.0.mode.x: 'timeline.0.mode' is a value, not a section",
        ),
    ],
)
def test_override_through_a_scalar(paper_data: dict, assignment: str, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        apply_override(paper_data, assignment)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        ("controller.R", "--set 'controller.R': expected key.path=value"),
        ("controller..R=1", "--set 'controller..R=1': empty key in 'controller..R'"),
        ("=1", "--set '=1': empty key in ''"),
        (
            "name=[1",
            "--set 'name=[1': value is not valid YAML (did not find expected ',' or ']')",
        ),
        ("name={a: 1, a: 2}", "--set 'name={a: 1, a: 2}': duplicate key 'a' at line 1"),
    ],
)
def test_override_malformed(paper_data: dict, assignment: str, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        apply_override(paper_data, assignment)
    assert str(info.value) == message
    assert "\n" not in str(info.value)


def test_override_value_with_a_python_tag_is_refused(paper_data: dict, tmp_path: Path) -> None:
    marker = tmp_path / "executed"
    with pytest.raises(ConfigError) as info:
        apply_override(paper_data, f'name=!!python/object/apply:os.system ["touch {marker}"]')
    assert "could not determine a constructor for the tag" in str(info.value)
    assert "\n" not in str(info.value)
    assert not marker.exists()


def test_override_values_are_parsed_as_yaml(paper_data: dict) -> None:
    apply_override(paper_data, "seed=7")
    apply_override(paper_data, "controller.R=2.5")
    apply_override(paper_data, "initial.q=[0.1, -0.2]")
    apply_override(paper_data, "controller.phi={k1: 1, k2: 3}")
    apply_override(paper_data, "description=a=b")  # only the first '=' separates
    apply_override(paper_data, "sim.duration=")  # empty value is null
    assert paper_data["seed"] == 7 and isinstance(paper_data["seed"], int)
    assert paper_data["controller"]["R"] == 2.5
    assert paper_data["initial"]["q"] == [0.1, -0.2]
    assert paper_data["controller"]["phi"] == {"k1": 1, "k2": 3}
    assert paper_data["description"] == "a=b"
    assert paper_data["sim"]["duration"] is None
    s = validate(paper_data)
    assert s.seed == 7 and s.controller.phi.k2 == 3.0 and s.initial.q == [0.1, -0.2]


def test_override_creates_missing_sections(paper_data: dict) -> None:
    del paper_data["sim"]
    apply_override(paper_data, "sim.dt=1e-3")  # exponent floats are numbers (not YAML 1.1 text)
    assert paper_data["sim"] == {"dt": 0.001}
    assert validate(paper_data).sim.dt == 0.001


# --------------------------------------------------------------------------- signals: values

TIMES = np.array([0.0, 0.7, 3.3, 9.1, 14.2])


def _value(spec: Any, t: float) -> np.ndarray:
    return parse_signal(spec, "s")(t)[0]


@pytest.mark.parametrize(
    ("spec", "closed_form"),
    [
        (3.0, lambda t: [3.0]),
        ([1.0, -2.0], lambda t: [1.0, -2.0]),
        ({"constant": [4.0, 5.0]}, lambda t: [4.0, 5.0]),
        ({"cos": {"period": 20.0}}, lambda t: [np.cos(np.pi * t / 10)]),
        ({"sin": {"period": 12.0, "amplitude": 0.3}}, lambda t: [0.3 * np.sin(np.pi * t / 6)]),
        (
            {"sin": {"omega": 2.0, "phase": 0.3, "amplitude": 1.5, "offset": -1.0}},
            lambda t: [-1.0 + 1.5 * np.sin(2.0 * t + 0.3)],
        ),
        (
            {"cos": {"omega": [1.0, 2.0], "amplitude": [1.0, 3.0]}},
            lambda t: [np.cos(t), 3.0 * np.cos(2.0 * t)],
        ),
        (
            {"exp": {"amplitude": 2.0, "rate": -0.5, "t0": 1.0, "offset": 3.0}},
            lambda t: [3.0 + 2.0 * np.exp(-0.5 * (t - 1.0))],
        ),
        (
            {"poly": {"coefficients": [1.0, 2.0, 3.0], "t0": 1.0}},
            lambda t: [1.0 + 2.0 * (t - 1.0) + 3.0 * (t - 1.0) ** 2],
        ),
        (
            {"poly": {"coefficients": [[0.0, 1.0], [1.0, -1.0]]}},
            lambda t: [t, 1.0 - t],
        ),
        ({"sum": [{"sin": {"omega": 1.0}}, 2.0]}, lambda t: [np.sin(t) + 2.0]),
        ({"sum": [1.0, [0.5, -0.5]]}, lambda t: [1.5, 0.5]),  # a scalar term broadcasts
        ({"stack": [1.0, {"cos": {"omega": 3.0}}]}, lambda t: [1.0, np.cos(3.0 * t)]),
        (
            {"stack": [{"exp": {"rate": 0.1}}, [7.0, 8.0]]},
            lambda t: [np.exp(0.1 * t), 7.0, 8.0],
        ),
        (
            {
                "piecewise": [
                    {"until": 1.0, "signal": 0.0},
                    {"until": 9.1, "signal": 5.0},
                    {"signal": {"poly": {"coefficients": [0.0, 1.0]}}},
                ]
            },
            lambda t: [0.0 if t < 1.0 else 5.0 if t < 9.1 else t],
        ),
    ],
)
def test_signal_forms_match_closed_forms(spec: Any, closed_form) -> None:
    sig = parse_signal(spec, "s")
    expected = np.array([closed_form(t) for t in TIMES], dtype=float)
    got = np.array([sig(float(t))[0] for t in TIMES])
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    assert sig.dim == expected.shape[1]
    # vectorised evaluation agrees with the scalar one
    np.testing.assert_allclose(sig(TIMES)[0], expected, rtol=1e-12, atol=1e-12)


def test_piecewise_switches_at_the_break() -> None:
    spec = {"piecewise": [{"until": 1.0, "signal": 0.0}, {"signal": 5.0}]}
    # pieces are [t_{i-1}, t_i), up to TIME_TOLERANCE = 1e-9 s: a tick that floating point puts
    # a hair below the break (k·dt) already belongs to the next piece, as for the supervisor.
    assert _value(spec, 1.0 - 2e-9)[0] == 0.0
    assert _value(spec, np.nextafter(1.0, 0.0))[0] == 5.0
    assert _value(spec, 1.0)[0] == 5.0


def test_paper_reference_and_force(paper_path: Path) -> None:
    s = load_scenario(paper_path)
    q_d = parse_signal(s.timeline[0].reference, "q_d")
    q_r = parse_signal(s.timeline[1].reference, "q_r")
    assert s.timeline[2].reference is None
    force = build(s).force
    for t in (0.0, 2.5, 7.9, 8.0, 11.3, 14.99, 15.0, 16.5, 20.0):
        np.testing.assert_allclose(
            q_d(t)[0],
            [0.6 + 0.3 * np.cos(np.pi * t / 10), 0.6 + 0.3 * np.sin(np.pi * t / 10)],
            atol=1e-14,
        )
        np.testing.assert_allclose(
            q_r(t)[0], [0.3 * np.cos(np.pi * t / 6), 0.3 * np.sin(np.pi * t / 6)], atol=1e-14
        )
        if t < 8:
            f = [5 * np.sin(0.2 * t), 0.0, 5 * np.cos(0.2 * t)]
        elif t < 15:
            f = [10 * np.sin(0.2 * t), 0.0, 10 * np.cos(0.2 * t)]
        else:
            f = [20 * np.exp(15 - t), 0.0, 8 * np.exp(15 - t)]
        np.testing.assert_allclose(force(t)[0], f, atol=1e-12, err_msg=f"f_h at t = {t}")


# --------------------------------------------------------------------------- signals: derivatives

#: Central differences with step H; their truncation error is ~H²/6·|s'''| ≈ 2e-11 and rounding
#: ~1e-16/H ≈ 1e-11 for these O(1..10) signals, so a tolerance of 1e-6 is loose for a right
#: derivative and far too tight for a wrong one (a missing factor, sign or chain-rule term).
H = 1e-5
FD_TOL = 1e-6

DERIVATIVE_CASES = {
    "constant": [1.0, -2.0],
    "sin": {"sin": {"omega": [2.0, 0.5], "phase": 0.3, "amplitude": [1.5, 4.0], "offset": -1.0}},
    "cos": {"cos": {"period": 20.0, "amplitude": 0.3, "offset": 0.6}},
    "exp": {"exp": {"amplitude": [20.0, 8.0], "rate": -1.0, "t0": 1.5, "offset": 0.2}},
    "poly": {"poly": {"coefficients": [1.0, [2.0, -1.0], 0.5, [0.25, -0.1]], "t0": 1.0}},
    "sum": {"sum": [{"sin": {"omega": 3.0}}, {"poly": {"coefficients": [0.0, 0.0, 1.0]}}, 2.0]},
    "stack": {
        "stack": [
            {"exp": {"rate": 0.4}},
            {"cos": {"omega": 1.3}},
            {"poly": {"coefficients": [1.0, 0.0, 0.0, 0.2]}},
        ]
    },
    "piecewise": {
        "piecewise": [
            {"until": 1.0, "signal": {"sin": {"omega": 2.0}}},
            {"until": 2.5, "signal": {"poly": {"coefficients": [1.0, -1.0, 0.5]}}},
            {"signal": {"exp": {"amplitude": 3.0, "rate": -2.0, "t0": 2.5}}},
        ]
    },
}


@pytest.mark.parametrize("kind", list(DERIVATIVE_CASES))
def test_signal_derivatives_match_finite_differences(kind: str) -> None:
    sig = parse_signal(DERIVATIVE_CASES[kind], "s")
    for t in (0.3, 0.8, 1.7, 2.2, 3.0, 4.1):  # at least H away from every break
        _, ds, dds = sig(t)
        fd1 = (sig(t + H)[0] - sig(t - H)[0]) / (2 * H)
        fd2 = (sig(t + H)[1] - sig(t - H)[1]) / (2 * H)
        np.testing.assert_allclose(ds, fd1, rtol=FD_TOL, atol=FD_TOL, err_msg=f"ṡ at t = {t}")
        np.testing.assert_allclose(dds, fd2, rtol=FD_TOL, atol=FD_TOL, err_msg=f"s̈ at t = {t}")
    if kind != "constant":  # the check has teeth: derivatives are not all zero
        assert np.any(np.abs(sig(np.array([0.3, 1.7, 3.0]))[1]) > 0.05)


# --------------------------------------------------------------------------- signals: errors


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        (
            {"sin": {"omega": [1.0, 2.0], "amplitude": [1.0, 2.0, 3.0]}},
            "s.sin: parameters have different lengths [2, 3]",
        ),
        ({"sin": {"period": -2.0}}, "s.sin.period: period must be > 0, got [-2.0]"),
        ({"exp": {"amplitude": 1.0}}, "s.exp.rate: required key is missing"),
        ({"exp": {"rate": 1.0, "t0": [0.0, 1.0]}}, "s.exp.t0: t0 is one number"),
        ({"poly": {"t0": 1.0}}, "s.poly: expected {coefficients: [c0, c1, ...], t0: ...}"),
        ({"poly": {"coefficients": []}}, "s.poly.coefficients: expected a non-empty list"),
        ({"stack": []}, "s.stack: expected a non-empty list of signals"),
        ({"sum": [[1.0, 2.0], [1.0, 2.0, 3.0]]}, "s.sum: terms have different dimensions [2, 3]"),
        (
            {"sin": {"omega": 1.0}, "cos": {"omega": 1.0}},
            "s: a signal is a single key, one of constant, sin, cos, exp, poly, sum, stack, "
            "piecewise, scale, around_home, weight, file; got keys ['sin', 'cos']",
        ),
        ("fast", "s: expected a number or a list of numbers, got 'fast'"),
        (True, "s: expected a number or a list of numbers, got True"),
        ([1.0, math.nan], "s: values must be finite, got [1.0, nan]"),
        (
            {"stack": [1.0, {"sin": {"omega": "x"}}]},
            "s.stack.1.sin.omega: expected a number or a list of numbers, got 'x'",
        ),
        (
            {
                "piecewise": [
                    {"until": 2.0, "signal": 1.0},
                    {"until": 1.0, "signal": 1.0},
                    {"signal": 2.0},
                ]
            },
            "s.piecewise: piecewise breaks must increase, got [2.0, 1.0]",
        ),
        (
            {"piecewise": [{"until": [1.0, 2.0], "signal": 1.0}, {"signal": 2.0}]},
            "s.piecewise.0.until: until is one time [s], got [1.0, 2.0]",
        ),
        (
            {"piecewise": [{"signal": 1.0}, {"signal": 2.0}]},
            "s.piecewise.0: every piece but the last needs until; the last has none",
        ),
        (
            {"piecewise": [{"until": 1.0, "signal": [1.0, 2.0]}, {"signal": 2.0}]},
            "s.piecewise: piecewise signals of different dimensions [1, 2]",
        ),
        (
            {"piecewise": [{"until": 1.0, "value": 1.0}]},
            "s.piecewise.0: expected {until: t, signal: s}",
        ),
    ],
)
def test_signal_errors(spec: Any, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_signal(spec, "s")
    assert str(info.value) == message


def test_signal_integer_too_large_for_a_float() -> None:
    with pytest.raises(ConfigError) as info:
        parse_signal([1, 10**400], "s")
    assert str(info.value) == f"s: values must be finite, got {brief([1, 10**400])}"
    assert len(str(info.value)) < 150  # the 400-digit number is not quoted whole


# --------------------------------------------------------------------------- per-joint values


def test_per_joint_forms() -> None:
    np.testing.assert_array_equal(per_joint(2.0, JOINTS, "k"), [2.0, 2.0])
    np.testing.assert_array_equal(per_joint([1.0, 3.0], JOINTS, "k"), [1.0, 3.0])
    np.testing.assert_array_equal(
        per_joint({"joint2": 3.0, "joint1": 1.0}, JOINTS, "k"), [1.0, 3.0]
    )
    with pytest.raises(ConfigError) as info:
        per_joint([1.0, 0.0], JOINTS, "k", positive=True)
    assert str(info.value) == "k: must be > 0, got [1.0, 0.0]"


def test_spd_matrix_forms() -> None:
    np.testing.assert_array_equal(spd_matrix(2.0, JOINTS, "M"), 2.0 * np.eye(2))
    np.testing.assert_array_equal(spd_matrix([1.0, 3.0], JOINTS, "M"), np.diag([1.0, 3.0]))
    full = [[2.0, 0.5], [0.5, 1.0]]
    np.testing.assert_array_equal(spd_matrix(full, JOINTS, "M"), full)
    with pytest.raises(ConfigError) as info:
        spd_matrix([[1.0, 0.0, 0.0]] * 3, JOINTS, "M")
    assert str(info.value) == "M: expected a 2×2 matrix (rows of 2 numbers), got " + repr(
        [[1.0, 0.0, 0.0]] * 3
    )
    with pytest.raises(ConfigError) as info:
        spd_matrix([[1.0, 0.0], [0.0, math.inf]], JOINTS, "M")
    assert str(info.value) == "M: values must be finite, got [[1.0, 0.0], [0.0, inf]]"


def test_exponent_floats_are_numbers(paper_path: Path) -> None:
    # YAML 1.1 would read 1e-3 as a string; scenarios read it as the number.
    s = load_scenario(paper_path, ["sim.dt=5e-4", "controller.phi.k1=2E1"])
    assert s.sim.dt == 5e-4 and s.controller.phi.k1 == 20.0
    sig = parse_signal({"sin": {"amplitude": 1e-3, "omega": 2.0}}, "x")
    assert sig.value(np.pi / 4)[0] == pytest.approx(1e-3)


@pytest.mark.parametrize("key", ["controller.phi.k1", "controller.phi.k2", "sim.dt"])
def test_infinite_settings_are_refused(key: str, paper_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_scenario(paper_path, [f"{key}=.inf"])
    assert info.value.path == key
    assert "finite" in str(info.value)


def test_perturbation_factor_errors_name_the_key(paper_data: dict) -> None:
    paper_data["robot"]["nominal"] = {"perturbation": {"mass_scale": {"link2": -1.0}}}
    err = config_error(paper_data)
    assert str(err) == (
        "robot.nominal.perturbation.mass_scale.link2: Input should be greater than 0 (got -1.0)"
    )
    paper_data["robot"]["nominal"] = {"perturbation": {"mass_scale": {"link9": 0.5}}}
    with pytest.raises(RobotError) as info:
        build(validate(paper_data))
    assert str(info.value) == (
        "robot.nominal.perturbation.mass_scale: unknown link 'link9'; moving links are: "
        "link1, link2"
    )


def test_too_many_ticks_is_refused_before_anything_runs(paper_data: dict) -> None:
    paper_data["sim"]["dt"] = 1e-12
    err = config_error(paper_data)
    assert err.path == "sim.dt"
    assert str(err).startswith("sim.dt: dt 1e-12 gives 2e+13 control ticks over 20.0 s, more than")
    paper_data["sim"] = {"substeps": 100_000}
    assert config_error(paper_data).path == "sim.substeps"


def test_singular_nominal_mass_matrix_is_refused(paper_data: dict, tmp_path: Path) -> None:
    text = Path(paper_data["robot"]["nominal"]["urdf"]).read_text()
    massless = (
        text.replace('<mass value="1.4"/>', '<mass value="0.0"/>')
        .replace('iyy="0.035" iyz="0" izz="0.035"', 'iyy="0" iyz="0" izz="0"')
        .replace('ixx="0.001" ixy="0" ixz="0" iyy="0"', 'ixx="0" ixy="0" ixz="0" iyy="0"')
    )
    (tmp_path / "massless.urdf").write_text(massless)
    paper_data["robot"]["nominal"]["urdf"] = str(tmp_path / "massless.urdf")
    with pytest.raises(RobotError) as info:
        build(validate(paper_data))
    assert str(info.value).startswith(
        "robot.nominal: the mass matrix M(q) of the nominal model at q = [0, 0] is singular"
    )


def test_segments_without_force_take_the_wrench_size_of_the_others(paper_data: dict) -> None:
    paper_data["timeline"][1]["force"] = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]
    paper_data["timeline"][0]["force"] = None
    del paper_data["timeline"][2]["force"]
    exp = build(validate(paper_data))
    assert exp.force.dim == 6 and exp.interaction.dim == 6
    np.testing.assert_array_equal(exp.force.value(1.0), np.zeros(6))
    np.testing.assert_array_equal(exp.force.value(9.0), [1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
