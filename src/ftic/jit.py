"""Compiled kernels: the one decorator every per-tick function on plain arrays goes through.

A control tick calls a handful of Pinocchio functions (C++) and some arithmetic on arrays of a
few joints. In NumPy that arithmetic is about a hundred calls of about a microsecond each, far
more than the C++ itself. So each law, and each stage of the plant's integrator, is written once
as a plain loop over the joints (readable next to the paper's equation, which its docstring
cites) and compiled by `numba <https://numba.pydata.org>`_ to machine code. A call then costs
a few hundred nanoseconds, whatever the number of joints.

* Compiled on first use for the argument types of that call, and cached on disk
  (``cache=True``: in ``__pycache__`` next to the source, or numba's user cache directory when
  that is read-only), so only the first run on a machine pays the compilation, about 4 s
  (``python -m ftic.sim.warm`` does it ahead). ``NUMBA_CACHE_DIR`` moves the cache.
* ``inline="always"``: a kernel called from another kernel is inlined into it (in numba's IR), so
  the helpers a law or the loop is written with (``twist``, ``track``, ``record``…) cost nothing
  as calls. A call from one compiled function to another otherwise passes and reference-counts
  each array argument, 30–40 ns apiece: on the paper arm a third of the fused tick's compiled
  time (0.6 µs of a 8 µs tick). Called from Python, a kernel is compiled and called as any.
* ``error_model="numpy"``: a division by zero gives ``inf``/``nan`` as in NumPy (a diverging run
  is caught by the simulator), not a Python exception.
* No ``fastmath``: IEEE arithmetic in the order written, so a kernel computes what the NumPy
  expression it replaces computes, up to the last bit of ``sin``/``sqrt``-like library calls.
* **Cache keys cover every kernel file.** numba keys a cached function by its own source file
  only, but a kernel's compiled code also holds the kernels it inlines and the constants it
  reads (row indices such as ``dynamics.QT``), which may live in other files: an edit there
  would leave it stale, computing with the old code. So each kernel's cache entry is also keyed
  by the contents of :data:`SOURCES` (:class:`_SourcesCache`); editing any of them recompiles
  them all (about 4 s, once).
* ``NUMBA_DISABLE_JIT=1`` runs every kernel as the plain Python it is written in (slow; for
  stepping through a law in a debugger).

Only modules under :mod:`ftic.control` and :mod:`ftic.sim.plant` (and the loop that composes
them) define kernels; this module imports nothing from ftic.
"""

from __future__ import annotations

import functools
import hashlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numba
from numba.core import event
from numba.core.caching import FunctionCache

F = TypeVar("F", bound=Callable[..., Any])

_PACKAGE = Path(__file__).resolve().parent
#: The files that define kernels, relative to the package (a test holds every kernel to them).
SOURCES = ("jit.py", "robot/angles.py", "control/*.py", "sim/*.py")


@functools.cache
def sources_digest() -> str:
    """SHA-256 of the contents of the :data:`SOURCES` files, in a fixed order."""
    digest = hashlib.sha256()
    for pattern in SOURCES:
        for path in sorted(_PACKAGE.glob(pattern)):
            digest.update(path.relative_to(_PACKAGE).as_posix().encode() + b"\0")
            digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


class _SourcesCache(FunctionCache):
    """numba's disk cache of a function, its entries keyed by :func:`sources_digest` too."""

    def _index_key(self, sig: Any, codegen: Any) -> Any:
        return (*super()._index_key(sig, codegen), sources_digest())


def kernel(fn: F) -> F:
    """Compile ``fn`` (a function of arrays and numbers) with numba, cached on disk."""
    jit = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
    dispatcher = jit(fn)
    if isinstance(dispatcher, numba.core.registry.CPUDispatcher):  # not NUMBA_DISABLE_JIT
        dispatcher._cache = _SourcesCache(dispatcher.py_func)  # type: ignore[attr-defined]
    return dispatcher  # type: ignore[return-value]


def bound(fn: F, *example: Any) -> F:
    """``fn`` (a :func:`kernel`) compiled for the types of ``example`` and called without numba's
    type dispatch, which costs about as much as a small kernel's work (0.1–0.3 µs a call).

    For the loop's own buffers only: the result trusts its arguments to have exactly the
    example's types (dtype, dimensions, layout), as numba's dispatch would otherwise check, and
    a wrong one is undefined behaviour. With ``NUMBA_DISABLE_JIT=1`` it is ``fn`` itself.
    """
    if not isinstance(fn, numba.core.registry.CPUDispatcher):
        return fn
    return fn.compile(tuple(numba.typeof(a) for a in example))  # type: ignore[return-value]


class CompileClock(event.Listener):
    """The seconds numba spends compiling while this is entered (``with``): cache misses only,
    since a kernel loaded from the disk cache fires no ``numba:compile`` event.

    Args:
        on_first: called once, when the first compilation starts (to say it is happening).

    Attributes:
        seconds: compilation time [s] so far (nested compilations counted once).
    """

    def __init__(self, on_first: Callable[[], object] | None = None) -> None:
        self.seconds = 0.0
        self._on_first = on_first
        self._depth = 0
        self._start = 0.0

    def on_start(self, event: Any) -> None:
        if self._depth == 0:
            if self._on_first is not None:
                self._on_first()
                self._on_first = None
            self._start = time.perf_counter()
        self._depth += 1

    def on_end(self, event: Any) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._start

    def __enter__(self) -> CompileClock:
        event.register("numba:compile", self)
        return self

    def __exit__(self, *exc: object) -> None:
        event.unregister("numba:compile", self)
