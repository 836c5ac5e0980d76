"""Where a robot's URDF comes from and how Pinocchio reads it: names and paths resolved
(:func:`resolve_urdf`), the parser's console output captured into one-line errors, and the joints
ftic cannot run refused."""

from __future__ import annotations

import contextlib
import difflib
import errno
import os
import re
import stat
import sys
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import pinocchio as pin

from ftic.errors import RobotError
from ftic.files import abridged, quoted, show_path
from ftic.resources import data_dir
from ftic.robot.example_data import (
    MAX_URDF_BYTES,
    example_robot_data_dir,
    listed_names,
    model_files,
    model_path,
)
from ftic.robot.urdf_text import read_xml


def example_robot_names() -> list[str]:
    """Every name :func:`resolve_urdf` accepts for an ``example-robot-data`` model: the names of
    its Python loaders (``ur5``, ``kinova``, ``talos_arm``…) and the file stems (``ur5_robot``,
    ``talos_left_arm``…). See :mod:`ftic.robot.catalogue`."""
    return sorted(model_files().names)


_CAPTURE_LIMIT = 64 * 1024  # bytes of the URDF parser's console output that are read back


def _hint() -> str:
    return "expected a URDF file or one of example-robot-data's robots: " + ", ".join(
        listed_names()
    )


def _stat(path: Path) -> tuple[os.stat_result | None, str | None]:
    """``os.stat(path)``, else why not: ``(None, None)`` means nothing is there."""
    name = str(path)
    if "\0" in name:
        return None, "is not a valid path (it contains a NUL byte)"
    try:
        return os.stat(path), None
    except UnicodeError:
        return None, "is not a valid path (it has a character the file system cannot encode)"
    except ValueError as exc:  # pragma: no cover - NUL bytes are caught above
        return None, f"is not a valid path ({exc})"
    except OSError as exc:
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            return None, None
        if exc.errno == errno.ELOOP:
            return None, "is a loop of symbolic links"
        if exc.errno == errno.ENAMETOOLONG:
            return None, "is a path too long for the file system"
        return None, f"cannot be read ({exc.strerror or type(exc).__name__})"


def _file_kind(mode: int) -> str:
    for test, kind in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a named pipe (FIFO)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return kind
    return "not a regular file"  # pragma: no cover - door, whiteout…


def shipped_robot(name: str) -> Path | None:
    """The shipped ``robots/<name>.urdf``, if ``name`` is a plain name of one."""

    if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", name) or name.endswith(".urdf"):
        return None
    try:
        path = data_dir() / "robots" / f"{name}.urdf"
    except FileNotFoundError:
        return None
    return path if path.is_file() else None


def resolve_urdf(source: str | Path, base: Path | None = None) -> tuple[Path, tuple[str, ...]]:
    """Find a URDF: a file path (relative to ``base``), else the name of one of ftic's shipped
    robot files (``two_link``, ``two_link_nominal``: ``robots/<name>.urdf``), else an
    ``example-robot-data`` name (any name of :func:`ftic.robot.example_data.model_files`: ``ur5``,
    ``ur5_robot``, ``talos_arm``…).

    A path is only opened if it is a readable regular file of at most :data:`MAX_URDF_BYTES`
    (so a FIFO never blocks and ``/dev/zero`` is never read).

    Returns:
        The URDF path and the package directories for its meshes.

    Raises:
        RobotError: nothing usable by that name (not found, not a regular file, too large,
            unreadable, a symbolic link loop, a NUL byte or unencodable character in the path…).
    """
    if not isinstance(source, str | Path):
        raise RobotError(
            f"robot {quoted(source)} is a {type(source).__name__}, not a name: {_hint()}"
        )
    path = Path(source)
    if base is not None and not path.is_absolute():
        path = base / path
    st, problem = _stat(path)
    if st is not None and stat.S_ISREG(st.st_mode):
        if st.st_size > MAX_URDF_BYTES:
            raise RobotError(
                f"URDF {quoted(path)} is {st.st_size / 2**20:.1f} MB: expected a URDF file of at "
                f"most {MAX_URDF_BYTES // 2**20} MB"
            )
        if not os.access(path, os.R_OK):
            raise RobotError(f"URDF {quoted(path)} is not readable: expected a readable URDF file")
        return path, (str(path.parent),)
    name = str(source)
    shipped = shipped_robot(name)
    if shipped is not None:
        return shipped, (str(shipped.parent),)
    found = model_path(name)
    if found is not None:
        return found, (str(example_robot_data_dir().parent),)
    if st is not None:
        raise RobotError(
            f"robot {quoted(name)} is {_file_kind(st.st_mode)}, not a URDF file: {_hint()}"
        )
    if problem is not None:
        raise RobotError(f"robot {quoted(name)} {problem}: {_hint()}")
    raise _not_found(name, path)


#: File name endings that make a robot that is not found a missing file rather than a name.
_URDF_SUFFIXES = (".urdf", ".xml", ".xacro", ".sdf")


