"""Time signals with analytic first and second derivatives.

A signal maps a time ``t`` [s] to a vector of fixed dimension ``dim`` and gives its first two
time derivatives in closed form: ``value, d1, d2 = signal(t)``. References ``q_d``, ``q̄_r`` and
human forces ``f_h`` of the scenario are signals.

Every signal evaluates on a scalar ``t`` (arrays of shape ``(dim,)``) or on a 1-D array of times
(arrays of shape ``(N, dim)``), by NumPy broadcasting, so the simulator can sample a whole
segment in one call.

Signals are built from data (:func:`ftic.scenario` parses YAML into them), never from user text:
there is no ``eval``.
"""

from __future__ import annotations

import itertools
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: Times within this of a switch time [s] count as past it: ``k·dt`` in floating point lands
#: a hair below the exact start (``25000 × 0.0006 = 14.999999999999998``). The supervisor and
#: piecewise signals share it, so a mode and its force switch on the same tick.
TIME_TOLERANCE = 1e-9
Triple = tuple[Array, Array, Array]


def _vec(x: ArrayLike, dim: int | None = None) -> Array:
    a = np.atleast_1d(np.asarray(x, dtype=float))
    if a.ndim != 1:
        raise ValueError(f"expected a scalar or a 1-D list, got shape {a.shape}")
    if dim is not None and a.size not in (1, dim):
        raise ValueError(f"expected a scalar or {dim} values, got {a.size}")
    return np.broadcast_to(a, (dim,)).copy() if dim is not None else a.copy()


def _time(t: float | ArrayLike) -> tuple[float | Array, bool]:
    """Scalar times stay floats; arrays get a trailing axis to broadcast over components."""
    if np.ndim(t) == 0:
        return float(t), False  # type: ignore[arg-type]
    return np.asarray(t, dtype=float)[:, None], True


class Signal(ABC):
    """A vector signal ``s(t)`` of dimension :attr:`dim` with analytic derivatives."""

    dim: int

    def __call__(self, t: float | ArrayLike) -> Triple:
        """Value, first and second derivative at ``t``.

        Args:
            t: a time [s] or a 1-D array of times.

        Returns:
            ``(s, ṡ, s̈)``, each of shape ``(dim,)`` for a scalar ``t``, ``(N, dim)`` for N times.
            Treat them as read-only: a constant signal returns its own arrays.
        """
        if isinstance(t, float | int):  # the controller's hot path: no broadcasting needed
            return self._eval(float(t))
        tt, is_array = _time(t)
        s, ds, dds = self._eval(tt)
        shape = (len(tt), self.dim) if is_array else (self.dim,)  # type: ignore[arg-type]
        return (
            np.broadcast_to(s, shape).astype(float, copy=False),
            np.broadcast_to(ds, shape).astype(float, copy=False),
            np.broadcast_to(dds, shape).astype(float, copy=False),
        )

    def value(self, t: float | ArrayLike) -> Array:
        """The value alone, ``s(t)``."""
        return self(t)[0]

    def stacked(self, t: float) -> Array:
        """``[s(t), ṡ(t), s̈(t)]`` as one array of shape ``(3·dim,)``, at a scalar time.

        The controller's hot path: one array, so later arithmetic runs on all three at once.
        """
        return np.concatenate(self._eval(float(t)))

    def harmonic(self) -> Array | None:
        """The signal as the table the compiled laws evaluate, or ``None`` if it is not one.

        A table ``H`` of shape ``(4, 3·dim)`` gives ``[s, ṡ, s̈] = H[0] + H[1]·sin(H[2]·t + H[3])``
        (rows offset, gain, omega, phase): a :class:`Sine` or a :class:`Constant`. Any other
        signal returns ``None`` and the law evaluates :meth:`stacked` instead.
        """
        return None

    @abstractmethod
    def _eval(self, t: float | Array) -> Triple:
        """Evaluate on a float or on an ``(N, 1)`` array; results broadcast to ``(…, dim)``."""


