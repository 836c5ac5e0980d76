"""The mode laws a scenario asks for: one per timeline segment, the intention supervisor's AIM
law, and the force-triggered stop; each with its gains as given, or fitted to the robot
(``controller.tuning: robot``, :mod:`ftic.sim.tuning`).

:class:`ScenarioLaws` builds them and records, in :attr:`ScenarioLaws.gains`, every gain it
used (per mode, per joint), which ``scenario.yaml`` writes back.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ftic.control.admittance import SIGN, AdmittanceModel
from ftic.control.modes import (
    ActiveInteraction,
    ModeLaw,
    PassiveTracking,
    PostureStop,
    SafetyStop,
)
from ftic.control.super_twisting import SuperTwisting
from ftic.robot.model import Robot
from ftic.scenario.schema import Scenario, STASpec
from ftic.scenario.signals import Piecewise, Signal
from ftic.scenario.specs import per_joint, sized_signal
from ftic.sim.checks import check_finite, check_position
from ftic.sim.tuning import Tuning, check_push_held, damped_l2, stop_threshold


def scenario_gain(spec: Any, name: str, default: Any, names: list[str], path: str) -> np.ndarray:
    """A gain as given in the scenario, else ``default`` (a scalar or per-joint array)."""
    value = getattr(spec, name) if name in spec.model_fields_set or default is None else default
    if isinstance(value, np.ndarray):
        return value
    return per_joint(value, names, f"{path}.{name}", positive=True)


def scenario_sta(
    spec: STASpec,
    names: list[str],
    path: str,
    scale: np.ndarray | None,
    gains: dict,
    scale_l4: np.ndarray | None = None,
    standard: bool = False,
    input_gain: np.ndarray | None = None,
    damping: np.ndarray | float = 0.0,
    scale_l1: np.ndarray | None = None,
) -> SuperTwisting:
    """The STA term of a mode; with ``scale`` (``tuning: robot``) the integral gain ``l3`` not
    given in the scenario is the paper's times ``scale`` (the relay scale), ``l4`` the paper's
    times ``scale_l4`` and ``l1`` the paper's times ``√scale_l1``. ``None``: the paper's gain.
    ``standard``: the standard super-twisting algorithm, ``l2 = l4 = 0``
    (``controller.type: sta``). With ``input_gain`` (``tuning: robot``), an ``l2`` not given
    is at least :func:`~ftic.sim.tuning.damped_l2` of the mode's ``l4`` and the joint's
    ``damping`` (the damping rule)."""
    defaults: dict[str, Any] = {"l1": None, "l2": None, "l3": None, "l4": None}
    if scale is not None:
        defaults["l3"] = 8.0 * scale
    if scale_l4 is not None:
        defaults["l4"] = 4.0 * scale_l4
    if scale_l1 is not None:
        defaults["l1"] = 3.0 * np.sqrt(scale_l1)
    values = {g: scenario_gain(spec, g, d, names, path) for g, d in defaults.items()}
    if input_gain is not None and "l2" not in spec.model_fields_set:
        values["l2"] = np.maximum(values["l2"], damped_l2(values["l4"], input_gain, damping))
    if standard:  # controller.type: sta, the standard super-twisting algorithm
        values["l2"], values["l4"] = np.zeros(len(names)), np.zeros(len(names))
    gains.setdefault(path.rsplit(".", 1)[1], {}).update(values)
    return SuperTwisting(values["l1"], values["l2"], values["l3"], values["l4"], n=len(names))


class ScenarioLaws:
    """The laws of one scenario on one robot, built in the order of the timeline.

    Args:
        s: the validated scenario.
        robot: its robot.
        tuning: the robot-relative tuning (:func:`ftic.sim.tuning.robot_tuning`).
    """

    def __init__(self, s: Scenario, robot: Robot, tuning: Tuning) -> None:
        self.s, self.robot, self.tuning = s, robot, tuning
        self.names = robot.joint_names
        #: every gain used, per mode (``aim``, ``pim``, ``ssm``), as per-joint arrays
        self.gains: dict[str, dict[str, np.ndarray]] = {}
        self.standard = s.controller.type == "sta"
        self.posture = self._posture()
        self.impedance = tuning.impedance(s.controller.aim, self.gains)

    def _posture(self) -> np.ndarray | None:
        """Remark 2: the stop drives the arm to this posture (angles) and holds it; ``None``:
        the stop holds the arm where it is."""
        c, names = self.s.controller, self.names
        if c.ssm.posture is None:
            return None
        posture = (
            self.tuning.scale.home
            if c.ssm.posture == "home"
            else per_joint(c.ssm.posture, names, "controller.ssm.posture")
        )
        check_position(
            posture,
            self.robot,
            "controller.ssm.posture",
            "the stop posture",
            0.0,
            self.s.limits.position,
        )
        self.gains.setdefault("ssm", {})["k"] = per_joint(c.ssm.k, names, "controller.ssm.k", True)
        return posture

    def reference(self, spec: Any, path: str, start: float, end: float) -> Signal:
        """A position reference, checked finite and within the limits over ``[start, end)``."""
        s = self.s
        ref = sized_signal(spec, self.robot.nv, path, "the reference", self.tuning.scale, s.base)
        limits = (self.robot, s.limits.position)
        check_finite(ref, start, end, s.sim.dt, path, "the reference", limits)
        return ref

    def tracking_gains(self, spec: Any, mode: str) -> tuple[np.ndarray, SuperTwisting]:
        """A tracking mode's sliding-surface gain ``k`` and STA term, eqs. (13)–(14)."""
        t = self.tuning
        k = scenario_gain(spec, "k", t.k_default, self.names, f"controller.{mode}")
        self.gains.setdefault(mode, {})["k"] = k
        sta = scenario_sta(
            spec,
            self.names,
            f"controller.{mode}",
            t.relay_j,
            self.gains,
            t.scale_j,
            self.standard,
            t.input_gain_j,
            t.damping_j,
            t.light_j,
        )
        return k, sta

    def active(self, q_d: Signal, k: np.ndarray, sta: SuperTwisting) -> ModeLaw:
        """An AIM law, eqs. (7), (13), with the scenario's impedance (or the robot's)."""
        M_d, B_d, K_d = self.impedance
        dt, t = self.s.sim.dt, self.tuning
        adm = AdmittanceModel(M_d, B_d, K_d, dt, self.s.controller.convention)
        return ActiveInteraction(q_d, adm, k, sta, dt, bounds=t.walls, bend=0.15 * t.scale.span)

    def stop(self) -> ModeLaw:
        """The SSM law: a stop where the arm is, eq. (15), or at the posture (Remark 2); the
        paper's gains, ``l4`` scaled by the damping (:data:`~ftic.sim.tuning.STOP_RATE_REF`)."""
        c, dt = self.s.controller, self.s.sim.dt
        sta = scenario_sta(
            c.ssm,
            self.names,
            "controller.ssm",
            None,
            self.gains,
            self.tuning.stop_l4,
            self.standard,
            self.tuning.input_gain_j,
            self.tuning.damping_j,
        )
        if self.posture is None:
            return SafetyStop(sta, dt)
        return PostureStop(self.posture, self.gains["ssm"]["k"], sta, dt)

    def segment(self, i: int) -> tuple[ModeLaw, Signal | None]:
        """Segment ``i``'s law, and its human force (``None``: none given)."""
        s = self.s
        seg, path = s.timeline[i], f"timeline.{i}"
        end = min(seg.end, s.duration)
        if seg.mode == "ssm":
            law = self.stop()
        else:
            spec = s.controller.aim if seg.mode == "aim" else s.controller.pim
            ref = self.reference(seg.reference, f"{path}.reference", seg.start, end)
            k, sta = self.tracking_gains(spec, seg.mode)
            law = (
                self.active(ref, k, sta)
                if seg.mode == "aim"
                else PassiveTracking(ref, k, sta, s.sim.dt)
            )
        force = None
        if seg.force is not None:
            where = f"{path}.force"
            force = sized_signal(seg.force, (3, 6), where, "the force", self.tuning.scale, s.base)
            check_finite(force, seg.start, end, s.sim.dt, where, "the force")
            if seg.mode == "aim" and self.tuning.fits_impedance(s.controller.aim):
                self.check_push(force, (seg.start, end), where)
        return law, force

    def check_push(self, force: Signal, span: tuple[float, float], where: str) -> None:
        """``tuning: robot``: refuse an AIM push the arm cannot follow at home
        (:func:`~ftic.sim.tuning.check_push_held`; ticks at or above the stop's ``R`` aside)."""
        s, t = self.s, self.tuning
        yield_sign = -SIGN[s.controller.convention]  # compliant: the arm yields with the push
        R = stop_threshold(s, t)
        check_push_held(t, force, self.impedance[0], yield_sign, span, s.sim.dt, where, R)

    def intention_aim(self, timeline: list[ModeLaw]) -> ModeLaw:
        """The AIM law the intention supervisor enters from the force: ``q_d`` is its own
        (``supervisor.aim_reference``), else the task's (the timeline's PIM references)."""
        s = self.s
        if s.supervisor.aim_reference is not None:
            where = "supervisor.aim_reference"
            q_d = self.reference(s.supervisor.aim_reference, where, 0.0, s.duration)
        else:
            task = [law.trajectory for law in timeline if isinstance(law, PassiveTracking)]
            starts = [seg.start for seg in s.timeline]
            q_d = task[0] if len(task) == 1 else Piecewise(starts[1:], task)
        t = self.tuning
        k = scenario_gain(s.controller.aim, "k", t.k_default, self.names, "controller.aim")
        self.gains.setdefault("aim", {})["k"] = k
        sta = scenario_sta(
            s.controller.aim,
            self.names,
            "controller.aim",
            t.relay_j,
            self.gains,
            t.scale_j,
            input_gain=t.input_gain_j,
            damping=t.damping_j,
            scale_l1=t.light_j,
        )
        return self.active(q_d, k, sta)
