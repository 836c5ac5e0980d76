"""The robots ftic can run: every URDF model that ``example-robot-data`` ships, by name.

**Files.** :func:`model_files` searches the whole ``share/example-robot-data`` tree of the
installed wheel for ``*.urdf`` files and keeps the URDF *models*: a ``<robot>`` root with a name,
links and at least one moving joint, no ``xacro`` markup (``ur3.urdf`` is an empty xacro stub,
``iris_simple.urdf`` and ``quadrotor_base.urdf`` have no joints).

**Names.** Each model answers to the names of example-robot-data's Python loaders
(:data:`LOADERS`: ``ur5``, ``kinova``, ``talos_arm``, ``so101``…) and to its file stem
(``ur5_robot``, ``talos_left_arm``); a stem that two files share (``anymal``) goes to the file
the loader of that name loads, and a file left without a name gets ``<package>/<stem>``. One
deliberate difference: example-robot-data maps ``ur3`` to its UR5 loader; here ``ur3`` is
``ur3_robot.urdf``. :func:`ftic.robot.resolve_urdf` looks names up here, so every name works
as ``robot.urdf`` in a scenario.

**Entries.** :func:`catalogue` loads every model once per process (cached) with its
:func:`~ftic.robot.default_locks`, and describes it (:class:`Entry`): controlled DOF, joint
types, the joints it locks and why, the default interaction frame, the home configuration, the
source file, and whether it is floating-base. An *arm* (:meth:`Entry.is_arm`) is a fixed-base
model that loads and whose mass matrix is invertible at home. Floating-base robots (legged robots,
humanoids, drones with several rotors…) are **not arms**: ``ftic robots`` lists them only with
``--all``, marked, and they run only with ``fixed_base`` (base welded to the world), which is
rarely what one wants of a legged robot. Models ftic refuses are listed with ``--all`` with the
reason.

**Home.** :func:`home_configuration` gives a robot's home angles: the SRDF reference state
(``<group_state>``) where example-robot-data ships one, else the middle of each finite joint
range (0 clipped into a half-bounded one, 0 for an unbounded one); then, if the interaction frame
is at a singularity there, a deterministic nudge off it.
"""

from __future__ import annotations

import json
import threading
import warnings
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .errors import RobotError
from .robot import (
    MAX_URDF_BYTES,
    Robot,
    _build_model,
    _floating_base,
    check_mass_matrix,
    default_locks,
    example_robot_data_dir,
    load_robot,
    urdf_info,
)


@dataclass(frozen=True)
class Loader:
    """One of example-robot-data's Python loaders (``robots_loader.py``), as data.

    Attributes:
        name: the loader's name (``example_robot_data.load(name)``).
        path: the URDF, relative to ``share/example-robot-data/robots``.
        srdf: the SRDF file in the package's ``srdf/`` folder, if the loader reads one.
        posture: the SRDF reference state (``<group_state>``) the loader starts from, if any.
        free_flyer: whether the loader adds a free-flyer root joint (a floating base).
    """

    name: str
    path: str
    srdf: str | None = None
    posture: str | None = None
    free_flyer: bool = False


_L = Loader

