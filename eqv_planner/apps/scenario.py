"""Scenario files: a typed schema loaded with Drake's yaml_load_typed (unknown keys are errors).

A file maps scenario names to scenarios; keys starting with "_" hold YAML anchors only (shared
parts, as in Drake's hardware_sim) and are not scenarios. Loading checks every value and raises
`ScenarioError` naming the file, the scenario, the field, the value and what is allowed.
"""


import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Dict, List, Mapping, Optional, Union

import numpy as np
import yaml
from pydrake.common.schema import Transform

from eqv_planner.apps.goals import GOALS, check_goal
from eqv_planner.config import load_config
from eqv_planner.decide.memory import MemoryConfig
from eqv_planner.decide.planner import PlannerConfig
from eqv_planner.perception.observation import CameraConfig
from eqv_planner.sim.follow_through import FollowThroughConfig
from eqv_planner.sim.objects.types import LIMIT_TOLERANCE, ObjectModel, ObjectSpec
from eqv_planner.sim.rollout import RolloutConfig
from eqv_planner.sim.scene import PhysicsConfig
from eqv_planner.types import PRIMITIVES, KindPriorConfig
from eqv_planner.validation import check_direction3, check_vector3, file_problem, is_real

if TYPE_CHECKING:  # torch loads with it (seconds): only a scenario with a prior needs it
    from eqv_planner.learning.part_kind import KindPrior


class ScenarioError(ValueError):
    """Bad scenario input; the message names file, scenario, field, value and what is allowed."""


@dataclass
class ObjectConfig:
    # Procedural family name (eqv_planner.sim.objects.FAMILIES); or leave empty and name a `file`.
    family: str = ""
    # An articulated object model file (URDF, SDFormat or MJCF) instead of a family; a relative
    # path is relative to the scenario file.
    file: str = ""
    # Seed of the family's generator: (family, seed, params) is the object's identity.
    seed: int = 0
    # Overrides of sampled parameters, by the family's parameter names.
    params: Dict[str, Union[float, str]] = field(default_factory=dict)
    # A model file only: where a joint is closed (joint name -> "lower", "upper" or a value in its
    # range), for joints where the inference from the geometry (eqv-planner inspect) is wrong.
    closed: Dict[str, Union[float, str]] = field(default_factory=dict)
    # A model file only: the direction of its base link's frame the object faces ("+x", "-y", ...)
    # and the one that is up; empty: inferred from the model (eqv-planner inspect shows how).
    front: str = ""
    up: str = ""


@dataclass
class InitialStateConfig:
    # where2act: Where2Act's rule (50 % all closed, else each joint closed or uniform in its
    # range; seeded by the scenario seed); closed: every joint at its lower limit. The q values below are
    # applied on top of either.
    mode: str = "where2act"
    # Joint name -> value [m] or [rad].
    q: Dict[str, float] = field(default_factory=dict)


@dataclass
class ActionConfig:
    # One of the six primitives.
    primitive: str = "pulling"
    # Frame of point / approach / closing: "object" (O) or "world" (W).
    frame: str = "object"
    # Interaction point [m] in `frame`. Leave empty to name a part instead.
    point: List[float] = field(default_factory=list)
    # Instead of a point: a part's link name (see the object's parts) and where on it.
    part: str = ""
    # With part: "handle" (the handle's grasp point; the panel centre if it has none) or "center"
    # (centre of the part's front face).
    at: str = "handle"
    # Approach direction z_G in `frame` (into the surface); default: into the front of the object.
    approach: List[float] = field(default_factory=lambda: [-1.0, 0.0, 0.0])
    # Finger-closing axis y_G hint in `frame` (orthogonalised against approach). Empty: across
    # the handle bar if there is one, else vertical.
    closing: List[float] = field(default_factory=list)


TASK_MODES = ("action", "primitive", "goal")
TASK_CAMERAS = ("fixed", "per_step")


