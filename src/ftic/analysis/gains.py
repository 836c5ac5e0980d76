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

from ftic.analysis.stops import phi_settling
from ftic.control.continuity import shorter
from ftic.robot.statics import NominalInverse
from ftic.sim.logfile import ROW_ARRAYS, LogError
from ftic.sim.result import Result, find_segments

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
