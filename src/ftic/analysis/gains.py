"""The paper's stability theory, eqs. (16)–(32), for given gains (``ftic check-gains``,
``ftic tune``). Apart from the laws: nothing here runs in a control loop.

Per mode ``i ∈ {a, p, s}`` with STA gains ``l1..l4`` and a bound ``d_c ≥ |ḋ|`` on the
derivative of the lumped disturbance (acceleration units, ``docs/paper-notes.md`` §1):

* (16): ``l1 > 5^¼ d_c^½``, ``l2 > 0``, ``l3 > d_c``,
  ``l4 > (8 l2² l3 + 22 l2² d_c + 9 l1² l2²) / (4 l3 − 4 d_c)`` (:func:`conditions`);
* ``Q`` (23), ``A`` (25), ``B`` (26), ``E`` (28) for ``θ = [|r|^½ sgn r, r, ρ]``;
  ``E`` depends on ``δ = ḋ·sgn(r) ∈ [−d_c, d_c]``; ``A − E(δ)`` is affine in δ, so its smallest
  eigenvalue is concave in δ and the worst case over the interval is at one of its ends
  (:func:`lyapunov`);
* (32): ``λ1 = λmin(Q)^½ λmin(A − E) / λmax(Q)`` (the paper prints ``A − C``; it means
  ``A − E``, ``docs/paper-notes.md`` §4), ``λ2 = λmin(B) / λmax(Q)``, and with
  ``V0 = θ0ᵀ Q θ0`` the settling-time bound ``T ≤ (2/λ2) ln(1 + λ2 √V0 / λ1)`` for the
  *sliding variable* (the error then decays exponentially, as ``e^(−k t)``);
* under (17): ``k1 > max{0.5/λ1, 0.5/λ2}`` (:func:`phi_condition`).

:func:`estimate_dc` estimates ``d_c`` per mode from a run's log; :func:`tuned` chooses gains
that satisfy (16) with a margin.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ftic.analysis import certificate as cert
from ftic.analysis.certificate import Gains
from ftic.analysis.stops import phi_settling
from ftic.control.continuity import shorter
from ftic.control.modes import SafetyStop
from ftic.control.multimodal import FRICTION, IMPLICIT
from ftic.robot.statics import NominalInverse
from ftic.sim.logfile import ROW_ARRAYS, LogError
from ftic.sim.loop import Result, find_segments

#: ``5^¼``, the factor of eq. (16)'s first condition.
FIFTH_ROOT = 5.0**0.25


@dataclass
class Condition:
    """One inequality ``lhs > rhs``."""

    name: str
    lhs: float
    rhs: float
    holds: bool


def l4_bound(l1: float, l2: float, l3: float, dc: float) -> float:
    """The right-hand side of (16)'s last condition (``inf`` when ``l3 ≤ d_c``)."""
    if not l3 > dc:
        return math.inf
    return (8 * l2**2 * l3 + 22 * l2**2 * dc + 9 * l1**2 * l2**2) / (4 * l3 - 4 * dc)


def conditions(l1: float, l2: float, l3: float, l4: float, dc: float) -> list[Condition]:
    """The four inequalities of (16), each with both sides."""
    rows = [
        ("l1 > 5^(1/4) d_c^(1/2)", l1, FIFTH_ROOT * math.sqrt(dc)),
        ("l2 > 0", l2, 0.0),
        ("l3 > d_c", l3, dc),
        ("l4 > (8 l2² l3 + 22 l2² d_c + 9 l1² l2²)/(4 l3 − 4 d_c)", l4, l4_bound(l1, l2, l3, dc)),
    ]
    return [Condition(n, float(a), float(b), bool(a > b)) for n, a, b in rows]


def Q_matrix(l1: float, l2: float, l3: float, l4: float) -> np.ndarray:
    """Eq. (23)."""
    return 0.5 * np.array(
        [[4 * l3 + l1**2, l1 * l2, -l1], [l1 * l2, 2 * l4 + l2**2, -l2], [-l1, -l2, 2.0]]
    )


def A_matrix(l1: float, l2: float, l3: float, l4: float) -> np.ndarray:
    """Eq. (25)."""
    return (
        0.5
        * l1
        * np.array(
            [[2 * l3 + l1**2, 0.0, -l1], [0.0, 2 * l4 + 5 * l2**2, -3 * l2], [-l1, -3 * l2, 1.0]]
        )
    )


def B_matrix(l1: float, l2: float, l3: float, l4: float) -> np.ndarray:
    """Eq. (26)."""
    return l2 * np.array([[l3 + 2 * l1**2, 0.0, 0.0], [0.0, l4 + l2**2, -l2], [0.0, -l2, 1.0]])


def E_matrix(l1: float, l2: float, delta: float) -> np.ndarray:
    """Eq. (28) for ``δ = ḋ·sgn(r)``."""
    return delta * np.array([[-l1, -0.5 * l2, 1.0], [-0.5 * l2, 0.0, 0.0], [1.0, 0.0, 0.0]])


def _eig(M: np.ndarray) -> tuple[float, float]:
    w = np.linalg.eigvalsh(0.5 * (M + M.T))
    return float(w[0]), float(w[-1])


