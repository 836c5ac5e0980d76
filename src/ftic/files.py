"""Careful file handling: bounded reads, atomic writes, folder locks and swaps.

The bottom of the house (standard library only): the scenario reader, the log writer and the run
folders of :mod:`ftic.outputs.run` build on it. Every failure a user can cause is an
:class:`~ftic.errors.FticError` with one line naming the path.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import os
import reprlib
import stat
import tempfile
from collections.abc import Collection, Iterator
from pathlib import Path
from typing import BinaryIO

from ftic.errors import FticError, OutputExists

_repr = reprlib.Repr()
_repr.maxstring = _repr.maxother = 80
_repr.maxlist = _repr.maxdict = 8
_repr.maxlevel = 3


def brief(value: object) -> str:
    """``repr(value)``, shortened to about 80 characters (for quoting input in errors)."""
    return _repr.repr(value)


def quoted(value: object) -> str:
    """A user-supplied value quoted for a message, ``repr``-style, shortened to ~80 characters
    (a path as its text)."""
    return brief(str(value) if isinstance(value, Path) else value)


def abridged(text: str, limit: int = 80) -> str:
    """``text`` cut in the middle to ``limit`` characters (for names an error quotes itself)."""
    if len(text) <= limit:
        return text
    keep = (limit - 3) // 2
    return text[:keep] + "..." + text[len(text) - keep :]


_path_repr = reprlib.Repr()
_path_repr.maxstring = 300


def show_path(path: str | Path) -> str:
    """A path quoted for a message: ``repr`` (no raw control characters), cut at 300 characters."""
    return _path_repr.repr(str(path))


class FileError(FticError, OSError):
    """A file cannot be read or written (missing, not a regular file, too large, disk full…)."""


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def open_regular(path: Path, flags: int, mode: int = 0o666) -> int:
    """``os.open(path, flags, mode)`` for a file ftic owns beside its outputs (a lock, a
    journal), never through a symbolic link (``O_NOFOLLOW``: in a shared folder another user
    can plant one to make ftic truncate or append to their victim) and never a FIFO or device
    (opened non-blocking, then checked). Returns the descriptor.

    Raises:
        FileError: ``path`` is a symbolic link, or not a regular file.
        OSError: it cannot be opened otherwise.
    """
    flags |= os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags, mode)
    except OSError as exc:
        if exc.errno == errno.ELOOP or (exc.errno == errno.ENXIO and path.is_fifo()):
            what = "a symbolic link" if path.is_symlink() else "not a regular file"
            raise FileError(f"{show_path(path)} is {what}: refused") from None
        raise
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise FileError(f"{show_path(path)} is not a regular file: refused")
    return fd


def read_regular(path: Path, cap: int, *, nofollow: bool = False) -> bytes:
    """The bytes of the regular file at ``path``, at most ``cap`` of them (``nofollow``: a
    symbolic link is refused, for callers that pass a path already resolved).

    Devices, FIFOs and the like are refused before they are opened (``/dev/zero`` is never read),
    and again on the opened file, in case it was swapped in between.

    Raises:
        ValueError: not a regular file, or larger than ``cap``.
        OSError: it cannot be read.
    """
    if not path.is_file():
        raise ValueError("not a regular file")
    if path.stat().st_size > cap:
        raise ValueError(f"larger than {cap} bytes")
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    if nofollow:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    fd = os.open(path, flags)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ValueError("not a regular file")
        chunks, size = [], 0
        while size <= cap:
            chunk = os.read(fd, min(1 << 20, cap + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > cap:
        raise ValueError(f"larger than {cap} bytes")
    return b"".join(chunks)


def read_bytes(path: Path, limit: int, what: str = "file") -> bytes:
    """The content of a regular file of at most ``limit`` bytes.

    FIFOs, devices and folders are refused without being opened (a FIFO never blocks), and no
    more than ``limit + 1`` bytes are ever read.

    Raises:
        FileError: naming ``what`` and the path.
    """
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            raise FileError(f"{what} {show_path(path)} is {kind}")
        if st.st_size > limit:
            raise FileError(
                f"{what} {show_path(path)} is {st.st_size:,} bytes, more than the {limit:,} allowed"
            )
        data = read_regular(path, limit)  # checked again on the opened file: it can be swapped
    except FileError:
        raise
    except ValueError as exc:
        if "\0" in str(path):  # a NUL byte in the path
            raise FileError(f"cannot read {what} {show_path(path)}: invalid path") from None
        raise FileError(f"{what} {show_path(path)} is {exc}") from None
    except FileNotFoundError:
        raise FileError(f"{what} {show_path(path)} not found") from None
    except OSError as exc:
        raise FileError(f"cannot read {what} {show_path(path)}: {_reason(exc)}") from None
    return data


def read_text(path: Path, limit: int, what: str = "file") -> str:
    """:func:`read_bytes` decoded as UTF-8.

    Raises:
        FileError: naming ``what`` and the path (also for bytes that are not UTF-8).
    """
    data = read_bytes(path, limit, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FileError(
            f"cannot read {what} {show_path(path)}: not UTF-8 text (byte {exc.start})"
        ) from None


def check_output_file(path: Path, inputs: Collection[Path] = (), what: str = "output") -> None:
    """Refuse, before any work starts, an output file that writing would destroy or hang on (the
    rules of ``ftic run``'s folder, for one file): a symbolic link (never written through, nor
    silently replaced), anything but a regular file (a FIFO, a folder, a device), one of
    ``inputs`` (a file the command reads, or a run's own outputs), or a place that cannot be
    written (found now, not after the work).

    Raises:
        OutputExists: a link, not a regular file, or one of ``inputs``.
        FileError: its folder cannot be created or written.
    """
    shown = show_path(path)
    if path.is_symlink():
        raise OutputExists(f"{what} {shown} is a symbolic link: refused; choose another path")
    if os.path.lexists(path) and not path.is_file():
        raise OutputExists(f"{what} {shown} exists and is not a regular file: refused")
    try:
        target = path.parent.resolve() / path.name
        clash = any(target == Path(p).resolve() for p in inputs)
    except (OSError, RuntimeError) as exc:
        raise FileError(f"cannot write {what} {shown}: {exc}") from None
    if clash:
        raise OutputExists(
            f"{what} {shown} is an input of this command, which writing it would destroy; "
            "choose another path"
        )
    folder = target.parent
    while not os.path.lexists(folder) and folder != folder.parent:
        folder = folder.parent  # atomic_file makes the missing folders
    if not folder.is_dir():
        raise FileError(f"cannot write {what} {shown}: {show_path(folder)} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise FileError(f"cannot write {what} {shown}: {os.strerror(errno.EACCES)}")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_file(path: Path) -> Iterator[BinaryIO]:
    """A binary file that becomes ``path`` when the block ends, atomically.

    It is a temporary file in the same folder, renamed over ``path`` at the end (with the
    permissions ``0o666 & ~umask`` a plain ``open`` would give), and deleted if the block
    raises: a reader sees the old file or the new one, never half of one. An ``OSError`` of
    the temporary file, or of no file (a full disk), is raised as one of ``path``.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            yield f
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        if exc.filename not in (None, tmp) or isinstance(exc, FticError) or not exc.errno:
            raise
        # a full disk while writing names the file asked for, not the temporary one (or none)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through :func:`atomic_file`."""
    with atomic_file(path) as f:
        f.write(data)


class FolderLock:
    """An exclusive, non-blocking ``flock`` that one run holds on its output folder.

    The lock is on a hidden file beside the folder (``.<name>.lock``), so that it survives the
    folder being swapped. The kernel releases it when the process ends, however it ends.

    Raises:
        FileError: another process holds the lock (naming its pid), or the lock file cannot be
            created, or is a symbolic link or not a regular file (:func:`open_regular`).
    """

    def __init__(self, folder: Path) -> None:
        self.path = folder.parent / f".{folder.name}.lock"
        self.folder = folder
        self._fd: int | None = None

    def __enter__(self) -> FolderLock:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = open_regular(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        except FileError:
            raise
        except (OSError, ValueError) as exc:
            reason = _reason(exc) if isinstance(exc, OSError) else "invalid path"
            if isinstance(exc, FileExistsError):  # a file where a parent folder should be
                reason = os.strerror(errno.ENOTDIR)
            raise FileError(
                f"cannot create output folder {show_path(self.folder)}: {reason}"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EACCES):
                who = f" (pid {holder})" if holder.isdigit() else ""
                raise FileError(
                    f"output folder {show_path(self.folder)} is in use by another ftic run{who}; "
                    "wait for it or choose another --out"
                ) from None
            raise FileError(f"cannot lock {show_path(self.path)}: {_reason(exc)}") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fd is not None:
            os.ftruncate(self._fd, 0)
            os.close(self._fd)  # closing releases the lock
            self._fd = None


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def exchange(a: Path, b: Path) -> None:
    """Swap two existing folders atomically (Linux ``renameat2(RENAME_EXCHANGE)``).

    Where the kernel or the file system cannot, falls back to two renames through a third name
    (a crash in between leaves both folders, under the two names, intact).
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        renameat2 = None
    if renameat2 is not None:
        rc = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
        if rc == 0:
            return
        err = ctypes.get_errno()
        if err not in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
            raise OSError(err, os.strerror(err), str(a))
    aside = a.with_name(a.name + ".swap")
    os.rename(b, aside)
    os.rename(a, b)
    os.rename(aside, a)
