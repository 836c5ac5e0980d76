"""Loading an arm into Pinocchio: the true model, the nominal model, frames and joints.

A :class:`Robot` holds two models of one arm:

* ``model``: the **true** plant, used only by the simulator. Its viscous friction ``F q̇``
  (eq. (1)) comes from the URDF's ``<dynamics damping=…>`` and is kept in :attr:`Robot.friction`,
  since Pinocchio's ABA ignores it.
* ``nominal``: what the controller believes (``M0, C0, G0`` of eq. (2)). Either a second URDF
  (the paper's Section 4 model; :func:`write_nominal_urdf` writes one) or the true model with a
  :class:`Perturbation`.

Sources are a URDF path or the name of a robot shipped by ``example-robot-data`` (``panda``,
``ur5``, ``ur5_robot``, ``kinova``…; see :mod:`ftic.robot.catalogue` and ``ftic robots``).

**Joints.** Revolute, prismatic and continuous joints (an unbounded revolute: ``nq = 2``,
``nv = 1``, ``q = [cos θ, sin θ]``; :meth:`Robot.to_configuration` and :meth:`Robot.to_angles`
convert from and to angles). Joints can be locked at a fixed position, which removes them from
both models; :func:`default_locks` gives the gripper, wheel and mimic joints a robot locks unless
the scenario says otherwise. Mimic joints are always locked (:func:`load_robot`).

**Frames.** A URDF may give a joint and a link one name (z1, so100): :func:`find_frame` resolves
a name by frame type, never with Pinocchio's "Several frames match". :func:`default_frame`
chooses the interaction frame: a tool frame, else the tip of the longest chain, never the base.

**Base.** Floating-base robots (legged robots, humanoids) are refused unless loaded with
``fixed_base=True`` (see :func:`load_robot` for the rule).

Loading refuses, with a one-line :class:`~ftic.errors.RobotError`, anything the simulator or the
controller could not use: a path that is not a regular URDF file of at most 50 MB, a URDF the parser
rejects or only half reads (its ``Error:`` lines are captured and folded into the message instead of
reaching the console), impossible inertial parameters (negative or non-finite masses, rotational
inertias that are not positive semidefinite or break the triangle inequality, negative friction),
a joint that moves nothing (its link and all it carries without mass and inertia), spherical,
planar and floating joints, a robot with no movable joints, a nominal model whose joints differ
from the true one's, and what Pinocchio's parser accepts but ftic cannot use
(:func:`~ftic.robot.urdf_text.checked_urdf_info`): a control character in the file or in a name,
a visual size, scale or offset that is not finite or beyond 1e6 m, lower > upper limits, a zero
joint axis, and
``<mimic>`` tags that give no position (a joint that mimics itself, a cycle, a missing leader).
:func:`check_mass_matrix` checks ``M(q)`` at a given configuration.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ftic.errors import FticWarning, JointNotFound, RobotError
from ftic.files import abridged, quoted
from ftic.robot.example_data import loader_for
from ftic.robot.frames import default_frame, find_frame, frame_names, interaction_frame
from ftic.robot.inertia import (
    Perturbation,
    _check_inertias,
    _link_names,
    _massless,
    _vec,
    balance_inertias,
    perturbed,
)
from ftic.robot.model import Robot, _is_continuous
from ftic.robot.source import (
    _build_model,
    _check_arm,
    resolve_urdf,
)
from ftic.robot.urdf_text import (
    SUSPENSION_WORDS,
    WHEEL_WORDS,
    UrdfInfo,
    _implied,
    _is_gripper,
    _lock_reason,
    _tokens,
    checked_urdf_info,
)

__all__ = [  # the frames are ftic.robot.frames', re-exported
    "default_frame",
    "default_locks",
    "find_frame",
    "frame_names",
    "load_robot",
]


_RENAMED = "\x1fftic"  # marks a frame renamed around pin.buildReducedModel


def _reduce(model: pin.Model, ids: list[int], q_ref: np.ndarray) -> pin.Model:
    """``pin.buildReducedModel`` that copes with frames sharing a name.

    The reduction finds each joint's frame by the joint's name and raises "Several frames match"
    when a link (or a fixed joint) has that name too (z1, so100). Every such frame other than a
    joint's own JOINT frame is renamed for the reduction, then given its name back.
    """
    counts: dict[str, int] = {}
    for f in model.frames:
        counts[f.name] = counts.get(f.name, 0) + 1
    if any(c > 1 for c in counts.values()):
        model = pin.Model(model)
        for i, f in enumerate(model.frames):
            if counts[f.name] > 1 and f.type != pin.FrameType.JOINT:
                f.name = f"{f.name}{_RENAMED}{i}"
                model.frames[i] = f
    try:
        reduced = pin.buildReducedModel(model, sorted(ids), q_ref)
    except (RuntimeError, ValueError) as exc:  # pragma: no cover - after the renaming above
        locked = ", ".join(quoted(model.names[i]) for i in sorted(ids))
        raise RobotError(f"cannot lock joints {locked}: {abridged(str(exc), 200)}") from exc
    for i, f in enumerate(reduced.frames):
        if _RENAMED in f.name:
            f.name = f.name.split(_RENAMED, 1)[0]
            reduced.frames[i] = f
    return reduced


def _position(name: str, value: object) -> float:
    try:
        position = float("nan") if isinstance(value, bool) else float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        position = float("nan")
    if not np.isfinite(position):
        raise RobotError(
            f"cannot lock joint {quoted(name)} at {quoted(value)}: "
            "expected a finite position [rad or m]"
        )
    return position


def _lock(
    model: pin.Model, locked: Mapping[str, float], robot: str, *, present_only: bool = False
) -> pin.Model:
    """Remove the ``locked`` joints (positions already checked), fixing them at their position.

    With ``present_only``, joints the model does not have are skipped (a nominal URDF written by
    :func:`write_nominal_urdf` has the locked joints removed already).
    """
    names = list(model.names)[1:]
    q_ref = pin.neutral(model)
    ids = []
    for name, position in locked.items():
        if name not in names:
            if present_only:
                continue
            raise JointNotFound(abridged(str(name)), robot, names)
        jid = model.getJointId(name)
        joint = model.joints[jid]
        if joint.nv != 1:
            raise RobotError(
                f"cannot lock joint {quoted(name)}: only revolute, prismatic and continuous joints "
                "can be locked"
            )
        if _is_continuous(joint):
            q_ref[joint.idx_q : joint.idx_q + 2] = np.cos(position), np.sin(position)
        else:
            q_ref[joint.idx_q] = position
        ids.append(jid)
    return _reduce(model, ids, q_ref) if ids else model


def _zero_in_range(model: pin.Model, jid: int) -> float:
    joint = model.joints[jid]
    if _is_continuous(joint):
        return 0.0
    lo = float(model.lowerPositionLimit[joint.idx_q])
    hi = float(model.upperPositionLimit[joint.idx_q])
    return float(np.clip(0.0, lo, hi)) if lo < hi else 0.0


def _default_locks(model: pin.Model, info: UrdfInfo) -> tuple[dict[str, float], dict[str, str]]:
    moving = [str(model.names[j.id]) for j in list(model.joints)[1:] if j.nv == 1]
    mimic = {f: m for f, m in info.mimic.items() if f in moving}
    independent = [n for n in moving if n not in mimic]
    lowered = {n.lower() for n in moving}
    grip = [n for n in independent if _is_gripper(n, lowered)]
    base_words = WHEEL_WORDS | SUSPENSION_WORDS
    wheel = [n for n in independent if n not in grip and _tokens(n) & base_words]
    chosen = grip + wheel
    if len(chosen) >= len(independent):  # a hand, a finger: never lock every joint
        chosen = wheel if len(wheel) < len(independent) else []
    locks = {n: _zero_in_range(model, model.getJointId(n)) for n in moving if n in chosen}
    for follower in (n for n in moving if n in mimic):
        locks[follower] = _implied(follower, mimic, locks)[0]
    return locks, {n: _lock_reason(n, mimic, lowered) for n in locks}


def default_locks(source: str | Path, base: Path | None = None) -> dict[str, float]:
    """The joints ftic locks on a robot unless told otherwise, with their position.

    :func:`load_robot` locks these when ``locked`` is ``None``; a scenario that names no locked
    joints gets them too.

    * **gripper and hand joints**: a joint whose name has one of the words of
      :data:`GRIPPER_WORDS` (``panda_finger_joint1``, ``jointGripper``, ``LHand``…), or of
      :data:`DIGIT_WORDS` when the robot also has that name with another finger's
      (``Left_index_q1`` beside ``Left_middle_q1``), at 0 clipped into its limits;
    * **wheels** of a mobile base (:data:`WHEEL_WORDS`), at 0;
    * **suspension joints** of a mobile base (:data:`SUSPENSION_WORDS`: ``tiago_dual``'s
      ``suspension_left_joint``), at 0 clipped into their limits;
    * **mimic joints** (a ``<mimic>`` tag), at the position their leader implies.

    Never every joint: if the gripper, wheel and suspension joints are all the robot has (a
    hand, a finger), none of them is locked. Names are split into words at ``_``, case changes
    and digits. The reasons are in :func:`ftic.robot.catalogue.entry` and in
    :attr:`Robot.lock_reasons`.

    Raises:
        RobotError: as :func:`resolve_urdf` and the URDF parser.
    """
    urdf, _ = resolve_urdf(source, base)
    raw = _build_model(urdf)
    info = _checked(raw, urdf)
    return _default_locks(raw, _known_mimic(raw, info, None, raw.name or urdf.stem))[0]


def _floating_base(model: pin.Model, info: UrdfInfo, urdf: Path) -> str | None:
    """Why the robot is meant to be floating-base, or ``None`` for a fixed-base robot."""
    if info.root == "world":
        return None
    chains = [str(model.names[j]) for j in range(1, model.njoints) if model.parents[j] == 0]
    if len(chains) < 2:
        return None
    loader = loader_for(urdf)
    if loader is not None and not loader.free_flyer:
        return None
    shown = ", ".join(quoted(c) for c in chains[:3]) + (", …" if len(chains) > 3 else "")
    root = f"its root link {quoted(info.root)}" if info.root else "its root link"
    why = f"{root} carries {len(chains)} kinematic chains ({shown}) and no link 'world'"
    if loader is not None:
        why += f"; example-robot-data loads it ({loader.name!r}) with a free-flyer joint"
    return why


def _check_same_joints(model: pin.Model, nominal: pin.Model, urdf: Path, robot: str) -> None:
    """Refuse a nominal model whose joints differ from the true one's (names, types, axes)."""
    if list(nominal.names) != list(model.names):
        raise RobotError(
            f"nominal model {quoted(urdf)} has joints {quoted(list(nominal.names)[1:])}, "
            f"expected those of {robot}: {quoted(list(model.names)[1:])}"
        )
    for i in range(1, model.njoints):
        true, nom = model.joints[i], nominal.joints[i]

        def kind(j: pin.JointModel) -> str:
            return f"{j.shortname()} (nq = {j.nq}, nv = {j.nv})"

        if (true.shortname(), true.nq, true.nv) != (nom.shortname(), nom.nq, nom.nv):
            raise RobotError(
                f"joint {quoted(model.names[i])} of the nominal model {quoted(urdf)} "
                f"is {kind(nom)}, "
                f"expected {kind(true)} as in {robot}"
            )
        a = getattr(true.extract(), "axis", None)
        b = getattr(nom.extract(), "axis", None)
        if a is not None and b is not None and not np.allclose(a, b, rtol=0.0, atol=1e-9):
            raise RobotError(
                f"joint {quoted(model.names[i])} of the nominal model {quoted(urdf)} "
                f"has axis {_vec(b)}, "
                f"expected {_vec(a)} as in {robot}"
            )