@dataclass
class Lyapunov:
    """The matrices of the proof and the rates of (32) for one mode."""

    Q: list[list[float]]
    A_minus_E: list[list[float]]  # at the worst sign of ḋ
    B: list[list[float]]
    lambda_min_Q: float
    lambda_max_Q: float
    lambda_min_A_minus_E: float
    worst_ddot: float  # the δ = ḋ·sgn(r) of the worst case
    lambda_min_B: float
    lambda1: float
    lambda2: float


def lyapunov(l1: float, l2: float, l3: float, l4: float, dc: float) -> Lyapunov:
    """Q, A − E (worst case over the sign of ḋ), B, their extreme eigenvalues and λ1, λ2."""
    Q, A, B = Q_matrix(l1, l2, l3, l4), A_matrix(l1, l2, l3, l4), B_matrix(l1, l2, l3, l4)
    cases = [(_eig(A - E_matrix(l1, l2, d))[0], d) for d in (dc, -dc)]
    lam_ae, worst = min(cases)
    qmin, qmax = _eig(Q)
    bmin = _eig(B)[0]
    lam1 = math.sqrt(max(qmin, 0.0)) * lam_ae / qmax
    return Lyapunov(
        Q.tolist(),
        (A - E_matrix(l1, l2, worst)).tolist(),
        B.tolist(),
        qmin,
        qmax,
        lam_ae,
        worst,
        bmin,
        lam1,
        bmin / qmax,
    )


def V0(l1: float, l2: float, l3: float, l4: float, r0: float, rho0: float) -> float:
    """``θ0ᵀ Q θ0`` with ``θ0 = [|r0|^½ sgn r0, r0, ρ0]`` (eqs. (21)–(22))."""
    theta = np.array([math.copysign(math.sqrt(abs(r0)), r0), r0, rho0])
    return float(theta @ Q_matrix(l1, l2, l3, l4) @ theta)


def settling_bound(lam1: float, lam2: float, v0: float) -> float | None:
    """``T ≤ (2/λ2) ln(1 + λ2 √V0 / λ1)`` of (32); ``None`` unless ``λ1, λ2 > 0``."""
    if not (lam1 > 0 and lam2 > 0):
        return None
    return 2.0 / lam2 * math.log1p(lam2 * math.sqrt(max(v0, 0.0)) / lam1)


def phi_condition(k1: float, lam1: float, lam2: float) -> Condition:
    """The condition on ``k1`` under (17): ``k1 > max{0.5/λ1, 0.5/λ2}`` (fails for λ ≤ 0)."""
    rhs = max(0.5 / lam1 if lam1 > 0 else math.inf, 0.5 / lam2 if lam2 > 0 else math.inf)
    return Condition("k1 > max{0.5/λ1, 0.5/λ2}", float(k1), rhs, bool(k1 > rhs))


def mode_report(
    gains: dict[str, float], dc: float, r0: float = 0.0, rho0: float = 0.0
) -> dict[str, Any]:
    """Everything of (16)–(32) for one mode's gains ``{l1, l2, l3, l4}`` and ``d_c``."""
    l1, l2, l3, l4 = (float(gains[k]) for k in ("l1", "l2", "l3", "l4"))
    conds = conditions(l1, l2, l3, l4, dc)
    lyap = lyapunov(l1, l2, l3, l4, dc)
    v0 = V0(l1, l2, l3, l4, r0, rho0)
    return {
        "gains": {"l1": l1, "l2": l2, "l3": l3, "l4": l4},
        "d_c": dc,
        "conditions": [asdict(c) for c in conds],
        "holds": all(c.holds for c in conds),
        "lyapunov": asdict(lyap),
        "positive_definite": {
            "Q": lyap.lambda_min_Q > 0,
            "A_minus_E": lyap.lambda_min_A_minus_E > 0,
            "B": lyap.lambda_min_B > 0,
        },
        "proof_holds": lyap.lambda_min_Q > 0
        and lyap.lambda_min_A_minus_E > 0
        and lyap.lambda_min_B > 0,
        "A_minus_E_needs_l3": ae_necessary(l1, l3, dc),
        "r0": r0,
        "rho0": rho0,
        "V0": v0,
        "settling_bound": settling_bound(lyap.lambda1, lyap.lambda2, v0),
    }


def ae_necessary(l1: float, l3: float, dc: float) -> float:
    """The bound ``d_c + 2 d_c² / l1²`` that ``l3`` must exceed for ``A − E`` to be positive
    definite at all: the minor of rows and columns 1 and 3 of ``A − E(d_c)`` is
    ``l1² (l3 − d_c) / 2 − d_c²``. (16) only asks ``l3 > d_c``, so gains that satisfy (16) can
    leave ``A − E`` indefinite and the proof's step from (29) to (30) open."""
    return dc + 2.0 * dc**2 / l1**2 if l1 > 0 else math.inf


