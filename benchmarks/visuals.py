"""Time in the number of visuals. Run: ``python benchmarks/visuals.py [--large]``.

A two-joint chain whose second link carries N visuals of one tiny STL (one triangle), as the
hardening issue measured it (500 / 1,000 / 2,000 visuals: 1.9 / 3.0 / 13.3 s, most of it in
building the visual geometry). For each N it prints the CPU time (``time.thread_time``) of
:func:`ftic.viz.scene._visual_geometry`, of a whole :class:`~ftic.viz.scene.Scene` and of one
:meth:`~ftic.viz.scene.Scene.state`, the Scene's time per 1,000 visuals, and its growth: the
Scene time over the previous N's (2.0 when N doubles if linear, 4.0 if quadratic; 5.0 from
4,000 to 20,000). For comparison, the CPU time of adding N objects to Pinocchio's
``GeometryModel`` (what the scene used to build; its collision-pair matrix is ``N × N`` and
resized at each object), up to 2,000 objects. ``--large`` adds N = 20,000 (a 1.5 MB URDF).
Nothing here is asserted: ``tests/viz/test_many_visuals.py`` checks the result.
"""

from __future__ import annotations

import argparse
import struct
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from ftic.robot import load_robot
from ftic.viz.scene import Scene, _visual_geometry
from urdf_chains import chain_urdf


def many_visuals(n: int, folder: Path) -> Path:
    """A URDF of a two-joint chain whose ``link1`` has ``n`` visuals of ``t.stl`` (written)."""
    triangle = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0, 0)
    (folder / "t.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 1) + triangle)
    visuals = "".join(
        f'<visual><origin xyz="0 0 {i * 1e-4:.4f}"/><geometry><mesh filename="t.stl"/>'
        "</geometry></visual>"
        for i in range(n)
    )
    text = chain_urdf(["revolute"] * 2).replace(
        '<link name="link1">', f'<link name="link1">{visuals}'
    )
    path = folder / f"visuals{n}.urdf"
    path.write_text(text)
    return path


def cpu(f, *args):
    start = time.thread_time()
    result = f(*args)
    return time.thread_time() - start, result


def pinocchio_geometry_model(n: int) -> float:
    """CPU time of adding ``n`` boxes to a ``pin.GeometryModel``."""
    model = pin.GeometryModel()
    start = time.thread_time()
    for i in range(n):
        model.addGeometryObject(
            pin.GeometryObject(f"o_{i}", 1, 1, pin.SE3.Identity(), pin.hppfcl.Box(1, 1, 1))
        )
    return time.thread_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--large", action="store_true", help="also 20,000 visuals")
    args = parser.parse_args()
    sizes = [500, 1000, 2000, 4000] + ([20000] if args.large else [])
    print(
        f"{'N':>6} {'geometry s':>11} {'Scene s':>8} {'state ms':>9} {'Scene s/1000':>13} "
        f"{'growth':>7} {'pin.GeometryModel s':>20}"
    )
    previous = None
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for n in sizes:
            robot = load_robot(str(many_visuals(n, Path(tmp))))
            geometry, _ = cpu(_visual_geometry, robot)
            whole, scene = cpu(Scene, robot, None, None)
            q = np.zeros(robot.nq)
            state, _ = cpu(scene.state, q, None, 0, q)
            growth = "" if previous is None else f"{(whole / previous[1]):.2f}"
            pinned = f"{pinocchio_geometry_model(n):.2f}" if n <= 2000 else "-"
            print(
                f"{n:>6} {geometry:>11.2f} {whole:>8.2f} {1e3 * state:>9.1f} "
                f"{1e3 * whole / n:>13.2f} {growth:>7} {pinned:>20}",
                flush=True,
            )
            previous = (n, whole)


if __name__ == "__main__":
    main()
