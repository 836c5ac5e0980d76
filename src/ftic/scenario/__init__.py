"""The scenario stage: a YAML file read strictly into a validated :class:`Scenario`.

- :mod:`.schema`: the schema, the strict YAML reader, overrides and :func:`load_scenario`;
- :mod:`.signals`: time signals with analytic derivatives, and recorded ones;
- :mod:`.specs`: a scenario's signal and per-joint specs turned into signals and arrays;
- :mod:`.recorded`: recorded CSV/NPZ files, read as untrusted data.

What the module ``ftic.scenario`` held before the package had stages (``load_scenario``,
``Scenario``, ``robot_overrides``…) is still reached here, loaded on first access.
"""

from __future__ import annotations

from typing import Any

from ftic._compat import lazy_attribute


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, name, ("ftic.scenario.schema",))
