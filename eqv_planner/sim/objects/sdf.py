"""SDFormat writing for procedural objects: boxes and cylinders only (fast point contact).

All link frames are axis-aligned with the object frame O (identity rotation), and each movable
link's frame sits on its joint, so joint axes and poses written here are directly those in O.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Derivative gain of the velocity servo that stands in for dry joint friction (Drake has none,
# drake#18932): with p = 0 and the desired state fed zeros, the actuator force is
# clamp(-d·v, ±friction), i.e. Coulomb friction regularised below |v| = friction / d.
# 200 keeps that band under ~3 cm/s (drawers) or ~0.005 rad/s (doors); SAP treats it implicitly.
FRICTION_SERVO_D = 200.0

RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class Geom:
    """A box (size = full extents) or a cylinder (size = (radius, length) along its local z)."""

    name: str
    shape: str  # "box" | "cylinder"
    size: tuple[float, ...]
    center: tuple[float, float, float]  # in the link frame
    rgba: RGBA
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def volume(self) -> float:
        if self.shape == "box":
            return float(np.prod(self.size))
        r, length = self.size
        return float(np.pi * r * r * length)

    def half_extents(self) -> np.ndarray:
        """Half extents of the axis-aligned bounding box in the link frame."""
        if self.shape == "box":
            local = np.array(self.size, float) / 2
        else:
            r, length = self.size
            local = np.array([r, r, length / 2])
        return np.abs(rpy_matrix(self.rpy)) @ local

    def corners(self) -> np.ndarray:
        """(8, 3) corners of the bounding box in the link frame (exact for boxes)."""
        h = self.half_extents()
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return np.asarray(self.center) + signs * h


def box(name: str, lo, hi, rgba: RGBA) -> Geom:
    """A box from its min and max corners (in the link frame)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    if np.any(hi - lo <= 0):
        raise AssertionError(f"degenerate box {name}: lo={lo}, hi={hi}")
    return Geom(name, "box", tuple(hi - lo), tuple((lo + hi) / 2), rgba)


def cylinder(name: str, *, center, radius: float, length: float, axis: str, rgba: RGBA) -> Geom:
    rpy = {"x": (0.0, np.pi / 2, 0.0), "y": (np.pi / 2, 0.0, 0.0), "z": (0.0, 0.0, 0.0)}[axis]
    return Geom(name, "cylinder", (radius, length), tuple(np.asarray(center, float)), rgba, rpy)


def rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass
class Link:
    name: str
    origin_O: np.ndarray  # link frame origin in O (rotation is identity)
    mass: float
    geoms: list[Geom] = field(default_factory=list)


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str  # "revolute" | "prismatic"
    parent: str
    child: str
    axis: np.ndarray  # unit, in the child (= O-aligned) frame
    lower: float
    upper: float
    damping: float
    friction: float


def inertia(geoms: list[Geom], mass: float) -> tuple[np.ndarray, np.ndarray]:
    """(COM, 3x3 rotational inertia about the COM) for `mass` spread uniformly over the volumes."""
    vols = np.array([g.volume() for g in geoms])
    masses = mass * vols / vols.sum()
    centers = np.array([g.center for g in geoms], float)
    com = masses @ centers / mass
    total = np.zeros((3, 3))
    for g, m, c in zip(geoms, masses, centers):
        if g.shape == "box":
            a, b, h = g.size
            local = m / 12 * np.diag([b * b + h * h, a * a + h * h, a * a + b * b])
        else:
            r, length = g.size
            ixx = m * (3 * r * r + length * length) / 12
            local = np.diag([ixx, ixx, m * r * r / 2])
        rot = rpy_matrix(g.rpy)
        d = c - com
        total += rot @ local @ rot.T + m * (d @ d * np.eye(3) - np.outer(d, d))
    return com, total


def _f(v: float) -> str:
    # Rounding to 0.1 nm keeps float noise (1e-17) out of the text; + 0.0 turns -0.0 into 0.
    return format(round(float(v), 10) + 0.0, ".12g")


def _v(vs) -> str:
    return " ".join(_f(v) for v in vs)


def _geometry(g: Geom) -> str:
    if g.shape == "box":
        return f"<box><size>{_v(g.size)}</size></box>"
    return f"<cylinder><radius>{_f(g.size[0])}</radius><length>{_f(g.size[1])}</length></cylinder>"


def _link_text(link: Link, mu: float) -> str:
    com, inr = inertia(link.geoms, link.mass)
    out = [
        f'    <link name="{link.name}">',
        f"      <pose>{_v(link.origin_O)} 0 0 0</pose>",
        "      <inertial>",
        f"        <pose>{_v(com)} 0 0 0</pose>",
        f"        <mass>{_f(link.mass)}</mass>",
        "        <inertia>"
        f"<ixx>{_f(inr[0, 0])}</ixx><ixy>{_f(inr[0, 1])}</ixy><ixz>{_f(inr[0, 2])}</ixz>"
        f"<iyy>{_f(inr[1, 1])}</iyy><iyz>{_f(inr[1, 2])}</iyz><izz>{_f(inr[2, 2])}</izz>"
        "</inertia>",
        "      </inertial>",
    ]
    for g in link.geoms:
        pose = f"<pose>{_v(g.center)} {_v(g.rpy)}</pose>"
        geo = f"<geometry>{_geometry(g)}</geometry>"
        out.append(
            f'      <collision name="{g.name}">{pose}{geo}<drake:proximity_properties>'
            f"<drake:mu_dynamic>{_f(mu)}</drake:mu_dynamic>"
            f"<drake:mu_static>{_f(mu)}</drake:mu_static>"
            "</drake:proximity_properties></collision>"
        )
        out.append(
            f'      <visual name="{g.name}">{pose}{geo}'
            f"<material><diffuse>{_v(g.rgba)}</diffuse></material></visual>"
        )
    out.append("    </link>")
    return "\n".join(out)


def _joint_text(j: Joint) -> str:
    # effort = friction: a non-zero effort makes Drake add an actuator (the friction servo);
    # effort 0 keeps the joint passive.
    gains = (f'\n      <drake:controller_gains p="0" d="{_f(FRICTION_SERVO_D)}"/>'
             if j.friction > 0 else "")
    return (
        f'    <joint name="{j.name}" type="{j.kind}">\n'
        f"      <parent>{j.parent}</parent>\n"
        f"      <child>{j.child}</child>\n"
        f"      <axis>\n"
        f"        <xyz>{_v(j.axis)}</xyz>\n"
        f"        <limit><lower>{_f(j.lower)}</lower><upper>{_f(j.upper)}</upper>"
        f"<effort>{_f(j.friction)}</effort></limit>\n"
        f"        <dynamics><damping>{_f(j.damping)}</damping></dynamics>\n"
        f"      </axis>{gains}\n"
        f"    </joint>"
    )


def model_sdf(*, name: str, links: list[Link], joints: list[Joint], mu: float,
              collision_filter: bool = True) -> str:
    """The full SDFormat text of one model."""
    body = [_link_text(link, mu) for link in links] + [_joint_text(j) for j in joints]
    if collision_filter:
        members = "".join(f"<drake:member>{link.name}</drake:member>" for link in links)
        body.append(
            f'    <drake:collision_filter_group name="{name}_self">{members}'
            f"<drake:ignored_collision_filter_group>{name}_self"
            "</drake:ignored_collision_filter_group></drake:collision_filter_group>"
        )
    return (
        '<?xml version="1.0"?>\n<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n'
        f'  <model name="{name}">\n' + "\n".join(body) + "\n  </model>\n</sdf>\n"
    )
