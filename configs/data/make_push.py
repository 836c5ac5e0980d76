"""Generate ``push.csv``: a synthetic recorded human push, as an F/T sensor log would give it.

Run ``python configs/data/make_push.py`` to rewrite ``configs/data/push.csv`` (deterministic:
the noise is seeded). Nothing is measured: the profile is written down here, so that the shipped
``recorded_push*`` scenarios have an interaction with known threshold crossings.

24 s at 200 Hz, columns ``t`` [s] and ``fx, fy, fz`` [N] (world frame, at the interaction frame):

* four grasp–push–release episodes (1–4 s, 6.3–9.3 s, 11.9–14.6 s, 15.6–17.6 s): the force
  rises over 0.3 s with a raised cosine, holds 6–9 N with a slow sway, and falls over 0.3 s;
* a 60 ms tap of 7 N at 5 s (shorter than a 0.1 s engage dwell: it must not switch);
* before the third episode, 0.8 s of the hand resting on the arm with ‖f‖ chattering around
  5 N at 20 Hz (±0.4 N: faster than the dwell, it must not switch either);
* a shove at 19 s that peaks at 20 N (above R = 15 N) and fades by 20.6 s;
* sensor noise of 0.1 N (standard deviation, seed 8) on every component throughout.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

RATE = 200.0  # samples per second
DURATION = 24.0


def envelope(t: np.ndarray, start: float, end: float, rise: float = 0.3) -> np.ndarray:
    """0 before ``start``, raised-cosine up to 1 over ``rise``, 1, down to 0 by ``end``."""
    up = np.clip((t - start) / rise, 0.0, 1.0)
    down = np.clip((end - t) / rise, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * np.minimum(up, down))


def profile(t: np.ndarray) -> np.ndarray:
    """The noiseless push ``(N, 3)`` [N]."""
    f = np.zeros((len(t), 3))
    sway = 1.0 + 0.1 * np.sin(2 * np.pi * 0.7 * t)
    episodes = [  # start, end, peak [N], direction (x, y, z)
        (1.0, 4.0, 8.0, (1.0, 0.0, 0.3)),
        (6.3, 9.3, 7.0, (0.0, 0.0, 1.0)),
        (11.9, 14.6, 8.0, (-0.6, 0.0, 0.8)),
        (15.6, 17.6, 9.0, (0.8, 0.0, -0.6)),
    ]
    for start, end, peak, direction in episodes:
        d = np.asarray(direction) / np.linalg.norm(direction)
        f += (peak * envelope(t, start, end) * sway)[:, None] * d
    tap = envelope(t, 5.0, 5.06, rise=0.02)  # a 60 ms tap
    f[:, 0] += 7.0 * tap
    rest = envelope(t, 11.0, 11.8, rise=0.1)  # a hand resting, chattering around 5 N
    f[:, 2] += rest * (5.0 + 0.4 * np.sign(np.sin(2 * np.pi * 20.0 * (t - 11.0))))
    shove = envelope(t, 19.0, 20.6, rise=0.5)
    f += (20.0 * shove)[:, None] * np.array([0.8, 0.0, 0.6])
    return f


def main() -> None:
    t = np.round(np.arange(round(DURATION * RATE) + 1) / RATE, 6)
    f = profile(t) + np.random.default_rng(8).normal(0.0, 0.1, (len(t), 3))
    out = Path(__file__).with_name("push.csv")
    lines = ["# synthetic recorded push, written by make_push.py (see its docstring)", "t,fx,fy,fz"]
    lines += [f"{ti:.3f},{a:.4f},{b:.4f},{c:.4f}" for ti, (a, b, c) in zip(t, f, strict=True)]
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {out} ({len(t)} rows)")


if __name__ == "__main__":
    main()
