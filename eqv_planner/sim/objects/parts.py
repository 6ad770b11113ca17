"""Geometry of carcasses, drawers, doors and handles, assembled into links, joints and PartInfo.

Conventions: every front (drawer front, door, fixed panel) of a closed object has its outer face
on the plane x = front.x_front. "inset" fronts sit inside the carcass opening with `gap` all
round; "overlay" fronts sit in front of the carcass (`CLEARANCE` in front of it), `gap` apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .layout import (
    Cell,
    Leaf,
    Rect,
    Split,
    clear_distance,
    door_candidates,
    hinge_axis,
    opposite,
    resolve_cells,
    sweep_extremes,
    u_direction,
    zone,
)
from .sdf import Geom, Joint, Link, box, cylinder
from .types import PartInfo

CLEARANCE = 0.0015  # overlay fronts stand this far in front of the carcass: never in contact
TRAY_T = 0.01  # drawer tray panel thickness
DOOR_MIN_UPPER = 1.4  # a door whose clear swing is less than this gets another hinge or kind
MARGIN = 0.001  # kept between any two parts' swept footprints

COLORS = {
    "carcass": (0.78, 0.70, 0.58, 1.0),
    "shelf": (0.70, 0.62, 0.50, 1.0),
    "panel": (0.22, 0.22, 0.26, 1.0),
    "decor": (0.85, 0.85, 0.82, 1.0),
    "door": (0.45, 0.62, 0.80, 1.0),
    "drawer": (0.86, 0.60, 0.40, 1.0),
    "tray": (0.62, 0.52, 0.42, 1.0),
    "handle": (0.30, 0.30, 0.33, 1.0),
}


@dataclass(frozen=True)
class HandleSpec:
    """How handles look. kind: bar_h (along y), bar_v (along z), knob or none (recessed)."""

    kind: str
    shape: str = "box"  # bar cross-section: "box" or "cylinder"
    thickness: float = 0.015  # bar cross-section (a parallel gripper pinches across it)
    standoff: float = 0.03  # clear space between the front face and the bar
    length_frac: float = 0.4  # bar length / the front's extent along the bar
    edge_offset: float = 0.04  # doors: free edge to the handle's near side
    knob_radius: float = 0.018
    height: float | None = None  # preferred handle height (z_O) on tall side-hinged doors


@dataclass(frozen=True)
class Motion:
    """Joint parameters of one kind of movable part."""

    upper: float  # doors: upper limit [rad]; drawers: travel as a fraction of the tray depth
    damping: float
    friction: float
    mass: tuple[float, float]  # the link mass is density x volume, clamped to this range [kg]
    density: float = 600.0


@dataclass
class Front:
    """Where the fronts are: the output of a carcass builder, the input of `assemble`."""

    style: str  # "inset" | "overlay"
    x_front: float  # outer face of closed fronts
    x_carcass: float  # front edge of carcass panels and dividers (inset: == x_front)
    x_cavity_back: float  # front face of the back panel
    area: Rect  # the area split into cells
    interior: Rect  # the carcass opening (cavities never extend past it)
    t_front: float
    t_div: float
    gap: float

    @property
    def sep(self) -> float:
        """Width between neighbouring cells: the dividers (inset) or the gaps (overlay)."""
        return self.t_div if self.style == "inset" else self.gap

    def front_rect(self, cell: Cell) -> Rect:
        """Outline of the closed front of a movable part in `cell`."""
        return cell.rect.shrunk(self.gap) if self.style == "inset" else cell.rect


@dataclass
class Design:
    """Everything a family decides; `assemble` turns it into links and joints."""

    fixed: list[Geom]  # carcass geometry (in O) apart from what the front layout adds
    front: Front
    tree: Split | Leaf
    handles: dict[str, HandleSpec]  # by movable kind: "door", "drawer"
    motion: dict[str, Motion]  # by movable kind
    mu: float
    carcass_mass: tuple[float, float] = (8.0, 120.0)
    carcass_density: float = 500.0
    protrusions: list[Rect] = field(default_factory=list)  # fixed things in front of x_front
    tray_height_frac: float = 0.7
    rgba: dict[str, tuple] = field(default_factory=dict)  # colour overrides by part kind

    def color(self, kind: str) -> tuple:
        return self.rgba.get(kind, COLORS[kind])


def box_carcass(*, x_back: float, x_front: float, y0: float, y1: float, z0: float, z1: float,
                style: str, t_wall: float, t_back: float, t_front: float, t_div: float,
                gap: float, rgba: tuple, top_gap: bool = False,
                side_gap: bool = False) -> tuple[list[Geom], Front]:
    """An open-fronted box (back, sides, top, bottom) and the front area in front of it.

    top_gap / side_gap: something fixed sits right above / beside the overlay front area (a
    worktop, table legs), so keep `gap` to it there as between parts.
    """
    x_c = x_front if style == "inset" else x_front - CLEARANCE - t_front
    xb = x_back + t_back
    g = [
        box("back", (x_back, y0, z0), (xb, y1, z1), rgba),
        box("side_l", (xb, y0, z0), (x_c, y0 + t_wall, z1), rgba),
        box("side_r", (xb, y1 - t_wall, z0), (x_c, y1, z1), rgba),
        box("bottom", (xb, y0 + t_wall, z0), (x_c, y1 - t_wall, z0 + t_wall), rgba),
        box("top", (xb, y0 + t_wall, z1 - t_wall), (x_c, y1 - t_wall, z1), rgba),
    ]
    interior = Rect(y0 + t_wall, y1 - t_wall, z0 + t_wall, z1 - t_wall)
    if style == "inset":
        area = interior
    else:
        sg = gap if side_gap else 0.0
        area = Rect(y0 + sg, y1 - sg, z0, z1 - (gap if top_gap else 0.0))
    return g, Front(style, x_front, x_c, xb, area, interior, t_front, t_div, gap)


# --- handles ---------------------------------------------------------------------------------

def handle_geoms(*, spec: HandleSpec, rect: Rect, x_face: float, free_side: str | None,
                 rgba: tuple) -> tuple[list[Geom], str]:
    """Handle geometry (in O) on a front `rect` whose outer face is at x_face, and the handle
    kind actually built (a bar that does not fit becomes a knob)."""
    kind = spec.kind
    if kind == "none":
        return [], "none"
    if kind in ("bar_h", "bar_v"):
        geoms = _bar(spec, rect, x_face, free_side, rgba)
        if geoms is not None:
            return geoms, kind
        kind = "knob"
    return _knob(spec, rect, x_face, free_side, rgba), kind


def _bar(spec: HandleSpec, rect: Rect, x_face: float, free_side: str | None, rgba):
    along = "y" if spec.kind == "bar_h" else "z"
    extent = rect.w if along == "y" else rect.h
    side_hinged = free_side in ("left", "right")
    along_hinge = free_side is not None and (along == "z") == side_hinged
    l_max = 0.6 if along_hinge else 0.4
    length = min(max(spec.length_frac * extent, 0.08), l_max, extent - 0.04)
    if length < 0.08:
        return None
    t, s = spec.thickness, spec.standoff
    cy, cz = rect.center
    if free_side is not None:
        ud = u_direction(opposite(free_side))  # from the hinge toward the free edge
        w = rect.w if side_hinged else rect.h
        half_u = length / 2 if not along_hinge else t / 2
        u_free = rect.edge(free_side)
        c_u = u_free - (ud[1] + ud[2]) * (spec.edge_offset + half_u)
        if not along_hinge and spec.edge_offset + 2 * half_u > 0.85 * w:
            return None
        if side_hinged:
            cy = c_u
            if spec.height is not None and rect.h > 0.8:
                half_z = length / 2 if along_hinge else t / 2
                cz = float(np.clip(spec.height, rect.z0 + half_z + 0.03, rect.z1 - half_z - 0.03))
        else:
            cz = c_u
    xb = x_face + s + t / 2
    if spec.shape == "cylinder":
        bar = cylinder("handle_bar", center=(xb, cy, cz), radius=t / 2, length=length,
                       axis=along, rgba=rgba)
        post_x1 = xb
    else:
        size = (t, length, t) if along == "y" else (t, t, length)
        bar = Geom("handle_bar", "box", size, (xb, cy, cz), rgba)
        post_x1 = x_face + s
    p = max(0.008, 0.7 * t)
    geoms = [bar]
    for i, sgn in enumerate((-1, 1)):
        off = sgn * (length / 2 - p / 2 - 0.004)
        py, pz = (cy + off, cz) if along == "y" else (cy, cz + off)
        geoms.append(box(f"handle_post{i}", (x_face, py - p / 2, pz - p / 2),
                         (post_x1, py + p / 2, pz + p / 2), rgba))
    return geoms


def _knob(spec: HandleSpec, rect: Rect, x_face: float, free_side: str | None, rgba):
    r = min(spec.knob_radius, 0.3 * min(rect.w, rect.h))
    cy, cz = rect.center
    if free_side is not None:
        ud = u_direction(opposite(free_side))
        c_u = rect.edge(free_side) - (ud[1] + ud[2]) * (spec.edge_offset + r)
        if free_side in ("left", "right"):
            cy = c_u
            if spec.height is not None and rect.h > 0.8:
                cz = float(np.clip(spec.height, rect.z0 + 0.05, rect.z1 - 0.05))
        else:
            cz = c_u
    stem = spec.standoff * 0.7
    head = 0.015
    return [
        cylinder("knob_stem", center=(x_face + stem / 2, cy, cz), radius=0.45 * r, length=stem,
                 axis="x", rgba=rgba),
        cylinder("knob_head", center=(x_face + stem + head / 2, cy, cz), radius=r, length=head,
                 axis="x", rgba=rgba),
    ]


# --- assembling ------------------------------------------------------------------------------

@dataclass
class _Movable:
    kind: str  # "door" | "drawer"
    geoms: list[Geom]  # in O
    origin: np.ndarray  # joint point in O
    axis: np.ndarray
    upper: float
    hinge: str | None
    handle: str
    rect: Rect  # the front's outline
    cross: float = 0.0  # doors: how far the swing reaches across the hinge edge


def assemble(*, design: Design) -> tuple[list[Link], list[Joint], list[PartInfo]]:
    fr = design.front
    res = resolve_cells(tree=design.tree, area=fr.area, sep=fr.sep)
    fixed = list(design.fixed)
    protrusions = list(design.protrusions)
    for i, r in enumerate(res.panels):
        x0 = fr.x_front - fr.t_front if fr.style == "inset" else fr.x_carcass
        fixed.append(box(f"panel{i}", (x0, r.y0, r.z0), (fr.x_front, r.y1, r.z1),
                         design.color("panel")))
    for i, d in enumerate(res.dividers):
        fixed.append(_divider(f"divider{i}", d, fr, design.color("carcass")))

    movable_cells = [c for c in res.cells if c.leaf.kind in ("door", "drawer")]
    zones: list[Rect] = []
    parts: list[_Movable] = []
    for c in res.cells:
        kind = c.leaf.kind
        if kind == "door":
            others = [o.rect for o in movable_cells if o is not c]
            door = _door(c, design, blockers=others + zones + protrusions)
            if door is not None:
                parts.append(door)
                zones.append(zone(front=door.rect, side=door.hinge, depth=door.cross + MARGIN))
                fixed += _shelves(c, fr, design, x_max=fr.x_front - fr.t_front - 0.006)
                continue
            kind = c.leaf.fallback
            if kind != "drawer":
                movable_cells.remove(c)
        if kind == "drawer":
            parts.append(_drawer(c, design))
        elif kind == "open":
            fixed += _shelves(c, fr, design, x_max=fr.x_carcass - 0.01)
        elif kind == "panel" and c.leaf.knobs:
            knobs, rects = _panel_knobs(c, fr, design)
            fixed += knobs
            protrusions += rects
    if not parts:
        raise AssertionError("a procedural object must have at least one movable part")
    return _links_joints_parts(design, fixed, parts)


def _divider(name: str, d, fr: Front, rgba) -> Geom:
    half = fr.t_div / 2
    x0, x1 = fr.x_cavity_back, fr.x_carcass
    if d.axis == "y":
        z0, z1 = max(d.span.z0, fr.interior.z0), min(d.span.z1, fr.interior.z1)
        return box(name, (x0, d.pos - half, z0), (x1, d.pos + half, z1), rgba)
    y0, y1 = max(d.span.y0, fr.interior.y0), min(d.span.y1, fr.interior.y1)
    return box(name, (x0, y0, d.pos - half), (x1, y1, d.pos + half), rgba)


def _cavity(c: Cell, fr: Front) -> Rect:
    """The open box behind a cell, between dividers and carcass walls."""
    inner = max(0.0, (fr.t_div - fr.sep) / 2)
    r = c.rect
    edges = {}
    for side, sign in (("left", 1), ("right", -1), ("bottom", 1), ("top", -1)):
        edges[side] = fr.interior.edge(side) if c.on_boundary[side] else r.edge(side) + sign * inner
    return Rect(edges["left"], edges["right"], edges["bottom"], edges["top"])


def _drawer(c: Cell, design: Design) -> _Movable:
    fr = design.front
    r = fr.front_rect(c)
    x_back_face = fr.x_front - fr.t_front
    col = design.color("drawer")
    geoms = [box("front", (x_back_face, r.y0, r.z0), (fr.x_front, r.y1, r.z1), col)]
    k = _cavity(c, fr)
    cd = fr.gap + 0.002
    ty0, ty1, tz0 = k.y0 + cd, k.y1 - cd, k.z0 + cd
    tz1 = tz0 + max(design.tray_height_frac * (k.h - 2 * cd), 2 * TRAY_T)
    x_tf = x_back_face
    x_tb = fr.x_cavity_back + 0.006
    tc = design.color("tray")
    geoms += [
        box("tray_side_l", (x_tb, ty0, tz0), (x_tf, ty0 + TRAY_T, tz1), tc),
        box("tray_side_r", (x_tb, ty1 - TRAY_T, tz0), (x_tf, ty1, tz1), tc),
        box("tray_back", (x_tb, ty0 + TRAY_T, tz0), (x_tb + TRAY_T, ty1 - TRAY_T, tz1), tc),
        box("tray_bottom", (x_tb + TRAY_T, ty0 + TRAY_T, tz0), (x_tf, ty1 - TRAY_T, tz0 + TRAY_T),
            tc),
    ]
    hg, handle = handle_geoms(spec=design.handles["drawer"], rect=r, x_face=fr.x_front,
                              free_side=None, rgba=design.color("handle"))
    cy, cz = r.center
    upper = round(design.motion["drawer"].upper * (x_tf - x_tb), 4)
    return _Movable("drawer", geoms + hg, np.array([fr.x_front, cy, cz]),
                    np.array([1.0, 0.0, 0.0]), upper, None, handle, r)


def _door(c: Cell, design: Design, *, blockers: list[Rect]) -> _Movable | None:
    """The door of cell c on the first of door_candidates(c) whose swing keeps clear of
    `blockers` up to at least DOOR_MIN_UPPER (its limit is cut to what stays clear), or None."""
    fr = design.front
    spec = design.handles["door"]
    for hinge in door_candidates(c):
        upper = design.motion["door"].upper
        if hinge == "bottom":
            upper = min(upper, math.floor(np.pi / 2 * 1e4) / 1e4)  # past horizontal it hangs
        free = opposite(hinge)
        if fr.style == "inset":
            room = fr.gap
        else:
            room = np.inf if c.on_boundary[free] else fr.gap / 2
        extra = 0.0
        for _ in range(6):  # thick doors: widen the free-edge gap until the corner clears it
            rect = fr.front_rect(c).moved(free, extra)
            geoms, handle, origin = _door_geoms(rect, hinge, fr, spec, design)
            pts = np.concatenate([g.corners() for g in geoms]) - origin
            th, cross, over = sweep_extremes(points_hinge=pts, side=hinge, upper=upper, n=401)
            need = 1.25 * over[-1] + 0.0005
            if need <= room + extra:
                break
            extra = need - room + 0.0005
        else:
            continue
        clear = clear_distance(front=rect, side=hinge, blockers=blockers)
        ok = cross < clear - MARGIN
        fit = float(th[ok][-1]) if ok.any() else 0.0
        min_upper = min(DOOR_MIN_UPPER, upper)
        if fit < min_upper - 1e-9:
            continue
        if fit < upper:
            upper = math.floor(fit * 1e4) / 1e4
        return _Movable("door", geoms, origin, hinge_axis(hinge), upper, hinge, handle, rect,
                        float(cross[th <= upper + 1e-12][-1]))
    return None


def _door_geoms(rect: Rect, hinge: str, fr: Front, spec: HandleSpec, design: Design):
    x0 = fr.x_front - fr.t_front
    geoms = [box("panel", (x0, rect.y0, rect.z0), (fr.x_front, rect.y1, rect.z1),
                 design.color("door"))]
    hg, handle = handle_geoms(spec=spec, rect=rect, x_face=fr.x_front, free_side=opposite(hinge),
                              rgba=design.color("handle"))
    cy, cz = rect.center
    e = rect.edge(hinge)
    origin = np.array([fr.x_front, e, cz]) if hinge in ("left", "right") else np.array(
        [fr.x_front, cy, e])
    return geoms + hg, handle, origin


def _shelves(c: Cell, fr: Front, design: Design, *, x_max: float) -> list[Geom]:
    k = _cavity(c, fr)
    n = min(c.leaf.shelves, int(k.h / 0.25))
    out = []
    for i in range(n):
        z = k.z0 + (i + 1) * k.h / (n + 1)
        out.append(box(f"shelf{c.order}_{i}", (fr.x_cavity_back, k.y0, z - fr.t_div / 2),
                       (x_max, k.y1, z + fr.t_div / 2), design.color("shelf")))
    return out


def _panel_knobs(c: Cell, fr: Front, design: Design) -> tuple[list[Geom], list[Rect]]:
    n = c.leaf.knobs
    r = c.rect
    rad = min(0.018, 0.25 * min(r.w, r.h))
    geoms, rects = [], []
    horizontal = r.w >= r.h
    for i in range(n):
        f = (i + 1) / (n + 1)
        cy, cz = (r.y0 + f * r.w, (r.z0 + r.z1) / 2) if horizontal else (
            (r.y0 + r.y1) / 2, r.z0 + f * r.h)
        geoms.append(cylinder(f"dial{c.order}_{i}", center=(fr.x_front + 0.01, cy, cz),
                              radius=rad, length=0.02, axis="x", rgba=design.color("decor")))
        rects.append(Rect(cy - rad, cy + rad, cz - rad, cz + rad))
    return geoms, rects


def _links_joints_parts(design: Design, fixed: list[Geom], parts: list[_Movable]):
    base = Link("base_link", np.zeros(3), _mass(fixed, design.carcass_mass,
                                                 design.carcass_density), _unique(fixed))
    links, joints = [base], []
    infos = [PartInfo(part_id=0, link_name="base_link", kind="fixed")]
    for pid, p in enumerate(parts, start=1):
        m = design.motion[p.kind]
        name = f"{p.kind}_{pid}"
        jname = f"{name}_joint"
        local = [Geom(g.name, g.shape, g.size, tuple(np.asarray(g.center) - p.origin), g.rgba,
                      g.rpy) for g in p.geoms]
        links.append(Link(name, p.origin.copy(), _mass(p.geoms, m.mass, m.density), local))
        jkind = "revolute" if p.kind == "door" else "prismatic"
        joints.append(Joint(jname, jkind, "base_link", name, p.axis, 0.0, p.upper, m.damping,
                            m.friction))
        infos.append(PartInfo(
            part_id=pid, link_name=name, kind=p.kind, joint_name=jname, joint_kind=jkind,
            axis_O=p.axis.copy(), p_OAxis=p.origin.copy(), lower=0.0, upper=p.upper,
            damping=m.damping, friction=m.friction, hinge_side=p.hinge, handle=p.handle))
    return links, joints, infos


def _mass(geoms: list[Geom], bounds: tuple[float, float], density: float) -> float:
    v = sum(g.volume() for g in geoms)
    return round(float(np.clip(density * v, *bounds)), 4)


def _unique(geoms: list[Geom]) -> list[Geom]:
    seen: dict[str, int] = {}
    out = []
    for g in geoms:
        n = seen.get(g.name, 0)
        seen[g.name] = n + 1
        out.append(g if n == 0 else Geom(f"{g.name}_{n}", g.shape, g.size, g.center, g.rgba,
                                         g.rpy))
    return out
