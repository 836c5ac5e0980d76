"""The ``ftic`` command line: one module per command, :mod:`.common` for what they share, and
this one for the parser and the exit codes.

``ftic run [CONFIG]`` runs a scenario (default: the paper's Section 4) into a folder;
``ftic view DIR`` replays a finished run in a live viewer; ``ftic robots`` lists the arms,
``ftic list`` the shipped scenarios, ``ftic show NAME`` prints one, ``ftic schema`` the JSON
Schema of a scenario file; ``ftic sweep FILE`` runs a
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
import importlib
import os
import signal
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn

from ftic._compat import lazy_attribute
from ftic.cli import arguments
from ftic.cli.common import (
    SIGNAL_EXIT,
    exit_code,
    forget_warnings,
    print_error,
    print_warning,
    signal_name,
)
from ftic.errors import FticError, Interrupt
from ftic.version import version

if TYPE_CHECKING:
    from ftic.outputs.run import MARKER, OUTPUTS

__all__ = ["MARKER", "OUTPUTS", "main"]


def __getattr__(name: str) -> Any:
    """``MARKER`` and ``OUTPUTS`` load :mod:`ftic.outputs.run` (NumPy, YAML) on first access
    only, so that ``ftic --help`` and usage errors stay cheap."""
    if name in ("MARKER", "OUTPUTS"):
        return lazy_attribute(__name__, name, ("ftic.outputs.run",))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Parser(argparse.ArgumentParser):
    """Usage errors as one ``error: …`` line, exit code 2, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {message} (see '{self.prog} --help')\n")


class _Version(argparse.Action):
    """``--version``: ftic's version from the package metadata (read only when asked)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any, **kwargs: Any) -> None:
        print(f"ftic {version()}")
        parser.exit(0)


#: Each command: the function that adds its arguments (:mod:`.arguments`), and its handler as
#: ``module:function`` of this package, imported only once the command line parsed.
COMMANDS = (
    (arguments.add_run_parser, "run:main"),
    (arguments.add_view_parser, "view:main"),
    (arguments.add_export_parser, "export:main"),
    (arguments.add_robots_parser, "robots:main"),
    (arguments.add_sweep_parser, "sweep:main"),
    (arguments.add_compare_parser, "compare:main"),
    (arguments.add_check_gains_parser, "check_gains:main"),
    (arguments.add_tune_parser, "tune:main"),
    (arguments.add_list_parser, "listing:list_main"),
    (arguments.add_show_parser, "listing:show_main"),
    (arguments.add_schema_parser, "schema:main"),
)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="ftic", description="Finite-time interactive control (Yang & Sun 2022) on Pinocchio"
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    p.add_argument("--version", action=_Version, help="print ftic's version and exit")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add, handler in COMMANDS:
        command = add(sub)
        command.set_defaults(handler=handler)
        command.add_argument(
            "--debug",
            action="store_true",
            default=argparse.SUPPRESS,
            help="show tracebacks on errors",
        )
    return p


def handler(name: str) -> Callable[[argparse.Namespace], int]:
    """The handler ``module:function`` names (:data:`COMMANDS`), its module imported now: the
    one import of ftic's own code that waits for the command line, so that ``ftic --help`` and
    a usage error load no command's dependencies (Pinocchio, numba, pydantic, matplotlib…)."""
    module, function = name.split(":")
    return getattr(importlib.import_module(f"{__name__}.{module}"), function)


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
    forget_warnings()
    old_show = warnings.showwarning
    warnings.showwarning = print_warning
    try:
        with _interrupts_as_exceptions():
            try:
                return int(handler(args.handler)(args))
            except FticError as exc:
                if args.debug:
                    raise
                print_error(exc)
                return 2
            except BrokenPipeError:  # stdout closed early (ftic robots | head): end quietly
                with contextlib.suppress(OSError):
                    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
                return 0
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
