"""The viewer stage: a run seen in Meshcat.

- :mod:`.scene`: the scene (robot, force arrow, mode halo, reference ghost) and the meshcat
  modules a page is built with; :mod:`.meshes`: mesh and URDF files read as untrusted input;
- :mod:`.replay`: the self-contained ``replay.html``;
- :mod:`.live`: the live viewer; :mod:`.server`: meshcat's server, started and waited on.

meshcat itself is imported late. What the module ``ftic.viz`` held before the package had
stages (``Scene``, ``page_modules``…) is still reached here, loaded on first access.
"""

from __future__ import annotations

from typing import Any

from ftic._compat import lazy_attribute


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, name, ("ftic.viz.scene",))
