"""Loading an arm into Pinocchio: the true model, the nominal model, frames and joints.

A :class:`Robot` holds two models of one arm:

* ``model``: the **true** plant, used only by the simulator. Its viscous friction ``F q̇``
  (eq. (1)) comes from the URDF's ``<dynamics damping=…>`` and is kept in :attr:`Robot.friction`,
  since Pinocchio's ABA ignores it.
* ``nominal``: what the controller believes (``M0, C0, G0`` of eq. (2)). Either a second URDF
  (the paper's Section 4 model) or the true model with a :class:`Perturbation`.

Sources are a URDF path or the name of a robot shipped by ``example-robot-data`` (``panda``,
``ur5``, …; see :func:`example_robot_names`). Joints can be locked at a fixed position (gripper
fingers), which removes them from both models.

Loading refuses, with a one-line :class:`~ftic.errors.RobotError`, anything the simulator or the
controller could not use: a path that is not a regular URDF file of at most 50 MB, a URDF the parser
rejects or only half reads (its ``Error:`` lines are captured and folded into the message instead of
reaching the console), impossible inertial parameters (negative or non-finite masses, rotational
inertias that are not positive semidefinite or break the triangle inequality, negative friction),
a robot with no movable joints, and a nominal model whose joints differ from the true one's.
:func:`check_mass_matrix` checks ``M(q)`` at a given configuration (a joint that moves no mass
makes it singular).
"""

from __future__ import annotations