# The flat form of the prior: task field -> its KindPriorConfig field.
FLAT_PRIOR_FIELDS = {"kind_prior": "power", "kind_prior_min_points": "min_points", "handle_prior": "handle_power"}


def refuse_flat_prior(task: Mapping) -> None:
    """Refuses `task` (a scenario's task as read from YAML) where it gives the part-kind prior in
    the flat form (task.kind_prior a number, task.kind_prior_min_points, task.handle_prior), with
    the nested form of the same values."""
    flat = {k: task[k] for k in FLAT_PRIOR_FIELDS
            if k in task and not (k == "kind_prior" and (task[k] is None or isinstance(task[k], Mapping)))}
    if not flat:
        return
    given = ", ".join(f"task.{k}={v!r}" for k, v in flat.items())
    if not flat.get("kind_prior", 1):
        raise ValueError(f"{given}: the part-kind prior is one object, task.kind_prior; leave it out for no prior")
    nested = {**({} if isinstance(task.get("kind_prior"), Mapping) else {"power": KindPriorConfig.power}),
              **{FLAT_PRIOR_FIELDS[k]: v for k, v in flat.items()}}
    body = ", ".join(f"{k}: {v}" for k, v in nested.items())
    raise ValueError(f"{given}: the part-kind prior is one object, task.kind_prior; write "
                     f"task: {{kind_prior: {{{body}}}}}")


@dataclass
class TaskConfig:
    # action: run `action` as given; primitive: the learned policy chooses one `primitive`
    # action; goal: observe -> decide -> plan -> execute until `goal` holds or max_steps.
    mode: str = "action"
    primitive: str = "pulling"
    # One of GOALS (mode goal). `any` uses `primitive`.
    goal: str = ""
    # Goal threshold in the part's joint units ([m] or [rad]), for fully_open goals the fraction of
    # the range; 0: the goal's default.
    amount: float = 0.0
    max_steps: int = 4
    top_points: int = 10  # m highest-affordance points ...
    proposals: int = 100  # ... K proposals each, scored in one pass
    # The part-kind prior (mode goal, a goal with a part kind; KindPriorConfig); null: none. With
    # it, an empty `checkpoint` is the shipped EqvAfford with its part-kind head
    # (models/eqvafford_pushpull_z_part_kind/).
    kind_prior: Optional[KindPriorConfig] = None
    # Mode goal: with a memory ({} for decide.memory's radius and angle), a later step does not
    # choose an action next to a try that moved nothing; null (the default): each step decides
    # afresh. Off until goal runs are measured with it: on the planning-integration suite it cost
    # a drawer run whose failed pull, tried again 1 cm away, would have opened it.
    memory: Optional[MemoryConfig] = None
    # Mode goal: once a stroke has engaged its part, the hand follows the part's motion on until
    # the goal holds (sim.follow_through); null: Where2Act's single 5 cm stroke per step.
    follow_through: Optional[FollowThroughConfig] = field(default_factory=FollowThroughConfig)
    # Mode goal: "fixed", one camera (a robot's head camera) drawn for the run's first step and
    # kept, or "per_step", a camera drawn anew for each step.
    camera: str = "fixed"

    def __post_init__(self) -> None:
        if self.mode not in TASK_MODES:
            raise ValueError(f"task.mode={self.mode!r}: allowed {list(TASK_MODES)}")
        if self.mode == "action":
            return
        if self.primitive not in PRIMITIVES:
            raise ValueError(f"task.primitive={self.primitive!r}: allowed {list(PRIMITIVES)}")
        if self.mode == "goal" and self.goal not in GOALS:
            raise ValueError(f"task.goal={self.goal!r}: allowed {list(GOALS)}")
        for name, lo in (("max_steps", 1), ("top_points", 1), ("proposals", 1)):
            if getattr(self, name) < lo:
                raise ValueError(f"task.{name}={getattr(self, name)!r}: must be >= {lo}")
        if not (np.isfinite(self.amount) and self.amount >= 0):
            raise ValueError(f"task.amount={self.amount!r}: must be >= 0")
        if self.goal.startswith("fully_open") and self.amount > 1:
            raise ValueError(f"task.amount={self.amount!r}: for task.goal={self.goal!r} the fraction of the range "
                             "to open, in (0, 1] (0: the goal's 0.9)")
        if self.camera not in TASK_CAMERAS:
            raise ValueError(f"task.camera={self.camera!r}: allowed {list(TASK_CAMERAS)}")
        if self.kind_prior is not None:  # its values are KindPriorConfig's to check; here, that it fits the goal
            self._check_kind_prior_fits_the_goal()

    def _check_kind_prior_fits_the_goal(self) -> None:
        if self.mode != "goal" or GOALS[self.goal][0] == "any":
            raise ValueError(f"task.kind_prior={self.kind_prior}: needs a goal's part kind (task.mode goal with "
                             f"task.goal one of {[g for g, v in GOALS.items() if v[0] != 'any']}); got task.mode="
                             f"{self.mode!r}, task.goal={self.goal!r}")
        if self.kind_prior.handle_power and GOALS[self.goal][1] != "pulling":
            raise ValueError(f"task.kind_prior.handle_power={self.kind_prior.handle_power}: for a pulling goal only "
                             f"({[g for g, v in GOALS.items() if v[1] == 'pulling']}); got task.goal={self.goal!r}")

    def part_kind_prior(self) -> "KindPrior | None":
        """kind_prior as the policy takes it, completed with the goal's part kind (None: no prior)."""
        if self.kind_prior is None:
            return None
        from eqv_planner.learning.part_kind import KindPrior  # torch, for learned runs only

        return KindPrior.of(self.kind_prior, part_kind=GOALS[self.goal][0])