def _not_found(name: str, path: Path) -> RobotError:
    """A missing file (a name with a folder or a URDF suffix), said with its whole path; else
    an unknown name, with the closest names first."""
    if "/" in name or os.sep in name or name.lower().endswith(_URDF_SUFFIXES):
        where = repr(str(path)) if len(str(path)) <= 1024 else show_path(path)
        shown = repr(name) if len(name) <= 1024 else show_path(name)
        looked = "" if str(path) == name else f" (looked for {where})"
        return RobotError(
            f"URDF file {shown} not found{looked}: expected the path of an existing URDF "
            "file, or a robot name ('ftic robots' lists them)"
        )
    close = difflib.get_close_matches(name, listed_names(), n=3, cutoff=0.66)
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    return RobotError(f"robot {quoted(name)} not found: {hint}{_hint()}")


_fd2_lock = threading.Lock()


@contextlib.contextmanager
def _capture_fd2() -> Iterator[list[str]]:
    """Send what is written to file descriptor 2 meanwhile to a temporary file.

    Pinocchio's URDF parser (urdfdom, C++) prints its ``Error:`` lines straight to fd 2, past
    ``sys.stderr``. Inside this context they go to a temporary file instead, whose text is
    appended to the yielded list on exit; fd 2 is restored in any case. Whatever else the process
    writes to fd 2 meanwhile (another thread) is captured too. If fd 2 is closed or no temporary
    file can be made, nothing is captured.
    """
    captured: list[str] = []
    with _fd2_lock, contextlib.ExitStack() as stack:
        try:
            os.fstat(2)
            tmp = stack.enter_context(tempfile.TemporaryFile())
        except OSError:  # no fd 2 (nothing can reach a console then) or no temporary folder
            tmp = None
        if tmp is None:
            yield captured
            return
        with contextlib.suppress(Exception):  # sys.stderr may be None, closed or replaced
            sys.stderr.flush()
        saved = os.dup(2)
        try:
            os.dup2(tmp.fileno(), 2)
            try:
                yield captured
            finally:
                os.dup2(saved, 2)
        finally:
            os.close(saved)
        tmp.seek(0)
        captured.append(tmp.read(_CAPTURE_LIMIT).decode("utf-8", "replace"))


def _parser_errors(text: str) -> list[str]:
    """The messages of urdfdom's ``Error:`` lines (without their ``at line … in …`` lines)."""
    errors: list[str] = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("Error:"):
            message = " ".join(line[len("Error:") :].split())
            if message and message not in errors:
                errors.append(message)
    return errors


def _build_model(urdf: Path) -> pin.Model:
    """Parse ``urdf``; the parser's console output becomes part of the error, never printed."""
    failure: Exception | None = None
    model: pin.Model | None = None
    with _capture_fd2() as captured:
        try:
            model = pin.buildModelFromUrdf(str(urdf))
        except Exception as exc:  # RuntimeError, ValueError, Boost.Python.ArgumentError…
            failure = exc
    errors = _parser_errors("".join(captured))
    reason = abridged("; ".join(errors[:2]), 200)
    if model is None:
        text = str(failure).strip()
        reason = reason or abridged(text.splitlines()[0] if text else type(failure).__name__, 200)
        raise RobotError(
            f"cannot load URDF {quoted(urdf)}: {reason}{_xacro_hint(urdf)}"
        ) from failure
    if errors:  # urdfdom skips an element it cannot read (a link's inertial…) and goes on
        raise RobotError(
            f"cannot load URDF {quoted(urdf)}: {reason} (the parser skipped what it could not "
            f"read){_xacro_hint(urdf)}"
        )
    return model


def _xacro_hint(urdf: Path) -> str:
    """The way out for a xacro file (named ``.xacro``, or with ``xacro:`` elements): expand it."""
    try:
        xacro = urdf.name.endswith(".xacro") or any(
            el.tag.startswith("xacro:") for el in read_xml(urdf).iter()
        )
    except (OSError, ValueError):
        xacro = urdf.name.endswith(".xacro")
    if not xacro:
        return ""
    return (
        f"; it is a xacro file: expand it into a URDF first (xacro {urdf.name} > robot.urdf, "
        "with ROS's xacro package, or pip's xacro) and load that"
    )


_MULTI_DOF = {
    "JointModelFreeFlyer": "a floating (free-flyer) joint",
    "JointModelPlanar": "a planar joint",
    "JointModelSpherical": "a spherical joint",
    "JointModelSphericalZYX": "a spherical joint",
    "JointModelTranslation": "a 3-D translation joint",
}


def _check_arm(model: pin.Model, urdf: Path) -> None:
    """Refuse joints with several velocities: ftic runs revolute, prismatic and continuous ones."""
    for j in list(model.joints)[1:]:
        if j.nv == 1 and j.nq in (1, 2):  # revolute, prismatic, continuous ([cos θ, sin θ])
            continue
        kind = _MULTI_DOF.get(j.shortname(), f"a {j.shortname()} joint")
        raise RobotError(
            f"joint {quoted(model.names[j.id])} of {quoted(urdf)} is {kind} "
            f"(nq = {j.nq}, nv = {j.nv}): "
            "ftic supports revolute, prismatic and continuous joints (one velocity each)"
        )
