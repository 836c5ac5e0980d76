"""Scenario files: a strict YAML schema, validated once, with clear errors.

A scenario names the robot and its nominal model, the controller's gains per mode, the ϕ gains,
the safety threshold ``R``, a timeline of segments (mode, start, end, reference, human force), the
initial state and the simulation settings. See ``configs/paper_two_link.yaml`` and the README.

Loading is two-phase: :func:`load_scenario` checks the structure (unknown keys, types, signs,
timeline contiguity) without the robot; :mod:`ftic.sim.builder` then checks what depends on the
robot (per-joint sizes, joint names, frames). Every error is a :class:`~ftic.errors.ConfigError`
whose message starts with the dotted path of the bad key.

YAML is read with libyaml's safe loader (where available) that also rejects duplicate keys,
anchors and aliases (an alias bomb expands a few hundred bytes into gigabytes); Python tags are
refused, files are capped at :data:`MAX_FILE_BYTES`, nesting at :data:`MAX_DEPTH`. Values are
strict: a boolean or a string is never a number (an integer is a float). Work is bounded: a run's
estimated cost (:func:`estimated_work`) must stay under ``sim.max_work``.
"""

from __future__ import annotations

import copy
import json
import math
import re
import unicodedata
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from ftic.errors import ConfigError
from ftic.files import FileError, brief, read_text
from ftic.resources import scenario_path
from ftic.scenario.specs import MAX_DEPTH, dotted, parse_signal, signal_terms

MODES = ("aim", "pim", "ssm")
#: Most control ticks a run may have (its log is kept in memory: ~1 GB for a 7-DOF arm).
MAX_TICKS = 5_000_000
#: Largest scenario file [bytes]; scenarios are a few kB.
MAX_FILE_BYTES = 1_000_000
#: Most segments in a timeline.
MAX_SEGMENTS = 1_000
#: Default cap on :func:`estimated_work` (a few minutes of CPU); ``sim.max_work`` raises it.
DEFAULT_MAX_WORK = 2_000_000
#: Longest scenario name [characters].
MAX_NAME = 100

# Values that may be a scalar, a per-joint list, or a mapping {joint name: value}.
PerJoint = float | list[float] | dict[str, float]


class _Strict(BaseModel):
    # strict: a bool or a str is never a number ("2", true); an int still is a float.
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


Seed = Annotated[int, Field(ge=0, le=2**64 - 1)]


# A perturbation factor: one positive number, or {link name: positive number}.
_Factor = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Scale = _Factor | dict[str, _Factor]


class PerturbationSpec(_Strict):
    """Nominal model = true model with scaled inertial parameters (see ``Perturbation``)."""

    mass_scale: Scale = 1.0
    com_scale: Scale = 1.0
    inertia_scale: Scale = 1.0
    random: float = Field(0.0, ge=0, lt=1)
    seed: Seed | None = None


class NominalSpec(_Strict):
    """Exactly one of ``urdf`` (a second model) or ``perturbation``; neither: exact model."""

    urdf: str | None = None
    perturbation: PerturbationSpec | None = None
    urdf_absolute: str | None = None  # see RobotSpec


class RobotSpec(_Strict):
    """The arm. ``locked_joints`` left out: the catalogue's default locks (gripper, mimic)."""

    urdf: str
    nominal: NominalSpec = NominalSpec()
    interaction_frame: str | None = None
    locked_joints: dict[str, float] | None = None
    fixed_base: bool = False  # weld a floating-base robot to the world, knowingly
    balance_inertia: bool = False  # MuJoCo's balanceinertia: mean moments where I1 + I2 < I3
    package_dirs: list[str] = []  # more folders for package:// meshes (beside ROS_PACKAGE_PATH)
    # where a relative urdf was when the run was written: used when it is not found (a run
    # folder moved to another depth)
    urdf_absolute: str | None = None


class STASpec(_Strict):
    """Gains of the modified super-twisting term, eqs. (13)–(15); scalars or per joint.
    ``handover``: on entry to this mode the integral ``z`` starts from the last law's
    (``integral``, :mod:`ftic.control.multimodal`) or at 0 (``none``, the paper's law); by
    default ``integral`` for the stop only."""

    l1: PerJoint = 3.0
    l2: PerJoint = 5.0
    l3: PerJoint = 8.0
    l4: PerJoint = 4.0
    handover: Literal["integral", "none"] = "none"


