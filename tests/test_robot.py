"""The shipped robots against the closed forms of eq. (33), and robot loading."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.errors import FrameNotFound, JointNotFound, RobotError
from ftic.robot import Perturbation, example_robot_names, load_robot

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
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