@dataclass
class Scenario:
    # What to interact with.
    object: ObjectConfig = field(default_factory=ObjectConfig)
    # Object pose X_WO. A !Uniform rotation or ranges are sampled with `seed`.
    pose: Transform = field(default_factory=Transform)
    # Initial joint state of the object.
    initial_state: InitialStateConfig = field(default_factory=InitialStateConfig)
    # Simulation settings.
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    # Primitive distances and motion limits (rollout.primitive), success-rule thresholds and
    # validity checks.
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    # The explicit action (task.mode action).
    action: ActionConfig = field(default_factory=ActionConfig)
    # What to achieve, and how (explicit action, one learned action, or a closed-loop goal).
    task: TaskConfig = field(default_factory=TaskConfig)
    # Model checkpoint for learned tasks; empty: the released EqvAfford checkpoint. A relative
    # path is relative to the scenario file.
    checkpoint: str = ""
    # The observing camera (learned tasks).
    camera: CameraConfig = field(default_factory=CameraConfig)
    # Candidate checks and limits of the planner (learned tasks; its primitive config is
    # rollout.primitive).
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    # Seed for everything random in the scenario (pose sampling, initial state).
    seed: int = 0
    # The file it was loaded from (load_scenario sets it; no key of the file): checks that need the
    # built object run later, and their errors name it too.
    source: str = field(default="", init=False, repr=False, compare=False)


class _TagTolerantLoader(yaml.SafeLoader):
    """Reads the top-level keys only; Drake's tags (!Rpy, !Uniform, ...) are for yaml_load_typed."""


def _untagged(loader, tag_suffix, node):
    if isinstance(node, yaml.MappingNode):
        return loader.construct_mapping(node)
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node)
    return loader.construct_scalar(node)


_TagTolerantLoader.add_multi_constructor("!", _untagged)


def scenario_names(*, filename: str | Path) -> list[str]:
    return _names(_raw_scenarios(filename))


def _names(raw: dict) -> list[str]:
    """The scenarios of a file's top-level map: keys starting with "_" hold YAML anchors only."""
    return [k for k in raw if not str(k).startswith("_")]


