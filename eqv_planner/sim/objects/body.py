"""Shared parameter schemas, shared draws (handles, a count and the size it needs) and the
cabinet body (carcass, base, worktop) most families use."""

from __future__ import annotations

import math
from dataclasses import replace

from .layout import Rect
from .params import Choice, Draw, Range
from .parts import COLORS, Front, HandleSpec, Motion, box_carcass
from .sdf import Geom, box, cylinder

HANDLES = ("bar_h", "bar_v", "knob", "none")


def dims(width, height, depth) -> dict:
    return {
        "width": Range(*width, "outer width along y_O [m]"),
        "height": Range(*height, "outer height along z_O [m]"),
        "depth": Range(*depth, "outer depth along x_O, closed fronts included [m]"),
    }


def construction(*, style_weights=(0.5, 0.5), front=(0.015, 0.025), panel=(0.012, 0.022)) -> dict:
    return {
        "front_style": Choice(("inset", "overlay"),
                              "fronts inside the carcass opening, or in front of the carcass",
                              style_weights),
        "gap": Range(0.002, 0.006, "gap between neighbouring fronts, and fronts and carcass [m]"),
        "front_thickness": Range(*front, "thickness of doors and drawer fronts [m]"),
        "panel_thickness": Range(*panel, "thickness of carcass walls and dividers [m]"),
    }


def handle_params(name: str = "handle", weights=(0.4, 0.3, 0.2, 0.1), doc: str = "") -> dict:
    return {name: Choice(HANDLES, doc or "handle type of the movable parts", weights)}


HANDLE_DETAIL = {
    "handle_shape": Choice(("box", "cylinder"), "cross-section of bar handles"),
    "handle_thickness": Range(0.01, 0.02, "bar cross-section; the gripper pinches across it [m]"),
    "handle_standoff": Range(0.025, 0.04, "clear space between front face and bar [m]"),
    "handle_length": Range(0.25, 0.6, "bar length as a fraction of the front's extent along it"),
    "handle_edge_offset": Range(0.025, 0.06, "doors: handle distance from the free edge [m]"),
}


def door_params(*, upper=(1.4, 2.0), damping=(0.1, 1.5), friction=(0.05, 1.0)) -> dict:
    return {
        "door_upper": Range(1.4, 2.0, "door opening limit [rad]; less where the swing would "
                            "reach a neighbour (never below 1.4), at most pi/2 on bottom hinges",
                            sample=upper),
        "door_damping": Range(0.0, 50.0, "door viscous damping [N·m·s/rad]", sample=damping),
        "door_friction": Range(0.0, 50.0, "door dry friction torque [N·m]", sample=friction),
    }


def drawer_params(*, damping=(1.0, 8.0), friction=(0.5, 5.0)) -> dict:
    return {
        "drawer_open_frac": Range(0.6, 0.9, "drawer travel as a fraction of its depth"),
        "drawer_damping": Range(0.0, 100.0, "drawer viscous damping [N·s/m]", sample=damping),
        "drawer_friction": Range(0.0, 100.0, "drawer dry friction force [N]", sample=friction),
    }


SURFACE = {
    "surface_mu": Range(0.1, 4.0, "Coulomb friction coefficient of all object surfaces (Drake "
                        "combines it with the gripper's as 2ab/(a+b))", fixed=1.0),
}

BASE = {
    "base": Choice(("plinth", "feet", "none"), "what the carcass stands on"),
    "base_height": Range(0.02, 0.12, "height of plinth or feet [m]"),
}


def handle_spec(d: Draw, kind: str, *, height: float | None = None,
                knob_radius: float | None = None) -> HandleSpec:
    """The handle look shared by all parts of an object (one style per object, as furniture)."""
    return HandleSpec(
        kind=kind, shape=d("handle_shape"), thickness=d("handle_thickness"),
        standoff=d("handle_standoff"), length_frac=d("handle_length"),
        edge_offset=d("handle_edge_offset"),
        knob_radius=knob_radius if knob_radius is not None else d.uniform(0.012, 0.022),
        height=height)


