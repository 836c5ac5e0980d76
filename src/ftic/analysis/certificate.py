"""A stability certificate for the modified super-twisting law that holds: a quadratic
Lyapunov function in the style of Moreno and Osorio (2012), found by a small semidefinite
program, for the sliding dynamics with the model's input gain split out (``docs/controllers.md``,
"A certificate that holds"). Only NumPy, and an SDP solver (cvxpy with Clarabel, imported when a
problem is first solved).

**The system, per joint.** With ``G = M⁻¹M0`` (true inertia ``M``, nominal ``M0``) the sliding
variable of every mode obeys ``ṙ = −G·(STA(r) + ϕ − w)`` (tracking modes; the stop has ``−ϕ``)
with ``w`` the model's error on the reference, no longer on the control. One joint, with
``g = G_jj ∈ [g_min, g_max]`` and ``ρ = z + ϕ − w`` (``z`` the STA integral)::

    ṙ = −g·(l1 |r|^½ sgn r + l2 r + ρ),     ρ̇ = l3 sgn r + l4 r + δ,     |δ| ≤ C

``δ = ϕ̇ − ẇ``: the disturbance is matched inside the integrator, and ``g``, which may vary in
time, is never differentiated.

**The Lyapunov function.** ``V = ζᵀPζ``, ``ζ = (|r|^½ sgn r, r, ρ)``. For ``r ≠ 0``::

    ζ̇ = (1/|ζ1|)·(A(g) ζ + e3 δ̃) + B(g) ζ,    δ̃ = δ·|ζ1|,  δ̃² ≤ C² ζ1²

    A(g) = [[−g l1/2, −g l2/2, −g/2], [0, 0, 0], [l3, 0, 0]]
    B(g) = [[0, 0, 0], [−g l1, −g l2, −g], [0, l4, 0]]

so ``V̇ = (1/|ζ1|)·[ζ; δ̃]ᵀ [[He(PA), Pe3], [e3ᵀP, 0]] [ζ; δ̃] + ζᵀ He(PB) ζ`` (``He(X) = X + Xᵀ``).
On the manifold ``ζ2 = ζ1|ζ1|`` the identity ``ζ2 (nᵀζ)/|ζ1| = ζ1 (nᵀζ)`` holds for every
``n ∈ R³``; it moves terms between the two parts (the slack ``n``). The certificate at a vertex
``g`` asks, with an S-procedure multiplier ``ε ≥ 0`` for ``δ̃² ≤ C² ζ1²``::

    Ω1 = [[He(PA(g)) − He(e2 nᵀ) + ε C² e1e1ᵀ, P e3], [e3ᵀP, −ε]]  ⪯ −t·diag(I3, 0)
    Ω2 = He(PB(g)) + He(e1 nᵀ)                                     ⪯ −β t·I3

with ``P ⪰ t I``, ``tr P = 1`` and ``t > 0`` maximised (:func:`solve`); ``ε`` and ``n`` may
differ per vertex. ``V̇`` is affine in ``g`` for a fixed ``P``, so the two vertices ``g_min``,
``g_max`` cover every ``g(t)`` between them. Then, with ``R1 = −(Schur complement of Ω1)``
(the worst ``δ̃``) and ``R2 = −Ω2``, ``V̇ ≤ −ζᵀR1ζ/|ζ1| − ζᵀR2ζ ≤ −a V^½ − b V`` with
``μ = λmin(R1, P)``, ``ν = λmin(R2, P)`` (relative to ``P``), ``a = μ/(P⁻¹)_11^½`` (as
``|ζ1| ≤ (V (P⁻¹)_11)^½``) and ``b = ν``, and ``r`` and ``ρ`` reach zero within
``T ≤ (2/b) ln(1 + b V0^½/a)`` (:func:`settling_time`).

**Scaling.** With ``k > 0``, ``(r, ρ) → (r/k, ρ/k)`` maps the system with gains
``(l1, l2, l3, l4)`` and bound ``C`` to ``(l1/√k, l2, l3/k, l4)`` and ``C/k``. Each problem is
solved for ``k = l3`` (relay gain 1), which keeps the SDP well conditioned for any arm.

Every solution is re-checked with NumPy (:func:`verify`), and the certificate holds only if that
check passes: the solver finds ``P``, it does not vouch for it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ftic.errors import FticError

#: Ratio of Ω2's margin to Ω1's (``β``): Ω2 strictly negative, so the check is strict too.
BETA = 1e-3
#: The smallest margin ``t`` (of the normalised problem, ``tr P = 1``) that counts as feasible.
T_MIN = 1e-7
#: Relative tolerance of the bisections on ``C`` and on the gain scale.
RTOL = 5e-3


class CertificateUnavailable(FticError, RuntimeError):
    """The SDP solver (cvxpy with Clarabel or SCS) is not installed."""


@dataclass(frozen=True)
class Gains:
    """One joint's STA gains ``l1..l4``."""

    l1: float
    l2: float
    l3: float
    l4: float

    def scaled(self, s: float) -> Gains:
        """All four times ``s`` (the family :func:`smallest_scale` searches)."""
        return Gains(self.l1 * s, self.l2 * s, self.l3 * s, self.l4 * s)

    def normalised(self) -> Gains:
        """The gains for relay gain 1 (module docstring, "Scaling")."""
        return Gains(self.l1 / math.sqrt(self.l3), self.l2, 1.0, self.l4)


