"""Planner: colliding approaches rejected with a reason, the next one taken, timing in limits."""

import numpy as np
import pytest

from eqv_planner.apps.pipeline import rotation_from_approach
from eqv_planner.decide.planner import PlannerConfig, check_action, plan
from eqv_planner.sim.part_geometry import body_pose, part_target
from eqv_planner.sim.rollout import execute
from eqv_planner.types import Action, ObjectState


def _pull(scene, approach_O=(-1.0, 0.0, 0.0)):
    part = scene.object_model.movable_parts[0]
    t = part_target(scene=scene, link_name=part.link_name, at="handle")
    X_WB = body_pose(scene=scene, state=ObjectState(), link_name=part.link_name)
    R = X_WB.rotation().matrix() @ rotation_from_approach(approach=np.array(approach_O), closing=t.closing_O)
    return Action(p_W=X_WB @ t.p_B, R_WG=R, primitive="pulling")


def test_colliding_approach_is_rejected_and_the_next_action_planned(drawer_scene):
    good = _pull(drawer_scene)
    # Approach the handle from inside the carcass, through its front panel.
    through = _pull(drawer_scene, approach_O=(1.0, 0.0, 0.0))
    assert check_action(scene=drawer_scene, state=ObjectState(), action=through, config=PlannerConfig()) != "ok"
    result = plan(scene=drawer_scene, state=ObjectState(), ranked=[(through, 0.9), (good, 0.5)])
    assert result.status == "ok" and result.action is good and result.score == 0.5
    assert len(result.rejected) == 1 and result.rejected[0].reason in (
        "start_pose_in_collision", "approach_in_collision")
    # The plan it chose runs: the drawer opens.
    assert execute(scene=drawer_scene, action=result.action, state=ObjectState()).success


def test_nothing_feasible_is_a_status(drawer_scene):
    through = _pull(drawer_scene, approach_O=(1.0, 0.0, 0.0))
    result = plan(scene=drawer_scene, state=ObjectState(), ranked=[(through, 0.9)] * 3)
    assert result.status == "no_feasible_proposal" and result.action is None and len(result.rejected) == 3
    assert plan(scene=drawer_scene, state=ObjectState(), ranked=[]).status == "no_proposals"


def test_plans_respect_the_ruckig_limits(drawer_scene):
    result = plan(scene=drawer_scene, state=ObjectState(), ranked=[(_pull(drawer_scene), 1.0)])
    limits = PlannerConfig().primitive.limits
    t = np.arange(0.0, result.duration, 1e-3)
    q, v, a = (np.array(x) for x in zip(*[result.path.sample(ti) for ti in t]))
    assert np.all(np.abs(v) <= limits.max_velocity * (1 + 1e-6))
    assert np.all(np.abs(a) <= limits.max_acceleration * (1 + 1e-6))
    jerk = np.diff(a, axis=0) / 1e-3
    assert np.all(np.abs(jerk) <= limits.max_jerk * (1 + 1e-3))
    np.testing.assert_allclose(result.path.sample(result.duration)[0], result.path.waypoints[-1], atol=1e-9)


def test_bad_planner_config():
    with pytest.raises(ValueError, match="stroke_fraction"):
        PlannerConfig(stroke_fraction=2.0)
