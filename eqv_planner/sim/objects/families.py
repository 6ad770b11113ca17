"""The procedural object families. Each turns seeded draws into a `Design`.

Every family's docstring lists its parameters (the names `ObjectSpec.params` may override); the
schema next to it gives each one's allowed values. Shared parameters, in most families:
width, height, depth, front_style (inset | overlay), gap, front_thickness, panel_thickness,
handle, handle_shape, handle_thickness, handle_standoff, handle_length, handle_edge_offset,
door_upper, door_damping, door_friction, drawer_open_frac, drawer_damping, drawer_friction,
surface_mu (not sampled: 1.0 unless overridden).
Hinge sides: left = -y_O, right = +y_O (as seen standing in front of the object), top, bottom.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from .body import (
    BASE,
    HANDLE_DETAIL,
    SURFACE,
    cabinet_body,
    construction,
    dims,
    door_motion,
    door_params,
    drawer_motion,
    drawer_params,
    fit_count,
    handle_params,
    handle_spec,
)
from .layout import Leaf, Split
from .params import Choice, Draw, ParamDef, Range
from .parts import COLORS, Design, box_carcass
from .sdf import box

WHITE = (0.93, 0.93, 0.94, 1.0)
STEEL = (0.72, 0.73, 0.76, 1.0)
DARK = (0.25, 0.25, 0.28, 1.0)


@dataclass(frozen=True)
class Family:
    """A named generator: `generate(draw) -> Design` with its parameter `schema`."""

    name: str
    generate: Callable[[Draw], Design]
    schema: dict[str, ParamDef]

    @property
    def doc(self) -> str:
        return self.generate.__doc__ or ""


def _handles(d: Draw, *, door: str | None = None, drawer: str | None = None,
             height: float | None = None, knob_radius: float | None = None) -> dict:
    spec = handle_spec(d, "none", height=height, knob_radius=knob_radius)
    return {"door": replace(spec, kind=door or "none"),
            "drawer": replace(spec, kind=drawer or "none")}


def _count_then_size(d: Draw, count: str, size: str, *, need, prefer, weights=None,
                     optional: bool = False):
    """Draw `count`, then `size` >= need(count), sampled in the range prefer(count) (lo, hi).

    An overridden size limits the counts that can be drawn, so an override never conflicts with
    a sampled value (which would make a spec fail for some seeds only).
    """
    cap = d.overrides.get(size)
    dfn = d.schema[count]
    why = f"{size}={cap} has no room for more"
    if isinstance(dfn, Choice):
        opts = tuple(c for c in dfn.options if cap is None or need(c) <= cap)
        w = None if weights is None else tuple(weights[dfn.options.index(c)] for c in opts)
        n = d(count, options=opts or dfn.options[:1], weights=w, why=why)
    else:
        fits = [c for c in range(int(dfn.lo), int(dfn.hi) + 1) if cap is None or need(c) <= cap]
        hi = max(fits, default=int(dfn.lo))
        n = d.optional(count, hi=hi, why=why) if optional else d(count, hi=hi, why=why)
    k = 1 if n is None else n
    slo, shi = prefer(k)
    value = d(size, lo=need(k), sample_lo=slo, sample_hi=shi,
              why=f"{count}={k} needs {size} >= {need(k):.3f}")
    return n, value


def _check_fit(n: int, extent: float, min_size: float, sep: float, what: str) -> None:
    if n * min_size + (n - 1) * sep > extent:  # the need() bounds are meant to prevent this
        raise AssertionError(f"{n} {what} of {min_size} m do not fit in {extent:.4f} m")


def _equal(n: int, leaf_fn) -> list:
    return [(1.0, leaf_fn(i)) for i in range(n)]


# --- drawer_chest ----------------------------------------------------------------------------

CHEST = {
    **dims((0.4, 1.2), (0.3, 1.3), (0.35, 0.6)),
    "rows": Range(1, 6, "rows of drawers", integer=True, sample=(2, 5)),
    "cols": Choice((1, 2, 3), "drawers per row", (0.65, 0.35, 0.0)),
    "top_split": Choice((False, True), "top row of a one-column chest split in two (rows >= 3)",
                        (0.7, 0.3)),
    "graduated": Choice((False, True), "lower drawers taller than upper ones"),
    **BASE,
    "worktop": Choice((False, True), "an overhanging top slab", (0.7, 0.3)),
    **construction(),
    **handle_params(weights=(0.5, 0.1, 0.3, 0.1)),
    **HANDLE_DETAIL, **drawer_params(), **SURFACE,
}


def drawer_chest(d: Draw) -> Design:
    """Chest of drawers: rows of drawers, one to three per row, on a plinth, feet or the floor.

    Parameters: width, height, depth, rows (1..6), cols (drawers per row, 1..3), top_split,
    graduated, base, base_height, worktop, front_style, gap, front_thickness, panel_thickness,
    handle, handle_shape, handle_thickness, handle_standoff, handle_length, handle_edge_offset,
    drawer_open_frac, drawer_damping, drawer_friction, surface_mu.
    Exactly one drawer: {"rows": 1, "cols": 1} (add "handle": "bar_h" for a bar to pull).
    """
    # Sampled drawers are 12..35 cm tall and 30+ cm wide.
    rows, H = _count_then_size(d, "rows", "height", need=lambda r: 0.21 + 0.105 * r,
                               prefer=lambda r: (max(0.5 if r > 1 else 0.3, 0.21 + 0.14 * r),
                                                 0.25 + 0.35 * r))
    cols, W = _count_then_size(d, "cols", "width", need=lambda c: 0.06 + 0.175 * c,
                               prefer=lambda c: (0.06 + 0.33 * c, None),
                               weights=(0.65, 0.35 if rows <= 3 else 0.0, 0.0))
    D = d("depth")
    base, base_h, worktop = d("base"), d("base_height"), d("worktop")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base=base, base_h=base_h,
                                      worktop=worktop)
    _check_fit(rows, front.area.h, 0.08, front.sep, "rows")
    _check_fit(cols, front.area.w, 0.15, front.sep, "columns")
    split_top = d("top_split") if rows >= 3 and cols == 1 else False
    graduated = d("graduated")

    def row(i: int):
        n = 2 if (split_top and i == rows - 1) else cols
        return Leaf("drawer") if n == 1 else Split("y", _equal(n, lambda _: Leaf("drawer")))

    tree = Split("z", [(1.0 + (0.15 * (rows - 1 - i) if graduated else 0.0), row(i))
                       for i in range(rows)])
    handle = d("handle")
    return Design(fixed=fixed, front=front, tree=tree, handles=_handles(d, drawer=handle),
                  motion={"drawer": drawer_motion(d)}, mu=d("surface_mu"), protrusions=prot)


# --- storage_cabinet -------------------------------------------------------------------------

CABINET = {
    **dims((0.4, 1.6), (0.4, 2.0), (0.3, 0.65)),
    "cols": Choice((1, 2, 3), "columns of parts", (0.4, 0.4, 0.2)),
    "rows": Range(1, 4, "rows in every column (default: each column draws 1..4)", integer=True),
    "part_kinds": Choice(("mixed", "drawers", "doors"), "what the cells hold", (0.7, 0.1, 0.2)),
    "flaps": Choice((False, True), "allow top/bottom-hinged flap doors on the top/bottom row",
                    (0.7, 0.3)),
    "hinge": Choice(("left", "right"), "hinge side of doors free on both sides"),
    "shelves": Range(0, 2, "fixed shelves behind each tall door", integer=True),
    **BASE,
    "worktop": Choice((False, True), "an overhanging top slab (it blocks top flaps)",
                      (0.7, 0.3)),
    **construction(),
    **handle_params(weights=(0.4, 0.35, 0.2, 0.05)),
    **HANDLE_DETAIL, **door_params(), **drawer_params(), **SURFACE,
}


def storage_cabinet(d: Draw) -> Design:
    """Storage cabinet: columns of cells, each a drawer or a door (part_kinds=mixed), a grid.

    Side doors hinge on an outer edge of the cabinet (flaps=True: top/bottom-row cells of flap
    shape hinge top/bottom first). A door with no outer edge (a middle column) hinges on an inner
    edge only if its swing clears the neighbour for at least 1.4 rad (its limit is cut to what
    clears); otherwise it becomes a drawer (an open niche when part_kinds="doors").
    Parameters: width, height, depth, cols (1..3), rows (1..4, all columns), part_kinds
    (mixed | drawers | doors), flaps, hinge (left | right), shelves, base, base_height, worktop,
    front_style, gap, front_thickness, panel_thickness, handle, handle_shape, handle_thickness,
    handle_standoff, handle_length, handle_edge_offset, door_upper, door_damping,
    door_friction, drawer_open_frac, drawer_damping, drawer_friction, surface_mu.
    Exactly one side-hinged door: {"rows": 1, "cols": 1, "part_kinds": "doors",
    "flaps": False} (add "handle": "bar_v" and "hinge": "left" to fix those too).
    """
    cols, W = _count_then_size(d, "cols", "width", need=lambda c: 0.06 + 0.175 * c,
                               prefer=lambda c: (0.06 + 0.33 * c, None))
    rows_all, H = _count_then_size(d, "rows", "height", need=lambda r: 0.21 + 0.125 * r,
                                   prefer=lambda r: (0.21 + 0.2 * r, None), optional=True)
    D = d("depth")
    base, base_h = d("base"), d("base_height")
    kinds, flaps, prefer = d("part_kinds"), d("flaps"), d("hinge")
    worktop = d("worktop")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base=base, base_h=base_h,
                                      worktop=worktop)
    area, sep = front.area, front.sep
    _check_fit(cols, area.w, 0.15, sep, "columns")
    max_rows = min(4, fit_count(area.h, 0.1, sep))
    _check_fit(rows_all or 1, area.h, 0.1, sep, "rows")
    shelves = d("shelves")
    columns = []
    n_max = max(1, min(max_rows, 6 // cols, fit_count(area.h, 0.18, sep)))
    # Drawers taller than ~45 cm are not furniture anyone builds.
    n_min = min(n_max, math.ceil((area.h + sep) / (0.45 + sep))) if kinds == "drawers" else 1
    for _ in range(cols):
        u = d.u()
        n = rows_all if rows_all is not None else n_min + min(int(u * (n_max - n_min + 1)),
                                                              n_max - n_min)
        weights = [0.7 + 0.6 * d.u() for _ in range(n)]
        hs = np.array(weights) / sum(weights) * (area.h - (n - 1) * sep)
        cells = []
        for h in hs:
            p_door = 0.15 if h < 0.25 else (0.5 if h < 0.45 else 1.0)
            u = d.u()
            kind = {"drawers": "drawer", "doors": "door"}.get(kinds) or (
                "door" if u < p_door else "drawer")
            cells.append(Leaf(kind, fallback="open" if kinds == "doors" else "drawer",
                              prefer=prefer, flaps=flaps, shelves=shelves))
        columns.append(Split("z", list(zip(weights, cells))))
    tree = Split("y", [(1.0, c) for c in columns])
    handle = d("handle")
    return Design(fixed=fixed, front=front, tree=tree,
                  handles=_handles(d, door=handle, drawer=handle, height=d.uniform(0.9, 1.2)),
                  motion={"door": door_motion(d), "drawer": drawer_motion(d)},
                  mu=d("surface_mu"), protrusions=prot)


# --- wardrobe --------------------------------------------------------------------------------

WARDROBE = {
    **dims((0.5, 1.3), (1.6, 2.2), (0.5, 0.65)),
    "cols": Choice((1, 2), "tall doors side by side (each hinged on its outer edge)"),
    "drawer_rows": Range(0, 2, "rows of drawers below the doors", integer=True),
    "drawer_cols": Choice((1, 2), "drawers per row"),
    "hinge": Choice(("left", "right"), "hinge side of a single door"),
    "shelves": Range(0, 3, "fixed shelves behind each door (0: a hanging rail)", integer=True),
    **BASE,
    **construction(front=(0.016, 0.025)),
    **handle_params(weights=(0.1, 0.55, 0.25, 0.1), doc="door handle type"),
    **handle_params("drawer_handle", weights=(0.5, 0.0, 0.4, 0.1), doc="drawer handle type"),
    **HANDLE_DETAIL, **door_params(), **drawer_params(), **SURFACE,
}


def wardrobe(d: Draw) -> Design:
    """Wardrobe: one or two tall doors, possibly rows of drawers below them.

    Parameters: width, height, depth, cols (1..2 doors), drawer_rows (0..2), drawer_cols
    (1..2), hinge (left | right, single door), shelves (0..3; 0 gives a hanging rail), base,
    base_height, front_style, gap, front_thickness, panel_thickness, handle (doors),
    drawer_handle, handle_shape, handle_thickness, handle_standoff, handle_length,
    handle_edge_offset, door_upper, door_damping, door_friction, drawer_open_frac,
    drawer_damping, drawer_friction, surface_mu.
    Exactly one tall door: {"cols": 1, "drawer_rows": 0}.
    """
    W, H, D = d("width"), d("height"), d("depth")
    base, base_h = d("base"), d("base_height")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base=base, base_h=base_h)
    area, sep = front.area, front.sep
    wide = area.w >= 0.9
    cols = d("cols", weights=(0.0, 1.0) if wide else ((1.0, 0.0) if area.w < 0.7 else None))
    rows = d("drawer_rows")
    dcols = d("drawer_cols", weights=(0.3, 0.7) if area.w > 0.8 else (1.0, 0.0)) if rows else 1
    prefer = d("hinge")
    shelves = d("shelves")
    dh = d.uniform(0.15, 0.25)
    door_h = area.h - rows * (dh + sep)
    bands = [(dh, Leaf("drawer") if dcols == 1 else Split("y", _equal(dcols, lambda _: Leaf(
        "drawer")))) for _ in range(rows)]
    doors = [(1.0, Leaf("door", hinges=(side,), shelves=shelves))
             for side in (("left", "right") if cols == 2 else (prefer,))]
    bands.append((door_h, doors[0][1] if cols == 1 else Split("y", doors)))
    handles = _handles(d, door=d("handle"), drawer=d("drawer_handle") if rows else None,
                       height=d.uniform(0.95, 1.2))
    design = Design(fixed=fixed, front=front, tree=Split("z", bands), handles=handles,
                    motion={"door": door_motion(d), "drawer": drawer_motion(d)},
                    mu=d("surface_mu"), protrusions=prot)
    if shelves == 0:  # a hanging rail in each door bay, behind the doors' swing
        z = front.area.z1 - 0.08
        x = (front.x_cavity_back + front.x_front - front.t_front) / 2
        bays = [(front.interior.y0, front.interior.y1)] if cols == 1 else [
            (front.interior.y0, -front.t_div / 2), (front.t_div / 2, front.interior.y1)]
        for i, (y0, y1) in enumerate(bays):
            design.fixed.append(box(f"rail{i}", (x - 0.01, y0, z - 0.01), (x + 0.01, y1, z + 0.01),
                                    COLORS["handle"]))
    return design


# --- refrigerator ----------------------------------------------------------------------------

FRIDGE = {
    **dims((0.55, 0.9), (1.2, 2.0), (0.6, 0.75)),
    "layout": Choice(("single", "top_freezer", "bottom_freezer", "side_by_side"),
                     "door arrangement (side_by_side needs width >= 0.7)", (0.25, 0.3, 0.3, 0.15)),
    "freezer_frac": Range(0.22, 0.4, "freezer share of the height (top/bottom freezer) or "
                          "width (side_by_side)"),
    "freezer_kind": Choice(("door", "drawer"), "bottom_freezer: a door or a pull-out drawer"),
    "hinge": Choice(("left", "right"), "hinge side of full-width doors"),
    "shelves": Range(0, 4, "fixed shelves behind each door", integer=True),
    "base_height": Range(0.02, 0.08, "height of the recessed kick plinth [m]"),
    **construction(style_weights=(0.0, 1.0), front=(0.035, 0.06), panel=(0.02, 0.03)),
    **handle_params(weights=(0.1, 0.7, 0.0, 0.2)),
    **HANDLE_DETAIL,
    **door_params(upper=(1.4, 1.9), damping=(0.2, 2.0), friction=(0.2, 2.0)),
    **drawer_params(), **SURFACE,
}


def refrigerator(d: Draw) -> Design:
    """Refrigerator: one or two tall doors, or a fridge door plus a freezer door/drawer.

    Parameters: width, height, depth, layout (single | top_freezer | bottom_freezer |
    side_by_side), freezer_frac, freezer_kind (door | drawer; bottom_freezer only), hinge,
    shelves, base_height, front_style, gap, front_thickness, panel_thickness, handle,
    handle_shape, handle_thickness, handle_standoff, handle_length, handle_edge_offset,
    door_upper, door_damping, door_friction, drawer_open_frac, drawer_damping, drawer_friction,
    surface_mu. Exactly one door: {"layout": "single"}.
    """
    cap = d.overrides.get("width")
    opts = FRIDGE["layout"].options[:3 if cap is not None and cap < 0.7 else 4]
    layout = d("layout", options=opts, why=f"side_by_side needs width >= 0.7, got {cap}")
    W = d("width", lo=0.7 if layout == "side_by_side" else None,
          why="side_by_side needs width >= 0.7")
    H, D = d("height"), d("depth")
    frac = d("freezer_frac")
    fkind = d("freezer_kind") if layout == "bottom_freezer" else "door"
    prefer, shelves = d("hinge"), d("shelves")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base="plinth", base_h=d("base_height"),
                                      rgba=WHITE)
    door = Leaf("door", hinges=(prefer,), shelves=shelves)
    if layout == "single":
        tree = door
    elif layout == "side_by_side":
        tree = Split("y", [(frac + 0.1, Leaf("door", hinges=("left",), shelves=shelves)),
                           (1 - frac - 0.1, Leaf("door", hinges=("right",), shelves=shelves))])
    elif layout == "top_freezer":
        tree = Split("z", [(1 - frac, door), (frac, Leaf("door", hinges=(prefer,)))])
    else:
        tree = Split("z", [(frac, Leaf(fkind, hinges=(prefer,))), (1 - frac, door)])
    handle = d("handle")
    return Design(fixed=fixed, front=front, tree=tree,
                  handles=_handles(d, door=handle, drawer="bar_h" if handle != "none" else "none",
                                   height=d.uniform(0.9, 1.2)),
                  motion={"door": door_motion(d, mass=(1.5, 5.0)), "drawer": drawer_motion(d)},
                  mu=d("surface_mu"), protrusions=prot,
                  rgba={"carcass": WHITE, "door": (0.85, 0.88, 0.92, 1.0),
                        "drawer": (0.80, 0.84, 0.90, 1.0)})


# --- microwave -------------------------------------------------------------------------------

MICROWAVE = {
    **dims((0.42, 0.62), (0.25, 0.36), (0.32, 0.45)),
    "panel_side": Choice(("right", "left"), "side of the fixed control panel (the door hinges "
                         "on the other side)", (0.85, 0.15)),
    "panel_frac": Range(0.2, 0.3, "control panel share of the width"),
    "panel_knobs": Range(0, 2, "dials on the control panel", integer=True),
    "base_height": Range(0.01, 0.025, "height of the feet [m]"),
    **construction(style_weights=(0.3, 0.7), front=(0.015, 0.03), panel=(0.01, 0.018)),
    **handle_params(weights=(0.1, 0.5, 0.0, 0.4)),
    **HANDLE_DETAIL,
    **door_params(upper=(1.4, 1.9)), **SURFACE,
}


def microwave(d: Draw) -> Design:
    """Microwave oven: one side-hinged door and a fixed control panel beside its free edge.

    Parameters: width, height, depth, panel_side (left | right), panel_frac, panel_knobs,
    base_height, front_style, gap, front_thickness, panel_thickness, handle, handle_shape,
    handle_thickness, handle_standoff, handle_length, handle_edge_offset, door_upper,
    door_damping, door_friction, surface_mu.
    """
    W, H, D = d("width"), d("height"), d("depth")
    side, frac, knobs = d("panel_side"), d("panel_frac"), d("panel_knobs")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base="feet", base_h=d("base_height"),
                                      rgba=DARK)
    door = (1 - frac, Leaf("door", hinges=("left" if side == "right" else "right",)))
    panel = (frac, Leaf("panel", knobs=knobs))
    tree = Split("y", [door, panel] if side == "right" else [panel, door])
    return Design(fixed=fixed, front=front, tree=tree, handles=_handles(d, door=d("handle")),
                  motion={"door": door_motion(d, mass=(0.5, 2.0))}, mu=d("surface_mu"),
                  protrusions=prot,
                  rgba={"carcass": DARK, "door": (0.35, 0.42, 0.50, 1.0),
                        "panel": (0.1, 0.1, 0.1, 1.0)})


# --- safe ------------------------------------------------------------------------------------

SAFE = {
    **dims((0.35, 0.7), (0.35, 0.9), (0.35, 0.6)),
    "wall_thickness": Range(0.025, 0.06, "steel wall thickness [m]"),
    "hinge": Choice(("left", "right"), "door hinge side", (0.6, 0.4)),
    "shelves": Range(0, 1, "fixed shelf inside", integer=True),
    "door_mass": Range(5.0, 40.0, "door mass [kg]", sample=(8.0, 25.0)),
    **BASE,
    **construction(style_weights=(0.7, 0.3), front=(0.03, 0.08)),
    **handle_params(weights=(0.0, 0.0, 1.0, 0.0), doc="door handle (a knob unless overridden)"),
    **HANDLE_DETAIL,
    **door_params(upper=(1.4, 1.8), damping=(2.0, 8.0), friction=(2.0, 8.0)), **SURFACE,
}


def safe(d: Draw) -> Design:
    """Safe: thick steel walls, one heavy side-hinged door with a knob, high damping/friction.

    Parameters: width, height, depth, wall_thickness, hinge, shelves, door_mass, base,
    base_height, front_style, gap, front_thickness, panel_thickness, handle, handle_shape,
    handle_thickness, handle_standoff, handle_length, handle_edge_offset, door_upper,
    door_damping, door_friction, surface_mu.
    """
    W, H, D = d("width"), d("height"), d("depth")
    wall, hinge, shelves, mass = d("wall_thickness"), d("hinge"), d("shelves"), d("door_mass")
    base, base_h = d("base"), d("base_height")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base=base, base_h=base_h, t_wall=wall,
                                      rgba=(0.30, 0.33, 0.32, 1.0))
    tree = Leaf("door", hinges=(hinge,), shelves=shelves)
    return Design(fixed=fixed, front=front, tree=tree,
                  handles=_handles(d, door=d("handle"), knob_radius=d.uniform(0.025, 0.035)),
                  motion={"door": door_motion(d, mass=(mass, mass))}, mu=d("surface_mu"),
                  protrusions=prot, carcass_mass=(30.0, 300.0), carcass_density=7800.0,
                  rgba={"carcass": (0.30, 0.33, 0.32, 1.0), "door": (0.36, 0.40, 0.38, 1.0),
                        "handle": (0.75, 0.70, 0.45, 1.0)})


# --- oven ------------------------------------------------------------------------------------

OVEN = {
    **dims((0.5, 0.9), (0.55, 0.95), (0.5, 0.7)),
    "panel_height": Range(0.08, 0.15, "fixed control panel above the door [m]"),
    "panel_knobs": Range(0, 6, "dials on the control panel", integer=True, sample=(2, 5)),
    "drawer": Choice((False, True), "a storage drawer below the door (height >= 0.75)"),
    "drawer_height": Range(0.1, 0.18, "storage drawer height [m]"),
    "base_height": Range(0.0, 0.08, "recessed plinth height [m] (0: none)"),
    **construction(style_weights=(0.4, 0.6), front=(0.025, 0.05)),
    **handle_params(weights=(0.85, 0.0, 0.0, 0.15), doc="door handle type"),
    **handle_params("drawer_handle", weights=(0.6, 0.0, 0.2, 0.2), doc="drawer handle type"),
    **HANDLE_DETAIL,
    **door_params(upper=(1.45, 1.5708)), **drawer_params(), **SURFACE,
}


def oven(d: Draw) -> Design:
    """Oven: a bottom-hinged door under a fixed control panel, maybe a storage drawer below
    (separated by a fixed strip so the open door's handle clears the drawer).

    Parameters: width, height, depth, panel_height, panel_knobs, drawer, drawer_height,
    base_height, front_style, gap, front_thickness, panel_thickness, handle (door),
    drawer_handle, handle_shape, handle_thickness, handle_standoff, handle_length,
    handle_edge_offset, door_upper (at most pi/2), door_damping, door_friction,
    drawer_open_frac, drawer_damping, drawer_friction, surface_mu.
    Exactly one (bottom-hinged) door: {"drawer": False}.
    """
    cap = d.overrides.get("height")
    has_drawer = d("drawer", options=(False,) if cap is not None and cap < 0.75 else (False, True),
                   why=f"a drawer needs height >= 0.75, got {cap}")
    H = d("height", lo=0.75 if has_drawer else None, why="a drawer needs height >= 0.75")
    W, D = d("width"), d("depth")
    ph, knobs = d("panel_height"), d("panel_knobs")
    dh = d("drawer_height") if has_drawer else 0.0
    base_h = d("base_height")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base="plinth" if base_h > 0 else "none",
                                      base_h=base_h, rgba=STEEL)
    strip = d.uniform(0.035, 0.06)
    bands = [(dh, Leaf("drawer")), (strip, Leaf("panel"))] if has_drawer else []
    rest = front.area.h - sum(h for h, _ in bands) - ph - (len(bands) + 1) * front.sep
    bands += [(rest, Leaf("door", hinges=("bottom",), fallback="panel")),
              (ph, Leaf("panel", knobs=knobs))]
    handles = _handles(d, door=d("handle"), drawer=d("drawer_handle") if has_drawer else None)
    return Design(fixed=fixed, front=front, tree=Split("z", bands), handles=handles,
                  motion={"door": door_motion(d, mass=(2.0, 5.0)), "drawer": drawer_motion(d)},
                  mu=d("surface_mu"), protrusions=prot,
                  rgba={"carcass": STEEL, "door": (0.20, 0.22, 0.25, 1.0),
                        "drawer": (0.60, 0.62, 0.66, 1.0), "handle": (0.80, 0.80, 0.82, 1.0)})


# --- dishwasher ------------------------------------------------------------------------------

DISHWASHER = {
    **dims((0.44, 0.6), (0.8, 0.87), (0.55, 0.62)),
    "control_strip": Choice((False, True), "a fixed control strip above the door"),
    "base_height": Range(0.06, 0.12, "recessed kick plinth height [m]"),
    "racks": Range(0, 2, "fixed racks (shelves) inside", integer=True),
    **construction(style_weights=(0.0, 1.0), front=(0.02, 0.04)),
    **handle_params(weights=(0.7, 0.0, 0.0, 0.3)),
    **HANDLE_DETAIL,
    **door_params(upper=(1.45, 1.5708)), **SURFACE,
}


def dishwasher(d: Draw) -> Design:
    """Dishwasher: one bottom-hinged door over a recessed kick plinth.

    Parameters: width, height, depth, control_strip, base_height, racks, front_style, gap,
    front_thickness, panel_thickness, handle, handle_shape, handle_thickness, handle_standoff,
    handle_length, handle_edge_offset, door_upper (at most pi/2), door_damping, door_friction,
    surface_mu.
    """
    W, H, D = d("width"), d("height"), d("depth")
    strip, racks = d("control_strip"), d("racks")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base="plinth", base_h=d("base_height"),
                                      rgba=STEEL)
    door = Leaf("door", hinges=("bottom",), shelves=racks, fallback="panel")
    sh = d.uniform(0.05, 0.09)
    tree = Split("z", [(front.area.h - sh - front.sep, door),
                       (sh, Leaf("panel", knobs=1))]) if strip else door
    return Design(fixed=fixed, front=front, tree=tree, handles=_handles(d, door=d("handle")),
                  motion={"door": door_motion(d, mass=(2.0, 5.0))}, mu=d("surface_mu"),
                  protrusions=prot,
                  rgba={"carcass": STEEL, "door": (0.80, 0.81, 0.84, 1.0),
                        "shelf": (0.55, 0.56, 0.60, 1.0)})


# --- table_with_drawers ----------------------------------------------------------------------

TABLE = {
    **dims((0.8, 1.6), (0.68, 0.78), (0.5, 0.9)),
    "top_thickness": Range(0.02, 0.045, "tabletop thickness [m]"),
    "overhang": Range(0.0, 0.06, "tabletop overhang beyond the legs [m]"),
    "leg_size": Range(0.04, 0.07, "square leg section [m]"),
    "drawer_height": Range(0.09, 0.16, "height of the drawer housing under the top [m]"),
    "cols": Choice((1, 2, 3), "drawers side by side"),
    **construction(front=(0.015, 0.022), panel=(0.012, 0.02)),
    **handle_params(weights=(0.5, 0.0, 0.4, 0.1)),
    **HANDLE_DETAIL, **drawer_params(), **SURFACE,
}


def table_with_drawers(d: Draw) -> Design:
    """Table: a top on four legs with a housing of one to three drawers under the top (front).

    Parameters: width, height, depth, top_thickness, overhang, leg_size, drawer_height, cols,
    front_style, gap, front_thickness, panel_thickness, handle, handle_shape, handle_thickness,
    handle_standoff, handle_length, handle_edge_offset, drawer_open_frac, drawer_damping,
    drawer_friction, surface_mu.
    """
    cols, W = _count_then_size(d, "cols", "width", need=lambda c: 0.3 + 0.22 * c,
                               prefer=lambda c: (0.3 + 0.4 * c, None))
    H, D = d("height"), d("depth")
    tt, oh, leg, hh = d("top_thickness"), d("overhang"), d("leg_size"), d("drawer_height")
    style, gap = d("front_style"), d("gap")
    t_front, t_panel = d("front_thickness"), d("panel_thickness")
    rgba = COLORS["carcass"]
    xa, ya = D / 2 - oh, W / 2 - oh  # apron half extents: legs stand at its corners
    z_top = H - tt
    fixed, front = box_carcass(x_back=-xa, x_front=xa, y0=-ya + leg, y1=ya - leg,
                               z0=z_top - hh, z1=z_top, style=style, t_wall=t_panel,
                               t_back=t_panel, t_front=t_front, t_div=t_panel, gap=gap, rgba=rgba,
                               top_gap=True, side_gap=True)
    fixed.append(box("tabletop", (-D / 2, -W / 2, z_top), (D / 2, W / 2, H), rgba))
    for i, (sx, sy) in enumerate([(1, -1), (1, 1), (-1, -1), (-1, 1)]):
        x0, y0 = (xa - leg if sx > 0 else -xa), (ya - leg if sy > 0 else -ya)
        fixed.append(box(f"leg{i}", (x0, y0, 0.0), (x0 + leg, y0 + leg, z_top), rgba))
    _check_fit(cols, front.area.w, 0.2, front.sep, "drawers")
    tree = Leaf("drawer") if cols == 1 else Split("y", _equal(cols, lambda _: Leaf("drawer")))
    return Design(fixed=fixed, front=front, tree=tree, handles=_handles(d, drawer=d("handle")),
                  motion={"drawer": drawer_motion(d)}, mu=d("surface_mu"))


# --- washing_machine -------------------------------------------------------------------------

WASHER = {
    **dims((0.55, 0.62), (0.8, 0.9), (0.45, 0.65)),
    "panel_height": Range(0.1, 0.15, "control band at the top [m]"),
    "drawer_side": Choice(("left", "right"), "side of the detergent drawer in the control band"),
    "drawer_width_frac": Range(0.25, 0.4, "detergent drawer share of the width"),
    "door_size": Range(0.28, 0.37, "side of the (square) door [m]"),
    "hinge": Choice(("left", "right"), "door hinge side", (0.8, 0.2)),
    "panel_knobs": Range(0, 2, "dials on the control band", integer=True),
    "base_height": Range(0.03, 0.08, "fixed kick panel at the bottom [m]"),
    **construction(style_weights=(0.2, 0.8), front=(0.02, 0.04)),
    **handle_params(weights=(0.0, 0.5, 0.2, 0.3), doc="door handle type"),
    **handle_params("drawer_handle", weights=(0.4, 0.0, 0.0, 0.6), doc="detergent drawer handle"),
    **HANDLE_DETAIL,
    **door_params(upper=(1.4, 1.9)), **drawer_params(), **SURFACE,
}


def washing_machine(d: Draw) -> Design:
    """Front-loading washing machine: a square side-hinged door (the round porthole as a box)
    in a fixed front panel, a detergent drawer in the control band above it.

    Parameters: width, height, depth, panel_height, drawer_side, drawer_width_frac, door_size,
    hinge, panel_knobs, base_height, front_style, gap, front_thickness, panel_thickness,
    handle (door), drawer_handle, handle_shape, handle_thickness, handle_standoff,
    handle_length, handle_edge_offset, door_upper, door_damping, door_friction,
    drawer_open_frac, drawer_damping, drawer_friction, surface_mu.
    """
    W, H, D = d("width"), d("height"), d("depth")
    ph, side, dfrac = d("panel_height"), d("drawer_side"), d("drawer_width_frac")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base="none", base_h=0.0, rgba=WHITE)
    area, sep = front.area, front.sep
    kick = d("base_height")
    band_h = area.h - ph - kick - 2 * sep
    size = d("door_size")
    if size > min(area.w, band_h) - 0.06 - 2 * sep:  # the schema ranges are meant to prevent it
        raise AssertionError(f"door_size={size} leaves no 3 cm of panel around the door")
    hinge, knobs = d("hinge"), d("panel_knobs")
    mw = (area.w - size - 2 * sep) / 2
    mh = (band_h - size - 2 * sep) / 2
    column = Split("z", [(mh, Leaf("panel")), (size, Leaf("door", hinges=(hinge,),
                                                           fallback="panel")), (mh, Leaf("panel"))])
    door_band = Split("y", [(mw, Leaf("panel")), (size, column), (mw, Leaf("panel"))])
    drawer = (dfrac, Leaf("drawer"))
    panel = (1 - dfrac, Leaf("panel", knobs=knobs))
    control = Split("y", [drawer, panel] if side == "left" else [panel, drawer])
    tree = Split("z", [(kick, Leaf("panel")), (band_h, door_band), (ph, control)])
    handles = _handles(d, door=d("handle"), drawer=d("drawer_handle"))
    return Design(fixed=fixed, front=front, tree=tree, handles=handles,
                  motion={"door": door_motion(d, mass=(1.0, 4.0)), "drawer": drawer_motion(d)},
                  mu=d("surface_mu"), protrusions=prot,
                  rgba={"carcass": WHITE, "panel": (0.90, 0.90, 0.91, 1.0),
                        "door": (0.30, 0.36, 0.45, 1.0), "drawer": (0.82, 0.83, 0.85, 1.0)})


FAMILIES: dict[str, Family] = {
    f.name: f for f in (
        Family("storage_cabinet", storage_cabinet, CABINET),
        Family("drawer_chest", drawer_chest, CHEST),
        Family("wardrobe", wardrobe, WARDROBE),
        Family("refrigerator", refrigerator, FRIDGE),
        Family("microwave", microwave, MICROWAVE),
        Family("safe", safe, SAFE),
        Family("oven", oven, OVEN),
        Family("dishwasher", dishwasher, DISHWASHER),
        Family("table_with_drawers", table_with_drawers, TABLE),
        Family("washing_machine", washing_machine, WASHER),
    )
}
