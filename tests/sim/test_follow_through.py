"""Follow-through strokes, in real Drake rollouts: the hand goes on along the part's own motion."""

import numpy as np
import pytest
from actions import drawer_link, handle_action, random_pose
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix

from eqv_planner.sim.follow_through import STOPS, FollowThroughConfig, _scaled_rotation
from eqv_planner.sim.objects import ObjectSpec, build_object
from eqv_planner.sim.rollout import execute
from eqv_planner.sim.scene import Scene
from eqv_planner.types import ObjectState

FOLLOW = FollowThroughConfig()


@pytest.fixture(scope="module")
def door_scene():
    return Scene(object_model=build_object(spec=ObjectSpec(family="microwave", seed=0, params={"handle": "bar_v"})))


def test_a_drawer_pulled_at_its_handle_opens_to_the_goal_and_no_further(drawer_scene):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState(X_WO=random_pose(1))
    action = handle_action(drawer_scene, state, part.link_name, "pulling")
    goal = 0.15
    out = execute(scene=drawer_scene, action=action, state=state, follow_through=FOLLOW,
                  until=lambda q: part.opened_by(q[part.joint_name]) >= goal)
    ft = out.follow_through
    assert out.valid and out.success, out
    assert ft.stop == "goal_reached" and ft.segments >= 3, ft
    assert ft.dq_stroke < 0.06  # the stroke alone: Where2Act's 5 cm
    # The hand stops within a segment of the goal (what the part coasts after the stop included).
    assert goal <= out.dq < goal + 2 * FOLLOW.segment, out.dq
    assert ft.turn_deg < 1.0  # a drawer does not turn, and neither does the hand
    # Without a goal it goes to the end of the drawer's range.
    out = execute(scene=drawer_scene, action=action, state=state, follow_through=FOLLOW)
    assert out.follow_through.stop == "part_at_limit", out.follow_through
    assert out.dq > part.upper - 1e-3


def test_a_door_pulled_at_its_handle_opens_to_the_end_of_its_range_in_one_grasp(door_scene):
    (door,) = door_scene.object_model.movable_parts
    assert door.upper - door.lower > np.deg2rad(100)  # past the flight joints' gimbal lock from one frame
    state = ObjectState(X_WO=random_pose(2))
    out = execute(scene=door_scene, action=handle_action(door_scene, state, door.link_name, "pulling"), state=state,
                  follow_through=FOLLOW)
    ft = out.follow_through
    assert out.valid and out.success, out
    assert ft.stop == "part_at_limit" and door.opened_by(out.dq) > door.upper - door.lower - 1e-3, (out.dq, ft)
    # The hand turned with the door and held its handle all the way.
    assert abs(ft.turn_deg - np.rad2deg(out.dq)) < 5.0, ft
    assert out.contacts.target_contact
    # A turn limit stops it there.
    out = execute(scene=door_scene, action=handle_action(door_scene, state, door.link_name, "pulling"), state=state,
                  follow_through=FollowThroughConfig(max_turn_deg=60.0))
    assert out.follow_through.stop == "max_turn" and np.deg2rad(55) < out.dq < np.deg2rad(62), out.follow_through


@pytest.mark.parametrize("handle", ["bar_v", "bar_h"])
def test_a_tall_door_opens_past_90_degrees_in_one_grasp(handle):
    """A refrigerator's door, its handle 0.75 m from the hinge: the hand travels over a metre and
    turns past 90°. A horizontal bar is held with the fingers closing along the hinge axis, so the
    hand turns about its own y axis, where Rx·Ry·Rz locks at 90°: the flight frame moves with it
    (without, the hand stalls at the door's 12°)."""
    scene = Scene(object_model=build_object(spec=ObjectSpec(family="refrigerator", seed=1,
                                                            params={"handle": handle})))
    door = next(p for p in scene.object_model.movable_parts if p.kind == "door")
    state = ObjectState(X_WO=random_pose(5))
    out = execute(scene=scene, action=handle_action(scene, state, door.link_name, "pulling"), state=state,
                  follow_through=FOLLOW)
    ft = out.follow_through
    assert out.valid and out.success and out.dq > np.deg2rad(100), (out.dq, ft)
    assert ft.travel > 1.0 and ft.turn_deg > 95.0, ft


def test_a_push_closes_an_open_door_along_its_arc(door_scene):
    (door,) = door_scene.object_model.movable_parts
    state = ObjectState(X_WO=random_pose(3), q={door.joint_name: 0.9})
    action = handle_action(door_scene, state, door.link_name, "pushing", at="center")
    single = execute(scene=door_scene, action=action, state=state)
    out = execute(scene=door_scene, action=action, state=state, follow_through=FOLLOW)
    assert single.valid and single.success and out.valid and out.success
    assert door.opened_by(0.9 + single.dq) > 0.3  # one 5 cm stroke leaves the door well open
    assert door.opened_by(0.9 + out.dq) < 1e-2, out.follow_through  # followed through, it shuts
    assert out.follow_through.stop in ("part_at_limit", "part_stopped")