import contextlib
import errno
import importlib.metadata
import os
import reprlib
import stat
import sys
import tempfile
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import FrameNotFound, JointNotFound, PerturbationError, RobotError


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

    Attributes:
        name: the model's name.
        model: true model (the simulated plant).
        nominal: nominal model (the controller's), same joints as ``model``.
        friction: viscous friction coefficients ``diag(F)`` of eq. (1), shape ``(nv,)`` [N·m·s/rad].
        frame: name of the interaction frame, where the human force acts.
        frame_id: its index in ``model.frames``.
        urdf: path of the true model's URDF.
        package_dirs: where ``package://`` mesh paths resolve.
        locked: joints removed from the models, with the position they are locked at.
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
        """The zero configuration."""
        return pin.neutral(self.model)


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


@cache
def _example_robots() -> dict[str, Path]:
    robots = example_robot_data_dir() / "robots"
    return {p.stem: p for p in sorted(robots.glob("*_description/urdf/*.urdf"))}


def example_robot_names() -> list[str]:
    """Names of the URDFs shipped by ``example-robot-data`` (file stems: ``panda``, ``ur5``…)."""
    return sorted(_example_robots())


MAX_URDF_BYTES = 50 * 2**20
"""The largest URDF file :func:`load_robot` parses [bytes]."""

_INERTIA_RTOL = 1e-4  # tolerance on principal moments, relative to their sum (rounded URDFs)
_MASS_MATRIX_RTOL = 1e-12  # smallest eigenvalue of M(q) accepted, relative to max |M_ij| (or 1)
_CAPTURE_LIMIT = 64 * 1024  # bytes of the URDF parser's console output that are read back

_repr = reprlib.Repr()
_repr.maxstring = 80
_repr.maxother = 80
_repr.maxlist = 8


def _q(value: object) -> str:
    """A user-supplied value quoted for a message, ``repr``-style, shortened to ~80 characters."""
    return _repr.repr(str(value) if isinstance(value, Path) else value)


def _short(text: str, limit: int = 80) -> str:
    """``text`` cut in the middle to ``limit`` characters (for names an error quotes itself)."""
    if len(text) <= limit:
        return text
    keep = (limit - 3) // 2
    return text[:keep] + "..." + text[len(text) - keep :]


def _hint() -> str:
    robots = _example_robots()
    return "expected a URDF file or one of example-robot-data's robots: " + ", ".join(
        sorted(robots)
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


def resolve_urdf(source: str | Path, base: Path | None = None) -> tuple[Path, tuple[str, ...]]:
    """Find a URDF: a file path (relative to ``base``), else an ``example-robot-data`` name.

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
    robots = _example_robots()
    if name in robots:
        share = example_robot_data_dir().parent
        return robots[name], (str(share),)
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


def _check_arm(model: pin.Model, urdf: Path) -> None:
    for j in list(model.joints)[1:]:
        if j.nq == 1 and j.nv == 1:  # revolute or prismatic
            continue
        raise RobotError(
            f"joint {_q(model.names[j.id])} of {_q(urdf)} is {j.shortname()} (nq = {j.nq}, "
            f"nv = {j.nv}): ftic supports revolute and prismatic joints for now "
            "(continuous joints, nq ≠ nv, are planned)"
        )


def _lock(model: pin.Model, locked: Mapping[str, float], robot: str) -> pin.Model:
    if not locked:
        return model
    names = list(model.names)[1:]
    q_ref = pin.neutral(model)
    ids = []
    for name, value in locked.items():
        if not isinstance(name, str) or name not in names:
            raise JointNotFound(_short(str(name)), robot, names)
        jid = model.getJointId(name)
        if model.joints[jid].nq != 1:
            raise RobotError(f"cannot lock joint {_q(name)}: only 1-DOF joints can be locked")
        try:
            position = float("nan") if isinstance(value, bool) else float(value)
        except (TypeError, ValueError, OverflowError):
            position = float("nan")
        if not np.isfinite(position):
            raise RobotError(
                f"cannot lock joint {_q(name)} at {_q(value)}: expected a finite position "
                "[rad or m]"
            )
        q_ref[model.joints[jid].idx_q] = position
        ids.append(jid)
    return pin.buildReducedModel(model, ids, q_ref)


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
        tol = _INERTIA_RTOL * float(np.abs(moments).sum()) + 1e-300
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


def load_robot(
    source: str | Path,
    *,
    nominal: str | Path | Perturbation | None = None,
    frame: str | None = None,
    locked: Mapping[str, float] | None = None,
    base: Path | None = None,
) -> Robot:
    """Load an arm as a true model and a nominal model.

    Args:
        source: URDF path, or an ``example-robot-data`` robot name.
        nominal: a second URDF (same joints), a :class:`Perturbation` of the true model, or
            ``None`` for an exact (friction-free) copy of it.
        frame: interaction frame where the human force acts (default: the last frame).
        locked: joints to remove, with their fixed position [rad or m].
        base: folder that relative paths are relative to.

    Raises:
        RobotError: file not found or unusable, bad URDF, unknown joint or frame, bad locked
            position, unsupported joint type, no movable joint left, impossible inertial
            parameters or friction (in either model), or a nominal model whose joints differ from
            the true one's (names, types, axes). A joint that moves no mass is a valid body
            here; :func:`check_mass_matrix` refuses the singular ``M(q)`` it gives.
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
    locked = dict(locked or {})
    model = _lock(raw, locked, name)
    if model.nv == 0:
        raise _no_joints(name, urdf, locked)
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
        nominal_model = _lock(nominal_raw, locked, nominal_raw.name or nominal_urdf.stem)
        _check_same_joints(model, nominal_model, nominal_urdf, name)
    for m, what in ((model, true_what), (nominal_model, nominal_what)):
        _check_inertias(m, what, links=False)
    friction = np.array(model.damping, dtype=float).copy()
    for i, value in enumerate(friction):
        if not (np.isfinite(value) and value >= 0.0):
            raise RobotError(  # every joint has nv = 1 (_check_arm): velocity i is joint i + 1
                f"joint {_q(model.names[i + 1])} of {true_what} has damping {value:.6g} "
                "N·m·s/rad: expected a finite viscous friction ≥ 0"
            )
    nominal_model.damping[:] = 0.0  # the controller does not know the friction
    frames = [f.name for f in model.frames]
    frame = frames[-1] if frame is None or frame == "" else frame
    if not isinstance(frame, str) or frame not in frames:
        raise FrameNotFound(_short(str(frame)), name, frames)
    return Robot(
        name=name,
        model=model,
        nominal=nominal_model,
        friction=friction,
        frame=frame,
        frame_id=int(model.getFrameId(frame)),
        urdf=urdf,
        package_dirs=package_dirs,
        locked=locked,
    )
