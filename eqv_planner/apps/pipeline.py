"""A scenario run, as one function that reads as the data flow."""

from __future__ import annotations

import dataclasses
import time
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.math import RigidTransform

from eqv_planner.apps.goals import GOALS, goal_reached, goes_its_way, moved_its_part
from eqv_planner.apps.scenario import ActionConfig, Scenario, check_with_object, object_spec
from eqv_planner.assets import models_dir
from eqv_planner.decide.memory import FailedTries
from eqv_planner.decide.planner import PlanResult, plan
from eqv_planner.perception.observation import observe, observe_with_retries
from eqv_planner.sim.objects import build_object, sample_initial_q
from eqv_planner.sim.part_geometry import body_pose, handle_depth, part_target
from eqv_planner.sim.primitives import GRASP_DEPTH_MAX
from eqv_planner.sim.rollout import Outcome, RolloutConfig, execute
from eqv_planner.sim.scene import Scene
from eqv_planner.types import Action, ObjectState

if TYPE_CHECKING:  # torch loads with these (seconds): an explicit-action run never needs them
    from eqv_planner.decide.policy import Policy
    from eqv_planner.learning.part_kind import KindPrior


@dataclass(frozen=True)
class ObservationSummary:
    """What a learned step saw: the cloud's size and the camera pose X_WC (4x4), and X_OC, the
    camera in the object's frame (what a fixed camera keeps)."""

    n_points: int
    X_WC: np.ndarray
    X_OC: RigidTransform


@dataclass(frozen=True)
class StepResult:
    """One observe -> decide -> plan -> execute step of a learned run.

    status: "executed", or why the run stopped at this step: the observation's status (no drawn
    camera saw the object; then nothing else ran) or the plan's (no ranked action was feasible).
    top_actions: the decision's best TOP_ACTIONS ranked actions (their scores and the affordance
    of their points), what the plan chose among; kind_prior_applied: whether the part-kind prior
    weighted the map (None: no prior). outcome and q_after (the joint values after it) are there
    for an executed step only."""

    step: int
    status: str
    timings: dict  # [s] per stage that ran: observe, infer, plan, execute
    observation: ObservationSummary | None = None
    top_actions: tuple = ()  # RankedAction, best first
    kind_prior_applied: bool | None = None
    plan: PlanResult | None = None
    outcome: Outcome | None = None
    q_after: dict | None = None
    avoided: int = 0  # ranked actions passed over as next to an earlier failed try (task.memory)

    def to_dict(self) -> dict:
        """The step as the run's JSON holds it: the keys of the stages that ran."""
        obs = self.observation
        d = {"step": self.step,
             "observation": None if obs is None else {"n_points": obs.n_points, "X_WC": obs.X_WC.tolist()}}
        if self.plan is not None:
            d["top_actions"] = [{"score": r.score, "affordance": r.affordance, "p_W": r.action.p_W.tolist()}
                                for r in self.top_actions]
            d["plan"] = self.plan.summary()
            d["avoided"] = self.avoided
            if self.kind_prior_applied is not None:
                d["kind_prior_applied"] = self.kind_prior_applied
        d["status"] = self.status
        if self.outcome is not None:
            d["outcome"] = self.outcome.to_dict()
            d["q_after"] = self.q_after
        d["timings"] = self.timings
        return d

    def summary(self, scenario: str) -> str:
        tm = " ".join(f"{k}={1e3 * v:.0f}ms" for k, v in self.timings.items())
        oc = self.outcome
        if oc is None:
            return f"{scenario} step {self.step}: {self.status} {tm}"
        return (f"{scenario} step {self.step}: {oc.primitive} on {oc.target_link} dq={oc.dq:+.4f} "
                f"{'moved' if oc.success else 'no success'} "
                f"(score {self.plan.score:.2f}, {len(self.plan.rejected)} rejected) {tm}")


