"""Robot-relative tuning (``controller.tuning: robot``): the units a scenario's
robot-relative values are in (home, spans, weight), and the per-joint scales that fit the
paper's gains and impedance to an arm's inertia, damping and effort limits.

Each function reads the robot's models only; the builder (:mod:`ftic.sim.builder`) applies them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from ftic.errors import ConfigError
from ftic.robot.catalogue import home_configuration, off_singularity
from ftic.robot.description import chain_mass
from ftic.robot.model import Robot
from ftic.robot.statics import Statics, input_gain, inverse_inertia_diagonal
from ftic.scenario.schema import Scenario
from ftic.scenario.specs import RobotScale, sized_signal, spd_matrix
from ftic.sim.plant import Plant


def robot_scale(robot: Robot, rows: int = 3) -> RobotScale:
    """The units of robot-relative signals: home, joint spans, weight (see ``RobotScale``).

    A joint's span is a quarter of its range, at most 1 rad (0.1 m for a prismatic joint); the
    home is moved, where it lies closer than a span to a limit (SRDF states often sit on one),
    to a span inside it, so ``around_home`` offsets of up to ±1 stay within the limits. With
    ``rows = 6`` (the scenario pushes with wrenches) it is also moved off a singularity of the
    frame's full ``6×n`` Jacobian (:func:`~ftic.robot.catalogue.off_singularity`), which the
    catalogue's home, chosen for forces, may sit on (UR5's ``q = 0``: smallest singular value 0).
    """
    lower, upper = robot.position_limits
    cap = np.where([kind == "prismatic" for kind in robot.joint_types], 0.1, 1.0)
    with np.errstate(invalid="ignore"):
        span = np.minimum(np.where(np.isfinite(upper - lower), (upper - lower) / 4, np.inf), cap)
    home = home_configuration(robot)
    if rows == 6:
        home = off_singularity(robot, home, 6)[0]
    home = np.clip(home, lower + span, upper - span)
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
#: spans (:func:`robot_scale`), under a push of :data:`PUSH_HELD` weight units anywhere the run
#: can take the arm (:func:`reachable_states`). Where the scenario leaves the impedance out and the
#: paper's (``M_d = 1, B_d = 8, K_d = 16``) would let a joint yield more, its ``M_d, B_d, K_d``
#: are multiplied by one factor (:func:`impedance_scale`): the deflection shrinks by it while the
#: joint's natural frequency and damping ratio stay the paper's. On PR2 the paper's impedance let
#: the torso lift yield 26 spans (2 m) to the push.
MAX_DEFLECTION = 1.0
#: :func:`reachable_states`: how many configurations it draws at random, besides the home and
#: the home with one joint a span off.
REACHABLE_DRAWS = 32


def reachable_states(robot: Robot, scale: RobotScale) -> list[np.ndarray]:
    """Configurations the run can take the arm to, for fitting what depends on the pose: the
    home, the home with each joint one span (:func:`robot_scale`) off either way, and
    :data:`REACHABLE_DRAWS` draws uniform within a span of the home on every joint at once
    (seeded: the same on every run), each clipped into the position limits. A span is what
    ``around_home`` offsets of ±1 and the admittance's deflection (:data:`MAX_DEFLECTION`)
    reach: a singular home (a wrist whose axis passes through the tool) hides how far a push
    turns a joint once the arm leaves it."""
    lower, upper = robot.position_limits
    n = robot.nv
    offsets = [np.zeros(n), *np.eye(n), *(-np.eye(n))]
    offsets += list(np.random.default_rng(0).uniform(-1.0, 1.0, (REACHABLE_DRAWS, n)))
    angles = [np.clip(scale.home + scale.span * x, lower, upper) for x in offsets]
    return [robot.to_configuration(a) for a in angles]


def force_reach(robot: Robot, qs: list[np.ndarray], rows: int = 3) -> np.ndarray:
    """Per joint, the largest ``‖J_j(q)‖`` over the configurations ``qs``, with ``J`` the
    interaction frame's Jacobian as the push uses it (``rows`` 3: a force, linear; 6: a wrench):
    the most joint torque a push of unit norm gives the joint there."""
    statics = Statics(robot)
    return np.max([np.linalg.norm(statics.jacobian(q, rows), axis=0) for q in qs], axis=0)


def impedance_scale(robot: Robot, scale: RobotScale, K_d: np.ndarray, rows: int = 3) -> np.ndarray:
    """Per joint, ``max(1, δ / MAX_DEFLECTION)`` with ``δ = PUSH_HELD·weight·‖J_j‖ / K_d,jj``
    in spans and ``‖J_j‖`` the largest over the states the run can reach
    (:func:`reachable_states`, :func:`force_reach` for a push of ``rows`` components): the
    factor on AIM's impedance under ``tuning: robot`` (:data:`MAX_DEFLECTION`)."""
    reach = force_reach(robot, reachable_states(robot, scale), rows)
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
#: The damping rule: the super-twisting loop of a joint, linearised about ``r = 0`` (the
#: ``l1|r|^½`` and ``l3 sgn r`` terms aside), is ``ṙ = −g(l2 r + z) − λr``, ``ż = l4 r`` with the
#: input gain ``g = (M⁻¹M0)_jj`` and ``λ`` the damping the tuning leaves to the joint (its
#: damping rate where ``l3, l4`` are fitted to it, else 0): a second-order loop of damping ratio
#: ``ζ = (g·l2 + λ)/(2√(g·l4))``. Under ``tuning: robot`` a mode's ``l2`` left out is raised,
#: where needed, to ``(2ζ√(g·l4) − λ)/g`` with ``ζ = DAMPING_ZETA`` at the smallest input gain:
#: ``g`` at home times :data:`INPUT_GAIN_MARGIN` (the run visits other poses; ``ftic
#: check-gains`` measures the range). Below ``ζ ≈ 0.3`` a push's admittance error rings for
#: seconds (issue 22).
DAMPING_ZETA = 0.7
INPUT_GAIN_MARGIN = 0.8
#: ``controller.tuning: robot``: the inverse inertia ``(M0⁻¹)_jj`` [1/(kg·m²), or 1/kg on a
#: prismatic joint] up to which AIM's and PIM's relay ``l3`` and ``l1`` stay the paper's
#: (:func:`light_scale`); the paper's two-link arm has 0.7–8.3 (1.5–32 in its nominal model).
INVERSE_INERTIA_REF = 5.0
#: The power of ``(M0⁻¹)_jj / INVERSE_INERTIA_REF`` in :func:`light_scale`.
LIGHT_POWER = 0.25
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


