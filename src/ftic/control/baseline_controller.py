"""The baselines' torque composition: same modes, same references, another law.

:class:`BaselineController` is a :class:`~ftic.control.multimodal.MultiModalController` whose
mode laws only supply the reference: at each tick the active law runs as usual (it advances the
admittance state in AIM, evaluates ``q̄_r`` in PIM and writes ``e``, ``r`` for the log), then a
baseline law of :mod:`ftic.control.baselines` replaces its acceleration. It has no ϕ.

**The adaptive law's regressor.** Pinocchio's joint torque regressor gives
``Y(q, v, a)·θ = rnea(q, v, a) = M(q) a + C(q, v) v + G(q)`` for the inertial parameters ``θ``
(10 per body), exactly. Slotine–Li needs ``M(q) q̈_a + C(q, q̇) q̇_a + G(q)`` with two different
velocities, and a ``C`` for which ``Ṁ − 2C`` is skew (its stability proof uses it). The
Christoffel ``C`` has ``C(q, x) y = b(x, y)``, a *symmetric* bilinear form with
``b(v, v) = C(q, v) v``, so by polarisation::

    C(q, q̇) q̇_a = ¼[b(q̇ + q̇_a, q̇ + q̇_a) − b(q̇ − q̇_a, q̇ − q̇_a)]
    Y_SL = Y(q, 0, q̈_a) + ¼[Y(q, q̇ + q̇_a, 0) − Y(q, q̇ − q̇_a, 0)]

(``G`` cancels in the difference), three regressor calls a tick, exact to rounding (tested
against ``crba(q) q̈_a + computeCoriolisMatrix(q, q̇) q̇_a + G`` in
``tests/control/test_baselines.py``).
The cheaper ``Y(q, q̇, q̈_a)`` gives ``C(q, q̇) q̇`` in place of ``C(q, q̇) q̇_a``: wrong by
``C(q, q̇)(q̇ − q̇_a) = −C(q, q̇) s``, which breaks the skew-symmetry argument.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ftic.control.baselines import (
    KD,
    KP,
    KS,
    LAMBDA,
    WIDTH,
    computed_torque,
    pd_gravity,
    sliding_mode,
    slotine_li,
    slotine_li_reference,
)
from ftic.control.continuity import Continuity
from ftic.control.modes import E, ModeLaw, _Tracking
from ftic.control.multimodal import MultiModalController
from ftic.control.supervisor import SupervisorBase
from ftic.robot.angles import AngleMap

#: The baselines this class runs (``controller.type``).
LAWS = ("adaptive", "ctc", "pd_gravity", "smc")


def inertial_parameters(model: pin.Model) -> np.ndarray:
    """The model's dynamic parameters ``θ`` (10 per body, Pinocchio's order), the columns of
    :func:`pinocchio.computeJointTorqueRegressor`."""
    return np.concatenate(
        [model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)]
    )


class BaselineController(MultiModalController):
    """A baseline law in the paper's mode machinery (module docstring).

    Args:
        law: one of :data:`LAWS`.
        nominal, laws, supervisor, dt, angles, effort_limit, friction, admittance_components,
        implicit_friction: as for :class:`~ftic.control.multimodal.MultiModalController` (the
            laws give the references; the adaptive law, which commands no acceleration, gets
            the explicit ``D_c q̇`` only).
        kp, kd, ks, width: the baseline's gains (:mod:`ftic.control.baselines`), scalars or
            ``(n,)``; ``lam`` its sliding-surface gain Λ per law (``None``: each tracking law's
            own ``k``, the paper's surface ``r = ė + k e``).
        gamma: adaptation gain Γ (``adaptive``), one scalar for every parameter.
        sigma: σ-modification [1/s] (``adaptive``): ``dθ̂/dt = Γ(Yᵀs − σ(θ̂ − θ̂(0)))``, which
            keeps θ̂ from drifting without persistent excitation (0: the plain law).
        learn_friction: the adaptive regressor also holds each joint's viscous friction
            (``F q̇_a``, estimated from 0).
        continuity, force_ramp, stop_settle: ϕ of (17) at the switches, the force ramp and the
            stop's ϕ transition, as for the paper's law (``None``: no ϕ, every switch a jump).

    Attributes:
        theta: the adaptive law's current parameter estimate θ̂ (``adaptive``; else empty).
        theta0: its start, the nominal model's parameters.
    """

    def __init__(
        self,
        law: str,
        nominal: pin.Model,
        laws: Sequence[ModeLaw],
        supervisor: SupervisorBase,
        dt: float,
        *,
        kp: ArrayLike = 100.0,
        kd: ArrayLike = 20.0,
        ks: ArrayLike = 30.0,
        width: ArrayLike = 0.2,
        lam: ArrayLike | None = None,
        gamma: float = 1.0,
        sigma: float = 0.0,
        learn_friction: bool = False,
        continuity: Continuity | None = None,
        force_ramp: float = 0.0,
        stop_settle: float | None = None,
        angles: AngleMap | None = None,
        effort_limit: ArrayLike | None = None,
        friction: ArrayLike | None = None,
        admittance_components: Sequence[int] | None = None,
        implicit_friction: bool | ArrayLike = False,
    ) -> None:
        if law not in LAWS:
            raise ValueError(f"unknown baseline {law!r}; expected one of {', '.join(LAWS)}")
        n = nominal.nv
        super().__init__(
            nominal,
            laws,
            Continuity(1.0, 1.0, n, enabled=False) if continuity is None else continuity,
            supervisor,
            dt,
            handover=(),  # a baseline has no super-twisting integral to hand over
            force_ramp=force_ramp,
            stop_settle=stop_settle,
            angles=angles,
            effort_limit=effort_limit,
            anti_windup=False,
            friction=friction,
            admittance_components=admittance_components,
            implicit_friction=implicit_friction,
        )
        self.kind = law
        self._kernel = {"ctc": computed_torque, "pd_gravity": pd_gravity, "smc": sliding_mode}.get(
            law
        )
        self._tables = []
        for mode_law in self.laws:
            g = np.zeros((5, n))
            g[KP], g[KD], g[KS], g[WIDTH] = (np.broadcast_to(x, (n,)) for x in (kp, kd, ks, width))
            if lam is not None:
                g[LAMBDA] = np.broadcast_to(np.asarray(lam, dtype=float), (n,))
            elif isinstance(mode_law, _Tracking):
                g[LAMBDA] = mode_law.k
            self._tables.append(g)
        self._stop_ref = np.zeros(3 * n)  # SSM: q̇_r = q̈_r = 0 and e = 0, so ė = −q̇
        self._stop_e = np.zeros(n)
        self._a = np.zeros(n)
        self._work = np.zeros(5 * n)
        self.theta0 = inertial_parameters(nominal) if law == "adaptive" else np.zeros(0)
        self.learn_friction = bool(learn_friction) and law == "adaptive"
        if self.learn_friction:  # one viscous friction coefficient per joint, from 0
            self.theta0 = np.concatenate([self.theta0, np.zeros(n)])
        self.theta = self.theta0.copy()
        self._gamma_h = np.full(self.theta.size, float(gamma) * self.dt)
        self._leak_h = np.full(self.theta.size, float(gamma) * float(sigma) * self.dt)
        self._zero_n = np.zeros(n)

    def reset(self) -> None:
        super().reset()
        self.theta = self.theta0.copy()

    @property
    def fusable(self) -> bool:
        return False  # its own command, not the paper's law + RNEA

    def command(
        self,
        k: int,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        tau_h: np.ndarray,
        force: np.ndarray | None = None,
    ) -> np.ndarray:
        """The torque of law ``k``, as :meth:`MultiModalController.command` but with the
        baseline law; ϕ of (17) and the force ramp at a switch as for the paper's law when
        the controller has them (:meth:`~MultiModalController.step` calls it)."""
        current, theta, switched = self._enter(k, t, q, v)
        drive = tau_h if self.admittance_components is None else self._drive(force)
        current.acceleration(t, theta, v, drive)  # the reference, e and r of the mode
        if isinstance(current, _Tracking):
            ref, e = current._ref, current.table[E]
        else:
            ref, e = self._stop_ref, self._stop_e
        g = self._tables[k]
        model, data = self.model, self.data
        if self.kind == "adaptive":
            w = self._work
            n = model.nv
            slotine_li_reference(ref, e, v, g, w)
            s = w[2 * n : 3 * n]
            Y = pin.computeJointTorqueRegressor(model, data, q, self._zero_n, w[n : 2 * n]).copy()
            Y += 0.25 * pin.computeJointTorqueRegressor(
                model, data, q, w[3 * n : 4 * n], self._zero_n
            )
            Y -= 0.25 * pin.computeJointTorqueRegressor(model, data, q, w[4 * n :], self._zero_n)
            if self.learn_friction:  # F q̇_a: a column per joint
                Y = np.hstack([Y, np.diag(w[:n])])
            kds = pin.crba(model, data, q) @ (g[KD] * s)
            tau = np.empty(n)
            slotine_li(Y, self.theta, self._gamma_h, kds, s, tau, self.theta0, self._leak_h)
        else:
            assert self._kernel is not None
            self._kernel(ref, e, v, g, self._a)
            if self.kind == "pd_gravity":
                tau = pin.crba(model, data, q) @ self._a
                tau += pin.computeGeneralizedGravity(model, data, q)
            else:
                tau = pin.rnea(model, data, q, v, self._a)
        # anti-windup is off; ϕ (if the controller has it) as for the paper's law
        return self._finish(k, t, q, v, self._a, tau, tau_h, switched, current)
