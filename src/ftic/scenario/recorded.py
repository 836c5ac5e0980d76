"""Recorded signals: a force-sensor log or a reference trajectory read from a CSV or NPZ file.

The scenario form (see :func:`ftic.scenario.specs.parse_signal`)::

    force:
      file:
        path: data/push.csv         # relative to the scenario file
        time: t                     # the time column (CSV) or array (NPZ) [s]; default t
        columns: [fx, fy, fz]       # value columns: names or 0-based indices (CSV), array names
                                    # of 1-D arrays or one 2-D array (NPZ)
        interpolation: linear       # hold | linear | cubic (natural spline: q̇, q̈ for references)
        outside: error              # hold | error: outside the recorded span
        header: true                # CSV: the first row names the columns

Files are untrusted data: they are read through :func:`ftic.files.read_bytes` (regular files of
at most :data:`MAX_FILE_BYTES`), NPZ archives with ``allow_pickle=False`` after their members'
uncompressed sizes are checked, and nothing in them is ever executed. Every problem is one
:class:`RecordingError` line naming the file and the row: a missing file, times that do not
increase (unsorted or duplicate), NaN or infinite cells, a row with the wrong number of cells,
a cell that is not a number, too many rows or bytes.

CSV: comma-separated, ``#`` starts a comment line, blank lines are skipped; rows are named by
their line number in the file (1-based). NPZ: rows are named by their 0-based index.
"""

from __future__ import annotations

import hashlib
import io
import math
import re
import zipfile
from collections import OrderedDict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ftic.errors import FticError
from ftic.files import FileError, brief, read_bytes, show_path

#: Largest recording file [bytes] (a 1 kHz, 7-column CSV of an hour is about 250 MB: cut it).
MAX_FILE_BYTES = 50_000_000
#: Most uncompressed bytes of the arrays of an NPZ recording, and most bytes reading it may
#: allocate: the arrays used as float64 (the value arrays twice, joined), from their headers.
MAX_ARRAY_BYTES = 400_000_000
#: Most rows (samples) of a recording.
MAX_ROWS = 2_000_000
#: Most bytes of parsed recordings a process keeps, so that the points of a sweep (each loads
#: its scenario) parse a recording once: by the file's SHA-256 and how it is read.
CACHE_BYTES = 64_000_000
_parsed: OrderedDict[tuple[Any, ...], tuple[np.ndarray, np.ndarray]] = OrderedDict()


class RecordingError(FticError, ValueError):
    """A recording cannot be read or holds bad data (the message names the file and row)."""


Column = str | int


def read_recording(
    file: Path,
    time: Column,
    columns: Column | Sequence[Column],
    *,
    header: bool = True,
    shown: str | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Times ``(N,)`` and values ``(N, k)`` of a recording, every row checked.

    Args:
        file: the CSV (``.csv``) or NPZ (``.npz``) file.
        time: the time column or array.
        columns: the value columns or arrays.
        header: a CSV's first row names its columns.
        shown: how to name the file in messages (default: its path).

    Raises:
        RecordingError: naming the file and, for bad data, the row.
    """
    name = show_path(shown if shown is not None else file)
    try:
        data = read_bytes(file, MAX_FILE_BYTES, "recording")
    except FileError as exc:
        raise RecordingError(str(exc)) from None
    suffix = file.suffix.lower()
    how = tuple((type(c), c) for c in (time, *_column_list(columns)))
    key = (hashlib.sha256(data).digest(), suffix, how, header, MAX_ROWS, MAX_ARRAY_BYTES)
    if key in _parsed:
        _parsed.move_to_end(key)
        times, values = _parsed[key]
        return times.copy(), values.copy()
    times, values = _parse(data, name, suffix, time, columns, header)
    _keep(key, times, values)
    return times.copy(), values.copy()


def _keep(key: tuple[Any, ...], times: np.ndarray, values: np.ndarray) -> None:
    """Cache a parsed recording, dropping the least recently used past :data:`CACHE_BYTES`."""
    size = times.nbytes + values.nbytes
    if size > CACHE_BYTES:
        return
    _parsed[key] = (times, values)
    while sum(t.nbytes + v.nbytes for t, v in _parsed.values()) > CACHE_BYTES:
        _parsed.popitem(last=False)


def _parse(
    data: bytes,
    name: str,
    suffix: str,
    time: Column,
    columns: Column | Sequence[Column],
    header: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """The checked times and values of a recording's bytes (see :func:`read_recording`)."""
    if suffix == ".npz":
        times, values, rows = _npz(data, name, time, columns)
    elif suffix in (".csv", ".txt"):
        times, values, rows = _csv(data, name, time, columns, header)
    else:
        raise RecordingError(f"recording {name}: expected a .csv or .npz file")
    if len(times) < 2:
        raise RecordingError(f"recording {name}: {len(times)} rows of data, at least 2 needed")
    steps = np.diff(times)
    bad = np.flatnonzero(~(steps > 0))
    if len(bad):
        i = int(bad[0]) + 1
        what = "repeats" if times[i] == times[i - 1] else "is before"
        raise RecordingError(
            f"recording {name}: {rows(i)}: time {times[i]:.9g} {what} the previous row's "
            f"{times[i - 1]:.9g} ({rows(i - 1)}); times must increase strictly"
        )
    return times, values


def _column_list(columns: Column | Sequence[Column]) -> list[Column]:
    return [columns] if isinstance(columns, str | int) else list(columns)


#: A number in a CSV cell: ASCII digits, an optional sign, point and exponent (and nan, inf,
#: which are then refused by name).
_DECIMAL = re.compile(
    r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf(?:inity)?|nan)", re.ASCII | re.IGNORECASE
)


