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
    path = Path(config)
    text = str(config)
    try:
        exists = path.exists()
    except (OSError, ValueError):
        exists = False
    if isinstance(config, Path) or exists or path.suffix in (".yaml", ".yml") or "/" in text:
        return path
    if "\0" in text:
        return path  # refused, with its path, by the reader
    shipped = shipped_configs()
    if text in shipped:
        return shipped[text]
    raise FileNotFoundError(
        f"scenario {text!r} not found: expected a YAML file or one of the shipped scenarios: "
        + ", ".join(shipped)
    )
