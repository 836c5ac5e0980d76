"""One exception family for ftic.

Every error a user can cause derives from :class:`FticError`; each also subclasses the matching
built-in so that generic handlers keep working (``ConfigError`` is a ``ValueError``).
The command line turns any :class:`FticError` into one ``error: ...`` line and exit code 2,
except :class:`SimulationDiverged`, which gives exit code 1.
"""

from __future__ import annotations

from typing import Any


class FticError(Exception):
    """Root of all ftic errors.

    Attributes:
        path: dotted path of the scenario key the error is about, if known.
    """

    path: str | None = None

    def at(self, path: str) -> FticError:
        """Prefix the message with the scenario key ``path`` it is about; returns ``self``."""
        self.path = path
        self.args = (f"{path}: {self.args[0]}" if self.args else path, *self.args[1:])
        return self


class ConfigError(FticError, ValueError):
    """A scenario (YAML, schema, value) is invalid.

    Args:
        message: what is wrong, naming the bad value, what was expected and the valid choices.
        path: dotted path to the offending key (``controller.aim.l1``), if known.
    """

    def __init__(self, message: str, path: str | None = None) -> None:
        self.path = path
        super().__init__(f"{path}: {message}" if path else message)


class RobotError(FticError, ValueError):
    """A robot cannot be loaded or a joint/frame name is unknown."""


class FrameNotFound(RobotError):
    """A frame name is not in the model.

    Args:
        name: the name asked for.
        robot: the robot's name.
        choices: the frames the robot has.
    """

    def __init__(self, name: str, robot: str, choices: list[str]) -> None:
        self.name = name
        super().__init__(f"unknown frame {name!r}; frames of {robot} are: {', '.join(choices)}")


class JointNotFound(RobotError):
    """A joint name is not in the model."""

    def __init__(self, name: str, robot: str, choices: list[str]) -> None:
        self.name = name
        super().__init__(f"unknown joint {name!r}; joints of {robot} are: {', '.join(choices)}")


class PerturbationError(RobotError):
    """A perturbation names a link the robot does not have.

    Args:
        field: the :class:`~ftic.robot.Perturbation` field (``mass_scale``…).
        message: what is wrong.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(message)


class OutputExists(FticError, FileExistsError):
    """The output folder holds files ftic did not write."""


class SimulationDiverged(FticError, ArithmeticError):
    """The simulated state became non-finite or unbounded.

    Args:
        t: time [s] of the first bad tick.
        mode: name of the mode active then.
        result: the partial result up to (excluding) the bad tick.
    """

    def __init__(self, t: float, mode: str, result: Any = None) -> None:
        self.t = t
        self.mode = mode
        self.result = result
        super().__init__(f"simulation diverged at t = {t:.4f} s in mode {mode}")


class RunInterrupted(KeyboardInterrupt):
    """A run was interrupted (Ctrl-C; SIGTERM in the CLI); it carries the partial result.

    A ``KeyboardInterrupt``, not an :class:`FticError`: code that catches ftic's errors does
    not swallow an interruption.

    Attributes:
        t: time [s] of the first tick not done.
        mode: name of the mode active then.
        result: the partial result up to (excluding) that tick.
        cause: the interrupt itself (its ``signum`` attribute, if any, names the signal).
    """

    def __init__(self, t: float, mode: str, result: Any, cause: BaseException) -> None:
        self.t = t
        self.mode = mode
        self.result = result
        self.signum: int | None = getattr(cause, "signum", None)
        super().__init__(f"interrupted at t = {t:.4f} s in mode {mode}")


class Interrupt(KeyboardInterrupt):
    """A termination signal turned into an exception by the CLI, so every cleanup runs."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signum)


class FticWarning(UserWarning):
    """Something ftic worked around and the user should know (a mesh drawn as a placeholder…).

    The command line prints each as one ``warning: …`` line on stderr; the library leaves them to
    Python's ``warnings`` machinery.
    """
