"""From a validated :class:`~ftic.scenario.Scenario` to the objects that run it.

:func:`build` loads the robot, checks every robot-dependent value (sizes per joint, joint names,
frames, signal dimensions) and assembles the controller, the plant and the human force. The
result, an :class:`Experiment`, runs with :meth:`Experiment.run`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from .catalogue import home_configuration
from .control import (
    ActiveInteraction,
    AdmittanceModel,
    AngleMap,
    Continuity,
    ModeLaw,
    MultiModalController,
    PassiveTracking,
    PostureStop,
    SafetyStop,
    SuperTwisting,
)
from .control.baseline_controller import LAWS as BASELINE_LAWS
from .control.baseline_controller import BaselineController
from .dynamics import (
    InteractionJacobian,
    Plant,
    Statics,
    choose_integrator,
    inverse_inertia_diagonal,
)
from .errors import (
    ConfigError,
    FrameNotFound,
    FticWarning,
    JointNotFound,
    PerturbationError,
    RobotError,
)
from .robot import (
    Perturbation,
    Robot,
    chain_mass,
    check_mass_matrix,
    load_robot,
)
from .scenario import DEFAULT_DWELL_ENGAGE, DEFAULT_DWELL_RELEASE, Scenario, STASpec
from .signal_specs import RobotScale, parse_signal, per_joint, spd_matrix
from .signals import Constant, Piecewise, Signal
from .simulation import Result, simulate
from .supervisor import IntentionSupervisor, Supervisor, SupervisorBase


@dataclass
class Experiment:
    """Everything a scenario describes, assembled.

    Attributes:
        scenario: the validated scenario.
        robot: true and nominal models.
        controller: the multi-modal controller (one law per segment + a forced-stop law).
        plant: the simulated true arm, at the initial state.
        interaction: ``τ_h = Jᵀ f_h`` on the true kinematics.
        force: ``f_h(t)`` over the whole timeline.
    """

    scenario: Scenario
    robot: Robot
    controller: MultiModalController
    plant: Plant
    interaction: InteractionJacobian
    force: Signal
    gains: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)

    def run(self, progress: Callable[[float], None] | None = None, **kwargs: Any) -> Result:
        """Simulate the scenario; keyword arguments go to :func:`ftic.simulation.simulate`.

        The run starts from the plant's and controller's current state: call :func:`build`
        again for a fresh run.
        """
        return simulate(
            self.controller,
            self.plant,
            self.interaction,
            self.force,
            self.scenario.duration,
            progress=progress,
            **kwargs,
        )


def _admittance_components(c: Any, n: int, fdim: int) -> list[int] | None:
    """The components of ``f_h`` that drive (7) under ``admittance_input: force`` (``None``:
    ``τ_h`` drives it).

    Raises:
        ConfigError: they do not number ``n``, or name a component the force does not have.
    """
    if c.admittance_input == "joint_torque":
        if c.admittance_components is not None:
            raise ConfigError(
                "only with admittance_input: force", "controller.admittance_components"
            )
        return None
    chosen = list(range(fdim)) if c.admittance_components is None else c.admittance_components
    where = "controller.admittance_components"
    if any(i >= fdim for i in chosen):
        raise ConfigError(f"the force has components 0..{fdim - 1}, got {chosen}", where)
    if len(chosen) != n:
        raise ConfigError(
            f"with admittance_input: force, f_h itself drives (7), which needs {n} components "
            f"(one per joint); the force has {fdim}: choose {n} of them in "
            "controller.admittance_components (the paper's planar arm: [0, 2], x and z)",
            where if c.admittance_components is not None else "controller.admittance_input",
        )
    return chosen


def robot_scale(robot: Robot) -> RobotScale:
    """The units of robot-relative signals: home, joint spans, weight (see ``RobotScale``).

    A joint's span is a quarter of its range, at most 1 rad (0.1 m for a prismatic joint); the
    home is moved, where it lies closer than a span to a limit (SRDF states often sit on one),
    to a span inside it, so ``around_home`` offsets of up to ±1 stay within the limits.
    """
    lower, upper = robot.position_limits
    cap = np.where([kind == "prismatic" for kind in robot.joint_types], 0.1, 1.0)
    with np.errstate(invalid="ignore"):
        span = np.minimum(np.where(np.isfinite(upper - lower), (upper - lower) / 4, np.inf), cap)
    home = np.clip(home_configuration(robot), lower + span, upper - span)
    return RobotScale(home, span, robot_weight(robot, robot.to_configuration(home)))


#: The largest push, in units of :func:`robot_weight`, that the weight unit guarantees every
#: joint can hold at home on top of gravity: above ``generic_arm``'s peak push (0.14) and its
#: stop threshold ``R`` (0.12).
PUSH_HELD = 0.15


def robot_weight(robot: Robot, q: np.ndarray | None = None) -> float:
    """The unit of robot-relative forces [N]: the weight ``m·g`` of the links that carry the
    interaction frame (true model; the arm the human holds, not a torso, a base or the other
    arm), capped where the effort limits cannot hold a push of that size.

    With ``q`` (the home, as a configuration), the unit is at most
    ``min_j (τmax_j − |G_j(q)|) / (PUSH_HELD·‖J_j(q)‖)``: a push of :data:`PUSH_HELD` units at the
    interaction frame, ``τ_h = Jᵀf``, then fits every joint's effort margin over gravity. The
    controller cancels ``τ_h`` (its torque holds the push), so a push beyond that margin
    saturates the joint whatever the gains: on PR2 ``m·g`` counts the torso and both arms
    (761 N), while its left shoulder lift (30 N·m, 15 N·m of it holding gravity, 0.47 m of
    reach) holds 0.15 units of at most 216 N, the unit it gets. No other catalogued arm
    reaches the cap."""
    weight = chain_mass(robot) * 9.81
    if q is None:
        return weight
    statics = Statics(robot)
    reach = np.linalg.norm(statics.linear_jacobian(q), axis=0)
    margin = robot.effort_limit - np.abs(statics.gravity(q))
    held = reach > 1e-9
    if np.any(held):
        weight = min(weight, float(np.min(np.maximum(margin[held], 0.0) / reach[held])) / PUSH_HELD)
    return weight


#: AIM's impedance of eq. (6), in the scenario's order.
IMPEDANCE = ("M_d", "B_d", "K_d")
#: ``controller.tuning: robot``: the largest static deflection of AIM's admittance (7), in
#: spans (:func:`robot_scale`), under a push of :data:`PUSH_HELD` weight units at home. Where the
#: scenario leaves the impedance out and the paper's (``M_d = 1, B_d = 8, K_d = 16``) would let a
#: joint yield more, its ``M_d, B_d, K_d`` are multiplied by one factor (:func:`impedance_scale`):
#: the deflection shrinks by it while the joint's natural frequency and damping ratio stay the
#: paper's. On PR2 the paper's impedance let the torso lift yield 26 spans (2 m) to the push.
MAX_DEFLECTION = 1.0


def impedance_scale(robot: Robot, scale: RobotScale, K_d: np.ndarray) -> np.ndarray:
    """Per joint, ``max(1, δ / MAX_DEFLECTION)`` with ``δ = PUSH_HELD·weight·‖J_j‖ / K_d,jj``
    in spans: the factor on AIM's impedance under ``tuning: robot`` (:data:`MAX_DEFLECTION`)."""
    q = robot.to_configuration(scale.home)
    reach = np.linalg.norm(Statics(robot).linear_jacobian(q), axis=0)
    deflection = PUSH_HELD * scale.weight * reach / np.diag(K_d) / scale.span
    return np.maximum(1.0, deflection / MAX_DEFLECTION)


