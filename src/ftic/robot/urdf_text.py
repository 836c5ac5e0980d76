"""A URDF read as text: what its XML says that Pinocchio's parser drops, and what its joint
names say.

:func:`urdf_info` reads the root link, the links and the ``<mimic>`` tags; the word lists and
:func:`lock_reason` tell gripper, hand, wheel and suspension joints from their names, which
:mod:`ftic.robot` locks by default. No model is built here.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.parsers import expat

import numpy as np

from ftic.errors import RobotError
from ftic.files import quoted, read_regular


def parse_xml(data: bytes, what: str) -> ET.Element:
    """Parse XML as TinyXML (URDF) sees it: names as written, no namespace processing (an
    undeclared prefix such as ``drake:`` is part of the name, as for urdfdom).

    A DOCTYPE or an entity declaration is refused (no entity expansion, nothing external).

    Raises:
        ValueError: not well-formed, or it declares a DOCTYPE or entities.
    """
    parser = expat.ParserCreate()
    builder = ET.TreeBuilder()

    def refuse(*_: Any) -> None:
        raise ValueError(f"{what} declares a DOCTYPE or entities, which ftic does not read")

    parser.StartDoctypeDeclHandler = refuse
    parser.EntityDeclHandler = refuse
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(data, True)
        return builder.close()
    except (expat.ExpatError, AssertionError) as exc:  # TreeBuilder asserts on an empty tree
        raise ValueError(f"{what} is not well-formed XML ({exc})") from None


#: The largest URDF (or SRDF) file ftic reads [bytes].
MAX_XML_BYTES = 50 * 2**20


def read_xml(path: Path | str, what: str = "the URDF") -> ET.Element:
    """The root element of the XML file at ``path`` (at most :data:`MAX_XML_BYTES`), through
    :func:`parse_xml`.

    Raises:
        ValueError: not a regular file, too large, not well-formed, or a DOCTYPE or entities.
        OSError: it cannot be read.
    """
    return parse_xml(read_regular(Path(path), MAX_XML_BYTES), what)


@dataclass(frozen=True)
class UrdfInfo:
    """What ftic reads from a URDF's XML itself (Pinocchio's parser does not keep it).

    Attributes:
        root: the root link's name (``None`` if the XML has no single root).
        mimic: ``{follower: (leader, multiplier, offset)}`` of the ``<mimic>`` tags on moving
            joints (``follower = multiplier · leader + offset``).
        links: the link names.
    """

    root: str | None = None
    mimic: Mapping[str, tuple[str, float, float]] = field(default_factory=dict)
    links: tuple[str, ...] = ()


def _mimic_number(joint: str, tag: ET.Element, key: str, default: float) -> float:
    text = tag.get(key)
    if text is None:
        return default
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not np.isfinite(value):  # pragma: no cover - urdfdom refuses these before
        raise RobotError(
            f"joint {quoted(joint)} has a <mimic> {key} of {quoted(text)}: expected a finite number"
        )
    return value


def urdf_info(urdf: Path) -> UrdfInfo:
    """Root link, links and ``<mimic>`` tags of a URDF (an XML error gives an empty result:
    Pinocchio's parser, which runs first, reports it)."""
    try:
        root = read_xml(urdf)
    except (OSError, ValueError):
        return UrdfInfo()
    links = tuple(str(link.get("name")) for link in root.findall("link"))
    children = set()
    mimic: dict[str, tuple[str, float, float]] = {}
    for joint in root.findall("joint"):  # direct children only: <transmission> has <joint>s too
        child = joint.find("child")
        if child is not None:
            children.add(child.get("link"))
        tag = joint.find("mimic")
        name = joint.get("name")
        if tag is None or name is None or joint.get("type") in (None, "fixed"):
            continue
        leader = tag.get("joint")
        if leader:
            mimic[name] = (
                leader,
                _mimic_number(name, tag, "multiplier", 1.0),
                _mimic_number(name, tag, "offset", 0.0),
            )
    roots = [link for link in links if link not in children]
    return UrdfInfo(roots[0] if len(roots) == 1 else None, mimic, links)


def _tokens(name: str) -> set[str]:
    """The words of a name: ``jointGripper`` → {joint, gripper}; ``LHand`` → {l, hand};
    ``tool0`` → {tool, 0}."""
    spaced = re.sub(r"([a-z])([A-Z])", r"\1 \2", name)
    spaced = re.sub(r"([A-Z])([A-Z][a-z])", r"\1 \2", spaced)
    spaced = re.sub(r"([A-Za-z])(\d)", r"\1 \2", spaced)
    return {t for t in re.split(r"[^a-z0-9]+", spaced.lower()) if t}


#: Words of a joint name that make it a gripper or hand joint (locked by default).
GRIPPER_WORDS = frozenset(
    {"finger", "fingertip", "gripper", "jaw", "thumb", "pinky", "knuckle", "claw", "hand", "palm"}
)
#: Names of fingers that are also ordinary words (``middle_lumbar``): they make a joint a hand
#: joint only if the robot has the same joint name with another of them (``Left_middle_q1`` and
#: ``Left_index_q1``).
DIGIT_WORDS = frozenset({"index", "middle", "ring", "little"})
#: Words of a joint name that make it a wheel of a mobile base (locked by default).
WHEEL_WORDS = frozenset({"wheel", "caster"})
#: Words of a joint name that make it a suspension of a mobile base (locked by default):
#: ``tiago_dual``'s prismatic ``suspension_left_joint`` carries the whole robot.
SUSPENSION_WORDS = frozenset({"suspension"})
#: Words of a frame name that make it a tool frame, best first (``gripper`` only in a frame
#: name without finger words: ``left_gripper``, not ``l_gripper_l_finger``).
TOOL_WORDS = ("tcp", "tool", "eef", "ee", "effector", "endeffector", "flange", "gripper")
_TOOL_RANK = {
    "tcp": 0, "tool": 1, "eef": 2, "ee": 2, "effector": 2, "endeffector": 2, "flange": 3,
    "gripper": 4,
}  # fmt: skip
_FINGER_WORDS = (GRIPPER_WORDS | DIGIT_WORDS) - {"gripper", "hand", "palm"}


def _implied(
    joint: str, mimic: Mapping[str, tuple[str, float, float]], locked: Mapping[str, float]
) -> tuple[float, str | None]:
    """A mimic joint's position when its leader sits at its locked position, or at its neutral
    position 0 if it is free; and the free leader at the end of the chain, if any."""
    return _implied_chain(joint, mimic, locked, {joint})


def _implied_chain(
    joint: str,
    mimic: Mapping[str, tuple[str, float, float]],
    locked: Mapping[str, float],
    seen: set[str],
) -> tuple[float, str | None]:
    leader, multiplier, offset = mimic[joint]
    if leader in locked:
        return multiplier * locked[leader] + offset, None
    if leader in mimic and leader not in seen:
        seen.add(leader)
        position, free = _implied_chain(leader, mimic, locked, seen)
        return multiplier * position + offset, free
    return offset, leader


def _is_gripper(name: str, names: set[str]) -> bool:
    """Whether a joint is a gripper or hand joint (:data:`GRIPPER_WORDS`, :data:`DIGIT_WORDS`)."""
    words = _tokens(name)
    if words & GRIPPER_WORDS:
        return True
    for word in words & DIGIT_WORDS:
        for other in DIGIT_WORDS - {word}:
            if re.sub(word, other, name, flags=re.IGNORECASE).lower() in names:
                return True
    return False


def _lock_reason(name: str, mimic: Mapping[str, tuple[str, float, float]], names: set[str]) -> str:
    if name in mimic:
        return f"mimic of {mimic[name][0]}"
    if _is_gripper(name, names):
        return "gripper"
    if _tokens(name) & WHEEL_WORDS:
        return "wheel"
    if _tokens(name) & SUSPENSION_WORDS:
        return "suspension"
    return "requested"