@dataclass(frozen=True)
class LearnedRun:
    """A learned task's steps, in order; done: the goal holds (task.mode goal) or the one action
    succeeded (task.mode primitive)."""

    steps: list  # StepResult
    done: bool
    primitive: str
    timings: dict  # [s] load_policy

    @property
    def last_executed(self) -> StepResult | None:
        return next((s for s in reversed(self.steps) if s.outcome is not None), None)

    @property
    def status(self) -> str:
        """success or failure once a step executed, else why the first step stopped."""
        if self.last_executed is None:
            return self.steps[-1].status
        return "success" if self.done else "failure"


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
    outcome: dict  # Outcome.to_dict() (of the last executed step for learned tasks)
    timings: dict = field(default_factory=dict)  # [s] per stage
    steps: list = field(default_factory=list)  # StepResult: learned tasks' observe/decide/plan/execute steps
    message: str = ""  # why nothing was executed, where nothing was

    def to_dict(self) -> dict:
        d = asdict(dataclasses.replace(self, steps=[]))
        d["steps"] = [s.to_dict() for s in self.steps]
        return d

    def summary(self) -> str:
        o = self.outcome
        if self.steps:
            lines = [st.summary(self.scenario) for st in self.steps]
            lines.append(f"{self.scenario}: {self.status.upper()} after {len(self.steps)} step(s) "
                         f"({self.timings.get('total', 0.0) * 1e3:.0f} ms)")
            return "\n".join(lines)
        if not o:  # nothing was executed
            return f"{self.scenario}: {self.status.upper()} {self.action['primitive']}: {self.message}"
        joint = o["target_joint"] or o["target_link"] or "-"
        return (
            f"{self.scenario}: {self.status.upper()} {self.action['primitive']} on {joint} "
            f"dq={o['dq']:+.4f} cos={'-' if o['motion_cos'] is None else format(o['motion_cos'], '.2f')} "
            f"({self.timings.get('total', 0.0) * 1e3:.0f} ms)"
        )


def _recording(viz, *, step: int):
    """viz.recording(step) or, without a view, a context that yields no recorder."""
    return nullcontext() if viz is None else viz.recording(step=step)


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


HANDLE_GRASP_MARGIN = 0.005  # [m] past a handle's middle
# Part kinds no primitive moves yet: an action on one ends with a status, not a stroke.
UNSUPPORTED_KINDS = {"slider": "it moves in the front plane", "knob": "it turns in place about the front normal"}


def handle_grasp(*, scene: Scene, config: ActionConfig, rollout: RolloutConfig) -> RolloutConfig:
    """`rollout`, its pulls reaching HANDLE_GRASP_MARGIN past the middle of the part's handle where
    the scenario pulls at it (`at: handle`) and its grasp depth stops short of that: fingertips on
    the front of a thick round bar (4 cm, as model files have) slip off it as they pull."""
    if not (config.part and config.at == "handle" and config.primitive.startswith("pulling")):
        return rollout
    depth = handle_depth(scene=scene, link_name=config.part)
    primitive = rollout.primitive
    if depth is None or depth / 2 + HANDLE_GRASP_MARGIN <= primitive.grasp_depth + HANDLE_GRASP_MARGIN / 5:
        return rollout  # deep enough (within a millimetre: the handle's depth is a float sum)
    deeper = min(depth / 2 + HANDLE_GRASP_MARGIN, GRASP_DEPTH_MAX)
    return dataclasses.replace(rollout, primitive=dataclasses.replace(primitive, grasp_depth=deeper))