#: ``controller.tuning: robot``: the rate [1/s] of a joint's damping up to which the paper's
#: integral gains suffice, and the sliding-surface gain ``k`` of AIM and PIM.
DAMPING_RATE_REF = 10.0
#: ``controller.tuning: robot``: the stop's (SSM) integral gain is ``l4 = 4·max(1, λ_j /
#: STOP_RATE_REF)``. A joint whose damping rate ``λ_j`` is far above the loop's bandwidth is
#: moved by its friction, not its inertia: the commanded acceleration ``u`` sets its velocity
#: almost statically, ``q̇ ≈ w − u/λ_j``, so the integral ``ż = l4·q̇`` settles at the rate
#: ``l4/λ_j``. With the paper's ``l4 = 4`` that is ``4/λ_j`` (0.002 s⁻¹ on a wrist with
#: ``λ = 2000 s⁻¹``): the stop drifts for seconds. ``l4 = 4·λ_j`` makes it 4 s⁻¹, the rate ``k``
#: of AIM's and PIM's sliding surface.
STOP_RATE_REF = 1.0
ROBOT_K = 4.0
#: ``controller.friction_compensation: urdf`` compensates a joint's URDF damping where one tick
#: of it, ``dt·D_j·(M0⁻¹)_jj``, is at most this (beyond, compensating it would itself oscillate).
FRICTION_TICK_LIMIT = 0.5


