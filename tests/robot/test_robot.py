"""The shipped robots against the closed forms of eq. (33), and robot loading."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.errors import FrameNotFound, JointNotFound, PerturbationError, RobotError
from ftic.robot import Perturbation, check_mass_matrix, example_robot_names, load_robot
from ftic.robot.urdf_text import parse_xml, urdf_info
from urdf_chains import chain_urdf, drake_gripper_urdf

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
G = 9.81
TRUE = (2.04, 0.324, 0.448, 1.92, 0.56)  # θ1..θ5 of Section 4 (NOTES.md §5)
NOMINAL = (0.9962, 0.1225, 0.245, 1.225, 0.35)  # θ10..θ50 as printed


def closed_form(theta, q, v):
    """M(q), C(q, q̇), G(q) of eq. (33)."""
    t1, t2, t3, t4, t5 = theta
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M = np.array([[t1 + 2 * t3 * c2, t3 * c2 + t2], [t3 * c2 + t2, t2]])
    C = np.array([[-t3 * v[1] * s2, -t3 * (v[0] + v[1]) * s2], [t3 * v[0] * s2, 0.0]])
    Gq = np.array(
        [t4 * G * np.cos(q[0]) + t5 * G * np.cos(q[0] + q[1]), t5 * G * np.cos(q[0] + q[1])]
    )
    return M, C, Gq


@pytest.fixture(scope="module")
def two_link():
    return load_robot(
        ROBOTS / "two_link.urdf", nominal=ROBOTS / "two_link_nominal.urdf", frame="tool"
    )


@pytest.mark.parametrize(
    ("which", "theta", "atol"), [("model", TRUE, 1e-9), ("nominal", NOMINAL, 1e-9)]
)
def test_two_link_matches_eq33(two_link, which, theta, atol):
    model = getattr(two_link, which)
    data = model.createData()
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2)
        M, C, Gq = closed_form(theta, q, v)
        np.testing.assert_allclose(pin.crba(model, data, q), M, atol=atol, rtol=0)
        np.testing.assert_allclose(pin.computeGeneralizedGravity(model, data, q), Gq, atol=atol)
        # C q̇ + G = RNEA(q, q̇, 0): checks the Coriolis matrix of (33) through its product.
        np.testing.assert_allclose(pin.rnea(model, data, q, v, np.zeros(2)), C @ v + Gq, atol=atol)


def test_two_link_friction_and_inertias_are_valid(two_link):
    np.testing.assert_array_equal(two_link.friction, [0.3, 0.3])
    np.testing.assert_array_equal(two_link.nominal.damping, [0.0, 0.0])
    for model in (two_link.model, two_link.nominal):
        for inertia in list(model.inertias)[1:]:
            Ixx, Iyy, Izz = np.diag(inertia.inertia)
            assert Ixx + Iyy >= Izz and Iyy + Izz >= Ixx and Izz + Ixx >= Iyy
            assert inertia.mass > 0


def test_tool_is_at_the_tip(two_link):
    model = two_link.model
    data = model.createData()
    q = np.array([0.3, -0.7])
    pin.framesForwardKinematics(model, data, q)
    p = data.oMf[two_link.frame_id].translation
    x = 0.8 * np.cos(q[0]) + 0.8 * np.cos(q[0] + q[1])
    z = 0.8 * np.sin(q[0]) + 0.8 * np.sin(q[0] + q[1])
    np.testing.assert_allclose(p, [x, 0.0, z], atol=1e-12)


def test_perturbation_scales_each_link():
    exact = load_robot(ROBOTS / "two_link.urdf")
    scaled = load_robot(
        ROBOTS / "two_link.urdf", nominal=Perturbation(mass_scale=0.5, com_scale=2.0)
    )
    for a, b in zip(list(exact.model.inertias)[1:], list(scaled.nominal.inertias)[1:], strict=True):
        assert b.mass == pytest.approx(0.5 * a.mass, rel=1e-12)
        np.testing.assert_allclose(b.lever, 2.0 * a.lever, atol=1e-12)
        np.testing.assert_allclose(b.inertia, a.inertia, atol=1e-12)
    # the true model is left alone
    assert exact.model.inertias[1].mass == scaled.model.inertias[1].mass


def test_random_perturbation_is_seeded_and_bounded():
    def masses(seed):
        r = load_robot(ROBOTS / "two_link.urdf", nominal=Perturbation(random=0.2, seed=seed))
        true = np.array([i.mass for i in list(r.model.inertias)[1:]])
        return np.array([i.mass for i in list(r.nominal.inertias)[1:]]) / true

    a, b, c = masses(3), masses(3), masses(4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.all((a >= 0.8) & (a <= 1.2))


def test_example_robot_data_arm_with_locked_fingers():
    assert "panda" in example_robot_names()
    r = load_robot("panda", locked={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})
    assert r.nv == 7
    assert r.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert r.package_dirs and Path(r.package_dirs[0]).is_dir()


def test_errors_name_the_bad_value_and_the_choices(two_link):
    with pytest.raises(FrameNotFound, match=r"unknown frame 'tol'; frames of two_link are: .*tool"):
        load_robot(ROBOTS / "two_link.urdf", frame="tol")
    with pytest.raises(
        JointNotFound, match=r"unknown joint 'elbow'; joints of two_link are: joint1, joint2"
    ):
        load_robot(ROBOTS / "two_link.urdf", locked={"elbow": 0.0})
    with pytest.raises(
        RobotError, match=r"robot 'no_such_arm' not found: expected a URDF file or .*panda"
    ):
        load_robot("no_such_arm")


def test_bad_urdf_is_a_robot_error(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'></robot>")
    with pytest.raises(RobotError, match=r"cannot load URDF"):
        load_robot(bad)


def test_nominal_with_other_joints_is_refused(tmp_path):
    text = (ROBOTS / "two_link_nominal.urdf").read_text().replace('"joint2"', '"elbow"')
    other = tmp_path / "other.urdf"
    other.write_text(text)
    with pytest.raises(RobotError, match=r"has joints \['joint1', 'elbow'\], expected"):
        load_robot(ROBOTS / "two_link.urdf", nominal=other)


def test_perturbation_per_link():
    exact = load_robot(ROBOTS / "two_link.urdf")
    scaled = load_robot(
        ROBOTS / "two_link.urdf",
        nominal=Perturbation(mass_scale={"link2": 0.5}, inertia_scale={"link1": 3.0}),
    )
    (m1, m2), (s1, s2) = list(exact.model.inertias)[1:], list(scaled.nominal.inertias)[1:]
    assert (s1.mass, s2.mass) == (pytest.approx(m1.mass), pytest.approx(0.5 * m2.mass))
    np.testing.assert_allclose(s1.inertia, 3.0 * m1.inertia, atol=1e-12)
    np.testing.assert_allclose(s2.inertia, m2.inertia, atol=1e-12)


def test_perturbation_of_an_unknown_link_names_the_links():
    with pytest.raises(RobotError, match=r"unknown link 'tool'; moving links are: link1, link2"):
        load_robot(ROBOTS / "two_link.urdf", nominal=Perturbation(com_scale={"tool": 2.0}))


# --- hardening: every bad robot input is one RobotError line -----------------------------------

TWO_LINK = (ROBOTS / "two_link.urdf").read_text()
LINK1_MASS = '<mass value="2.0"/>'
LINK1_INERTIA = 'ixx="0.001" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"'
LINK1_COM = '<origin xyz="0.4 0 0" rpy="0 0 0"/>\n      <mass value="2.0"/>'
LINK2_INERTIAL = (
    '<origin xyz="0.4 0 0" rpy="0 0 0"/>\n      <mass value="1.4"/>\n'
    '      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>'
)
TOOL = '<link name="tool">'
TOOL_JOINT = '<joint name="tool_joint" type="fixed">'


def variant(tmp_path: Path, *edits: tuple[str, str], name: str = "arm.urdf") -> Path:
    """two_link.urdf with each ``(old, new)`` edit made once (``old`` must be there)."""
    text = TWO_LINK
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def refused(match: str, *args, error: type[Exception] = RobotError, **kwargs) -> str:
    """load_robot(*args, **kwargs) raises ``error`` matching ``match``, on one line; its text."""
    with pytest.raises(error, match=match) as info:
        load_robot(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message
    return message


@pytest.mark.parametrize(
    ("edits", "match"),
    [
        pytest.param(
            [(LINK1_MASS, '<mass value="-2.0"/>')],
            r"^link 'link1' of the true model \('.*arm.urdf'\) \(moved by joint 'joint1'\) has "
            r"mass -2 kg: expected a finite mass ≥ 0$",
            id="negative-mass",
        ),
        pytest.param(
            [(LINK1_MASS, '<mass value="nan"/>')],
            r"^cannot load URDF '.*arm.urdf': Inertial: mass \[nan\] is not a float; Could not "
            r"parse inertial element for Link \[link1\] \(the parser skipped",
            id="nan-mass",
        ),
        pytest.param(
            [(LINK1_MASS, '<mass value="inf"/>')], r"mass \[inf\] is not a float", id="inf-mass"
        ),
        pytest.param(
            [(LINK1_COM, LINK1_COM.replace("0.4 0 0", "nan 0 0"))],
            r"Unable to parse component \[nan\].*Link \[link1\]",
            id="nan-com",
        ),
        pytest.param(
            [(LINK1_INERTIA, LINK1_INERTIA.replace('iyy="0.5"', 'iyy="-0.5"'))],
            r"^link 'link1' of the true model .* has principal moments of inertia "
            r"\[-0.5, 0.001, 0.5\] kg·m²: expected them ≥ 0",
            id="not-semidefinite",
        ),
        pytest.param(
            [(LINK1_INERTIA, LINK1_INERTIA.replace('ixx="0.001"', 'ixx="5"'))],
            r"^link 'link1' .* principal moments of inertia \[0.5, 0.5, 5\] kg·m², which break "
            r"the triangle inequality: expected I1 \+ I2 ≥ I3 \(robot.balance_inertia: true, "
            r"or load_robot\(balance_inertia=True\), sets such moments to their mean, as "
            r"MuJoCo's balanceinertia does\)$",
            id="triangle-inequality",
        ),
        pytest.param(
            [
                (
                    TOOL,
                    TOOL + '<inertial><mass value="-0.5"/><inertia ixx="0.01" ixy="0" ixz="0" '
                    'iyy="0.01" iyz="0" izz="0.01"/></inertial>',
                )
            ],
            r"^link 'tool' of the true model .* \(fixed to joint 'joint2'\) has mass -0.5 kg",
            id="negative-mass-of-a-fixed-link",
        ),
        pytest.param(
            [('<dynamics damping="0.3" friction="0"/>', '<dynamics damping="-0.3"/>')],
            r"^joint 'joint1' of the true model .* has damping -0.3 N·m·s/rad: expected a finite "
            r"viscous friction ≥ 0$",
            id="negative-friction",
        ),
    ],
)
def test_impossible_physics_in_the_true_model_is_refused(tmp_path, capfd, edits, match):
    refused(match, variant(tmp_path, *edits))
    assert capfd.readouterr().err == ""  # the parser's own lines were folded in, not printed


def test_impossible_physics_in_a_nominal_urdf_is_refused(tmp_path):
    bad = variant(tmp_path, (LINK1_MASS, '<mass value="-2.0"/>'), name="nominal.urdf")
    refused(
        r"^link 'link1' of the nominal model \('.*nominal.urdf'\) .* has mass -2 kg",
        ROBOTS / "two_link.urdf",
        nominal=bad,
    )


def test_a_massless_tool_frame_link_is_fine_but_a_massless_moving_link_is_not(tmp_path):
    # two_link's tool link has no inertial; fixed to link2, it is merged into joint2's body.
    load_robot(ROBOTS / "two_link.urdf", frame="tool")
    # On a joint of its own it moves nothing: M(q) is singular whatever q, refused at load.
    revolute = TOOL_JOINT.replace('"fixed"', '"revolute"')
    limits = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
    arm = variant(tmp_path, (TOOL_JOINT, revolute + limits))
    refused(
        r"^link 'tool' of the true model \('.*arm.urdf'\) \(moved by joint 'tool_joint'\) has no "
        r"mass and no inertia, nor has anything it carries: the joint would move nothing; give "
        r"the link an <inertial>, or lock the joint$",
        arm,
    )
    # check_mass_matrix names it too, on a model built without ftic's checks
    raw = pin.buildModelFromUrdf(str(arm))
    with pytest.raises(
        RobotError,
        match=r"^the mass matrix M\(q\) of raw at q = \[0, 0, 0\] is singular \(smallest "
        r"eigenvalue .*\): joint 'tool_joint' moves no mass \(link 'tool' and the links it "
        r"carries have zero mass and inertia\); give every moving link",
    ):
        check_mass_matrix(raw, pin.neutral(raw), "raw")
    check_mass_matrix(load_robot(arm, locked={"tool_joint": 0.0}).model, np.zeros(2), "locked")


def test_check_mass_matrix(tmp_path):
    r = load_robot(ROBOTS / "two_link.urdf", nominal=ROBOTS / "two_link_nominal.urdf")
    for q in np.random.default_rng(2).uniform(-np.pi, np.pi, (10, 2)):
        check_mass_matrix(r.model, q, "the true model")
        check_mass_matrix(r.nominal, q, "the nominal model")
    # link2 a point mass on joint2's axis: possible physics, but joint2 moves no inertia.
    on_axis = (
        LINK2_INERTIAL.replace('xyz="0.4 0 0"', 'xyz="0 0 0"')
        .replace("0.1", "0")
        .replace("0.001", "0")
    )
    point = load_robot(variant(tmp_path, (LINK2_INERTIAL, on_axis)))
    with pytest.raises(
        RobotError, match=r"joint 'joint2' moves no inertia about its axis \(link 'link2' and"
    ):
        check_mass_matrix(point.model, np.array([0.3, -0.2]), "the true model")
    huge = pin.Model(r.model)
    huge.inertias[1] = pin.Inertia(1e300, np.array([1e200, 0.0, 0.0]), np.eye(3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(RobotError, match=r"M\(q\) of huge at q = \[0, 0\] is not finite"):
            check_mass_matrix(huge, np.zeros(2), "huge")
    with pytest.raises(RobotError, match=r"^x: q has shape \(3,\): expected 2 finite numbers$"):
        check_mass_matrix(r.model, np.zeros(3), "x")
    with pytest.raises(RobotError, match=r"^x: q = \[nan, 0\]: expected finite numbers$"):
        check_mass_matrix(r.model, np.array([np.nan, 0.0]), "x")


def test_perturbations_to_impossible_physics_are_refused_without_numpy_warnings(tmp_path):
    two_link = ROBOTS / "two_link.urdf"
    heavy = variant(
        tmp_path, (LINK1_INERTIA, LINK1_INERTIA.replace('"0.5"', '"5"').replace("0.5", "5"))
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        refused(
            r"^link 'link1' of the nominal model \(the true model '.*two_link.urdf' perturbed\) "
            r"\(moved by joint 'joint1'\) has mass -2 kg",
            two_link,
            nominal=Perturbation(mass_scale=-1.0),
        )
        refused(
            r"^mass_scale makes the mass of link 'link1' overflow: expected a smaller factor$",
            two_link,
            nominal=Perturbation(mass_scale=1e308),
            error=PerturbationError,
        )
        refused(
            r"^inertia_scale makes the rotational inertia of link 'link1' overflow",
            heavy,
            nominal=Perturbation(inertia_scale=1e308),  # 5 · 1e308 overflows
            error=PerturbationError,
        )
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize(
    ("perturbation", "match"),
    [
        (Perturbation(com_scale=float("nan")), r"^com_scale is nan: expected a finite number$"),
        (
            Perturbation(mass_scale={"link2": float("inf")}),
            r"^mass_scale for link 'link2' is inf: expected a finite number$",
        ),
        (Perturbation(random=1.5), r"^random is 1.5: expected 0 ≤ random < 1$"),
        (Perturbation(seed=-1), r"^seed is -1: expected an integer ≥ 0$"),
    ],
)
def test_bad_perturbation_parameters_are_refused(perturbation, match):
    refused(match, ROBOTS / "two_link.urdf", nominal=perturbation, error=PerturbationError)


def test_nominal_with_other_joint_types_is_refused(tmp_path):
    nominal = (ROBOTS / "two_link_nominal.urdf").read_text()
    joint2 = '<joint name="joint2" type="revolute">'
    axis2 = '<origin xyz="0.7 0 0" rpy="0 0 0"/>\n    <axis xyz="0 -1 0"/>'
    assert joint2 in nominal and axis2 in nominal

    def nominal_with(old, new):
        path = tmp_path / "nominal.urdf"
        path.write_text(nominal.replace(old, new))
        return path

    refused(
        r"^joint 'joint2' of the nominal model '.*nominal.urdf' is JointModelPrismaticUnaligned "
        r"\(nq = 1, nv = 1\), expected JointModelRevoluteUnaligned \(nq = 1, nv = 1\) as in "
        r"two_link$",
        ROBOTS / "two_link.urdf",
        nominal=nominal_with(joint2, joint2.replace("revolute", "prismatic")),
    )
    refused(
        r"^joint 'joint2' of the nominal model .* is JointModelRY ",
        ROBOTS / "two_link.urdf",
        nominal=nominal_with(axis2, axis2.replace("0 -1 0", "0 1 0")),
    )
    refused(
        r"^joint 'joint2' of the nominal model .* has axis \[0.7071, 0.7071, 0\], expected "
        r"\[0, -1, 0\] as in two_link$",
        ROBOTS / "two_link.urdf",
        nominal=nominal_with(axis2, axis2.replace("0 -1 0", "1 1 0")),
    )


def test_a_robot_without_movable_joints_is_refused(tmp_path):
    refused(
        r"^robot two_link has no movable joints \(after locking 'joint1', 'joint2'\): expected "
        r"at least one revolute or prismatic joint left$",
        ROBOTS / "two_link.urdf",
        locked={"joint1": 0.0, "joint2": 0.5},
    )
    fixed = variant(
        tmp_path,
        ('<joint name="joint1" type="revolute">', '<joint name="joint1" type="fixed">'),
        ('<joint name="joint2" type="revolute">', '<joint name="joint2" type="fixed">'),
    )
    refused(r"^robot two_link has no movable joints \(its URDF '.*arm.urdf' has only fixed", fixed)


def test_the_urdf_parser_console_output_is_folded_into_the_error(tmp_path, capfd):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'></robot>")
    message = refused(r"^cannot load URDF '.*bad.urdf': ", bad)
    assert "XML_ERROR_MISMATCHED_ELEMENT" in message  # urdfdom's line, not only pinocchio's
    load_robot(ROBOTS / "two_link.urdf")  # a good URDF: silent too
    os.write(2, b"fd 2 is back\n")
    out, err = capfd.readouterr()
    assert (out, err) == ("", "fd 2 is back\n")


_CHILD = """
import os, sys
from ftic.errors import RobotError
from ftic.robot import load_robot
if sys.argv[2] == "closed":
    os.close(2)
