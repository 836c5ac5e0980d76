"""``log.npz``: writing a run's per-tick arrays, and reading one back with every check.

A log is read only through :func:`read_log`, which treats the file as untrusted: before any array
is loaded it reads each member's ``.npy`` header (shape and dtype) from the zip directory, so a
truncated, corrupted or oversized file, a wrong shape or dtype, or a time axis that is not finite
and increasing is one :class:`LogError` line, never a traceback or a huge allocation. Pickled
objects are never loaded.
"""

from __future__ import annotations

import contextlib
import io
import zipfile
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ftic.errors import FticError
from ftic.files import FileError, atomic_file, show_path, write_atomic

#: Most rows a log may have (as many as a run may have ticks).
MAX_ROWS = 5_000_000
#: Most bytes the arrays of a log may take once loaded.
MAX_BYTES = 4_000_000_000
#: Most frames a viewer may draw from one log (at 30 per simulated second: about 9 hours).
MAX_FRAMES = 1_000_000

#: Per-tick arrays and their kinds: ``f`` float, ``i`` integer; their second dimension is
#: ``nq`` (q), ``nv`` (the others), 3 or 6 (f_h) or none (t, mode, law).
ROW_ARRAYS: dict[str, str] = {
    "t": "f",
    "mode": "i",
    "law": "i",
    "q": "f",
    "v": "f",
    "a": "f",
    "tau": "f",
    "tau_h": "f",
    "f_h": "f",
    "r": "f",
    "phi": "f",
    "e_im": "f",
    "e_p": "f",
    "q_ref": "f",
    "saturated": "b",
}
_SCALAR = ("t", "mode", "law")
_VELOCITY = ("v", "a", "tau", "tau_h", "r", "phi", "e_im", "e_p", "saturated")


class LogError(FticError, ValueError):
    """A ``log.npz`` cannot be read or does not hold a valid log."""


#: zlib level of ``log.npz``: 1 compresses a run's arrays within 1 % of the default level 6 (float
#: trajectories barely compress; the NaN and constant columns compress at any level) at about
#: 1.7 times the speed.
COMPRESS_LEVEL = 1


def write_log(
    path: Path, arrays: Mapping[str, np.ndarray], joint_names: Sequence[str], dt: float
) -> None:
    """Write the per-tick ``arrays`` with ``joint_names`` and ``dt`` as a compressed npz.

    The archive (what :func:`numpy.savez_compressed` writes, at :data:`COMPRESS_LEVEL`) is
    compressed straight into a temporary file beside ``path``, which is then renamed over it, as
    :func:`~ftic.files.write_atomic` does and with the same ``0o666 & ~umask`` permissions: a
    reader sees the old log or the new one, never half of one, and the compressed bytes are never
    held in memory as a whole.
    """
    members: dict[str, Any] = {**arrays, "joint_names": np.array(list(joint_names)), "dt": dt}
    with (
        atomic_file(path) as f,
        zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED, compresslevel=COMPRESS_LEVEL) as z,
    ):
        for name, value in members.items():
            with z.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def write_log_from_chunks(
    path: Path, folder: Path, names: Sequence[str], joint_names: Sequence[str], dt: float
) -> None:
    """Write ``log.npz`` from the chunk files of :class:`ChunkWriter` in ``folder``: the file
    :func:`write_log` writes from the joined arrays ``names``, built array by array while
    holding one chunk's array at a time (memory does not grow with the run's length).

    Raises:
        LogError: no chunk, or a chunk that cannot be read or lacks an array.
    """
    files = sorted(folder.glob("*.npz"))
    if not files:
        raise LogError(f"no log chunk in {show_path(folder)}")

    def array(f: Path, name: str) -> np.ndarray:
        try:
            with np.load(f, allow_pickle=False) as data:
                return np.ascontiguousarray(data[name])
        except KeyError:
            raise LogError(f"{show_path(f)} has no {name!r}") from None
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, RuntimeError) as exc:
            raise LogError(f"cannot read {show_path(f)}: {type(exc).__name__}") from None

    rows = sum(len(array(f, "t")) for f in files)
    with (
        atomic_file(path) as out,
        zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED, compresslevel=COMPRESS_LEVEL) as z,
    ):
        for name in names:
            first = array(files[0], name)
            header = np.lib.format.header_data_from_array_1_0(first)
            header["shape"] = (rows, *first.shape[1:])
            with z.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array_header_1_0(member, header)
                member.write(first.tobytes())
                for f in files[1:]:
                    member.write(array(f, name).tobytes())
        for name, value in (("joint_names", np.array(list(joint_names))), ("dt", dt)):
            with z.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


