"""The checks of a scenario that need its robot: positions within the joint limits, signals that
stay finite over their segment, positive-definite mass matrices at the start. Each names the
scenario key it is about (:class:`~ftic.errors.ConfigError`, :class:`~ftic.errors.RobotError`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ftic.errors import ConfigError, FticWarning, RobotError
from ftic.robot.inertia import check_mass_matrix
from ftic.robot.model import Robot
from ftic.scenario.signals import Signal

#: Ticks of a signal evaluated at once by :func:`check_finite`.
CHUNK = 50_000


def check_position(
    q: np.ndarray, robot: Robot, path: str, what: str, t: np.ndarray | float, rule: str
) -> None:
    """Refuse (or warn about) positions outside the joint limits, naming joint and time.

    Args:
        q: positions in angle coordinates, ``(nv,)`` or ``(N, nv)`` at times ``t``.
        rule: ``limits.position``: ``error``, ``warn`` or ``ignore``.
    """
    if rule == "ignore":
        return
    lower, upper = robot.position_limits
    q2 = np.atleast_2d(q)
    tol = 1e-9 * np.maximum(1.0, np.abs(q2))
    bad = (q2 < lower - tol) | (q2 > upper + tol)
    if not bad.any():
        return
    row, j = (int(x[0]) for x in np.nonzero(bad))
    when = f" at t = {np.atleast_1d(t)[row]:.6g} s" if np.ndim(t) else ""
    message = (
        f"{what} puts joint {robot.joint_names[j]!r} at {q2[row, j]:.6g}{when}, outside its "
        f"limits [{lower[j]:.6g}, {upper[j]:.6g}] (limits.position: warn lets it run)"
    )
    if rule == "warn":
        warnings.warn(f"{path}: {message}", FticWarning, stacklevel=3)
    else:
        raise ConfigError(message, path)


def check_finite(
    sig: Signal,
    start: float,
    end: float,
    dt: float,
    path: str,
    what: str,
    limits: tuple[Robot, str] | None = None,
) -> None:
    """Refuse a signal whose value or derivatives overflow on the ticks of ``[start, end)``;
    with ``limits``, also a position reference that leaves the joint limits."""
    first, stop = math.ceil(start / dt - 1e-9), math.ceil(end / dt - 1e-9)
    if stop <= first:
        return
    names = ("value", "first derivative", "second derivative")
    for lo in range(first, stop, CHUNK):
        t = np.arange(lo, min(lo + CHUNK, stop)) * dt
        with np.errstate(all="ignore"):
            try:
                values = sig(t)
            except ValueError as exc:  # a recording evaluated outside its span (outside: error)
                raise ConfigError(str(exc), path) from None
        for name, v in zip(names, values if what == "the reference" else values[:1], strict=False):
            bad = ~np.isfinite(v).all(axis=1)
            if bad.any():
                raise ConfigError(
                    f"{what}'s {name} is not finite at t = {t[int(np.argmax(bad))]:.6g} s", path
                )
        if limits is not None:
            check_position(values[0], limits[0], path, what, t, limits[1])


def check_mass_matrices(robot: Robot, q0: np.ndarray) -> None:
    """``M(q0)`` and ``M0(q0)`` must be positive definite: the plant inverts the first (ABA),
    the controller the second (at switches)."""
    for model, what, key in (
        (robot.model, "the true model", "robot"),
        (robot.nominal, "the nominal model", "robot.nominal"),
    ):
        try:
            check_mass_matrix(model, q0, what)
        except RobotError as exc:
            raise exc.at(key) from None