def flow_matrices(gains: Gains, g: float) -> tuple[np.ndarray, np.ndarray]:
    """``A(g)``, ``B(g)`` of the module docstring."""
    l1, l2, l3, l4 = gains.l1, gains.l2, gains.l3, gains.l4
    A = np.array([[-g * l1 / 2, -g * l2 / 2, -g / 2], [0.0, 0.0, 0.0], [l3, 0.0, 0.0]])
    B = np.array([[0.0, 0.0, 0.0], [-g * l1, -g * l2, -g], [0.0, l4, 0.0]])
    return A, B


def _he(X: np.ndarray) -> np.ndarray:
    return X + X.T


_E = np.eye(3)


def omegas(
    P: np.ndarray, eps: float, n: np.ndarray, gains: Gains, g: float, C: float
) -> tuple[np.ndarray, np.ndarray]:
    """``Ω1`` (4×4) and ``Ω2`` (3×3) of the module docstring at vertex ``g``."""
    A, B = flow_matrices(gains, g)
    n = np.asarray(n, dtype=float)
    O1 = np.zeros((4, 4))
    O1[:3, :3] = _he(P @ A) - _he(np.outer(_E[1], n)) + eps * C**2 * np.outer(_E[0], _E[0])
    O1[:3, 3] = O1[3, :3] = P[:, 2]
    O1[3, 3] = -eps
    O2 = _he(P @ B) + _he(np.outer(_E[0], n))
    return O1, O2


@dataclass
class Solution:
    """A ``P`` for one joint's gains, vertices and ``C`` (in the original coordinates), with
    each vertex's multiplier and slack, and the rates it gives."""

    P: np.ndarray
    eps: list[float]
    n: list[np.ndarray]
    vertices: tuple[float, float]
    C: float
    gains: Gains
    margin: float  # the normalised problem's t
    mu: float = 0.0  # λmin(R1, P) over the vertices, R1 = −(Schur complement of Ω1)
    nu: float = 0.0  # λmin(−Ω2, P) over the vertices
    verified: bool = False
    worst: list[float] = field(default_factory=list)  # λmax(Ω1), λmax(Ω2) over the vertices

    @property
    def a(self) -> float:
        """``V̇ ≤ −a V^½ − b V``: ``a = μ / (P⁻¹)_11^½`` (``|ζ1| ≤ (V·(P⁻¹)_11)^½``)."""
        return self.mu / math.sqrt(float(np.linalg.inv(self.P)[0, 0]))

    @property
    def b(self) -> float:
        """``b = ν``."""
        return self.nu

    def V(self, r: float, rho: float) -> float:
        """``ζᵀPζ`` at ``ζ = (|r|^½ sgn r, r, ρ)``."""
        z = np.array([math.copysign(math.sqrt(abs(r)), r), r, rho])
        return float(z @ self.P @ z)