def proof_holds(l1: float, l2: float, l3: float, l4: float, dc: float) -> bool:
    """``Q``, ``A − E`` (both signs of ``ḋ``) and ``B`` positive definite: (29) → (32)."""
    ly = lyapunov(l1, l2, l3, l4, dc)
    return ly.lambda_min_Q > 0 and ly.lambda_min_A_minus_E > 0 and ly.lambda_min_B > 0


#: The factors over (16)'s bounds that :func:`tuned` searches (times the margin): ``l1`` over
#: ``5^¼ d_c^½``, ``l3`` over ``d_c``, ``l4`` over its bound.
L1_FACTORS = tuple(float(x) for x in np.linspace(1.0, 4.0, 31))
L3_FACTORS = tuple(float(x) for x in np.linspace(1.0, 8.0, 71))
L4_FACTORS = (1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0)


def tuned(dc: float, margin: float = 1.1, l2: float = 0.5) -> dict[str, float]:
    """The smallest gains (smallest ``l3``, then ``l1``, then ``l4``: ``l3·h`` is the relay's
    step per tick) that satisfy (16) with ``margin > 1`` for ``d_c`` *and* make ``Q``, ``A − E``
    and ``B`` positive definite for ``|ḋ| ≤ margin·d_c``, which (16) alone does not
    (:func:`ae_necessary`). ``l2`` is kept small: the ``l4`` bound grows as ``l2²``."""
    dc = max(float(dc), 1e-6)
    for b in L3_FACTORS:
        l3 = margin * b * dc
        for a in L1_FACTORS:
            l1 = margin * a * FIFTH_ROOT * math.sqrt(dc)
            if not l3 > margin * ae_necessary(l1, l3, dc):
                continue
            for c in L4_FACTORS:
                l4 = margin * c * l4_bound(l1, l2, l3, dc)
                if proof_holds(l1, l2, l3, l4, margin * dc):
                    return {"l1": l1, "l2": l2, "l3": l3, "l4": l4}
    raise ValueError(f"no gains in the searched range for d_c = {dc:g}, l2 = {l2:g}")


#: The time span [s] over which :func:`estimate_dc` takes ``ḋ`` as a difference quotient.
DC_WINDOW = 0.02


def _slope(d: np.ndarray, lag: int, dt: float) -> np.ndarray:
    """``max_i |d_i(t + lag·dt) − d_i(t)| / (lag·dt)`` per start tick (``[0]`` if too short)."""
    if len(d) <= lag:
        return np.zeros(1)
    return np.abs(d[lag:] - d[:-lag]).max(axis=1) / (lag * dt)


def estimate_dc(result: Any, experiment: Any, window: float = DC_WINDOW) -> list[dict[str, Any]]:
    """Per segment of a run, the largest ``|ḋ_i|`` of the lumped disturbance
    (:class:`ftic.robot.statics.NominalInverse`), with ``r`` and ``d`` at the segment's first tick
    (for ``V0``: ``ρ(t_k) = d(t_k)``, as ``z`` starts at zero). A switch's own jump is no
    derivative: only ticks inside the segment count.

    ``d`` contains the model's error on the command, ``(M⁻¹M0 − I)·a``, and in discrete time the
    command chatters from tick to tick (the relay ``l3·sgn r`` and ``l1|r|^½ sgn r`` on the
    ``O(h²)`` band of ``r``): a quotient over one tick then measures that chattering, which grows
    with the gains faster than they do, and no gains satisfy (16) for it. ``d_c`` is therefore
    the quotient over ``window`` (20 ms: the disturbance the continuous-time proof is about);
    ``d_c_tick``, over one tick, is reported beside it."""

    inv = NominalInverse(experiment.robot)
    d = inv.disturbance(result.q, result.v, result.a, result.tau, result.tau_h)
    lag = max(round(window / result.dt), 1)
    out = []
    for seg in result.segments:
        ds = d[seg.first : seg.stop]
        j = int(np.argmax(np.abs(result.r[seg.first])))
        out.append(
            {
                "mode": seg.mode.name,
                "start": seg.start,
                "end": seg.end,
                "d_c": float(_slope(ds, lag, result.dt).max()),
                "d_c_tick": float(_slope(ds, 1, result.dt).max()),
                "window": lag * result.dt,
                "r0": float(result.r[seg.first, j]),
                "rho0": float(ds[0, j]),
            }
        )
    return out


MODE_KEY = {"AIM": "aim", "PIM": "pim", "SSM": "ssm"}


def scenario_gains(experiment: Any, mode: str) -> dict[str, float]:
    """A mode's STA gains as built (the largest over joints: the check is per component, and
    every shipped scenario has one value per gain)."""
    g = experiment.gains[MODE_KEY[mode]]
    return {k: float(np.max(g[k])) for k in ("l1", "l2", "l3", "l4")} | {
        f"{k}_min": float(np.min(g[k])) for k in ("l1", "l2", "l3", "l4")
    }


