"""Appliance families: refrigerator, microwave, safe, oven, dishwasher, washing machine.

Each turns seeded draws into a `Design`; its docstring lists its parameters and the schema next to it
gives each one's allowed values (the shared ones are described in families.py)."""

from __future__ import annotations

from .body import (
    BASE,
    HANDLE_DETAIL,
    SURFACE,
    cabinet_body,
    construction,
    design_handles,
    dims,
    door_motion,
    door_params,
    drawer_motion,
    drawer_params,
    handle_params,
)
from .layout import Leaf, Split
from .params import Choice, Draw, Range
from .parts import Design

WHITE = (0.93, 0.93, 0.94, 1.0)
STEEL = (0.72, 0.73, 0.76, 1.0)
DARK = (0.25, 0.25, 0.28, 1.0)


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
                  handles=design_handles(d, door=handle, drawer="bar_h" if handle != "none" else "none",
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
    return Design(fixed=fixed, front=front, tree=tree, handles=design_handles(d, door=d("handle")),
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
                  handles=design_handles(d, door=d("handle"), knob_radius=d.uniform(0.025, 0.035)),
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
    handles = design_handles(d, door=d("handle"), drawer=d("drawer_handle") if has_drawer else None)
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
    return Design(fixed=fixed, front=front, tree=tree, handles=design_handles(d, door=d("handle")),
                  motion={"door": door_motion(d, mass=(2.0, 5.0))}, mu=d("surface_mu"),
                  protrusions=prot,
                  rgba={"carcass": STEEL, "door": (0.80, 0.81, 0.84, 1.0),
                        "shelf": (0.55, 0.56, 0.60, 1.0)})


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
    handles = design_handles(d, door=d("handle"), drawer=d("drawer_handle"))
    return Design(fixed=fixed, front=front, tree=tree, handles=handles,
                  motion={"door": door_motion(d, mass=(1.0, 4.0)), "drawer": drawer_motion(d)},
                  mu=d("surface_mu"), protrusions=prot,
                  rgba={"carcass": WHITE, "panel": (0.90, 0.90, 0.91, 1.0),
                        "door": (0.30, 0.36, 0.45, 1.0), "drawer": (0.82, 0.83, 0.85, 1.0)})
