"""Serial chains as URDF text: small ones for tests that need a particular arm, and random ones
(:func:`random_chain`) for the tests and benchmarks that need any arm; and the push scenario
that tests of an arm's response run on it (:func:`push_scenario`)."""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
import pinocchio as pin

#: The largest final ``e_im`` an AIM segment may end with (the catalogue's arms end below 0.2;
#: a 5-link pendulum that never converged, 1.6).
AIM_E_IM = 0.3


def check_aim(segments: list[dict], final: Sequence[float] | None = None) -> None:
    """Every AIM segment of a run's ``metrics.json`` segments converges: its ``‖r‖∞`` settles
    below the tolerance within the segment, and its final ``e_im`` is below :data:`AIM_E_IM`
    (a check of ``tests/test_any_arm.py`` and ``tests/test_random_chains.py``). ``final``: each
    AIM's final ``e_im`` to check instead of ``metrics.json``'s (:func:`final_e_im`)."""
    aims = [s for s in segments if s["mode"] == "AIM"]
    finals = [s["final_error"] for s in aims] if final is None else list(final)
    assert len(finals) == len(aims)
    for aim, value in zip(aims, finals, strict=True):
        assert aim["convergence_time"] is not None, aim
        assert value < AIM_E_IM, (value, aim)


def final_e_im(segments: list[dict], log: dict, M_d: np.ndarray) -> list[float]:
    """Each AIM segment's ``‖e_im,j / M_d,jj‖∞`` at its last tick, from the run's log: the
    impedance error in the paper's units (``M_d = 1``). ``e_im = M_d(q̈_d − q̈) + B_d(…) + K_d(…)
    − τ_h`` grows with the impedance: on a joint whose impedance the robot's tuning scales by
    ``s`` (PR2's torso lift, 26) the relays' chatter in ``q̈`` gives ``s`` times the error."""
    t = log["t"]
    out = []
    for aim in (s for s in segments if s["mode"] == "AIM"):
        last = int(np.searchsorted(t, aim["end"] - 1e-9)) - 1
        out.append(float(np.max(np.abs(log["e_im"][last] / M_d))))
    return out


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
    """What :class:`ftic.sim.plant.Plant` and :func:`ftic.sim.plant.damping_stiffness` read of a
    robot: the true model, its friction, ``nv`` and ``neutral()``."""
    return SimpleNamespace(
        model=model,
        friction=np.asarray(friction, dtype=float),
        nv=model.nv,
        nq=model.nq,
        neutral=lambda: pin.neutral(model),
    )