def _raw_scenarios(filename: str | Path) -> dict:
    """The file's top-level map as plain YAML (Drake's tags read as plain values)."""
    path = Path(filename)
    problem = file_problem(path, what="a YAML file")
    if problem is not None:
        raise ScenarioError(f"scenario file {str(path)!r} {problem}")
    try:
        data = yaml.load(path.read_text(), Loader=_TagTolerantLoader)
    except yaml.YAMLError as err:
        raise ScenarioError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(data, dict) or not data:
        raise ScenarioError(f"{path}: expected a map of scenario names to scenarios, got {type(data).__name__}")
    return data


def load_scenario(*, filename: str | Path, name: str | None = None) -> tuple[str, Scenario]:
    """Load and check one scenario; `name` may be omitted when the file holds exactly one."""
    raw = _raw_scenarios(filename)
    names = _names(raw)
    if name is None:
        if len(names) != 1:
            raise ScenarioError(f"{filename}: holds scenarios {names}; choose one with --scenario NAME")
        name = names[0]
    if name not in names:
        raise ScenarioError(f"{filename}: no scenario {name!r}; valid names are {names}")
    given = raw[name] if isinstance(raw[name], Mapping) else {}
    try:
        # Before typed loading: there a number where the prior's object belongs fails without naming
        # the field, and a NaN or a vector of the wrong length in the pose fails inside Drake.
        refuse_flat_prior(given["task"] if isinstance(given.get("task"), Mapping) else {})
        refuse_bad_pose(given.get("pose"))
        scenario = load_config(schema=Scenario, path=filename, child_name=name)
        folder = Path(os.path.realpath(filename)).parent
        if scenario.checkpoint and not Path(scenario.checkpoint).is_absolute():
            scenario.checkpoint = os.path.realpath(folder / scenario.checkpoint)
        if scenario.object.file and not scenario.object.family:  # both: check_scenario says give one
            scenario.object.file = _object_file(scenario.object.file, folder=folder)
        check_scenario(scenario)
    except ValueError as err:
        raise ScenarioError(f"{filename}: scenario {name!r}: {err}") from None
    scenario.source = str(filename)
    return name, scenario


def _object_file(written: str, *, folder: Path) -> str:
    """object.file as the loader takes it: checked to be a readable file; a relative path joined to
    the scenario file's `folder` and its links resolved."""
    path = Path(written)
    joined = path if path.is_absolute() else folder / path
    problem = file_problem(joined, what="a model file")
    if problem == "does not exist":
        problem += f" ({os.path.normpath(joined)})"
    if problem is not None:
        raise ValueError(f"object.file={written!r}: {problem.removeprefix('is ')}")
    return written if path.is_absolute() else os.path.realpath(joined)


# [m] The largest |x|, |y|, |z| of an object's position (and of a point given in the world or
# object frame): objects are placed in a robot's workspace, and a far larger value is a typo
# (or a unit mistake) that would only show up as a collision or an unreachable point.
MAX_POSITION = 100.0


def refuse_bad_pose(pose) -> None:
    """Refuses `pose` (a scenario's pose as read from YAML, tags dropped) where a vector or angle
    is no finite number (or the wrong count of them), the translation lies beyond MAX_POSITION
    or the rotation axis is zero, naming the field as written (`pose.translation`,
    `pose.rotation.deg`, ...; a distribution's own fields below it: `pose.translation.min`).
    Other forms are the typed loader's to name."""
    if not isinstance(pose, Mapping):
        return
    _check_vector_or_distribution(pose.get("translation"), field_name="pose.translation", unit="m",
                                  limit=MAX_POSITION)
    rotation = pose.get("rotation")
    if not isinstance(rotation, Mapping):
        return
    _check_vector_or_distribution(rotation.get("deg"), field_name="pose.rotation.deg", unit="deg")
    _check_vector_or_distribution(rotation.get("axis"), field_name="pose.rotation.axis")
    if isinstance(rotation.get("axis"), list):
        check_direction3(rotation["axis"], field_name="pose.rotation.axis")
    angle = rotation.get("angle_deg")
    for key, value in (angle.items() if isinstance(angle, Mapping) else [("", angle)]):
        values = value if key == "values" and isinstance(value, list) else [value]  # UniformDiscrete's
        if value is not None and not all(is_real(_as_read(v)) for v in values):
            raise ValueError(f"pose.rotation.angle_deg{'.' + key if key else ''}={value!r}: expected "
                             f"{'finite numbers' if key == 'values' else 'a finite number'} [deg]")


