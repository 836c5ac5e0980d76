"""Random serial chains run ``generic_arm``: any sane URDF chain, not only the catalogued arms.

The generator draws 3 to 24 joints of mixed types (revolute, prismatic, continuous), random axes
and link offsets, a fixed joint mid-chain, physically valid inertias (solid boxes of random
size and mass, so the triangle inequality holds) and light joint damping. Its arms are about
1 m long and 6 kg heavy whatever their number of joints, as real arms are. Each chain must pass
the same checks as the catalogued arms, and a 48-joint chain must run without diverging.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ftic.cli import main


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


def run_on(urdf: str, tmp_path: Path, name: str) -> dict:
    path = tmp_path / f"{name}.urdf"
    path.write_text(urdf)
    out = tmp_path / name
    code = main(
        [
            "run",
            "generic_arm",
            "--robot",
            str(path),
            "--out",
            str(out),
            "--no-figures",
            "--no-replay",
        ]
    )
    assert code == 0, name
    return json.loads((out / "metrics.json").read_text())


#: Random chains on which generic_arm does not yet meet every check (measured; strict).
CHAIN_GAPS: dict[tuple[int, int], str] = {}


@pytest.mark.parametrize(
    ("n", "seed"),
    [
        pytest.param(n, seed, marks=pytest.mark.xfail(strict=True, reason=CHAIN_GAPS[n, seed]))
        if (n, seed) in CHAIN_GAPS
        else (n, seed)
        for n, seed in [
            (3, 0),
            (3, 1),
            (3, 2),
            (5, 1),
            (7, 0),
            (7, 1),
            (7, 2),
            (12, 2),
            (12, 3),
            (12, 4),
            (12, 0),
            (24, 0),
            (24, 1),
            (24, 4),
        ]
    ],
)
def test_random_chain_runs_all_modes(n: int, seed: int, tmp_path: Path) -> None:
    segments = run_on(random_chain(n, seed), tmp_path, f"chain{n}")["segments"]
    assert [s["mode"] for s in segments] == ["AIM", "PIM", "SSM", "AIM", "SSM"]
    assert segments[-1]["forced"]
    assert segments[1]["final_error"] < 1e-3, segments[1]
    assert segments[2]["final_error"] < 1e-3 and segments[4]["final_error"] < 1e-3
    inside = max(s["max_torque_step"] for s in segments)
    assert all(s["switch_torque_step"] <= inside + 1e-12 for s in segments[1:])
    assert all(max(s["position_excursion"]) == 0.0 for s in segments)


def test_a_48_joint_chain_runs(tmp_path: Path) -> None:
    segments = run_on(random_chain(48, 5), tmp_path, "chain48")["segments"]
    assert len(segments) == 5
    assert all(np.isfinite(s["final_error"]) for s in segments)
    # and converges: with its damping compensated implicitly the paper's gains hold it
    assert segments[1]["final_error"] < 1e-3
    assert segments[2]["final_error"] < 1e-3 and segments[4]["final_error"] < 1e-3
