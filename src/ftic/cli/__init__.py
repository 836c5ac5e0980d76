"""The ``ftic`` command line: one module per command, this one for what they share.

``ftic run [CONFIG]`` runs a scenario (default: the paper's Section 4) into a folder;
``ftic view DIR`` replays a finished run in a live viewer; ``ftic robots`` lists the arms,
``ftic list`` the shipped scenarios, ``ftic show NAME`` prints one; ``ftic sweep FILE`` runs a
sweep of many points on a Dask cluster; ``ftic compare CONFIG`` runs a scenario with several
controllers; ``ftic check-gains`` / ``ftic tune`` check and fit gains against eq. (16);
``ftic --version``.

Exit codes:
    0 done; 1 the simulation diverged (the partial log is written); 2 bad input (one
    ``error: …`` line, no traceback unless ``--debug``); 130 and 143 interrupted by SIGINT or
    SIGTERM (one line; the previous outputs are kept).

Warnings (:class:`~ftic.errors.FticWarning` and others) print as one ``warning: …`` line each;
those raised while a scenario loads are held back, and dropped if loading fails, so that an
``error:`` line is always the first and only line of a refused input.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn, TypeVar

from ..errors import FticError, Interrupt

if TYPE_CHECKING:
    from ..outputs import MARKER, OUTPUTS

__all__ = ["MARKER", "OUTPUTS", "main"]

T = TypeVar("T")


def __getattr__(name: str) -> Any:
    """``MARKER`` and ``OUTPUTS`` load :mod:`ftic.outputs` (NumPy, YAML) on first access only,
    so that ``ftic --help`` and usage errors stay cheap."""
    if name in ("MARKER", "OUTPUTS"):
        from .. import outputs

        value = getattr(outputs, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Exit codes by the signal that interrupted a command.
SIGNAL_EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143}


class _Parser(argparse.ArgumentParser):
    """Usage errors as one ``error: …`` line, exit code 2, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {message} (see '{self.prog} --help')\n")


class _Version(argparse.Action):
    """``--version``: ftic's version from the package metadata (read only when asked)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any, **kwargs: Any) -> None:
        from .. import __version__

        print(f"ftic {__version__}")
        parser.exit(0)


def _parser() -> argparse.ArgumentParser:
    from . import check_gains, compare, export, listing, robots, run, sweep, tune, view

    p = _Parser(
        prog="ftic", description="Finite-time interactive control (Yang & Sun 2022) on Pinocchio"
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    p.add_argument("--version", action=_Version, help="print ftic's version and exit")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    commands = [
        (module.add_parser, module.main)
        for module in (run, view, export, robots, sweep, compare, check_gains, tune)
    ]
    commands += [
        (listing.add_list_parser, listing.list_main),
        (listing.add_show_parser, listing.show_main),
    ]
    for add, handler in commands:
        command = add(sub)
        command.set_defaults(handler=handler)
        command.add_argument(
            "--debug",
            action="store_true",
            default=argparse.SUPPRESS,
            help="show tracebacks on errors",
        )
    return p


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


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    raise Interrupt(signum)


@contextlib.contextmanager
def _interrupts_as_exceptions() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupt`, so every ``finally`` runs (viewers close)."""
    handlers: dict[signal.Signals, Any] = {}
    try:
        for sig in SIGNAL_EXIT:
            handlers[sig] = signal.signal(sig, _raise_interrupt)
    except ValueError:  # not the main thread: leave the handlers alone
        pass
    try:
        yield
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ftic`` console script."""
    args = _parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # for the outputs' provenance
    _shown.clear()
    old_show = warnings.showwarning
    warnings.showwarning = print_warning
    try:
        with _interrupts_as_exceptions():
            try:
                return int(args.handler(args))
            except FticError as exc:
                if args.debug:
                    raise
                print_error(exc)
                return 2
            except OSError as exc:  # a file the commands did not expect to fail (they name theirs)
                if args.debug:
                    raise
                where = f": {exc.filename}" if exc.filename else ""
                print_error(f"{exc.strerror or exc}{where}")
                return 2
            except KeyboardInterrupt as exc:  # outside a run (a run reports its own)
                if args.debug:
                    raise
                signum = getattr(exc, "signum", None)
                print_error(f"interrupted by {signal_name(signum)}")
                return exit_code(signum)
    finally:
        warnings.showwarning = old_show
