"""Where the shipped robots and scenarios live.

In a source checkout (and an editable install) they are the repository's ``robots/`` and
``configs/`` folders; a wheel carries copies under ``ftic/_data/``.
"""

from __future__ import annotations

import contextlib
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


def shipped_sweeps() -> dict[str, Path]:
    """Shipped sweeps by name (file stem)."""
    return {p.stem: p for p in sorted((data_dir() / "sweeps").glob("*.yaml"))}


def default_scenario() -> Path:
    """The paper's Section 4 scenario."""
    return data_dir() / "configs" / f"{DEFAULT_SCENARIO}.yaml"


def scenario_path(config: str | Path | None) -> Path:
    """The scenario file ``config`` names: a path, or the name of a shipped scenario
    (``paper_two_link``…); ``None`` is the paper's.

    A string that is an existing file, ends in ``.yaml``/``.yml`` or holds a slash is a path;
    anything else is looked up among :func:`shipped_configs`.

    Raises:
        FileNotFoundError: a name that is not shipped (the message lists the shipped ones).
    """
    if config is None:
        return default_scenario()
    return shipped_or_path(config, shipped_configs(), "scenario")


def shipped_or_path(name: str | Path, shipped: dict[str, Path], kind: str) -> Path:
    """The file ``name`` names, a path or one of ``shipped`` (by stem): a :class:`Path`, a
    string that is an existing file, ends in ``.yaml``/``.yml`` or holds a slash (or a NUL
    byte, which the reader refuses with its path) is a path; anything else is looked up.

    Raises:
        FileNotFoundError: a name that is not shipped (the message lists the shipped ones).
    """
    path = Path(name)
    text = str(name)
    with contextlib.suppress(OSError, ValueError):
        if path.exists():
            return path
    if isinstance(name, Path) or path.suffix in (".yaml", ".yml") or "/" in text or "\0" in text:
        return path
    if text in shipped:
        return shipped[text]
    raise FileNotFoundError(
        f"{kind} {text!r} not found: expected a YAML file or one of the shipped {kind}s: "
        + ", ".join(shipped)
    )
