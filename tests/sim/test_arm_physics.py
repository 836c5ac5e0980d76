"""Physics of ftic on catalogued arms, each checked against an independent computation.

1. ``τ_h = Jᵀ f`` (:class:`~ftic.sim.plant.InteractionJacobian`) equals the virtual work of the
   force or wrench by central finite differences of the interaction frame's world placement
   (``pin.integrate`` steps, so continuous joints are stepped on their circle).
2. ``controller.convention``: under a constant push along the tool's most mobile direction,
   ``compliant`` moves the tool with the force and ``paper`` against it, by about the admittance
   model's static displacement ``J K_d⁻¹ Jᵀ f``.
3. The ``nominal.urdf`` a run writes, loaded back as ``robot.nominal``, reproduces the run's
   torques to float rounding (and a different nominal model does not).
4. Refused inputs give exit code 2 and a single ``error:`` line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.cli import main
from ftic.robot import Robot, load_robot
from ftic.robot.catalogue import arms
from ftic.scenario.schema import validate
from ftic.sim.builder import build
from ftic.sim.logfile import read_log
from ftic.sim.plant import InteractionJacobian
from ftic.sim.tuning import robot_weight
from urdf_chains import push_scenario

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

#: kinova and double_pendulum_continuous have continuous joints (nq > nv).
ARMS = [
    "panda",
    "ur5",
    "kinova",
    "z1",
    "xarm7",
    "talos_arm",
    "baxter",
    "double_pendulum_continuous",
]


@pytest.fixture(scope="module", params=ARMS)
def robot(request: pytest.FixtureRequest) -> Robot:
    return load_robot(request.param)


def test_the_arms_are_catalogued_arms() -> None:
    names = {entry.name for entry in arms()}
    assert set(ARMS) <= names, sorted(set(ARMS) - names)
    assert any(load_robot(n).nq > load_robot(n).nv for n in ARMS), "no continuous joint covered"


# --------------------------------------------------------------------------- 1. virtual work


def random_configuration(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """A configuration drawn in angle coordinates inside the position limits (±π if none)."""
    lower, upper = robot.position_limits
    lo = np.where(np.isfinite(lower), lower, -np.pi)
    hi = np.where(np.isfinite(upper), upper, np.pi)
    angles = lo + (hi - lo) * rng.uniform(0.02, 0.98, robot.nv)
    q = robot.to_configuration(angles)
    assert np.allclose(robot.to_angles(q), angles)
    return q


def frame_placement(robot: Robot, data: pin.Data, q: np.ndarray) -> pin.SE3:
    pin.forwardKinematics(robot.model, data, q)
    pin.updateFramePlacement(robot.model, data, robot.frame_id)
    return pin.SE3(data.oMf[robot.frame_id])


def virtual_work(robot: Robot, q: np.ndarray, wrench: np.ndarray, eps: float = 1e-5) -> np.ndarray:
    """``∂W/∂v_i`` of a world force (3) or ``[force, moment]`` (6) at the interaction frame,
    by central differences of the frame's position and orientation along each velocity
    direction ``e_i`` (``q ⊕ ±ε e_i``)."""
    data = robot.model.createData()
    tau = np.empty(robot.nv)
    for i in range(robot.nv):
        step = np.zeros(robot.nv)
        step[i] = eps
        plus = frame_placement(robot, data, pin.integrate(robot.model, q, step))
        minus = frame_placement(robot, data, pin.integrate(robot.model, q, -step))
        dp = (plus.translation - minus.translation) / (2 * eps)
        work = wrench[:3] @ dp
        if wrench.size == 6:  # world-frame angular displacement: R₊ R₋ᵀ = exp([ω] 2ε)
            dtheta = pin.log3(plus.rotation @ minus.rotation.T) / (2 * eps)
            work += wrench[3:] @ dtheta
        tau[i] = work
    return tau


@pytest.mark.parametrize("dim", [3, 6])
def test_interaction_torque_is_the_virtual_work(robot: Robot, dim: int) -> None:
    rng = np.random.default_rng([dim, robot.nv, robot.nq])
    jacobian = InteractionJacobian(robot.model, robot.frame_id, dim)
    assert robot.model.frames[robot.frame_id].name == robot.frame
    for _ in range(3):
        q = random_configuration(robot, rng)
        wrench = rng.normal(size=dim) * np.array([10.0, 10.0, 10.0, 1.0, 1.0, 1.0])[:dim]
        tau = jacobian.torque(q, wrench)
        expected = virtual_work(robot, q, wrench)
        assert tau.shape == (robot.nv,)
        scale = max(np.max(np.abs(expected)), 1e-3)
        np.testing.assert_allclose(tau, expected, rtol=1e-6, atol=1e-6 * scale)


# --------------------------------------------------------------------------- 2. sign convention

PUSH = 0.02  # of the chain's weight
K_D = 16.0  # AIM's default desired stiffness (scenario.AIMSpec)


def tool_position(robot: Robot, q: np.ndarray) -> np.ndarray:
    return frame_placement(robot, robot.model.createData(), q).translation.copy()


@pytest.mark.parametrize("name", ARMS)
def test_convention_sets_which_way_a_push_moves_the_tool(name: str) -> None:
    home = build(validate(push_scenario(name, "paper", [0.0, 0.0, 0.0]), base=CONFIGS))
    robot, q0 = home.robot, home.plant.q.copy()
    J = pin.computeFrameJacobian(
        robot.model, robot.model.createData(), q0, robot.frame_id, pin.LOCAL_WORLD_ALIGNED
    )[:3]
    # the admittance's Cartesian compliance at home, J K_d⁻¹ Jᵀ, with the K_d the robot's tuning
    # chose (the paper's 16 where it scales none); a push along its most compliant direction
    # deflects the tool statically by PUSH·m·g·λ_max along it
    K = np.diag(home.controller.laws[0].admittance.K_d)
    assert np.all(K >= K_D)
    compliance, vectors = np.linalg.eigh(J @ np.diag(1.0 / K) @ J.T)
    direction = vectors[:, -1]
    weight = PUSH * robot_weight(robot)
    static = weight * compliance[-1]
    for convention, sign in (("compliant", 1.0), ("paper", -1.0)):
        data = push_scenario(name, convention, [float(x) for x in PUSH * direction])
        result = build(validate(data, base=CONFIGS)).run()
        assert result.complete
        moved = tool_position(robot, result.q[-1]) - tool_position(robot, result.q[0])
        along = float(moved @ direction)
        assert 0.5 * static < sign * along < 1.5 * static, (convention, along, static, moved)
        assert sign * along > 0.5 * np.linalg.norm(moved), (convention, along, moved)


# --------------------------------------------------------------------------- 3. nominal.urdf


def _run(config: str | Path, out: Path, *args: str) -> np.ndarray:
    code = main(["run", str(config), "--out", str(out), "--no-figures", "--no-replay", *args])
    assert code == 0, (config, args)
    return read_log(out / "log.npz")["tau"]


@pytest.mark.parametrize("name", ARMS)
def test_nominal_urdf_reproduces_the_run(name: str, tmp_path: Path) -> None:
    first = tmp_path / "first"
    tau = _run("generic_arm", first, "--robot", name, "--set", "sim.duration=1.0")
    nominal = first / "nominal.urdf"
    assert nominal.is_file()
    again = _run(
        first / "scenario.yaml", tmp_path / "again", "--set", f"robot.nominal={{urdf: {nominal}}}"
    )
    assert again.shape == tau.shape == (1000, load_robot(name).nv)
    np.testing.assert_allclose(again, tau, rtol=0.0, atol=1e-6)
    # the check can fail: the exact model as the nominal (no perturbation) runs differently
    exact = _run(first / "scenario.yaml", tmp_path / "exact", "--set", "robot.nominal={}")
    assert np.max(np.abs(exact - tau)) > 1e-4, name


# --------------------------------------------------------------------------- 4. refusals


def _refused(capsys: pytest.CaptureFixture[str], tmp_path: Path, *args: str) -> tuple[int, str]:
    capsys.readouterr()
    code = main(
        [
            "run",
            "generic_arm",
            "--out",
            str(tmp_path / "out"),
            "--no-figures",
            "--no-replay",
            "--set",
            "sim.duration=0.05",
            *args,
        ]
    )
    captured = capsys.readouterr()
    return code, captured.err


def _one_error_line(code: int, err: str) -> str:
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (("--robot", "no_such_arm"), ["'no_such_arm' not found", "panda", "ur5"]),
        (
            ("--robot", "panda", "--set", "robot.locked_joints={no_such_joint: 0.0}"),
            ["robot.locked_joints", "no_such_joint", "panda_joint1"],
        ),
        (
            ("--robot", "panda", "--set", "robot.interaction_frame=no_such_frame"),
            ["robot.interaction_frame", "no_such_frame", "panda_hand_tcp"],
        ),
        (("--robot", "a1"), ["a1", "floating-base", "fixed_base"]),
    ],
    ids=["unknown-robot", "unknown-locked-joint", "unknown-frame", "floating-base"],
)
def test_refused(
    args: tuple[str, ...], expected: list[str], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    line = _one_error_line(*_refused(capsys, tmp_path, *args))
    for text in expected:
        assert text in line, (text, line)


def test_floating_base_with_fixed_base_is_not_refused_for_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, err = _refused(capsys, tmp_path, "--robot", "a1", "--set", "robot.fixed_base=true")
    if code != 0:
        assert "floating-base" not in err and "fixed_base" not in err, err
    else:
        assert load_robot("a1", fixed_base=True).fixed_base_welded