def result_from_log(log: dict[str, np.ndarray], experiment: Any) -> Any:
    """A :class:`~ftic.sim.loop.Result` from the arrays of a ``log.npz`` of ``experiment``'s
    scenario, with its segments.

    Raises:
        LogError: an array the report needs is missing, ``q``, ``v`` or ``a`` is not finite (they
            go to Pinocchio), or ``law`` names a law the scenario does not have.
    """
    missing = [n for n in Result.ARRAYS if n not in log and n != "saturated"]
    if missing:
        raise LogError(
            f"it has no {', '.join(map(repr, missing))} array" + "s" * (len(missing) > 1)
        )
    names = [n for n in Result.ARRAYS if n in log]
    arrays: dict[str, Any] = {n: np.asarray(log[n]) for n in names}
    for n in names:  # float16 or float32 logs: Pinocchio takes float64
        if ROW_ARRAYS.get(n) == "f":
            arrays[n] = arrays[n].astype(np.float64)
    for n in ("q", "v", "a"):
        rows = np.flatnonzero(~np.isfinite(arrays[n]).all(axis=1))
        if len(rows):
            raise LogError(f"{n} is not finite at row {rows[0]} (t = {arrays['t'][rows[0]]:.6g} s)")
    n_laws = len(experiment.controller.laws)
    law = arrays["law"]
    if len(law) and (law.min() < 0 or law.max() >= n_laws):
        bad = law[(law < 0) | (law >= n_laws)][0]
        raise LogError(f"law holds {bad}, expected 0 to {n_laws - 1} (the scenario's laws)")
    result = Result(
        **arrays,
        joint_names=list(experiment.robot.joint_names),
        dt=float(log["dt"]) if "dt" in log else float(experiment.scenario.sim.dt),
    )
    controller = experiment.controller
    modes = [law.mode for law in controller.laws]
    result.segments = find_segments(result.law, result.t, modes, controller.supervisor.stop)
    return result


def check(
    experiment: Any, result: Any, dc: float | None = None, estimated_from: str = "a run"
) -> dict[str, Any]:
    """The report of ``ftic check-gains``: per segment, (16)–(32) for its mode's gains, with
    ``d_c`` given or estimated from ``result``; ϕ's transition time at each switch."""

    s = experiment.scenario
    estimates = estimate_dc(result, experiment)
    k1, k2 = s.controller.phi.k1, s.controller.phi.k2
    inv = NominalInverse(experiment.robot)
    modes = []
    lams: list[tuple[float, float]] = []
    for seg, est in zip(result.segments, estimates, strict=True):
        gains = scenario_gains(experiment, seg.mode.name)
        d = float(dc) if dc is not None else est["d_c"]
        rep = mode_report(gains, d, est["r0"], est["rho0"])
        rep.update(
            mode=seg.mode.name,
            start=seg.start,
            end=seg.end,
            forced=seg.forced,
            d_c_source="given (--dc)" if dc is not None else f"estimated from {estimated_from}",
            d_c_estimated=est["d_c"],
            d_c_tick=est["d_c_tick"],
            d_c_window=est["window"],
        )
        if seg.first > 0:
            phi = result.phi[seg.first]
            if getattr(experiment.controller, "ramp_ticks", 0):  # the force's jump: on the ramp
                phi = phi - (result.tau_h[seg.first] - result.tau_h[seg.first - 1])
            phi0 = inv.acceleration_units(result.q[seg.first], phi)
            bound = s.controller.phi.settle
            if seg.mode.name == "SSM":
                bound = shorter(bound, s.controller.ssm.settle)
            settle = phi_settling(phi0, k1, k2, bound)
            rep["phi"] = {
                "phi0": phi0.tolist(),
                "transition_time": settle,
                "time_left": seg.end - seg.start,
                "settles_in_segment": settle <= seg.end - seg.start,
            }
        lams.append((rep["lyapunov"]["lambda1"], rep["lyapunov"]["lambda2"]))
        modes.append(rep)
    worst = (min(x for x, _ in lams), min(y for _, y in lams)) if lams else (0.0, 0.0)
    k1cond = asdict(phi_condition(k1, *worst))
    return {
        "scenario": s.name,
        "modes": modes,
        "holds": all(m["holds"] for m in modes),
        "proof_holds": all(m["proof_holds"] for m in modes),
        "phi": {"k1": k1, "k2": k2, "condition": k1cond},
    }


