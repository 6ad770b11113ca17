"""Furniture families: drawer chest, storage cabinet, wardrobe, table with drawers.

Each turns seeded draws into a `Design`; its docstring lists its parameters and the schema next to it
gives each one's allowed values (the shared ones are described in families.py)."""

from __future__ import annotations

import math

import numpy as np

from .body import (
    BASE,
    HANDLE_DETAIL,
    SURFACE,
    cabinet_body,
    check_fit,
    construction,
    count_then_size,
    design_handles,
    dims,
    door_motion,
    door_params,
    drawer_motion,
    drawer_params,
    equal_split,
    fit_count,
    handle_params,
)
from .layout import Leaf, Split
from .params import Choice, Draw, Range
from .parts import COLORS, Design, box_carcass
from .sdf import box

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
    rows, H = count_then_size(d, "rows", "height", need=lambda r: 0.21 + 0.105 * r,
                              prefer=lambda r: (max(0.5 if r > 1 else 0.3, 0.21 + 0.14 * r),
                                                0.25 + 0.35 * r))
    cols, W = count_then_size(d, "cols", "width", need=lambda c: 0.06 + 0.175 * c,
                              prefer=lambda c: (0.06 + 0.33 * c, None),
                              weights=(0.65, 0.35 if rows <= 3 else 0.0, 0.0))
    D = d("depth")
    base, base_h, worktop = d("base"), d("base_height"), d("worktop")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base=base, base_h=base_h,
                                      worktop=worktop)
    check_fit(rows, front.area.h, 0.08, front.sep, "rows")
    check_fit(cols, front.area.w, 0.15, front.sep, "columns")
    split_top = d("top_split") if rows >= 3 and cols == 1 else False
    graduated = d("graduated")

    def row(i: int):
        n = 2 if (split_top and i == rows - 1) else cols
        return Leaf("drawer") if n == 1 else Split("y", equal_split(n, lambda _: Leaf("drawer")))

    tree = Split("z", [(1.0 + (0.15 * (rows - 1 - i) if graduated else 0.0), row(i))
                       for i in range(rows)])
    handle = d("handle")
    return Design(fixed=fixed, front=front, tree=tree, handles=design_handles(d, drawer=handle),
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
    cols, W = count_then_size(d, "cols", "width", need=lambda c: 0.06 + 0.175 * c,
                              prefer=lambda c: (0.06 + 0.33 * c, None))
    rows_all, H = count_then_size(d, "rows", "height", need=lambda r: 0.21 + 0.125 * r,
                                  prefer=lambda r: (0.21 + 0.2 * r, None), optional=True)
    D = d("depth")
    base, base_h = d("base"), d("base_height")
    kinds, flaps, prefer = d("part_kinds"), d("flaps"), d("hinge")
    worktop = d("worktop")
    fixed, front, prot = cabinet_body(d, W=W, H=H, D=D, base=base, base_h=base_h,
                                      worktop=worktop)
    area, sep = front.area, front.sep
    check_fit(cols, area.w, 0.15, sep, "columns")
    max_rows = min(4, fit_count(area.h, 0.1, sep))
    check_fit(rows_all or 1, area.h, 0.1, sep, "rows")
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
                  handles=design_handles(d, door=handle, drawer=handle, height=d.uniform(0.9, 1.2)),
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
    bands = [(dh, Leaf("drawer") if dcols == 1 else Split("y", equal_split(dcols, lambda _: Leaf(
        "drawer")))) for _ in range(rows)]
    doors = [(1.0, Leaf("door", hinges=(side,), shelves=shelves))
             for side in (("left", "right") if cols == 2 else (prefer,))]
    bands.append((door_h, doors[0][1] if cols == 1 else Split("y", doors)))
    handles = design_handles(d, door=d("handle"), drawer=d("drawer_handle") if rows else None,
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
    cols, W = count_then_size(d, "cols", "width", need=lambda c: 0.3 + 0.22 * c,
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
    check_fit(cols, front.area.w, 0.2, front.sep, "drawers")
    tree = Leaf("drawer") if cols == 1 else Split("y", equal_split(cols, lambda _: Leaf("drawer")))
    return Design(fixed=fixed, front=front, tree=tree, handles=design_handles(d, drawer=d("handle")),
                  motion={"drawer": drawer_motion(d)}, mu=d("surface_mu"))