def damping_rate(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Per joint, ``λ_j = D_j·(M0(q)⁻¹)_jj`` [1/s]: how fast the joint's URDF damping drags it,
    as the nominal model sees it."""
    return robot.friction * inverse_inertia_diagonal(robot.nominal, q)


def damping_scale(robot: Robot, q: np.ndarray, ref: float = DAMPING_RATE_REF) -> np.ndarray:
    """Per joint, ``max(1, λ_j / ref)`` (:func:`damping_rate`): how much faster than ``ref``
    (default :data:`DAMPING_RATE_REF`, the paper's arm) the joint's friction drags it."""
    return np.maximum(1.0, damping_rate(robot, q) / ref)


def inverse_inertia(robot: Robot, q: np.ndarray) -> np.ndarray:
    """``M0(q)⁻¹`` of the nominal model, column by column from the plant's forward dynamics
    (``q̈`` per unit torque at rest, friction aside)."""
    plant = Plant(
        SimpleNamespace(  # type: ignore[arg-type]  # what Plant reads of a robot
            model=robot.nominal,
            friction=np.zeros(robot.nv),
            nv=robot.nv,
            nq=robot.nq,
            neutral=robot.neutral,
        )
    )
    zero = np.zeros(robot.nv)
    bias = plant.acceleration(q, zero, zero)
    Minv = np.column_stack([plant.acceleration(q, zero, e) - bias for e in np.eye(robot.nv)])
    return 0.5 * (Minv + Minv.T)


def relay_coupling(robot: Robot, q: np.ndarray, dt: float, l3: np.ndarray) -> float:
    """``κ = ρ(P·diag(l3)) / max_j P_jj·l3_j ≥ 1``: how much the coupling of ``M0⁻¹`` amplifies
    the per-tick step that the relays ``l3·sgn(r)`` give the sliding variables.

    ``P = h(M0 + hD)⁻¹M0 = h(I + h M0⁻¹D)⁻¹`` is the velocity change over one tick ``h`` per
    unit of commanded acceleration, of the nominal model with the URDF damping ``D`` (``h`` on an
    inertial joint, ``≈ 1/λ_j`` on a damping-dominated one). One tick of the relays moves ``r`` by
    ``h·P·l3·sgn(r)``; a joint alone sees ``h·P_jj·l3_j``, but through the coupling the relays of
    the joints around it add up along the eigenvector of ``P·diag(l3)``."""
    Minv = inverse_inertia(robot, q)
    n = robot.nv
    P = dt * np.linalg.inv(np.eye(n) + dt * Minv * robot.friction)
    step = P * l3
    diagonal = float(np.max(np.diag(step)))
    if not diagonal > 0.0:
        return 1.0
    return max(1.0, float(np.max(np.abs(np.linalg.eigvals(step)))) / diagonal)


def _gain(spec: Any, name: str, default: Any, names: list[str], path: str) -> np.ndarray:
    """A gain as given in the scenario, else ``default`` (a scalar or per-joint array)."""
    value = getattr(spec, name) if name in spec.model_fields_set or default is None else default
    if isinstance(value, np.ndarray):
        return value
    return per_joint(value, names, f"{path}.{name}", positive=True)


def _sta(
    spec: STASpec,
    names: list[str],
    path: str,
    scale: np.ndarray | None,
    gains: dict,
    scale_l4: np.ndarray | None = None,
    standard: bool = False,
) -> SuperTwisting:
    """The STA term of a mode; with ``scale`` (``tuning: robot``) the integral gain ``l3`` not
    given in the scenario is the paper's times the joint's damping scale, and ``l4`` the paper's
    times ``scale_l4`` (default ``scale``). ``None``: the paper's gain. ``standard``: the
    standard super-twisting algorithm, ``l2 = l4 = 0`` (``controller.type: sta``)."""
    defaults: dict[str, Any] = {"l1": None, "l2": None, "l3": None, "l4": None}
    if scale is not None:
        defaults["l3"] = 8.0 * scale
    l4_scale = scale if scale_l4 is None else scale_l4
    if l4_scale is not None:
        defaults["l4"] = 4.0 * l4_scale
    values = {g: _gain(spec, g, d, names, path) for g, d in defaults.items()}
    if standard:  # controller.type: sta, the standard super-twisting algorithm
        values["l2"], values["l4"] = np.zeros(len(names)), np.zeros(len(names))
    gains.setdefault(path.rsplit(".", 1)[1], {}).update(values)
    return SuperTwisting(values["l1"], values["l2"], values["l3"], values["l4"], n=len(names))


def scenario_robot(s: Scenario) -> Robot:
    """The robot a scenario names (errors carry the scenario key they are about)."""
    spec = s.robot
    nominal: str | Perturbation | None = None
    if spec.nominal.urdf is not None:
        nominal = spec.nominal.urdf
    elif spec.nominal.perturbation is not None:
        p = spec.nominal.perturbation
        nominal = Perturbation(
            p.mass_scale,
            p.com_scale,
            p.inertia_scale,
            p.random,
            s.seed if p.seed is None else p.seed,
        )
    try:
        return load_robot(
            spec.urdf,
            nominal=nominal,
            frame=spec.interaction_frame,
            locked=spec.locked_joints,
            fixed_base=spec.fixed_base,
            base=s.base,
        )
    except FrameNotFound as exc:
        raise exc.at("robot.interaction_frame") from None
    except JointNotFound as exc:
        raise exc.at("robot.locked_joints") from None
    except PerturbationError as exc:
        raise exc.at(f"robot.nominal.perturbation.{exc.field}") from None
    except RobotError as exc:
        raise exc.at("robot") from None


def _signal(
    spec: object,
    dim: int | tuple[int, ...],
    path: str,
    what: str,
    scale: RobotScale,
    base: Path | None = None,
) -> Signal:
    sig = parse_signal(spec, path, scale, base)
    dims = (dim,) if isinstance(dim, int) else dim
    if isinstance(dim, int) and sig.dim == 1 and dim > 1:  # a scalar for every joint
        sig = parse_signal({"stack": [spec] * dim}, path, scale, base)
    if sig.dim not in dims:
        expected = " or ".join(str(d) for d in dims)
        raise ConfigError(f"{what} has {sig.dim} components, expected {expected}", path)
    return sig


def _check_position(
    q: np.ndarray, robot: Robot, path: str, what: str, t: np.ndarray | float, rule: str
) -> None:
    """Refuse (or warn about) positions outside the joint limits, naming joint and time.

    Args:
        q: positions in angle coordinates, ``(nv,)`` or ``(N, nv)`` at times ``t``.
        rule: ``limits.position``: ``error``, ``warn`` or ``ignore``.
    """
    if rule == "ignore":
        return
    lower, upper = robot.position_limits
    q2 = np.atleast_2d(q)
    tol = 1e-9 * np.maximum(1.0, np.abs(q2))
    bad = (q2 < lower - tol) | (q2 > upper + tol)
    if not bad.any():
        return
    row, j = (int(x[0]) for x in np.nonzero(bad))
    when = f" at t = {np.atleast_1d(t)[row]:.6g} s" if np.ndim(t) else ""
    message = (
        f"{what} puts joint {robot.joint_names[j]!r} at {q2[row, j]:.6g}{when}, outside its "
        f"limits [{lower[j]:.6g}, {upper[j]:.6g}] (limits.position: warn lets it run)"
    )
    if rule == "warn":
        warnings.warn(f"{path}: {message}", FticWarning, stacklevel=3)
    else:
        raise ConfigError(message, path)


def _check_finite(
    sig: Signal,
    start: float,
    end: float,
    dt: float,
    path: str,
    what: str,
    limits: tuple[Robot, str] | None = None,
) -> None:
    """Refuse a signal whose value or derivatives overflow on the ticks of ``[start, end)``;
    with ``limits``, also a position reference that leaves the joint limits."""
    first, stop = math.ceil(start / dt - 1e-9), math.ceil(end / dt - 1e-9)
    if stop <= first:
        return
    names = ("value", "first derivative", "second derivative")
    for lo in range(first, stop, _CHUNK):
        t = np.arange(lo, min(lo + _CHUNK, stop)) * dt
        with np.errstate(all="ignore"):
            try:
                values = sig(t)
            except ValueError as exc:  # a recording evaluated outside its span (outside: error)
                raise ConfigError(str(exc), path) from None
        for name, v in zip(names, values if what == "the reference" else values[:1], strict=False):
            bad = ~np.isfinite(v).all(axis=1)
            if bad.any():
                raise ConfigError(
                    f"{what}'s {name} is not finite at t = {t[int(np.argmax(bad))]:.6g} s", path
                )
        if limits is not None:
            _check_position(values[0], limits[0], path, what, t, limits[1])


_CHUNK = 50_000


def _check_mass_matrices(robot: Robot, q0: np.ndarray) -> None:
    """``M(q0)`` and ``M0(q0)`` must be positive definite: the plant inverts the first (ABA),
    the controller the second (at switches)."""
    for model, what, key in (
        (robot.model, "the true model", "robot"),
        (robot.nominal, "the nominal model", "robot.nominal"),
    ):
        try:
            check_mass_matrix(model, q0, what)
        except RobotError as exc:
            raise exc.at(key) from None


def build(s: Scenario) -> Experiment:
    """Assemble a scenario. Raises :class:`ConfigError` or :class:`RobotError` on bad input."""
    robot = scenario_robot(s)
    scale = robot_scale(robot)
    gains: dict[str, dict[str, np.ndarray]] = {}
    robot_tuned = s.controller.tuning == "robot"
    home_q = robot.to_configuration(scale.home)
    compensated = s.controller.friction_compensation == "implicit"  # no damping left to fit
    scale_j = damping_scale(robot, home_q) if robot_tuned and not compensated else None
    relay_j = None  # AIM's and PIM's l3 scale: the damping scale over the relays' coupling
    if scale_j is not None:
        kappa = relay_coupling(robot, home_q, s.sim.dt, 8.0 * scale_j)
        relay_j = np.maximum(1.0, damping_rate(robot, home_q) / (DAMPING_RATE_REF * kappa**2))
    stop_l4 = (
        damping_scale(robot, home_q, STOP_RATE_REF) if robot_tuned and not compensated else None
    )
    k_default = ROBOT_K if robot_tuned else None
    walls = None  # AIM's reference bends over 0.15 span to stop a tenth of a span in
    if s.limits.position != "ignore":
        lower, upper = robot.position_limits
        walls = (lower + 0.1 * scale.span, upper - 0.1 * scale.span)
    names = robot.joint_names
    n = robot.nv
    dt = s.sim.dt
    c = s.controller
    standard = c.type == "sta"
    laws: list[ModeLaw] = []
    forces: list[Signal | None] = []

    def tracking(seg: Any, path: str, spec: Any, mode: str) -> tuple[Signal, np.ndarray, Any]:
        """A tracking mode's reference (checked over its segment), ``k`` and STA term."""
        ref = _signal(seg.reference, n, f"{path}.reference", "the reference", scale, s.base)
        end = min(seg.end, s.duration)
        limits = (robot, s.limits.position)
        _check_finite(ref, seg.start, end, dt, f"{path}.reference", "the reference", limits)
        k = _gain(spec, "k", k_default, names, f"controller.{mode}")
        gains.setdefault(mode, {})["k"] = k
        return ref, k, _sta(spec, names, f"controller.{mode}", relay_j, gains, scale_j, standard)

    def _stop_sta() -> SuperTwisting:
        """An SSM term: the paper's gains, ``l4`` scaled by the damping (:data:`STOP_RATE_REF`)."""
        return _sta(c.ssm, names, "controller.ssm", None, gains, stop_l4, standard)

    posture = None  # Remark 2: the stop drives the arm to this posture (angles) and holds it
    if c.ssm.posture is not None:
        posture = (
            scale.home
            if c.ssm.posture == "home"
            else per_joint(c.ssm.posture, names, "controller.ssm.posture")
        )
        _check_position(
            posture, robot, "controller.ssm.posture", "the stop posture", 0.0, s.limits.position
        )
        gains.setdefault("ssm", {})["k"] = per_joint(c.ssm.k, names, "controller.ssm.k", True)

    def stop_law() -> ModeLaw:
        """The SSM law: a stop where the arm is, eq. (15), or at ``posture`` (Remark 2)."""
        if posture is None:
            return SafetyStop(_stop_sta(), dt)
        return PostureStop(posture, gains["ssm"]["k"], _stop_sta(), dt)

    aim = c.aim
    impedance = [spd_matrix(getattr(aim, x), names, f"controller.aim.{x}") for x in IMPEDANCE]
    if robot_tuned and not set(IMPEDANCE) & aim.model_fields_set:  # left out: fit the robot
        root = np.sqrt(impedance_scale(robot, scale, impedance[2]))
        impedance = [root[:, None] * m * root[None, :] for m in impedance]
        gains.setdefault("aim", {}).update(
            {x: np.diag(m).copy() for x, m in zip(IMPEDANCE, impedance, strict=True)}
        )

    def active(q_d: Signal, k: np.ndarray, sta: SuperTwisting) -> ModeLaw:
        """An AIM law, eqs. (7), (13), with the scenario's impedance (or the robot's)."""
        M_d, B_d, K_d = impedance
        adm = AdmittanceModel(M_d, B_d, K_d, dt, c.convention)
        return ActiveInteraction(q_d, adm, k, sta, dt, bounds=walls, bend=0.15 * scale.span)

    for i, seg in enumerate(s.timeline):
        path = f"timeline.{i}"
        if seg.mode == "aim":
            q_d, k, sta = tracking(seg, path, c.aim, "aim")
            laws.append(active(q_d, k, sta))
        elif seg.mode == "pim":
            q_ref, k, sta = tracking(seg, path, c.pim, "pim")
            laws.append(PassiveTracking(q_ref, k, sta, dt))
        else:
            laws.append(stop_law())
        force = None
        if seg.force is not None:
            force = _signal(seg.force, (3, 6), f"{path}.force", "the force", scale, s.base)
            end = min(seg.end, s.duration)
            _check_finite(force, seg.start, end, dt, f"{path}.force", "the force")
        forces.append(force)
    dims = {f.dim for f in forces if f is not None}
    if len(dims) > 1:
        raise ConfigError(
            f"forces mix 3-D forces and 6-D wrenches ({sorted(dims)}); use one kind", "timeline"
        )
    fdim = dims.pop() if dims else 3
    force_pieces = [Constant(np.zeros(fdim)) if f is None else f for f in forces]
    sup = s.supervisor
    starts = [seg.start for seg in s.timeline]
    if sup.type == "intention":  # AIM, entered from the force: q_d is the task's, or its own
        aim = c.aim
        if sup.aim_reference is not None:
            where = "supervisor.aim_reference"
            q_d = _signal(sup.aim_reference, n, where, "the reference", scale, s.base)
            limits = (robot, s.limits.position)
            _check_finite(q_d, 0.0, s.duration, dt, where, "the reference", limits)
        else:
            task = [lw.trajectory for lw in laws if isinstance(lw, PassiveTracking)]
            q_d = task[0] if len(task) == 1 else Piecewise(starts[1:], task)
        k = _gain(aim, "k", k_default, names, "controller.aim")
        gains.setdefault("aim", {})["k"] = k
        aim_sta = _sta(aim, names, "controller.aim", relay_j, gains, scale_j)
        laws.append(active(q_d, k, aim_sta))
    laws.append(stop_law())  # force-triggered stop
    R = c.R if isinstance(c.R, float) else c.R.weight * scale.weight
    supervisor: SupervisorBase
    if sup.type == "intention":
        assert sup.engage is not None and sup.release is not None
        if not sup.engage < R:
            raise ConfigError(
                f"engage {sup.engage:g} N must be below R = {R:g} N", "supervisor.engage"
            )
        supervisor = IntentionSupervisor(
            starts,
            aim=len(laws) - 2,
            engage=sup.engage,
            release=sup.release,
            dwell_engage=DEFAULT_DWELL_ENGAGE if sup.dwell_engage is None else sup.dwell_engage,
            dwell_release=DEFAULT_DWELL_RELEASE if sup.dwell_release is None else sup.dwell_release,
            R=R,
            stop=len(laws) - 1,
            release_after=sup.release_after,
        )
    else:
        supervisor = Supervisor(
            starts,
            R,
            stop=len(laws) - 1,
            is_stop=[seg.mode == "ssm" for seg in s.timeline],
            release_after=sup.release_after,
        )
    angles = AngleMap(robot.continuous, robot.q_index)
    friction = None
    if c.friction_compensation == "urdf":
        rate = damping_rate(robot, home_q)
        friction = np.where(rate * dt <= FRICTION_TICK_LIMIT, robot.friction, 0.0)
    elif c.friction_compensation == "implicit":
        friction = robot.friction
    controller: MultiModalController
    common: dict[str, Any] = {
        "angles": None if angles.is_identity else angles,
        "effort_limit": robot.effort_limit if s.limits.effort == "clamp" else None,
        "friction": friction,
        "implicit_friction": c.friction_compensation == "implicit",
        "admittance_components": _admittance_components(c, n, fdim),
    }
    if c.type in BASELINE_LAWS:
        b = c.baseline
        controller = BaselineController(
            c.type,
            robot.nominal,
            laws,
            supervisor,
            dt,
            kp=b.kp,
            kd=b.kd,
            ks=b.ks,
            width=b.width,
            lam=b.lam,
            gamma=b.gamma,
            **common,
        )
    else:  # ftic, or sta: the paper's law (with l2 = l4 = 0 for sta), with ϕ unless phi: off
        controller = MultiModalController(
            robot.nominal,
            laws,
            Continuity(c.phi.k1, c.phi.k2, n, enabled=c.phi.enabled, settle=c.phi.settle),
            supervisor,
            dt,
            absorb=c.phi.absorb,
            **common,
        )
    q0 = (
        scale.home
        if s.initial.q is None or s.initial.q == "home"
        else per_joint(s.initial.q, names, "initial.q")
    )
    v0 = np.zeros(n) if s.initial.v is None else per_joint(s.initial.v, names, "initial.v")
    _check_position(q0, robot, "initial.q", "the initial position", 0.0, s.limits.position)
    q0 = robot.to_configuration(q0)
    _check_mass_matrices(robot, q0)
    integrator = choose_integrator(robot, q0, dt, s.sim.substeps, s.sim.integrator)
    plant = Plant(robot, integrator, s.sim.substeps, q0, v0)
    force = Piecewise([seg.start for seg in s.timeline[1:]], force_pieces)
    interaction = InteractionJacobian(robot.model, robot.frame_id, fdim)
    return Experiment(s, robot, controller, plant, interaction, force, gains)