def _no_joints(name: str, urdf: Path, locked: Mapping[str, float]) -> RobotError:
    why = (
        f"after locking {', '.join(quoted(j) for j in locked)}"
        if locked
        else f"its URDF {quoted(urdf)} has only fixed joints"
    )
    return RobotError(
        f"robot {name} has no movable joints ({why}): expected at least one revolute or "
        "prismatic joint left"
    )


def _check_moves_something(model: pin.Model, what: str) -> None:
    """Refuse a joint whose whole subtree has no mass and no inertia (``M(q)`` singular at
    every ``q``), naming its link."""
    names = _link_names(model)
    for j in range(1, model.njoints):
        if _massless(model, j):
            raise RobotError(
                f"link {quoted(names[j])} of {what} (moved by joint {quoted(model.names[j])}) "
                "has no "
                "mass and no inertia, nor has anything it carries: the joint would move nothing; "
                "give the link an <inertial>, or lock the joint"
            )


def load_robot(
    source: str | Path,
    *,
    nominal: str | Path | Perturbation | None = None,
    frame: str | None = None,
    locked: Mapping[str, float] | None = None,
    base: Path | None = None,
    fixed_base: bool = False,
    balance_inertia: bool = False,
    package_dirs: Sequence[str | Path] = (),
) -> Robot:
    """Load an arm as a true model and a nominal model.

    * **Locks**: ``locked=None`` (the default) locks :func:`default_locks` (gripper, wheel and
      mimic joints), so ``load_robot("panda")`` is the 7-DOF arm ``ftic robots`` lists; a
      mapping, even ``{}``, locks exactly those joints, and the mimic joints.
    * **Mimic joints** (a ``<mimic>`` tag on a moving joint) are always locked, at the position
      their leader implies at its locked position (or at its neutral position 0 if the leader
      stays free: an :class:`~ftic.errors.FticWarning` says so). They are never left
      independent.
    * **Continuous joints** (``nq = 2``, ``nv = 1``) are supported; spherical, planar and
      floating joints are refused.
    * **Floating-base robots** are refused unless ``fixed_base``, which welds the base to the
      world (:attr:`Robot.fixed_base_welded`). A robot is floating-base when its root link carries
      two or more kinematic chains (legs, arms and a head…), it has no link named ``world``, and
      example-robot-data's loader does not load that file with a fixed base (it loads baxter,
      the allegro hands, tiago, alex… fixed). A single chain from the root is an arm on its mount
      (so100 and so101, which the loader puts on a free flyer, are arms here).

    Args:
        source: URDF path, or an ``example-robot-data`` robot name.
        nominal: a second URDF (same joints; joints in ``locked`` may be absent from it, as in
            a file of :func:`write_nominal_urdf`), a :class:`Perturbation` of the true model, or
            ``None`` for an exact (friction-free) copy of it.
        frame: interaction frame where the human force acts (default: :func:`default_frame`).
            A name that several frames share is resolved as :func:`find_frame` says.
        locked: joints to remove, with their fixed position [rad or m; an angle for a
            continuous joint]; ``None``: :func:`default_locks`.
        base: folder that relative paths are relative to.
        fixed_base: weld a floating-base robot's base to the world instead of refusing it.
        balance_inertia: principal moments that break the triangle inequality are set to their
            mean (MuJoCo's ``balanceinertia``, true and nominal URDF; :attr:`Robot.balanced`).
        package_dirs: more folders for ``package://`` meshes (relative to ``base``).

    Raises:
        RobotError: file not found or unusable, bad URDF, unknown joint or frame, bad locked
            position, unsupported joint type, a floating-base robot without ``fixed_base``, no
            movable joint left, a joint of the true model that moves nothing (its link and all
            it carries without mass and inertia), impossible inertial parameters or friction
            (in either model), or a nominal model whose joints differ from the true one's
            (names, types, axes), or as :func:`_checked`. :func:`check_mass_matrix` checks ``M(q)``.
    """
    urdf, own_dirs = resolve_urdf(source, base)
    raw = _build_model(urdf)
    info = _checked(raw, urdf)
    balanced = balance_inertias(raw) if balance_inertia else {}
    name, true_what = raw.name or urdf.stem, f"the true model ({quoted(urdf)})"
    _check_inertias(raw, true_what, links=True)
    all_locked, reasons = _all_locks(raw, info, locked, name)
    floating = _floating_base(raw, info, urdf)
    if floating is not None and not fixed_base:
        raise _floating_refused(name, floating, urdf)
    model = _lock(raw, all_locked, name)
    if model.nv == 0:
        raise _no_joints(name, urdf, all_locked)
    _check_arm(model, urdf)
    nominal_model, nominal_what = _nominal_model(
        nominal, model, (urdf, base), all_locked, name, balanced if balance_inertia else None
    )
    for m, what in ((model, true_what), (nominal_model, nominal_what)):
        _check_inertias(m, what, links=False)
    _check_moves_something(model, true_what)  # the nominal's M0(q): check_mass_matrix at build
    friction = _friction(model, true_what)
    nominal_model.damping[:] = 0.0  # the controller does not know the friction
    frame, frame_id = interaction_frame(model, frame, name)
    return Robot(
        name, model, nominal_model, friction, frame, frame_id, urdf,
        (*own_dirs, *_under(base, package_dirs)), all_locked, reasons,
        fixed_base_welded=floating is not None, balanced=balanced,
    )  # fmt: skip