def test_a_stroke_that_does_not_engage_its_part_runs_as_a_single_stroke(door_scene):
    """Pulling the door panel away from the handle closes the fingers on nothing: no follow-through,
    and the same label as without the option."""
    (door,) = door_scene.object_model.movable_parts
    state = ObjectState(X_WO=random_pose(4))
    action = handle_action(door_scene, state, door.link_name, "pulling", at="center")
    single = execute(scene=door_scene, action=action, state=state)
    out = execute(scene=door_scene, action=action, state=state, follow_through=FOLLOW)
    assert not single.success and out.follow_through is None
    assert (out.valid, out.reason, out.success) == (single.valid, single.reason, single.success)
    assert out.dq_all == single.dq_all  # the same discrete steps: stopping at the stroke's end changes none
    assert out.sim_time == single.sim_time


def test_the_follow_through_is_se3_equivariant(drawer_scene):
    """The same action in the object frame opens the drawer as far wherever the object is."""
    part = drawer_link(drawer_scene.object_model)
    dqs = []
    for seed in range(3):
        state = ObjectState(X_WO=random_pose(10 + seed))
        out = execute(scene=drawer_scene, action=handle_action(drawer_scene, state, part.link_name, "pulling"),
                      state=state, follow_through=FOLLOW, until=lambda q: part.opened_by(q[part.joint_name]) >= 0.1)
        assert out.follow_through.stop == "goal_reached"
        dqs.append(out.dq)
    # Stated tolerance as for the single stroke (tests/sim/test_rollout): 20 µm.
    assert np.ptp(dqs) < 2e-5, dqs


def test_outcome_json_says_why_it_stopped(drawer_scene):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState()
    out = execute(scene=drawer_scene, action=handle_action(drawer_scene, state, part.link_name, "pulling"),
                  state=state, follow_through=FollowThroughConfig(max_travel=0.04))
    d = out.to_dict()["follow_through"]
    assert d["stop"] == "max_travel" and d["stop"] in STOPS
    # It stops at the first segment end past 4 cm of the part's path (a segment moves it up to ~2 cm).
    assert 0.04 <= d["travel"] < 0.04 + 1.5 * FOLLOW.segment and d["segments"] >= 2, d


@pytest.mark.parametrize("field,value", [("segment", 0.0), ("segment", float("nan")), ("max_travel", -1.0),
                                         ("max_turn_deg", 181.0), ("stall_fraction", 1.5), ("max_force", 0.0),
                                         ("lost_segments", 0), ("lost_segments", 2.5)])
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"follow_through.{field}="):
        FollowThroughConfig(**{field: value})


@pytest.mark.parametrize("angle", [0.7, np.pi - 1e-6])
def test_the_turn_ahead_is_the_measured_turn_scaled_about_its_axis(angle):
    """Half of a turn, twice, is the turn, about the same axis (near a half turn too, where the
    axis cannot be read from R - Rᵀ); a turn below MIN_TURN gives none."""
    from eqv_planner.sim.follow_through import MIN_TURN

    rng = np.random.default_rng(5)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    R = RotationMatrix(AngleAxis(angle, axis)).matrix()
    half = _scaled_rotation(R, 0.5)
    assert np.abs(half @ half - R).max() < 1e-9 and np.abs(half @ axis - axis).max() < 1e-9
    assert abs(np.trace(half) - (1 + 2 * np.cos(angle / 2))) < 1e-9
    small = RotationMatrix(AngleAxis(MIN_TURN / 2, axis)).matrix()
    assert np.array_equal(_scaled_rotation(small, 3.0), np.eye(3))


def test_follow_if_decides_which_engaged_strokes_carry_on(drawer_scene):
    """A goal run carries on only with what its goal asks for: follow_if(part, dq) False keeps the
    engaged stroke a single one; True runs the follow-through with that part and its stroke's dq."""
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState()
    action = handle_action(drawer_scene, state, part.link_name, "pulling")
    seen = []
    refused = execute(scene=drawer_scene, action=action, state=state, follow_through=FOLLOW,
                      follow_if=lambda p, dq: seen.append((p.link_name, dq)) or False)
    assert refused.success and refused.follow_through is None and refused.dq < 0.06
    assert len(seen) == 1 and seen[0][0] == part.link_name and 0.03 < seen[0][1] < 0.06
    taken = execute(scene=drawer_scene, action=action, state=state, follow_through=FOLLOW,
                    follow_if=lambda p, dq: dq > 0)
    assert taken.follow_through is not None and taken.dq > 0.2
