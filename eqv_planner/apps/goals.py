"""What a goal run's goals mean on an object: GOALS (the part kind, the primitive and the default
amount of each), how far a part must be opened or closed to reach one, and which strokes move a
part the goal's way.

A goal's default amount is for parts the size of the benchmark's (a drawer pulled 15 cm, a door
turned 30°). A part whose range is smaller takes a share of its range instead: a real cabinet's
23° door cannot open 30°, nor is closing it "within 5°" a task when it is open 3°. A task's own
amount is taken as given; check_goal refuses a goal that is no task on the object (no part of its
kind, or an amount out of reach or trivially met).
"""

from __future__ import annotations

GOALS = {  # goal -> (part kind, primitive, default amount in the part's joint units)
    "open_drawer": ("drawer", "pulling", 0.15),  # [m]
    "open_door": ("door", "pulling", 0.5236),  # [rad] (30°)
    "close_drawer": ("drawer", "pushing", 0.02),  # within this of closed
    "close_door": ("door", "pushing", 0.0873),  # [rad] (5°)
    # Fully open: a part of the kind opened to at least `amount` of its range.
    "fully_open_drawer": ("drawer", "pulling", 0.9),  # [fraction of the range]
    "fully_open_door": ("door", "pulling", 0.9),
    "any": ("any", "", 0.0),  # any part moves by the success rule
}
# The shares of its range that open and close goals ask of a small part: one whose SMALL_PART_OPEN
# share is less than its kind's open default (a door under 33°, a drawer under 16.7 cm).
SMALL_PART_OPEN, SMALL_PART_CLOSE = 0.9, 0.1


def goal_threshold(*, goal: str, amount: float, part) -> float:
    """How far open [m] or [rad] `part` must be at least (open goals) or at most (close goals) for
    `goal` with the task's `amount` (0: the goal's default, or for a small part SMALL_PART_OPEN or
    SMALL_PART_CLOSE of its range where that asks less); fully open goals: that share of the range."""
    default, span = GOALS[goal][2], part.upper - part.lower
    if goal.startswith("fully_open"):
        return (amount or default) * span
    if amount:
        return amount
    if SMALL_PART_OPEN * span >= GOALS[f"open_{part.kind}"][2]:
        return default
    return min(default, (SMALL_PART_CLOSE if goal.startswith("close") else SMALL_PART_OPEN) * span)


def goal_reached(*, goal: str, amount: float, model, q: dict, q0: dict, outcome) -> bool:
    """Whether the scenario's goal holds for joint values q (q0: at the start of the run)."""
    if goal == "any":
        return bool(outcome is not None and outcome.success)
    parts = [p for p in model.movable_parts if p.kind == GOALS[goal][0]]
    needed = {p.joint_name: goal_threshold(goal=goal, amount=amount, part=p) for p in parts}
    if not goal.startswith("close"):
        return any(p.opened_by(q[p.joint_name]) >= needed[p.joint_name] for p in parts)
    # close: every part of the kind that was open at the start is back within its threshold
    opened = [p for p in parts if p.opened_by(q0[p.joint_name]) > needed[p.joint_name]] or parts
    return all(p.opened_by(q[p.joint_name]) <= needed[p.joint_name] for p in opened)


def check_goal(*, goal: str, amount: float, model) -> str:
    """Why `goal` with the task's own `amount` is no task on `model`, or "": it has no part of the
    goal's kind, an open amount no part of it can reach, or a close amount at least its range (it
    would hold from any start)."""
    kind = GOALS[goal][0]
    if kind == "any":
        return ""
    spans = [p.upper - p.lower for p in model.movable_parts if p.kind == kind]
    if not spans:
        kinds = sorted({p.kind for p in model.movable_parts})
        return f"task.goal={goal!r}: {model.model_name} has no {kind}; its movable parts are {kinds or 'none'}"
    largest, unit = max(spans), "m" if kind == "drawer" else "rad"
    if not amount or goal.startswith("fully_open"):
        return ""
    if goal.startswith("open") and amount > largest + 1e-9:
        return (f"task.amount={amount!r}: {goal} asks a {kind} open by {amount} {unit} and the {kind}s of "
                f"{model.model_name} open {largest:.4g} {unit} at most; allowed (0, {largest:.4g}], or 0 for "
                "the goal's default")
    if goal.startswith("close") and amount >= largest:
        return (f"task.amount={amount!r}: {goal} asks a {kind} within {amount} {unit} of closed and the {kind}s "
                f"of {model.model_name} open {largest:.4g} {unit} at most, so it holds from any start; allowed "
                f"(0, {largest:.4g}), or 0 for the goal's default")
    return ""


def moved_its_part(outcome, *, goal: str, rollout, model) -> bool:
    """Whether a goal run's stroke (a sim.rollout Outcome) moved a part of the goal's kind the way
    the goal asks (opened it for an open goal, closed it for a close goal) at all: by a quarter of
    the success rule's success_dq (rollout: the RolloutConfig), or by the rule. A try that moved
    nothing, moved another part, moved the part the wrong way or was invalid is one to remember,
    while one that moved the part too little for the rule may be the way on (the next stroke from
    where it left the part)."""
    kind = GOALS[goal][0]
    moved = outcome.success or abs(outcome.dq) >= rollout.success_dq / 4
    if not (outcome.valid and moved):
        return False
    return kind == "any" or (outcome.target_kind == kind
                             and goes_its_way(model.part(link_name=outcome.target_link), outcome.dq, goal=goal))


def goes_its_way(part, dq: float, *, goal: str) -> bool:
    """Whether a joint change dq [m] or [rad] of `part` moves it the way `goal` asks: a part of the
    goal's kind, opened by an open goal or closed by a close goal (what a follow-through carries on)."""
    sign = -1.0 if goal.startswith("close") else 1.0
    return part.kind == GOALS[goal][0] and sign * part.opening * dq > 0