def _under(base: Path | None, folders: Sequence[str | Path]) -> list[str]:
    return [str(base / d if base is not None else d) for d in folders]


def _all_locks(
    raw: pin.Model, info: UrdfInfo, locked: Mapping[str, float] | None, name: str
) -> tuple[dict[str, float], dict[str, str]]:
    """The joints :func:`load_robot` locks (those asked for, or the default locks; and the
    mimic joints, where a free leader gets its warning), and why each is locked."""
    names = list(raw.names)[1:]
    requested = _requested_locks(names, locked, name)
    info = _known_mimic(raw, info, requested, name)
    if requested is None:
        requested = {j: x for j, x in _default_locks(raw, info)[0].items() if j not in info.mimic}
    mimic = {f: m for f, m in info.mimic.items() if f in names}
    all_locked = _with_mimic_locks(requested, mimic, names, name)
    lowered = {n.lower() for n in names}
    return all_locked, {j: _lock_reason(j, mimic, lowered) for j in all_locked}


def _checked(model: pin.Model, urdf: Path) -> UrdfInfo:
    """What Pinocchio's parser accepts and ftic refuses (:func:`checked_urdf_info`,
    :func:`_check_limits`, :func:`_check_axes`); the URDF's :class:`UrdfInfo`."""
    info = checked_urdf_info(urdf)
    _check_limits(model, urdf)
    _check_axes(model, urdf)
    return info


