"""The paper's controller straight from a Pinocchio model, without a scenario file.

:func:`controller_for` builds a :class:`~ftic.control.multimodal.MultiModalController` with the
three laws of the paper (AIM, PIM, SSM: law indices 0, 1, 2) and, by default, the gains of its
Section 4, for a loop of your own: the supervisor keeps AIM from ``t = 0`` on and forces and
latches the stop when ``‖f_h‖ ≥ R``; you switch with ``controller.request(Mode.PIM)`` (or
``Mode.AIM``, ``Mode.SSM``, ``None``) as your task asks. A scenario (``ftic.build``) gives more:
the robot-relative tuning, position limits bent into AIM's reference, effort limits, a timeline
or the human's intention as supervisor.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ftic.control.admittance import AdmittanceModel
from ftic.control.continuity import Continuity
from ftic.control.modes import ActiveInteraction, PassiveTracking, SafetyStop
from ftic.control.multimodal import SAFE_FORCE_RAMP, SAFE_HANDOVER, MultiModalController
from ftic.control.super_twisting import SuperTwisting
from ftic.control.supervisor import Supervisor
from ftic.scenario.signals import Constant, Signal

#: Section 4's super-twisting gains ``(l1, l2, l3, l4)``, the same in every mode.
PAPER_STA = (3.0, 5.0, 8.0, 4.0)
#: Section 4's desired impedance ``(M_d, B_d, K_d)`` of eq. (6).
PAPER_IMPEDANCE = (1.0, 8.0, 16.0)


def controller_for(
    model: Any,
    dt: float = 1e-3,
    *,
    q_d: Signal | ArrayLike | None = None,
    q_ref: Signal | ArrayLike | None = None,
    R: float = 15.0,
    k: ArrayLike = 2.0,
    sta: tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike] = PAPER_STA,
    impedance: tuple[ArrayLike, ArrayLike, ArrayLike] = PAPER_IMPEDANCE,
    convention: Literal["paper", "compliant"] = "paper",
    phi: tuple[float, float] = (5.0, 5.0),
    force_ramp: float = SAFE_FORCE_RAMP,
    effort_limit: ArrayLike | None = None,
) -> MultiModalController:
    """The paper's controller on ``model``: laws 0 AIM, 1 PIM, 2 SSM (module docstring).

    Args:
        model: the controller's (nominal) ``pin.Model``, or anything with one as ``.model``
            (a ``pinocchio.RobotWrapper``); joints in a vector space (``nq = nv``).
        dt: the control period [s].
        q_d: AIM's desired trajectory of eq. (6), a :class:`~ftic.scenario.signals.Signal`
            (``Sine``, ``Constant``…) or a fixed configuration; default zero (the neutral one).
        q_ref: PIM's reference trajectory, likewise; default ``q_d``.
        R: the force threshold [N] of the safety stop (``inf``: no forced stop).
        k: the sliding-surface gain of AIM and PIM (``r = ė + k e``), scalar or per joint.
        sta: ``(l1, l2, l3, l4)`` of every mode's super-twisting term, scalars or per joint.
        impedance: ``(M_d, B_d, K_d)`` of eq. (6), scalars or per joint (diagonal).
        convention: the admittance's sign: ``"paper"`` (eq. (6) as printed) or ``"compliant"``
            (the arm yields with the push).
        phi: ``(k1, k2)`` of the continuity term (17).
        force_ramp: the force's jump at a switch carried on a ramp this long [s] (0: in ϕ).
        effort_limit: ``τ_max`` per joint, as for :class:`MultiModalController`.

    Raises:
        ValueError: a model with continuous joints (``nq ≠ nv``; build it from a scenario), or
            a trajectory of the wrong size.

    Example:
        >>> controller = ftic.controller_for(pinocchio.buildModelFromUrdf("arm.urdf"), q_d=q0)
        >>> controller.warm_up(q0, np.zeros(controller.model.nv))
        >>> tau = controller.step(t, q, v, tau_h, force_norm=np.linalg.norm(f_h))
    """
    model = getattr(model, "model", model)
    if not all(hasattr(model, a) for a in ("nq", "nv", "createData")):  # Pinocchio's own calls
        raise ValueError(f"expected a pin.Model or a RobotWrapper, got {type(model).__name__}")
    n = model.nv
    if model.nq != n:
        raise ValueError(
            f"the model has nq = {model.nq} ≠ nv = {n} (continuous joints): build the controller "
            "from a scenario (ftic.build), which maps them to angles"
        )
    desired = _signal(np.zeros(n) if q_d is None else q_d, n, "q_d")  # nq = nv: neutral is 0
    reference = desired if q_ref is None else _signal(q_ref, n, "q_ref")
    gain = np.array(np.broadcast_to(np.asarray(k, dtype=float), (n,)))
    M_d, B_d, K_d = (np.diag(np.broadcast_to(np.asarray(x, dtype=float), (n,))) for x in impedance)
    laws = [
        ActiveInteraction(
            desired, AdmittanceModel(M_d, B_d, K_d, dt, convention), gain, _sta(sta, n), dt
        ),
        PassiveTracking(reference, gain, _sta(sta, n), dt),
        SafetyStop(_sta(sta, n), dt),
    ]
    return MultiModalController(
        model,
        laws,
        Continuity(phi[0], phi[1], n),
        Supervisor([0.0], R, stop=2),
        dt,
        effort_limit=effort_limit,
        handover=SAFE_HANDOVER,
        force_ramp=force_ramp,
    )


def _sta(gains: tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike], n: int) -> SuperTwisting:
    """A super-twisting term of its own (each law integrates its own ``z``)."""
    return SuperTwisting(*gains, n=n)


def _signal(value: Signal | ArrayLike, n: int, name: str) -> Signal:
    signal = value if isinstance(value, Signal) else Constant(value)
    if signal.dim != n:
        raise ValueError(f"{name} has {signal.dim} components; the model has nv = {n}")
    return signal