def random_chain(n: int, seed: int) -> str:
    """URDF text of a random serial chain of ``n`` moving joints (and one fixed joint)."""
    rng = np.random.default_rng(seed)
    kinds = rng.choice(["revolute", "revolute", "prismatic", "continuous"], size=n)
    kinds[0] = "revolute"
    fixed_at = n // 2
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}_{seed}">', '  <link name="base"/>']
    parent = "base"
    for i in range(n):
        # an arm of about 1 m and 6 kg whatever n, heavier near the base
        length = rng.uniform(0.5, 1.5) / n
        dims = rng.uniform(0.02, 0.06, size=3) + np.array([length, 0, 0])
        mass = rng.uniform(0.5, 1.5) * 6.0 / n * (1.6 - 1.2 * i / n)
        ixx, iyy, izz = (
            mass / 12 * (dims[1] ** 2 + dims[2] ** 2),
            mass / 12 * (dims[0] ** 2 + dims[2] ** 2),
            mass / 12 * (dims[0] ** 2 + dims[1] ** 2),
        )
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        offset = rng.normal(size=3) * 0.1 * length + np.array([0.0, 0.0, length])
        link = f"link{i}"
        parts += [
            f'  <link name="{link}"><inertial><origin xyz="0 0 {length / 2:.6f}"/>',
            f'    <mass value="{mass:.6f}"/>',
            f'    <inertia ixx="{ixx:.8f}" ixy="0" ixz="0" iyy="{iyy:.8f}" iyz="0"'
            f' izz="{izz:.8f}"/>',
            "  </inertial></link>",
            f'  <joint name="j{i}" type="{kinds[i]}"><parent link="{parent}"/>',
            f'    <child link="{link}"/>',
            f'    <origin xyz="{offset[0]:.6f} {offset[1]:.6f} {offset[2]:.6f}"/>',
            f'    <axis xyz="{axis[0]:.6f} {axis[1]:.6f} {axis[2]:.6f}"/>',
        ]
        if kinds[i] == "prismatic":
            parts.append('    <limit lower="-0.2" upper="0.2" effort="500" velocity="2"/>')
        elif kinds[i] == "revolute":
            parts.append('    <limit lower="-2.5" upper="2.5" effort="300" velocity="5"/>')
        else:
            parts.append('    <limit effort="300" velocity="5"/>')
        parts += [f'    <dynamics damping="{rng.uniform(0.0, 0.5):.4f}"/>', "  </joint>"]
        parent = link
        if i == fixed_at:  # a fixed joint mid-chain: a bracket between two links
            parts += [
                '  <link name="bracket"><inertial><mass value="0.2"/>',
                '    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>',
                "  </inertial></link>",
                f'  <joint name="bracket_joint" type="fixed"><parent link="{parent}"/>',
                '    <child link="bracket"/><origin xyz="0 0 0.05" rpy="0.3 0 0.2"/></joint>',
            ]
            parent = "bracket"
    parts += [
        '  <link name="tool"/>',
        f'  <joint name="tool_joint" type="fixed"><parent link="{parent}"/>',
        '    <child link="tool"/><origin xyz="0 0 0.1"/></joint>',
        "</robot>",
    ]
    return "\n".join(parts)


def drake_gripper_urdf(leader: str = "jaw_a", follower: str = "jaw_b") -> str:
    """A 3-joint arm (:func:`chain_urdf`) with Drake's undeclared ``drake:`` prefix on an element
    and an attribute, and two prismatic fingers, ``follower = leader + 0.01`` by a ``<mimic>``."""
    finger = (
        '  <link name="{link}"><inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0"'
        ' ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>\n'
        '  <joint name="{joint}" type="prismatic"><parent link="link2"/><child link="{link}"/>'
        '<origin xyz="0.5 0 0"/><axis xyz="0 {sign}1 0"/>'
        '<limit lower="0" upper="0.04" effort="20" velocity="0.2"/>{mimic}</joint>\n'
    )
    text = chain_urdf(["revolute"] * 3, axes=["0 0 1", "0 1 0", "0 1 0"])
    text = text.replace(
        '<robot name="chain">',
        '<robot name="chain">\n  <drake:collision_filter_group name="g">'
        '<drake:member link="link0"/></drake:collision_filter_group>',
    )
    text = text.replace('damping="0.0"/>', 'damping="0.0" drake:acceleration="1.0"/>', 1)
    mimic = f'<mimic joint="{leader}" multiplier="1" offset="0.01"/>'
    fingers = finger.format(link="finger_a", joint=leader, sign="", mimic="") + finger.format(
        link="finger_b", joint=follower, sign="-", mimic=mimic
    )
    return text.replace("</robot>", fingers + "</robot>")


