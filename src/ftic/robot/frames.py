"""The frames of a loaded arm: a name resolved by frame type (:func:`find_frame`), and the
default interaction frame (:func:`default_frame`): a tool frame, else the tip of the longest
chain, pushed off the last joint's axis where it sits on it (:func:`far_end_frame`), never the
base.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin

from ftic.errors import FrameNotFound, FticWarning
from ftic.files import abridged, quoted
from ftic.robot.urdf_text import _FINGER_WORDS, _TOOL_RANK, _tokens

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
        raise FrameNotFound(abridged(str(name)), robot or model.name, frame_names(model))
    return min(ids, key=lambda i: (_frame_rank(model.frames[i]), i))


def frame_names(model: pin.Model) -> list[str]:
    """The model's frame names, each once, in model order."""
    return list(dict.fromkeys(f.name for f in model.frames))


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


def _movable_frames(model: pin.Model) -> list[int]:
    """The link and operational frames some joint moves."""
    return [
        i
        for i, f in enumerate(model.frames)
        if f.parentJoint != 0 and f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    ]


def _tool_frame(model: pin.Model) -> int | None:
    """Rule 1 of :func:`default_frame`: the best tool frame, ``None`` where there is none."""
    depth = _joint_depths(model)
    frames = list(model.frames)
    tools = []
    for i in _movable_frames(model):
        rank = _tool_rank(frames[i].name)
        if rank is not None:
            reach = float(np.linalg.norm(frames[i].placement.translation))
            tools.append((-depth[frames[i].parentJoint], rank, -reach, i))
    return min(tools)[3] if tools else None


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
    tool = _tool_frame(model)
    if tool is not None:
        return tool
    depth = _joint_depths(model)
    frames = list(model.frames)
    movable = _movable_frames(model)
    tip = min(range(1, model.njoints), key=lambda j: (-depth[j], j))
    bodies = [i for i in movable if frames[i].parentJoint == tip]
    if bodies:
        return max(bodies)
    return max(i for i, f in enumerate(frames) if f.parentJoint == tip)  # pragma: no cover


#: The suffix of the frame :func:`far_end_frame` adds.
FAR_END = "_far_end"


def _far_end(model: pin.Model, frame_id: int) -> pin.Frame | None:
    """The frame at the far end of the inertia of ``frame_id``'s link (twice its centre of mass
    from the joint: a uniform link's end), where the link frame sits on its revolute joint's
    axis (a push there cannot turn the joint) and that end does not; else ``None``."""
    frame = model.frames[frame_id]
    joint = frame.parentJoint
    data = model.createData()
    J = pin.computeJointJacobian(model, data, pin.neutral(model), joint)  # in the joint's frame
    J = np.reshape(J, (6, model.nv))  # (6,) where nv = 1
    idx = model.joints[joint].idx_v
    v, w = J[:3, idx], J[3:, idx]
    if np.linalg.norm(w) < 1e-12 or np.linalg.norm(v) > 1e-12:
        return None  # a prismatic joint, or an axis off the joint's origin: any point moves

    def off_axis(p: np.ndarray) -> float:
        return float(np.linalg.norm(np.cross(w / np.linalg.norm(w), p)))

    end = 2.0 * np.asarray(model.inertias[joint].lever, dtype=float)
    if off_axis(frame.placement.translation) > 1e-9 or off_axis(end) < 1e-6:
        return None
    name = f"{frame.name}{FAR_END}"
    if model.existFrame(name):
        return None
    return pin.Frame(name, joint, frame_id, pin.SE3(np.eye(3), end), pin.FrameType.OP_FRAME)


def far_end_frame(model: pin.Model) -> int:
    """:func:`default_frame`, but where it is a chain's tip (no tool frame) whose link frame
    sits on its revolute joint's axis, an operational frame ``<link>_far_end`` added to
    ``model`` at the far end of the link's inertia (:func:`_far_end`): a push at the joint's
    origin never turns the last joint. Its index."""
    frame_id = default_frame(model)
    if _tool_frame(model) is not None:
        return frame_id
    far = _far_end(model, frame_id)
    return frame_id if far is None else model.addFrame(far)


def interaction_frame(model: pin.Model, frame: str | None, name: str) -> tuple[str, int]:
    """The interaction frame's name and index: ``frame``, or :func:`far_end_frame` (also for
    the ``<link>_far_end`` it names, which a rerun's ``scenario.yaml`` gives)."""
    if frame is None or frame == "":
        frame_id = far_end_frame(model)
        return str(model.frames[frame_id].name), frame_id
    if isinstance(frame, str) and frame.endswith(FAR_END) and frame not in frame_names(model):
        tip = default_frame(model)
        if _tool_frame(model) is None and f"{model.frames[tip].name}{FAR_END}" == frame:
            frame_id = far_end_frame(model)
            if model.frames[frame_id].name == frame:
                return frame, frame_id
    if not isinstance(frame, str) or frame not in frame_names(model):
        raise FrameNotFound(abridged(str(frame)), name, frame_names(model))
    frame_id = find_frame(model, frame, name)
    if model.frames[frame_id].parentJoint == 0:
        warnings.warn(
            FticWarning(
                f"interaction frame {quoted(frame)} of {name} is on the fixed base: a force "
                "there moves nothing"
            ),
            stacklevel=3,
        )
    return frame, frame_id