def _relative_min(R: np.ndarray, P: np.ndarray) -> float:
    """``λmin(R, P)``, the smallest ``x`` with ``R − x P`` singular (``P ≻ 0``)."""
    L = np.linalg.cholesky(P)
    Li = np.linalg.inv(L)
    return float(np.linalg.eigvalsh(Li @ R @ Li.T)[0])


def verify(sol: Solution) -> Solution:
    """Check ``sol`` with NumPy alone: ``P ≻ 0``, ``ε > 0``, and at each vertex ``Ω1 ≺ 0`` and
    ``Ω2 ≺ 0``; set ``verified``, the worst eigenvalues, and the rates: with
    ``R1 = −(Ω1's ζ block + P e3 e3ᵀ P / ε)`` (the Schur complement: the worst ``δ̃``) and
    ``R2 = −Ω2``, ``μ = λmin(R1, P)``, ``ν = λmin(R2, P)`` (relative to ``P``, smallest over the
    vertices)."""
    P = 0.5 * (sol.P + sol.P.T)
    sol.P = P
    ok = bool(np.linalg.eigvalsh(P)[0] > 0)
    mus, nus, w1, w2 = [], [], [], []
    for g, eps, n in zip(sol.vertices, sol.eps, sol.n, strict=True):
        O1, O2 = omegas(P, eps, n, sol.gains, g, sol.C)
        l1 = float(np.linalg.eigvalsh(O1)[-1])
        l2 = float(np.linalg.eigvalsh(O2)[-1])
        w1.append(l1)
        w2.append(l2)
        ok = ok and eps > 0 and l1 < 0 and l2 < 0
        if ok:
            S = O1[:3, :3] + np.outer(O1[:3, 3], O1[:3, 3]) / eps
            mus.append(_relative_min(-S, P))
            nus.append(_relative_min(-O2, P))
    sol.verified = ok
    sol.mu, sol.nu = (min(mus), min(nus)) if ok else (0.0, 0.0)
    sol.worst = [max(w1), max(w2)]
    return sol