class ChunkWriter:
    """Appends a running log to ``folder`` as numbered chunk files, each written atomically.

    A run killed outright (SIGKILL, power loss) leaves every chunk written before it;
    :func:`read_chunks` joins them. Pass :meth:`write` as ``simulate(on_chunk=…)``.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.count = 0

    def write(self, rows: Mapping[str, np.ndarray]) -> None:
        """Write ``rows`` as the next chunk.

        Raises:
            FileError: the chunk cannot be written (a full disk…), naming it.
        """
        buf = io.BytesIO()
        members: dict[str, Any] = dict(rows)
        np.savez(buf, **members)
        path = self.folder / f"{self.count:06d}.npz"
        try:
            write_atomic(path, buf.getvalue())
        except OSError as exc:
            raise FileError(f"cannot write {show_path(path)}: {exc.strerror or exc}") from None
        self.count += 1

    def remove(self) -> None:
        """Delete the chunks (once the final ``log.npz`` is written)."""
        for f in self.folder.glob("*.npz"):
            f.unlink()
        with contextlib.suppress(OSError):
            self.folder.rmdir()


def read_chunks(folder: str | Path) -> dict[str, np.ndarray]:
    """The rows of every chunk in ``folder``, joined (the log of a run killed mid-way).

    Raises:
        LogError: no chunk, or a chunk that cannot be read.
    """
    files = sorted(Path(folder).glob("[0-9]*.npz"))
    if not files:
        raise LogError(f"{show_path(folder)} holds no log chunks")
    parts: dict[str, list[np.ndarray]] = {}
    for f in files:
        try:
            with np.load(f, allow_pickle=False) as data:
                for name in data.files:
                    parts.setdefault(name, []).append(data[name])
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, RuntimeError) as exc:
            raise LogError(f"cannot read {show_path(f)}: {type(exc).__name__}") from None
    return {name: np.concatenate(arrays) for name, arrays in parts.items()}


def _headers(path: Path) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Shape and dtype of each array of an npz file, read from the headers only."""
    out: dict[str, tuple[tuple[int, ...], np.dtype]] = {}
    with zipfile.ZipFile(path) as z:
        for info in z.infolist():
            if not info.filename.endswith(".npy"):
                raise LogError(f"unexpected member {info.filename!r}")
            with z.open(info) as f:
                version = np.lib.format.read_magic(f)
                read = (
                    np.lib.format.read_array_header_1_0
                    if version == (1, 0)
                    else np.lib.format.read_array_header_2_0
                )
                shape, _, dtype = read(f)
            out[info.filename[:-4]] = (tuple(shape), np.dtype(dtype))
    return out


