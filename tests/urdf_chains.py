"""Small serial chains as URDF text, for tests that need a particular arm."""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace

import numpy as np
import pinocchio as pin


def chain_urdf(
    types: Sequence[str],
    *,
    mass: float | Sequence[float] = 1.0,
    length: float = 0.5,
    inertia: float | Sequence[float] = 0.02,
    damping: float | Sequence[float] = 0.0,
    axes: Sequence[str] | None = None,
    effort: float = 100.0,
) -> str:
    """A chain of ``len(types)`` links along x, joint ``i`` of type ``types[i]`` about
    ``axes[i]`` (default ``"0 0 1"``: a horizontal arm, gravity does no work), the centre of mass
    mid-link, and a ``tool`` frame at the tip."""
    n = len(types)
    masses = np.broadcast_to(np.asarray(mass, dtype=float), (n,))
    inertias = np.broadcast_to(np.asarray(inertia, dtype=float), (n,))
    dampings = np.broadcast_to(np.asarray(damping, dtype=float), (n,))
    axes = list(axes) if axes is not None else ["0 0 1"] * n
    parts = ['<?xml version="1.0"?>', '<robot name="chain">', '  <link name="base"/>']
    parent = "base"
    for i, kind in enumerate(types):
        offset = 0.0 if i == 0 else length
        I = inertias[i]
        parts += [
            f'  <link name="link{i}"><inertial><origin xyz="{length / 2} 0 0"/>',
            f'    <mass value="{masses[i]}"/>',
            f'    <inertia ixx="{I}" ixy="0" ixz="0" iyy="{I}" iyz="0" izz="{I}"/>',
            "  </inertial></link>",
            f'  <joint name="j{i}" type="{kind}"><parent link="{parent}"/>',
            f'    <child link="link{i}"/><origin xyz="{offset} 0 0"/><axis xyz="{axes[i]}"/>',
        ]
        if kind != "continuous":
            parts.append(f'    <limit lower="-3.14" upper="3.14" effort="{effort}" velocity="10"/>')
        else:
            parts.append(f'    <limit effort="{effort}" velocity="10"/>')
        parts += [f'    <dynamics damping="{dampings[i]}"/>', "  </joint>"]
        parent = f"link{i}"
    parts += [
        '  <link name="tool"/>',
        f'  <joint name="tool_joint" type="fixed"><parent link="{parent}"/><child link="tool"/>',
        f'    <origin xyz="{length} 0 0"/></joint>',
        "</robot>",
    ]
    return "\n".join(parts)


def model_of(urdf: str) -> pin.Model:
    """The Pinocchio model of URDF text (continuous joints become ``JointModelRUB*``)."""
    return pin.buildModelFromXML(urdf)


def plant_robot(model: pin.Model, friction: Sequence[float] | np.ndarray) -> SimpleNamespace:
    """What :class:`ftic.dynamics.Plant` and :func:`ftic.dynamics.damping_stiffness` read of a
    robot: the true model, its friction, ``nv`` and ``neutral()``."""
    return SimpleNamespace(
        model=model,
        friction=np.asarray(friction, dtype=float),
        nv=model.nv,
        nq=model.nq,
        neutral=lambda: pin.neutral(model),
    )