class Constant(Signal):
    """``s(t) = c``."""

    def __init__(self, value: ArrayLike) -> None:
        self.c = _vec(value)
        self.dim = self.c.size
        self._zero = np.zeros(self.dim)
        self.c.flags.writeable = False
        self._zero.flags.writeable = False
        self._stacked = np.concatenate([self.c, self._zero, self._zero])
        self._stacked.flags.writeable = False

    def _eval(self, t: float | Array) -> Triple:
        return self.c, self._zero, self._zero

    def stacked(self, t: float) -> Array:
        return self._stacked

    def harmonic(self) -> Array:
        table = np.zeros((4, 3 * self.dim))
        table[0] = self._stacked
        return table


class Sine(Signal):
    """``s(t) = offset + amplitude·sin(omega·t + phase)``, per component.

    Args:
        amplitude, omega [rad/s], phase [rad], offset: scalars or per-component lists.
        dim: number of components (default: the longest parameter).
    """

    def __init__(
        self,
        amplitude: ArrayLike = 1.0,
        omega: ArrayLike = 1.0,
        phase: ArrayLike = 0.0,
        offset: ArrayLike = 0.0,
        dim: int | None = None,
    ) -> None:
        params = [amplitude, omega, phase, offset]
        n = dim or max(np.size(p) for p in params)
        self.dim = n
        self.amplitude, self.omega, self.phase, self.offset = (_vec(p, n) for p in params)
        self._aw = self.amplitude * self.omega
        self._minus_aww = -self._aw * self.omega
        # [s, ṡ, s̈] = offset3 + gain3 · sin(omega3·t + phase3): one sine for all three.
        self._omega3 = np.tile(self.omega, 3)
        self._phase3 = np.concatenate([self.phase, self.phase + np.pi / 2, self.phase])
        self._gain3 = np.concatenate([self.amplitude, self._aw, self._minus_aww])
        self._offset3 = np.concatenate([self.offset, np.zeros(2 * n)])

    def _eval(self, t: float | Array) -> Triple:
        arg = self.omega * t + self.phase
        s = np.sin(arg)
        return self.offset + self.amplitude * s, self._aw * np.cos(arg), self._minus_aww * s

    def stacked(self, t: float) -> Array:
        return self._offset3 + self._gain3 * np.sin(self._omega3 * t + self._phase3)

    def harmonic(self) -> Array:
        return np.array([self._offset3, self._gain3, self._omega3, self._phase3])


class Exponential(Signal):
    """``s(t) = offset + amplitude·exp(rate·(t − t0))``, per component."""

    def __init__(
        self,
        amplitude: ArrayLike = 1.0,
        rate: ArrayLike = -1.0,
        t0: float = 0.0,
        offset: ArrayLike = 0.0,
        dim: int | None = None,
    ) -> None:
        params = [amplitude, rate, offset]
        n = dim or max(np.size(p) for p in params)
        self.dim = n
        self.amplitude, self.rate, self.offset = (_vec(p, n) for p in params)
        self.t0 = float(t0)

    def _eval(self, t: float | Array) -> Triple:
        e = self.amplitude * np.exp(self.rate * (t - self.t0))
        return self.offset + e, self.rate * e, self.rate * self.rate * e


class Polynomial(Signal):
    """``s(t) = Σ_i c_i·(t − t0)^i``; ``coefficients[i]`` is a scalar or per-component list."""

    def __init__(self, coefficients: Sequence[ArrayLike], t0: float = 0.0, dim: int | None = None):
        n = dim or max(np.size(c) for c in coefficients)
        self.dim = n
        self.c = np.array([_vec(c, n) for c in coefficients])  # (degree + 1, dim)
        self.t0 = float(t0)
        k = np.arange(len(self.c), dtype=float)[:, None]
        self._c1 = (self.c * k)[1:]
        self._c2 = (self.c * k * (k - 1))[2:]

    @staticmethod
    def _horner(c: Array, x: float | Array) -> Array:
        out = np.zeros_like(c[0]) * x if len(c) else np.zeros(1) * x
        for ci in c[::-1]:
            out = out * x + ci
        return np.asarray(out)

    def _eval(self, t: float | Array) -> Triple:
        x = t - self.t0
        return self._horner(self.c, x), self._horner(self._c1, x), self._horner(self._c2, x)


