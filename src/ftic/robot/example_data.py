"""The files of ``example-robot-data``: where they are, which are URDF models, their names.

The bottom of robot loading (no Pinocchio, no model is built here): :func:`model_files` searches
the whole ``share/example-robot-data`` tree of the installed wheel for ``*.urdf`` files and
keeps the URDF *models*; each answers to the names of example-robot-data's Python loaders
(:data:`LOADERS`) and to its file stem. :mod:`ftic.robot` resolves names here and
:mod:`ftic.robot.catalogue` builds its entries on top; see the latter for the rules.
"""

from __future__ import annotations

import importlib.metadata
from collections import Counter
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from ftic.errors import RobotError
from ftic.robot.urdf_text import parse_xml, read_xml

MAX_URDF_BYTES = 50 * 2**20
"""The largest URDF file :func:`ftic.robot.load_robot` parses [bytes]."""


def example_robot_data_dir() -> Path:
    """The ``share/example-robot-data`` folder of the installed ``example-robot-data`` wheel."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:  # pragma: no cover - a dependency
        raise RobotError(
            "example-robot-data is not installed (pip install example-robot-data)"
        ) from exc
    for f in dist.files or []:
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and "robots" in parts:
            i = parts.index("example-robot-data")
            return Path(str(dist.locate_file(Path(*parts[: i + 1]))))
    raise RobotError(
        "example-robot-data is installed but ships no robots folder"
    )  # pragma: no cover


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
        root = parse_xml(path.read_bytes(), str(path))
    except (OSError, ValueError) as exc:
        return f"is not XML ({exc})"
    if root.tag != "robot":
        return f"has a <{root.tag}> root, not <robot>"
    if any(el.tag.startswith("xacro:") for el in root.iter()):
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


def _several_root_chains(path: Path) -> bool:
    """Whether two or more moving joints hang from the root with no moving joint above them
    (legs, a humanoid's limbs), with no link called ``world``: read from the XML alone, as
    :func:`ftic.robot.load_robot` decides from the model."""
    try:
        root = read_xml(path)
    except (OSError, ValueError):
        return False
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (parent link, joint type)
    for joint in root.iter("joint"):
        p, c = joint.find("parent"), joint.find("child")
        if p is not None and c is not None and p.get("link") and c.get("link"):
            parent_of[str(c.get("link"))] = (str(p.get("link")), joint.get("type", "fixed"))
    links = {link.get("name") for link in root.iter("link")}
    if "world" in links:
        return False
    chains = 0
    for child, (parent, kind) in parent_of.items():
        if kind == "fixed":
            continue
        seen, link, moving_above = {child}, parent, False
        while link in parent_of and link not in seen:
            seen.add(link)
            link, above = parent_of[link]
            moving_above = moving_above or above != "fixed"
        chains += not moving_above
    return chains >= 2


def listed_names() -> list[str]:
    """The names an unknown robot's error lists: every model's, but those of floating-base
    robots (flagged by example-robot-data's loaders and carrying several chains from their
    root), as :mod:`ftic.robot.catalogue` tells arms, without building a model."""
    files = model_files()
    floating = {
        path
        for path in set(files.names.values())
        if (loader := loader_for(path)) is not None
        and loader.free_flyer
        and _several_root_chains(path)
    }
    return sorted(name for name, path in files.names.items() if path not in floating)
