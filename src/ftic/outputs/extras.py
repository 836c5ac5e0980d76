"""What a run's folder gets beside its log and metrics: ``nominal.urdf`` and the figures,
written from plain data (:class:`Extras`), so that the output worker (:mod:`.worker`) writes
them with only matplotlib and yourdfpy loaded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ftic.errors import FticError
from ftic.files import FileError, show_path, write_atomic
from ftic.outputs.intention_plot import save_intention_figure
from ftic.outputs.plots import save_figures
from ftic.robot.urdf_write import urdf_text


@dataclass
class Extras:
    """What ``nominal.urdf`` and the figures need, as plain data: it pickles without Pinocchio,
    numba or the scenario models, so the output worker (:mod:`ftic.outputs.worker`) writes them with
    only matplotlib and yourdfpy loaded (:func:`extras`, :func:`write_extras`).

    Attributes:
        description: the nominal model (:func:`ftic.robot.nominal_description`), or ``None``:
            no ``nominal.urdf``.
        data: what the figures draw (:func:`ftic.outputs.plots.figure_data`), or ``None``: no
        figures.
        limits: the force thresholds (``R``; ``engage``, ``release`` of an intention
            supervisor).
        intention: also draw ``intention.<fmt>`` (an intention supervisor's run).
        fmt: the figures' format, ``png``, ``svg`` or ``pdf``.
    """

    description: dict[str, Any] | None
    data: Any
    limits: dict[str, Any]
    intention: bool
    fmt: str = "png"


def write_extras(job: Extras, folder: Path) -> None:
    """Write ``nominal.urdf`` and ``figures/`` (as ``job.fmt`` files, with the stop threshold
    R on ``force``) into ``folder``.

    Raises:
        FileError: a file cannot be written, naming it.
    """
    target = folder / "nominal.urdf"
    try:
        if job.description is not None:
            write_atomic(target, urdf_text(job.description).encode("utf-8"))
        if job.data is not None:
            target = folder / "figures"
            R = job.limits["R"]
            save_figures(job.data, target, R=None if R is None else float(R), fmt=job.fmt)
            if job.intention:
                target = folder / "figures" / f"intention.{job.fmt}"
                save_intention_figure(job.data, target, limits=job.limits)
    except OSError as exc:
        if isinstance(exc, FticError):
            raise
        raise FileError(f"cannot write {show_path(target)}: {exc.strerror or exc}") from None
