"""A model's inertial parameters: checked (impossible masses and inertias, a singular mass
matrix) and perturbed into a nominal model (:class:`Perturbation`, :func:`perturbed`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ftic.errors import PerturbationError, RobotError
from ftic.files import abridged, quoted


@dataclass(frozen=True)
class Perturbation:
    """How the nominal model differs from the true one, link by link.

    Each moving link's mass, centre-of-mass position (in the link frame) and rotational inertia
    about the centre of mass are multiplied by the given factors, then, if ``random > 0``, by an
    extra factor ``1 + random·u`` with ``u ~ U(−1, 1)`` drawn per link and per quantity from
    ``np.random.default_rng(seed)``. Friction is always unknown to the nominal model.

    A factor is one number for every link, or a mapping ``{link name: factor}`` (links left out
    keep 1). The links are the child links of the joints (:func:`moving_links`); links fixed to
    them are merged into them by Pinocchio and scale with them.

    Args:
        mass_scale: factor on link masses.
        com_scale: factor on centre-of-mass positions.
        inertia_scale: factor on rotational inertias.
        random: size of the random relative perturbation, in [0, 1).
        seed: seed of the random perturbation.
    """

    mass_scale: float | Mapping[str, float] = 1.0
    com_scale: float | Mapping[str, float] = 1.0
    inertia_scale: float | Mapping[str, float] = 1.0
    random: float = 0.0
    seed: int = 0


_INERTIA_RTOL = 1e-4  # tolerance on principal moments, relative to their sum (rounded URDFs)


_INERTIA_ATOL = 1e-12  # kg·m², and absolute: float noise on a zero inertia (icub)


_MASS_MATRIX_RTOL = 1e-12  # smallest eigenvalue of M(q) accepted, relative to max |M_ij| (or 1)


def _link_names(model: pin.Model) -> dict[int, str]:
    """The name of each joint's child link (its body), else of the joint itself."""
    names = {i: str(model.names[i]) for i in range(model.njoints)}
    names.update({joint: link for link, joint in moving_links(model).items()})
    return names


def _inertia_problem(inertia: pin.Inertia, *, triangle: bool = True) -> str | None:
    """What is physically impossible about one rigid body's inertial parameters, if anything.

    ``triangle=False`` skips the triangle inequality of the principal moments.
    """
    with np.errstate(all="ignore"):
        mass = float(inertia.mass)
        com = np.asarray(inertia.lever, dtype=float)
        rot = np.asarray(inertia.inertia, dtype=float)
        if not (np.isfinite(mass) and mass >= 0.0):
            return f"mass {mass:.6g} kg: expected a finite mass ≥ 0"
        if not np.all(np.isfinite(com)):
            return f"centre of mass {_vec(com)} m: expected finite coordinates"
        if not np.all(np.isfinite(rot)):
            return "a non-finite rotational inertia: expected finite ixx … izz"
        if mass == 0.0 and not np.any(rot):
            return None  # a massless link (a tool frame): fine unless a joint moves nothing else
        scale = float(np.abs(rot).max())
        if not np.allclose(rot, rot.T, rtol=0.0, atol=1e-9 * scale):
            return "a rotational inertia that is not symmetric"
        moments = np.linalg.eigvalsh(rot)  # ascending
        tol = _INERTIA_RTOL * float(np.abs(moments).sum()) + _INERTIA_ATOL
        if not np.isfinite(tol):
            return "a rotational inertia too large to compute with: expected finite ixx … izz"
        shown = _vec(moments)
        if moments[0] < -tol:
            return (
                f"principal moments of inertia {shown} kg·m²: expected them ≥ 0 (a positive "
                "semidefinite rotational inertia)"
            )
        if triangle and moments[0] + moments[1] < moments[2] - tol:
            return (
                f"principal moments of inertia {shown} kg·m², which break the triangle "
                "inequality: expected I1 + I2 ≥ I3 (robot.balance_inertia: true, or "
                "load_robot(balance_inertia=True), sets such moments to their mean, as MuJoCo's "
                "balanceinertia does)"
            )
    return None


