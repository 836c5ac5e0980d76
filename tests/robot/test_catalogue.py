"""The robot catalogue: example-robot-data's models by name, as arms ftic runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.cli import main
from ftic.errors import FrameNotFound, RobotError
from ftic.robot import check_mass_matrix, default_locks, find_frame, load_robot, resolve_urdf
from ftic.robot.catalogue import (
    arm_names,
    arms,
    catalogue,
    entry,
    home_configuration,
    loader_for,
    model_files,
)

#: Arms the issue names, with the default interaction frame each must get.
ARMS = {
    "panda": "panda_hand_tcp",
    "ur5": "tool0",
    "ur10": "tool0",
    "kinova": "j2s6s200_end_effector",
    "xarm7": "link_eef",
    "z1": "gripperMover",
    "so100": "gripper",
    "so101": "gripper_frame_link",
    "talos_left_arm": "wrist_left_ft_tool_link",
    "baxter": "left_gripper",
    "double_pendulum_continuous": "link2_far_end",  # link2 sits on its joint's axis
}


@pytest.fixture(scope="module")
def entries():
    return catalogue()


@pytest.fixture(scope="module")
def robots():
    """Each arm of ARMS loaded with its default locks (cached across the module's tests)."""
    return {name: load_robot(name, locked=default_locks(name)) for name in ARMS}


def test_the_scan_keeps_models_and_skips_the_rest():
    files = model_files()
    names = {p.name for p in files.files}
    skipped = {p.name: why for p, why in files.skipped.items()}
    assert len(files.files) >= 60
    assert "ur3.urdf" not in names and "without a name" in skipped["ur3.urdf"]  # a xacro stub
    assert skipped["iris_simple.urdf"] == "has no moving joints"
    # files outside *_description/urdf/ are found too
    assert {"kinova.urdf", "talos_left_arm.urdf", "finger_edu.urdf", "solo12.urdf"} <= names


@pytest.mark.parametrize(
    ("name", "file"),
    [
        ("ur5", "ur_description/urdf/ur5_robot.urdf"),
        ("ur5_robot", "ur_description/urdf/ur5_robot.urdf"),
        ("ur3", "ur_description/urdf/ur3_robot.urdf"),  # not the UR5, as upstream's table says
        ("kinova", "kinova_description/robots/kinova.urdf"),
        ("talos_arm", "talos_data/robots/talos_left_arm.urdf"),
        ("talos_left_arm", "talos_data/robots/talos_left_arm.urdf"),
        ("anymal", "anymal_b_simple_description/robots/anymal.urdf"),
        ("anymal_c", "anymal_c_simple_description/urdf/anymal.urdf"),
        ("solo8", "solo_description/robots/solo.urdf"),
        ("iris", "iris_description/robots/iris.urdf"),  # the loader's iris_simple has no joints
    ],
)
def test_loader_names_and_file_stems_resolve(name, file):
    path, package_dirs = resolve_urdf(name)
    assert path == model_files().robots / file
    assert Path(package_dirs[0]).is_dir()


def test_every_listed_name_resolves_to_its_entry(entries):
    names = [n for e in entries for n in e.names]
    assert len(names) == len(set(names))
    for e in entries:
        for name in e.names:
            assert resolve_urdf(name)[0] == e.source, name
            assert entry(name) is e


def test_the_arms(entries):
    listed = {e.name for e in arms()}
    assert {"panda", "ur5", "ur10", "kinova", "xarm7", "z1", "so101", "talos_arm", "baxter"} <= (
        listed
    )
    assert {"double_pendulum_continuous", "allegro_right_hand", "finger_edu"} <= listed
    for legged in ("a1", "go2", "g1", "solo12", "anymal", "human"):
        e = entry(legged)
        assert e.floating_base and not e.is_arm, legged
        assert legged not in arm_names()
    assert entry("romeo_laas_small").error is not None  # impossible inertia
    assert entry("romeo_laas_small").floating_base  # and listed as floating-base as well
    assert entry("icub_reduced").error is None  # its 1e-35 kg·m² of negative noise is zero
    assert all(e.dof >= 1 and e.frame for e in arms())


@pytest.mark.parametrize("name", sorted(ARMS))
def test_catalogued_arm_loads_with_a_tool_frame_off_the_base_and_a_home_inside(name, robots):
    robot = robots[name]
    e = entry(name)
    assert e.is_arm and e.dof == robot.nv == len(e.joint_types)
    assert robot.frame == e.frame == ARMS[name]
    frame = robot.model.frames[robot.frame_id]
    assert frame.parentJoint != 0  # not on the base
    home = home_configuration(robot)
    lower, upper = robot.position_limits
    assert home.shape == (robot.nv,)
    assert np.all((lower <= home) & (home <= upper)), (home, lower, upper)
    np.testing.assert_allclose(home, e.home, rtol=0, atol=0)  # deterministic
    q = robot.to_configuration(home)
    check_mass_matrix(robot.model, q, "true")
    check_mass_matrix(robot.nominal, q, "nominal")
    # the interaction frame moves at home: a force there reaches the joints
    J = pin.computeFrameJacobian(
        robot.model, robot.model.createData(), q, robot.frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    assert np.linalg.norm(J[:3]) > 1e-3


def test_default_locks_are_grippers_wheels_and_mimics_never_everything(entries):
    panda = entry("panda")
    assert panda.locked == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    assert panda.lock_reasons == {
        "panda_finger_joint1": "gripper",
        "panda_finger_joint2": "mimic of panda_finger_joint1",
    }
    assert default_locks("panda") == panda.locked
    baxter = entry("baxter")
    assert set(baxter.locked) == {
        "l_gripper_l_finger_joint",
        "l_gripper_r_finger_joint",
        "r_gripper_l_finger_joint",
        "r_gripper_r_finger_joint",
    }
    assert entry("z1").locked == {"jointGripper": 0.0}
    assert entry("tiago_no_hand").lock_reasons == {
        "wheel_left_joint": "wheel",
        "wheel_right_joint": "wheel",
    }
    # tiago_dual's mobile base: wheels, casters and a prismatic suspension carrying the robot
    tiago_dual = entry("tiago_dual").lock_reasons
    assert {j: r for j, r in tiago_dual.items() if r != "gripper"} == {
        **{f"caster_{s}_{k}_joint": "wheel" for s in ("back_left", "back_right",
                                                      "front_left", "front_right")
           for k in (1, 2)},
        "wheel_left_joint": "wheel",
        "wheel_right_joint": "wheel",
        "suspension_left_joint": "suspension",
        "suspension_right_joint": "suspension",
    }  # fmt: skip
    assert entry("tiago_dual").locked["suspension_left_joint"] == 0.0
    assert "suspension_left_joint" not in load_robot("tiago_dual").joint_names
    # finger names that are ordinary words count only beside another finger's
    assert entry("alex_psyonic_hands").lock_reasons["Left_middle_q1"] == "gripper"
    assert "middle_lumbar_Z" not in entry("human").locked
    assert entry("romeo").lock_reasons["LHand"] == "gripper"  # L·Hand
    # a hand and a finger: every joint is a finger joint, so none is locked
    assert entry("allegro_right_hand").locked == {} and entry("allegro_right_hand").dof == 16
    assert entry("finger_edu").locked == {} and entry("finger_edu").dof == 3


def test_home_is_the_srdf_state_where_there_is_one(robots):
    panda = robots["panda"]
    np.testing.assert_allclose(
        home_configuration(panda), [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398], atol=0
    )
    assert entry("panda").home_source == "SRDF panda.srdf state 'default'"
    # kinova's arm_up has joint 3 at −1.5707, outside [0.33, 5.95]: brought in by a whole turn
    kinova = robots["kinova"]
    home = home_configuration(kinova)
    j3 = kinova.joint_names.index("j2s6s200_joint_3")
    assert home[j3] == pytest.approx(-1.5707 + 2 * np.pi)
    assert entry("ur5").home_source == "middle of the joint limits"  # ur5.srdf has no state


def _gravity_share(robot, home):
    """``max_j |g_j(home)| / effort_j`` on the true model, joints without an effort limit aside."""
    g = pin.computeGeneralizedGravity(
        robot.model, robot.model.createData(), robot.to_configuration(home)
    )
    return np.max(np.abs(g) / robot.effort_limit)


def test_home_is_moved_until_the_arm_can_hold_it_against_gravity():
    # baxter's SRDF 'neutral' and pr2's 'tuck_left_arm' need more than the effort limit
    # (baxter left_s1: 50.7 N·m of 50; pr2 r_shoulder_lift_joint: 39.7 of 30)
    for name, state in (("baxter", "'neutral'"), ("pr2", "'tuck_left_arm'")):
        robot = load_robot(name, locked=default_locks(name))
        home = home_configuration(robot)
        assert _gravity_share(robot, home) <= 0.5, name
        assert state in entry(name).home_source
        assert "within half the effort limits" in entry(name).home_source
        lower, upper = robot.position_limits
        assert np.all((lower <= home) & (home <= upper)), name
        np.testing.assert_array_equal(home, home_configuration(robot))  # deterministic
    # panda's SRDF state and ur5's middle of the limits are holdable as they are: unmoved
    panda, ur5 = load_robot("panda", locked=default_locks("panda")), load_robot("ur5")
    np.testing.assert_array_equal(
        home_configuration(panda), [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398]
    )
    lower, upper = ur5.position_limits
    np.testing.assert_array_equal(home_configuration(ur5), (lower + upper) / 2)
    assert _gravity_share(panda, home_configuration(panda)) <= 0.5
    assert "effort" not in entry("panda").home_source + entry("ur5").home_source


def _linear_ratio(robot, home):
    q = robot.to_configuration(home)
    J = pin.computeFrameJacobian(
        robot.model, robot.model.createData(), q, robot.frame_id, pin.LOCAL_WORLD_ALIGNED
    )[:3]
    s = np.linalg.svd(J, compute_uv=False)
    rank = min(3, robot.nv)
    return s[rank - 1] / s[0]


def test_home_is_nudged_off_a_singularity():
    # the middle of double_pendulum_simple's limits is 0: hanging straight, a singular pose
    e = entry("double_pendulum_simple")
    robot = load_robot("double_pendulum_simple")
    assert _linear_ratio(robot, np.zeros(2)) < 1e-6
    assert e.home_source == "middle of the joint limits, moved off a singularity"
    home = home_configuration(robot)
    assert _linear_ratio(robot, home) >= 0.05
    np.testing.assert_array_equal(home, home_configuration(robot))


def test_floating_base_robots_are_refused_unless_welded():
    with pytest.raises(RobotError) as info:
        load_robot("a1")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("robot a1 is a floating-base robot (its root link 'base' carries 4")
    assert "fixed_base=True" in message
    welded = load_robot("a1", fixed_base=True)
    assert welded.fixed_base_welded and welded.nv == 12
    assert welded.model.frames[welded.frame_id].parentJoint != 0
    assert not load_robot("panda", locked=default_locks("panda")).fixed_base_welded
    # example-robot-data mounts so101 on a free flyer, but a single chain is an arm
    assert loader_for(resolve_urdf("so101")[0]).free_flyer
    assert not load_robot("so101", locked={"gripper": 0.0}).fixed_base_welded


def test_a_floating_base_urdf_outside_the_catalogue_is_detected(tmp_path):
    # a1's file copied elsewhere: no loader table, the structure says it all
    source = resolve_urdf("a1")[0]
    copy = tmp_path / "dog.urdf"
    copy.write_text(source.read_text())
    # without it, ftic cannot tell legs from a hand's fingers: it says "may", and the way out
    with pytest.raises(RobotError, match=r"may have a floating base .*robot.fixed_base: true"):
        load_robot(copy)
    # baxter has two arms and a head on its root, but example-robot-data loads it fixed
    assert not load_robot("baxter", locked=default_locks("baxter")).fixed_base_welded


def test_an_unknown_robot_lists_the_arms():
    with pytest.raises(RobotError) as info:
        load_robot("no_such_arm")
    message = str(info.value)
    assert "\n" not in message
    listed = message.split("robots: ", 1)[1].split(", ")
    assert {"panda", "ur5", "ur5_robot", "kinova", "talos_left_arm"} <= set(listed)
    assert "a1" not in listed and "g1" not in listed  # no floating-base robot
    # the arms, told from the files alone (robot.py sits below the catalogue): every arm, and
    # at most a few models that ftic then refuses for another reason
    assert set(arm_names()) <= set(listed)
    assert len(set(listed) - set(arm_names())) <= 5
    with pytest.raises(RobotError, match=r"^robot 'nope' not found: expected one of"):
        entry("nope")


def test_duplicate_frame_names_resolve_by_type(robots):
    # z1: the fixed joint and the link are both 'gripperStator'; locking joint1 reduces the model
    z1 = load_robot("z1", locked={"joint1": 0.3, "jointGripper": 0.0}, frame="gripperStator")
    frame = z1.model.frames[z1.frame_id]
    assert frame.name == "gripperStator" and frame.type == pin.FrameType.BODY
    assert [f.name for f in z1.model.frames].count("gripperStator") == 2  # names kept
    # so100: joint 'gripper' (locked: now a fixed joint) and link 'gripper'
    so100 = robots["so100"]
    fid = find_frame(so100.model, "gripper")
    assert so100.model.frames[fid].type == pin.FrameType.BODY
    assert so100.frame_id == fid
    with pytest.raises(FrameNotFound) as info:
        load_robot("z1", frame="nope", locked={"jointGripper": 0.0})
    choices = str(info.value).split("are: ", 1)[1].split(", ")
    assert len(choices) == len(set(choices)) and "gripperStator" in choices


@pytest.mark.parametrize("columns", [80, 100])
def test_ftic_robots_lists_the_arms_in_a_table_that_fits(capsys, monkeypatch, columns):
    monkeypatch.setenv("COLUMNS", str(columns))
    assert main(["robots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert max(len(line) for line in lines) <= columns  # it was up to 674 characters
    assert lines[0].split() == ["arm", "DOF", "joints", "frame", "locked", "home"]
    rows = lines[1 : lines.index("")]
    assert [line.split()[0] for line in rows] == [e.name for e in arms()]
    panda = next(line for line in rows if line.startswith("panda ")).split()
    # the finger and its mimic: the gripper's two joints
    assert panda[1:3] + panda[4:7] == ["7", "7R", "2", "gripper", "'default'"]
    # the frame in full, or cut (at 80 columns the layout may cut frames to cut fewer cells)
    assert panda[3] == "panda_hand_tcp" or "panda_hand_tcp".startswith(panda[3][:-1]), panda[3]
    assert next(line for line in rows if line.startswith("kinova ")).split()[1:4] == [
        "6",
        "3R",
        "3C",
    ]
    assert any(line.startswith("joints: R revolute") for line in lines)
    if columns == 100:  # wide enough for every frame name
        frames = slice(lines[0].index("frame"), lines[0].index("locked"))
        assert all("…" not in line[frames] for line in rows)


def test_ftic_robots_abridges_long_fields_and_widens_with_the_terminal(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    assert main(["robots"]) == 0
    narrow = capsys.readouterr().out.splitlines()
    assert any("…" in line for line in narrow)
    monkeypatch.setenv("COLUMNS", "400")
    assert main(["robots"]) == 0
    wide = capsys.readouterr().out.splitlines()
    assert wide[0].split() == ["arm", "DOF", "joints", "frame", "locked", "home", "also", "source"]
    assert not any("…" in line for line in wide)
    panda = next(line for line in wide if line.startswith("panda "))
    assert panda.endswith("panda_description/urdf/panda.urdf")
    assert "2 gripper" in panda
    assert "ur5_robot" in next(line for line in wide if line.startswith("ur5 "))
    monkeypatch.setenv("COLUMNS", "20")  # never narrower than 80
    assert main(["robots"]) == 0
    assert max(len(line) for line in capsys.readouterr().out.splitlines()) <= 80


def test_ftic_robots_json_and_all(capsys, monkeypatch):
    assert main(["robots", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [d["name"] for d in doc] == [e.name for e in arms()]
    panda = next(d for d in doc if d["name"] == "panda")
    assert panda["dof"] == 7 and panda["frame"] == "panda_hand_tcp" and not panda["floating_base"]
    assert panda["locked"]["panda_finger_joint1"] == {"position": 0.0, "reason": "gripper"}
    monkeypatch.setenv("COLUMNS", "100")
    assert main(["robots", "--all"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines[1 : lines.index("")]) == len(catalogue())
    assert max(len(line) for line in lines) <= 100
    assert next(line for line in lines if line.startswith("a1 ")).split()[:3] == ["a1", "*", "12"]
    assert "* a floating-base robot: runs with robot.fixed_base: true" in lines
    romeo = next(line for line in lines if line.startswith("romeo_laas_small "))
    assert "refused (a floating-base robot too): link 'LHipPitch_link' of" in romeo