def _check_vector_or_distribution(value, *, field_name: str, unit: str | None = None,
                                  limit: float | None = None) -> None:
    """A vector given as a list, or as a distribution's map (!UniformVector {min, max},
    !GaussianVector {mean, stddev}, !DeterministicVector {value}): each list 3 finite numbers."""
    if isinstance(value, list):
        check_vector3([_as_read(v) for v in value], field_name=field_name, unit=unit, limit=limit)
    elif isinstance(value, Mapping):
        for key, item in value.items():
            if isinstance(item, list):
                check_vector3([_as_read(v) for v in item], field_name=f"{field_name}.{key}", unit=unit,
                              limit=None if key == "stddev" else limit)


def _as_read(value):
    """A YAML value as Drake reads it into a float: a string that parses as one (YAML 1.1 reads
    1e-3, with no dot, as a string) is that number."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    return value


def check_scenario(scenario: Scenario) -> Scenario:
    """What the configs' own checks cannot see (eqv_planner.config.load_config has run those once):
    the action's fields together, the object, the checkpoint. The planner plans the rollout's
    primitive, so it takes the rollout's primitive config."""
    scenario.planner = dataclasses.replace(scenario.planner, primitive=scenario.rollout.primitive)
    if scenario.task.mode != "action":
        if scenario.checkpoint:
            problem = file_problem(scenario.checkpoint, what="a checkpoint file")
            if problem is not None:
                raise ValueError(f"checkpoint={scenario.checkpoint!r}: "
                                 f"{'no such file' if problem == 'does not exist' else problem.removeprefix('is ')}")
        _check_object(scenario)
        return scenario
    a = scenario.action
    if a.primitive not in PRIMITIVES:
        raise ValueError(f"action.primitive={a.primitive!r}: allowed {list(PRIMITIVES)}")
    if a.frame not in ("object", "world"):
        raise ValueError(f"action.frame={a.frame!r}: allowed ['object', 'world']")
    if bool(a.point) == bool(a.part):
        raise ValueError(
            f"action: give exactly one of point (got {list(a.point)}) or part (got {a.part!r})"
        )
    if a.point:
        check_vector3(a.point, field_name="action.point", unit="m", limit=MAX_POSITION)
    if a.part and a.at not in ("handle", "center"):
        raise ValueError(f"action.at={a.at!r}: allowed ['handle', 'center']")
    approach = check_direction3(a.approach, field_name="action.approach")
    if a.closing:
        closing = check_direction3(a.closing, field_name="action.closing")
        if np.linalg.norm(np.cross(approach / np.linalg.norm(approach), closing / np.linalg.norm(closing))) < 1e-6:
            raise ValueError(f"action.closing={list(a.closing)} is parallel to action.approach={list(a.approach)}")
    _check_object(scenario)
    return scenario


def _check_object(scenario: Scenario) -> None:
    if scenario.initial_state.mode not in ("closed", "where2act"):
        raise ValueError(f"initial_state.mode={scenario.initial_state.mode!r}: allowed ['closed', 'where2act']")
    for joint, value in scenario.initial_state.q.items():
        if not is_real(value):
            raise ValueError(f"initial_state.q.{joint}={value!r}: expected a finite number [m] or [rad]")
    if bool(scenario.object.family) == bool(scenario.object.file):
        raise ValueError(
            f"object: give exactly one of family (got {scenario.object.family!r}) or file (got {scenario.object.file!r})"
        )
    _check_file_frame(scenario.object)
    if scenario.physics.friction is not None and "surface_mu" in scenario.object.params:
        raise ValueError(f"physics.friction={scenario.physics.friction} and object.params.surface_mu="
                         f"{scenario.object.params['surface_mu']}: give one (physics.friction sets every surface, "
                         "the gripper's too)")
    if not isinstance(scenario.pose, Transform) or scenario.pose.base_frame not in (None, "", "world"):
        raise ValueError(f"pose.base_frame={scenario.pose.base_frame!r}: only the world frame is supported")


