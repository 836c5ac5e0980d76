"""The outputs stage: a run's folder and what goes into it.

- :mod:`.run`: :class:`RunFolder` (lock, hidden staging sibling, status marker last, atomic
  swap), :func:`stream_run` and :func:`write_outputs`;
- :mod:`.export`: the log as CSV, HDF5 or Parquet; :mod:`.provenance`: what ``metrics.json``
  says of itself;
- :mod:`.plots`, :mod:`.intention_plot`, :mod:`.png`: the figures and their PNG encoder;
- :mod:`.worker`: the process that writes the figures and ``nominal.urdf`` while the run goes on.

What the module ``ftic.outputs`` held before the package had stages (``RunFolder``,
``stream_run``, ``MARKER``…) is still reached here, loaded on first access.
"""

from __future__ import annotations

from typing import Any

from ftic._compat import lazy_attribute


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, name, ("ftic.outputs.run",))
