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
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Mapping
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


def resolve_urdf(source: str | Path, base: Path | None = None) -> tuple[Path, tuple[str, ...]]:
    """Find a URDF: a file path (relative to ``base``), else an ``example-robot-data`` name.

    Returns:
        The URDF path and the package directories for its meshes.
    """
    path = Path(source)
    if base is not None and not path.is_absolute():
        path = base / path
    if path.is_file():
        return path, (str(path.parent),)
    name = str(source)
    robots = _example_robots()
    if name in robots:
        share = example_robot_data_dir().parent
        return robots[name], (str(share),)
    hint = "a URDF file or one of example-robot-data's robots: " + ", ".join(sorted(robots))
    raise RobotError(f"robot {str(source)!r} not found: expected {hint}")


def _build_model(urdf: Path) -> pin.Model:
    try:
        return pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RobotError(f"cannot load URDF {str(urdf)!r}: {first}") from exc


def _check_arm(model: pin.Model, urdf: Path) -> None:
    for j in list(model.joints)[1:]:
        if j.nq == 1 and j.nv == 1:  # revolute or prismatic
            continue
        raise RobotError(
            f"joint {model.names[j.id]!r} of {str(urdf)!r} is {j.shortname()} (nq = {j.nq}, "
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
        if not model.existJointName(name):
            raise JointNotFound(name, robot, names)
        jid = model.getJointId(name)
        if model.joints[jid].nq != 1:
            raise RobotError(f"cannot lock joint {name!r}: only 1-DOF joints can be locked")
        q_ref[model.joints[jid].idx_q] = float(value)
        ids.append(jid)
    return pin.buildReducedModel(model, ids, q_ref)


def moving_links(model: pin.Model) -> dict[str, int]:
    """The child link of each joint, by name, with the joint's index (whose body it is)."""
    joint_frames = {i for i, f in enumerate(model.frames) if f.type == pin.FrameType.JOINT}
    return {
        f.name: int(f.parentJoint)
        for f in model.frames
        if f.type == pin.FrameType.BODY and f.parentFrame in joint_frames
    }


def _factors(
    scale: float | Mapping[str, float], links: dict[str, int], n: int, what: str
) -> np.ndarray:
    if not isinstance(scale, Mapping):
        return np.full(n + 1, float(scale))
    out = np.ones(n + 1)
    for name, value in scale.items():
        if name not in links:
            raise PerturbationError(
                what, f"unknown link {name!r}; moving links are: {', '.join(links)}"
            )
        out[links[name]] = float(value)
    return out


def perturbed(model: pin.Model, p: Perturbation) -> pin.Model:
    """A copy of ``model`` with every link's inertial parameters scaled as ``p`` says."""
    nominal = pin.Model(model)
    rng = np.random.default_rng(p.seed)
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
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        f_m, f_c, f_i = (s[i] * (1.0 + p.random * rng.uniform(-1.0, 1.0)) for s in scales)
        nominal.inertias[i] = pin.Inertia(
            inertia.mass * f_m, inertia.lever * f_c, inertia.inertia * f_i
        )
    return nominal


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
        RobotError: file not found, bad URDF, unknown joint or frame, unsupported joint type,
            or a nominal model whose joints differ from the true one's.
    """
    urdf, package_dirs = resolve_urdf(source, base)
    model = _build_model(urdf)
    name = model.name or urdf.stem
    locked = dict(locked or {})
    model = _lock(model, locked, name)
    _check_arm(model, urdf)
    if isinstance(nominal, Perturbation):
        nominal_model = perturbed(model, nominal)
    elif nominal is None:
        nominal_model = pin.Model(model)
    else:
        nominal_urdf, _ = resolve_urdf(nominal, base)
        nominal_model = _lock(_build_model(nominal_urdf), locked, nominal_urdf.stem)
        if list(nominal_model.names) != list(model.names):
            raise RobotError(
                f"nominal model {str(nominal_urdf)!r} has joints {list(nominal_model.names)[1:]}, "
                f"expected those of {name}: {list(model.names)[1:]}"
            )
    friction = np.array(model.damping, dtype=float).copy()
    nominal_model.damping[:] = 0.0  # the controller does not know the friction
    frames = [f.name for f in model.frames]
    frame = frame or frames[-1]
    if not model.existFrame(frame):
        raise FrameNotFound(frame, name, frames)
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
