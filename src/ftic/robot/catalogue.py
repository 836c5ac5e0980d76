"""The robots ftic can run: every URDF model that ``example-robot-data`` ships, by name.

**Files** (:mod:`ftic.robot.example_data`, below robot loading). :func:`model_files` searches the
whole ``share/example-robot-data`` tree of the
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

from ftic.errors import RobotError
from ftic.robot.example_data import LOADERS as LOADERS
from ftic.robot.example_data import MAX_URDF_BYTES, loader_for, model_files, model_path
from ftic.robot.inertia import check_mass_matrix
from ftic.robot.loading import _floating_base, default_locks, load_robot
from ftic.robot.model import Robot
from ftic.robot.source import _build_model
from ftic.robot.statics import Statics
from ftic.robot.urdf_text import read_xml, urdf_info

# --------------------------------------------------------------------------- home configuration

_SINGULAR_RATIO = (
    0.05  # σ_r / σ_1 of the frame's linear Jacobian below this: too near a singularity
)
#: :func:`off_singularity` for a wrench's ``6×n`` Jacobian, whose rows mix metres and radians:
#: UR5's ``σ_6/σ_1`` has a median of 0.04 over its range (0.004 at the 10th percentile), so the
#: linear Jacobian's 0.05 would call half of its configurations singular.
_SINGULAR_RATIO_WRENCH = 0.01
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
        root = read_xml(srdf, "the SRDF")
    except (OSError, ValueError):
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


def _linear_jacobian_sv(
    robot: Robot, data: Statics, angles: np.ndarray, rows: int = 3
) -> np.ndarray:
    J = data.jacobian(robot.to_configuration(angles), rows)
    return np.linalg.svd(J, compute_uv=False)


def _sample_ranges(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Finite ranges to sample configurations in: the limits, or ±π (±0.5 m) where none."""
    lo, hi = robot.position_limits
    prismatic = np.array([t == "prismatic" for t in robot.joint_types])
    span = np.where(prismatic, 0.5, np.pi)
    return np.where(np.isfinite(lo), lo, -span), np.where(np.isfinite(hi), hi, span)


def off_singularity(robot: Robot, home: np.ndarray, rows: int = 3) -> tuple[np.ndarray, bool]:
    """``home``, or a nearby configuration where the interaction frame's Jacobian (``rows`` 3:
    linear, as a force uses it; 6: linear and angular, as a wrench does) has its full rank
    comfortably (``σ_r / σ_1 ≥ 0.05``, 0.01 for 6 rows; ``r`` its rank at generic
    configurations); the search is seeded, so the result is the same on every run. Whether it
    moved."""
    floor = _SINGULAR_RATIO if rows == 3 else _SINGULAR_RATIO_WRENCH
    data = Statics(robot)
    lo, hi = _sample_ranges(robot)
    rng = np.random.default_rng(0)
    rank = 0
    for _ in range(8):
        s = _linear_jacobian_sv(robot, data, rng.uniform(lo, hi), rows)
        if s.size and s[0] > 0:
            rank = max(rank, int(np.sum(s > 1e-9 * s[0])))
    if rank == 0:
        return home, False

    def ratio(angles: np.ndarray) -> float:
        s = _linear_jacobian_sv(robot, data, angles, rows)
        return float(s[rank - 1] / s[0]) if s[0] > 0 else 0.0

    best, best_ratio = home, ratio(home)
    if best_ratio >= floor:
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
        if r >= floor:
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


def _gravity_share(robot: Robot, data: Statics, angles: np.ndarray) -> tuple[np.ndarray, float]:
    """The gravity torque ``g(q)`` (true model) and ``max_j |g_j| / effort_j`` over the joints
    with a finite effort limit."""
    g = data.gravity(robot.to_configuration(angles))
    return g, float(np.max(np.abs(g) / robot.effort_limit, initial=0.0))


def _gravity_feasible(robot: Robot, home: np.ndarray) -> tuple[np.ndarray, bool, float]:
    """``home``, or one the arm can hold: where gravity needs more than half the effort limit of
    a joint (``|g_j(q)| > 0.5·effort_j``), projected gradient steps on the excess
    ``½ Σ_j max(0, |g_j|/effort_j − 0.45)²`` (the largest step 0.05 rad or 0.005 m), kept inside
    the box ``experiment.robot_scale`` clips the home into, until every joint is within half its
    limit or 300 steps. Deterministic. Whether it moved, and the share reached."""
    data = Statics(robot)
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
        dg = data.gravity_derivative(q)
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
    angles, moved = off_singularity(robot, angles)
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