def door_motion(d: Draw, *, mass=(0.5, 5.0), density=600.0) -> Motion:
    return Motion(upper=d("door_upper"), damping=d("door_damping"),
                  friction=d("door_friction"), mass=mass, density=density)


def drawer_motion(d: Draw) -> Motion:
    return Motion(upper=d("drawer_open_frac"), damping=d("drawer_damping"),
                  friction=d("drawer_friction"), mass=(0.5, 5.0))


def cabinet_body(d: Draw, *, W: float, H: float, D: float, base: str, base_h: float,
                 worktop: bool = False, t_wall: float | None = None,
                 t_front: float | None = None, rgba=COLORS["carcass"]
                 ) -> tuple[list[Geom], Front, list[Rect]]:
    """A box carcass on a plinth / feet / the floor, optionally under an overhanging worktop.

    Draws front_style, gap, front_thickness, panel_thickness unless given.
    """
    style = d("front_style")
    gap = d("gap")
    t_front = d("front_thickness") if t_front is None else t_front
    t_panel = d("panel_thickness")
    t_wall = t_panel if t_wall is None else t_wall
    z0 = base_h if base != "none" else 0.0
    wt = d.uniform(0.02, 0.04) if worktop else 0.0
    over = d.uniform(0.0, 0.03) if worktop else 0.0
    z1 = H - wt
    geoms, front = box_carcass(x_back=-D / 2, x_front=D / 2, y0=-W / 2, y1=W / 2, z0=z0, z1=z1,
                               style=style, t_wall=t_wall, t_back=min(t_panel, 0.012),
                               t_front=t_front, t_div=t_panel, gap=gap, rgba=rgba,
                               top_gap=worktop)
    protrusions = []
    if base == "plinth":
        recess = d.uniform(0.02, 0.06)
        geoms.append(box("plinth", (-D / 2, -W / 2, 0.0), (front.x_carcass - recess, W / 2, z0),
                         rgba))
    elif base == "feet":
        r = min(0.02, W / 10)
        for i, (x, y) in enumerate([(front.x_carcass - r - 0.01, -W / 2 + r + 0.01),
                                    (front.x_carcass - r - 0.01, W / 2 - r - 0.01),
                                    (-D / 2 + r + 0.01, -W / 2 + r + 0.01),
                                    (-D / 2 + r + 0.01, W / 2 - r - 0.01)]):
            geoms.append(cylinder(f"foot{i}", center=(x, y, z0 / 2), radius=r, length=z0,
                                  axis="z", rgba=COLORS["panel"]))
    if worktop:
        side = d.uniform(0.0, 0.02)
        geoms.append(box("worktop", (-D / 2, -W / 2 - side, z1), (D / 2 + over, W / 2 + side, H),
                         rgba))
        protrusions.append(Rect(-W / 2 - side, W / 2 + side, z1, H))
    return geoms, front, protrusions


def fit_count(extent: float, min_size: float, sep: float) -> int:
    """How many cells of at least min_size fit in extent with sep between them."""
    return max(1, math.floor((extent + sep) / (min_size + sep)))


def design_handles(d: Draw, *, door: str | None = None, drawer: str | None = None,
                  height: float | None = None, knob_radius: float | None = None) -> dict:
    """The design's handle specs by part kind (one shared draw of their detail)."""
    spec = handle_spec(d, "none", height=height, knob_radius=knob_radius)
    return {"door": replace(spec, kind=door or "none"),
            "drawer": replace(spec, kind=drawer or "none")}


def count_then_size(d: Draw, count: str, size: str, *, need, prefer, weights=None,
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


def check_fit(n: int, extent: float, min_size: float, sep: float, what: str) -> None:
    if n * min_size + (n - 1) * sep > extent:  # the need() bounds are meant to prevent this
        raise AssertionError(f"{n} {what} of {min_size} m do not fit in {extent:.4f} m")


def equal_split(n: int, leaf_fn) -> list:
    """n equal (weight, node) pairs of a Split, node i = leaf_fn(i)."""
    return [(1.0, leaf_fn(i)) for i in range(n)]
