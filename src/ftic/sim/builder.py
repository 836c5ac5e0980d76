"""From a validated :class:`~ftic.scenario.schema.Scenario` to the objects that run it.

:func:`build` reads as the list of what a scenario becomes: the robot, its tuning, the laws,
the human force, the supervisor, the controller and the plant. Each step checks what depends on
the robot (sizes per joint, joint names, frames, signal dimensions) and names the scenario key a
bad value is at. The result, an :class:`Experiment`, runs with :meth:`Experiment.run`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ftic.control.baseline_controller import LAWS as BASELINE_LAWS
from ftic.control.baseline_controller import BaselineController
from ftic.control.continuity import Continuity
from ftic.control.modes import Mode, ModeLaw
from ftic.control.multimodal import MultiModalController
from ftic.control.supervisor import IntentionSupervisor, Supervisor, SupervisorBase
from ftic.errors import ConfigError, FrameNotFound, JointNotFound, PerturbationError, RobotError
from ftic.robot.angles import AngleMap
from ftic.robot.inertia import Perturbation
from ftic.robot.loading import load_robot
from ftic.robot.model import Robot
from ftic.scenario.schema import DEFAULT_DWELL_ENGAGE, DEFAULT_DWELL_RELEASE, MODES, Scenario
from ftic.scenario.signals import Constant, Piecewise, Signal
from ftic.scenario.specs import per_joint
from ftic.sim.checks import check_mass_matrices, check_position
from ftic.sim.laws import ScenarioLaws
from ftic.sim.loop import simulate
from ftic.sim.plant import InteractionJacobian, Plant, choose_integrator
from ftic.sim.result import Result
from ftic.sim.tuning import Tuning, robot_tuning, stop_threshold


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
        """Simulate the scenario; keyword arguments go to :func:`ftic.sim.loop.simulate`.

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
            balance_inertia=spec.balance_inertia,
            package_dirs=spec.package_dirs,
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


def build(s: Scenario) -> Experiment:
    """Assemble a scenario. Raises :class:`ConfigError` or :class:`RobotError` on bad input."""
    robot = scenario_robot(s)
    tuning = robot_tuning(robot, s)
    laws = ScenarioLaws(s, robot, tuning)
    timeline = [laws.segment(i) for i in range(len(s.timeline))]
    mode_laws = [law for law, _ in timeline]
    fdim, force = human_force(s, [f for _, f in timeline])
    if s.supervisor.type == "intention":
        mode_laws.append(laws.intention_aim(mode_laws))
    mode_laws.append(laws.stop())  # the force-triggered stop
    supervisor = scenario_supervisor(s, len(mode_laws), tuning)
    controller = scenario_controller(s, robot, tuning, mode_laws, supervisor, fdim)
    plant = scenario_plant(s, robot, tuning)
    interaction = InteractionJacobian(robot.model, robot.frame_id, fdim)
    return Experiment(s, robot, controller, plant, interaction, force, laws.gains)


def human_force(s: Scenario, forces: list[Signal | None]) -> tuple[int, Signal]:
    """The dimension of ``f_h`` (3: a force, 6: a wrench) and ``f_h(t)`` over the whole
    timeline, from each segment's force (``None``: zero).

    Raises:
        ConfigError: the segments mix forces and wrenches.
    """
    dims = {f.dim for f in forces if f is not None}
    if len(dims) > 1:
        raise ConfigError(
            f"forces mix 3-D forces and 6-D wrenches ({sorted(dims)}); use one kind", "timeline"
        )
    fdim = dims.pop() if dims else 3
    pieces = [Constant(np.zeros(fdim)) if f is None else f for f in forces]
    return fdim, Piecewise([seg.start for seg in s.timeline[1:]], pieces)


def scenario_supervisor(s: Scenario, n_laws: int, tuning: Tuning) -> SupervisorBase:
    """The timeline's supervisor, or the intention supervisor; either forces the stop (the last
    of ``n_laws`` laws; the intention's AIM law is the one before it) when ``‖f_h‖ ≥ R``."""
    sup = s.supervisor
    starts = [seg.start for seg in s.timeline]
    R = stop_threshold(s, tuning)
    if sup.type != "intention":
        return Supervisor(
            starts,
            R,
            stop=n_laws - 1,
            is_stop=[seg.mode == "ssm" for seg in s.timeline],
            release_after=sup.release_after,
        )
    assert sup.engage is not None and sup.release is not None
    if not sup.engage < R:
        raise ConfigError(f"engage {sup.engage:g} N must be below R = {R:g} N", "supervisor.engage")
    return IntentionSupervisor(
        starts,
        aim=n_laws - 2,
        engage=sup.engage,
        release=sup.release,
        dwell_engage=DEFAULT_DWELL_ENGAGE if sup.dwell_engage is None else sup.dwell_engage,
        dwell_release=DEFAULT_DWELL_RELEASE if sup.dwell_release is None else sup.dwell_release,
        R=R,
        stop=n_laws - 1,
        release_after=sup.release_after,
    )


def scenario_controller(
    s: Scenario,
    robot: Robot,
    tuning: Tuning,
    laws: list[ModeLaw],
    supervisor: SupervisorBase,
    fdim: int,
) -> MultiModalController:
    """The paper's controller (``ftic``, or ``sta``: with ``l2 = l4 = 0``) or a baseline
    (``controller.type``), in the same mode machinery; every law with ϕ (and the force ramp)
    at its switches unless ``phi: off``."""
    c, dt = s.controller, s.sim.dt
    angles = AngleMap(robot.continuous, robot.q_index)
    common: dict[str, Any] = {
        "angles": None if angles.is_identity else angles,
        "effort_limit": robot.effort_limit if s.limits.effort == "clamp" else None,
        "friction": tuning.friction(c.friction_compensation, dt),
        "implicit_friction": c.friction_compensation == "implicit",
        "admittance_components": _admittance_components(c, robot.nv, fdim),
    }
    continuity = Continuity(
        c.phi.k1, c.phi.k2, robot.nv, enabled=c.phi.enabled, settle=c.phi.settle
    )
    if c.type in BASELINE_LAWS:
        b = c.baseline
        return BaselineController(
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
            sigma=b.sigma,
            learn_friction=b.friction,
            continuity=continuity,
            force_ramp=c.phi.force_ramp,
            stop_settle=c.ssm.settle,
            **common,
        )
    return MultiModalController(
        robot.nominal,
        laws,
        continuity,
        supervisor,
        dt,
        absorb=c.phi.absorb,
        handover=[Mode[m.upper()] for m in MODES if getattr(c, m).handover == "integral"],
        force_ramp=c.phi.force_ramp,
        stop_settle=c.ssm.settle,
        **common,
    )


def scenario_plant(s: Scenario, robot: Robot, tuning: Tuning) -> Plant:
    """The true arm at the initial state (``initial.q``: the home unless given), on the
    scenario's integrator (``auto``: :func:`~ftic.sim.plant.choose_integrator`)."""
    names = robot.joint_names
    q0 = (
        tuning.scale.home
        if s.initial.q is None or s.initial.q == "home"
        else per_joint(s.initial.q, names, "initial.q")
    )
    v0 = np.zeros(robot.nv) if s.initial.v is None else per_joint(s.initial.v, names, "initial.v")
    check_position(q0, robot, "initial.q", "the initial position", 0.0, s.limits.position)
    q0 = robot.to_configuration(q0)
    check_mass_matrices(robot, q0)
    integrator = choose_integrator(robot, q0, s.sim.dt, s.sim.substeps, s.sim.integrator)
    return Plant(robot, integrator, s.sim.substeps, q0, v0)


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
