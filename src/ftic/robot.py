"""Loading an arm into Pinocchio: the true model, the nominal model, frames and joints.

A :class:`Robot` holds two models of one arm:

* ``model``: the **true** plant, used only by the simulator. Its viscous friction ``F q̇``
  (eq. (1)) comes from the URDF's ``<dynamics damping=…>`` and is kept in :attr:`Robot.friction`,
  since Pinocchio's ABA ignores it.
* ``nominal``: what the controller believes (``M0, C0, G0`` of eq. (2)). Either a second URDF
  (the paper's Section 4 model; :func:`write_nominal_urdf` writes one) or the true model with a
  :class:`Perturbation`.

Sources are a URDF path or the name of a robot shipped by ``example-robot-data`` (``panda``,
``ur5``, ``ur5_robot``, ``kinova``…; see :mod:`ftic.catalogue` and ``ftic robots``).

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
planar and floating joints, a robot with no movable joints, and a nominal model whose joints differ
from the true one's. :func:`check_mass_matrix` checks ``M(q)`` at a given configuration.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import stat
import sys
import tempfile
import threading
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .control.angles import AngleMap
from .errors import FrameNotFound, FticWarning, JointNotFound, PerturbationError, RobotError
from .files import brief
from .robot_files import (
    MAX_URDF_BYTES,
    example_robot_data_dir,
    listed_names,
    loader_for,
    model_files,
    model_path,
)
from .urdf_text import (
    _FINGER_WORDS,
    _TOOL_RANK,
    SUSPENSION_WORDS,
    WHEEL_WORDS,
    UrdfInfo,
    _implied,
    _is_gripper,
    _lock_reason,
    _tokens,
    urdf_info,
)


@dataclass(frozen=True)
class Perturbation:
    """How the nominal model differs from the true one, link by link.

    Each moving link's mass, centre-of-mass position (in the link frame) and rotational inertia
    about the centre of mass are multiplied by the given factors, then, if ``random > 0``, by an
    extra factor ``1 + random·u`` with ``u ~ U(−1, 1)`` drawn per link and per quantity from
    ``np.random.default_rng(seed)``. Friction is always unknown to the nominal model.

    A factor is one number for every link, or a mapping ``{link name: factor}`` (links left out
    keep 1). The links are the child links of the joints (:func:`moving_links`); links fixed to
    them are merged into them by Pinocchio and scale with them.

    Args:
        mass_scale: factor on link masses.
        com_scale: factor on centre-of-mass positions.
        inertia_scale: factor on rotational inertias.
        random: size of the random relative perturbation, in [0, 1).
        seed: seed of the random perturbation.
    """

    mass_scale: float | Mapping[str, float] = 1.0
    com_scale: float | Mapping[str, float] = 1.0
    inertia_scale: float | Mapping[str, float] = 1.0
    random: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class Robot:
    """An arm as the simulator (true model) and the controller (nominal model) see it.

    Joint coordinates: a revolute or prismatic joint has one configuration entry, its angle
    [rad] or position [m]; a **continuous** joint (an unbounded revolute, ``nq = 2``, ``nv = 1``)
    has two, ``[cos θ, sin θ]``. Users write *angles* (one number per velocity coordinate,
    ``(nv,)``): :meth:`to_configuration` and :meth:`to_angles` convert, using
    :attr:`continuous` and :attr:`q_index`.

    Attributes:
        name: the model's name.
        model: true model (the simulated plant).
        nominal: nominal model (the controller's), same joints as ``model``.
        friction: viscous friction coefficients ``diag(F)`` of eq. (1), shape ``(nv,)`` [N·m·s/rad].
        frame: name of the interaction frame, where the human force acts.
        frame_id: its index in ``model.frames`` (names can repeat: use this, or
            :func:`find_frame`, never ``model.getFrameId``).
        urdf: path of the true model's URDF.
        package_dirs: where ``package://`` mesh paths resolve.
        locked: joints removed from the models, with the position they are locked at (an angle
            for a continuous joint).
        lock_reasons: why each locked joint is locked: ``"gripper"``, ``"wheel"``,
            ``"suspension"``, ``"mimic of <leader>"`` or ``"requested"``.
        fixed_base_welded: the robot is floating-base (legs, a humanoid…) and was loaded with
            ``fixed_base=True``: its base is welded to the world.
        continuous: ``(nv,)`` bool, ``True`` for the velocity coordinate of a continuous joint.
        q_index: ``(nv,)`` int, ``idx_q`` of each velocity coordinate's joint (the ``cos θ``
            entry of a continuous joint, followed by ``sin θ``).
        joint_types: ``"revolute"``, ``"prismatic"`` or ``"continuous"`` per velocity coordinate.
        position_limits: ``(lower, upper)``, each ``(nv,)``, in angle coordinates [rad or m];
            ``±inf`` for a continuous joint or a joint whose URDF limits are equal (``0, 0``:
            none given).
        velocity_limit: ``(nv,)`` [rad/s or m/s], ``inf`` where the URDF gives 0 or none.
        effort_limit: ``(nv,)`` [N·m or N], ``inf`` where the URDF gives 0 or none.
    """

    name: str
    model: pin.Model
    nominal: pin.Model
    friction: np.ndarray
    frame: str
    frame_id: int
    urdf: Path
    package_dirs: tuple[str, ...] = ()
    locked: Mapping[str, float] = field(default_factory=dict)
    lock_reasons: Mapping[str, str] = field(default_factory=dict)
    fixed_base_welded: bool = False
    continuous: np.ndarray = field(init=False, repr=False)
    q_index: np.ndarray = field(init=False, repr=False)
    joint_types: tuple[str, ...] = field(init=False)
    position_limits: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)
    velocity_limit: np.ndarray = field(init=False, repr=False)
    effort_limit: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        info = joint_coordinates(self.model)
        for key, value in info.items():
            object.__setattr__(self, key, value)

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints, in velocity order."""
        return list(self.model.names)[1:]

    def neutral(self) -> np.ndarray:
        """The zero configuration (all angles 0), shape ``(nq,)``."""
        return pin.neutral(self.model)

    def to_configuration(self, angles: np.ndarray) -> np.ndarray:
        """Angles ``(…, nv)`` to Pinocchio configurations ``(…, nq)``: θ → ``[cos θ, sin θ]``
        on continuous joints, the value itself elsewhere."""
        a = np.asarray(angles, dtype=float)
        if a.shape[-1:] != (self.nv,):
            raise ValueError(f"angles have shape {a.shape}, expected (..., {self.nv})")
        q = np.empty((*a.shape[:-1], self.nq))
        plain = ~self.continuous
        q[..., self.q_index[plain]] = a[..., plain]
        cont = self.q_index[self.continuous]
        q[..., cont] = np.cos(a[..., self.continuous])
        q[..., cont + 1] = np.sin(a[..., self.continuous])
        return q

    def to_angles(self, q: np.ndarray) -> np.ndarray:
        """Configurations ``(…, nq)`` to angles ``(…, nv)``: ``atan2(sin, cos)`` on continuous
        joints (in ``(−π, π]``), the value itself elsewhere."""
        c = np.asarray(q, dtype=float)
        if c.shape[-1:] != (self.nq,):
            raise ValueError(f"q has shape {c.shape}, expected (..., {self.nq})")
        a = np.empty((*c.shape[:-1], self.nv))
        plain = ~self.continuous
        a[..., plain] = c[..., self.q_index[plain]]
        cont = self.q_index[self.continuous]
        a[..., self.continuous] = np.arctan2(c[..., cont + 1], c[..., cont])
        return a