def report_text(doc: dict[str, Any]) -> str:
    """``ftic check-gains``'s printed report."""
    lines = [f"gain conditions of Yang & Sun (2022), eq. (16)–(32), for {doc['scenario']}:"]
    for m in doc["modes"]:
        g = m["gains"]
        lines.append(
            f"\n{m['mode']} [{m['start']:g}, {m['end']:g}) s: l1 = {g['l1']:g}, l2 = {g['l2']:g}, "
            f"l3 = {g['l3']:g}, l4 = {g['l4']:g}; d_c = {m['d_c']:.4g} ({m['d_c_source']})"
        )
        lines.append(
            f"  d_c as the |ḋ| quotient over {m['d_c_window'] * 1e3:.3g} ms: "
            f"{m['d_c_estimated']:.4g}; over one tick (discrete chattering): {m['d_c_tick']:.4g}"
        )
        for c in m["conditions"]:
            mark = "holds" if c["holds"] else "FAILS"
            lines.append(f"  {mark:5}  {c['name']}: {c['lhs']:.4g} vs {c['rhs']:.4g}")
        mark = "holds" if g["l3"] > m["A_minus_E_needs_l3"] else "FAILS"
        lines.append(
            f"  {mark:5}  A − E > 0 needs l3 > d_c + 2 d_c²/l1² (not in (16)): "
            f"{g['l3']:.4g} vs {m['A_minus_E_needs_l3']:.4g}"
        )
        ly = m["lyapunov"]
        lines.append(
            f"  λmin(Q) = {ly['lambda_min_Q']:.4g}, λmin(A − E) = {ly['lambda_min_A_minus_E']:.4g} "
            f"(ḋ·sgn r = {ly['worst_ddot']:.4g}), λmin(B) = {ly['lambda_min_B']:.4g}"
        )
        bound = m["settling_bound"]
        tb = "none (λ1 or λ2 ≤ 0)" if bound is None else f"{bound:.4g} s (for r; e then decays)"
        lines.append(
            f"  λ1 = {ly['lambda1']:.4g}, λ2 = {ly['lambda2']:.4g}, V0 = {m['V0']:.4g}, T ≤ {tb}"
        )
        if "phi" in m:
            p = m["phi"]
            ok = "settles in time" if p["settles_in_segment"] else "OUTLASTS the segment"
            lines.append(
                f"  ϕ at the switch: transition {p['transition_time']:.3g} s, "
                f"{p['time_left']:.3g} s in the segment: {ok}"
            )
    c = doc["phi"]["condition"]
    lines.append(
        f"\nϕ (17): k1 = {c['lhs']:g} vs max(0.5/λ1, 0.5/λ2) = {c['rhs']:.4g}: "
        + ("holds" if c["holds"] else "FAILS")
    )
    failing = [m["mode"] for m in doc["modes"] if not m["holds"]]
    lines.append(
        "all conditions of (16) hold"
        if not failing
        else f"the gains VIOLATE (16) in {', '.join(failing)} (sufficient conditions: a run may "
        "still converge)"
    )
    open_ = [m["mode"] for m in doc["modes"] if not m["proof_holds"]]
    lines.append(
        "Q, A − E and B are positive definite in every mode (the proof's (29) → (32) holds)"
        if not open_
        else f"Q, A − E or B is NOT positive definite in {', '.join(open_)}: (16) does not imply "
        "A − E > 0, which needs l3 > d_c + 2 d_c²/l1²"
    )
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# The certificate (ftic.analysis.certificate) on a run: G = M⁻¹M0 and C from ẇ and ϕ̇


#: The certificate covers each segment from this many seconds after its start (or from when ϕ
#: has settled, if later): the start transients of the reference and of the arm, where ẇ is
#: large (AIM on the paper scenario: 167 rad/s³ at t = 1 ms, from the admittance reference's
#: jerk, 11 after 0.5 s), are left out and said so (``ftic check-gains --after``).
TRANSIENT = 0.5


def integral(experiment: Any, result: Any, seg: Any) -> np.ndarray:
    """The super-twisting integral ``z`` of eqs. (13)–(15) at each tick of one segment of a
    run, ``(N, n)``, rebuilt from the logged ``r`` as the law integrates it (explicit Euler,
    ``z ← z + h(l3 sgn r + l4 r)`` after each tick): from 0 on entry, or, where the controller
    hands the integral over on entry to the segment's mode (``controller.<mode>.handover:
    integral``), from the last law's at its end, ``σ_new σ_old z_old``. Effort saturation's
    anti-windup is not rebuilt (the certificate leaves clamped ticks out)."""
    controller = experiment.controller
    segments = list(result.segments)
    index = next(i for i, s in enumerate(segments) if s is seg)
    r = result.r[seg.first : seg.stop]
    law = controller.laws[seg.law]
    gains = experiment.gains[MODE_KEY[seg.mode.name]]
    l3 = np.asarray(gains["l3"], dtype=float)
    l4 = np.asarray(gains["l4"], dtype=float)
    dt = float(result.dt)
    z = np.zeros(r.shape)
    handed: frozenset = getattr(controller, "handover", frozenset())
    if index > 0 and law.mode in handed:
        before = segments[index - 1]
        old = controller.laws[before.law]
        z_old = integral(experiment, result, before)[-1]
        r_old = result.r[before.stop - 1]
        g_old = experiment.gains[MODE_KEY[before.mode.name]]
        z_old = z_old + dt * (
            np.asarray(g_old["l3"], dtype=float) * np.sign(r_old)
            + np.asarray(g_old["l4"], dtype=float) * r_old
        )
        z[:] = old.sign * law.sign * z_old
    if len(r) > 1:
        z[1:] += np.cumsum(dt * (l3 * np.sign(r[:-1]) + l4 * r[:-1]), axis=0)
    return z