def wide_chain(n: int, seed: int, *, fixed_every: int = 5) -> str:
    """URDF text of a random serial chain from a wider family than :func:`random_chain`'s, as
    another generator draws them: cylinders 8–20 cm long and 0.15–1.5 kg, lighter towards the
    tip; every third joint about a random axis, the others alternating z, y, x, so that the
    z joints spin their link about its own axis (a rotor inertia of about 1e-5 kg·m²); revolute
    joints within ±2.5 rad, damping 0.05, effort limits 1000; a fixed joint (a bracket) every
    ``fixed_every`` joints."""
    rng = np.random.default_rng(seed)
    parts = ['<?xml version="1.0"?>', f'<robot name="wide{n}_{seed}">', '  <link name="base"/>']
    parent, cycle = "base", ("0 0 1", "0 1 0", "1 0 0")
    offset = 0.0
    for i in range(n):
        length = rng.uniform(0.08, 0.20)
        radius = rng.uniform(0.005, 0.01)
        mass = rng.uniform(0.15, 1.5) * (1.0 - 0.8 * i / n)  # lighter towards the tip
        if i % 3 == 2:
            v = rng.normal(size=3)
            axis = " ".join(f"{x:.6f}" for x in v / np.linalg.norm(v))
        else:
            axis = cycle[i % 3]
        ixx = mass * (3 * radius**2 + length**2) / 12
        izz = mass * radius**2 / 2
        parts += [
            f'  <link name="link{i}"><inertial><origin xyz="0 0 {length / 2:.6f}"/>',
            f'    <mass value="{mass:.6f}"/>',
            f'    <inertia ixx="{ixx:.8g}" ixy="0" ixz="0" iyy="{ixx:.8g}" iyz="0"'
            f' izz="{izz:.8g}"/>',
            "  </inertial></link>",
            f'  <joint name="j{i}" type="revolute"><parent link="{parent}"/>',
            f'    <child link="link{i}"/><origin xyz="0 0 {offset:.6f}"/><axis xyz="{axis}"/>',
            '    <limit lower="-2.5" upper="2.5" effort="1000" velocity="5"/>',
            '    <dynamics damping="0.05"/>',
            "  </joint>",
        ]
        parent, offset = f"link{i}", length
        if fixed_every and i % fixed_every == fixed_every - 1 and i < n - 1:
            parts += [
                f'  <link name="bracket{i}"><inertial><mass value="0.05"/>',
                '    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/>',
                "  </inertial></link>",
                f'  <joint name="bracket{i}_joint" type="fixed"><parent link="{parent}"/>',
                f'    <child link="bracket{i}"/><origin xyz="0 0 {length:.6f}" rpy="0 0.4 0"/>',
                "  </joint>",
            ]
            parent, offset = f"bracket{i}", 0.0
    parts += [
        '  <link name="tool"/>',
        f'  <joint name="tool_joint" type="fixed"><parent link="{parent}"/>',
        f'    <child link="tool"/><origin xyz="0 0 {offset:.6f}"/></joint>',
        "</robot>",
    ]
    return "\n".join(parts)


def wrist_chain_urdf(mass: float = 8.0) -> str:
    """A 5-joint arm whose wrist is singular at home, as KR210's: base yaw, shoulder and elbow
    pitch (the elbow within 0.5–2.5 rad, so its mid-range home is bent), a roll ``j3`` about the
    forearm's own axis and a wrist pitch ``j4`` (home 0) with the tool on the forearm's axis
    (:func:`chain_urdf`'s links, 0.5 m along x). At home the roll's axis passes through the tool,
    so ``‖J_j3‖ = 0`` there; bending the wrist by ``θ`` gives it ``0.5·|sin θ|`` m of reach."""
    text = chain_urdf(
        ["revolute"] * 5,
        axes=["0 0 1", "0 1 0", "0 1 0", "1 0 0", "0 1 0"],
        mass=mass,
        inertia=0.05,
        effort=5000.0,
    )
    limit = '<limit lower="-3.14" upper="3.14" effort="5000.0" velocity="10"/>'
    head, sep, tail = text.partition('<joint name="j2"')
    return (
        head
        + sep
        + tail.replace(limit, limit.replace('"-3.14"', '"0.5"').replace('"3.14"', '"2.5"'), 1)
    )


def push_scenario(
    robot: str, convention: str, force: list[float], end: float = 1.5
) -> dict[str, Any]:
    """AIM about the robot's home under a constant push ``force`` (3-D, or a 6-D wrench) in the
    interaction frame, robot-relative tuning, no stop: a scenario as a dict."""
    return {
        "name": f"push_{convention}",
        "robot": {"urdf": robot},
        "controller": {"convention": convention, "tuning": "robot", "R": float("inf")},
        "timeline": [
            {
                "mode": "aim",
                "start": 0.0,
                "end": end,
                "reference": {"around_home": 0.0},
                "force": {"weight": force},
            }
        ],
        "initial": {"q": "home"},
    }