def _is_continuous(joint: pin.JointModel) -> bool:
    return joint.nq == 2 and joint.nv == 1


def _limit(value: float) -> float:
    """A URDF velocity or effort limit: 0, negative, non-finite or huge means none (``inf``)."""
    return float(value) if np.isfinite(value) and 0.0 < value < 1e300 else np.inf


def angle_map(model: pin.Model) -> AngleMap:
    """The :class:`~ftic.control.AngleMap` of a Pinocchio model whose joints are 1-DOF
    (revolute, prismatic or continuous ``JointModelRUB*``) or other vector-space joints.

    Raises:
        ValueError: a joint with ``nq ≠ nv`` that is not a continuous joint (spherical, free,
            planar…).
    """
    continuous = np.zeros(model.nv, dtype=bool)
    q_index = np.zeros(model.nv, dtype=np.intp)
    for j in list(model.joints)[1:]:
        if j.nq == j.nv:
            q_index[j.idx_v : j.idx_v + j.nv] = np.arange(j.idx_q, j.idx_q + j.nq)
        elif j.nq == 2 and j.nv == 1:
            continuous[j.idx_v], q_index[j.idx_v] = True, j.idx_q
        else:
            raise ValueError(
                f"joint {model.names[j.id]!r} is {j.shortname()} (nq = {j.nq}, nv = {j.nv}): "
                "only continuous joints may have nq ≠ nv"
            )
    return AngleMap(continuous, q_index)


def joint_coordinates(model: pin.Model) -> dict[str, object]:
    """Per velocity coordinate of a model with 1-DOF joints: what :class:`Robot` exposes.

    Returns ``continuous``, ``q_index``, ``joint_types``, ``position_limits``,
    ``velocity_limit`` and ``effort_limit`` (see :class:`Robot`).
    """
    nv = int(model.nv)
    continuous = np.zeros(nv, dtype=bool)
    q_index = np.zeros(nv, dtype=np.intp)
    types = ["revolute"] * nv
    lower, upper = np.full(nv, -np.inf), np.full(nv, np.inf)
    velocity, effort = np.full(nv, np.inf), np.full(nv, np.inf)
    for j in list(model.joints)[1:]:
        if j.nv != 1:  # refused by load_robot; a hand-made model keeps the defaults
            continue
        i, iq = j.idx_v, j.idx_q
        q_index[i] = iq
        continuous[i] = _is_continuous(j)
        kind = j.shortname()
        prismatic = kind in ("JointModelPX", "JointModelPY", "JointModelPZ") or "Prismatic" in kind
        types[i] = "continuous" if continuous[i] else "prismatic" if prismatic else "revolute"
        if not continuous[i]:
            lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
            if np.isfinite(lo) and np.isfinite(hi) and lo < hi and max(-lo, hi) < 1e300:
                lower[i], upper[i] = lo, hi
        velocity[i] = _limit(model.velocityLimit[i])
        effort[i] = _limit(model.effortLimit[i])
    for a in (continuous, q_index, lower, upper, velocity, effort):
        a.flags.writeable = False
    return {
        "continuous": continuous,
        "q_index": q_index,
        "joint_types": tuple(types),
        "position_limits": (lower, upper),
        "velocity_limit": velocity,
        "effort_limit": effort,
    }


def example_robot_names() -> list[str]:
    """Every name :func:`resolve_urdf` accepts for an ``example-robot-data`` model: the names of
    its Python loaders (``ur5``, ``kinova``, ``talos_arm``…) and the file stems (``ur5_robot``,
    ``talos_left_arm``…). See :mod:`ftic.catalogue`."""
    return sorted(model_files().names)


_INERTIA_RTOL = 1e-4  # tolerance on principal moments, relative to their sum (rounded URDFs)
_INERTIA_ATOL = 1e-12  # kg·m², and absolute: float noise on a zero inertia (icub)
_MASS_MATRIX_RTOL = 1e-12  # smallest eigenvalue of M(q) accepted, relative to max |M_ij| (or 1)
_CAPTURE_LIMIT = 64 * 1024  # bytes of the URDF parser's console output that are read back


