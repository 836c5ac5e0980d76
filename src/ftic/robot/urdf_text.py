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


class DoctypeRefused(ValueError):
    """XML that declares a DOCTYPE or entities, which :func:`parse_xml` does not read."""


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
        raise DoctypeRefused(f"{what} declares a DOCTYPE or entities, which ftic does not read")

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
    """Root link, links and ``<mimic>`` tags of a URDF (an XML error gives an empty result;
    :func:`checked_urdf_info` refuses it)."""
    try:
        root = read_xml(urdf)
    except (OSError, ValueError):
        return UrdfInfo()
    return _info(root)


#: The largest size, radius, length, mesh scale or visual offset ftic draws [m]: a visual of a
#: thousand kilometres is a typo (``1e308``), and the replay stores 32-bit floats.
MAX_GEOMETRY = 1e6
#: XML 1.0 allows no C0 control character but tab, line feed and carriage return.
_C0 = re.compile(rb"[\x00-\x08\x0b\x0c\x0e-\x1f]")
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")
#: What :func:`checked_urdf_info` checks of each visual shape: attribute and how many numbers.
_SHAPES = {
    "box": (("size", 3),),
    "sphere": (("radius", 1),),
    "cylinder": (("radius", 1), ("length", 1)),
    "capsule": (("radius", 1), ("length", 1)),
    "mesh": (("scale", 3),),
}


def checked_urdf_info(urdf: Path) -> UrdfInfo:
    """:func:`urdf_info`, refusing what Pinocchio's parser accepts but ftic cannot use: a file
    that is not well-formed XML (a raw control character), a name of the robot, a link or a
    joint with a control character (it would reach a terminal, ``nominal.urdf`` and the
    replay), a visual whose size, radius, length, mesh scale or offset is not a finite number
    of at most :data:`MAX_GEOMETRY`, and ``<mimic>`` tags that give no position: a joint that
    mimics itself or a cycle of them (a leader that is no joint is refused by
    :func:`ftic.robot.loading.load_robot`). A URDF that declares a DOCTYPE or entities is
    checked for control characters only, and read as before: Pinocchio's parser alone, no
    ``<mimic>`` seen, no mesh drawn (:mod:`ftic.viz.scene` refuses it).

    Raises:
        RobotError: one line naming the URDF and what is wrong.
    """
    try:
        data = read_regular(Path(urdf), MAX_XML_BYTES)
    except OSError as exc:
        raise RobotError(f"cannot read URDF {quoted(urdf)}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise RobotError(f"cannot read URDF {quoted(urdf)}: {exc}") from None
    bad = _C0.search(data)
    if bad is not None:
        line = data.count(b"\n", 0, bad.start()) + 1
        column = bad.start() - (data.rfind(b"\n", 0, bad.start()) + 1) + 1
        raise RobotError(
            f"URDF {quoted(urdf)} has the control character U+{bad.group()[0]:04X} at line "
            f"{line}, column {column}: expected XML text (names, numbers and paths of "
            "printable characters)"
        )
    try:
        root = parse_xml(data, f"URDF {quoted(urdf)}")
    except DoctypeRefused:  # Pinocchio reads it without its entities; no mesh of it is drawn
        return UrdfInfo()
    except ValueError as exc:
        raise RobotError(str(exc)) from None
    _check_names(root, urdf)
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            _check_visual(visual, str(link.get("name")), urdf)
    info = _info(root)
    _check_mimic_cycles(info.mimic, urdf)
    return info


def _check_names(root: ET.Element, urdf: Path) -> None:
    elements = [("robot", root), *(("link", e) for e in root.findall("link"))]
    elements += [("joint", e) for e in root.findall("joint")]
    for kind, element in elements:
        name = element.get("name") or ""
        bad = _CONTROL.search(name)
        if bad is not None:
            raise RobotError(
                f"{kind} {quoted(name)} of URDF {quoted(urdf)} has the control character "
                f"U+{ord(bad.group()):04X} in its name: expected a name of printable characters"
            )


def _numbers(text: str) -> list[float] | None:
    try:
        return [float(x) for x in text.split()]
    except ValueError:
        return None


def _check_visual(visual: ET.Element, link: str, urdf: Path) -> None:
    """A visual's offset and its first shape's sizes (the one URDF parsers read): finite,
    at most :data:`MAX_GEOMETRY` (sizes ≥ 0)."""
    origin = visual.find("origin")
    checks: list[tuple[str, str, int, bool]] = []  # what, text, count, sign allowed
    if origin is not None:
        checks += [
            (f"<origin> {key}", origin.get(key) or "0 0 0", 3, True) for key in ("xyz", "rpy")
        ]
    geometry = visual.find("geometry")
    shape = next(iter(geometry), None) if geometry is not None else None
    if shape is not None:
        for key, count in _SHAPES.get(shape.tag, ()):
            default = "1 1 1" if key == "scale" else None
            text = shape.get(key, default)
            if text is not None:
                checks.append((f"<{shape.tag}> {key}", text, count, key == "scale"))
    for what, text, count, signed in checks:
        values = _numbers(text)
        ok = values is not None and len(values) == count
        ok = ok and all(abs(v) <= MAX_GEOMETRY and (signed or v >= 0) for v in values or ())
        if not ok:
            bound = f"-{MAX_GEOMETRY:g} to {MAX_GEOMETRY:g}" if signed else f"0 to {MAX_GEOMETRY:g}"
            raise RobotError(
                f"link {quoted(link)} of URDF {quoted(urdf)} has a visual {what} of "
                f"{quoted(text)}: expected {count} finite number{'s' if count > 1 else ''} "
                f"from {bound} [m]"
            )


def _check_mimic_cycles(mimic: Mapping[str, tuple[str, float, float]], urdf: Path) -> None:
    """Refuse a joint that mimics itself, and a cycle of ``<mimic>`` tags."""
    for follower in mimic:
        chain = [follower]
        while chain[-1] in mimic:
            leader = mimic[chain[-1]][0]
            if leader in chain:
                loop = chain[chain.index(leader) :]
                if len(loop) == 1:
                    why = f"joint {quoted(leader)} of URDF {quoted(urdf)} mimics itself"
                else:
                    steps = " → ".join(quoted(j) for j in [*loop, leader])
                    why = f"the <mimic> tags of URDF {quoted(urdf)} make a cycle: {steps}"
                raise RobotError(
                    f"{why} (a <mimic> tag): such joints have no position; expected each "
                    "mimic joint to follow a chain that ends at a joint without a <mimic>"
                )
            chain.append(leader)


def _info(root: ET.Element) -> UrdfInfo:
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