def run(*, scenario: Scenario, name: str = "scenario", viz=None) -> RunResult:
    """Build the object and scene, place them, resolve the action, execute it, label it.

    viz: an `eqv_planner.viz.RunViz` to show the run in Meshcat (None: no visualisation)."""
    timings, t_start = {}, time.perf_counter()

    def lap(stage: str, t0: float) -> float:
        now = time.perf_counter()
        timings[stage] = now - t0
        return now

    t = t_start
    # Object: procedural spec -> SDFormat -> labels.
    spec = object_spec(scenario.object)
    model = build_object(spec=spec)
    check_with_object(scenario, model=model, name=name)
    t = lap("build_object", t)
    # Scene: plant + gripper + trajectory source (+ a renderer for learned tasks), built once.
    learned = scenario.task.mode != "action"
    scene = Scene(object_model=model, physics=scenario.physics, render=learned,
                  visualizer=None if viz is None else viz.scene_hook())
    if viz is not None:
        viz.attach(scene=scene)
    t = lap("build_scene", t)
    # State: pose (sampled if random) and initial joints.
    X_WO = scenario.pose.Sample(RandomGenerator(scenario.seed))
    q0 = {}
    if scenario.initial_state.mode == "where2act":
        q0 = sample_initial_q(model=model, rng=np.random.default_rng(scenario.seed))
    q0.update(scenario.initial_state.q)
    state = ObjectState(X_WO=X_WO, q=q0)
    if learned:  # observe -> decide -> plan -> execute (closed loop for goals)
        loop = run_learned(scenario=scenario, model=model, scene=scene, state=state, viz=viz)
        timings.update(loop.timings)
        timings["total"] = time.perf_counter() - t_start
        last = loop.last_executed
        return RunResult(
            scenario=name, success=loop.done, status=loop.status,
            object={"family": spec.family, "seed": spec.seed, "params": model.params, "model_name": model.model_name},
            X_WO=X_WO.GetAsMatrix4().tolist(), initial_q=q0,
            action=last.plan.summary()["action"] if last else {"primitive": loop.primitive},
            outcome=last.outcome.to_dict() if last else {}, timings=timings, steps=loop.steps)
    # Action: explicit (task.mode action).
    kind = model.part(link_name=scenario.action.part).kind if scenario.action.part else "fixed"
    if kind in UNSUPPORTED_KINDS:
        timings["total"] = time.perf_counter() - t_start
        return RunResult(
            scenario=name, success=False, status="unsupported_part_kind",
            object={"family": spec.family, "seed": spec.seed, "params": model.params, "model_name": model.model_name},
            X_WO=X_WO.GetAsMatrix4().tolist(), initial_q=q0, action={"primitive": scenario.action.primitive},
            outcome={}, timings=timings,
            message=f"action.part={scenario.action.part!r} is a {kind} ({UNSUPPORTED_KINDS[kind]}): no primitive "
                    f"moves a {kind} yet, and a push or pull along the front normal cannot")
    action = resolve_action(scene=scene, config=scenario.action, state=state)
    rollout = handle_grasp(scene=scene, config=scenario.action, rollout=scenario.rollout)
    t = lap("resolve_action", t)
    # Execute in Drake and label with the success rule.
    if viz is not None:
        viz.begin_step(step=0)
        viz.show_action(step=0, action=action)
    with _recording(viz, step=0) as recorder:
        outcome: Outcome = execute(scene=scene, action=action, state=state, config=rollout, recorder=recorder)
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


# ----- learned tasks -----------------------------------------------------------------------

DEFAULT_CHECKPOINT = "eqvafford_pushpull_z/checkpoint.pt"  # under models/
# The same policy's weights plus a part-kind head: the default where task.kind_prior is set.
PART_KIND_CHECKPOINT = "eqvafford_pushpull_z_part_kind/checkpoint.pt"


TOP_ACTIONS = 5  # ranked actions a step records, best first


def load_policy(*, scenario: Scenario) -> tuple[Policy, KindPrior | None]:
    """The scenario's policy and its part-kind prior (None: none), checked to fit each other."""
    from eqv_planner.decide.policy import Policy

    prior = scenario.task.part_kind_prior()
    checkpoint = scenario.checkpoint or models_dir() / (PART_KIND_CHECKPOINT if prior else DEFAULT_CHECKPOINT)
    policy = Policy.from_checkpoint(checkpoint)
    policy.check_kind_prior(prior, field="task.kind_prior")
    return policy, prior


def run_learned(*, scenario: Scenario, model, scene: Scene, state: ObjectState, viz=None,
                loaded: tuple[Policy, KindPrior | None] | None = None) -> LearnedRun:
    """observe -> decide -> plan -> execute, once (task.mode primitive) or until the goal holds.
    loaded: the policy and part-kind prior to use (None: load_policy's, the scenario's)."""
    task = scenario.task
    t0 = time.perf_counter()
    policy, prior = loaded or load_policy(scenario=scenario)
    timings = {"load_policy": time.perf_counter() - t0}
    primitive = (GOALS[task.goal][1] or task.primitive) if task.mode == "goal" else task.primitive
    rng = np.random.default_rng([scenario.seed, 1])
    steps, done = [], False
    q0 = {**{p.joint_name: p.closed for p in model.movable_parts}, **state.q}
    failed = FailedTries(task.memory) if task.mode == "goal" and task.memory is not None else None
    camera = None  # X_OC of the run's fixed camera, once its first step has drawn one
    for k in range(task.max_steps if task.mode == "goal" else 1):
        step = learned_step(step=k, scenario=scenario, policy=policy, prior=prior, primitive=primitive, scene=scene,
                            state=state, q0=q0, rng=rng, viz=viz, failed=failed, X_OC=camera)
        steps.append(step)
        if task.mode == "goal" and task.camera == "fixed" and step.observation is not None:
            camera = camera or step.observation.X_OC
        if step.outcome is None:  # nothing seen or nothing feasible: a goal run looks and decides again
            if task.mode == "goal":
                continue
            break
        if failed is not None and not moved_its_part(step.outcome, goal=task.goal, rollout=scenario.rollout,
                                                         model=model):
            failed.add(step.plan.action)
        state = ObjectState(X_WO=state.X_WO, q=step.q_after)
        if task.mode == "primitive":
            done = step.outcome.success
            break
        if goal_reached(goal=task.goal, amount=task.amount, model=model, q=step.q_after, q0=q0, outcome=step.outcome):
            done = True
            break
    return LearnedRun(steps=steps, done=done, primitive=primitive, timings=timings)


