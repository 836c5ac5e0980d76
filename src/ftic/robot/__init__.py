"""The robot stage: an arm loaded from a URDF into Pinocchio as a true and a nominal model.

- :mod:`.loading`: :func:`load_robot` (locks, the floating-base rule); :mod:`.frames`: a frame
  by name, the default interaction frame;
- :mod:`.model`: :class:`Robot`; :mod:`.angles`: joint coordinates and continuous joints;
- :mod:`.source`: names and paths to a URDF; :mod:`.example_data`: example-robot-data's files;
- :mod:`.urdf_text`: a URDF read as text; :mod:`.urdf_write`: ``nominal.urdf`` written out;
- :mod:`.inertia`: impossible inertias, the mass-matrix check, the perturbed nominal model;
- :mod:`.description`: the nominal model as plain data;
- :mod:`.catalogue`: the arms of example-robot-data ftic runs, and their homes;
- :mod:`.statics`: gravity, Jacobians and the nominal inverse dynamics off the loop.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ftic._compat import lazy_attribute

if TYPE_CHECKING:
    from ftic.robot.description import (
        chain_mass,
        nominal_description,
        nominal_urdf_text,
        write_nominal_urdf,
    )
    from ftic.robot.frames import default_frame, find_frame, frame_names
    from ftic.robot.inertia import Perturbation, check_mass_matrix, moving_links, perturbed
    from ftic.robot.loading import default_locks, load_robot
    from ftic.robot.model import Robot, angle_map, joint_coordinates
    from ftic.robot.source import example_robot_names, resolve_urdf, shipped_robot

__all__ = [
    "Perturbation",
    "Robot",
    "angle_map",
    "chain_mass",
    "check_mass_matrix",
    "default_frame",
    "default_locks",
    "example_robot_names",
    "find_frame",
    "frame_names",
    "joint_coordinates",
    "load_robot",
    "moving_links",
    "nominal_description",
    "nominal_urdf_text",
    "perturbed",
    "resolve_urdf",
    "shipped_robot",
    "write_nominal_urdf",
]

#: The modules the names above come from, loaded on first access (so that the robot's light
#: modules, such as :mod:`.urdf_write` for the output worker, load without Pinocchio).
_SOURCES = tuple(
    f"{__name__}.{m}" for m in ("loading", "frames", "model", "description", "inertia", "source")
)


def __getattr__(name: str) -> Any:
    if name not in __all__:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = lazy_attribute(__name__, name, _SOURCES)
    globals()[name] = value
    return value