class _Problem:
    """The SDP of the module docstring with ``A(g)``, ``B(g)`` at two vertices and ``C²`` as
    parameters (cvxpy's DPP: canonicalised once, re-solved fast). ``rate=False``: ``tr P = 1``,
    ``P ⪰ t I`` and the largest margin ``t`` (feasibility, well conditioned); ``rate=True``:
    ``P ⪯ I`` and the largest ``t = μ``, which minimises ``λmax(P)/μ`` and so the
    settling-time bound ``T ≤ 2 (V0 λmax(P))^½ / μ`` (the ``ln`` form is smaller still)."""

    def __init__(self, rate: bool = False) -> None:
        try:
            import cvxpy as cp
        except ImportError as exc:  # pragma: no cover - the extra is in test and dev
            raise CertificateUnavailable(
                "the certificate needs an SDP solver: pip install 'ftic[certificate]' "
                "(cvxpy with Clarabel)"
            ) from exc
        self.cp = cp
        self.A = [cp.Parameter((3, 3)) for _ in range(2)]
        self.B = [cp.Parameter((3, 3)) for _ in range(2)]
        self.C2 = cp.Parameter(nonneg=True)
        self.P = cp.Variable((3, 3), symmetric=True)
        self.t = cp.Variable()
        self.eps = [cp.Variable(nonneg=True) for _ in range(2)]
        self.n = [cp.Variable(3) for _ in range(2)]
        P, t = self.P, self.t
        E = [np.eye(3)[i].reshape(3, 1) for i in range(3)]
        e11 = E[0] @ E[0].T
        if rate:
            cons = [P << np.eye(3), P >> T_MIN * np.eye(3)]
        else:
            cons = [cp.trace(P) == 1, P >> t * np.eye(3)]
        for v in range(2):
            eps, n = self.eps[v], cp.reshape(self.n[v], (1, 3), order="C")
            PA = P @ self.A[v]
            top = PA + PA.T - (E[1] @ n + n.T @ E[1].T) + self.C2 * eps * e11
            col = cp.reshape(P[:, 2], (3, 1), order="C")
            O1 = cp.bmat([[top + t * np.eye(3), col], [col.T, cp.reshape(-eps, (1, 1), order="C")]])
            PB = P @ self.B[v]
            O2 = PB + PB.T + (E[0] @ n + n.T @ E[0].T) + BETA * t * np.eye(3)
            cons += [0.5 * (O1 + O1.T) << 0, 0.5 * (O2 + O2.T) << 0]
        self.problem = cp.Problem(cp.Maximize(t), cons)

    def solve(self, gains: Gains, vertices: tuple[float, float], C: float) -> Solution | None:
        """The largest-margin ``P`` for normalised ``gains`` and ``C``, or ``None``."""
        cp = self.cp
        for v, g in enumerate(vertices):
            A, B = flow_matrices(gains, g)
            self.A[v].value, self.B[v].value = A, B
        self.C2.value = C**2
        status = None
        for solver in ("CLARABEL", "SCS"):
            try:
                with warnings.catch_warnings():  # "may be inaccurate": verify() decides
                    warnings.simplefilter("ignore")
                    self.problem.solve(solver=solver)
                status = self.problem.status
            except (cp.error.SolverError, ValueError):
                status = None
            if status in ("optimal", "optimal_inaccurate"):
                break
        if status not in ("optimal", "optimal_inaccurate") or self.t.value is None:
            return None
        if not float(self.t.value) > T_MIN:
            return None
        return Solution(
            P=np.array(self.P.value, dtype=float),
            eps=[float(np.asarray(e.value)) for e in self.eps],
            n=[np.array(x.value, dtype=float) for x in self.n],
            vertices=vertices,
            C=C,
            gains=gains,
            margin=float(self.t.value),
        )


_PROBLEMS: dict[bool, _Problem] = {}


def _problem(rate: bool = False) -> _Problem:
    if rate not in _PROBLEMS:
        _PROBLEMS[rate] = _Problem(rate)
    return _PROBLEMS[rate]


def available() -> bool:
    """Whether the SDP solver can be imported."""
    try:
        _problem()
    except CertificateUnavailable:
        return False
    return True


def solve(
    gains: Gains, g_min: float, g_max: float, C: float, rate: bool = False
) -> Solution | None:
    """A verified ``P`` certifying ``gains`` for ``g ∈ [g_min, g_max]`` and ``|δ| ≤ C``, in the
    original coordinates, or ``None`` (no ``P`` found, or NumPy's check failed). ``rate``: the
    ``P`` with the best settling-time bound rather than the largest margin."""
    if not (g_min > 0 and g_max >= g_min and gains.l3 > 0 and gains.l1 > 0 and C >= 0):
        return None
    if min(gains.l2, gains.l4) < 0:
        return None
    k = gains.l3
    found = _problem(rate).solve(gains.normalised(), (g_min, g_max), C / k)
    if found is None:
        return None
    # back to the original coordinates: ζ_n = D ζ with D = diag(k^-½, 1/k, 1/k), V = ζ_nᵀ P_n ζ_n
    D = np.diag([k**-0.5, 1.0 / k, 1.0 / k])
    P = D @ found.P @ D
    # Ω scales by the same congruence with a factor k^½ (time is unchanged, δ̃ by k^-3/2):
    # rather than carry it through, re-derive ε and n in the original coordinates
    eps = [e * k**-2.5 for e in found.eps]
    n = [k**-0.5 * (D @ x) for x in found.n]
    sol = verify(Solution(P, eps, n, (g_min, g_max), C, gains, found.margin))
    return sol if sol.verified else None