def damped_l2(
    l4: np.ndarray, g: np.ndarray, lam: np.ndarray | float = 0.0, zeta: float = DAMPING_ZETA
) -> np.ndarray:
    """The ``l2`` that gives the linearised loop ``ṙ = −g(l2 r + z) − λr``, ``ż = l4 r`` the
    damping ratio ``zeta`` (:data:`DAMPING_ZETA`): ``(2ζ√(g·l4) − λ)/g``, at least 0."""
    g = np.asarray(g, dtype=float)
    return np.maximum(0.0, (2.0 * zeta * np.sqrt(g * np.asarray(l4)) - lam) / g)


def light_scale(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Per joint, ``s_j = max(1, ((M0(q)⁻¹)_jj / INVERSE_INERTIA_REF)^LIGHT_POWER)``: the factor on
    AIM's and PIM's relay ``l3`` (and ``√s_j`` on ``l1``) under ``tuning: robot``.

    A model error moves a light joint (a link spinning about its own axis, a light tip:
    ``(M0⁻¹)_jj`` of 1e2–6e4 on the wider random chains) by ``d ≈ M0⁻¹·Δτ``: a torque error
    of a fraction of a millinewton-metre is a disturbance of several rad/s², whose rate, as
    the push and the sweep move the arm, exceeds the paper's ``l3 = 8``; ``r`` then drifts as
    ``(ḋ − l3)/l4`` instead of sliding. The rate grows with ``(M0⁻¹)_jj`` (through the coupling
    of ``M⁻¹M0``, not only the joint's own row), and the relays' chatter with ``l3·h²`` and that
    same coupling: the fourth root keeps both within AIM's and PIM's tolerances on the chains
    of ``tests/test_random_chains.py`` (the square root lets the relays chatter into ``e_im``;
    the cube root fails the 24-joint chains' second AIM). Joints heavier than the reference keep
    the paper's gains."""
    ratio = inverse_inertia_diagonal(robot.nominal, q) / INVERSE_INERTIA_REF
    return np.maximum(1.0, ratio) ** LIGHT_POWER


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


#: :func:`check_push_held`: the ticks of a push evaluated at once.
PUSH_CHUNK = 50_000


def push_torque(
    robot: Robot, q: np.ndarray, M_d: np.ndarray, yield_sign: float, f: np.ndarray
) -> np.ndarray:
    """The joint torque ``τ = M0(q)·a + G(q) − τ_h`` that AIM's admittance (7) commands at rest
    at ``q`` (``δ = δ̇ = 0``, ``r = 0``) under the pushes ``f`` ``(N, rows)``: ``τ_h = Jᵀf``
    (the interaction frame's Jacobian, :meth:`~ftic.robot.statics.Statics.jacobian`) and
    ``a = yield_sign·M_d⁻¹τ_h`` (``+1`` with the compliant convention, the arm yields with the
    push; ``−1`` with the paper's). ``(N, nv)``."""
    statics = Statics(robot)
    tau_h = f @ statics.jacobian(q, f.shape[1])
    a = yield_sign * np.linalg.solve(M_d, tau_h.T)
    return np.linalg.solve(inverse_inertia(robot, q), a).T + statics.gravity(q) - tau_h


def check_push_held(
    tuning: Tuning,
    force: Any,
    M_d: np.ndarray,
    yield_sign: float,
    span: tuple[float, float],
    dt: float,
    path: str,
    R: float = np.inf,
) -> None:
    """Refuse, before the run, an AIM segment whose push the arm cannot follow even at home,
    where ``controller.tuning: robot`` chose the home and the impedance
    (:meth:`Tuning.fits_impedance`; an impedance the scenario gives is the user's call): where
    :func:`push_torque` at the home exceeds a joint's effort limit on some tick of ``span`` with
    ``‖f‖ < R`` (at ``R`` the stop takes over), the joint saturates as soon as the push is that
    large, whatever the gains; with many joints at once the run diverges (wide 48/0 of
    ``tests/test_random_chains.py``: 1.89 times the limit of 1000 N·m on ``j1`` in the first
    AIM, diverging at 3 ms, where the 34 catalogued arms need at most 0.73 of their limits,
    ``ur10``, over both AIM segments of ``generic_arm``). ``force``: the segment's push signal;
    ``M_d``: AIM's desired inertia; ``yield_sign`` as in :func:`push_torque`; ``path``: the key
    the error names."""
    robot, q = tuning.robot, tuning.home_q
    limit = np.where(np.isfinite(robot.effort_limit), robot.effort_limit, np.inf)
    first, stop = math.ceil(span[0] / dt - 1e-9), math.ceil(span[1] / dt - 1e-9)
    for lo in range(first, stop, PUSH_CHUNK):
        t = np.arange(lo, min(lo + PUSH_CHUNK, stop)) * dt
        f = np.atleast_2d(force.value(t))
        below = np.linalg.norm(f, axis=1) < R
        t, f = t[below], f[below]
        over = np.abs(push_torque(robot, q, M_d, yield_sign, f)) / limit
        if np.max(over, initial=0.0) <= 1.0:
            continue
        row, j = (int(x) for x in np.unravel_index(int(np.argmax(over)), over.shape))
        raise ConfigError(push_refusal(tuning, j, float(t[row]), float(over[row, j]), M_d), path)


def push_refusal(tuning: Tuning, j: int, t: float, over: float, M_d: np.ndarray) -> str:
    """:func:`check_push_held`'s message: joint ``j`` needs ``over`` times its limit at ``t``."""
    robot, q = tuning.robot, tuning.home_q
    limit = float(robot.effort_limit[j])
    gravity = abs(float(Statics(robot).gravity(q)[j]))
    unit = "N" if robot.joint_types[j] == "prismatic" else "N·m"
    return (
        f"at the robot's home this push needs {over * limit:.4g} {unit} on joint "
        f"{robot.joint_names[j]!r} at t = {t:.6g} s, {over:.3g} times its effort limit of "
        f"{limit:.4g} ({gravity:.4g} of it holding gravity): AIM's admittance asks "
        "M0·M_d⁻¹·τ_h − τ_h + G, so the joint saturates from the first tick; push less, give "
        f"the arm higher effort limits, lock joints (robot.locked_joints) or give "
        f"controller.aim an M_d above this run's ({M_d[j, j]:.4g} on that joint)"
    )


def stop_threshold(s: Scenario, tuning: Tuning) -> float:
    """The force ``R`` [N] at which the supervisor forces the stop (``controller.R``: newtons,
    or ``{weight: x}``, ``x`` robot weights, :func:`robot_weight`)."""
    c = s.controller
    return c.R if isinstance(c.R, float) else c.R.weight * tuning.scale.weight


@dataclass(frozen=True)
class Tuning:
    """What ``controller.tuning`` makes of one robot: the units of robot-relative values, and
    the per-joint scales of the paper's gains (``None``: the paper's gains, unscaled).

    Attributes:
        robot: the robot.
        scale: home, spans and weight (:func:`robot_scale`).
        home_q: the home as a configuration.
        robot_tuned: ``controller.tuning: robot``.
        scale_j: the damping scale of AIM's and PIM's ``l4`` (:func:`damping_scale`).
        relay_j: AIM's and PIM's ``l3`` scale: the larger of the damping scale over the relays'
            coupling (:func:`relay_coupling`, where the damping is fitted) and the light-joint
            scale (:func:`light_scale`).
        force_rows: the components of the scenario's pushes (:func:`force_rows`): 3 forces,
            6 wrenches (the Jacobian the home and the impedance are fitted with).
        light_j: under ``tuning: robot``, the light-joint scale (:func:`light_scale`): AIM's
            and PIM's ``l1`` left out is the paper's times its square root; else ``None``.
        stop_l4: the stop's ``l4`` scale (:data:`STOP_RATE_REF`).
        k_default: the sliding-surface gain ``k`` where the scenario gives none.
        walls: the bounds AIM's reference bends within (a tenth of a span inside the limits),
            or ``None`` with ``limits.position: ignore``.
        input_gain_j: under ``tuning: robot``, the smallest input gain the damping rule
            assumes per joint (:data:`DAMPING_ZETA`), else ``None``.
        damping_j: the damping rate [1/s] the rule counts on per joint (where the tuning fits
            ``l3, l4`` to the damping, :func:`damping_rate`; else 0).
    """

    robot: Robot
    scale: RobotScale
    home_q: np.ndarray
    robot_tuned: bool
    scale_j: np.ndarray | None
    relay_j: np.ndarray | None
    stop_l4: np.ndarray | None
    k_default: float | None
    walls: tuple[np.ndarray, np.ndarray] | None
    input_gain_j: np.ndarray | None = None
    damping_j: np.ndarray | float = 0.0
    light_j: np.ndarray | None = None
    force_rows: int = 3

    def impedance(self, aim: Any, gains: dict[str, dict[str, np.ndarray]]) -> list[np.ndarray]:
        """AIM's ``M_d, B_d, K_d`` of eq. (6) as matrices: the scenario's, or, where it leaves
        them out under ``tuning: robot``, the paper's scaled by :func:`impedance_scale` for the
        scenario's pushes (:attr:`force_rows`; then recorded in ``gains["aim"]``)."""
        names = self.robot.joint_names
        impedance = [spd_matrix(getattr(aim, x), names, f"controller.aim.{x}") for x in IMPEDANCE]
        if self.fits_impedance(aim):
            root = np.sqrt(impedance_scale(self.robot, self.scale, impedance[2], self.force_rows))
            impedance = [root[:, None] * m * root[None, :] for m in impedance]
            gains.setdefault("aim", {}).update(
                {x: np.diag(m).copy() for x, m in zip(IMPEDANCE, impedance, strict=True)}
            )
        return impedance

    def fits_impedance(self, aim: Any) -> bool:
        """Whether the tuning fits AIM's impedance (``tuning: robot`` and the scenario's
        ``controller.aim`` gives none of ``M_d, B_d, K_d``)."""
        return self.robot_tuned and not set(IMPEDANCE) & aim.model_fields_set

    def friction(self, compensation: str, dt: float) -> np.ndarray | None:
        """The damping the controller compensates (``controller.friction_compensation``):
        ``urdf``, the URDF's, on the joints where one tick of it is at most
        :data:`FRICTION_TICK_LIMIT`; ``implicit``, all of it; ``None``: none."""
        if compensation == "urdf":
            rate = damping_rate(self.robot, self.home_q)
            return np.where(rate * dt <= FRICTION_TICK_LIMIT, self.robot.friction, 0.0)
        if compensation == "implicit":
            return self.robot.friction
        return None


def force_rows(s: Scenario, scale: RobotScale) -> int:
    """The number of components of the timeline's pushes: 3 (forces; also where none is given
    or one does not parse, which the laws then report) or 6 (wrenches)."""
    for i, seg in enumerate(s.timeline):
        if seg.force is not None:
            where = f"timeline.{i}.force"
            try:
                return sized_signal(seg.force, (3, 6), where, "the force", scale, s.base).dim
            except ConfigError:
                return 3
    return 3


def robot_tuning(robot: Robot, s: Scenario) -> Tuning:
    """The :class:`Tuning` of scenario ``s`` on ``robot``."""
    scale = robot_scale(robot)
    rows = force_rows(s, scale)
    if rows == 6:
        scale = robot_scale(robot, rows)
    robot_tuned = s.controller.tuning == "robot"
    home_q = robot.to_configuration(scale.home)
    fitted = robot_tuned and s.controller.friction_compensation != "implicit"  # damping to fit
    scale_j = damping_scale(robot, home_q) if fitted else None
    relay_j = None
    if scale_j is not None:
        kappa = relay_coupling(robot, home_q, s.sim.dt, 8.0 * scale_j)
        relay_j = np.maximum(1.0, damping_rate(robot, home_q) / (DAMPING_RATE_REF * kappa**2))
    light_j = light_scale(robot, home_q) if robot_tuned else None
    if light_j is not None:
        relay_j = light_j if relay_j is None else np.maximum(relay_j, light_j)
    stop_l4 = damping_scale(robot, home_q, STOP_RATE_REF) if fitted else None
    walls = None  # AIM's reference bends over 0.15 span to stop a tenth of a span in
    if s.limits.position != "ignore":
        lower, upper = robot.position_limits
        walls = (lower + 0.1 * scale.span, upper - 0.1 * scale.span)
    return Tuning(
        robot,
        scale,
        home_q,
        robot_tuned,
        scale_j,
        relay_j,
        stop_l4,
        ROBOT_K if robot_tuned else None,
        walls,
        INPUT_GAIN_MARGIN * input_gain(robot, home_q) if robot_tuned else None,
        damping_rate(robot, home_q) if fitted else 0.0,
        light_j,
        rows,
    )