class Scaled(Signal):
    """``gain ⊙ s(t)``: a signal scaled component-wise by a constant (a joint's range…)."""

    def __init__(self, signal: Signal, gain: ArrayLike) -> None:
        self.signal = signal
        self.gain = _vec(gain, signal.dim if np.size(gain) == 1 else None)
        if self.gain.size != signal.dim:
            raise ValueError(f"gain has {self.gain.size} values, the signal {signal.dim}")
        self.dim = signal.dim

    def _eval(self, t: float | Array) -> Triple:
        s, ds, dds = self.signal._eval(t)
        return self.gain * s, self.gain * ds, self.gain * dds


class Sum(Signal):
    """Component-wise sum of signals of one dimension."""

    def __init__(self, terms: Sequence[Signal]) -> None:
        dims = {s.dim for s in terms}
        if len(dims) != 1:
            raise ValueError(f"sum of signals of different dimensions {sorted(dims)}")
        self.terms = list(terms)
        self.dim = dims.pop()

    def _eval(self, t: float | Array) -> Triple:
        parts = [s._eval(t) for s in self.terms]
        return tuple(sum(p[i] for p in parts) for i in range(3))  # type: ignore[return-value]


class Stack(Signal):
    """Concatenation of the components of several signals: ``[s1(t), s2(t), …]``."""

    def __init__(self, parts: Sequence[Signal]) -> None:
        self.parts = list(parts)
        self.dim = sum(p.dim for p in self.parts)

    def _eval(self, t: float | Array) -> Triple:
        shape = (t.shape[0], 1) if isinstance(t, np.ndarray) else ()
        out = []
        for i in range(3):
            pieces = [np.broadcast_to(p._eval(t)[i], (*shape[:1], p.dim)) for p in self.parts]
            out.append(np.concatenate(pieces, axis=-1))
        return out[0], out[1], out[2]


class Piecewise(Signal):
    """``pieces[i]`` on ``[breaks[i-1], breaks[i])``; the last piece runs on to +∞.

    Args:
        breaks: increasing switch times [s], one fewer than ``pieces``.
        pieces: signals of one dimension.
        tolerance: times within this below a break [s] count as past it.
    """

    def __init__(
        self,
        breaks: Sequence[float],
        pieces: Sequence[Signal],
        tolerance: float = TIME_TOLERANCE,
    ) -> None:
        if len(breaks) != len(pieces) - 1:
            raise ValueError("piecewise needs one break fewer than pieces")
        if any(b1 <= b0 for b0, b1 in itertools.pairwise(breaks)):
            raise ValueError(f"piecewise breaks must increase, got {list(breaks)}")
        dims = {p.dim for p in pieces}
        if len(dims) != 1:
            raise ValueError(f"piecewise signals of different dimensions {sorted(dims)}")
        self.breaks = np.asarray(breaks, dtype=float)
        self._switch = self.breaks - tolerance
        self.pieces = list(pieces)
        self.dim = dims.pop()

    def _eval(self, t: float | Array) -> Triple:
        if not isinstance(t, np.ndarray):
            return self.pieces[int(np.searchsorted(self._switch, t, side="right"))]._eval(t)
        idx = np.searchsorted(self._switch, t[:, 0], side="right")
        out = [np.empty((t.shape[0], self.dim)) for _ in range(3)]
        for k, piece in enumerate(self.pieces):
            sel = idx == k
            if sel.any():
                vals = piece._eval(t[sel])
                for o, v in zip(out, vals, strict=True):
                    o[sel] = np.broadcast_to(v, (int(sel.sum()), self.dim))
        return out[0], out[1], out[2]


def _as_sine(s: Signal) -> Sine | None:
    """A sine or constant as a :class:`Sine` (a constant is one of zero amplitude), else None."""
    if isinstance(s, Sine):
        return s
    if isinstance(s, Constant):
        z = np.zeros(s.dim)
        return Sine(z, z, z, s.c, dim=s.dim)
    return None


