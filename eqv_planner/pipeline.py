"""A scenario run, as one function that reads as the data flow."""

import time
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.math import RigidTransform

from eqv_planner.objects import build_object, sample_initial_q
from eqv_planner.part_geometry import body_pose, part_target
from eqv_planner.rollout import Action, Outcome, execute
from eqv_planner.scenario import ActionConfig, Scenario, object_spec
from eqv_planner.scene import ObjectState, Scene


@dataclass
class RunResult:
    """What `eqv-planner run` writes as JSON (one per scenario)."""

    scenario: str
    success: bool
    status: str  # "success", "failure" (valid, nothing moved as asked) or the invalid reason
    object: dict  # family, seed, params, model_name
    X_WO: list  # 4x4
    initial_q: dict
    action: dict  # p_W, R_WG, primitive
    outcome: dict  # Outcome.to_dict()
    timings: dict = field(default_factory=dict)  # [s] per stage

    def to_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        o = self.outcome
        joint = o["target_joint"] or o["target_link"] or "-"
        return (
            f"{self.scenario}: {self.status.upper()} {self.action['primitive']} on {joint} "
            f"dq={o['dq']:+.4f} cos={'-' if o['motion_cos'] is None else format(o['motion_cos'], '.2f')} "
            f"({self.timings.get('total', 0.0) * 1e3:.0f} ms)"
        )


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def rotation_from_approach(*, approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    """R_WG with z_G = approach and y_G = closing made orthogonal to it (Gram–Schmidt)."""
    z = _unit(approach)
    y = np.asarray(closing, dtype=float) - (np.asarray(closing) @ z) * z
    y = _unit(y)
    return np.column_stack([np.cross(y, z), y, z])


def resolve_action(*, scene: Scene, config: ActionConfig, state: ObjectState) -> Action:
    """Scenario action (object/world frame, or a named part) -> world-frame Action."""
    if config.part:
        links = [p.link_name for p in scene.object_model.parts]
        if config.part not in links:
            raise ValueError(
                f"action.part={config.part!r} is not a part of {scene.object_model.model_name}; valid names are {links}"
            )
        target = part_target(scene=scene, link_name=config.part, at=config.at)
        X_WB = body_pose(scene=scene, state=state, link_name=config.part)
        # With a part, directions are in the part's closed frame: they swing with an open door.
        R_WO_part = X_WB.rotation().matrix() @ target.X_OB_closed.rotation().matrix().T
        p_W = X_WB @ target.p_B
        closing = np.asarray(config.closing) if config.closing else target.closing_O
        return Action(
            p_W=p_W,
            R_WG=R_WO_part @ rotation_from_approach(approach=np.asarray(config.approach), closing=closing),
            primitive=config.primitive,
        )
    closing = np.asarray(config.closing) if config.closing else np.array([0.0, 0.0, 1.0])
    R_FG = rotation_from_approach(approach=np.asarray(config.approach), closing=closing)
    p_F = np.asarray(config.point, dtype=float)
    if config.frame == "object":
        return Action(p_W=state.X_WO @ p_F, R_WG=state.X_WO.rotation().matrix() @ R_FG, primitive=config.primitive)
    return Action(p_W=p_F, R_WG=R_FG, primitive=config.primitive)


def run(*, scenario: Scenario, name: str = "scenario") -> RunResult:
    """Build the object and scene, place them, resolve the action, execute it, label it."""
    timings, t_start = {}, time.perf_counter()

    def lap(stage: str, t0: float) -> float:
        now = time.perf_counter()
        timings[stage] = now - t0
        return now

    t = t_start
    # Object: procedural spec -> SDFormat -> labels.
    spec = object_spec(scenario.object)
    model = build_object(spec=spec)
    t = lap("build_object", t)
    # Scene: plant + gripper + trajectory source, built once.
    scene = Scene(object_model=model, physics=scenario.physics)
    t = lap("build_scene", t)
    # State: pose (sampled if random) and initial joints.
    X_WO = scenario.pose.Sample(RandomGenerator(scenario.seed))
    q0 = {}
    if scenario.initial_state.mode == "where2act":
        q0 = sample_initial_q(model=model, rng=np.random.default_rng(scenario.seed))
    q0.update(scenario.initial_state.q)
    state = ObjectState(X_WO=X_WO, q=q0)
    # Action: explicit for now (the learned policy replaces this stage).
    action = resolve_action(scene=scene, config=scenario.action, state=state)
    t = lap("resolve_action", t)
    # Execute in Drake and label with the success rule.
    outcome: Outcome = execute(scene=scene, action=action, state=state, config=scenario.rollout)
    t = lap("execute", t)
    timings["total"] = t - t_start
    status = outcome.reason if not outcome.valid else ("success" if outcome.success else "failure")
    return RunResult(
        scenario=name,
        success=outcome.success,
        status=status,
        object={"family": spec.family, "seed": spec.seed, "params": model.params, "model_name": model.model_name},
        X_WO=X_WO.GetAsMatrix4().tolist(),
        initial_q=q0,
        action={"p_W": action.p_W.tolist(), "R_WG": action.R_WG.tolist(), "primitive": action.primitive},
        outcome=outcome.to_dict(),
        timings=timings,
    )