def largest_C(gains: Gains, g_min: float, g_max: float) -> tuple[float, Solution | None]:
    """The largest ``C`` (to :data:`RTOL`) that ``gains`` certify on ``[g_min, g_max]``, with its
    solution; ``(0, None)`` when not even ``C = 0`` is certified. ``C < l3`` is necessary
    (``δ = −l3 sgn r − l4 r`` holds ``ρ`` still), so the bisection runs on ``[0, l3]``."""
    best = solve(gains, g_min, g_max, 0.0)
    if best is None:
        return 0.0, None
    lo, hi = 0.0, gains.l3
    while hi - lo > RTOL * max(hi, 1e-12):
        mid = 0.5 * (lo + hi)
        sol = solve(gains, g_min, g_max, mid)
        if sol is not None:
            lo, best = mid, sol
        else:
            hi = mid
    return lo, best


def settling_time(sol: Solution, V0: float) -> float | None:
    """``T ≤ (2/b) ln(1 + b V0^½ / a)`` (``2 V0^½ / a`` when ``b = 0``); ``None`` unless
    verified."""
    if not sol.verified or not sol.a > 0:
        return None
    a, b = sol.a, max(sol.b, 0.0)
    if b == 0.0:
        return 2.0 * math.sqrt(max(V0, 0.0)) / a
    return 2.0 / b * math.log1p(b * math.sqrt(max(V0, 0.0)) / a)


#: The largest gain scale :func:`smallest_scale` tries.
MAX_SCALE = 1e4


def smallest_scale(
    gains: Gains, g_min: float, g_max: float, C: float, lo: float = 1e-3
) -> tuple[float, Solution] | None:
    """The smallest ``s`` (to :data:`RTOL`) for which ``s·gains`` certify ``C`` on
    ``[g_min, g_max]``: doubling from ``lo`` to a certified scale, then bisection (the
    certified ``C`` grows with ``s``, at least as fast as ``s`` for large ``s``); ``None`` if
    none up to :data:`MAX_SCALE`."""
    s = lo
    sol = solve(gains.scaled(s), g_min, g_max, C)
    while sol is None:
        if s >= MAX_SCALE:
            return None
        s = min(2.0 * s, MAX_SCALE)
        sol = solve(gains.scaled(s), g_min, g_max, C)
    hi, lo_ = s, s / 2.0 if s > lo else 0.0
    if lo_ == 0.0:
        return hi, sol
    while hi - lo_ > RTOL * hi:
        mid = 0.5 * (lo_ + hi)
        found = solve(gains.scaled(mid), g_min, g_max, C)
        if found is not None:
            hi, sol = mid, found
        else:
            lo_ = mid
    return hi, sol


def joint_report(
    gains: Gains,
    g_min: float,
    g_max: float,
    C_needed: float,
    V0: float | None = None,
) -> dict[str, Any]:
    """One joint's certificate: the largest ``C`` certified, whether it covers ``C_needed``,
    and (when it does) ``P`` for ``C_needed``, its rates and the settling-time bound from
    ``V0``."""
    C_cert, _ = largest_C(gains, g_min, g_max)
    sol = solve(gains, g_min, g_max, C_needed, rate=True) if C_cert >= C_needed else None
    holds = sol is not None and sol.verified
    out: dict[str, Any] = {
        "gains": {"l1": gains.l1, "l2": gains.l2, "l3": gains.l3, "l4": gains.l4},
        "g_min": float(g_min),
        "g_max": float(g_max),
        "C_certified": float(C_cert),
        "C_needed": float(C_needed),
        "holds": bool(holds),
    }
    if sol is not None:
        out["P"] = sol.P.tolist()
        out["rates"] = {"a": sol.a, "b": sol.b}
        out["check"] = {"lambda_max_Omega1": sol.worst[0], "lambda_max_Omega2": sol.worst[1]}
        if V0 is not None:
            out["V0"] = float(V0)
            out["settling_bound"] = settling_time(sol, V0)
    return out