def _q(value: object) -> str:
    """A user-supplied value quoted for a message, ``repr``-style, shortened to ~80 characters."""
    return brief(str(value) if isinstance(value, Path) else value)


def _short(text: str, limit: int = 80) -> str:
    """``text`` cut in the middle to ``limit`` characters (for names an error quotes itself)."""
    if len(text) <= limit:
        return text
    keep = (limit - 3) // 2
    return text[:keep] + "..." + text[len(text) - keep :]


def _hint() -> str:
    return "expected a URDF file or one of example-robot-data's robots: " + ", ".join(
        listed_names()
    )


def _stat(path: Path) -> tuple[os.stat_result | None, str | None]:
    """``os.stat(path)``, else why not: ``(None, None)`` means nothing is there."""
    name = str(path)
    if "\0" in name:
        return None, "is not a valid path (it contains a NUL byte)"
    try:
        return os.stat(path), None
    except UnicodeError:
        return None, "is not a valid path (it has a character the file system cannot encode)"
    except ValueError as exc:  # pragma: no cover - NUL bytes are caught above
        return None, f"is not a valid path ({exc})"
    except OSError as exc:
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            return None, None
        if exc.errno == errno.ELOOP:
            return None, "is a loop of symbolic links"
        if exc.errno == errno.ENAMETOOLONG:
            return None, "is a path too long for the file system"
        return None, f"cannot be read ({exc.strerror or type(exc).__name__})"


def _file_kind(mode: int) -> str:
    for test, kind in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a named pipe (FIFO)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return kind
    return "not a regular file"  # pragma: no cover - door, whiteout…


def shipped_robot(name: str) -> Path | None:
    """The shipped ``robots/<name>.urdf``, if ``name`` is a plain name of one."""
    from .resources import data_dir

    if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", name) or name.endswith(".urdf"):
        return None
    try:
        path = data_dir() / "robots" / f"{name}.urdf"
    except FileNotFoundError:
        return None
    return path if path.is_file() else None


def resolve_urdf(source: str | Path, base: Path | None = None) -> tuple[Path, tuple[str, ...]]:
    """Find a URDF: a file path (relative to ``base``), else the name of one of ftic's shipped
    robot files (``two_link``, ``two_link_nominal``: ``robots/<name>.urdf``), else an
    ``example-robot-data`` name (any name of :func:`ftic.robot_files.model_files`: ``ur5``,
    ``ur5_robot``, ``talos_arm``…).

    A path is only opened if it is a readable regular file of at most :data:`MAX_URDF_BYTES`
    (so a FIFO never blocks and ``/dev/zero`` is never read).

    Returns:
        The URDF path and the package directories for its meshes.

    Raises:
        RobotError: nothing usable by that name (not found, not a regular file, too large,
            unreadable, a symbolic link loop, a NUL byte or unencodable character in the path…).
    """
    if not isinstance(source, str | Path):
        raise RobotError(f"robot {_q(source)} is a {type(source).__name__}, not a name: {_hint()}")
    path = Path(source)
    if base is not None and not path.is_absolute():
        path = base / path
    st, problem = _stat(path)
    if st is not None and stat.S_ISREG(st.st_mode):
        if st.st_size > MAX_URDF_BYTES:
            raise RobotError(
                f"URDF {_q(path)} is {st.st_size / 2**20:.1f} MB: expected a URDF file of at "
                f"most {MAX_URDF_BYTES // 2**20} MB"
            )
        if not os.access(path, os.R_OK):
            raise RobotError(f"URDF {_q(path)} is not readable: expected a readable URDF file")
        return path, (str(path.parent),)
    name = str(source)
    shipped = shipped_robot(name)
    if shipped is not None:
        return shipped, (str(shipped.parent),)
    found = model_path(name)
    if found is not None:
        return found, (str(example_robot_data_dir().parent),)
    if st is not None:
        raise RobotError(
            f"robot {_q(name)} is {_file_kind(st.st_mode)}, not a URDF file: {_hint()}"
        )
    if problem is not None:
        raise RobotError(f"robot {_q(name)} {problem}: {_hint()}")
    raise RobotError(f"robot {_q(name)} not found: {_hint()}")


_fd2_lock = threading.Lock()


@contextlib.contextmanager
def _capture_fd2() -> Iterator[list[str]]:
    """Send what is written to file descriptor 2 meanwhile to a temporary file.

    Pinocchio's URDF parser (urdfdom, C++) prints its ``Error:`` lines straight to fd 2, past
    ``sys.stderr``. Inside this context they go to a temporary file instead, whose text is
    appended to the yielded list on exit; fd 2 is restored in any case. Whatever else the process
    writes to fd 2 meanwhile (another thread) is captured too. If fd 2 is closed or no temporary
    file can be made, nothing is captured.
    """
    captured: list[str] = []
    with _fd2_lock, contextlib.ExitStack() as stack:
        try:
            os.fstat(2)
            tmp = stack.enter_context(tempfile.TemporaryFile())
        except OSError:  # no fd 2 (nothing can reach a console then) or no temporary folder
            tmp = None
        if tmp is None:
            yield captured
            return
        with contextlib.suppress(Exception):  # sys.stderr may be None, closed or replaced
            sys.stderr.flush()
        saved = os.dup(2)
        try:
            os.dup2(tmp.fileno(), 2)
            try:
                yield captured
            finally:
                os.dup2(saved, 2)
        finally:
            os.close(saved)
        tmp.seek(0)
        captured.append(tmp.read(_CAPTURE_LIMIT).decode("utf-8", "replace"))


def _parser_errors(text: str) -> list[str]:
    """The messages of urdfdom's ``Error:`` lines (without their ``at line … in …`` lines)."""
    errors: list[str] = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("Error:"):
            message = " ".join(line[len("Error:") :].split())
            if message and message not in errors:
                errors.append(message)
    return errors


