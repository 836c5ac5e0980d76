"""The :class:`Robot` two models make, and its joints as angles (continuous joints)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ftic.robot.angles import AngleMap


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
        balanced: ``{link: (principal moments before, after)}`` [kg·m²] of the links whose
            inertia ``balance_inertia`` changed (a nominal URDF's links marked ``(nominal)``).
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
    balanced: Mapping[str, tuple[list[float], list[float]]] = field(default_factory=dict)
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