class AIMSpec(STASpec):
    """Active interaction mode: ``k_a1`` and the desired impedance of eq. (6)."""

    k: PerJoint = 2.0
    M_d: PerJoint | list[list[float]] = 1.0
    B_d: PerJoint | list[list[float]] = 8.0
    K_d: PerJoint | list[list[float]] = 16.0


class PIMSpec(STASpec):
    k: PerJoint = 2.0


class SSMSpec(STASpec):
    """The stop, eq. (15). With ``posture`` (Remark 2), the stop drives the arm to that posture
    (angles per joint, or ``home``) and holds it, tracking it with ``r = ė + k·e`` (gain ``k``);
    without it the arm stops where it is (``r = q̇``)."""

    posture: PerJoint | Literal["home"] | None = None
    k: PerJoint = 2.0
    handover: Literal["integral", "none"] = "integral"
    #: the longest ϕ transition on entry to the stop [s] (a larger k1 where it would last
    #: longer, :mod:`ftic.control.continuity`); ``None``: as at any switch, the paper's law
    settle: float | None = Field(None, gt=0, allow_inf_nan=False)


class SupervisorSpec(_Strict):
    """How the mode is chosen. ``timeline`` (default): the timeline's segments. ``intention``:
    the timeline is the task (its ``pim`` segments); AIM is entered when ``‖f_h‖ > engage`` for
    ``dwell_engage`` seconds and left, back to the task, when ``‖f_h‖ < release`` for
    ``dwell_release`` seconds (``release < engage``: hysteresis). AIM's desired trajectory
    ``q_d`` is ``aim_reference`` (a signal), by default the task's reference. Either way
    ``‖f_h‖ ≥ R`` forces and latches the stop; ``release_after`` (off by default) releases a
    latched stop that many seconds after it latched."""

    type: Literal["timeline", "intention"] = "timeline"
    engage: float | None = Field(None, gt=0, allow_inf_nan=False)
    release: float | None = Field(None, gt=0, allow_inf_nan=False)
    dwell_engage: float | None = Field(None, ge=0, allow_inf_nan=False)
    dwell_release: float | None = Field(None, ge=0, allow_inf_nan=False)
    aim_reference: Any = None
    release_after: float | None = Field(None, gt=0, allow_inf_nan=False)