#: example-robot-data's loaders for the URDFs its 6.0.0 wheel ships (``robots_loader.py``,
#: ``panda.py``, ``talos.py``, ``human.py``), with one fix: ``ur3`` is the UR3, not the UR5.
LOADERS: tuple[Loader, ...] = (
    _L("a1", "a1_description/urdf/a1.urdf", "a1.srdf", "standing", True),
    _L("alex_nub_hands", "alex_description/urdf/alex_nub_hands.urdf", None, "default"),
    _L(
        "alex_psyonic_hands",
        "alex_description/urdf/alex_psyonic_hands.urdf",
        "alex_psyonic_hands.srdf",
        "default",
    ),
    _L(
        "alex_sake_hands",
        "alex_description/urdf/alex_sake_hands.urdf",
        "alex_sake_hands.srdf",
        "default",
    ),
    _L(
        "alexander",
        "alexander_description/urdf/alexander_v1.lowerBodyOnly.urdf",
        "alexander.srdf",
        "default",
        True,
    ),
    _L("allegro_left_hand", "allegro_hand_description/urdf/allegro_left_hand.urdf"),
    _L("allegro_right_hand", "allegro_hand_description/urdf/allegro_right_hand.urdf"),
    _L("anymal", "anymal_b_simple_description/robots/anymal.urdf", "anymal.srdf", "standing", True),
    _L("anymal_c", "anymal_c_simple_description/urdf/anymal.urdf", "anymal.srdf", "standing", True),
    _L(
        "anymal_kinova",
        "anymal_b_simple_description/robots/anymal-kinova.urdf",
        "anymal-kinova.srdf",
        "standing_with_arm_up",
        True,
    ),
    _L("asr_twodof", "asr_twodof_description/urdf/TwoDofs.urdf"),
    _L("b1", "b1_description/urdf/b1.urdf", "b1.srdf", "standing", True),
    _L("b1_z1", "b1_description/urdf/b1-z1.urdf", "b1-z1.srdf", "standing_with_arm_home", True),
    _L("baxter", "baxter_description/urdf/baxter.urdf", "baxter_manipulation.srdf", "neutral"),
    _L("bolt", "bolt_description/robots/bolt.urdf", "bolt.srdf", "standing", True),
    _L(
        "borinot",
        "borinot_description/urdf/borinot_flying_arm_2.urdf",
        "borinot_flying_arm_2.srdf",
        "home",
        True,
    ),
    _L(
        "centauro",
        "centauro_description/urdf/centauro.urdf",
        "centauro.srdf",
        "homing_balanced",
        True,
    ),
    _L("double_pendulum", "double_pendulum_description/urdf/double_pendulum.urdf"),
    _L(
        "double_pendulum_continuous",
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    ),
    _L("double_pendulum_simple", "double_pendulum_description/urdf/double_pendulum_simple.urdf"),
    _L("finger_edu", "finger_edu_description/robots/finger_edu.urdf", "finger_edu.srdf", "hanging"),
    _L("g1", "g1_description/urdf/g1_29dof_rev_1_0.urdf", None, "standing", True),
    _L(
        "g1_with_hands",
        "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf",
        None,
        "standing",
        True,
    ),
    _L("go1", "go1_description/urdf/go1.urdf", "go1.srdf", "standing", True),
    _L("go2", "go2_description/urdf/go2.urdf", "go2.srdf", "standing", True),
    _L("hector", "hector_description/robots/quadrotor_base.urdf", None, None, True),
    _L(
        "hextilt",
        "hextilt_description/urdf/hextilt_flying_arm_5.urdf",
        "hextilt_flying_arm_5.srdf",
        "home",
        True,
    ),
    _L("human", "human_description/robots/human.urdf", None, "anatomical", True),
    _L("hyq", "hyq_description/robots/hyq_no_sensors.urdf", "hyq.srdf", "standing", True),
    _L("icub", "icub_description/robots/icub.urdf", "icub.srdf", "half_sitting", True),
    _L(
        "icub_reduced",
        "icub_description/robots/icub_reduced.urdf",
        "icub.srdf",
        "half_sitting",
        True,
    ),
    _L("iris", "iris_description/robots/iris_simple.urdf", None, None, True),
    _L("kinova", "kinova_description/robots/kinova.urdf", "kinova.srdf", "arm_up"),
    _L("laikago", "laikago_description/urdf/laikago.urdf", None, None, True),
    _L("panda", "panda_description/urdf/panda.urdf", "panda.srdf", "default"),
    _L("panda_collision", "panda_description/urdf/panda_collision.urdf", "panda.srdf", "default"),
    _L("pr2", "pr2_description/urdf/pr2.urdf", "pr2.srdf", "tuck_left_arm", True),
    _L("quadruped", "quadruped_description/urdf/quadruped.urdf", None, None, True),
    _L("romeo", "romeo_description/urdf/romeo.urdf", None, None, True),
    _L(
        "simple_humanoid",
        "simple_humanoid_description/urdf/simple_humanoid.urdf",
        "simple_humanoid.srdf",
        "half_sitting",
        True,
    ),
    _L(
        "simple_humanoid_classical",
        "simple_humanoid_description/urdf/simple_humanoid_classical.urdf",
        "simple_humanoid_classical.srdf",
        "half_sitting",
        True,
    ),
    _L("so100", "so_arm_description/urdf/so100.urdf", None, None, True),
    _L("so101", "so_arm_description/urdf/so101.urdf", None, None, True),
    _L("solo8", "solo_description/robots/solo.urdf", "solo.srdf", "standing", True),
    _L("solo12", "solo_description/robots/solo12.urdf", "solo.srdf", "standing", True),
    _L("talos", "talos_data/robots/talos_reduced.urdf", "talos.srdf", "half_sitting", True),
    _L("talos_box", "talos_data/robots/talos_reduced_box.urdf", "talos.srdf", "half_sitting", True),
    _L("talos_full", "talos_data/robots/talos_full_v2.urdf", "talos.srdf", "half_sitting", True),
    _L(
        "talos_full_box",
        "talos_data/robots/talos_full_v2_box.urdf",
        "talos.srdf",
        "half_sitting",
        True,
    ),
    _L("talos_arm", "talos_data/robots/talos_left_arm.urdf", "talos.srdf", "half_sitting"),
    _L("tiago", "tiago_description/robots/tiago.urdf"),
    _L("tiago_dual", "tiago_description/robots/tiago_dual.urdf"),
    _L("tiago_no_hand", "tiago_description/robots/tiago_no_hand.urdf"),
    _L("tiago_pro", "tiago_pro_description/robots/tiago_pro.urdf"),
    _L("ur3", "ur_description/urdf/ur3_robot.urdf"),
    _L("ur3_gripper", "ur_description/urdf/ur3_gripper.urdf", "ur3_gripper.srdf"),
    _L("ur3_limited", "ur_description/urdf/ur3_joint_limited_robot.urdf"),
    _L("ur5", "ur_description/urdf/ur5_robot.urdf", "ur5.srdf"),
    _L("ur5_gripper", "ur_description/urdf/ur5_gripper.urdf", "ur5_gripper.srdf"),
    _L("ur5_limited", "ur_description/urdf/ur5_joint_limited_robot.urdf", "ur5.srdf"),
    _L("ur10", "ur_description/urdf/ur10_robot.urdf"),
    _L("ur10_limited", "ur_description/urdf/ur10_joint_limited_robot.urdf"),
    _L("xarm7", "xarm_description/urdf/xarm7.urdf", "xarm7.srdf", "home"),
    _L("z1", "z1_description/urdf/z1.urdf", "z1.srdf", "arm_up"),
)
del _L

