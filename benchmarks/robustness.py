"""The robustness study's table. Run:
``ftic sweep paper_robustness && python benchmarks/robustness.py results/paper_robustness``.

Reads a ``results.csv`` of ``sweeps/paper_robustness.yaml`` and prints, per bin of the
perturbation size ``robot.nominal.perturbation.random`` (0-10 %, …, 30-40 %), the points, how
many ran to the end (status ``ok``), how many meet the paper's claims as the README states them
at each segment's last tick (AIM ``e_im`` < 0.05, PIM ``e_p`` < 1e-4 rad, SSM ``|q̇|`` < 1e-4
rad/s), and the median / 90th percentile / maximum of each segment's final error and of the
PIM and SSM convergence times (``‖r‖∞`` below 1e-3).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

SIZE = "robot.nominal.perturbation.random"
BINS = [(0.0, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.4)]
#: column, label, the claim's bound (None: not a claim)
COLUMNS = [
    ("aim.final_error", "AIM e_im", 0.05),
    ("pim.final_error", "PIM e_p [rad]", 1e-4),
    ("ssm.final_error", "SSM |q̇| [rad/s]", 1e-4),
    ("pim.convergence_time", "PIM t_conv [s]", None),
    ("ssm.convergence_time", "SSM t_conv [s]", None),
]


def meets(row: dict[str, str]) -> bool:
    return row["status"] == "ok" and all(
        row[c] != "" and float(row[c]) < bound for c, _, bound in COLUMNS if bound is not None
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="the sweep's output folder")
    args = parser.parse_args()
    with (args.folder / "results.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    head = f"{'size':<10} {'n':>3} {'ok':>3} {'meets':>5}"
    print(head + "".join(f"  {label + ' (p50 / p90 / max)':<34}" for _, label, _ in COLUMNS))
    groups = [(f"{lo:.0%}-{hi:.0%}", lo, hi) for lo, hi in BINS] + [("all", 0.0, 1.0)]
    for name, lo, hi in groups:
        sel = [r for r in rows if lo <= float(r[SIZE]) < hi]
        ok = [r for r in sel if r["status"] == "ok"]
        line = f"{name:<10} {len(sel):>3} {len(ok):>3} {sum(map(meets, sel)):>5}"
        for column, _, _ in COLUMNS:
            values = np.array([float(r[column]) for r in ok if r[column] != ""])
            if len(values):
                p50, p90 = np.quantile(values, [0.5, 0.9])
                line += f"  {f'{p50:.3g} / {p90:.3g} / {values.max():.3g}':<34}"
            else:
                line += f"  {'-':<34}"
        print(line)


if __name__ == "__main__":
    main()