class PhiSpec(_Strict):
    """Gains of the continuity term, eq. (17). The paper gives none; see the README.
    ``phi: off`` (or ``enabled: false``) is the ablation of Fig. 6: the paper's law without ϕ.
    ``absorb``: what ϕ takes over at a switch, the whole ``command`` (the joint torque is
    continuous) or only its ``feedback`` part (the ``−τ_h`` feed-through follows the force; the
    net torque on the arm is continuous). ``force_ramp`` [s]: with ``absorb: command``, the
    force's jump at a switch is carried on a linear ramp this long instead of in ϕ; ``0``: in ϕ,
    the paper's law (:mod:`ftic.control.multimodal`)."""

    k1: float = Field(5.0, gt=0, allow_inf_nan=False)
    k2: float = Field(5.0, gt=0, allow_inf_nan=False)
    enabled: bool = True
    absorb: Literal["command", "feedback"] = "command"
    #: the longest transition [s]: a larger k1 for a switch whose ϕ would take longer
    #: (:mod:`ftic.control.continuity`); ``None``: k1 always, the paper's law
    settle: float | None = Field(None, gt=0, allow_inf_nan=False)
    force_ramp: float = Field(0.01, ge=0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _ramp_needs_command(self) -> PhiSpec:
        if self.absorb == "feedback" and "force_ramp" in self.model_fields_set and self.force_ramp:
            raise ValueError(
                "force_ramp: absorb: feedback passes the force's jump at once, there is nothing "
                "to ramp; set force_ramp: 0 or absorb: command"
            )
        return self


class BaselineSpec(_Strict):
    """Gains of the baseline laws (``controller.type`` other than ``ftic``, ``sta``), in
    acceleration units (multiplied by the nominal ``M0(q)``); see ``docs/controllers.md``.
    ``lam`` left out: each tracking mode's own ``k``."""

    kp: float = Field(100.0, gt=0, allow_inf_nan=False)
    kd: float = Field(20.0, gt=0, allow_inf_nan=False)
    ks: float = Field(30.0, gt=0, allow_inf_nan=False)
    width: float = Field(0.2, gt=0, allow_inf_nan=False)
    lam: float | None = Field(None, gt=0, allow_inf_nan=False)
    gamma: float = Field(1.0, ge=0, allow_inf_nan=False)
    #: ``adaptive``: σ-modification, ``dθ̂/dt = Γ(Yᵀs − σ(θ̂ − θ̂(0)))`` [1/s] (0: none)
    sigma: float = Field(0.0, ge=0, allow_inf_nan=False)
    #: ``adaptive``: the regressor also learns each joint's viscous friction (``F q̇_a``, from 0)
    friction: bool = False


#: ``controller.type``: the paper's law, or a baseline to compare it with.
CONTROLLER_TYPES = ("ftic", "adaptive", "ctc", "pd_gravity", "smc", "sta")


class ControllerSpec(_Strict):
    """Gains per mode. ``tuning: paper`` (default): gains left out are the paper's Section 4
    values. ``tuning: robot``: gains left out fit the robot: ``k = 4`` for AIM and PIM, and the
    integral gains ``l3, l4`` of every mode are the paper's times each joint's damping scale
    ``max(1, D_j (M0⁻¹)_jj / 10 s⁻¹)`` at home (see the README)."""

    type: Literal["ftic", "adaptive", "ctc", "pd_gravity", "smc", "sta"] = "ftic"
    R: Annotated[float, Field(gt=0)] | WeightSpec = 15.0  # .inf disables the forced stop
    convention: Literal["paper", "compliant"] = "paper"
    tuning: Literal["paper", "robot"] = "paper"
    # none: friction is part of the disturbance (the paper). urdf: the controller compensates
    # the URDF damping D_j q̇_j on the joints where one tick of it is stable
    # (dt·D_j·(M0⁻¹)_jj ≤ 0.5); elsewhere it stays unknown. implicit: it compensates
    # D_j (q̇_j + dt·a_j) on every joint, a the law's acceleration (stable at any damping).
    friction_compensation: Literal["none", "urdf", "implicit"] = "none"
    # What drives the admittance model (7). joint_torque (ours): τ_h = Jᵀ f_h, right for any arm.
    # force: the paper's literal (7), f_h itself; the components of f_h it takes
    # (admittance_components, indices into the force; default all) must number n.
    admittance_input: Literal["joint_torque", "force"] = "joint_torque"
    admittance_components: list[Annotated[int, Field(ge=0, le=5)]] | None = None
    phi: PhiSpec = PhiSpec()
    baseline: BaselineSpec = BaselineSpec()
    aim: AIMSpec = AIMSpec()
    pim: PIMSpec = PIMSpec()
    ssm: SSMSpec = SSMSpec()

    @field_validator("phi", mode="before")
    @classmethod
    def _phi_off(cls, v: Any) -> Any:
        """``phi: off`` (YAML reads it as ``false``) is ``phi: {enabled: false}``."""
        return {"enabled": False} if v is False or v == "off" else v


class SegmentSpec(_Strict):
    mode: Literal["aim", "pim", "ssm"]
    start: float
    end: float
    reference: Any = None
    force: Any = None


class InitialSpec(_Strict):
    """Initial state in angle coordinates; ``q`` left out or ``home``: the robot's home."""

    q: PerJoint | Literal["home"] | None = None
    v: PerJoint | None = None


class LimitsSpec(_Strict):
    """What the URDF's limits do: ``effort: clamp`` saturates the applied torque (with
    anti-windup); ``position: error`` refuses references that leave the position limits
    (``warn``: a warning)."""

    effort: Literal["clamp", "ignore"] = "clamp"
    position: Literal["error", "warn", "ignore"] = "error"


class WeightSpec(_Strict):
    """A force in units of the robot's weight ``m·g``."""

    weight: float = Field(gt=0, allow_inf_nan=False)


class SimSpec(_Strict):
    dt: float = Field(0.001, gt=0, allow_inf_nan=False)
    substeps: int = Field(1, ge=1, le=10_000)
    # auto: rk4 unless the URDF damping makes it unstable at this step, then implicit
    integrator: Literal["auto", "rk4", "euler", "implicit"] = "auto"
    duration: float | None = Field(None, gt=0, allow_inf_nan=False)
    max_work: float = Field(DEFAULT_MAX_WORK, gt=0, allow_inf_nan=False)


class Scenario(_Strict):
    """A validated scenario. ``base`` is the folder relative paths are relative to."""

    name: str = "scenario"
    description: str = ""
    seed: Seed = 0
    robot: RobotSpec
    controller: ControllerSpec = ControllerSpec()
    timeline: list[SegmentSpec] = Field(min_length=1)
    supervisor: SupervisorSpec = SupervisorSpec()
    initial: InitialSpec = InitialSpec()
    limits: LimitsSpec = LimitsSpec()
    sim: SimSpec = SimSpec()
    base: Path = Path(".")

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if (
            not v
            or len(v) > MAX_NAME
            or len(v.encode("utf-8", "surrogatepass")) > 2 * MAX_NAME
            or v in (".", "..")
            or any(
                c in "/\\" or unicodedata.category(c) in ("Cc", "Cs", "Cf", "Zl", "Zp") for c in v
            )
        ):
            raise ValueError(
                f"name {brief(v)} must be a plain file name (no slashes, no control characters, "
                f"at most {MAX_NAME} characters)"
            )
        return v

    @property
    def duration(self) -> float:
        return self.sim.duration if self.sim.duration is not None else self.timeline[-1].end

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario, as plain data (paths made absolute)."""
        d = self.model_dump(mode="json", exclude={"base"})
        d["robot"]["urdf"] = _absolute(self.robot.urdf, self.base)
        if self.robot.nominal.urdf is not None:
            d["robot"]["nominal"]["urdf"] = _absolute(self.robot.nominal.urdf, self.base)
        d["robot"]["package_dirs"] = [str(self.base / p) for p in self.robot.package_dirs]
        d["sim"]["duration"] = self.duration
        _absolute_files(d["timeline"], self.base)
        d["supervisor"] = {k: v for k, v in d["supervisor"].items() if v is not None}
        _absolute_files(d["supervisor"], self.base)
        return d


def _absolute_files(node: Any, base: Path) -> None:
    """Make the paths of ``file`` signals in ``node`` (plain data) absolute, in place."""
    if isinstance(node, list):
        for item in node:
            _absolute_files(item, base)
    elif isinstance(node, dict):
        body = node.get("file")
        if isinstance(body, dict) and isinstance(body.get("path"), str):
            body["path"] = _absolute(body["path"], base)
        for value in node.values():
            _absolute_files(value, base)


def _absolute(path: str, base: Path) -> str:
    p = Path(path)
    candidate = p if p.is_absolute() else base / p
    return str(candidate.resolve()) if candidate.exists() else path  # an example-robot-data name


# --------------------------------------------------------------------------- YAML


_SafeLoader: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml where available


class _StrictLoader(_SafeLoader):
    """A safe loader that refuses duplicate keys (anchors and aliases are refused before it)."""


def _mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        line = key_node.start_mark.line + 1
        try:
            hash(key)
        except TypeError:
            kind = type(key).__name__
            raise ConfigError(f"a key must be a plain value, got a {kind} at line {line}") from None
        if key in seen:
            raise ConfigError(f"duplicate key {brief(key)} at line {line}")
        seen[key] = loader.construct_object(value_node, deep=deep)
    return seen


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
# YAML 1.1 reads ``1e-3`` as a string (it wants ``1.0e-3``); read it as the number users mean.
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _check_events(text: str) -> None:
    """Refuse anchors, aliases and deep nesting before anything is built (one flat pass)."""
    depth = 0
    for event in yaml.parse(text, Loader=_StrictLoader):
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            line = event.start_mark.line + 1 if event.start_mark else 0
            raise ConfigError(
                f"line {line}: YAML anchors and aliases (&name, *name) are not allowed in "
                "scenarios; write the values out"
            )
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                line = event.start_mark.line + 1 if event.start_mark else 0
                raise ConfigError(f"line {line}: nested deeper than {MAX_DEPTH} levels")
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def parse_yaml(text: str, where: str) -> Any:
    """Parse YAML text strictly (see the module docstring); errors are prefixed with ``where``."""
    try:
        _check_events(text)
        return yaml.load(text, Loader=_StrictLoader)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark
        at = f" at line {mark.line + 1}" if mark else ""
        raise ConfigError(
            f"{where}{at}: {str(exc.problem)[:200]} (only plain YAML data is allowed)"
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{where}{at}: invalid YAML: {problem}") from None
    except (ValueError, OverflowError, RecursionError) as exc:  # int-string limit, deep values
        raise ConfigError(f"{where}: a value cannot be read: {brief(str(exc))}") from None


def read_yaml(path: Path) -> Any:
    """Parse a YAML scenario file safely: a regular file of at most :data:`MAX_FILE_BYTES`."""
    try:
        text = read_text(path, MAX_FILE_BYTES, "scenario file")
    except FileError as exc:
        raise ConfigError(str(exc)) from None
    return parse_yaml(text, path.name)


# --------------------------------------------------------------------------- overrides


def robot_overrides(robot: str | None) -> list[str]:
    """``ftic run --robot X`` as overrides: the arm, and its defaults for what was the old arm's."""
    if robot is None:
        return []
    try:
        # a path on the command line is relative to here (a missing one too: its error then
        # names the path the user meant)
        if Path(robot).is_file() or "/" in robot or robot.lower().endswith((".urdf", ".xml")):
            robot = str(Path(robot).resolve())
    except (OSError, ValueError):
        pass
    return [
        f"robot.urdf={json.dumps(robot)}",
        "robot.interaction_frame=null",
        "robot.locked_joints=null",
    ]


def apply_override(data: dict[str, Any], assignment: str) -> None:
    """Apply ``key.path=value`` to the raw scenario data (``value`` parsed as YAML).

    List items are addressed by index: ``timeline.0.end=9``.
    """
    where = f"--set {brief(assignment)}"
    if "=" not in assignment:
        raise ConfigError(f"{where}: expected key.path=value")
    key, _, raw = assignment.partition("=")
    parts = key.strip().split(".")
    if not all(parts):
        raise ConfigError(f"{where}: empty key in {brief(key)}")
    key = brief(key)[1:-1] if len(key) > 80 else key
    try:
        _check_events(raw)
        value = yaml.load(raw, Loader=_StrictLoader)
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{where}: value is not valid YAML ({problem})") from None
    except ConfigError as exc:  # a duplicate or unhashable key, an alias in the value
        raise ConfigError(f"{where}: {exc}") from None
    except (ValueError, OverflowError, RecursionError) as exc:
        raise ConfigError(f"{where}: the value cannot be read: {brief(str(exc))}") from None
    node: Any = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        here = ".".join(parts[: i + 1])
        if isinstance(node, list):
            if not (part.isascii() and part.isdigit()) or int(part) >= len(node):
                raise ConfigError(
                    f"--set {key}: {here!r} is not an index of a list of {len(node)} items"
                )
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            raise ConfigError(f"--set {key}: {'.'.join(parts[:i])!r} is a value, not a section")


# --------------------------------------------------------------------------- validation


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The schema class that holds the key at ``loc`` (to list valid keys)."""
    cls: Any = Scenario
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = cls.model_fields.get(part)
        if field is None:
            return None
        ann = field.annotation
        args = getattr(ann, "__args__", ())
        cands = [a for a in (ann, *args) if isinstance(a, type) and issubclass(a, BaseModel)]
        if not cands:
            return None
        cls = cands[0]
    return cls if isinstance(cls, type) and issubclass(cls, BaseModel) else None


_BRANCH_NAMES = ("float", "int", "str", "bool", "dict", "list")


def _is_branch(part: Any) -> bool:
    """Union branch names that pydantic puts in locations ('list[float]', 'constrained-float')."""
    return isinstance(part, str) and (
        "[" in part or part in _BRANCH_NAMES or part.startswith(("function-", "constrained-"))
    )


def _first_error(exc: ValidationError) -> ConfigError:
    # Of the errors of the first bad key, the deepest is the most specific (for a union, the
    # branch that got furthest: {link2: -1} fails inside the mapping, not as "not a number").
    errors = exc.errors()
    first = errors[0]["loc"][:1]
    err = max((e for e in errors if e["loc"][:1] == first), key=lambda e: len(e["loc"]))
    # a top-level key is a key even when it is called "str" or "list"; branches come deeper
    loc = (*err["loc"][:1], *(p for p in err["loc"][1:] if not _is_branch(p)))
    path = dotted(loc)
    kind = err["type"]
    if kind == "extra_forbidden":
        cls = _model_at(loc)
        valid = ", ".join(f for f in cls.model_fields if f != "base") if cls else "?"
        return ConfigError(f"unknown key {brief(loc[-1])}; valid keys here: {valid}", path)
    if kind == "missing":
        return ConfigError("required key is missing", path)
    if kind == "literal_error":
        expected = err.get("ctx", {}).get("expected", "")
        return ConfigError(f"got {brief(err['input'])}, expected one of {expected}", path)
    return ConfigError(f"{err['msg']} (got {brief(err['input'])})", path)


def _check_timeline(s: Scenario) -> None:
    tl = s.timeline
    if abs(tl[0].start) > 1e-12:
        raise ConfigError(
            f"the first segment must start at 0, got {tl[0].start}", "timeline.0.start"
        )
    for i, seg in enumerate(tl):
        if not (math.isfinite(seg.start) and math.isfinite(seg.end)) or seg.end <= seg.start:
            raise ConfigError(
                f"end {seg.end} must be finite and after start {seg.start}", f"timeline.{i}.end"
            )
        if i and abs(seg.start - tl[i - 1].end) > 1e-9:
            what = "overlaps" if seg.start < tl[i - 1].end else "leaves a gap after"
            raise ConfigError(
                f"start {seg.start} {what} the previous segment, which ends at {tl[i - 1].end}; "
                "segments must be contiguous",
                f"timeline.{i}.start",
            )
        if seg.mode == "ssm" and seg.reference is not None:
            raise ConfigError("an ssm segment takes no reference", f"timeline.{i}.reference")
        if seg.mode != "ssm" and seg.reference is None:
            raise ConfigError(f"an {seg.mode} segment needs a reference", f"timeline.{i}.reference")
    if s.sim.duration is not None and s.sim.duration > tl[-1].end + 1e-12:
        raise ConfigError(
            f"duration {s.sim.duration} runs past the timeline's end {tl[-1].end}", "sim.duration"
        )
    if s.sim.dt > s.duration:
        raise ConfigError(f"dt {s.sim.dt} is longer than the run ({s.duration} s)", "sim.dt")
    ticks = s.duration / s.sim.dt
    if ticks > MAX_TICKS:
        raise ConfigError(
            f"dt {s.sim.dt} gives {ticks:.3g} control ticks over {s.duration} s, more than the "
            f"{MAX_TICKS:,} a run may log; lengthen dt or shorten the run",
            "sim.dt",
        )
    nominal = s.robot.nominal
    if nominal.urdf is not None and nominal.perturbation is not None:
        raise ConfigError("give either urdf or perturbation, not both", "robot.nominal")
    _check_supervisor(s)


_INTENTION_KEYS = ("engage", "release", "dwell_engage", "dwell_release", "aim_reference")
#: Dwell times [s] of the intention supervisor when the scenario leaves them out.
DEFAULT_DWELL_ENGAGE, DEFAULT_DWELL_RELEASE = 0.1, 0.3


def _check_supervisor(s: Scenario) -> None:
    sup = s.supervisor
    if sup.type == "timeline":
        for key in _INTENTION_KEYS:
            if getattr(sup, key) is not None:
                raise ConfigError(
                    f"{key} is a setting of the intention supervisor; add type: intention",
                    f"supervisor.{key}",
                )
        return
    for key in ("engage", "release"):
        if getattr(sup, key) is None:
            raise ConfigError(
                "required key is missing (the intention supervisor's threshold on ‖f_h‖ [N])",
                f"supervisor.{key}",
            )
    assert sup.engage is not None and sup.release is not None
    if not sup.release < sup.engage:
        raise ConfigError(
            f"release {sup.release:g} N must be below engage {sup.engage:g} N (hysteresis)",
            "supervisor.release",
        )
    R = s.controller.R
    if isinstance(R, float) and not sup.engage < R:
        raise ConfigError(
            f"engage {sup.engage:g} N must be below R = {R:g} N, or AIM is never entered before "
            "the stop",
            "supervisor.engage",
        )
    for i, seg in enumerate(s.timeline):
        if seg.mode != "pim":
            raise ConfigError(
                f"with supervisor type intention the timeline is the task: pim segments only, "
                f"got {seg.mode} (AIM comes from the force, the stop from R)",
                f"timeline.{i}.mode",
            )


def _recorded_urdf(spec: dict[str, Any], base: Path) -> dict[str, Any]:
    """``robot`` (or ``robot.nominal``) with ``urdf`` replaced by ``urdf_absolute`` where the
    relative ``urdf`` is not found under ``base`` and ``urdf_absolute`` is a file: a run folder
    whose ``scenario.yaml`` was moved to another depth than its robot files."""
    urdf, recorded = spec.get("urdf"), spec.get("urdf_absolute")
    if not (isinstance(urdf, str) and isinstance(recorded, str)) or Path(urdf).is_absolute():
        return spec
    try:
        moved = not (base / urdf).exists() and Path(recorded).is_file()
    except (OSError, ValueError):
        return spec
    return {**spec, "urdf": recorded} if moved else spec


def validate(data: Any, base: Path = Path(".")) -> Scenario:
    """Validate raw scenario data (a dict from YAML) into a :class:`Scenario`."""
    if not isinstance(data, dict):
        raise ConfigError(f"a scenario is a mapping of keys, got {type(data).__name__}")
    if "base" in data:
        raise ConfigError("unknown key 'base'", "base")
    timeline = data.get("timeline")
    if isinstance(timeline, list) and len(timeline) > MAX_SEGMENTS:
        raise ConfigError(
            f"{len(timeline):,} segments, more than the {MAX_SEGMENTS:,} a timeline may have",
            "timeline",
        )
    robot = data.get("robot")
    if isinstance(robot, dict):
        data = {**data, "robot": _recorded_urdf(robot, base)}
        if isinstance(robot.get("nominal"), dict):
            data["robot"]["nominal"] = _recorded_urdf(robot["nominal"], base)
    try:
        s = Scenario.model_validate({**data, "base": base})
    except ValidationError as exc:
        raise _first_error(exc) from None
    _check_timeline(s)
    terms = {"reference": 0, "force": 0}
    for i, seg in enumerate(s.timeline):  # parse signals now: structure errors surface early
        for what in terms:
            spec = getattr(seg, what)
            if spec is not None:
                path = f"timeline.{i}.{what}"
                terms[what] = max(terms[what], signal_terms(spec, path))
                parse_signal(spec, path, base=base)
    if s.supervisor.aim_reference is not None:
        path = "supervisor.aim_reference"
        terms["reference"] += signal_terms(s.supervisor.aim_reference, path)
        parse_signal(s.supervisor.aim_reference, path, base=base)
    _check_work(s, terms["reference"] + terms["force"])
    return s


def estimated_work(s: Scenario, signal_terms: int) -> float:
    """A run's cost in units of one plant integration step (≈ one tick of the paper's arm).

    ``ticks × (substeps + signal_terms / 8)``: each tick integrates ``substeps`` steps and
    evaluates the active reference and force, whose ``signal_terms`` terms cost about an eighth
    of a step each.
    """
    ticks = s.duration / s.sim.dt
    return ticks * (s.sim.substeps + signal_terms / 8)


def _check_work(s: Scenario, signal_terms: int) -> None:
    work = estimated_work(s, signal_terms)
    if work > s.sim.max_work:
        raise ConfigError(
            f"this run would cost about {work:.3g} integration steps ({s.duration:g} s at "
            f"dt {s.sim.dt:g} with {s.sim.substeps} substeps and {signal_terms} signal terms), "
            f"more than sim.max_work = {s.sim.max_work:.3g}; lengthen dt, use fewer substeps "
            "or raise sim.max_work if you mean it",
            "sim.max_work",
        )


def load_scenario(
    path: str | Path | Mapping[str, Any], overrides: list[str] | None = None
) -> Scenario:
    """Read, override and validate a scenario file.

    Args:
        path: the YAML file, or the name of a shipped scenario (``"paper_two_link"``; see
            :func:`ftic.resources.shipped_configs` and ``ftic list``), as on the command line;
            or the scenario itself as a dict, as the YAML would read (relative paths in it are
            relative to the working directory; the dict is not changed).
        overrides: ``key.path=value`` assignments applied before validation.
    """

    if isinstance(path, Mapping):
        data: Any = copy.deepcopy(dict(path))
        base = Path.cwd()
    else:
        try:
            path = scenario_path(path)
        except FileNotFoundError as exc:
            raise ConfigError(str(exc)) from None
        data = read_yaml(path)
        base = path.resolve().parent
    if data is None:
        data = {}
    for assignment in overrides or []:
        if not isinstance(data, dict):
            break
        apply_override(data, assignment)
    return validate(data, base=base)