def simplify(signal: Signal) -> Signal:
    """An equivalent signal that is cheaper to evaluate (equal up to rounding).

    Sines and constants fold into one vector :class:`Sine`, which the compiled laws evaluate in
    their own kernel (:meth:`Signal.harmonic`):

    * a :class:`Stack` of sines and constants (the paper's ``[0.6 + 0.3 cos(πt/10), …]``);
    * a :class:`Scaled` sine or constant (amplitude and offset scaled);
    * a :class:`Sum` of constants and at most one sine (``around_home``: home + span·sine).
    """
    if isinstance(signal, Stack):
        parts = [simplify(p) for p in signal.parts]
        sines = [_as_sine(p) for p in parts]
        if all(p is not None for p in sines):
            a, w, ph, off = (np.concatenate([getattr(p, k) for p in sines]) for k in _SINE_KEYS)
            return Sine(a, w, ph, off, dim=signal.dim)
        return Stack(parts)
    if isinstance(signal, Scaled):
        inner = _as_sine(simplify(signal.signal))
        if inner is None:
            return Scaled(simplify(signal.signal), signal.gain)
        g = signal.gain
        return Sine(g * inner.amplitude, inner.omega, inner.phase, g * inner.offset, dim=signal.dim)
    if isinstance(signal, Sum):
        terms = [simplify(s) for s in signal.terms]
        waves = [s for s in terms if not isinstance(s, Constant)]
        if len(waves) <= 1 and all(isinstance(s, Sine) for s in waves):
            offset = sum((s.c for s in terms if isinstance(s, Constant)), np.zeros(signal.dim))
            if not waves:
                return Constant(offset)
            wave = waves[0]
            assert isinstance(wave, Sine)
            return Sine(
                wave.amplitude, wave.omega, wave.phase, offset + wave.offset, dim=signal.dim
            )
        return Sum(terms)
    return signal


_SINE_KEYS = ("amplitude", "omega", "phase", "offset")