def _input_gain_figures(G: np.ndarray, g: np.ndarray) -> dict[str, Any]:
    """Over a run's ``G = M⁻¹M0`` (``(N, n, n)``, diagonal ``g``): the range of its eigenvalues
    (``eig``) and of its symmetric part's (``sym``), and the coupling ``max_j Σ_{k≠j} |G_jk| /
    G_jj``."""
    off = np.abs(G).sum(axis=2) - np.abs(g)
    eig = np.linalg.eigvals(G).real
    sym = np.linalg.eigvalsh(0.5 * (G + np.swapaxes(G, 1, 2)))
    return {
        "eig": (float(eig.min()), float(eig.max())),
        "sym": (float(sym.min()), float(sym.max())),
        "coupling": float(np.max(off / np.abs(g))),
    }


def sliding_data(
    experiment: Any, result: Any, seg: Any, after: float = TRANSIENT
) -> dict[str, Any]:
    """For one segment of a run, what the certificate needs (``docs/controllers.md``, "A
    certificate that holds"), per tick and joint:

    * ``G = M(q)⁻¹M0(q)`` (true and nominal inertia; with implicit friction compensation
      ``M0 + h·D_c``): its diagonal ``g`` (the per-joint input gain), the range of its
      eigenvalues and of its symmetric part's, and the coupling ``max_j Σ_{k≠j} |G_jk| / G_jj``;
    * ``w = M0⁻¹(ΔM·ff + Δh)`` with ``ΔM = M − M0``, ``Δh = h − h0`` (``h = C q̇ + G + F q̇`` of
      the true model, ``h0 = C0 q̇ + G0 + D_c q̇`` what the controller compensates) and the
      reference feed-forward ``ff = q̈_ref + k ė`` of a tracking mode (``q̇_ref = r − k e + q̇``
      exactly from the log, ``q̈_ref`` its central difference); the stop (``r = q̇``) has no
      ``ff`` and enters with the opposite sign, ``ṙ = −G(STA − ϕ + w)``;
    * ``δ = σ·d(ϕ − w)/dt`` over each tick (``σ = +1`` tracking, ``−1`` stop), the
      perturbation the certificate bounds by ``C``, and ``ẇ`` alone;
    * the reconstructed STA integral ``z`` and ``ρ = z + σ(ϕ − w)``, for ``V0``;
    * ``calm``: the ticks the certificate covers, from ``t1``, the later of ϕ having settled
      and ``after`` seconds into the segment (:data:`TRANSIENT`), to the segment's end.

    Nothing here uses the lumped closed-loop disturbance: ``w`` does not contain the command."""

    robot = experiment.robot
    controller = experiment.controller
    law = controller.laws[seg.law]
    sl = slice(seg.first, seg.stop)
    q, v, r = result.q[sl], result.v[sl], result.r[sl]
    phi_log = result.phi[sl]
    N, n = v.shape
    dt = float(result.dt)
    table = controller.torque_table
    D_c = np.asarray(table[FRICTION], dtype=float)
    implicit = np.asarray(table[IMPLICIT], dtype=float)
    M, M0, dh = NominalInverse(robot).model_error(robot, q, v, D_c)
    phi = np.linalg.solve(M0, phi_log[..., None])[..., 0]  # the log holds M0 ϕ
    M0c = M0 + np.eye(n) * implicit  # what multiplies the command
    G = np.linalg.solve(M, M0c)
    stop = isinstance(law, SafetyStop)
    if stop:
        sigma = -1.0
        x = dh
    else:
        sigma = 1.0
        k = np.asarray(experiment.gains[MODE_KEY[seg.mode.name]]["k"], dtype=float)
        theta = controller.angles.to_angles(q) if controller.angles is not None else q
        e = result.q_ref[sl] - theta
        if controller.angles is not None:
            e = np.vstack([controller.angles.wrap(row) for row in e])
        q_ref_dot = r - k * e + v
        q_ref_ddot = np.gradient(q_ref_dot, dt, axis=0) if N > 1 else np.zeros_like(v)
        ff = q_ref_ddot + k * (r - k * e)
        x = np.einsum("nij,nj->ni", M - M0c, ff) + dh
    w = np.linalg.solve(M0c, x[..., None])[..., 0]
    delta = sigma * np.diff(phi - w, axis=0) / dt if N > 1 else np.zeros((0, n))
    w_dot = np.diff(w, axis=0) / dt if N > 1 else np.zeros((0, n))
    settled = np.all(phi_log == 0.0, axis=1)
    t = result.t[sl]
    covered = settled & (t >= seg.start + after - 1e-9)
    covered = np.logical_and.accumulate(covered[::-1])[::-1]  # from t1 to the end
    calm = covered[:-1]
    g = np.einsum("nii->ni", G)
    z = integral(experiment, result, seg)
    rho = z + sigma * (phi - w)
    return {
        "t": t,
        "g": g,
        **_input_gain_figures(G, g),
        "delta": delta,
        "w_dot": w_dot,
        "calm": calm,
        "covered": covered,
        "phi_zero": phi_log == 0.0,
        "r": r,
        "rho": rho,
        "stop": stop,
    }


