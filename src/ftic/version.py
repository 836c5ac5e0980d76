"""ftic's version, from the installed package's metadata."""

from __future__ import annotations

import functools
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _distribution_version


@functools.cache
def version() -> str:
    """The installed ftic's version (``0+unknown`` from a source tree that is not installed)."""
    try:
        return _distribution_version("ftic")
    except PackageNotFoundError:
        return "0+unknown"