try:
    load_robot(sys.argv[1])
except RobotError as exc:
    print(exc)
"""


@pytest.mark.parametrize("stderr", ["pipe", "closed"])
def test_the_urdf_parser_is_silent_when_stderr_is_a_pipe_or_closed(tmp_path, stderr):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'></robot>")
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, str(bad), stderr],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.startswith(f"cannot load URDF {str(bad)!r}: ")
    assert proc.stdout.count("\n") == 1


def test_what_is_not_a_regular_file_is_refused_before_parsing(tmp_path):
    folder = tmp_path / "arm.urdf"
    folder.mkdir()
    refused(
        r"^robot '.*arm.urdf' is a directory, not a URDF file: expected a URDF file or one of "
        r"example-robot-data's robots: .*panda",
        folder,
    )
    refused(r"^robot '/dev/zero' is a character device, not a URDF file", "/dev/zero")
    refused(
        r"^robot '.*arm.urdf' is a directory",
        ROBOTS / "two_link.urdf",
        nominal="arm.urdf",
        base=tmp_path,
    )
    huge = tmp_path / "huge.urdf"
    with huge.open("wb") as f:
        f.truncate(50 * 2**20 + 1)  # sparse: no disk space used
    refused(r"^URDF '.*huge.urdf' is 50.0 MB: expected a URDF file of at most 50 MB$", huge)


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "arm.urdf"
    os.mkfifo(fifo)
    result: list[BaseException | None] = []

    def load():
        try:
            load_robot(fifo)
            result.append(None)
        except Exception as exc:
            result.append(exc)

    thread = threading.Thread(target=load, daemon=True)
    thread.start()
    thread.join(20)
    if thread.is_alive():  # blocked opening the FIFO: unblock it, then fail
        fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
        thread.join(20)
        pytest.fail("load_robot blocked on a FIFO")
    assert isinstance(result[0], RobotError), result
    assert "is a named pipe (FIFO), not a URDF file" in str(result[0])


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_an_unreadable_urdf_is_refused(tmp_path):
    arm = variant(tmp_path)
    arm.chmod(0)
    refused(r"^URDF '.*arm.urdf' is not readable", arm)


def test_bad_strings_as_robot_sources_are_robot_errors(tmp_path):
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    cases = [
        ("arm\0.urdf", r"^robot 'arm\\x00.urdf' is not a valid path \(it contains a NUL byte\)"),
        ("\ud800.urdf", r"^robot '\\ud800.urdf' is not a valid path \(it has a character the"),
        ("x" * 300 + ".urdf", r"^robot 'xxx.*\.\.\..*urdf' is a path too long for the file"),
        (str(tmp_path / "loop1"), r"^robot '.*loop1' is a loop of symbolic links: expected a"),
    ]
    for source, match in cases:
        message = refused(match, source)
        assert "x" * 100 not in message
        refused(match.replace("^robot", "robot"), ROBOTS / "two_link.urdf", nominal=source)
    long = "/".join(["y" * 50] * 20)  # no component too long, just a long path: said whole
    message = refused(r"^URDF file 'yyy.*yyy' not found: expected the path of an existing ", long)
    assert f"'{long}'" in message


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        (float("nan"), "nan"),
        (float("inf"), "inf"),
        ("abc", "'abc'"),
        (None, "None"),
        (True, "True"),
    ],
)
def test_locked_joints_need_finite_positions(value, shown):
    refused(
        rf"^cannot lock joint 'joint2' at {shown}: expected a finite position \[rad or m\]$",
        ROBOTS / "two_link.urdf",
        locked={"joint2": value},
    )


def test_odd_joint_and_frame_names_are_not_found_errors():
    two_link = ROBOTS / "two_link.urdf"
    refused(r"^unknown joint '\\ud800'; joints of two_link", two_link, locked={"\ud800": 0.0})
    refused(r"^unknown joint 'a\\x00b'", two_link, locked={"a\0b": 0.0}, error=JointNotFound)
    message = refused(r"^unknown joint 'jjj.*\.\.\..*jjj'", two_link, locked={"j" * 1000: 0.0})
    assert len(message) < 200
    refused(r"^unknown frame '\\ud800'; frames of two_link", two_link, frame="\ud800")
    refused(r"^unknown frame 'fff.*\.\.\.", two_link, frame="f" * 1000, error=FrameNotFound)
    refused(r"^locked joints are \['joint2'\]: expected a mapping", two_link, locked=["joint2"])


def test_shipped_urdfs_with_impossible_inertias_are_refused_naming_the_link():
    refused(
        r"^link 'LHipPitch_link' of the true model \('.*romeo_laas_small.urdf'\) \(moved by "
        r"joint 'LHipPitch_joint'\) has principal moments of inertia \[-0.00272, .*expected them",
        "romeo_laas_small",
    )
    assert load_robot("ur5_robot").nv == 6


# --- any arm: continuous joints, mimic joints, limits, frames, nominal write-out ----------------

from ftic.errors import FticWarning  # noqa: E402
from ftic.robot import default_frame, default_locks, find_frame, write_nominal_urdf  # noqa: E402

JOINT2 = '<joint name="joint2" type="revolute">'


def test_continuous_joints_are_angles_outside_and_cos_sin_inside():
    r = load_robot("double_pendulum_continuous")
    assert (r.nq, r.nv) == (4, 2)
    np.testing.assert_array_equal(r.continuous, [True, True])
    np.testing.assert_array_equal(r.q_index, [0, 2])
    assert r.joint_types == ("continuous", "continuous")
    angles = np.array([0.3, -2.9])
    q = r.to_configuration(angles)
    np.testing.assert_allclose(q, [np.cos(0.3), np.sin(0.3), np.cos(-2.9), np.sin(-2.9)])
    np.testing.assert_allclose(r.to_angles(q), angles, atol=1e-15)
    np.testing.assert_allclose(r.to_angles(r.to_configuration([4.0, 0.0])), [4.0 - 2 * np.pi, 0])
    batch = np.random.default_rng(0).uniform(-3, 3, (5, 2))
    np.testing.assert_allclose(r.to_angles(r.to_configuration(batch)), batch, atol=1e-14)
    # q is a valid Pinocchio configuration: pin.difference agrees with the angles
    np.testing.assert_allclose(
        pin.difference(r.model, r.to_configuration([0, 0]), q), angles, atol=1e-14
    )
    lower, upper = r.position_limits
    assert np.all(lower == -np.inf) and np.all(upper == np.inf)
    # a kinova: 3 continuous joints among revolute ones
    kinova = load_robot("kinova")
    assert kinova.joint_types.count("continuous") == 3
    np.testing.assert_array_equal(
        kinova.continuous, [t == "continuous" for t in kinova.joint_types]
    )
    assert kinova.nq == kinova.nv + 3
    np.testing.assert_array_equal(
        kinova.q_index, [kinova.model.joints[i].idx_q for i in range(1, kinova.model.njoints)]
    )


def test_a_locked_continuous_joint_keeps_its_angle():
    def tip(robot, angles):
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, robot.to_configuration(angles))
        return data.oMf[find_frame(robot.model, "link2")]

    full = load_robot("double_pendulum_continuous")
    locked = load_robot("double_pendulum_continuous", locked={"joint2": 1.2})
    assert (
        locked.nv == 1 and locked.locked == {"joint2": 1.2} and locked.continuous.tolist() == [True]
    )
    expected, got = tip(full, [0.4, 1.2]), tip(locked, [0.4])
    np.testing.assert_allclose(got.rotation, expected.rotation, atol=1e-12)
    np.testing.assert_allclose(got.translation, expected.translation, atol=1e-12)
    assert not np.allclose(tip(full, [0.4, 0.0]).rotation, expected.rotation)


def test_joints_with_several_velocities_are_refused(tmp_path):
    planar = variant(tmp_path, (JOINT2, '<joint name="joint2" type="planar">'))
    refused(
        r"^joint 'joint2' of '.*arm.urdf' is a planar joint \(nq = 4, nv = 3\): ftic supports "
        r"revolute, prismatic and continuous joints \(one velocity each\)$",
        planar,
    )
    floating = variant(tmp_path, (JOINT2, '<joint name="joint2" type="floating">'))
    refused(r"^joint 'joint2' .* is a floating \(free-flyer\) joint \(nq = 7, nv = 6\)", floating)


def test_limits_are_in_angle_coordinates_with_inf_where_none():
    panda = load_robot("panda", locked=default_locks("panda"))
    lower, upper = panda.position_limits
    assert lower[3] == -3.0718 and upper[3] == -0.0698
    assert panda.velocity_limit[0] == 2.175 and panda.effort_limit[4] == 12.0
    # double_pendulum: limits 0, 0 and velocity and effort 0 in its URDF: none given
    dp = load_robot("double_pendulum")
    lower, upper = dp.position_limits
    assert np.all(np.isinf(lower)) and np.all(np.isinf(upper)) and np.all(lower < 0)
    assert np.all(dp.velocity_limit == np.inf) and np.all(dp.effort_limit == np.inf)
    two = load_robot(ROBOTS / "two_link.urdf")
    np.testing.assert_array_equal(two.position_limits[0], [-3.14159, -3.14159])
    assert two.joint_types == ("revolute", "revolute")


def _mimic_arm(tmp_path, multiplier="2", offset="0.1"):
    """two_link with a revolute tool joint, tool_joint = multiplier · joint2 + offset."""
    mimic = f'<mimic joint="joint2" multiplier="{multiplier}" offset="{offset}"/>'
    revolute = TOOL_JOINT.replace('"fixed"', '"revolute"')
    limits = '<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>'
    return variant(tmp_path, (TOOL_JOINT, revolute + limits + mimic))


def test_mimic_joints_are_locked_never_independent(tmp_path):
    arm = _mimic_arm(tmp_path)
    notice = r"^joint 'tool_joint' of two_link mimics joint 'joint2' \(a <mimic> in its URDF\); "
    with pytest.warns(FticWarning, match=notice + r".* locked at 0.1 while 'joint2' moves"):
        r = load_robot(arm, locked={})
    assert r.joint_names == ["joint1", "joint2"] and r.locked == {"tool_joint": 0.1}
    assert r.lock_reasons == {"tool_joint": "mimic of joint2"}
    # the leader locked: the follower sits where the mimic says, silently
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = load_robot(arm, locked={"joint2": 0.5})
        assert r.joint_names == ["joint1"]
        assert r.locked == {"joint2": 0.5, "tool_joint": pytest.approx(1.1)}
        assert r.lock_reasons == {"joint2": "requested", "tool_joint": "mimic of joint2"}
        assert default_locks(arm) == {"tool_joint": 0.1}
    # None, the default locks: the same lock, and the same warning (the leader moves)
    with pytest.warns(FticWarning, match=notice + r".* locked at 0.1 while 'joint2' moves"):
        assert load_robot(arm).locked == {"tool_joint": 0.1}
    tool = r.model.frames[find_frame(r.model, "tool")]
    # the tool's orientation: joint2 turned by 0.5 about −y (baked into joint1's body), then 1.1
    # about z
    expected = pin.utils.rotate("y", -0.5) @ pin.utils.rotate("z", 1.1)
    np.testing.assert_allclose(tool.placement.rotation, expected, atol=1e-12)
    refused(
        r"^cannot load URDF .*: multiplier value \(x\) is not a valid float; Could not parse "
        r"mimic element for joint \[tool_joint\]",
        _mimic_arm(tmp_path, multiplier="x"),
    )
    refused(r"offset value \(inf\) is not a valid float", _mimic_arm(tmp_path, offset="inf"))


def test_panda_locks_its_fingers_by_default_and_its_mimic_finger_always():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = load_robot("panda")
    assert r.nv == 7 and r.locked == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    assert r.lock_reasons["panda_finger_joint1"] == "gripper"
    with pytest.warns(FticWarning, match=r"'panda_finger_joint2' of panda mimics joint "):
        r = load_robot("panda", locked={})
    assert r.nv == 8 and "panda_finger_joint2" not in r.joint_names
    assert load_robot(ROBOTS / "two_link.urdf").locked == {}


def test_default_frame_is_a_tool_frame_or_the_tip_never_the_base(tmp_path):
    two = load_robot(ROBOTS / "two_link.urdf")
    assert two.frame == "tool"
    no_tool = variant(
        tmp_path,
        (TOOL, '<link name="wrist">'),
        ('<child link="tool"/>', '<child link="wrist"/>'),
    )
    r = load_robot(no_tool)
    assert r.frame == "wrist"  # the last link frame on the deepest joint
    assert r.model.frames[default_frame(r.model)].parentJoint == 2
    with pytest.warns(FticWarning, match=r"interaction frame 'base_link' .* is on the fixed base"):
        load_robot(ROBOTS / "two_link.urdf", frame="base_link")


@pytest.fixture(scope="module")
def panda_perturbed():
    return load_robot(
        "panda", locked=default_locks("panda"), nominal=Perturbation(random=0.3, seed=11)
    )


def _same_nominal(a, b, seed=0):
    assert list(a.nominal.names) == list(b.nominal.names)
    for x, y in zip(list(a.nominal.inertias)[1:], list(b.nominal.inertias)[1:], strict=True):
        np.testing.assert_allclose(y.toDynamicParameters(), x.toDynamicParameters(), atol=1e-9)
    rng = np.random.default_rng(seed)
    da, db = a.nominal.createData(), b.nominal.createData()
    for _ in range(10):
        q = a.to_configuration(rng.uniform(-np.pi, np.pi, a.nv))
        v, w = rng.normal(size=a.nv), rng.normal(size=a.nv)
        np.testing.assert_allclose(
            pin.rnea(b.nominal, db, q, v, w), pin.rnea(a.nominal, da, q, v, w), atol=1e-9, rtol=0
        )
    np.testing.assert_array_equal(b.nominal.damping, 0.0)


@pytest.mark.parametrize("perturbation", [
    Perturbation(random=0.4, seed=3),
    Perturbation(mass_scale={"link2": 0.7}, com_scale=1.3, inertia_scale={"link1": 2.0}),
])  # fmt: skip
def test_nominal_urdf_reloads_as_the_same_nominal_two_link(tmp_path, perturbation):
    r = load_robot(ROBOTS / "two_link.urdf", nominal=perturbation)
    path = write_nominal_urdf(r, tmp_path / "nominal.urdf")
    text = path.read_text()
    assert "<dynamics" not in text and "<mesh" not in text and "<visual" not in text
    back = load_robot(ROBOTS / "two_link.urdf", nominal=path, locked=r.locked)
    _same_nominal(r, back)
    # the file's own friction-free model is the nominal too
    assert not np.allclose(back.nominal.inertias[1].mass, r.model.inertias[1].mass) or (
        perturbation.random == 0
    )


def test_nominal_urdf_reloads_as_the_same_nominal_panda(tmp_path, panda_perturbed):
    r = panda_perturbed
    path = write_nominal_urdf(r, tmp_path / "nominal.urdf")
    text = path.read_text()
    assert "panda_finger_joint" not in text  # locked joints are gone from the file
    back = load_robot("panda", nominal=path, locked=r.locked)
    _same_nominal(r, back, seed=1)


def test_a_nominal_missing_an_unlocked_joint_is_still_refused(tmp_path, panda_perturbed):
    path = write_nominal_urdf(panda_perturbed, tmp_path / "nominal.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # finger 2 mimics finger 1, which stays free here
        refused(
            r"^nominal model '.*nominal.urdf' has joints \['panda_joint1', .*'panda_joint7'\], "
            r"expected those of panda: \['panda_joint1', .*'panda_finger_joint1'\]$",
            "panda",
            nominal=path,
            locked={},
        )


def test_a_base_suspension_joint_is_locked_by_default(tmp_path):
    suspension = TOOL_JOINT.replace(
        '"tool_joint" type="fixed"', '"suspension_joint" type="prismatic"'
    )
    limits = '<axis xyz="0 0 1"/><limit lower="-0.01" upper="0.02" effort="100" velocity="1"/>'
    arm = variant(tmp_path, (TOOL_JOINT, suspension + limits))
    assert default_locks(arm) == {"suspension_joint": 0.0}
    r = load_robot(arm)
    assert r.joint_names == ["joint1", "joint2"]
    assert r.lock_reasons == {"suspension_joint": "suspension"}


def test_undeclared_xml_prefixes_hide_no_mimic_joint(tmp_path):
    """Drake's ``drake:`` prefix, undeclared: urdfdom (TinyXML) reads the file, and so does
    ftic's one XML reader, which finds the ``<mimic>``: the follower is locked where its leader
    puts it, by the gripper lock (the leader at 0) and, the leader free, at its offset."""
    path = tmp_path / "drake.urdf"
    path.write_text(drake_gripper_urdf())
    with pytest.raises(ET.ParseError, match="unbound prefix"):  # why a namespace parser fails
        ET.parse(path)
    root = parse_xml(path.read_bytes(), "the URDF")
    assert root.find("drake:collision_filter_group") is not None
    assert urdf_info(path).mimic == {"jaw_b": ("jaw_a", 1.0, 0.01)}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = load_robot(path)
    assert r.joint_names == ["j0", "j1", "j2"]
    assert r.locked == {"jaw_a": 0.0, "jaw_b": pytest.approx(0.01)}
    assert r.lock_reasons == {"jaw_a": "gripper", "jaw_b": "mimic of jaw_a"}
    # names with no gripper word: the leader moves, the follower is locked with a warning
    plain = tmp_path / "plain.urdf"
    plain.write_text(drake_gripper_urdf("slide", "slide_copy"))
    with pytest.warns(FticWarning, match=r"'slide_copy' of chain mimics joint 'slide'"):
        r = load_robot(plain)
    assert r.joint_names == ["j0", "j1", "j2", "slide"] and r.locked == {"slide_copy": 0.01}


def test_balance_inertia_sets_the_moments_that_break_the_triangle_to_their_mean(tmp_path):
    """A link with principal moments 1e-3, 1e-3, 1e-2 (1e-3 + 1e-3 < 1e-2): refused, naming
    ``robot.balance_inertia``; with it, that link's moments are their mean 4e-3 (its mass and
    centre kept), the other links untouched, and :attr:`Robot.balanced` says so."""
    text = chain_urdf(["revolute"] * 3, axes=["0 0 1", "0 1 0", "0 1 0"])
    bad = '<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"/>'
    head, sep, tail = text.partition('<link name="link1">')
    good = '<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>'
    path = tmp_path / "thin.urdf"
    path.write_text(head + sep + tail.replace(good, bad, 1))
    with pytest.raises(RobotError, match=r"link 'link1' .* break the triangle inequality: .*"
                       r"robot.balance_inertia: true"):  # fmt: skip
        load_robot(path)
    plain = load_robot(ROBOTS / "two_link.urdf")
    assert plain.balanced == {}
    r = load_robot(path, balance_inertia=True)
    assert list(r.balanced) == ["link1"]
    before, after = r.balanced["link1"]
    np.testing.assert_allclose(before, [1e-3, 1e-3, 1e-2])
    np.testing.assert_allclose(after, [4e-3] * 3)
    body = r.model.inertias[2]  # joint j1 carries link1
    np.testing.assert_allclose(body.inertia, 4e-3 * np.eye(3), atol=1e-15)
    assert body.mass == 1.0
    np.testing.assert_allclose(body.lever, [0.25, 0, 0])
    np.testing.assert_allclose(r.model.inertias[1].inertia, 0.02 * np.eye(3))


def test_a_fixed_multi_chain_robot_is_not_called_floating_base(tmp_path):
    """Two fingers from one root link and no ``world``: ftic cannot tell a hand on its mount from
    a legged robot, so it asks for ``fixed_base``, without saying the base floats."""
    text = drake_gripper_urdf("finger_left_joint", "finger_right_joint")
    # the fingers hang from the root itself: a two-finger platform
    text = text.replace(
        '<parent link="link2"/><child link="finger_', '<parent link="base"/><child link="finger_'
    )
    text = text.replace('<mimic joint="finger_left_joint" multiplier="1" offset="0.01"/>', "")
    path = tmp_path / "fingers.urdf"
    path.write_text(text)
    message = refused(
        r"^robot chain may have a floating base \(its root link 'base' carries 3 ", path
    )
    assert "floating-base robot" not in message and "robot.fixed_base: true" in message
    r = load_robot(path, fixed_base=True)
    assert r.fixed_base_welded and r.joint_names == ["j0", "j1", "j2"]  # fingers: gripper locks


def test_a_xacro_file_is_told_to_be_expanded(tmp_path):
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(
        '<?xml version="1.0"?>\n<robot name="a" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<xacro:include filename="b.xacro"/><xacro:arm prefix=""/></robot>'
    )
    refused(r"^cannot load URDF .*: No link elements .*; it is a xacro file: expand it", path)
    named = tmp_path / "plain.urdf"  # the same markup in a .urdf: still xacro
    named.write_text(path.read_text())
    refused(r"; it is a xacro file: expand it into a URDF first \(xacro plain.urdf > ", named)