def balance_inertias(model: pin.Model) -> dict[str, tuple[list[float], list[float]]]:
    """MuJoCo's ``balanceinertia``, in principal axes: each joint body whose principal moments
    break the triangle inequality ``I1 + I2 ≥ I3`` (past the tolerance of the check) gets all
    three set to their mean (an isotropic inertia); its mass and centre of mass stay. In place.

    Returns:
        ``{link: (moments before, moments after)}`` [kg·m²] of the bodies it changed.
    """
    names = _link_names(model)
    changed: dict[str, tuple[list[float], list[float]]] = {}
    for i in range(1, model.njoints):
        body = model.inertias[i]
        rot = np.asarray(body.inertia, dtype=float)
        if not np.all(np.isfinite(rot)):
            continue  # the check refuses it
        moments = np.linalg.eigvalsh((rot + rot.T) / 2)
        tol = _INERTIA_RTOL * float(np.abs(moments).sum()) + _INERTIA_ATOL
        if moments[0] >= -tol and moments[0] + moments[1] < moments[2] - tol:
            mean = float(moments.mean())
            model.inertias[i] = pin.Inertia(body.mass, body.lever, mean * np.eye(3))
            changed[names[i]] = ([float(x) for x in moments], [mean] * 3)
    return changed


def _vec(x: np.ndarray) -> str:
    return abridged("[" + ", ".join(f"{v:.4g}" for v in np.asarray(x, dtype=float).ravel()) + "]")


def _check_inertias(model: pin.Model, what: str, *, links: bool) -> None:
    """Refuse impossible inertial parameters, naming the link.

    Every joint's body (its child link and the links Pinocchio merged into it), which is what the
    dynamics use, is checked in full. With ``links``, so is every link fixed to a moving one, on
    its own (a freshly parsed URDF keeps those in its fixed-joint frames; after locking, those
    frames hold merged bodies instead), except for the triangle inequality: some shipped URDFs
    break it on a fixed link whose merged body is consistent.
    """
    names = _link_names(model)
    if links:
        for fid, f in enumerate(model.frames):
            if f.type != pin.FrameType.FIXED_JOINT or f.parentJoint == 0:
                continue
            problem = _inertia_problem(f.inertia, triangle=False)
            if problem is not None:
                child = next(
                    (
                        g.name
                        for g in model.frames
                        if g.type == pin.FrameType.BODY and g.parentFrame == fid
                    ),
                    f.name,
                )
                raise RobotError(
                    f"link {quoted(child)} of {what} (fixed to joint "
                    f"{quoted(model.names[f.parentJoint])}) has {problem}"
                )
    for i in range(1, model.njoints):
        problem = _inertia_problem(model.inertias[i])
        if problem is not None:
            raise RobotError(
                f"link {quoted(names[i])} of {what} (moved by joint {quoted(model.names[i])}) "
                f"has {problem}"
            )


def _massless(model: pin.Model, joint: int) -> bool:
    """Whether the joint's whole subtree has zero mass and zero rotational inertia."""
    return all(
        model.inertias[j].mass == 0.0 and not np.any(model.inertias[j].inertia)
        for j in model.subtrees[joint]
    )


