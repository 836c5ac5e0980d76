"""Hashes of the logs of every shipped scenario, for a change that must not change behaviour.

Run: ``python benchmarks/reference_logs.py OUT.json`` at two commits (the second with the
first's OUT), then compare the files: a refactor leaves every array of every ``log.npz``
bit-identical. Each scenario runs as ``ftic run NAME --no-replay`` does, and ``generic_arm`` also
on three arms (a 6-DOF arm, a desktop arm, an arm with continuous joints).

To run an older commit's code with this script, put its ``src/`` first on ``PYTHONPATH``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: ``generic_arm`` also runs on these.
ARMS = ("ur5", "so101", "kinova")


def runs() -> list[list[str]]:
    """The ``ftic run`` argument lists of every reference run."""
    configs = sorted(p.stem for p in (ROOT / "configs").glob("*.yaml"))
    return [[c] for c in configs] + [["generic_arm", "--robot", arm] for arm in ARMS]


def digest(log: Path) -> dict[str, str]:
    """SHA-256 of each array of a ``log.npz`` (its bytes, dtype and shape)."""
    with np.load(log) as z:
        return {
            k: hashlib.sha256(
                np.ascontiguousarray(z[k]).tobytes() + f"{z[k].dtype}{z[k].shape}".encode()
            ).hexdigest()
            for k in sorted(z.files)
        }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="JSON file of the hashes")
    parser.add_argument("--compare", type=Path, help="a JSON file of an earlier run to compare")
    args = parser.parse_args()
    hashes: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, argv in enumerate(runs()):
            folder = Path(tmp) / str(i)
            command = [sys.executable, "-m", "ftic.cli", "run", *argv, "--no-replay"]
            done = subprocess.run([*command, "--out", str(folder)], capture_output=True, text=True)
            key = " ".join(argv)
            hashes[key] = (
                digest(folder / "log.npz") if done.returncode == 0 else f"exit {done.returncode}"
            )
            print(key, "ok" if done.returncode == 0 else hashes[key], flush=True)
    args.out.write_text(json.dumps(hashes, indent=1) + "\n")
    if args.compare is not None:
        before = json.loads(args.compare.read_text())
        changed = sorted(k for k in set(before) | set(hashes) if before.get(k) != hashes.get(k))
        print("bit-identical" if not changed else f"changed: {', '.join(changed)}")
        sys.exit(1 if changed else 0)


if __name__ == "__main__":
    main()
