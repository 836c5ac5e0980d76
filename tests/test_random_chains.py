"""Random serial chains run ``generic_arm``: any sane URDF chain, not only the catalogued arms.

The generator draws 3 to 24 joints of mixed types (revolute, prismatic, continuous), random axes
and link offsets, a fixed joint mid-chain, physically valid inertias (solid boxes of random
size and mass, so the triangle inequality holds) and light joint damping. Its arms are about
1 m long and 6 kg heavy whatever their number of joints, as real arms are. Each chain must pass
the same checks as the catalogued arms, and a 48-joint chain must run without diverging.
Chains of a wider family (:func:`urdf_chains.wide_chain`: spinning joints, light tips, 3 to 48
joints) must pass them too; those that do not yet are listed with what fails.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ftic.cli import main
from urdf_chains import check_aim, random_chain, wide_chain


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
CHAIN_GAPS: dict[tuple[int, int], str] = {
    (12, 3): "the first AIM (0-3 s) never converges: ‖r‖∞ above 1e-3 at its end, e_im 0.247",
    (24, 1): "the first AIM (0-3 s) never converges: ‖r‖∞ above 1e-3 at its end, e_im 0.426",
}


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
    check_all(run_on(random_chain(n, seed), tmp_path, f"chain{n}")["segments"])


def check_all(segments: list[dict]) -> None:
    """Every check of ``tests/test_any_arm.py`` on a run's segments."""
    assert [s["mode"] for s in segments] == ["AIM", "PIM", "SSM", "AIM", "SSM"]
    assert segments[-1]["forced"]
    assert segments[1]["final_error"] < 1e-3, segments[1]
    assert segments[2]["final_error"] < 1e-3 and segments[4]["final_error"] < 1e-3
    inside = max(s["max_torque_step"] for s in segments)
    assert all(s["switch_torque_step"] <= inside + 1e-12 for s in segments[1:])
    assert all(max(s["position_excursion"]) == 0.0 for s in segments)
    check_aim(segments)


#: Chains of the wider family (:func:`urdf_chains.wide_chain`) on which generic_arm does not yet
#: meet every check (measured; strict). What was measured (issue 23):
#:
#: * the model error, not the gains' fit to g: with ``robot.nominal.perturbation.random=0`` wide
#:   12/0 passes every check (AIM ends with ‖r‖∞ 6e-6, e_im 0.004–0.013). With the 10 % error
#:   the lumped disturbance on its light joints (``(M0⁻¹)_jj`` 1e4–3e4: j0, j6, j11) reaches
#:   ``|d|`` 221 rad/s² and ``|ḋ|`` 5e3 rad/s³ in the first AIM, against ``l3 = 8``; ``r``
#:   drifts (no sign change over AIM's last 0.5 s) while the effort used stays below 1.7 %;
#: * the input gain is not it: ``g = (M⁻¹M0)_jj`` is 0.84–1.14 and the eigenvalues of ``M⁻¹M0``
#:   0.94–1.12. The off-diagonal row sums of ``M⁻¹M0 − I`` reach 8 on the failing joints (4.6 on
#:   random 12/3's j10, 3.9 on wide 6/1's j5), but 14–18 on random 24/0, 24/1, 24/4 and 48/5,
#:   which pass: no refusal can be drawn from them;
#: * gains do not fix it: AIM's ``l3`` ×10 to ×250 (with ``l1``, ``l4`` raised) brings ‖r‖∞ at
#:   its end to 2e-3–5e-3 but e_im to 0.66–6.2 (the relays' chatter in ``q̈``); ``l1``, ``l2``,
#:   ``l4`` ×10 or ``k = 1`` alone, or a home bent by 0.4 rad, do not either (the bent home
#:   fixes random 12/3 but makes wide 24/0 diverge at 0.92 s);
#: * wide 48/0: the first tick saturates 15 joints with ``r = 0``: the admittance's own
#:   acceleration ``M_d⁻¹τ_h``, on all 48 joints at once, needs ``M0·M_d⁻¹·Jᵀf`` up to 19 times
#:   the effort margin over gravity for a push of ``PUSH_HELD`` units (baxter and tiago, which
#:   pass, 5.8; wide 24/0 1.3).
WIDE_GAPS: dict[tuple[int, int], str] = {
    (6, 1): "PIM ends with e_p 1.26e-3, above 1e-3",
    (12, 0): "neither AIM converges: ‖r‖∞ above 1e-3 at their ends, e_im 3.18 and 0.165",
    (24, 0): "neither AIM converges: ‖r‖∞ above 1e-3 at their ends, e_im 13.6 and 0.91",
    (48, 0): "every joint saturates from the first ticks (the commanded M0·a, not gravity: |G| "
    "at home is 317 of 1000 N·m) and the run diverges at 3 ms",
}


@pytest.mark.parametrize(
    ("n", "seed"),
    [
        pytest.param(n, seed, marks=pytest.mark.xfail(strict=True, reason=WIDE_GAPS[n, seed]))
        if (n, seed) in WIDE_GAPS
        else (n, seed)
        for n, seed in [(3, 0), (6, 0), (6, 1), (12, 0), (24, 0), (48, 0)]
    ],
)
def test_a_chain_of_the_wider_family_runs_all_modes(n: int, seed: int, tmp_path: Path) -> None:
    """Random axes, joints spinning their own light link, fixed brackets, light tips, damping
    0.05, effort limits 1000: another generator's chains, as the any-arm issue drew them."""
    check_all(run_on(wide_chain(n, seed), tmp_path, f"wide{n}")["segments"])


def test_a_48_joint_chain_runs(tmp_path: Path) -> None:
    segments = run_on(random_chain(48, 5), tmp_path, "chain48")["segments"]
    assert len(segments) == 5
    assert all(np.isfinite(s["final_error"]) for s in segments)
    # and converges: with its damping compensated implicitly the paper's gains hold it
    assert segments[1]["final_error"] < 1e-3
    assert segments[2]["final_error"] < 1e-3 and segments[4]["final_error"] < 1e-3