def _check_axes(model: pin.Model, urdf: Path) -> None:
    """Refuse a joint axis that is no direction: ``<axis xyz="0 0 0"/>``, an ``<axis/>``
    without ``xyz`` or one too large to normalise (urdfdom leaves a zero vector: the joint
    moves nothing, ``M(q)`` is singular)."""
    for j in list(model.joints)[1:]:
        axis = getattr(j.extract(), "axis", None)
        if axis is None:
            continue
        axis = np.asarray(axis, dtype=float)
        if not (np.isfinite(axis).all() and abs(float(np.linalg.norm(axis)) - 1.0) < 1e-6):
            raise RobotError(
                f"joint {quoted(model.names[j.id])} of URDF {quoted(urdf)} has the axis "
                f"{_vec(axis)} (its <axis xyz=...>): expected a direction, 3 finite numbers not "
                "all 0"
            )


def _check_limits(model: pin.Model, urdf: Path) -> None:
    """Refuse a revolute or prismatic joint whose lower limit is above its upper one."""
    for j in list(model.joints)[1:]:
        if j.nq != 1:
            continue
        lo = float(model.lowerPositionLimit[j.idx_q])
        hi = float(model.upperPositionLimit[j.idx_q])
        if not lo <= hi:
            raise RobotError(
                f"joint {quoted(model.names[j.id])} of URDF {quoted(urdf)} has the limits "
                f"lower {lo:.6g} > upper {hi:.6g}: expected lower ≤ upper (a <limit> tag)"
            )


