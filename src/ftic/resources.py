"""Where the shipped robots and scenarios live.

In a source checkout (and an editable install) they are the repository's ``robots/`` and
``configs/`` folders; a wheel carries copies under ``ftic/_data/``.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent
_CANDIDATES = (_PACKAGE / "_data", _PACKAGE.parent.parent)

DEFAULT_SCENARIO = "paper_two_link"


def data_dir() -> Path:
    """The folder that holds ``robots/`` and ``configs/``."""
    for root in _CANDIDATES:
        if (root / "configs").is_dir() and (root / "robots").is_dir():
            return root
    raise FileNotFoundError("ftic's shipped configs/ and robots/ folders are missing")


def shipped_configs() -> dict[str, Path]:
    """Shipped scenarios by name (file stem)."""
    return {p.stem: p for p in sorted((data_dir() / "configs").glob("*.yaml"))}


def default_scenario() -> Path:
    """The paper's Section 4 scenario."""
    return data_dir() / "configs" / f"{DEFAULT_SCENARIO}.yaml"
