"""Domain types and names shared by every layer; this module imports no Drake.

An `Action` is where and how the gripper acts: a point p_W on the object, the tool orientation
R_WG (columns x_G, y_G, z_G in W; z_G points into the surface, y_G is the fingers' closing axis)
and one of Where2Act's six primitives. An `ObjectState` is where the object is (X_WO) and how it
is articulated (joint name -> value) at the start of a trial.
"""

from dataclasses import dataclass, field

import numpy as np

from eqv_planner.validation import check_rotation, is_real

PRIMITIVES = ("pushing", "pushing-up", "pushing-left", "pulling", "pulling-up", "pulling-left")

# Stroke direction in G for each primitive; push +z_G, pull -z_G, *-left +x_G, *-up +y_G.
STROKE_DIRECTION_G = {
    "pushing": np.array([0.0, 0.0, 1.0]),
    "pushing-up": np.array([0.0, 1.0, 0.0]),
    "pushing-left": np.array([1.0, 0.0, 0.0]),
    "pulling": np.array([0.0, 0.0, -1.0]),
    "pulling-up": np.array([0.0, 1.0, 0.0]),
    "pulling-left": np.array([1.0, 0.0, 0.0]),
}
# Which primitives get the direction check of the success rule (Where2Act: all but pushing).
DIRECTED = {"pushing-up", "pushing-left", "pulling", "pulling-up", "pulling-left"}

# Part kinds, in the order of the part_kind codes of an Observation (0 is the carcass).
PART_KINDS = ("fixed", "door", "drawer")


def check_primitive(primitive: str) -> str:
    if primitive not in PRIMITIVES:
        raise ValueError(f"action.primitive={primitive!r}: allowed {list(PRIMITIVES)}")
    return primitive


@dataclass(frozen=True)
class Action:
    """An interaction: point p_W on the object, tool orientation R_WG, primitive name."""

    p_W: np.ndarray  # (3,) [m], world frame
    R_WG: np.ndarray  # (3, 3) columns x_G, y_G, z_G in W; z_G points into the surface
    primitive: str

    def __post_init__(self) -> None:
        p = np.asarray(self.p_W, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"action.p_W={np.asarray(self.p_W).tolist()}: expected 3 finite numbers [m]")
        object.__setattr__(self, "p_W", p)
        object.__setattr__(self, "R_WG", check_rotation(self.R_WG, field_name="action.R_WG"))
        check_primitive(self.primitive)

    @property
    def stroke_direction_W(self) -> np.ndarray:
        return self.R_WG @ STROKE_DIRECTION_G[self.primitive]


def _identity_pose():
    # Drake is imported only when a default pose is asked for: the type itself stays Drake-free.
    from pydrake.math import RigidTransform

    return RigidTransform()


@dataclass(frozen=True)
class ObjectState:
    """Where the object is and how it is articulated at the start of a trial."""

    X_WO: "RigidTransform" = field(default_factory=_identity_pose)  # noqa: F821 (pydrake.math)
    q: dict = field(default_factory=dict)  # joint name -> value; missing joints are closed (lower limit)


@dataclass
class KindPriorConfig:
    """The part-kind prior's settings, without the part kind (a goal or an evaluated task gives it:
    learning.part_kind.KindPrior.of). The schema of a scenario's task.kind_prior and of evaluate's kind prior;
    learning.part_kind.KindPrior says what each field does; the shipped head's chosen prior is
    {power: 0.125, min_points: 50, handle_power: 1}. Checked here, once, for both."""

    power: float = 0.125
    min_points: int = 0
    handle_power: float = 0.0

    def __post_init__(self) -> None:
        p = self.power
        if not (is_real(p) and p > 0):
            raise ValueError(f"kind_prior.power={p!r}: must be a finite number > 0")
        if not (type(self.min_points) is int and self.min_points >= 0):
            raise ValueError(f"kind_prior.min_points={self.min_points!r}: must be an integer >= 0")
        h = self.handle_power
        if not (is_real(h) and h >= 0):
            raise ValueError(f"kind_prior.handle_power={h!r}: must be a finite number >= 0 (0: off)")
