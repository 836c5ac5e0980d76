"""What ``metrics.json`` says of itself: which ftic, Pinocchio and Python made the numbers, when
(UTC), by which command, from which scenario (a hash of the resolved scenario: two runs with the
same hash ran the same scenario). The units and rounding of the numbers themselves are
:mod:`ftic.analysis.units`.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import importlib
import importlib.metadata
import json
import platform
import shlex
from typing import Any

__all__ = ["provenance", "scenario_hash"]


def _plain(scenario: Any) -> Any:
    if hasattr(scenario, "to_dict"):
        return scenario.to_dict()
    return scenario


def scenario_hash(scenario: Any) -> str:
    """``sha256:<hex>`` of the resolved scenario (a mapping, or a Scenario's ``to_dict()``),
    written as canonical JSON (sorted keys): equal scenarios hash equal."""
    text = json.dumps(
        _plain(scenario), sort_keys=True, separators=(",", ":"), ensure_ascii=False, default=str
    )
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def _version(distribution: str, module: str | None = None) -> str | None:
    """The version of ``module`` as imported (what ran), else of the installed distribution."""
    if module is not None:
        try:
            return str(importlib.import_module(module).__version__)
        except (ImportError, AttributeError):
            pass
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return None


def provenance(command: list[str], scenario: Any) -> dict[str, Any]:
    """Where a run's numbers come from, for ``metrics.json``.

    Args:
        command: the command line (``sys.argv``, or ``["ftic", "run", …]``).
        scenario: the resolved scenario (:func:`ftic.outputs.run.resolved`'s mapping, or a
            :class:`~ftic.scenario.Scenario`).

    Returns:
        ``{"ftic", "pinocchio", "python", "date", "command", "scenario_sha256"}``: versions,
        the UTC date and time (ISO 8601, to the second, ``Z``), the command line as one
        shell-quoted string, and :func:`scenario_hash`.
    """
    return {
        "ftic": _version("ftic"),
        "pinocchio": _version("pin", "pinocchio"),
        "python": platform.python_version(),
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "command": shlex.join(str(c) for c in command),
        "scenario_sha256": scenario_hash(scenario),
    }