def _known_mimic(
    raw: pin.Model, info: UrdfInfo, requested: Mapping[str, float] | None, name: str
) -> UrdfInfo:
    """``info`` without the ``<mimic>`` tags whose leader is no moving joint of the robot,
    when their follower's position is known anyway: ``requested`` names it, or (default locks)
    its name makes it a gripper, wheel or suspension joint, locked as such (example-robot-data's
    ``alex_psyonic_hands`` has eight such fingers). Any other such tag is refused: it gives
    its follower no position."""
    names = list(raw.names)[1:]
    lowered = {n.lower() for n in names}
    mimic = dict(info.mimic)
    for follower, (leader, _, _) in info.mimic.items():
        if leader in names or follower not in names:
            continue
        if requested is not None and follower in requested:
            del mimic[follower]
            continue
        by_name = _lock_reason(follower, {}, lowered) != "requested"
        if requested is None and by_name:
            del mimic[follower]
            continue
        raise RobotError(
            f"joint {quoted(follower)} of {name} mimics joint {quoted(leader)} (a <mimic> in "
            f"its URDF), which is not a moving joint of {name}: expected the name of one of "
            f"its joints ({abridged(', '.join(names), 200)}), or lock {quoted(follower)} at a "
            "position (robot.locked_joints)"
        )
    return UrdfInfo(info.root, mimic, info.links)