def _build_model(urdf: Path) -> pin.Model:
    """Parse ``urdf``; the parser's console output becomes part of the error, never printed."""
    failure: Exception | None = None
    model: pin.Model | None = None
    with _capture_fd2() as captured:
        try:
            model = pin.buildModelFromUrdf(str(urdf))
        except Exception as exc:  # RuntimeError, ValueError, Boost.Python.ArgumentError…
            failure = exc
    errors = _parser_errors("".join(captured))
    reason = _short("; ".join(errors[:2]), 200)
    if model is None:
        text = str(failure).strip()
        reason = reason or _short(text.splitlines()[0] if text else type(failure).__name__, 200)
        raise RobotError(f"cannot load URDF {_q(urdf)}: {reason}") from failure
    if errors:  # urdfdom skips an element it cannot read (a link's inertial…) and goes on
        raise RobotError(
            f"cannot load URDF {_q(urdf)}: {reason} (the parser skipped what it could not read)"
        )
    return model


_MULTI_DOF = {
    "JointModelFreeFlyer": "a floating (free-flyer) joint",
    "JointModelPlanar": "a planar joint",
    "JointModelSpherical": "a spherical joint",
    "JointModelSphericalZYX": "a spherical joint",
    "JointModelTranslation": "a 3-D translation joint",
}


def _check_arm(model: pin.Model, urdf: Path) -> None:
    """Refuse joints with several velocities: ftic runs revolute, prismatic and continuous ones."""
    for j in list(model.joints)[1:]:
        if j.nv == 1 and j.nq in (1, 2):  # revolute, prismatic, continuous ([cos θ, sin θ])
            continue
        kind = _MULTI_DOF.get(j.shortname(), f"a {j.shortname()} joint")
        raise RobotError(
            f"joint {_q(model.names[j.id])} of {_q(urdf)} is {kind} (nq = {j.nq}, nv = {j.nv}): "
            "ftic supports revolute, prismatic and continuous joints (one velocity each)"
        )


_FRAME_ORDER = {
    pin.FrameType.BODY: 0,
    pin.FrameType.OP_FRAME: 1,
    pin.FrameType.JOINT: 2,
    pin.FrameType.FIXED_JOINT: 3,
    pin.FrameType.SENSOR: 4,
}


def _frame_rank(frame: pin.Frame) -> int:
    return _FRAME_ORDER.get(frame.type, 5)


def find_frame(model: pin.Model, name: str, robot: str | None = None) -> int:
    """The index of the frame called ``name``, resolving names that several frames share.

    A URDF may give a joint and a link the same name (z1's ``gripperStator``, so100's
    ``gripper``): Pinocchio then has several frames of that name and ``model.getFrameId(name)``
    raises. This takes the BODY frame (the link), else an OP_FRAME, else the JOINT frame, else the
    FIXED_JOINT frame, else a SENSOR; among frames of one type, the first.

    Raises:
        FrameNotFound: no frame has that name (the message lists the frames).
    """
    ids = [i for i, f in enumerate(model.frames) if f.name == name]
    if not ids:
        raise FrameNotFound(_short(str(name)), robot or model.name, frame_names(model))
    return min(ids, key=lambda i: (_frame_rank(model.frames[i]), i))


