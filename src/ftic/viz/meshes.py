"""Mesh and URDF files read as untrusted input, for the viewer (:mod:`ftic.viz.scene`).

**Mesh folder rule.** A mesh is read only if its real path (symlinks resolved) lies under the
URDF's folder or one of the robot's ``package_dirs``, names a regular file of at most
:data:`MESH_MAX_BYTES`, is STL, COLLADA or OBJ and parses as one (COLLADA without a DOCTYPE; its
images, which a browser would fetch, are removed). Meshes resolve as Pinocchio resolves them:
``package://p/x`` as ``<dir>/p/x`` for each package dir, ``file:///x`` as ``/x``, relative
paths against the package dirs then the URDF's folder. Any other mesh (outside those folders,
missing, a device or FIFO, too large, corrupt, another URL) is an
:class:`~ftic.errors.FticWarning` and a placeholder (:class:`Mesh` without data). XML is parsed
with entity declarations refused (:func:`parse_xml`).
"""

from __future__ import annotations

import math
import os
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from ftic.errors import FticWarning
from ftic.files import read_regular
from ftic.robot.urdf_text import parse_xml

#: A mesh file larger than this is drawn as a placeholder box (it would be inlined in the page).
MESH_MAX_BYTES = 32_000_000
_MESH_FORMATS = (".stl", ".dae", ".obj")


def _warn(message: str) -> None:
    warnings.warn(message, FticWarning, stacklevel=3)


_FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_STL_VERTEX = re.compile(rf"^\s*vertex\s+{_FLOAT}\s+{_FLOAT}\s+{_FLOAT}\s*$", re.M)


def _check_stl(data: bytes) -> None:
    """Raise ``ValueError`` unless ``data`` is an STL that three.js's loader reads."""
    if len(data) >= 84:  # binary: three.js requires the exact size for the triangle count
        n = int.from_bytes(data[80:84], "little")
        if n > 0 and len(data) == 84 + 50 * n:
            return
    if 0 <= data[:9].find(b"solid") <= 4:  # ASCII, as three.js detects it
        try:
            text = data.decode("ascii")
        except UnicodeDecodeError:
            text = ""
        n = len(_STL_VERTEX.findall(text))
        if n and n % 3 == 0 and n == len(re.findall(r"\bvertex\b", text)) and "endsolid" in text:
            return
    raise ValueError("not a valid STL file")


def _check_obj(data: bytes) -> None:
    """Raise ``ValueError`` unless ``data`` is a Wavefront OBJ with vertices and faces."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError("not a valid OBJ file (not UTF-8 text)") from None
    nv = nf = top = 0
    for line in text.splitlines():
        parts = line.split()
        try:
            if parts[:1] == ["v"]:
                if len(parts) < 4 or not all(math.isfinite(float(x)) for x in parts[1:4]):
                    raise ValueError
                nv += 1
            elif parts[:1] == ["f"]:
                refs = [int(p.split("/")[0]) for p in parts[1:]]
                if len(refs) < 3 or any(r == 0 or -r > nv for r in refs):
                    raise ValueError
                top, nf = max(top, *refs), nf + 1
        except ValueError:
            raise ValueError(f"not a valid OBJ file (line {line[:40]!r})") from None
    if "\0" in text or nv < 3 or nf == 0 or top > nv:
        raise ValueError("not a valid OBJ file (no faces on its vertices)")


def _local(tag: str) -> str:
    return tag.rsplit(":", 1)[-1]


def _clean_dae(data: bytes) -> str:
    """A COLLADA file's text without its images (which a browser would fetch), if it is one.

    Raises:
        ValueError: not well-formed XML, a DOCTYPE, not COLLADA, or no geometry.
    """
    root = parse_xml(data, "the COLLADA file")
    if _local(root.tag) != "COLLADA":
        raise ValueError(f"not a COLLADA file (its root is <{root.tag[:40]}>)")
    if not any(_local(e.tag) == "library_geometries" for e in root):
        raise ValueError("a COLLADA file without geometry")
    for parent in root.iter():
        for child in [c for c in parent if _local(c.tag) in ("library_images", "image")]:
            parent.remove(child)
    return ET.tostring(root, encoding="unicode")


@dataclass(frozen=True)
class Mesh:
    """A mesh of a ``<visual>``: its checked contents, or ``None`` for a placeholder."""

    data: bytes | str | None
    fmt: str = ""
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    @property
    def size(self) -> int:
        return len(self.data) if self.data is not None else 0


def _mesh_path(filename: str, search: list[Path], roots: list[Path]) -> Path:
    """The real path of a URDF mesh ``filename``, found as Pinocchio finds it.

    Raises:
        ValueError: an unsupported URL, not found, or outside ``roots``.
    """
    if filename.startswith("package://"):
        candidates = [d / filename[len("package://") :] for d in search]
    else:
        if filename.startswith("file://"):
            filename = filename[len("file://") :]
        elif re.match(r"[A-Za-z][A-Za-z0-9+.-]*://", filename):
            raise ValueError("a URL, not a file")
        candidates = [Path(filename)] if Path(filename).is_absolute() else []
        candidates = candidates or [d / filename for d in search]
    found = next((c for c in candidates if c.exists()), None)
    if found is None:
        raise ValueError("not found")
    real = Path(os.path.realpath(found))
    if not any(real.is_relative_to(r) for r in roots):
        raise ValueError(
            f"{str(real)!r} is outside the robot's folders ({', '.join(map(str, roots))})"
        )
    return real


def _scale(text: str | None) -> tuple[float, float, float]:
    try:
        x, y, z = (float(v) for v in (text or "1 1 1").split())
    except ValueError:
        return (1.0, 1.0, 1.0)
    return (x, y, z) if all(map(math.isfinite, (x, y, z))) else (1.0, 1.0, 1.0)


def load_mesh(
    filename: str, scale: str | None, link: str, search: list[Path], roots: list[Path]
) -> Mesh:
    """Read and check one mesh of a URDF; a placeholder (and a warning) if it breaks a rule."""
    try:
        path = _mesh_path(filename, search, roots)
        fmt = Path(filename).suffix.lower()
        if fmt not in _MESH_FORMATS:
            raise ValueError(f"not a mesh format ftic draws ({', '.join(_MESH_FORMATS)})")
        data = read_regular(path, MESH_MAX_BYTES, nofollow=True)
        if fmt == ".stl":
            _check_stl(data)
            return Mesh(data, "stl", _scale(scale))
        if fmt == ".obj":
            _check_obj(data)
            return Mesh(data.decode("utf-8"), "obj", _scale(scale))
        return Mesh(_clean_dae(data), "dae", _scale(scale))
    except (OSError, ValueError) as exc:
        reason = str(exc) if isinstance(exc, ValueError) else (exc.strerror or type(exc).__name__)
        _warn(f"mesh {filename[:200]!r} of link {link[:100]!r} is drawn as a grey box: {reason}")
        return Mesh(None)