def _check_file_frame(config: ObjectConfig) -> None:
    """object.closed, front and up: a model file's, each value one the loader takes."""
    from eqv_planner.sim.objects.discovery import AXES, CLOSED_CHOICES

    given = [k for k in ("closed", "front", "up") if getattr(config, k)]
    if given and not config.file:
        raise ValueError(f"object.{given[0]}: applies to a model file (object.file), not to family {config.family!r}")
    for key in ("front", "up"):
        value = getattr(config, key)
        if value and value not in AXES:
            raise ValueError(f"object.{key}={value!r}: allowed {list(AXES)}")
    if config.front and config.up and abs(np.dot(AXES[config.front], AXES[config.up])) > 0.5:
        raise ValueError(f"object.up={config.up!r}: must be orthogonal to object.front={config.front!r}")
    for joint, value in config.closed.items():
        if not (value in CLOSED_CHOICES or (isinstance(value, (int, float)) and np.isfinite(value))):
            raise ValueError(f"object.closed.{joint}={value!r}: allowed {list(CLOSED_CHOICES)} or a joint value")


def check_with_object(scenario: Scenario, *, model: ObjectModel, name: str) -> None:
    """What only the built object `model` can tell: initial_state.q names its movable joints, each
    value within that joint's limits, action.part (task.mode action) names one of its parts, and
    a goal is a task on it (goals.check_goal).
    Raises ScenarioError naming the scenario (`name`) and its file (where it came from one)."""
    joints = {p.joint_name: p for p in model.movable_parts}
    links = [p.link_name for p in model.parts]
    problem = None
    for joint, value in scenario.initial_state.q.items():
        if joint not in joints:
            problem = f"initial_state.q.{joint}: no such joint in {model.model_name}; joints: {sorted(joints)}"
        elif not joints[joint].lower - LIMIT_TOLERANCE <= value <= joints[joint].upper + LIMIT_TOLERANCE:
            problem = (f"initial_state.q.{joint}={value!r}: outside its limits "
                       f"[{joints[joint].lower}, {joints[joint].upper}]")
        if problem:
            break
    if not problem and scenario.task.mode == "action" and scenario.action.part and scenario.action.part not in links:
        problem = f"action.part={scenario.action.part!r}: no such part in {model.model_name}; parts: {links}"
    if not problem and scenario.task.mode == "goal":
        problem = check_goal(goal=scenario.task.goal, amount=scenario.task.amount, model=model)
    if problem:
        raise ScenarioError(f"{scenario.source + ': ' if scenario.source else ''}scenario {name!r}: {problem}")


def object_spec(config: ObjectConfig) -> ObjectSpec:
    """The object's identity. YAML reads every number as float; integral values become ints."""
    params = {k: (int(v) if isinstance(v, float) and float(v).is_integer() else v) for k, v in config.params.items()}
    if config.file:
        frame = {k: v for k, v in (("closed", dict(config.closed)), ("front", config.front), ("up", config.up)) if v}
        return ObjectSpec(family="file", seed=config.seed, params={**params, **frame, "path": config.file})
    return ObjectSpec(family=config.family, seed=config.seed, params=params)


__all__ = [
    "ActionConfig",
    "InitialStateConfig",
    "ObjectConfig",
    "Scenario",
    "ScenarioError",
    "TaskConfig",
    "check_scenario",
    "check_with_object",
    "load_scenario",
    "object_spec",
    "scenario_names",
]