_MOVING = ("revolute", "continuous", "prismatic", "floating", "planar")


def _not_a_model(path: Path) -> str | None:
    """Why ``path`` is not a URDF model, or ``None`` if it is one."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        return f"cannot be read ({exc.strerror or type(exc).__name__})"
    if size > MAX_URDF_BYTES:
        return f"is larger than {MAX_URDF_BYTES // 2**20} MB"
    try:
        text = path.read_bytes()
        root = ET.fromstring(text)
    except (ET.ParseError, OSError, ValueError) as exc:
        return f"is not XML ({exc})"
    if root.tag != "robot":
        return f"has a <{root.tag}> root, not <robot>"
    if any(el.tag.startswith("{") and "xacro" in el.tag for el in root.iter()):
        return "is a xacro file (unexpanded xacro elements)"
    if not root.get("name"):
        return "has a <robot> without a name"
    if root.find("link") is None:
        return "has no links"
    if not any(j.get("type") in _MOVING for j in root.findall("joint")):
        return "has no moving joints"
    return None


@dataclass(frozen=True)
class ModelFiles:
    """The URDF models of the installed example-robot-data, and their names.

    Attributes:
        robots: the ``share/example-robot-data/robots`` folder.
        files: the model files, sorted.
        names: every name → its file.
        names_of: each file → its names, the main one first (a loader's name if it has one).
        skipped: the ``*.urdf`` files that are not models → why.
    """

    robots: Path
    files: tuple[Path, ...]
    names: dict[str, Path]
    names_of: dict[Path, tuple[str, ...]]
    skipped: dict[Path, str] = field(default_factory=dict)

    def relative(self, path: Path) -> str:
        """``path`` relative to the robots folder (for display)."""
        try:
            return str(path.relative_to(self.robots))
        except ValueError:
            return str(path)


@cache
def model_files() -> ModelFiles:
    """Scan ``share/example-robot-data`` for URDF models and name them (cached)."""
    share = example_robot_data_dir()
    robots = share / "robots"
    files: list[Path] = []
    skipped: dict[Path, str] = {}
    for path in sorted(share.rglob("*.urdf")):
        why = _not_a_model(path)
        if why is None:
            files.append(path)
        else:
            skipped[path] = why
    known = set(files)
    names: dict[str, Path] = {}
    for loader in LOADERS:
        path = robots / loader.path
        if path in known:
            names.setdefault(loader.name, path)
    stems = Counter(p.stem for p in files)
    for path in files:
        if stems[path.stem] == 1:
            names.setdefault(path.stem, path)
    named = set(names.values())
    for path in files:
        if path not in named:
            names.setdefault(f"{path.relative_to(robots).parts[0]}/{path.stem}", path)
    names_of: dict[Path, list[str]] = {p: [] for p in files}
    for name, path in names.items():
        names_of[path].append(name)
    return ModelFiles(
        robots, tuple(files), names, {p: tuple(n) for p, n in names_of.items()}, skipped
    )


@cache
def model_path(name: str) -> Path | None:
    """The model file a name stands for, if any (a loader's name is checked without scanning the
    whole tree)."""
    loader = next((entry for entry in LOADERS if entry.name == name), None)
    if loader is not None:
        path = example_robot_data_dir() / "robots" / loader.path
        if path.is_file() and _not_a_model(path) is None:
            return path
    return model_files().names.get(name)


@cache
def _loaders_by_file() -> dict[Path, Loader]:
    robots = example_robot_data_dir() / "robots"
    found: dict[Path, Loader] = {}
    for loader in LOADERS:
        path = robots / loader.path
        try:
            found.setdefault(path.resolve(), loader)
        except (OSError, RuntimeError):  # pragma: no cover - a broken installation
            continue
    return found


def loader_for(urdf: Path) -> Loader | None:
    """The example-robot-data loader of this URDF file, if it is one of theirs."""
    try:
        return _loaders_by_file().get(Path(urdf).resolve())
    except (OSError, RuntimeError, ValueError):
        return None


# --------------------------------------------------------------------------- home configuration

_SINGULAR_RATIO = (
    0.05  # σ_r / σ_1 of the frame's linear Jacobian below this: too near a singularity
)
_NUDGES = 40
#: The home's gravity torque must stay within this share of each joint's effort limit; the
#: search aims a little below it, for at most so many steps.
_GRAVITY_SHARE = 0.5
_GRAVITY_AIM = 0.45
_GRAVITY_STEPS = 300


def _srdf_state(robot: Robot) -> tuple[dict[str, float], str] | None:
    """The SRDF reference state for ``robot``: ``{joint: value}`` and a description."""
    urdf = Path(robot.urdf)
    loader = loader_for(urdf)
    srdf_name = loader.srdf if loader is not None and loader.srdf else f"{urdf.stem}.srdf"
    srdf = urdf.parent.parent / "srdf" / srdf_name
    try:
        if not srdf.is_file() or srdf.stat().st_size > MAX_URDF_BYTES:
            return None
        root = ET.parse(srdf).getroot()
    except (ET.ParseError, OSError, ValueError):
        return None
    names = set(robot.joint_names)

    def values(state: ET.Element) -> dict[str, float]:
        out: dict[str, float] = {}
        for joint in state.findall("joint"):
            name, text = joint.get("name") or "", (joint.get("value") or "").split()
            if name not in names:
                name = name.rsplit("/", 1)[-1]  # baxter's SRDF says baxter/left_s0
            if name in names and len(text) == 1:
                try:
                    value = float(text[0])
                except ValueError:
                    continue
                if np.isfinite(value):
                    out[name] = value
        return out

    states = root.findall("group_state")
    wanted = loader.posture if loader is not None else None
    chosen = [s for s in states if wanted is not None and s.get("name") == wanted]
    chosen += [s for s in states if s not in chosen]
    for state in chosen:
        found = values(state)
        if found:
            return found, f"SRDF {srdf.name} state {state.get('name')!r}"
    return None


def _into_range(value: float, lo: float, hi: float, revolute: bool) -> float:
    """``value`` inside ``[lo, hi]``: a revolute angle by whole turns if that brings it in, else
    clipped."""
    if lo <= value <= hi:
        return value
    if revolute and np.isfinite(lo):
        turned = value + 2 * np.pi * np.ceil((lo - value) / (2 * np.pi))
        if lo <= turned <= hi:
            return float(turned)
    return float(np.clip(value, lo, hi))


def _linear_jacobian_sv(robot: Robot, data: pin.Data, angles: np.ndarray) -> np.ndarray:
    q = robot.to_configuration(angles)
    J = pin.computeFrameJacobian(
        robot.model, data, q, robot.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )[:3]
    return np.linalg.svd(J, compute_uv=False)


def _sample_ranges(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Finite ranges to sample configurations in: the limits, or ±π (±0.5 m) where none."""
    lo, hi = robot.position_limits
    prismatic = np.array([t == "prismatic" for t in robot.joint_types])
    span = np.where(prismatic, 0.5, np.pi)
    return np.where(np.isfinite(lo), lo, -span), np.where(np.isfinite(hi), hi, span)


def _off_singularity(robot: Robot, home: np.ndarray) -> tuple[np.ndarray, bool]:
    """``home``, or a nearby configuration where the interaction frame's linear Jacobian has its
    full rank comfortably (``σ_r / σ_1 ≥ 0.05``, ``r`` its rank at generic configurations); the
    search is seeded, so the result is the same on every run. Whether it moved."""
    data = robot.model.createData()
    lo, hi = _sample_ranges(robot)
    rng = np.random.default_rng(0)
    rank = 0
    for _ in range(8):
        s = _linear_jacobian_sv(robot, data, rng.uniform(lo, hi))
        if s.size and s[0] > 0:
            rank = max(rank, int(np.sum(s > 1e-9 * s[0])))
    if rank == 0:
        return home, False

    def ratio(angles: np.ndarray) -> float:
        s = _linear_jacobian_sv(robot, data, angles)
        return float(s[rank - 1] / s[0]) if s[0] > 0 else 0.0

    best, best_ratio = home, ratio(home)
    if best_ratio >= _SINGULAR_RATIO:
        return home, False
    joint = robot.model.frames[robot.frame_id].parentJoint
    support = [robot.model.joints[j].idx_v for j in robot.model.supports[joint] if j != 0]
    prismatic = np.array([t == "prismatic" for t in robot.joint_types])
    scale = np.minimum(np.where(prismatic, 0.1, 0.5), (hi - lo) / 4)
    margin = 0.02 * (hi - lo)
    low, high = lo + margin, hi - margin
    for k in range(1, _NUDGES + 1):
        delta = np.zeros(robot.nv)
        delta[support] = rng.uniform(-1.0, 1.0, len(support)) * scale[support] * min(1.0, k / 10)
        candidate = np.clip(home + delta, low, high)
        r = ratio(candidate)
        if r >= _SINGULAR_RATIO:
            return candidate, True
        if r > best_ratio:
            best, best_ratio = candidate, r
    return best, True


def _home_margin(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The box ``experiment.robot_scale`` clips the home into: a quarter of each range, at most
    1 rad (0.1 m for a prismatic joint), inside the limits (``±inf`` where there are none)."""
    lo, hi = robot.position_limits
    cap = np.where([kind == "prismatic" for kind in robot.joint_types], 0.1, 1.0)
    with np.errstate(invalid="ignore"):
        span = np.minimum(np.where(np.isfinite(hi - lo), (hi - lo) / 4, np.inf), cap)
    return lo + span, hi - span


def _gravity_share(robot: Robot, data: pin.Data, angles: np.ndarray) -> tuple[np.ndarray, float]:
    """The gravity torque ``g(q)`` (true model) and ``max_j |g_j| / effort_j`` over the joints
    with a finite effort limit."""
    g = pin.computeGeneralizedGravity(robot.model, data, robot.to_configuration(angles))
    return g, float(np.max(np.abs(g) / robot.effort_limit, initial=0.0))


def _gravity_feasible(robot: Robot, home: np.ndarray) -> tuple[np.ndarray, bool, float]:
    """``home``, or one the arm can hold: where gravity needs more than half the effort limit of
    a joint (``|g_j(q)| > 0.5·effort_j``), projected gradient steps on the excess
    ``½ Σ_j max(0, |g_j|/effort_j − 0.45)²`` (the largest step 0.05 rad or 0.005 m), kept inside
    the box ``experiment.robot_scale`` clips the home into, until every joint is within half its
    limit or 300 steps. Deterministic. Whether it moved, and the share reached."""
    data = robot.model.createData()
    _, share = _gravity_share(robot, data, home)
    low, high = _home_margin(robot)
    angles = np.clip(home, low, high)
    g, share_inside = _gravity_share(robot, data, angles)
    if max(share, share_inside) <= _GRAVITY_SHARE:
        return home, False, share
    prismatic = np.array([t == "prismatic" for t in robot.joint_types])
    step = np.where(prismatic, 0.005, 0.05)
    best, best_share = angles, share_inside
    for _ in range(_GRAVITY_STEPS):
        if best_share <= _GRAVITY_SHARE:
            break
        q = robot.to_configuration(angles)
        dg = pin.computeGeneralizedGravityDerivatives(robot.model, data, q)
        share_j = np.abs(g) / robot.effort_limit
        excess = np.maximum(0.0, share_j - _GRAVITY_AIM) * np.sign(g) / robot.effort_limit
        direction = dg.T @ excess
        moving = np.abs(direction) > 1e-12
        if not moving.any():
            break
        eta = np.min(step[moving] / np.abs(direction[moving]))
        angles = np.clip(angles - eta * direction, low, high)
        g, share_now = _gravity_share(robot, data, angles)
        if share_now < best_share:
            best, best_share = angles, share_now
    return best, True, best_share


def home(robot: Robot) -> tuple[np.ndarray, str]:
    """:func:`home_configuration` and how it was chosen (for ``ftic robots``)."""
    lo, hi = robot.position_limits
    finite = np.isfinite(lo) & np.isfinite(hi)
    with np.errstate(invalid="ignore"):
        angles = np.where(finite, 0.5 * (lo + hi), np.clip(0.0, lo, hi))
    how = "middle of the joint limits"
    state = _srdf_state(robot)
    if state is not None:
        values, how = state
        for i, name in enumerate(robot.joint_names):
            if name in values:
                revolute = robot.joint_types[i] != "prismatic"
                angles[i] = _into_range(values[name], lo[i], hi[i], revolute)
    angles, moved = _off_singularity(robot, angles)
    if moved:
        how += ", moved off a singularity"
    angles, moved, share = _gravity_feasible(robot, angles)
    if moved and share <= _GRAVITY_SHARE:
        how += ", moved until gravity is within half the effort limits"
    elif moved:
        how += f", moved to lower gravity, still {share:.0%} of an effort limit"
    return angles, how


def home_configuration(robot: Robot) -> np.ndarray:
    """The robot's home configuration, as angles ``(nv,)`` [rad, or m for prismatic joints].

    1. The SRDF reference state where example-robot-data ships one: the ``<group_state>`` its
       loader starts from (``panda``: ``default``, ``kinova`` and ``z1``: ``arm_up``…), else the
       first state of ``srdf/<urdf stem>.srdf`` beside the URDF's folder that names the robot's
       joints. A revolute value outside the limits is brought in by whole turns, else clipped.
    2. Joints it does not name: the middle of a finite range, 0 clipped into a half-bounded one,
       0 for a continuous or unlimited joint.
    3. Away from singularity: if the interaction frame's linear Jacobian is nearly rank-deficient
       there (``σ_r / σ_1 < 0.05``), a seeded search perturbs the joints that move the frame,
       within their limits, until it is not (the same result on every run).
    4. Within the effort limits: if holding it against gravity takes more than half the effort
       limit of a joint (true model; joints without a limit aside), it is moved, inside the
       margin ``experiment.robot_scale`` keeps from the limits, by projected gradient steps on
       the excess torque until it does not (or 300 steps: the best found, and ``home`` says
       so). Deterministic; a home that already is within half the limits does not move.
    """
    return home(robot)[0]


# --------------------------------------------------------------------------- catalogue


@dataclass(frozen=True)
class Entry:
    """One URDF model of example-robot-data, as ftic runs it.

    Attributes:
        name: its main name; ``aliases``: the others.
        source: the URDF file.
        floating_base: a floating-base robot (runs only with ``fixed_base``).
        dof: controlled degrees of freedom (after the default locks), ``0`` if it does not load.
        joint_types: per controlled joint, ``revolute``, ``prismatic`` or ``continuous``.
        joints: the controlled joints.
        locked: joints locked by default → position; ``lock_reasons``: → why.
        frame: the default interaction frame.
        home: the home configuration (angles); ``home_source``: how it was chosen.
        error: why ftic cannot run it, if it cannot.
    """

    name: str
    aliases: tuple[str, ...]
    source: Path
    floating_base: bool = False
    dof: int = 0
    joint_types: tuple[str, ...] = ()
    joints: tuple[str, ...] = ()
    locked: dict[str, float] = field(default_factory=dict)
    lock_reasons: dict[str, str] = field(default_factory=dict)
    frame: str | None = None
    home: tuple[float, ...] = ()
    home_source: str = ""
    error: str | None = None

    @property
    def is_arm(self) -> bool:
        """A fixed-base model that ftic runs."""
        return self.error is None and not self.floating_base

    @property
    def names(self) -> tuple[str, ...]:
        return (self.name, *self.aliases)

    def joint_summary(self) -> str:
        """``7 revolute, 1 prismatic``."""
        counts = Counter(self.joint_types)
        return ", ".join(
            f"{counts[k]} {k}" for k in ("revolute", "prismatic", "continuous") if counts[k]
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "aliases": list(self.aliases),
            "source": model_files().relative(self.source),
            "path": str(self.source),
            "arm": self.is_arm,
            "floating_base": self.floating_base,
            "dof": self.dof,
            "joint_types": list(self.joint_types),
            "joints": list(self.joints),
            "locked": {
                j: {"position": p, "reason": self.lock_reasons.get(j, "")}
                for j, p in self.locked.items()
            },
            "frame": self.frame,
            "home": list(self.home),
            "home_source": self.home_source,
            "error": self.error,
        }


def _floating(path: Path) -> bool:
    """Whether a model ftic refuses is floating-base too (for the listing)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return _floating_base(_build_model(path), urdf_info(path), path) is not None
    except RobotError:
        return False


def _entry(path: Path, names: tuple[str, ...]) -> Entry:
    base = Entry(names[0], names[1:], path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # default_locks covers mimic joints: nothing to say
            locks = default_locks(path)
            robot = load_robot(path, locked=locks, fixed_base=True)
            angles, how = home(robot)
            check_mass_matrix(
                robot.model, robot.to_configuration(angles), "the model at its home configuration"
            )
    except RobotError as exc:
        return Entry(base.name, base.aliases, path, floating_base=_floating(path), error=str(exc))
    except Exception as exc:  # pragma: no cover - a model Pinocchio chokes on: listed, not fatal
        first = (str(exc).strip().splitlines() or [""])[0]
        return Entry(base.name, base.aliases, path, error=f"{type(exc).__name__}: {first}")
    return Entry(
        base.name,
        base.aliases,
        path,
        floating_base=robot.fixed_base_welded,
        dof=robot.nv,
        joint_types=robot.joint_types,
        joints=tuple(robot.joint_names),
        locked=dict(robot.locked),
        lock_reasons=dict(robot.lock_reasons),
        frame=robot.frame,
        home=tuple(float(a) for a in angles),
        home_source=how,
    )


_building = threading.local()


@cache
def catalogue() -> tuple[Entry, ...]:
    """Every URDF model of example-robot-data, loaded and described (cached per process)."""
    files = model_files()
    _building.active = True
    try:
        entries = [_entry(path, files.names_of[path]) for path in files.files]
    finally:
        _building.active = False
    return tuple(sorted(entries, key=lambda e: e.name))


def arms() -> list[Entry]:
    """The entries ftic runs as arms (fixed base, loads), by name."""
    if getattr(_building, "active", False):  # an error message while the catalogue is built
        return []
    return [e for e in catalogue() if e.is_arm]


def arm_names() -> list[str]:
    """Every name of every arm, sorted (what an unknown robot's error lists)."""
    return sorted(n for e in arms() for n in e.names)


def entry(name: str) -> Entry:
    """The catalogue entry of a robot name (any of its names).

    Raises:
        RobotError: no model by that name (the message lists the arms).
    """
    path = model_path(name)
    if path is None:
        raise RobotError(
            f"robot {name!r} not found: expected one of example-robot-data's robots: "
            + ", ".join(arm_names())
        )
    return next(e for e in catalogue() if e.source == path)


def catalogue_json(entries: list[Entry]) -> str:
    """The entries as a JSON array (``ftic robots --json``)."""
    return json.dumps([e.to_dict() for e in entries], indent=2, allow_nan=False)
