"""What the ``ftic`` commands share: argument types, one-line errors and warnings, and exit
codes (the commands import this, never :mod:`ftic.cli` itself)."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import warnings
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

T = TypeVar("T")

#: Exit codes by the signal that interrupted a command.
SIGNAL_EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143}


def checked(
    convert: Callable[[str], T], ok: Callable[[T], bool], expected: str
) -> Callable[[str], T]:
    """An argparse ``type=``: ``convert(text)`` where it parses and ``ok(value)`` holds, else
    the usage error ``expected <expected>, got '<text>'``."""

    def parse(text: str) -> T:
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not ok(value):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    return parse


def one_line(text: str) -> str:
    """``text`` as one printable line: control characters and line breaks escaped."""
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in text)


def print_error(message: object) -> None:
    print(f"error: {one_line(str(message))}", file=sys.stderr, flush=True)


_shown: set[str] = set()


def forget_warnings() -> None:
    """Print every warning again from now on (a new command in the same process)."""
    _shown.clear()


def print_warning(message: Warning | str, *_: Any, **__: Any) -> None:
    """``warnings.showwarning`` for the command line: one ``warning: …`` line, each once."""
    text = one_line(str(message))
    if text not in _shown:
        _shown.add(text)
        print(f"warning: {text}", file=sys.stderr, flush=True)


@contextlib.contextmanager
def held_warnings() -> Iterator[list[warnings.WarningMessage]]:
    """Collect warnings (to print once the block succeeds); drop them if it raises."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        yield caught


def release(caught: list[warnings.WarningMessage]) -> None:
    """Print held warnings (each once)."""
    for w in caught:
        print_warning(w.message)


def signal_name(signum: int | None) -> str:
    return signal.Signals(signum).name if signum else "SIGINT"


def exit_code(signum: int | None) -> int:
    return SIGNAL_EXIT.get(signal.Signals(signum), 128 + signum) if signum else 130