class Recorded(Signal):
    """A recorded signal: samples ``values[i]`` at increasing ``times[i]``, interpolated.

    Derivatives are those of the interpolant, in closed form:

    * ``hold``: zero-order hold, ``s(t) = values[i]`` on ``[times[i], times[i+1])``; ``ṡ = s̈ = 0``.
    * ``linear``: piecewise linear; ``ṡ`` the slope of the interval, ``s̈ = 0``.
    * ``cubic``: the natural cubic spline (C², ``s̈ = 0`` at both ends), for references whose
      ``q̇`` and ``q̈`` the laws need. Its second derivatives at the samples solve the usual
      tridiagonal system (:func:`natural_spline_moments`).

    Args:
        times: ``(N,)`` strictly increasing, finite, ``N ≥ 2``.
        values: ``(N, dim)`` finite.
        interpolation: ``"hold"``, ``"linear"`` or ``"cubic"``.
        outside: ``"hold"``: before the first sample the signal is ``values[0]``, after the last
            ``values[-1]``, with zero derivatives; ``"error"``: evaluating there raises.
        name: what to call the recording in errors (its file).

    Raises:
        ValueError: bad arrays, or (``outside="error"``) a time outside ``[times[0], times[-1]]``.
    """

    def __init__(
        self,
        times: ArrayLike,
        values: ArrayLike,
        interpolation: str = "linear",
        outside: str = "error",
        name: str = "recording",
    ) -> None:
        tt = np.asarray(times, dtype=float)
        yy = np.asarray(values, dtype=float)
        if yy.ndim == 1:
            yy = yy[:, None]
        if tt.ndim != 1 or yy.ndim != 2 or len(tt) != len(yy) or len(tt) < 2:
            raise ValueError(f"{name}: expected N ≥ 2 times and (N, dim) values")
        if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(yy))):
            raise ValueError(f"{name}: times and values must be finite")
        if not np.all(np.diff(tt) > 0):
            raise ValueError(f"{name}: times must increase strictly")
        if interpolation not in ("hold", "linear", "cubic"):
            raise ValueError(f"interpolation must be hold, linear or cubic, got {interpolation!r}")
        if outside not in ("hold", "error"):
            raise ValueError(f"outside must be hold or error, got {outside!r}")
        self.times, self.values = tt, yy
        self.dim = yy.shape[1]
        self.interpolation, self.outside, self.name = interpolation, outside, name
        self.start, self.end = float(tt[0]), float(tt[-1])
        self._h = np.diff(tt)[:, None]
        self._slope = np.diff(yy, axis=0) / self._h
        self._m = natural_spline_moments(tt, yy) if interpolation == "cubic" else None

    def _eval(self, t: float | Array) -> Triple:
        tt = np.atleast_1d(np.asarray(t, dtype=float)).reshape(-1)
        below, above = tt < self.start - TIME_TOLERANCE, tt > self.end + TIME_TOLERANCE
        if self.outside == "error" and (below.any() or above.any()):
            bad = float(tt[below | above][0])
            raise ValueError(
                f"{self.name}: t = {bad:.6g} s is outside the recorded span "
                f"[{self.start:.6g}, {self.end:.6g}] s (outside: error)"
            )
        x = np.clip(tt, self.start, self.end)
        y, h = self.values, self._h
        if self.interpolation == "hold":
            i = np.clip(np.searchsorted(self.times, x + TIME_TOLERANCE, side="right") - 1, 0, None)
            s = y[i]
            ds = np.zeros_like(s)
            dds = np.zeros_like(s)
        else:
            i = np.clip(np.searchsorted(self.times, x, side="right") - 1, 0, len(self.times) - 2)
            a = (x - self.times[i])[:, None]  # time since the interval's start
            if self.interpolation == "linear":
                ds = self._slope[i]
                s = y[i] + a * ds
                dds = np.zeros_like(s)
            else:
                assert self._m is not None
                m0, m1, hi = self._m[i], self._m[i + 1], h[i]
                b = hi - a  # time to the interval's end
                c0 = y[i] / hi - m0 * hi / 6.0
                c1 = y[i + 1] / hi - m1 * hi / 6.0
                s = (m0 * b**3 + m1 * a**3) / (6.0 * hi) + c0 * b + c1 * a
                ds = (m1 * a**2 - m0 * b**2) / (2.0 * hi) + c1 - c0
                dds = (m0 * b + m1 * a) / hi
        out = (below | above)[:, None]
        if out.any():  # held outside the span: the end value, at rest
            ds = np.where(out, 0.0, ds)
            dds = np.where(out, 0.0, dds)
        if np.ndim(t) == 0:
            return s[0], ds[0], dds[0]
        return s, ds, dds


def natural_spline_moments(t: Array, y: Array) -> Array:
    """Second derivatives ``M`` at the knots of the natural cubic spline through ``(t, y)``.

    Per column of ``y`` (``(N, dim)``), the C² conditions at the interior knots give the
    tridiagonal system ``h_{i-1} M_{i-1} + 2(h_{i-1} + h_i) M_i + h_i M_{i+1} =
    6((y_{i+1} − y_i)/h_i − (y_i − y_{i-1})/h_{i-1})`` with ``M_0 = M_{N-1} = 0``, solved by the
    Thomas algorithm (the matrix is diagonally dominant, so no pivoting is needed).
    """
    n = len(t)
    m = np.zeros_like(y)
    if n < 3:
        return m
    h = np.diff(t)
    slope = np.diff(y, axis=0) / h[:, None]
    lower, diag, upper = h[:-1], 2.0 * (h[:-1] + h[1:]), h[1:]
    rhs = 6.0 * np.diff(slope, axis=0)  # (n - 2, dim)
    c = np.zeros(n - 2)
    d = np.zeros_like(rhs)
    c[0], d[0] = upper[0] / diag[0], rhs[0] / diag[0]
    for i in range(1, n - 2):
        den = diag[i] - lower[i] * c[i - 1]
        c[i] = upper[i] / den
        d[i] = (rhs[i] - lower[i] * d[i - 1]) / den
    x = np.zeros_like(rhs)
    x[-1] = d[-1]
    for i in range(n - 4, -1, -1):
        x[i] = d[i] - c[i] * x[i + 1]
    m[1:-1] = x
    return m
