"""The scene's visual geometry in time linear in the number of visuals (issue 25, item 8).

Pinocchio's ``GeometryModel`` resizes an ``N × N`` collision-pair matrix at each object it is
given: 2,000 visuals took 3.3 s of CPU, 4,000 took 38 s, 20,000 were killed after 400 s. The
scene places its visuals itself (:class:`ftic.viz.scene.VisualGeometry`); these tests check that
it places them exactly as Pinocchio's URDF reader does, and that 20,000 visuals are built
within a generous bound (a smoke check: they take about 3 s; the speed is measured in
``benchmarks/visuals.py``).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ftic.robot import load_robot
from ftic.viz.meshes import parse_xml
from ftic.viz.scene import _visual_geometry

ROOT = Path(__file__).resolve().parents[2]


def _pinocchio_geometry(robot) -> list[pin.GeometryObject]:
    """What the scene built before: Pinocchio's reader on the URDF, its meshes as unit boxes."""
    root = parse_xml(Path(robot.urdf).read_bytes(), "the URDF")
    for link in root.findall("link"):
        for child in [c for c in link if c.tag == "collision"]:
            link.remove(child)
        for geometry in link.iterfind("visual/geometry"):
            for i, shape in enumerate(list(geometry)):
                if shape.tag == "mesh":
                    geometry.remove(shape)
                    geometry.insert(i, ET.Element("box", size="1 1 1"))
    text = ET.tostring(root, encoding="unicode")
    return list(
        pin.buildGeomFromUrdfString(robot.model, text, pin.GeometryType.VISUAL).geometryObjects
    )


@pytest.mark.parametrize(
    ("name", "options"),
    [
        ("panda", {}),
        ("talos_reduced_corrected", {"fixed_base": True}),
        ("ur5", {}),
        ("two_link", {}),
    ],
)
def test_visuals_are_placed_as_pinocchio_places_them(name: str, options: dict) -> None:
    """Names, moving joints, placements, shapes and colours (named materials, an unknown one,
    none) equal those of Pinocchio's reader, on arms with meshes, primitives and locked joints."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(name, **options)
        ours, _ = _visual_geometry(robot)
    theirs = _pinocchio_geometry(robot)
    assert len(theirs) > 0 and len(ours.geometryObjects) == len(theirs)
    for a, b in zip(theirs, ours.geometryObjects, strict=True):
        assert (a.name, a.parentJoint) == (b.name, b.parentJoint)
        np.testing.assert_allclose(a.placement.homogeneous, b.placement.homogeneous, atol=1e-12)
        assert type(a.geometry).__name__ == type(b.geometry).__name__
        for size in ("halfSide", "radius", "halfLength"):
            if hasattr(a.geometry, size):
                np.testing.assert_allclose(getattr(a.geometry, size), getattr(b.geometry, size))
        np.testing.assert_allclose(a.meshColor, b.meshColor)
    data = robot.model.createData()
    q = pin.randomConfiguration(robot.model)
    pin.forwardKinematics(robot.model, data, q)
    gmodel = pin.GeometryModel()
    for obj in theirs:
        gmodel.addGeometryObject(obj)
    gdata = pin.GeometryData(gmodel)
    pin.updateGeometryPlacements(robot.model, data, gmodel, gdata)
    for expected, placed in zip(gdata.oMg, ours.placements(data), strict=True):
        np.testing.assert_allclose(expected.homogeneous, placed.homogeneous, atol=1e-12)


def test_twenty_thousand_visuals_make_a_scene_in_a_minute(tmp_path: Path) -> None:
    """A 1.5 MB URDF of 20,000 mesh visuals: a Scene and a state (the old scene took more than
    400 s); a child process, so that a regression fails at the timeout instead of hanging."""
    script = textwrap.dedent(
        f"""
        import sys, time, warnings
        from pathlib import Path
        sys.path.insert(0, {str(ROOT / "benchmarks")!r})
        sys.path.insert(0, {str(ROOT / "tests")!r})
        import numpy as np
        from visuals import many_visuals
        from ftic.robot import load_robot
        from ftic.viz.scene import Scene
        warnings.simplefilter("ignore")
        robot = load_robot(str(many_visuals(20000, Path({str(tmp_path)!r}))))
        start = time.process_time()
        scene = Scene(robot, None, None)
        state = scene.state(np.zeros(robot.nq), None, 0, None)
        print(len(scene.geom.geometryObjects), sum(p.startswith("robot/") for p in state),
              time.process_time() - start)
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True
    )
    objects, placed, cpu = done.stdout.split()
    assert (int(objects), int(placed)) == (20000, 20000)
    assert float(cpu) < 60, cpu
    assert (tmp_path / "visuals20000.urdf").stat().st_size > 1_400_000
