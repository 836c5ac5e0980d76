"""The nominal model as plain data (:func:`nominal_description`) and as ``nominal.urdf``, and a
chain's mass."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ftic.files import write_atomic
from ftic.robot.inertia import _link_names
from ftic.robot.model import Robot, _is_continuous
from ftic.robot.urdf_write import urdf_text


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
    J = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)
    column = np.reshape(J, (6, model.nv))[:, joint.idx_v]  # nv = 1: Pinocchio gives (6,)
    return np.array(column[3:] if "P" not in kind else column[:3], dtype=float)


def _homogeneous(placement: pin.SE3) -> np.ndarray:
    return np.array(placement.homogeneous, dtype=float)


def _placed(placement: pin.SE3) -> dict[str, Any]:
    """A placement as a URDF origin: its matrix, and its ``xyz`` and ``rpy``."""
    # yourdfpy's matrix → rpy loses digits near pitch = ±π/2 (baxter, tiago): Pinocchio's
    # conversion handles it, so origins are also written from the placements directly
    return {
        "origin": _homogeneous(placement),
        "xyz": [float(x) for x in placement.translation],
        "rpy": [float(a) for a in pin.rpy.matrixToRpy(placement.rotation)],
    }


def _inertial(inertia: pin.Inertia) -> dict[str, Any] | None:
    """A body's inertia as a URDF ``<inertial>`` (``None``: a massless body)."""
    if not (inertia.mass > 0.0 or np.any(inertia.inertia)):
        return None
    origin = np.eye(4)
    origin[:3, 3] = np.asarray(inertia.lever, dtype=float)
    return {
        "origin": origin,
        "mass": float(inertia.mass),
        "inertia": np.array(inertia.inertia, dtype=float),
    }


def nominal_description(robot: Robot) -> dict[str, Any]:
    """The nominal model (:attr:`Robot.nominal`) as plain data for
    :func:`ftic.robot.urdf_write.urdf_text`: its name, links (with their nominal inertia) and joints
    (placements, axes, types, limits), and the interaction frame as a massless link if it is
    not a body. Plain lists, floats and arrays: it pickles, so a second process can write the
    file (:class:`ftic.outputs.worker.OutputWorker`)."""
    model = robot.nominal
    true_links = _link_names(robot.model)
    root = next(
        (f.name for f in robot.model.frames if f.type == pin.FrameType.BODY and f.parentJoint == 0),
        "base_link",
    )
    link_of = {0: root}
    links: list[dict[str, Any]] = [{"name": root, "inertial": None}]
    joints: list[dict[str, Any]] = []

    for j in range(1, model.njoints):
        joint = model.joints[j]
        link = true_links.get(j, str(model.names[j]))
        if link in link_of.values():
            link = f"{model.names[j]}_link"
        link_of[j] = link
        links.append({"name": link, "inertial": _inertial(model.inertias[j])})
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
                **_placed(model.jointPlacements[j]),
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
                **_placed(frame.placement),
            }
        )
    return {"name": robot.name, "links": links, "joints": joints}


def nominal_urdf_text(robot: Robot) -> str:
    """The URDF text of :func:`write_nominal_urdf`."""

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

    target = Path(path)
    write_atomic(target, nominal_urdf_text(robot).encode("utf-8"))
    return target
