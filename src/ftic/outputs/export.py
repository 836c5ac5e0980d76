"""A run's ``log.npz`` as a table for the tools people analyse in: CSV, HDF5, Parquet.

One row per tick; one column per scalar (``t``, ``mode``, ``law``) and per component of each
per-tick array: ``q.<joint>`` (``q.<joint>.cos``/``.sin`` for a continuous joint),
``v.<joint>`` … ``saturated.<joint>``, ``f_h.x``/``.y``/``.z`` (a wrench: ``f_h.fx`` …
``f_h.mz``). Units (:func:`table`):

- **CSV**: the first line is a comment holding the units, one per column, as a CSV row after
  ``# units:``; then the header and the rows. Read it back with
  ``pandas.read_csv(path, skiprows=1)`` (units: :func:`read_csv_units`), or with numpy,
  ``numpy.genfromtxt(path, delimiter=",", skip_header=2)``. Numbers are written with 17
  significant digits, so they read back bit for bit; NaN is ``nan``.
- **HDF5** (``pip install 'ftic[hdf5]'``, h5py): one 1-D dataset per column at the root (``/``
  in a joint name becomes ``%2F``), each with a ``unit`` attribute; the root's ``columns``
  attribute lists them in order. MATLAB: ``h5read(file, '/q.joint1')``.
- **Parquet** (``pip install 'ftic[parquet]'``, pyarrow): one column per column, its unit in
  the field's metadata (``unit``).

The log is read only through :func:`ftic.sim.logfile.read_log` (every check of an untrusted file).
"""

from __future__ import annotations

import csv
import io
import itertools
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ftic.errors import ConfigError, FticError
from ftic.files import FileError, atomic_file, check_output_file, show_path
from ftic.outputs.run import EXPORT_SUFFIXES, MARKER, OUTPUTS
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import scenario_robot
from ftic.sim.logfile import LogError, read_log

__all__ = ["FORMATS", "SUFFIXES", "export_log", "load_log", "read_csv_units", "table"]

#: Output formats, and the file suffix of each.
FORMATS = ("csv", "hdf5", "parquet")
SUFFIXES = EXPORT_SUFFIXES
_EXTRAS = {"hdf5": ("h5py", "hdf5"), "parquet": ("pyarrow", "parquet")}

# unit of each array per kind of joint coordinate: (revolute, prismatic)
_JOINT_UNITS: dict[str, tuple[str, str]] = {
    "q": ("rad", "m"),
    "v": ("rad/s", "m/s"),
    "a": ("rad/s²", "m/s²"),
    "tau": ("N·m", "N"),
    "tau_h": ("N·m", "N"),
    "phi": ("N·m", "N"),
    "e_im": ("N·m", "N"),
    "e_p": ("rad", "m"),
    "q_ref": ("rad", "m"),
    "r": ("", ""),  # the unified error of the active mode: its unit changes with the mode
    "saturated": ("", ""),
}
_SCALARS = {"t": "s", "mode": "", "law": ""}
_ORDER = "t mode law q v a tau tau_h f_h r phi e_im e_p q_ref saturated".split()


def _unit(array: str, kind: str | None) -> str:
    revolute, prismatic = _JOINT_UNITS[array]
    if kind == "prismatic":
        return prismatic
    if kind is None and revolute != prismatic:
        return f"{revolute} or {prismatic}"
    return revolute