def _floating_refused(name: str, floating: str, urdf: Path) -> RobotError:
    """The refusal of a robot with several chains from its root, loaded without
    ``fixed_base``: a floating-base robot where example-robot-data loads it with a free flyer,
    else one that may be either (legs, or the fingers of a hand on a fixed mount)."""
    loader = loader_for(urdf)
    if loader is not None and loader.free_flyer:
        return RobotError(
            f"robot {name} is a floating-base robot ({floating}): ftic controls fixed-base arms; "
            "load it with fixed_base=True (robot.fixed_base: true in a scenario) to weld its "
            "base to the world"
        )
    return RobotError(
        f"robot {name} may have a floating base ({floating}): several chains from the root, "
        "as legs or a humanoid's limbs, or as fingers, a gripper's jaws or arms on a fixed "
        "mount; ftic runs it only when told its base is fixed: load it with fixed_base=True "
        "(robot.fixed_base: true in a scenario), which holds its root link to the world"
    )


def _requested_locks(
    names: list[str], locked: Mapping[str, float] | None, name: str
) -> dict[str, float] | None:
    """The joints :func:`load_robot` is asked to lock, checked (``None``: the default locks)."""
    if locked is not None and not isinstance(locked, Mapping):
        raise RobotError(
            f"locked joints are {quoted(locked)}: expected a mapping {{joint name: position}}"
        )
    if locked is None:
        return None
    requested: dict[str, float] = {}
    for joint, value in locked.items():
        if not isinstance(joint, str) or joint not in names:
            raise JointNotFound(abridged(str(joint)), name, names)
        requested[joint] = _position(joint, value)
    return requested


def _with_mimic_locks(
    requested: dict[str, float], mimic: Mapping[str, Any], names: list[str], name: str
) -> dict[str, float]:
    """``requested`` and every mimic joint not in it, locked where its leader puts it (a
    warning if the leader stays free)."""
    all_locked = dict(requested)
    for follower in (n for n in names if n in mimic and n not in requested):
        position, free = _implied(follower, mimic, requested)
        all_locked[follower] = position
        if free is not None:
            why = (
                f"while {quoted(free)} moves; lock {quoted(free)} too to keep them consistent"
                if free in names
                else f"({quoted(free)} is not a joint of {name})"
            )
            warnings.warn(
                FticWarning(
                    f"joint {quoted(follower)} of {name} mimics joint {quoted(free)} "
                    "(a <mimic> in its "
                    f"URDF); ftic does not couple joints, so it is locked at {position:.6g} {why}"
                ),
                stacklevel=4,
            )
    return all_locked


def _nominal_model(
    nominal: str | Path | Perturbation | None,
    model: pin.Model,
    where: tuple[Path, Path | None],
    locked: dict[str, float],
    name: str,
    balanced: dict[str, tuple[list[float], list[float]]] | None,
) -> tuple[pin.Model, str]:
    """The nominal model :func:`load_robot`'s ``nominal`` asks for, and how errors name it
    (``where``: the true URDF and the folder relative paths start from; ``balanced``: a nominal
    URDF's inertias are balanced too, and what changed is added to it)."""
    urdf, base = where
    if isinstance(nominal, Perturbation):
        return perturbed(
            model, nominal
        ), f"the nominal model (the true model {quoted(urdf)} perturbed)"
    if nominal is None:
        return pin.Model(model), f"the nominal model (a copy of {quoted(urdf)})"
    nominal_urdf, _ = resolve_urdf(nominal, base)
    nominal_raw = _build_model(nominal_urdf)
    _checked(nominal_raw, nominal_urdf)
    nominal_what = f"the nominal model ({quoted(nominal_urdf)})"
    if balanced is not None:
        for link, change in balance_inertias(nominal_raw).items():
            balanced[f"{link} (nominal)"] = change
    _check_inertias(nominal_raw, nominal_what, links=True)
    nominal_model = _lock(
        nominal_raw, locked, nominal_raw.name or nominal_urdf.stem, present_only=True
    )
    _check_same_joints(model, nominal_model, nominal_urdf, name)
    return nominal_model, nominal_what


def _friction(model: pin.Model, what: str) -> np.ndarray:
    """The true model's viscous friction per joint, its URDF damping (each finite, ≥ 0)."""
    friction = np.array(model.damping, dtype=float).copy()
    for i, value in enumerate(friction):
        if not (np.isfinite(value) and value >= 0.0):
            raise RobotError(  # every joint has nv = 1 (_check_arm): velocity i is joint i + 1
                f"joint {quoted(model.names[i + 1])} of {what} has damping {value:.6g} "
                "N·m·s/rad: expected a finite viscous friction ≥ 0"
            )
    return friction