def _check_headers(
    headers: Mapping[str, tuple[tuple[int, ...], np.dtype]], nq: int | None = None
) -> None:
    if "t" not in headers or "q" not in headers:
        raise LogError(f"it has no {'t' if 't' not in headers else 'q'!r} array")
    n_rows = headers["t"][0][0] if len(headers["t"][0]) == 1 else -1
    if n_rows < 1:
        raise LogError(f"t has shape {headers['t'][0]}, expected (N,) with N ≥ 1")
    if n_rows > MAX_ROWS:
        raise LogError(f"it has {n_rows:,} rows, more than the {MAX_ROWS:,} allowed")
    if nq is None:
        nq = headers["q"][0][1] if len(headers["q"][0]) == 2 else -1
    nv = headers["v"][0][1] if "v" in headers and len(headers["v"][0]) == 2 else nq
    total = 0
    for name, (shape, dtype) in headers.items():
        if dtype.hasobject:
            raise LogError(f"{name} holds Python objects, which are never loaded")
        total += int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
        if name == "dt":
            if shape != () or dtype.kind != "f":
                raise LogError(f"dt has shape {shape} and dtype {dtype}, expected one float")
            continue
        if name == "joint_names":
            if len(shape) != 1 or dtype.kind != "U":
                raise LogError(f"joint_names has shape {shape} and dtype {dtype}")
            if shape[0] != nv:  # one a velocity coordinate (a continuous joint has 2 in q)
                raise LogError(f"joint_names has length {shape[0]}, expected {nv} (a name a joint)")
            continue
        if name not in ROW_ARRAYS:
            continue  # an array of a newer ftic: ignored
        kind = ROW_ARRAYS[name]
        if dtype.kind not in {"i": "iu", "f": "f", "b": "b"}[kind]:
            expected_kind = {"i": "integers", "f": "floats", "b": "booleans"}[kind]
            raise LogError(f"{name} has dtype {dtype}, expected {expected_kind}")
        if name in _SCALAR:
            expected: tuple[Any, ...] = (n_rows,)
        elif name == "f_h":
            expected = (n_rows, shape[1] if len(shape) == 2 and shape[1] in (3, 6) else "3 or 6")
        else:
            expected = (n_rows, nq if name == "q" else nv)  # q_ref is in angles, like v
        if shape != expected or (name == "q" and nq < 1):
            raise LogError(f"{name} has shape {shape}, expected {expected}")
    if total > MAX_BYTES:
        raise LogError(f"its arrays take {total:,} bytes, more than the {MAX_BYTES:,} allowed")


def _check_time(t: np.ndarray, dt: float | None, fps: float) -> None:
    if not np.all(np.isfinite(t)):
        raise LogError("t is not finite")
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise LogError("t is not increasing")
    frames = (t[-1] - t[0]) * fps
    if frames > MAX_FRAMES:
        raise LogError(
            f"t spans {t[-1] - t[0]:.3g} s, more than the {MAX_FRAMES / fps:.3g} s a viewer draws"
        )
    if dt is not None:
        if not (np.isfinite(dt) and dt > 0):
            raise LogError(f"dt is {dt}, expected a positive number")
        if len(t) > 1 and not np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-12):
            raise LogError("t is not spaced by dt")


def read_log(path: str | Path, fps: float = 30.0, nq: int | None = None) -> dict[str, np.ndarray]:
    """Read and check a ``log.npz``; returns its arrays by name.

    Args:
        path: the file.
        fps: frames per simulated second a viewer will draw (bounds the time span).
        nq: the robot's configuration size, if known (checked against ``q``).

    Raises:
        LogError: one line naming the file and what is wrong with it.
    """
    path = Path(path)
    where = show_path(path)
    try:
        headers = _headers(path)
        _check_headers(headers, nq)
        with np.load(path, allow_pickle=False) as data:
            log = {name: data[name] for name in data.files}
        dt = float(log["dt"]) if "dt" in log else None
        _check_time(np.asarray(log["t"]), dt, fps)
    except LogError as exc:
        raise LogError(f"{where} is not a valid ftic log: {exc}") from None
    except FileNotFoundError:
        raise LogError(f"{where} not found") from None
    except (
        OSError,
        ValueError,
        EOFError,
        KeyError,
        zipfile.BadZipFile,
        zlib.error,
        RuntimeError,
    ) as exc:
        raise LogError(f"cannot read {where}: {type(exc).__name__}: {str(exc)[:120]}") from None
    return log