def learned_step(*, step: int, scenario: Scenario, policy: Policy, prior: KindPrior | None, primitive: str,
                 scene: Scene, state: ObjectState, q0: dict, rng: np.random.Generator, viz=None,
                 failed: FailedTries | None = None, X_OC: RigidTransform | None = None) -> StepResult:
    """One step from `state`: observe (from X_OC, the run's fixed camera in O, else from cameras
    drawn from rng), decide, plan and, where a plan was found, execute (a goal run's with its
    follow-through). q0: every joint's value at the start of the run (joints the state leaves
    out); failed: the run's failed tries, whose neighbours the plan passes over (None: no memory)."""
    task, stage = scenario.task, {}
    t = time.perf_counter()
    if X_OC is None:
        res = observe_with_retries(scene=scene, state=state, config=scenario.camera, rng=rng)
    else:
        res = observe(scene=scene, state=state, X_OC=X_OC, config=scenario.camera, rng=rng)
    stage["observe"] = time.perf_counter() - t
    if viz is not None:
        viz.begin_step(step=step)
    if not res.ok:
        return StepResult(step=step, status=res.status, timings=stage)
    obs = res.observation
    if X_OC is None:  # the drawn camera, as the next steps of a fixed-camera run keep it
        X_OC = state.X_WO.inverse() @ RigidTransform(obs.X_WC)
    seen = ObservationSummary(n_points=len(obs.p_W), X_WC=obs.X_WC, X_OC=X_OC)
    t = time.perf_counter()
    decision = policy.decide_with_affordance(observation=obs, primitive=primitive, top_points=task.top_points,
                                             proposals=task.proposals, seed=int(rng.integers(1 << 31)),
                                             kind_prior=prior)
    stage["infer"] = time.perf_counter() - t
    ranked, avoided = failed.filter(decision.ranked) if failed is not None else (decision.ranked, 0)
    t = time.perf_counter()
    result = plan(scene=scene, state=state, ranked=ranked, config=scenario.planner)
    stage["plan"] = time.perf_counter() - t
    if viz is not None:
        viz.show_observation(step=step, observation=obs, affordance=decision.affordance)
        viz.show_decision(step=step, ranked=decision.ranked, plan=result)
    decided = dict(observation=seen, top_actions=tuple(ranked[:TOP_ACTIONS]),
                   kind_prior_applied=decision.kind_prior_applied, plan=result, avoided=avoided)
    if result.status != "ok":
        return StepResult(step=step, status=result.status, timings=stage, **decided)
    t = time.perf_counter()
    goal = task.goal if task.mode == "goal" and GOALS[task.goal][0] != "any" else None
    with _recording(viz, step=step) as recorder:
        outcome = execute(
            scene=scene, action=result.action, state=state, config=scenario.rollout, recorder=recorder,
            follow_through=task.follow_through if goal else None, follow_if=goal and partial(goes_its_way, goal=goal),
            until=goal and (lambda q: goal_reached(goal=goal, amount=task.amount, model=scene.object_model, q=q, q0=q0,
                                                   outcome=None)))
    stage["execute"] = time.perf_counter() - t
    parts = {p.joint_name: p for p in scene.object_model.movable_parts}
    # The next step starts where this one left the joints, as the simulation left them: a joint
    # resting a hair past its limit is at the limit (not a value for the next step to refuse).
    q = {j: parts[j].clamped(state.q.get(j, q0[j]) + outcome.dq_all.get(j, 0.0)) for j in q0}
    return StepResult(step=step, status="executed", timings=stage, outcome=outcome, q_after=q, **decided)
