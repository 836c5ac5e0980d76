"""The simulated plant (true model, eq. (1)) and the human interaction torque ``τ_h = Jᵀ f_h``.

The plant integrates ``M q̈ + C q̇ + G + F q̇ = τ + τ_h`` (eq. (1)) on the true model, with the
viscous friction ``F q̇`` (the URDF's joint damping, ``D = diag(F)``) that ABA does not model. It
owns its own ``pin.Data``; the controller never touches it.

**Stiff damping.** On light links ``D`` makes the ODE stiff: the damping alone gives the modes
``v̇ = −λ v`` with ``λ`` the generalised eigenvalues of ``(D, M(q))``. An explicit integrator with
step ``h`` is stable on them only while ``h·λmax ≤`` its bound on the negative real axis
(:data:`RK4_BOUND`, :data:`EULER_BOUND`). The ``"implicit"`` integrator treats ``D`` implicitly, as
MuJoCo's implicit damping does, and is stable for any ``h·λ``. :func:`damping_stiffness` measures
``h·λmax`` and :func:`choose_integrator` resolves ``"auto"`` or refuses an explicit integrator
past its bound.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Literal

import numpy as np
import pinocchio as pin

from ftic.control.inputs import checked_vector
from ftic.errors import ConfigError
from ftic.jit import bound, kernel
from ftic.robot.model import Robot

Integrator = Literal["rk4", "euler", "implicit"]
#: The integrators :class:`Plant` runs.
INTEGRATORS: tuple[str, ...] = ("rk4", "euler", "implicit")
#: What a scenario may ask for: an integrator, or ``"auto"`` (see :func:`choose_integrator`).
INTEGRATOR_CHOICES: tuple[str, ...] = (*INTEGRATORS, "auto")

#: Classic RK4 is stable on ``v̇ = −λ v`` for ``0 ≤ h·λ ≤`` this: the real root of
#: ``1 + z + z²/2 + z³/6 + z⁴/24 = 1`` other than 0, i.e. of ``z³ + 4z² + 12z + 24 = 0``.
RK4_BOUND = 2.785293563405289
#: Semi-implicit Euler, ``v ← v + h q̈``: ``|1 − h·λ| ≤ 1`` on the damping modes.
EULER_BOUND = 2.0
#: ``h·λmax`` bound of each integrator (``inf``: unconditionally stable on the damping).
STABILITY_BOUNDS: dict[str, float] = {"rk4": RK4_BOUND, "euler": EULER_BOUND, "implicit": math.inf}
#: ``"auto"`` takes RK4 while ``h·λmax ≤ AUTO_MARGIN·RK4_BOUND``: ``M(q)`` and so ``λmax`` change
#: along the motion, and only the initial configuration is checked.
AUTO_MARGIN = 0.5


#: Rows of the plant's configuration table ``(3, nq)``: the state, the state at the start of
#: the last control tick, and an RK4 stage's configuration.
Q, Q0, QS = range(3)
#: Rows of the plant's velocity table ``(14, nv)``: the state, the state at the start of the
#: last control tick, the joint friction ``F``, the total torque ``τ + τ_h`` held over the tick,
#: an RK4 stage's velocity and the torque handed to ABA, the RK4 stages' accelerations and
#: velocities kept for the final combination, the two torques held, ``τ`` (the actuators')
#: and ``τ_h`` (the human's), and, off a vector space, the tangent step an RK4 stage takes
#: from ``q`` (``q ⊕ DQ``, which Pinocchio integrates).
V, V0, FRICTION, TOTAL, VS, US, A1, A2, A3, V2, V3, TAU, TAU_H, DQ = range(14)
#: In a vector space (``nq = nv``) both tables are one ``(17, nv)`` array, :attr:`Plant.table`:
#: the velocity table is its rows ``[:QT]``, the configuration table its rows ``[QT:]``.
QT = 14


@kernel
def hold(Qt: np.ndarray, X: np.ndarray, tau: np.ndarray, tau_h: np.ndarray) -> None:
    """Start a control tick: keep the state as ``(Q0, V0)``, hold ``τ``, ``τ_h`` and
    ``τ + τ_h`` in :data:`TAU`, :data:`TAU_H`, :data:`TOTAL`, and write the first ABA call's
    torque ``τ + τ_h − F q̇`` into :data:`US`. ``tau_h`` may be row :data:`TAU_H` itself."""
    for i in range(Qt.shape[1]):
        Qt[Q0, i] = Qt[Q, i]
    for i in range(X.shape[1]):
        X[V0, i] = X[V, i]
        X[TOTAL, i] = tau[i] + tau_h[i]
        X[TAU, i] = tau[i]
        X[TAU_H, i] = tau_h[i]
        X[US, i] = X[TOTAL, i] - X[FRICTION, i] * X[V, i]


@kernel
def rk4_stage(stage: int, h: float, Qt: np.ndarray, X: np.ndarray, a: np.ndarray) -> None:
    """One stage of classic RK4 on eq. (1), ``q̈ = aba(q, q̇, τ − F q̇)``, on the plant's tables
    (:data:`Q` …, :data:`V` …) with ``τ`` = row :data:`TOTAL`.

    Stage 0 writes the torque of the first ABA call (at the state ``Q, V``; :func:`hold` does
    it at a tick's start); stage ``s`` = 1, 2, 3 takes that call's acceleration ``a`` and
    writes the state ``(QS, VS)`` and torque ``US`` of the next one; stage 4 takes the last and
    writes the new state into ``Q, V``::

        k_v = a(q ⊕ c·h·k_q, v + c·h·k_v),  c = ½, ½, 1
        q⁺ = q ⊕ h/6·(v + v₄ + 2(v₂ + v₃)),  v⁺ = v + h/6·(a₁ + a₄ + 2(a₂ + a₃))

    In a vector space (``Qt`` as wide as ``X``) ``q ⊕ δ = q + δ``, written here into ``QS`` or
    ``Q``. Otherwise (continuous joints, ``nq > nv``) the stage writes the step ``δ`` into row
    :data:`DQ` and leaves ``Qt`` alone: the caller integrates ``q ⊕ δ`` (``pin.integrate``).
    """
    hh = 0.5 * h
    h6 = h / 6.0
    flat = Qt.shape[1] == X.shape[1]
    for i in range(X.shape[1]):
        v = X[V, i]
        vs = v
        dq = 0.0
        if stage == 1:
            X[A1, i] = a[i]
            X[V2, i] = vs = v + hh * a[i]
            dq = hh * v
        elif stage == 2:
            X[A2, i] = a[i]
            X[V3, i] = vs = v + hh * a[i]
            dq = hh * X[V2, i]
        elif stage == 3:
            X[A3, i] = a[i]
            vs = v + h * a[i]  # v₄
            dq = h * X[V3, i]
        elif stage == 4:
            dq = h6 * (v + X[VS, i] + 2.0 * (X[V2, i] + X[V3, i]))
            X[V, i] = v + h6 * (X[A1, i] + a[i] + 2.0 * (X[A2, i] + X[A3, i]))
        if stage > 0:
            if not flat:
                X[DQ, i] = dq
            elif stage < 4:
                Qt[QS, i] = Qt[Q, i] + dq
            else:
                Qt[Q, i] = Qt[Q, i] + dq
        if stage < 4:
            X[VS, i] = vs
            X[US, i] = X[TOTAL, i] - X[FRICTION, i] * vs


@kernel
def implicit_system(h: float, M: np.ndarray, nle: np.ndarray, X: np.ndarray) -> None:
    """The linear system of an implicit-damping step (:class:`Plant`), ``(M + hD) Δv = f``:
    ``M`` becomes ``M + hD`` in place (``D = diag(F)``, row :data:`FRICTION`), and
    ``f = τ − (C q̇ + G) − D q̇`` (``τ`` = row :data:`TOTAL`, ``nle`` = ``C q̇ + G``) goes into
    row :data:`US`, which the explicit schemes hand to ABA."""
    for i in range(X.shape[1]):
        M[i, i] = M[i, i] + h * X[FRICTION, i]
        X[US, i] = (X[TOTAL, i] - nle[i]) - X[FRICTION, i] * X[V, i]


@kernel
def implicit_update(h: float, Qt: np.ndarray, X: np.ndarray, dv: np.ndarray) -> None:
    """The end of an implicit-damping step: ``v⁺ = v + h Δv``, then ``q⁺ = q ⊕ h v⁺``, written
    into ``Q`` in a vector space; otherwise ``h v⁺`` goes into row :data:`DQ` for the caller's
    ``pin.integrate`` (as :func:`rk4_stage`)."""
    flat = Qt.shape[1] == X.shape[1]
    for i in range(X.shape[1]):
        X[V, i] = X[V, i] + h * dv[i]
        if flat:
            Qt[Q, i] = Qt[Q, i] + h * X[V, i]
        else:
            X[DQ, i] = h * X[V, i]


class Plant:
    """The true arm: state ``(q, v)`` advanced under a torque held over each step.

    Args:
        robot: the arm; only its true model and friction are used.
        integrator: ``"rk4"`` (classic 4th-order Runge–Kutta), ``"euler"`` (semi-implicit
            Euler: ``v ← v + h q̈``, then ``q ← q ⊕ h v``) or ``"implicit"`` (Euler with the joint
            damping ``D = diag(F)`` implicit, as MuJoCo's implicit damping)::

                v⁺ = v + h (M + hD)⁻¹ (τ − C q̇ − G − D v),    q⁺ = q ⊕ h v⁺

            first order, stable for any ``h·λ(M⁻¹D)``; ``M``, ``C q̇ + G`` at the step's start.
            See :func:`choose_integrator` to pick one for a robot.
        substeps: integration steps per call of :meth:`step`.
        q0, v0: initial state (default: zero).

    Attributes:
        q, v: the state, ``(nq,)`` and ``(nv,)``: rows of the plant's tables, updated in place
            by :meth:`step` (copy them to keep them); assigning copies into them.
        q_start, v_start: the state at the start of the last :meth:`step`.
        a: the acceleration over the last step (:meth:`step`).

    Raises:
        ValueError: an integrator that is not one of :data:`INTEGRATORS`.
    """

    def __init__(
        self,
        robot: Robot,
        integrator: Integrator = "rk4",
        substeps: int = 1,
        q0: np.ndarray | None = None,
        v0: np.ndarray | None = None,
    ) -> None:
        self.model = robot.model
        self.data = self.model.createData()
        #: ``(q, v, τ) ↦ aba(q, v, τ)`` on the plant's model and data (one Pinocchio call)
        self.aba = functools.partial(pin.aba, self.model, self.data)
        #: ``(q, δ) ↦ q ⊕ δ`` on the plant's model (one Pinocchio call)
        self.integrate = functools.partial(pin.integrate, self.model)
        self.substeps = int(substeps)
        self.integrator = integrator
        vector_space = self.model.nq == self.model.nv
        #: both tables as one array (rows :data:`V` … then, from :data:`QT`, :data:`Q` …) in a
        #: vector space, where a compiled loop takes them as one argument; else ``None``
        self.table: np.ndarray | None = None
        if vector_space:
            self.table = np.zeros((QT + 3, robot.nv))
            self._X, self._Q = self.table[:QT], self.table[QT:]
        else:
            self._Q = np.zeros((3, self.model.nq))
            self._X = np.zeros((QT, robot.nv))
        self.friction = self._X[FRICTION]
        self.friction[:] = np.asarray(robot.friction, dtype=float)
        self.q_start, self.v_start = self._Q[Q0], self._X[V0]
        #: the human torque ``τ_h`` held over the last step (row :data:`TAU_H`): a loop may
        #: write the next one here, and hand it to :meth:`step` (:mod:`ftic.sim.loop`)
        self.tau_h = self._X[TAU_H]
        self.q = robot.neutral() if q0 is None else q0
        self.v = np.zeros(robot.nv) if v0 is None else v0
        self.a = np.zeros(robot.nv)
        self._zero = np.zeros(robot.nv)
        # RK4's stages are compiled (rk4_stage), in a vector space or not
        rk4 = self._rk4_compiled if vector_space else self._rk4_manifold
        advance: dict[str, Callable[[float], np.ndarray]] = {
            "rk4": rk4,
            "euler": self._euler,
            "implicit": self._implicit,
        }
        if integrator not in advance:
            hint = " (resolve it with choose_integrator)" if integrator == "auto" else ""
            raise ValueError(
                f"unknown integrator {integrator!r}{hint}; expected one of {', '.join(INTEGRATORS)}"
            )
        self._advance = advance[integrator]
        # the substeps after the first: RK4 starts each from its state (stage 0)
        self._rest = self._rk4_substep if integrator == "rk4" else self._advance
        self._integrate: Callable[[np.ndarray, np.ndarray], np.ndarray] = (
            np.add if vector_space else self.integrate
        )
        # its own tables and ABA's results: always of these types
        self.stage = bound(rk4_stage, 0, 0.0, self._Q, self._X, self._zero)
        if integrator == "implicit":
            M = np.zeros((robot.nv, robot.nv))  # crba's: a C-ordered float matrix
            self._system = bound(implicit_system, 0.0, M, self._zero, self._X)
            self._update = bound(implicit_update, 0.0, self._Q, self._X, self._zero)
        #: one compiled RK4 step per control tick: a loop may run :meth:`step`'s calls itself,
        #: on :attr:`tables` with :attr:`stage`, :attr:`aba` (and, off a vector space,
        #: :attr:`integrate`) (:mod:`ftic.sim.loop`)
        self.fusable = integrator == "rk4" and self.substeps == 1
        #: the configuration and velocity tables (rows :data:`Q` …, :data:`V` …)
        self.tables = (self._Q, self._X)

    @property
    def q(self) -> np.ndarray:
        return self._Q[Q]

    @q.setter
    def q(self, value: np.ndarray) -> None:
        self._Q[Q] = value

    @property
    def v(self) -> np.ndarray:
        return self._X[V]

    @v.setter
    def v(self, value: np.ndarray) -> None:
        self._X[V] = value

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """``q̈ = M⁻¹(τ − C q̇ − G − F q̇)``, eq. (1), with ``τ`` the total applied torque."""
        return pin.aba(self.model, self.data, q, v, tau - self.friction * v)

    def step(self, tau: np.ndarray, dt: float, tau_h: np.ndarray | None = None) -> None:
        """Advance the state by ``dt`` [s] with the total joint torque ``τ + τ_h`` held
        constant (``tau_h``: the human torque, zero if ``None``).

        Afterwards :attr:`a` holds the acceleration over the step: for the explicit integrators
        eq. (1) at the state before the step; for ``implicit`` the realised mean acceleration
        ``(v⁺ − v)/dt`` (with stiff damping the explicit acceleration at the start, ``−D v/M``
        for a light link, says nothing about the motion).

        Raises:
            ValueError: ``tau`` or ``tau_h`` is not a real array of shape ``(nv,)``, or ``dt``
                is not a finite number > 0 (checked here once; :meth:`advance` checks nothing).
        """
        nv = self.model.nv
        if not 0.0 < dt < math.inf:
            raise ValueError(f"dt must be a finite number of seconds > 0, got {dt!r}")
        tau = checked_vector("tau", tau, nv, finite=False)
        self.advance(
            tau,
            float(dt),
            None if tau_h is None else checked_vector("tau_h", tau_h, nv, finite=False),
        )

    def advance(self, tau: np.ndarray, dt: float, tau_h: np.ndarray | None = None) -> None:
        """:meth:`step` without its checks, for a loop whose buffers are the plant's types:
        ``tau``, ``tau_h`` C-contiguous float64 ``(nv,)``, ``dt > 0``."""
        hold(self._Q, self._X, tau, self._zero if tau_h is None else tau_h)
        h = dt / self.substeps
        self.a = self._advance(h)
        for _ in range(self.substeps - 1):
            self._rest(h)
        if self.integrator == "implicit":
            self.a = (self.v - self.v_start) / dt

    def _euler(self, h: float) -> np.ndarray:
        a = self.acceleration(self.q, self.v, self._X[TOTAL])
        self.v += h * a
        self.q = self._integrate(self.q, h * self.v)
        return a

    def _rk4_compiled(self, h: float) -> np.ndarray:
        """Classic RK4 in a vector space: four ABA calls, the arithmetic between them in
        :func:`rk4_stage`. The first ABA call's torque is the tick's (:func:`hold`)."""
        aba, stage, (Qt, X) = self.aba, self.stage, self.tables
        qs, vs, us = Qt[QS], X[VS], X[US]
        a1 = aba(Qt[Q], X[V], us)
        stage(1, h, Qt, X, a1)
        a = aba(qs, vs, us)
        stage(2, h, Qt, X, a)
        a = aba(qs, vs, us)
        stage(3, h, Qt, X, a)
        a = aba(qs, vs, us)
        stage(4, h, Qt, X, a)
        return a1

    def _rk4_manifold(self, h: float) -> np.ndarray:
        """:meth:`_rk4_compiled` on a configuration manifold (continuous joints, ``nq > nv``):
        :func:`rk4_stage` writes each step ``δ`` into row :data:`DQ`, and ``q ⊕ δ`` is
        Pinocchio's ``integrate``."""
        aba, stage, (Qt, X), integrate = self.aba, self.stage, self.tables, self.integrate
        q, vs, us, dq = Qt[Q], X[VS], X[US], X[DQ]
        a1 = aba(q, X[V], us)
        stage(1, h, Qt, X, a1)
        a = aba(integrate(q, dq), vs, us)
        stage(2, h, Qt, X, a)
        a = aba(integrate(q, dq), vs, us)
        stage(3, h, Qt, X, a)
        a = aba(integrate(q, dq), vs, us)
        stage(4, h, Qt, X, a)
        Qt[Q] = integrate(q, dq)
        return a1

    def _rk4_substep(self, h: float) -> np.ndarray:
        self.stage(0, h, self._Q, self._X, self._zero)
        return self._advance(h)

    def _implicit(self, h: float) -> np.ndarray:
        """One implicit-damping step (the class docstring's scheme): ``M(q)`` and ``C q̇ + G`` from
        Pinocchio, the system and the update in :func:`implicit_system` and
        :func:`implicit_update`, the solve by LAPACK. Returns ``f``; :meth:`step` reports the
        realised acceleration."""
        model, data, (Qt, X) = self.model, self.data, self.tables
        q, v = Qt[Q], X[V]
        M = pin.crba(model, data, q)  # a new array: the full symmetric matrix, in the binding
        self._system(h, M, pin.nonLinearEffects(model, data, q, v), X)  # C q̇ + G: RNEA at q̈ = 0
        self._update(h, Qt, X, np.linalg.solve(M, X[US]))
        if self.table is None:  # continuous joints: q ⊕ h v⁺ by Pinocchio
            Qt[Q] = self.integrate(q, X[DQ])
        return X[US]


def _dof_names(model: pin.Model) -> list[str]:
    """The joint name of each velocity coordinate."""
    names = [""] * model.nv
    for j in list(model.joints)[1:]:
        for k in range(j.idx_v, j.idx_v + j.nv):
            names[k] = model.names[j.id]
    return names


def _stiffest(robot: Robot, q: np.ndarray) -> tuple[float, int]:
    """``λmax`` of ``M(q)⁻¹ D`` [1/s] and the velocity coordinate that dominates its mode."""
    F = np.asarray(robot.friction, dtype=float)
    if not np.any(F > 0.0):
        return 0.0, 0
    M = pin.crba(robot.model, robot.model.createData(), np.asarray(q, dtype=float))
    # λ(M⁻¹D) = λ(D^½ M⁻¹ D^½), symmetric positive semidefinite for D = diag(F) ≥ 0
    s = np.sqrt(F)
    S = s[:, None] * np.linalg.inv(M) * s[None, :]
    lam, vec = np.linalg.eigh(0.5 * (S + S.T))
    # the mode in velocity coordinates: v = M⁻¹ D^½ w for the eigenvector w
    mode = np.linalg.solve(M, s * vec[:, -1])
    return max(float(lam[-1]), 0.0), int(np.argmax(np.abs(mode)))


def damping_stiffness(robot: Robot, q: np.ndarray, dt: float, substeps: int = 1) -> float:
    """``h·λmax(M(q)⁻¹ D)`` with ``h = dt/substeps`` and ``D = diag(robot.friction)``.

    ``λ`` are the generalised eigenvalues of ``D x = λ M(q) x``, the decay rates [1/s] of the
    damping modes ``v̇ = −λ v``. An explicit integrator is stable on them while the result stays
    below its bound in :data:`STABILITY_BOUNDS`.
    """
    return dt / int(substeps) * _stiffest(robot, q)[0]


def choose_integrator(
    robot: Robot, q0: np.ndarray, dt: float, substeps: int, requested: str
) -> Integrator:
    """The integrator to run ``robot`` with, checked against its joint damping at ``q0``.

    Args:
        robot: the arm (true model and friction).
        q0: initial configuration.
        dt: control period [s]; the plant's step is ``h = dt/substeps``.
        substeps: plant steps per control period.
        requested: one of :data:`INTEGRATOR_CHOICES`. ``"auto"`` gives ``"rk4"`` when
            ``h·λmax ≤ AUTO_MARGIN·RK4_BOUND`` and ``"implicit"`` otherwise.

    Raises:
        ConfigError: (path ``sim.integrator``) an explicit integrator past its stability bound
            on the damping, naming ``h·λmax``, the bound, the joint and the fix; or an unknown
            name.
    """
    if requested == "implicit":
        return "implicit"
    if requested not in INTEGRATOR_CHOICES:
        raise ConfigError(
            f"unknown integrator {requested!r}; expected one of {', '.join(INTEGRATOR_CHOICES)}",
            "sim.integrator",
        )
    lam, dof = _stiffest(robot, q0)
    h = dt / int(substeps)
    stiffness = h * lam
    if requested == "auto":
        return "rk4" if stiffness <= AUTO_MARGIN * RK4_BOUND else "implicit"
    bound = STABILITY_BOUNDS[requested]
    if not stiffness <= bound:
        needed = max(math.ceil(dt * lam / (AUTO_MARGIN * bound)), int(substeps) + 1)
        joint = _dof_names(robot.model)[dof]
        raise ConfigError(
            f"h·λmax(M⁻¹D) = {stiffness:.4g} at the initial configuration (h = dt/substeps = "
            f"{h:.4g} s; the URDF joint damping, mostly on joint {joint!r}) is past "
            f"{requested}'s stability bound {bound:.4g}: the simulation would blow up; use "
            f"sim.integrator: implicit (or auto), or sim.substeps: {needed} or more",
            "sim.integrator",
        )
    return "rk4" if requested == "rk4" else "euler"


_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@kernel
def transpose_times(J: np.ndarray, f: np.ndarray, out: np.ndarray) -> None:
    """``out = J[:k]ᵀ f`` for ``f`` of size ``k`` (the first ``k`` rows of a frame Jacobian)."""
    for i in range(out.size):
        s = 0.0
        for r in range(f.size):
            s += J[r, i] * f[r]
        out[i] = s


class InteractionJacobian:
    """``τ_h = J(q)ᵀ f_h`` for a force (3) or wrench (6) in the world frame at a robot frame.

    The Jacobian is the frame's, expressed in ``LOCAL_WORLD_ALIGNED`` axes: the force acts at the
    frame's origin and its components are world components. A wrench is ``[force, moment]``.

    Args:
        model: the model whose kinematics map the force (the true one in simulation).
        frame_id: index of the interaction frame.
        dim: 3 (force) or 6 (wrench).
    """

    def __init__(self, model: pin.Model, frame_id: int, dim: int = 3) -> None:
        self.model = model
        self.data = model.createData()
        self.frame_id = frame_id
        self.dim = dim
        data = self.data

        def frame_jacobian(q: np.ndarray) -> np.ndarray:
            return pin.computeFrameJacobian(model, data, q, frame_id, _WORLD_ALIGNED)

        if model.nv == 1:  # Pinocchio returns a (6,) array for one degree of freedom

            def frame_jacobian(q: np.ndarray) -> np.ndarray:
                J = pin.computeFrameJacobian(model, data, q, frame_id, _WORLD_ALIGNED)
                return np.reshape(J, (6, 1))

        #: ``q ↦`` the frame's whole ``(6, nv)`` Jacobian (one Pinocchio call)
        self.frame_jacobian = frame_jacobian

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The frame Jacobian rows that ``f_h`` acts through, shape ``(dim, nv)``."""
        return self.frame_jacobian(q)[: self.dim]

    def torque(self, q: np.ndarray, f_h: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``τ_h = Jᵀ f_h`` [N·m], shape ``(nv,)``, written into ``out`` if given (a float
        array of that shape), else into a new array.

        Raises:
            ValueError: ``f_h`` is not of shape ``(dim,)``.
        """
        f_h = np.asarray(f_h, dtype=float)
        if f_h.shape != (self.dim,):
            raise ValueError(f"f_h must have shape ({self.dim},), got {f_h.shape}")
        out = np.empty(self.model.nv) if out is None else out
        transpose_times(self.frame_jacobian(q), f_h, out)
        return out
