"""What the ``ftic`` commands share: argument types, one-line errors and warnings, and exit
codes, the scenario a command names, the viewer's prompts (the commands import this, never
:mod:`ftic.cli` itself)."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from ftic.errors import ConfigError
from ftic.resources import scenario_path
from ftic.viz.server import LOAD_TIMEOUT  # not ftic.viz.live: ftic --help loads no NumPy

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


#: The longest message an ``error:`` or ``warning:`` line shows whole [characters]; a longer
#: one keeps its start and its end (a 40 MB CSV cell, a 2 MB header quoted in a message).
MAX_LINE = 1000


def one_line(text: str) -> str:
    """``text`` as one printable line: control characters and line breaks escaped, and cut to
    about :data:`MAX_LINE` characters (its start and end kept, the cut counted)."""
    if len(text) > MAX_LINE:
        head, tail = MAX_LINE * 2 // 3, MAX_LINE // 4
        text = f"{text[:head]} … [{len(text) - head - tail:,} characters cut] … {text[-tail:]}"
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


def show_viewer(viewer: Any, wait: bool | None) -> None:
    """Print the viewer's URL at once; then, if ``wait`` (default: in a terminal), wait for a
    browser to connect and draw the scene (:meth:`~ftic.viz.live.LiveViewer.wait_for_browser`):
    one line if it leaves first (the wait goes on), a warning if it takes over
    :data:`~ftic.viz.server.LOAD_TIMEOUT` seconds (the playback starts)."""
    print(f"viewer at {viewer.url()}", file=sys.stderr, flush=True)
    if wait if wait is not None else sys.stdin.isatty():
        print(
            "waiting for a browser to connect (open the URL; --no-wait starts at once)",
            file=sys.stderr,
            flush=True,
        )
        left = "the browser left before it had drawn the scene; waiting for another browser"
        if not viewer.wait_for_browser(on_left=lambda: print(left, file=sys.stderr, flush=True)):
            print_warning(
                f"the browser has not drawn the scene within {LOAD_TIMEOUT:g} s; starting anyway"
            )


class StatusLine:
    """Progress on stderr as ``run`` shows it: one line rewritten in place, in a terminal only
    (nothing otherwise): ``status("ftic (1/7)", 0.4)`` shows ``comparing …: ftic (1/7) 40%``,
    ``status.done()`` ends the line."""

    def __init__(self, what: str) -> None:
        self.what = what
        self.tty = sys.stderr.isatty()
        self.width = 0

    def __call__(self, label: str, fraction: float | None = None) -> None:
        if not self.tty:
            return
        text = f"{self.what}: {label}" + ("" if fraction is None else f" {fraction:4.0%}")
        self.width = max(self.width, len(text))  # spaces over a longer line before
        print(f"\r{text:<{self.width}}", end="", file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.tty and self.width:
            print(file=sys.stderr, flush=True)
            self.width = 0


def config_path(config: str | None) -> Path:
    """The scenario file ``config`` names: a path, or the name of a shipped scenario."""
    try:
        return scenario_path(config)
    except FileNotFoundError as exc:
        raise ConfigError(str(exc)) from None


def wait_then_close(viewer: Any) -> None:
    """Keep a viewer we started open until the user is done (never waits without a terminal)."""
    if sys.stdin.isatty():
        try:
            input(f"viewer at {viewer.url()}; press Enter to close it ")
        except (EOFError, KeyboardInterrupt):
            pass
    viewer.close()