def table(
    log: Mapping[str, np.ndarray], joint_types: Sequence[str] | None = None
) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The log's columns (name → 1-D array, in order) and their units (name → unit, ``""``
    for a number without one).

    Args:
        log: arrays as :func:`ftic.sim.logfile.read_log` returns them.
        joint_types: ``"revolute"``, ``"prismatic"`` or ``"continuous"`` per velocity
            coordinate (:attr:`ftic.robot.Robot.joint_types`); without it, a unit that depends
            on the kind of joint is written ``"rad or m"``.
    """
    names = [str(n) for n in np.asarray(log["joint_names"]).tolist()]
    kinds: list[str | None] = list(joint_types) if joint_types is not None else [None] * len(names)
    columns: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for array in _ORDER:
        if array not in log:
            continue
        data = np.asarray(log[array])
        data = data.astype(data.dtype.newbyteorder("="), copy=False)  # Arrow: native order only
        if array in _SCALARS:
            columns[array], units[array] = data, _SCALARS[array]
            continue
        if array == "f_h":
            parts = ["x", "y", "z"] if data.shape[1] == 3 else ["fx", "fy", "fz", "mx", "my", "mz"]
            for i, part in enumerate(parts):
                columns[f"f_h.{part}"] = data[:, i]
                units[f"f_h.{part}"] = "N" if i < 3 else "N·m"
            continue
        labels: list[tuple[str, str]] = []
        if array == "q" and data.shape[1] != len(names):  # continuous joints: cos θ, sin θ
            for name, kind in zip(names, kinds, strict=True):
                if kind == "continuous":
                    labels += [(f"{name}.cos", ""), (f"{name}.sin", "")]
                else:
                    labels.append((name, _unit(array, kind)))
            if len(labels) != data.shape[1]:
                labels = [(str(i), _unit(array, None)) for i in range(data.shape[1])]
        else:
            labels = [(name, _unit(array, kind)) for name, kind in zip(names, kinds, strict=True)]
        for i, (label, unit) in enumerate(labels):
            key = f"{array}.{label}"
            columns[key] = data[:, i].astype(np.int8) if data.dtype == bool else data[:, i]
            units[key] = unit
    return columns, units


def _csv_bytes(columns: dict[str, np.ndarray], units: dict[str, str]) -> bytes:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    head = io.StringIO()
    csv.writer(head, lineterminator="").writerow([units[c] for c in columns])
    out.write(f"# units: {head.getvalue()}\n")
    writer.writerow(list(columns))
    text = [
        (
            np.char.mod("%d", col)
            if np.issubdtype(col.dtype, np.integer)
            else np.char.mod("%.17g", col.astype(float))
        )
        for col in columns.values()
    ]
    for row in zip(*text, strict=True):
        writer.writerow(row)
    return out.getvalue().encode("utf-8")


def read_csv_units(path: str | Path) -> dict[str, str]:
    """The units of a CSV written by :func:`export_log` (column → unit)."""
    with open(path, encoding="utf-8", newline="") as f:
        first, header = f.readline(), f.readline()
    if not first.startswith("# units: "):
        raise ValueError(f"{show_path(path)} has no '# units:' line")
    units = next(csv.reader([first[len("# units: ") :]]))
    names = next(csv.reader([header]))
    return dict(zip(names, units, strict=True))


def _optional(fmt: str) -> Any:
    module, extra = _EXTRAS[fmt]
    try:
        return __import__(module)
    except ImportError:
        raise ConfigError(
            f"--to {fmt} needs {module}: pip install 'ftic[{extra}]' (or pip install {module})"
        ) from None


def export_log(
    folder: str | Path,
    fmt: str,
    out: str | Path | None = None,
    joint_types: Sequence[str] | None = None,
) -> Path:
    """Write ``folder/log.npz`` as a table (:func:`table`) in ``fmt``; returns the file written
    (default ``folder/log.<csv|h5|parquet>``), atomically.

    Raises:
        ConfigError: an unknown format, or the optional package it needs is missing.
        ftic.sim.logfile.LogError: the log is not a valid ftic log.
        OutputExists: the target is a symbolic link, not a regular file, or one of the run's
            own files (``log.npz``, ``scenario.yaml``, …: :func:`~ftic.files.check_output_file`).
        FileError: the target's folder cannot be written.
    """

    if fmt not in FORMATS:
        raise ConfigError(f"unknown export format {fmt!r}; expected one of {', '.join(FORMATS)}")
    lib: Any = _optional(fmt) if fmt in _EXTRAS else None  # before reading anything
    folder = Path(folder)
    target = Path(out) if out is not None else folder / f"log{SUFFIXES[fmt]}"
    check_output_file(target, _run_files(folder), "export")  # before any work
    log = read_log(folder / "log.npz")
    if "joint_names" not in log:  # read_log allows it (ftic view draws without names)
        where = show_path(folder / "log.npz")
        raise LogError(f"{where} is not a valid ftic log: it has no 'joint_names' array")
    if joint_types is not None and len(joint_types) != len(log["joint_names"]):
        joint_types = None  # the scenario's robot is not the log's: units of unknown joints
    columns, units = table(log, joint_types)
    try:
        _write_table(target, fmt, lib, columns, units, log)
    except OSError as exc:  # a full disk, or the library's own write error
        if isinstance(exc, FticError):
            raise
        raise FileError(f"cannot write {show_path(target)}: {exc.strerror or exc}") from None
    return target


def _write_table(
    target: Path, fmt: str, lib: Any, columns: Any, units: Any, log: Mapping[str, Any]
) -> None:
    """Write the table atomically as ``target`` in ``fmt``."""
    with atomic_file(target) as f:
        if fmt == "csv":
            f.write(_csv_bytes(columns, units))
        elif fmt == "hdf5":
            with lib.File(f, "w") as h5:
                keys = []
                for name, col in columns.items():
                    key = name.replace("%", "%25").replace("/", "%2F")
                    h5.create_dataset(key, data=col).attrs["unit"] = units[name]
                    keys.append(key)
                h5.attrs["columns"] = keys
                h5.attrs["dt"] = float(log["dt"]) if "dt" in log else float("nan")
        else:
            import pyarrow as pa
            import pyarrow.parquet as pq

            fields = [
                pa.field(n, pa.from_numpy_dtype(c.dtype), metadata={"unit": units[n]})
                for n, c in columns.items()
            ]
            arrays = [pa.array(c) for c in columns.values()]
            pq.write_table(pa.Table.from_arrays(arrays, schema=pa.schema(fields)), f)


def _run_files(folder: Path) -> list[Path]:
    """The files of the run folder ``folder`` that an export must never replace: what the run
    wrote (its figures included) and its marker."""
    files = [folder / name for name in (*OUTPUTS, MARKER)]
    figures = folder / "figures"
    if figures.is_dir() and not figures.is_symlink():
        files += list(itertools.islice(figures.iterdir(), 10_000))
    return files


#: The categories of :func:`load_log`'s ``mode`` column, in the log's codes (``ftic.Mode``).
MODES = ("AIM", "PIM", "SSM")


def load_log(folder: str | Path, joint_types: Sequence[str] | None = None) -> Any:
    """A run's ``log.npz`` as a pandas DataFrame (``pip install 'ftic[pandas]'``).

    One row per tick, the columns of :func:`table` (``t``, ``mode``, ``law``, ``q.<joint>``…);
    ``mode`` is a categorical of :data:`MODES`. ``df.attrs`` holds ``units`` (column → unit,
    ``""`` for none), ``dt`` [s] and ``joint_names``.

    Args:
        folder: a run folder (or its ``log.npz``).
        joint_types: as for :func:`table`; default: from the folder's ``scenario.yaml`` (its
            robot loaded), else units that depend on the joint are ``"rad or m"``.

    Raises:
        ConfigError: pandas is missing.
        ftic.sim.logfile.LogError: the log is not a valid ftic log.

    Example:
        >>> df = ftic.load_log("results/paper_two_link")
        >>> df[df["mode"] == "PIM"]["e_p.joint1"].abs().max()
    """
    try:
        import pandas as pd
    except ImportError:
        raise ConfigError("load_log needs pandas: pip install 'ftic[pandas]'") from None
    path = Path(folder)
    if path.name == "log.npz":
        path = path.parent
    log = read_log(path / "log.npz")
    if joint_types is None:
        joint_types = _joint_types(path)
    columns, units = table(log, joint_types)
    data: dict[str, Any] = dict(columns)
    data["mode"] = pd.Categorical.from_codes(np.asarray(columns["mode"], dtype=int), MODES)
    frame = pd.DataFrame(data)
    frame.attrs["units"] = units
    frame.attrs["dt"] = float(log["dt"]) if "dt" in log else float("nan")
    frame.attrs["joint_names"] = [str(n) for n in np.asarray(log["joint_names"]).tolist()]
    return frame


def _joint_types(folder: Path) -> list[str] | None:
    """The kinds of the run's joints, from its ``scenario.yaml``; ``None`` if it cannot be
    built (a file that is gone, a robot not on this machine)."""
    try:
        with warnings.catch_warnings():  # the run's own warnings, said when it ran
            warnings.simplefilter("ignore")
            return list(scenario_robot(load_scenario(folder / "scenario.yaml")).joint_types)
    except (FticError, OSError, ValueError):
        return None