def check_mass_matrix(model: pin.Model, q: np.ndarray, what: str) -> None:
    """Refuse a model whose joint-space inertia matrix ``M(q)`` is not finite and positive definite.

    The controller inverts ``M0(q)`` and the simulator ``M(q)``: both must be invertible.

    Args:
        model: a Pinocchio model (:attr:`Robot.model` or :attr:`Robot.nominal`).
        q: the configuration, shape ``(nq,)``.
        what: how the message names the model (``"the nominal model"``).

    Raises:
        RobotError: ``q`` is not ``nq`` finite numbers, ``M(q)`` is empty or has a non-finite
            entry, or its smallest eigenvalue is not above ``1e-12 · max(max |M_ij|, 1)``; the
            message then names the joints that move no inertia about their axis (a joint whose
            whole subtree is massless, as a moving tool link with zero mass and inertia), if any.
    """
    with np.errstate(all="ignore"):
        try:
            q = np.asarray(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise RobotError(f"{what}: q is {quoted(q)}: expected {model.nq} numbers") from exc
        if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
            raise RobotError(
                f"{what}: q has shape {q.shape}: expected {model.nq} finite numbers"
                if q.shape != (model.nq,)
                else f"{what}: q = {_vec(q)}: expected finite numbers"
            )
        M = np.array(pin.crba(model, model.createData(), q), dtype=float)
        M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
        if not np.all(np.isfinite(M)):
            raise RobotError(
                f"the mass matrix M(q) of {what} at q = {_vec(q)} is not finite: expected link "
                "masses, centres of mass and inertias of a size that can be computed with"
            )
        if not M.size:
            raise RobotError(f"{what} has no movable joints: M(q) is empty")
        smallest = float(np.linalg.eigvalsh(M)[0])
        tol = _MASS_MATRIX_RTOL * max(float(np.abs(M).max()), 1.0)
    if smallest > tol:
        return
    names = _link_names(model)
    idle = [
        i
        for i in range(1, model.njoints)
        if model.joints[i].nv == 1 and M[model.joints[i].idx_v, model.joints[i].idx_v] <= tol
    ]
    if idle:
        joints = abridged(", ".join(quoted(model.names[i]) for i in idle), 160)
        many = len(idle) > 1
        subject = f"joints {joints} move" if many else f"joint {joints} moves"
        carried = f"link {quoted(names[idle[0]])} and the links it carries"
        if all(_massless(model, i) for i in idle):
            culprit = f"{subject} no mass ({carried} have zero mass and inertia)"
        else:
            axis = "their axes" if many else "its axis"
            culprit = f"{subject} no inertia about {axis} ({carried})"
    else:
        culprit = "its joints' motions are not independent"
    raise RobotError(
        f"the mass matrix M(q) of {what} at q = {_vec(q)} is singular (smallest eigenvalue "
        f"{smallest:.3g}): {culprit}; give every moving link a mass and a rotational inertia, "
        "or lock the joint"
    )


def moving_links(model: pin.Model) -> dict[str, int]:
    """The child link of each joint, by name, with the joint's index (whose body it is)."""
    joint_frames = {i for i, f in enumerate(model.frames) if f.type == pin.FrameType.JOINT}
    return {
        f.name: int(f.parentJoint)
        for f in model.frames
        if f.type == pin.FrameType.BODY and f.parentFrame in joint_frames
    }


def _factor(value: object, what: str, link: str | None) -> float:
    try:
        factor = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        factor = float("nan")
    if not np.isfinite(factor):
        where = f" for link {quoted(link)}" if link is not None else ""
        raise PerturbationError(what, f"{what}{where} is {quoted(value)}: expected a finite number")
    return factor


def _factors(
    scale: float | Mapping[str, float], links: dict[str, int], n: int, what: str
) -> np.ndarray:
    if not isinstance(scale, Mapping):
        return np.full(n + 1, _factor(scale, what, None))
    out = np.ones(n + 1)
    for name, value in scale.items():
        if name not in links:
            raise PerturbationError(
                what, f"unknown link {quoted(name)}; moving links are: {', '.join(links)}"
            )
        out[links[name]] = _factor(value, what, name)
    return out


def perturbed(model: pin.Model, p: Perturbation) -> pin.Model:
    """A copy of ``model`` with every link's inertial parameters scaled as ``p`` says.

    Raises:
        PerturbationError: an unknown link, a non-finite factor, ``random`` outside [0, 1), a
            seed ``numpy`` refuses, or a factor so large that a parameter overflows. Other
            impossible results (a negative factor on a mass) are left to :func:`load_robot`.
    """
    nominal = pin.Model(model)
    if not 0.0 <= p.random < 1.0:
        raise PerturbationError("random", f"random is {quoted(p.random)}: expected 0 ≤ random < 1")
    try:
        rng = np.random.default_rng(p.seed)
    except (TypeError, ValueError) as exc:
        raise PerturbationError(
            "seed", f"seed is {quoted(p.seed)}: expected an integer ≥ 0"
        ) from exc
    links = moving_links(model)
    n = model.njoints - 1
    scales = [
        _factors(s, links, n, what)
        for s, what in (
            (p.mass_scale, "mass_scale"),
            (p.com_scale, "com_scale"),
            (p.inertia_scale, "inertia_scale"),
        )
    ]
    names = _link_names(model)
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        f_m, f_c, f_i = (s[i] * (1.0 + p.random * rng.uniform(-1.0, 1.0)) for s in scales)
        with np.errstate(all="ignore"):  # an overflow gives inf: refused just below
            values = (
                ("mass_scale", "mass", np.float64(inertia.mass) * f_m),
                ("com_scale", "centre of mass", inertia.lever * f_c),
                ("inertia_scale", "rotational inertia", inertia.inertia * f_i),
            )
        for what, quantity, value in values:
            if not np.all(np.isfinite(value)):
                raise PerturbationError(
                    what,
                    f"{what} makes the {quantity} of link {quoted(names[i])} overflow: expected a "
                    "smaller factor",
                )
        nominal.inertias[i] = pin.Inertia(*(float(v) if v.ndim == 0 else v for _, _, v in values))
    return nominal