#: What the certificate does not cover, in plain words (``ftic check-gains``, JSON
#: ``certificate.not_covered``).
NOT_COVERED = (
    "the coupling between joints: the argument is per joint, on the diagonal G_jj of "
    "G = M⁻¹M0; the off-diagonal terms (the 'coupling' figure, Σ_k≠j |G_jk| / G_jj) carry the "
    "other joints' super-twisting terms, whose derivative has no bound as their r → 0, so they "
    "are not a bounded disturbance and are left out",
    "ϕ's transient after a switch: C is taken after ϕ has settled (ϕ̇ = −k1 ϕ − k2 sgn ϕ is "
    "not small, 'C_with_phi'); the settling bound counts from that instant",
    "the start of each segment, before t1 (its first {after:g} s, --after: the reference's and "
    "the arm's start transients, most of the reaching phase in AIM), and any state the run did "
    "not visit: g_min, g_max and C are measured on the states of this run, not over a region; "
    "a larger push or another trajectory needs its own check",
    "discrete time: the certificate is for the continuous-time law; at a control period h "
    "the sliding variable stays in a band of size O(h²) instead of reaching zero",
    "effort saturation: ticks where a torque was clamped are outside the model",
)


def certificate(experiment: Any, result: Any, after: float = TRANSIENT) -> dict[str, Any]:
    """The certificate of :mod:`ftic.analysis.certificate` for each mode the run visits, per joint:
    ``g`` ranges over ``G_jj`` on the mode's segments, ``C_needed`` is the largest
    ``|δ_j| = |d(ϕ − w)_j/dt|`` over the covered ticks (:func:`sliding_data`), the LMI gives the
    largest ``C`` the gains certify and, when it covers ``C_needed``, ``P`` and the
    settling-time bound from ``t1``. A joint ``holds`` when ``C_certified ≥ C_needed``; a mode
    when every joint does."""

    names = list(experiment.robot.joint_names)
    n = len(names)
    by_mode: dict[str, list[tuple[Any, dict[str, Any]]]] = {}
    for seg in result.segments:
        if seg.stop - seg.first >= 3:
            data = sliding_data(experiment, result, seg, after)
            by_mode.setdefault(seg.mode.name, []).append((seg, data))
    modes: dict[str, Any] = {}
    for mode, items in by_mode.items():
        gains = experiment.gains[MODE_KEY[mode]]
        joints = [_joint_certificate(cert, gains, items, j, names[j], n) for j in range(n)]
        binding = min(joints, key=_slack)
        bounds = [x.get("settling_bound") for x in joints]
        finite = [float(b) for b in bounds if b is not None]
        modes[mode] = {
            "holds": all(x["holds"] for x in joints),
            "C_certified": binding["C_certified"],
            "C_needed": binding["C_needed"],
            "binding_joint": binding["name"],
            "g_min": min(x["g_min"] for x in joints),
            "g_max": max(x["g_max"] for x in joints),
            "settling_bound": max(finite) if len(finite) == len(bounds) else None,
            "settles_in_segment": all(x.get("settles_in_segment", False) for x in joints),
            "C_from_phi_settled": max(x["C_from_phi_settled"] for x in joints),
            "C_with_phi": max(x["C_with_phi"] for x in joints),
            "G": {
                "eig_min": min(d["eig"][0] for _, d in items),
                "eig_max": max(d["eig"][1] for _, d in items),
                "sym_min": min(d["sym"][0] for _, d in items),
                "sym_max": max(d["sym"][1] for _, d in items),
                "coupling": max(d["coupling"] for _, d in items),
            },
            "joints": joints,
        }
    return {
        "holds": bool(modes) and all(m["holds"] for m in modes.values()),
        "per": "joint",
        "g": "diagonal G_jj of G = M⁻¹M0 over the states the run visits",
        "C": f"max |d(ϕ − w)_j/dt| per joint over one tick, from t1 = the later of ϕ settled "
        f"and {after:g} s into the segment, to its end",
        "after": after,
        "lmi": "V = ζᵀPζ, ζ = (|r|^½ sgn r, r, ρ): V̇ < 0 at g_min and g_max for |δ| ≤ C "
        "(ftic.analysis.certificate)",
        "modes": modes,
        "not_covered": [x.format(after=after) for x in NOT_COVERED],
    }


GAIN_KEYS = ("l1", "l2", "l3", "l4")


def joint_gains(gains: dict[str, Any], j: int, n: int) -> Any:
    """Joint ``j``'s :class:`ftic.analysis.certificate.Gains` from a mode's gains (scalars or per
    joint)."""

    return Gains(*(float(np.broadcast_to(np.asarray(gains[k], float), (n,))[j]) for k in GAIN_KEYS))


def _slack(x: dict[str, Any]) -> float:
    """``C_certified / C_needed`` (the binding joint has the smallest)."""
    need = x["C_needed"]
    if not math.isfinite(need):
        return -math.inf
    return x["C_certified"] / need if need > 0 else math.inf


