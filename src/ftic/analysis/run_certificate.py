"""The certificate of :mod:`ftic.analysis.certificate` on a run (``ftic check-gains``,
``ftic tune --target certificate``): per mode and joint, the input gain ``G = M⁻¹M0`` the run
met (``g_min``, ``g_max`` of ``G_jj``) and the ``C`` it needed, from ``ẇ`` and ``ϕ̇`` rebuilt from
the log (:func:`sliding_data`), never the lumped ``d``; then the largest ``C`` the gains certify
and a settling-time bound (:func:`certificate`). Apart from the laws: nothing here runs in a
control loop.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ftic.analysis import certificate as cert
from ftic.analysis.certificate import Gains
from ftic.analysis.gains import MODE_KEY
from ftic.control.modes import SafetyStop
from ftic.control.multimodal import FRICTION, IMPLICIT
from ftic.robot.statics import NominalInverse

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