def _csv(
    data: bytes, name: str, time: Column, columns: Column | Sequence[Column], header: bool
) -> tuple[np.ndarray, np.ndarray, Any]:
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise RecordingError(f"recording {name}: not UTF-8 text (byte {exc.start})") from None
    wanted = [time, *_column_list(columns)]
    lines = [  # lines end at \n (or \r\n) only: not at U+2028, \x0c… as str.splitlines() does
        (n, line.removesuffix("\r"))
        for n, line in enumerate(text.split("\n"), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        raise RecordingError(f"recording {name}: no rows")
    names: list[str] | None = None
    if header:
        _, first = lines.pop(0)
        names = [c.strip() for c in first.split(",")]
        width = len(names)
    else:
        width = len(lines[0][1].split(",")) if lines else 0
    index: list[int] = []
    for c in wanted:
        if isinstance(c, str):
            if names is None:
                raise RecordingError(
                    f"recording {name}: column {brief(c)} named, but header is false; give "
                    "0-based indices"
                )
            if c not in names:
                raise RecordingError(
                    f"recording {name}: no column {brief(c)}; its columns are {', '.join(names)}"
                )
            index.append(names.index(c))
        else:
            if not 0 <= c < width:
                raise RecordingError(
                    f"recording {name}: column index {c} out of range: rows have {width} cells"
                )
            index.append(c)
    if len(lines) > MAX_ROWS:
        raise RecordingError(
            f"recording {name}: {len(lines):,} rows, more than the {MAX_ROWS:,} allowed"
        )
    labels = [names[i] if names else str(i) for i in index]
    out = np.empty((len(lines), len(index)))
    line_numbers = np.empty(len(lines), dtype=np.int64)
    for r, (n, line) in enumerate(lines):
        cells = line.split(",")
        if len(cells) != width:
            expected = "as the header" if header else "as the first row"
            raise RecordingError(
                f"recording {name}: line {n}: {len(cells)} cells, expected {width} {expected}"
            )
        line_numbers[r] = n
        for j, i in enumerate(index):
            cell = cells[i].strip()
            try:
                if not _DECIMAL.fullmatch(cell):  # float() takes '1_000' and other scripts' digits
                    raise ValueError(cell)
                x = float(cell)
            except ValueError:
                raise RecordingError(
                    f"recording {name}: line {n}, column {labels[j]}: {brief(cell)} is not a "
                    "number: expected a decimal number of digits 0-9 (as -2.5e-3), no '_'"
                ) from None
            if not math.isfinite(x):
                kind = "NaN" if math.isnan(x) else "not finite"
                raise RecordingError(
                    f"recording {name}: line {n}, column {labels[j]}: {cell} is {kind}"
                )
            out[r, j] = x
    return out[:, 0], out[:, 1:], lambda r: f"line {int(line_numbers[r])}"


#: What reading a corrupt NPZ raises: ``NotImplementedError`` (a RuntimeError) for a zip
#: version or compression method zipfile lacks, ``RuntimeError`` for an encrypted member.
_ZIP_ERRORS = (OSError, ValueError, EOFError, zipfile.BadZipFile, RuntimeError)


def _headers(z: zipfile.ZipFile) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """The shape and dtype of each ``.npy`` member of an NPZ archive, read from its header
    alone (nothing allocated from it); a member without an npy header is left out."""
    out = {}
    readers = {
        (1, 0): np.lib.format.read_array_header_1_0,
        (2, 0): np.lib.format.read_array_header_2_0,
    }
    for info in z.infolist()[:10_000]:
        if not info.filename.endswith(".npy"):
            continue
        try:
            with z.open(info) as f:
                read = readers.get(np.lib.format.read_magic(f))
                if read is not None:
                    shape, _, dtype = read(f)
                    out[info.filename[:-4]] = (tuple(int(n) for n in shape), np.dtype(dtype))
        except (OSError, ValueError, TypeError, EOFError, zipfile.BadZipFile, RuntimeError):
            continue
    return out


def _float_bytes(name: str, key: str, header: tuple[tuple[int, ...], np.dtype] | None) -> int:
    """The bytes array ``key`` takes as float64, from its npy ``header`` (:func:`_headers`).

    Raises:
        RecordingError: it has no header, holds no numbers, or has more than 2 dimensions.
    """
    if header is None:
        raise RecordingError(f"recording {name}: array {key} is not a .npy array")
    shape, dtype = header
    if dtype.kind not in "iuf":
        raise RecordingError(f"recording {name}: array {key} holds {dtype}, expected numbers")
    if len(shape) > 2:
        raise RecordingError(
            f"recording {name}: array {key} has shape {brief(shape)}, expected (N,) or (N, k)"
        )
    return 8 * math.prod(shape)


def _npz(
    data: bytes, name: str, time: Column, columns: Column | Sequence[Column]
) -> tuple[np.ndarray, np.ndarray, Any]:
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            total = sum(info.file_size for info in z.infolist())
            headers = _headers(z) if total <= MAX_ARRAY_BYTES else {}
        if total > MAX_ARRAY_BYTES:
            raise RecordingError(
                f"recording {name}: its arrays take {total:,} bytes, more than the "
                f"{MAX_ARRAY_BYTES:,} allowed"
            )
        archive = np.load(io.BytesIO(data), allow_pickle=False)
    except RecordingError:
        raise
    except _ZIP_ERRORS as exc:
        raise RecordingError(
            f"recording {name}: not a readable .npz archive ({type(exc).__name__})"
        ) from None

    budget = [MAX_ARRAY_BYTES]  # bytes the arrays asked for may still allocate

    def array(key: Column, copies: int = 2) -> np.ndarray:
        if not isinstance(key, str) or key not in archive.files:
            raise RecordingError(
                f"recording {name}: no array {brief(key)}; its arrays are "
                f"{', '.join(archive.files)}"
            )
        budget[0] -= copies * _float_bytes(name, key, headers.get(key))
        if budget[0] < 0:
            raise RecordingError(
                f"recording {name}: array {key} has shape {brief(headers[key][0])}; as float64 "
                f"the arrays read take more than the {MAX_ARRAY_BYTES:,} bytes allowed"
            )
        try:
            a = archive[key]
        except _ZIP_ERRORS as exc:
            raise RecordingError(
                f"recording {name}: array {key} cannot be read ({type(exc).__name__})"
            ) from None
        if a.dtype.kind not in "iuf":
            raise RecordingError(f"recording {name}: array {key} holds {a.dtype}, expected numbers")
        return a.astype(float, copy=False)

    with archive:
        t = array(time, copies=1)
        if t.ndim != 1:
            raise RecordingError(f"recording {name}: {time} has shape {t.shape}, expected (N,)")
        if len(t) > MAX_ROWS:
            raise RecordingError(
                f"recording {name}: {len(t):,} rows, more than the {MAX_ROWS:,} allowed"
            )
        keys = _column_list(columns)
        parts = []
        for key in keys:
            a = array(key)
            if a.ndim == 1:
                a = a[:, None]
            if a.ndim != 2 or len(a) != len(t):
                raise RecordingError(
                    f"recording {name}: array {key} has shape {a.shape}, expected ({len(t)},) "
                    f"or ({len(t)}, k), as many rows as {time}"
                )
            parts.append(a)
        values = np.concatenate(parts, axis=1) if parts else np.zeros((len(t), 0))
    for label, a in ((time, t[:, None]), *zip(keys, parts, strict=True)):
        bad = ~np.isfinite(a)
        if bad.any():
            r = int(np.flatnonzero(bad.any(axis=1))[0])
            kind = "NaN" if np.isnan(a[r]).any() else "not finite"
            raise RecordingError(f"recording {name}: row {r} of {label} is {kind}")
    return t, values, lambda r: f"row {r}"