def frame_names(model: pin.Model) -> list[str]:
    """The model's frame names, each once, in model order."""
    return list(dict.fromkeys(f.name for f in model.frames))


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
        locked = ", ".join(_q(model.names[i]) for i in sorted(ids))
        raise RobotError(f"cannot lock joints {locked}: {_short(str(exc), 200)}") from exc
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
            f"cannot lock joint {_q(name)} at {_q(value)}: expected a finite position [rad or m]"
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
            raise JointNotFound(_short(str(name)), robot, names)
        jid = model.getJointId(name)
        joint = model.joints[jid]
        if joint.nv != 1:
            raise RobotError(
                f"cannot lock joint {_q(name)}: only revolute, prismatic and continuous joints "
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
    and digits. The reasons are in :func:`ftic.catalogue.entry` and in :attr:`Robot.lock_reasons`.

    Raises:
        RobotError: as :func:`resolve_urdf` and the URDF parser.
    """
    urdf, _ = resolve_urdf(source, base)
    return _default_locks(_build_model(urdf), urdf_info(urdf))[0]


def _joint_depths(model: pin.Model) -> list[int]:
    """How many moving joints each joint sits under, itself included (0 for the universe)."""
    return [len(model.supports[j]) - 1 for j in range(model.njoints)]


def _tool_rank(name: str) -> int | None:
    """How good a tool frame name is (0 best), ``None`` for no tool word."""
    words = _tokens(name)
    if words & _FINGER_WORDS:
        words = words - {"gripper"}
    ranks = [_TOOL_RANK[w] for w in words if w in _TOOL_RANK]
    return min(ranks) if ranks else None


def default_frame(model: pin.Model) -> int:
    """The default interaction frame of a model, never one on the fixed base.

    1. A **tool frame**: a link (BODY) or operational frame moved by some joint, whose name has
       a word of :data:`TOOL_WORDS` (``panda_hand_tcp``, ``tool0``, ``link_eef``,
       ``j2s6s200_end_effector``, baxter's ``left_gripper``…). Among several: the one under the
       most joints, then the best word (``tcp``; ``tool``; ``eef``, ``ee``, ``effector``;
       ``flange``; ``gripper``), then the one farthest from its joint, then the first.
    2. Else the **tip of the longest kinematic chain**: the joint under the most moving joints
       (the first of equals), and the last link frame it moves.

    Names are split into words at ``_``, case changes and digits (``tool0`` → tool, 0).

    Returns:
        The frame's index in ``model.frames``.
    """
    depth = _joint_depths(model)
    frames = list(model.frames)
    movable = [
        i
        for i, f in enumerate(frames)
        if f.parentJoint != 0 and f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    ]
    tools = []
    for i in movable:
        rank = _tool_rank(frames[i].name)
        if rank is not None:
            reach = float(np.linalg.norm(frames[i].placement.translation))
            tools.append((-depth[frames[i].parentJoint], rank, -reach, i))
    if tools:
        return min(tools)[3]
    tip = min(range(1, model.njoints), key=lambda j: (-depth[j], j))
    bodies = [i for i in movable if frames[i].parentJoint == tip]
    if bodies:
        return max(bodies)
    return max(i for i, f in enumerate(frames) if f.parentJoint == tip)  # pragma: no cover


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
    shown = ", ".join(_q(c) for c in chains[:3]) + (", …" if len(chains) > 3 else "")
    root = f"its root link {_q(info.root)}" if info.root else "its root link"
    why = f"{root} carries {len(chains)} kinematic chains ({shown}) and no link 'world'"
    if loader is not None:
        why += f"; example-robot-data loads it ({loader.name!r}) with a free-flyer joint"
    return why


def _link_names(model: pin.Model) -> dict[int, str]:
    """The name of each joint's child link (its body), else of the joint itself."""
    names = {i: str(model.names[i]) for i in range(model.njoints)}
    names.update({joint: link for link, joint in moving_links(model).items()})
    return names


def _inertia_problem(inertia: pin.Inertia, *, triangle: bool = True) -> str | None:
    """What is physically impossible about one rigid body's inertial parameters, if anything.

    ``triangle=False`` skips the triangle inequality of the principal moments.
    """
    with np.errstate(all="ignore"):
        mass = float(inertia.mass)
        com = np.asarray(inertia.lever, dtype=float)
        rot = np.asarray(inertia.inertia, dtype=float)
        if not (np.isfinite(mass) and mass >= 0.0):
            return f"mass {mass:.6g} kg: expected a finite mass ≥ 0"
        if not np.all(np.isfinite(com)):
            return f"centre of mass {_vec(com)} m: expected finite coordinates"
        if not np.all(np.isfinite(rot)):
            return "a non-finite rotational inertia: expected finite ixx … izz"
        if mass == 0.0 and not np.any(rot):
            return None  # a massless link (a tool frame): fine unless a joint moves nothing else
        scale = float(np.abs(rot).max())
        if not np.allclose(rot, rot.T, rtol=0.0, atol=1e-9 * scale):
            return "a rotational inertia that is not symmetric"
        moments = np.linalg.eigvalsh(rot)  # ascending
        tol = _INERTIA_RTOL * float(np.abs(moments).sum()) + _INERTIA_ATOL
        if not np.isfinite(tol):
            return "a rotational inertia too large to compute with: expected finite ixx … izz"
        shown = _vec(moments)
        if moments[0] < -tol:
            return (
                f"principal moments of inertia {shown} kg·m²: expected them ≥ 0 (a positive "
                "semidefinite rotational inertia)"
            )
        if triangle and moments[0] + moments[1] < moments[2] - tol:
            return (
                f"principal moments of inertia {shown} kg·m², which break the triangle "
                "inequality: expected I1 + I2 ≥ I3"
            )
    return None


def _vec(x: np.ndarray) -> str:
    return _short("[" + ", ".join(f"{v:.4g}" for v in np.asarray(x, dtype=float).ravel()) + "]")


def _check_inertias(model: pin.Model, what: str, *, links: bool) -> None:
    """Refuse impossible inertial parameters, naming the link.

    Every joint's body (its child link and the links Pinocchio merged into it), which is what the
    dynamics use, is checked in full. With ``links``, so is every link fixed to a moving one, on
    its own (a freshly parsed URDF keeps those in its fixed-joint frames; after locking, those
    frames hold merged bodies instead), except for the triangle inequality: some shipped URDFs
    break it on a fixed link whose merged body is consistent.
    """
    names = _link_names(model)
    if links:
        for fid, f in enumerate(model.frames):
            if f.type != pin.FrameType.FIXED_JOINT or f.parentJoint == 0:
                continue
            problem = _inertia_problem(f.inertia, triangle=False)
            if problem is not None:
                child = next(
                    (
                        g.name
                        for g in model.frames
                        if g.type == pin.FrameType.BODY and g.parentFrame == fid
                    ),
                    f.name,
                )
                raise RobotError(
                    f"link {_q(child)} of {what} (fixed to joint "
                    f"{_q(model.names[f.parentJoint])}) has {problem}"
                )
    for i in range(1, model.njoints):
        problem = _inertia_problem(model.inertias[i])
        if problem is not None:
            raise RobotError(
                f"link {_q(names[i])} of {what} (moved by joint {_q(model.names[i])}) has {problem}"
            )


def _massless(model: pin.Model, joint: int) -> bool:
    """Whether the joint's whole subtree has zero mass and zero rotational inertia."""
    return all(
        model.inertias[j].mass == 0.0 and not np.any(model.inertias[j].inertia)
        for j in model.subtrees[joint]
    )


def check_mass_matrix(model: pin.Model, q: np.ndarray, what: str) -> None:
    """Refuse a model whose joint-space inertia matrix ``M(q)`` is not finite and positive definite.

    The controller inverts ``M0(q)`` and the simulator ``M(q)``: both must be invertible.

    Args:
        model: a Pinocchio model (:attr:`Robot.model` or :attr:`Robot.nominal`).
        q: the configuration, shape ``(nq,)``.
        what: how the message names the model (``"the nominal model"``).

    Raises:
        RobotError: ``q`` is not ``nq`` finite numbers, ``M(q)`` is empty or has a non-finite
            entry, or its smallest eigenvalue is not above ``1e-12 · max(max |M_ij|, 1)``; the
            message then names the joints that move no inertia about their axis (a joint whose
            whole subtree is massless, as a moving tool link with zero mass and inertia), if any.
    """
    with np.errstate(all="ignore"):
        try:
            q = np.asarray(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise RobotError(f"{what}: q is {_q(q)}: expected {model.nq} numbers") from exc
        if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
            raise RobotError(
                f"{what}: q has shape {q.shape}: expected {model.nq} finite numbers"
                if q.shape != (model.nq,)
                else f"{what}: q = {_vec(q)}: expected finite numbers"
            )
        M = np.array(pin.crba(model, model.createData(), q), dtype=float)
        M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
        if not np.all(np.isfinite(M)):
            raise RobotError(
                f"the mass matrix M(q) of {what} at q = {_vec(q)} is not finite: expected link "
                "masses, centres of mass and inertias of a size that can be computed with"
            )
        if not M.size:
            raise RobotError(f"{what} has no movable joints: M(q) is empty")
        smallest = float(np.linalg.eigvalsh(M)[0])
        tol = _MASS_MATRIX_RTOL * max(float(np.abs(M).max()), 1.0)
    if smallest > tol:
        return
    names = _link_names(model)
    idle = [
        i
        for i in range(1, model.njoints)
        if model.joints[i].nv == 1 and M[model.joints[i].idx_v, model.joints[i].idx_v] <= tol
    ]
    if idle:
        joints = _short(", ".join(_q(model.names[i]) for i in idle), 160)
        many = len(idle) > 1
        subject = f"joints {joints} move" if many else f"joint {joints} moves"
        carried = f"link {_q(names[idle[0]])} and the links it carries"
        if all(_massless(model, i) for i in idle):
            culprit = f"{subject} no mass ({carried} have zero mass and inertia)"
        else:
            axis = "their axes" if many else "its axis"
            culprit = f"{subject} no inertia about {axis} ({carried})"
    else:
        culprit = "its joints' motions are not independent"
    raise RobotError(
        f"the mass matrix M(q) of {what} at q = {_vec(q)} is singular (smallest eigenvalue "
        f"{smallest:.3g}): {culprit}; give every moving link a mass and a rotational inertia, "
        "or lock the joint"
    )


def moving_links(model: pin.Model) -> dict[str, int]:
    """The child link of each joint, by name, with the joint's index (whose body it is)."""
    joint_frames = {i for i, f in enumerate(model.frames) if f.type == pin.FrameType.JOINT}
    return {
        f.name: int(f.parentJoint)
        for f in model.frames
        if f.type == pin.FrameType.BODY and f.parentFrame in joint_frames
    }


def _factor(value: object, what: str, link: str | None) -> float:
    try:
        factor = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        factor = float("nan")
    if not np.isfinite(factor):
        where = f" for link {_q(link)}" if link is not None else ""
        raise PerturbationError(what, f"{what}{where} is {_q(value)}: expected a finite number")
    return factor


def _factors(
    scale: float | Mapping[str, float], links: dict[str, int], n: int, what: str
) -> np.ndarray:
    if not isinstance(scale, Mapping):
        return np.full(n + 1, _factor(scale, what, None))
    out = np.ones(n + 1)
    for name, value in scale.items():
        if name not in links:
            raise PerturbationError(
                what, f"unknown link {_q(name)}; moving links are: {', '.join(links)}"
            )
        out[links[name]] = _factor(value, what, name)
    return out


def perturbed(model: pin.Model, p: Perturbation) -> pin.Model:
    """A copy of ``model`` with every link's inertial parameters scaled as ``p`` says.

    Raises:
        PerturbationError: an unknown link, a non-finite factor, ``random`` outside [0, 1), a
            seed ``numpy`` refuses, or a factor so large that a parameter overflows. Other
            impossible results (a negative factor on a mass) are left to :func:`load_robot`.
    """
    nominal = pin.Model(model)
    if not 0.0 <= p.random < 1.0:
        raise PerturbationError("random", f"random is {_q(p.random)}: expected 0 ≤ random < 1")
    try:
        rng = np.random.default_rng(p.seed)
    except (TypeError, ValueError) as exc:
        raise PerturbationError("seed", f"seed is {_q(p.seed)}: expected an integer ≥ 0") from exc
    links = moving_links(model)
    n = model.njoints - 1
    scales = [
        _factors(s, links, n, what)
        for s, what in (
            (p.mass_scale, "mass_scale"),
            (p.com_scale, "com_scale"),
            (p.inertia_scale, "inertia_scale"),
        )
    ]
    names = _link_names(model)
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        f_m, f_c, f_i = (s[i] * (1.0 + p.random * rng.uniform(-1.0, 1.0)) for s in scales)
        with np.errstate(all="ignore"):  # an overflow gives inf: refused just below
            values = (
                ("mass_scale", "mass", np.float64(inertia.mass) * f_m),
                ("com_scale", "centre of mass", inertia.lever * f_c),
                ("inertia_scale", "rotational inertia", inertia.inertia * f_i),
            )
        for what, quantity, value in values:
            if not np.all(np.isfinite(value)):
                raise PerturbationError(
                    what,
                    f"{what} makes the {quantity} of link {_q(names[i])} overflow: expected a "
                    "smaller factor",
                )
        nominal.inertias[i] = pin.Inertia(*(float(v) if v.ndim == 0 else v for _, _, v in values))
    return nominal


def _check_same_joints(model: pin.Model, nominal: pin.Model, urdf: Path, robot: str) -> None:
    """Refuse a nominal model whose joints differ from the true one's (names, types, axes)."""
    if list(nominal.names) != list(model.names):
        raise RobotError(
            f"nominal model {_q(urdf)} has joints {_q(list(nominal.names)[1:])}, "
            f"expected those of {robot}: {_q(list(model.names)[1:])}"
        )
    for i in range(1, model.njoints):
        true, nom = model.joints[i], nominal.joints[i]

        def kind(j: pin.JointModel) -> str:
            return f"{j.shortname()} (nq = {j.nq}, nv = {j.nv})"

        if (true.shortname(), true.nq, true.nv) != (nom.shortname(), nom.nq, nom.nv):
            raise RobotError(
                f"joint {_q(model.names[i])} of the nominal model {_q(urdf)} is {kind(nom)}, "
                f"expected {kind(true)} as in {robot}"
            )
        a = getattr(true.extract(), "axis", None)
        b = getattr(nom.extract(), "axis", None)
        if a is not None and b is not None and not np.allclose(a, b, rtol=0.0, atol=1e-9):
            raise RobotError(
                f"joint {_q(model.names[i])} of the nominal model {_q(urdf)} has axis {_vec(b)}, "
                f"expected {_vec(a)} as in {robot}"
            )


def _no_joints(name: str, urdf: Path, locked: Mapping[str, float]) -> RobotError:
    why = (
        f"after locking {', '.join(_q(j) for j in locked)}"
        if locked
        else f"its URDF {_q(urdf)} has only fixed joints"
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
                f"link {_q(names[j])} of {what} (moved by joint {_q(model.names[j])}) has no "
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

    Raises:
        RobotError: file not found or unusable, bad URDF, unknown joint or frame, bad locked
            position, unsupported joint type, a floating-base robot without ``fixed_base``, no
            movable joint left, a joint of the true model that moves nothing (its link and all
            it carries without mass and inertia), impossible inertial parameters or friction
            (in either model), or a nominal model whose joints differ from the true one's
            (names, types, axes).
            :func:`check_mass_matrix` checks ``M(q)`` at a given ``q``.
    """
    urdf, package_dirs = resolve_urdf(source, base)
    raw = _build_model(urdf)
    name = raw.name or urdf.stem
    true_what = f"the true model ({_q(urdf)})"
    _check_inertias(raw, true_what, links=True)
    if locked is not None and not isinstance(locked, Mapping):
        raise RobotError(
            f"locked joints are {_q(locked)}: expected a mapping {{joint name: position}}"
        )
    names = list(raw.names)[1:]
    info = urdf_info(urdf)
    requested: dict[str, float] = {}
    for joint, value in (locked or {}).items():
        if not isinstance(joint, str) or joint not in names:
            raise JointNotFound(_short(str(joint)), name, names)
        requested[joint] = _position(joint, value)
    if locked is None:
        requested = _default_locks(raw, info)[0]
    floating = _floating_base(raw, info, urdf)
    if floating is not None and not fixed_base:
        raise RobotError(
            f"robot {name} is a floating-base robot ({floating}): ftic controls fixed-base arms; "
            "load it with fixed_base=True (robot.fixed_base: true in a scenario) to weld its base "
            "to the world"
        )
    mimic = {f: m for f, m in info.mimic.items() if f in names}
    all_locked = dict(requested)
    for follower in (n for n in names if n in mimic and n not in requested):
        position, free = _implied(follower, mimic, requested)
        all_locked[follower] = position
        if free is not None:
            why = (
                f"while {_q(free)} moves; lock {_q(free)} too to keep them consistent"
                if free in names
                else f"({_q(free)} is not a joint of {name})"
            )
            warnings.warn(
                FticWarning(
                    f"joint {_q(follower)} of {name} mimics joint {_q(free)} (a <mimic> in its "
                    f"URDF); ftic does not couple joints, so it is locked at {position:.6g} {why}"
                ),
                stacklevel=2,
            )
    model = _lock(raw, all_locked, name)
    if model.nv == 0:
        raise _no_joints(name, urdf, all_locked)
    _check_arm(model, urdf)
    if isinstance(nominal, Perturbation):
        nominal_model = perturbed(model, nominal)
        nominal_what = f"the nominal model (the true model {_q(urdf)} perturbed)"
    elif nominal is None:
        nominal_model = pin.Model(model)
        nominal_what = f"the nominal model (a copy of {_q(urdf)})"
    else:
        nominal_urdf, _ = resolve_urdf(nominal, base)
        nominal_raw = _build_model(nominal_urdf)
        nominal_what = f"the nominal model ({_q(nominal_urdf)})"
        _check_inertias(nominal_raw, nominal_what, links=True)
        nominal_model = _lock(
            nominal_raw, all_locked, nominal_raw.name or nominal_urdf.stem, present_only=True
        )
        _check_same_joints(model, nominal_model, nominal_urdf, name)
    for m, what in ((model, true_what), (nominal_model, nominal_what)):
        _check_inertias(m, what, links=False)
    _check_moves_something(model, true_what)  # the nominal's M0(q): check_mass_matrix at build
    friction = np.array(model.damping, dtype=float).copy()
    for i, value in enumerate(friction):
        if not (np.isfinite(value) and value >= 0.0):
            raise RobotError(  # every joint has nv = 1 (_check_arm): velocity i is joint i + 1
                f"joint {_q(model.names[i + 1])} of {true_what} has damping {value:.6g} "
                "N·m·s/rad: expected a finite viscous friction ≥ 0"
            )
    nominal_model.damping[:] = 0.0  # the controller does not know the friction
    if frame is None or frame == "":
        frame_id = default_frame(model)
        frame = str(model.frames[frame_id].name)
    else:
        if not isinstance(frame, str) or frame not in frame_names(model):
            raise FrameNotFound(_short(str(frame)), name, frame_names(model))
        frame_id = find_frame(model, frame, name)
        if model.frames[frame_id].parentJoint == 0:
            warnings.warn(
                FticWarning(
                    f"interaction frame {_q(frame)} of {name} is on the fixed base: a force "
                    "there moves nothing"
                ),
                stacklevel=2,
            )
    return Robot(
        name=name,
        model=model,
        nominal=nominal_model,
        friction=friction,
        frame=frame,
        frame_id=frame_id,
        urdf=urdf,
        package_dirs=package_dirs,
        locked=all_locked,
        lock_reasons={j: _lock_reason(j, mimic, {n.lower() for n in names}) for j in all_locked},
        fixed_base_welded=floating is not None,
    )


def chain_mass(robot: Robot) -> float:
    """Mass [kg] of the moving links between the base and the interaction frame, and of all
    they carry beyond it (the true model): the arm a human pushing that frame moves."""
    model = robot.model
    joint = int(model.frames[robot.frame_id].parentJoint)
    chain = set(model.supports[joint]) - {0}
    carried = {j for j in range(1, model.njoints) if joint in set(model.supports[j])}
    return float(sum(model.inertias[j].mass for j in chain | carried))


def _axis(joint: pin.JointModel, model: pin.Model, j: int) -> np.ndarray:
    kind = joint.shortname()
    for suffix, axis in (("X", (1.0, 0.0, 0.0)), ("Y", (0.0, 1.0, 0.0)), ("Z", (0.0, 0.0, 1.0))):
        if kind in (f"JointModelR{suffix}", f"JointModelP{suffix}", f"JointModelRUB{suffix}"):
            return np.array(axis)
    inner = joint.extract()
    if hasattr(inner, "axis"):
        return np.array(inner.axis, dtype=float)
    # an unaligned continuous joint does not expose its axis: read it off the joint's own
    # Jacobian column (angular part, in the joint frame)
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    column = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)[:, joint.idx_v]
    return np.array(column[3:] if "P" not in kind else column[:3], dtype=float)


def _homogeneous(placement: pin.SE3) -> np.ndarray:
    return np.array(placement.homogeneous, dtype=float)


def nominal_description(robot: Robot) -> dict[str, Any]:
    """The nominal model (:attr:`Robot.nominal`) as plain data for
    :func:`ftic.urdf_write.urdf_text`: its name, links (with their nominal inertia) and joints
    (placements, axes, types, limits), and the interaction frame as a massless link if it is
    not a body. Plain lists, floats and arrays: it pickles, so a second process can write the
    file (:class:`ftic.worker.OutputWorker`)."""
    model = robot.nominal
    true_links = _link_names(robot.model)
    root = next(
        (f.name for f in robot.model.frames if f.type == pin.FrameType.BODY and f.parentJoint == 0),
        "base_link",
    )
    link_of = {0: root}
    links: list[dict[str, Any]] = [{"name": root, "inertial": None}]
    joints: list[dict[str, Any]] = []

    def placed(placement: pin.SE3) -> dict[str, Any]:
        # yourdfpy's matrix → rpy loses digits near pitch = ±π/2 (baxter, tiago): Pinocchio's
        # conversion handles it, so origins are also written from the placements directly
        return {
            "origin": _homogeneous(placement),
            "xyz": [float(x) for x in placement.translation],
            "rpy": [float(a) for a in pin.rpy.matrixToRpy(placement.rotation)],
        }

    for j in range(1, model.njoints):
        joint = model.joints[j]
        link = true_links.get(j, str(model.names[j]))
        if link in link_of.values():
            link = f"{model.names[j]}_link"
        link_of[j] = link
        inertia = model.inertias[j]
        inertial = None
        if inertia.mass > 0.0 or np.any(inertia.inertia):
            origin = np.eye(4)
            origin[:3, 3] = np.asarray(inertia.lever, dtype=float)
            inertial = {
                "origin": origin,
                "mass": float(inertia.mass),
                "inertia": np.array(inertia.inertia, dtype=float),
            }
        links.append({"name": link, "inertial": inertial})
        i, iq = joint.idx_v, joint.idx_q
        effort, velocity = float(model.effortLimit[i]), float(model.velocityLimit[i])
        limit: dict[str, float] = {
            "effort": effort if np.isfinite(effort) and effort < 1e300 else 0.0,
            "velocity": velocity if np.isfinite(velocity) and velocity < 1e300 else 0.0,
        }
        if _is_continuous(joint):
            kind = "continuous"
        else:
            kind = "prismatic" if robot.joint_types[i] == "prismatic" else "revolute"
            limit["lower"] = float(model.lowerPositionLimit[iq])
            limit["upper"] = float(model.upperPositionLimit[iq])
        joints.append(
            {
                "name": str(model.names[j]),
                "type": kind,
                "parent": link_of[int(model.parents[j])],
                "child": link,
                "axis": _axis(joint, model, j),
                "limit": limit,
                **placed(model.jointPlacements[j]),
            }
        )
    frame = robot.model.frames[robot.frame_id]
    if robot.frame not in link_of.values():  # the interaction frame, as a massless link
        links.append({"name": robot.frame, "inertial": None})
        names = {str(n) for n in model.names}
        joint_name = next(
            n for n in (f"{robot.frame}_joint", f"{robot.frame}_fixed") if n not in names
        )
        joints.append(
            {
                "name": joint_name,
                "type": "fixed",
                "parent": link_of[int(frame.parentJoint)],
                "child": robot.frame,
                "axis": None,
                "limit": None,
                **placed(frame.placement),
            }
        )
    return {"name": robot.name, "links": links, "joints": joints}


def nominal_urdf_text(robot: Robot) -> str:
    """The URDF text of :func:`write_nominal_urdf`."""
    from .urdf_write import urdf_text

    return urdf_text(nominal_description(robot))


def write_nominal_urdf(robot: Robot, path: str | Path) -> Path:
    """Write the model the controller uses (:attr:`Robot.nominal`) as a URDF, through yourdfpy.

    The nominal model as it is: perturbed, locked joints removed (merged into their parents),
    no friction (no ``<dynamics>``), no meshes. One link per joint body, named after the true
    model's link, with the nominal inertia (mass, centre of mass, rotational inertia about it);
    the root link; joints with their placements, axes, types and limits; and the interaction
    frame as a massless link if it is not a body. Loading it back as the nominal,
    ``load_robot(source, nominal=path, locked=robot.locked)``, gives the same nominal inertias
    and dynamics (the locked joints, absent from the file, are skipped there).

    Returns:
        ``path``, written atomically.
    """
    from .files import write_atomic

    target = Path(path)
    write_atomic(target, nominal_urdf_text(robot).encode("utf-8"))
    return target