def measured_need(items: list[tuple[Any, dict[str, Any]]], j: int) -> dict[str, Any]:
    """Joint ``j``'s figures over a mode's segments: ``g_min``, ``g_max``, ``C_needed`` (NaN if
    some segment has no covered tick), ``C_from_phi_settled`` (without the start window),
    ``C_with_phi`` (every tick) and the largest ``|ẇ_j|``."""

    def peak(x: np.ndarray) -> float:
        return float(np.abs(x).max(initial=0.0))

    covered = [d["delta"][d["calm"], j] for _, d in items]
    settled = []
    for _, d in items:
        phi0 = np.logical_and.accumulate(np.all(d["phi_zero"], axis=1)[::-1])[::-1][:-1]
        settled.append(d["delta"][phi0, j])
    return {
        "g_min": min(float(d["g"][:, j].min()) for _, d in items),
        "g_max": max(float(d["g"][:, j].max()) for _, d in items),
        "C_needed": max(peak(c) for c in covered) if all(c.size for c in covered) else math.nan,
        "C_from_phi_settled": max(peak(c) for c in settled),
        "C_with_phi": max(peak(d["delta"][:, j]) for _, d in items),
        "w_dot_max": max(peak(d["w_dot"][:, j]) for _, d in items),
    }


def _joint_certificate(
    cert: Any, gains: dict[str, Any], items: list[tuple[Any, dict[str, Any]]], j: int, name: str,
    n: int,
) -> dict[str, Any]:  # fmt: skip
    lj = joint_gains(gains, j, n)
    need = measured_need(items, j)
    C_need = need["C_needed"]
    covered = math.isfinite(C_need)
    rep = cert.joint_report(lj, need["g_min"], need["g_max"], C_need if covered else lj.l3)
    rep.update(need, name=name, covered=covered)
    rep["holds"] = bool(rep["holds"] and covered)
    if rep["holds"]:
        sol = cert.solve(lj, need["g_min"], need["g_max"], C_need, rate=True)
        segs = []
        for seg, d in items:
            k = int(np.argmax(d["covered"]))
            V0 = sol.V(float(d["r"][k, j]), float(d["rho"][k, j]))
            T = cert.settling_time(sol, V0)
            t1 = float(d["t"][k])
            segs.append(
                {
                    "start": seg.start,
                    "end": seg.end,
                    "t1": t1,
                    "V0": V0,
                    "settling_bound": T,
                    "settles_in_segment": T is not None and t1 + T <= seg.end,
                }
            )
        rep["segments"] = segs
        finite = [s["settling_bound"] for s in segs]
        rep["settling_bound"] = None if None in finite else max(finite)
        rep["settles_in_segment"] = all(s["settles_in_segment"] for s in segs)
    return rep


def certificate_text(doc: dict[str, Any]) -> str:
    """The certificate's part of ``ftic check-gains``' printed report."""

    def num(x: float | None, fmt: str = ".4g") -> str:
        return "none" if x is None or not math.isfinite(x) else format(x, fmt)

    lines = [
        "\ncertificate (ftic.analysis.certificate; docs/controllers.md, "
        "'A certificate that holds'):",
        "  V = ζᵀPζ, ζ = (|r|^½ sgn r, r, ρ), per joint, for ṙ = −g(STA(r) + ρ), ρ̇ = l3 sgn r + "
        "l4 r + δ, g in [g_min, g_max], |δ| ≤ C",
        f"  g: {doc['g']}; C: {doc['C']}",
    ]
    for mode, m in doc["modes"].items():
        G = m["G"]
        mark = "HOLDS" if m["holds"] else "FAILS"
        lines.append(
            f"\n{mode}: {mark}  (binding joint {m['binding_joint']}: certified C = "
            f"{num(m['C_certified'])}, the run needs {num(m['C_needed'])})"
        )
        lines.append(
            f"  G = M⁻¹M0: eigenvalues in [{G['eig_min']:.3g}, {G['eig_max']:.3g}], symmetric part "
            f"in [{G['sym_min']:.3g}, {G['sym_max']:.3g}], coupling Σ|G_jk|/G_jj up to "
            f"{G['coupling']:.3g} (not covered)"
        )
        for x in m["joints"]:
            g = x["gains"]
            verdict = "holds" if x["holds"] else "FAILS"
            extra = ""
            if x["holds"]:
                T = x.get("settling_bound")
                where = "" if x.get("settles_in_segment") else ", PAST the segment's end"
                extra = f"; r = 0 within {num(T, '.3g')} s of t1{where}"
            elif not x["covered"]:
                extra = "; ϕ never settles in the segment: nothing covered"
            lines.append(
                f"  {verdict:5}  {x['name']}: l = {g['l1']:.4g}, {g['l2']:.4g}, {g['l3']:.4g}, "
                f"{g['l4']:.4g}; g in [{x['g_min']:.3g}, {x['g_max']:.3g}]; C certified "
                f"{x['C_certified']:.4g} vs needed {num(x['C_needed'])} (ϕ settled, "
                f"no window: {x['C_from_phi_settled']:.4g}; with ϕ's transient: "
                f"{x['C_with_phi']:.4g}){extra}"
            )
    lines.append(
        "\nthe certificate HOLDS in every mode"
        if doc["holds"]
        else "the certificate does NOT hold in "
        + ", ".join(k for k, m in doc["modes"].items() if not m["holds"])
    )
    lines.append("what it does not cover:")
    lines.extend(f"  - {x}" for x in doc["not_covered"])
    return "\n".join(lines)
